# The Python package `backstep` (bindings/), its tests (tests/python/) and the
# comparison report (config/paper.yaml → out/paper/).
#
#   make python        create .venv if missing and (re)install the package into it
#   make python-test   pytest, warnings as errors (`make test` runs it beside ctest)
#   make lock          re-resolve requirements/lock.txt from pyproject.toml's ranges (tools/pydeps.py)
#   make test-latest   pytest in a fresh .venv-latest with the newest versions the ranges allow
#                      (no lock): drift found on purpose; out/test-latest/drift.txt lists what moved
#   make report        python -m backstep compare config/paper.yaml --out out/paper
#   make imperfections python -m backstep imperfections --out out/imperfections
#   make generalisation python -m backstep generalisation --out out/generalisation
#   make python-stubs  regenerate bindings/python/backstep/_core.pyi after changing the bindings
#
# The package is built by scikit-build-core in build-python/ (kept between
# installs, so a change rebuilds only what it touches). The stamp file
# reinstalls whenever a source the extension or the package is made of changes.
#
# Every pip install of the makefiles is $(PIP_INSTALL) with the groups of
# pyproject.toml it needs ($(call reqs,GROUP...)): the ranges are written once,
# there, and requirements/lock.txt (pip -c) turns each into its exact pin.

VENV ?= .venv
PY := $(VENV)/bin/python
PY_JOBS ?= 2
# One pip at a time in the venv (make test runs its prerequisites two at a time): flock.
PIP := PIP_DISABLE_PIP_VERSION_CHECK=1 flock $(VENV)/.pip-lock $(PY) -m pip
PIP_LOCK ?= -c $(LOCK)
PIP_INSTALL = $(PIP) install -q $(PIP_LOCK)
# The requirement strings of pyproject.toml's groups (core, build, or an extra), shell-quoted.
reqs = $(shell python3 tools/pydeps.py reqs $(1))
PY_BUILD_DIR ?= build-python
# pytest on every core (pytest-xdist), each test file whole on one worker: a file's module-scoped
# fixtures (a figure's runs, a sweep, a cluster) are then computed once, as in a serial run.
# PYTEST_JOBS=0 runs it in this process (a debugger, -x, -s).
PYTEST_JOBS ?= $(JOBS)
PYTEST_RUN = BACKSTEP_TEST_STRICT=1 BACKSTEP_BUILD_DIR=$(abspath $(BUILD)) $(PY) -m pytest -W error -q -p no:cacheprovider \
  -n $(PYTEST_JOBS) --dist loadfile tests/python
PY_DEPS_STAMP := $(VENV)/.backstep-deps
PY_STAMP := $(VENV)/.backstep-installed
PY_SOURCES := pyproject.toml CMakeLists.txt \
  $(shell find bindings include src -type f \( -name '*.py' -o -name '*.pyi' -o -name '*.cpp' -o -name '*.hpp' \
            -o -name 'CMakeLists.txt' -o -name 'py.typed' \) 2>/dev/null)
REPORT_CONFIG ?= config/paper.yaml
REPORT_OUT ?= out/paper

.PHONY: python python-test python-test-deps python-stubs report imperfections generalisation lock test-latest

$(PY):
	python3 -m venv $(VENV)

$(PY_DEPS_STAMP): $(LOCK) pyproject.toml | $(PY)
	$(PIP_INSTALL) $(call reqs,core build test)
	@touch $@

# The configuration library and the batch kernels are compiled as in $(BUILD)/,
# so ccache gives build-python/ build/'s objects (a cold CI: ~100 CPU-s less)
# if the two command lines hash alike: the same compiler name (CMake's default
# c++, where scikit-build-core would take Python's g++) and a build directory
# as deep as build/ (ccache's base_dir makes paths relative to it).
$(PY_STAMP): $(PY_SOURCES) $(PY_DEPS_STAMP) | $(PY_AFTER)
	@echo "python: building and installing the backstep package into $(VENV)"
	CXX=$${CXX:-c++} CMAKE_BUILD_PARALLEL_LEVEL=$(PY_JOBS) $(PIP) install -q --no-build-isolation --no-deps \
	  --config-settings=build-dir=$(PY_BUILD_DIR) \
	  --config-settings=cmake.define.BACKSTEP_WERROR=$(WERROR) .
	@touch $@

python: deps $(PY_STAMP)

# Everything pytest needs; the CLI round-trip test compares against $(BUILD)/src/backstep,
# hence `build`. The other areas add theirs with `python-test-deps: target`.
python-test-deps: python build

# The optional packages' tests fail (instead of skipping) when one is missing: BACKSTEP_TEST_STRICT.
python-test: python-test-deps
	$(PYTEST_RUN)

lock:
	python3 tools/pydeps.py lock

# The suite against the newest versions pyproject.toml's ranges allow, in a venv of its own.
LATEST_VENV ?= .venv-latest
LATEST_OUT ?= out/test-latest
test-latest: build
	rm -rf $(LATEST_VENV) && mkdir -p $(LATEST_OUT)
	$(MAKE) --no-print-directory VENV=$(LATEST_VENV) PIP_LOCK= PY_BUILD_DIR=build-python-latest python-test-deps
	python3 tools/pydeps.py drift --python $(LATEST_VENV)/bin/python | tee $(LATEST_OUT)/drift.txt || true
	BACKSTEP_TEST_LATEST=1 $(MAKE) --no-print-directory VENV=$(LATEST_VENV) PIP_LOCK= \
	  PY_BUILD_DIR=build-python-latest python-test 2>&1 | tee $(LATEST_OUT)/pytest.txt; exit $${PIPESTATUS[0]}

# After changing the bindings: regenerate the stubs editors read (test_stubs.py
# fails while they lack a name), then reinstall.
python-stubs: python
	$(PIP_INSTALL) $(call reqs,stubs)
	rm -rf $(VENV)/stubs && cd $(VENV) && bin/pybind11-stubgen backstep._core -o stubs
	{ echo '# Type stubs of backstep._core, generated by `make python-stubs` (pybind11-stubgen).'; \
	  cat $(VENV)/stubs/backstep/_core.pyi; } > bindings/python/backstep/_core.pyi
	$(MAKE) --no-print-directory python

report: python
	$(PY) -m backstep compare $(REPORT_CONFIG) --out $(REPORT_OUT)

# What each imperfection of a real robot's loop costs (sensors, delay, motors).
imperfections: python
	$(PY) -m backstep imperfections --out out/imperfections

# The adaptive controllers on the paths of config/benchmark/ (issue 17).
generalisation: python
	$(PY) -m backstep generalisation --out out/generalisation

test: python-test-deps
demo: python
