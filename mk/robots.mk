# Real robots and offline tuning: the Python packages their code and tests need.
#
#   make bags-deps   rosbags (PyPI, the `bags` extra) into .venv: ROS 2 bags in and out (part of `make test`)
#   make tune-deps   Optuna and cmaes (the `tune` extra) into .venv: python -m backstep tune (part of `make test`)

VENV ?= .venv
BAGS_DEPS_STAMP := $(VENV)/.backstep-bags-deps
TUNE_DEPS_STAMP := $(VENV)/.backstep-tune-deps

.PHONY: bags-deps tune-deps

$(BAGS_DEPS_STAMP): $(LOCK) | $(VENV)/bin/python
	$(PIP_INSTALL) $(call reqs,bags)
	@touch $@

$(TUNE_DEPS_STAMP): $(LOCK) | $(VENV)/bin/python
	$(PIP_INSTALL) $(call reqs,tune)
	@touch $@

bags-deps: $(BAGS_DEPS_STAMP)
tune-deps: $(TUNE_DEPS_STAMP)

python-test-deps: bags-deps tune-deps
demo: bags-deps
