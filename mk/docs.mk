# The documentation (README's links, docs/development.md): docs/theory.md is read as it is;
# the API reference is built.
#
#   make docs        the C++ reference (Doxygen, from the headers' doc comments)
#                    into out/docs/cpp/html/ and the Python reference (Sphinx
#                    autodoc, from the docstrings of the installed package)
#                    into out/docs/python/; every warning is an error in both
#   make docs-deps   Doxygen (Debian), which `make test` needs too: ctest's
#                    doc_comments_cpp fails when a public C++ name has no doc comment
#
# tests/python/test_docstrings.py (every public Python name has a docstring)
# and test_doc_links.py (every Markdown link stays in the repository) run
# in `make test` through pytest.

DOCS_OUT ?= out/docs
# (python.mk may be read after this file: its names are spelt out here.)
VENV ?= .venv
DOCS_PY_STAMP := $(VENV)/.backstep-docs-deps

.PHONY: docs docs-deps docs-cpp docs-python

docs-deps:
	@./tools/install-deps.sh doxygen

$(DOCS_PY_STAMP): $(VENV)/.backstep-deps $(LOCK)
	$(PIP_INSTALL) $(call reqs,docs)
	@touch $@

docs-cpp: docs-deps
	@mkdir -p $(DOCS_OUT)/cpp
	{ cat docs/cpp/Doxyfile; echo "OUTPUT_DIRECTORY = $(DOCS_OUT)/cpp"; } | doxygen -
	@echo "docs: C++ reference in $(DOCS_OUT)/cpp/html/index.html"

docs-python: python $(DOCS_PY_STAMP)
	$(PY) -m sphinx -E -W --keep-going -q -b html -d $(DOCS_OUT)/.doctrees docs/python $(DOCS_OUT)/python
	@echo "docs: Python reference in $(DOCS_OUT)/python/index.html"

docs: docs-cpp docs-python
	cp docs/index.html $(DOCS_OUT)/index.html
	@echo "docs: start at $(DOCS_OUT)/index.html"

test: docs-deps
