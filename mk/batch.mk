# The batched simulator (src/backstep_batch/, backstep.simulate_batch).
#
#   make bench-batch   ns per robot-period on one core, side by side: simulate_batch (every
#                      kernel this CPU has), simulate() in a Python loop, a Numba loop and a
#                      JAX vmap + jit loop (bench/batch_bench.py) -> out/bench/batch.json
#   make bench-sweep   includes bench-batch (the sweep engine's figures are in mk/sweep.mk)
#
# BENCH_BATCH_RUNS robots (default 512), BENCH_BATCH_ARGS more flags (--skip-jax, ...).
# Numba and JAX come from PyPI into .venv, for this benchmark only.

BENCH_BATCH_RUNS ?= 512
BENCH_BATCH_ARGS ?=
# As mk/python.mk, which is read after this file (its names are not set yet here).
VENV ?= .venv
BENCH_BATCH_STAMP := $(VENV)/.backstep-bench-batch-deps

.PHONY: bench-batch bench-sweep

$(BENCH_BATCH_STAMP): $(LOCK) | $(VENV)/bin/python
	$(PIP_INSTALL) $(call reqs,bench)
	@touch $@

bench-batch: python $(BENCH_BATCH_STAMP)
	@mkdir -p $(BENCH_OUT)
	$(PY) bench/batch_bench.py --runs $(BENCH_BATCH_RUNS) --out $(BENCH_OUT)/batch.json $(BENCH_BATCH_ARGS)

# The issue's `make bench-sweep` shows the batched simulator's figures too.
bench-sweep: bench-batch
