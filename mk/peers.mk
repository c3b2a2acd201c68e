# The peers of the back-stepping controllers: Regulated Pure Pursuit (C++,
# include/backstep/pure_pursuit.hpp) and the NMPC (Python, CasADi/IPOPT,
# bindings/python/backstep/nmpc.py).
#
#   make nmpc-deps    CasADi (PyPI, IPOPT bundled) into .venv; `make python` does it too
#   make bench-peers  the cost of one control step of every controller side by side in one
#                     run: Google Benchmark's Controller/double/* (the C++ steps, pure pursuit
#                     included) and the NMPC's solves on the five comparison scenarios
#                     (time.perf_counter), as ns and as the largest control rate each holds
#                     -> out/bench/peers.json, out/bench/peers.md
#                     Run it with the CPU lock held: flock /tmp/backstep-cpu.lock make bench-peers

VENV ?= .venv
NMPC_DEPS_STAMP := $(VENV)/.backstep-casadi
PEERS_REPS ?= 5

.PHONY: nmpc-deps bench-peers

# $(PY) is defined in python.mk, read after this file: name the interpreter itself.
$(NMPC_DEPS_STAMP): $(LOCK) | $(VENV)/bin/python
	$(PIP_INSTALL) $(call reqs,nmpc)
	@touch $@

nmpc-deps: $(NMPC_DEPS_STAMP)

python: nmpc-deps

bench-peers: bench-build python
	@mkdir -p $(BENCH_OUT)
	./$(BENCH_BUILD)/bench/backstep_bench --benchmark_filter='^Controller/double/' \
	  --benchmark_repetitions=$(PEERS_REPS) --benchmark_report_aggregates_only=true \
	  --benchmark_min_time=$(BENCH_MIN_TIME) --benchmark_out_format=json \
	  --benchmark_out=$(BENCH_OUT)/peers-steps.json >/dev/null
	$(PY) bench/peers_cost.py --steps $(BENCH_OUT)/peers-steps.json --config config/paper.yaml \
	  --out $(BENCH_OUT)/peers
