# The examples (docs/guide/examples.md), built and run by `make test`:
#   examples/embed/       ctest example_embed: installs backstep into a prefix,
#                         builds the example against it with find_package, runs it
#   examples/python/      tests/python/test_examples.py runs both scripts
#   examples/notebooks/   the same test executes paper.ipynb headless (nbclient)
#
# The notebook needs a kernel: nbclient, nbformat and ipykernel into .venv.

# (python.mk may be read after this file: its names are spelt out here.)
VENV ?= .venv
EXAMPLES_PY_STAMP := $(VENV)/.backstep-examples-deps

.PHONY: examples-deps

$(EXAMPLES_PY_STAMP): $(VENV)/.backstep-deps $(LOCK)
	$(PIP_INSTALL) $(call reqs,notebooks)
	@touch $@

examples-deps: $(EXAMPLES_PY_STAMP)

python-test-deps: examples-deps
