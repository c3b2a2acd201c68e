# backstep.mujoco: the controllers against the MuJoCo physics engine (bindings/python/backstep/mujoco/).
#
#   make mujoco-install   MuJoCo from PyPI into .venv (the package's [mujoco] extra); `make test`
#                         and `make demo` need it (tests/python/test_mujoco.py, report.md's MuJoCo section)
#   make mujoco-report    every figure of docs/results/mujoco.md -> out/mujoco/report.md, mujoco.json, *.png
#                         (open loop by timestep, the closed-loop table, friction sweep, payloads,
#                         the hand-written robot of config/robots/); about 5 minutes on 2 cores
#
# The version is requirements/lock.txt's (held at the one the figures were measured with:
# requirements/hold.txt).

# (mk/*.mk are read in name order, before python.mk: its VENV default, repeated.)
VENV ?= .venv
MUJOCO_STAMP := $(VENV)/.backstep-mujoco
MUJOCO_OUT ?= out/mujoco

.PHONY: mujoco-install mujoco-report

$(MUJOCO_STAMP): $(LOCK) | $(VENV)/bin/python
	$(PIP_INSTALL) $(call reqs,mujoco)
	@touch $@

mujoco-install: $(MUJOCO_STAMP)

mujoco-report: python mujoco-install
	$(PY) -m backstep.mujoco.report --config config/paper.yaml --out $(MUJOCO_OUT)

python-test-deps: mujoco-install
demo: mujoco-install
