# Benchmarks (bench/README.md). Own build dirs, only the bench targets.
#
#   make bench          Release (-O3, no -march=native) Google Benchmark -> out/bench/bench.json + table
#   make bench-native   the same with -march=native in build-bench-native -> out/bench/bench-native.json
#   make bench-instr    callgrind instructions per control step -> out/bench/instructions.json
#   make bench-numpy    NumPy closed loop vs backstep.simulate -> out/bench/numpy.json
#
# BENCH_ARGS adds Google Benchmark flags (e.g. BENCH_ARGS=--benchmark_filter=SigmoidNet).

BENCH_BUILD ?= build-bench
BENCH_NATIVE_BUILD ?= build-bench-native
BENCH_JOBS ?= 2
BENCH_OUT ?= out/bench
BENCH_REPS ?= 5
BENCH_MIN_TIME ?= 0.1
BENCH_ARGS ?=
BENCH_FLAGS = --benchmark_repetitions=$(BENCH_REPS) --benchmark_report_aggregates_only=true \
              --benchmark_min_time=$(BENCH_MIN_TIME) --benchmark_out_format=json $(BENCH_ARGS)
BENCH_CMAKE = -G Ninja -DCMAKE_BUILD_TYPE=Release -DBACKSTEP_BUILD_BENCH=ON -DBACKSTEP_BUILD_TESTS=OFF \
              -DBACKSTEP_BUILD_CLI=OFF -DBACKSTEP_WERROR=$(WERROR)
BENCH_PY ?= $(if $(wildcard .venv/bin/python),.venv/bin/python,python3)

.PHONY: bench bench-native bench-instr bench-numpy bench-deps bench-build bench-native-build

bench-deps: deps
	@./tools/install-deps.sh libbenchmark-dev valgrind python3

bench-build: bench-deps
	cmake -S . -B $(BENCH_BUILD) $(BENCH_CMAKE) >/dev/null
	cmake --build $(BENCH_BUILD) -j $(BENCH_JOBS) --target backstep_bench backstep_instr

bench-native-build: bench-deps
	cmake -S . -B $(BENCH_NATIVE_BUILD) $(BENCH_CMAKE) -DCMAKE_CXX_FLAGS=-march=native >/dev/null
	cmake --build $(BENCH_NATIVE_BUILD) -j $(BENCH_JOBS) --target backstep_bench

bench: bench-build
	@mkdir -p $(BENCH_OUT)
	./$(BENCH_BUILD)/bench/backstep_bench $(BENCH_FLAGS) --benchmark_out=$(BENCH_OUT)/bench.json
	python3 bench/compare.py $(BENCH_OUT)/bench.json

bench-native: bench-native-build
	@mkdir -p $(BENCH_OUT)
	./$(BENCH_NATIVE_BUILD)/bench/backstep_bench $(BENCH_FLAGS) --benchmark_out=$(BENCH_OUT)/bench-native.json
	python3 bench/compare.py $(BENCH_OUT)/bench.json $(BENCH_OUT)/bench-native.json

bench-instr: bench-build
	@mkdir -p $(BENCH_OUT)
	python3 bench/instr.py --driver $(BENCH_BUILD)/bench/backstep_instr --out $(BENCH_OUT)/instructions.json

# Uses the project's .venv (numpy and the backstep package from `make python`);
# falls back to the CLI's log when the package is not importable (see the script).
bench-numpy:
	@mkdir -p $(BENCH_OUT)
	@[ -x .venv/bin/python ] || { python3 -m venv .venv && .venv/bin/pip install -q -c requirements/lock.txt $(call reqs,core); }
	$(BENCH_PY) bench/numpy_loop.py --scenario config/scenarios/circular.yaml --out $(BENCH_OUT)/numpy.json
