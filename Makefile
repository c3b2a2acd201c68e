# The two commands of the quick start: `make demo` and `make test`.
# Each installs what is missing (Debian packages with apt-get, Python
# packages with pip into .venv), configures, builds into build/ and runs.

SHELL := /bin/bash
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
WERROR ?= $(if $(CI),ON,OFF)
# `make test` alone runs its prerequisites two at a time (JOBS), so that the downloads and
# installs (apt-get and pip, each one at a time behind its lock) go beside the C++ build instead
# of after it; the Python extension still waits for build/, whose objects it takes from ccache.
ifeq ($(MAKECMDGOALS),test)
MAKEFLAGS += -j$(JOBS)
PY_AFTER := build
endif
# The exact PyPI versions every pip install of the makefiles takes (tools/pydeps.py, `make lock`).
LOCK ?= requirements/lock.txt

# Debian packages the build needs (docs/guide/dependencies.md; versions: requirements/debian.txt).
APT_PACKAGES := cmake ninja-build g++ ccache libeigen3-dev libyaml-cpp-dev libcli11-dev \
                nlohmann-json3-dev libgtest-dev

.PHONY: all deps build demo test clean config-readme

all: build

deps:
	@./tools/install-deps.sh $(APT_PACKAGES)

$(BUILD)/build.ninja: CMakeLists.txt | deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DBACKSTEP_WERROR=$(WERROR) $(CMAKE_FLAGS)

build: deps $(BUILD)/build.ninja
	cmake --build $(BUILD) -j $(JOBS)

# Builds only what the demo runs (the CLI; the Python package through mk/python.mk).
demo: deps $(BUILD)/build.ninja
	cmake --build $(BUILD) -j $(JOBS) --target backstep_cli
	./$(BUILD)/src/backstep demo --config-dir config --out out/demo
	$(PY) -m backstep compare config/paper.yaml --out out/paper

# ctest and pytest both run, whatever the other gives; the target fails if either failed or
# ran no test (tools/run-tests.sh). Prerequisites: mk/python.mk's python-test-deps and the rest.
test: build
	./tools/run-tests.sh $(BUILD) $(JOBS) $(PYTEST_RUN)

clean:
	rm -rf $(BUILD) out

# After adding a configuration key: regenerate config/README.md's key table.
config-readme: build
	./tools/update-config-readme.py $(BUILD)/src/backstep

# Each area keeps its own targets in mk/<area>.mk (python, bench, reliability, ...).
# They may add prerequisites to demo and test with `demo: target` / `test: target`.
include $(wildcard mk/*.mk)
