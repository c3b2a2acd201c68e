"""Sphinx configuration of the Python API reference (`make docs` -> out/docs/python/).

Built from the docstrings of the installed package (the C++ extension
included) with autodoc, warnings as errors (`sphinx -W`), offline.
"""

project = "backstep"
author = "the backstep authors"
extensions = ["sphinx.ext.autodoc"]
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_docstring_signature = True  # pybind11 puts the signature on the docstring's first line
html_theme = "alabaster"
html_static_path = []
html_show_sourcelink = False
html_last_updated_fmt = None
templates_path = []
exclude_patterns = []


def _plain_bars(app, what, name, obj, options, lines):
    """The extension's docstrings are plain text: |tau| is an absolute value,
    not a reStructuredText substitution."""
    lines[:] = [line.replace("|", "\\|") for line in lines]


def setup(app):
    app.connect("autodoc-process-docstring", _plain_bars)
