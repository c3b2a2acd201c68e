# Robustness sweeps on Dask (bindings/python/backstep/sweep/, config/sweeps/).
#
#   make sweep              the default study, config/sweeps/robustness.yaml -> out/sweep/report.md
#                           (resumes an interrupted run of the same study; SWEEP_ARGS=--restart starts over)
#   make sweep-deps         dask, distributed, pyarrow, tqdm, bokeh into .venv (part of `make test`)
#   make bench-sweep-engine 1 vs 2 local workers and the bare simulator, same runs -> out/bench/sweep.json
#                           (`make bench-sweep` runs it too)
#
# SWEEP_WORKERS=N sets the worker processes (default: one per core);
# DASK_SCHEDULER_ADDRESS=tcp://HOST:PORT runs on an existing cluster instead.

SWEEP_CONFIG ?= config/sweeps/robustness.yaml
SWEEP_OUT ?= out/sweep
SWEEP_WORKERS ?=
SWEEP_ARGS ?=
VENV ?= .venv
SWEEP_DEPS_STAMP := $(VENV)/.backstep-sweep-deps

.PHONY: sweep sweep-deps bench-sweep bench-sweep-engine

$(SWEEP_DEPS_STAMP): $(LOCK) | $(VENV)/bin/python
	$(PIP_INSTALL) $(call reqs,sweep)
	@touch $@

sweep-deps: $(SWEEP_DEPS_STAMP)

sweep: python sweep-deps
	$(PY) -m backstep sweep $(SWEEP_CONFIG) --out $(SWEEP_OUT) $(if $(filter --restart,$(SWEEP_ARGS)),,--resume) \
	  $(if $(SWEEP_WORKERS),--workers $(SWEEP_WORKERS)) $(SWEEP_ARGS)

bench-sweep-engine: python sweep-deps
	@mkdir -p $(BENCH_OUT)
	$(PY) bench/sweep_scaling.py --out $(BENCH_OUT)/sweep.json

bench-sweep: bench-sweep-engine

# The sweep's tests (tests/python/test_sweep*.py) need the packages above.
python-test-deps: sweep-deps
