"""Sphinx configuration of the cohesive-rheology documentation (API reference from the docstrings).

Build: python -m sphinx -W --keep-going -b html docs docs/_build/html
"""
import os
import sys

sys.path.insert(0, os.path.abspath(".."))
os.environ.setdefault("MPLBACKEND", "Agg")

from rheology import __version__  # noqa: E402

project = "cohesive-rheology"
author = "the cohesive-rheology authors"
copyright = "2026, the cohesive-rheology authors (MIT)"
release = version = __version__

extensions = ["sphinx.ext.autodoc", "sphinx.ext.mathjax", "sphinx.ext.viewcode", "numpydoc", "sphinxarg.ext",
              "myst_parser"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build"]
smartquotes = False  # a command or call copied from a page must run: straight quotes only
myst_heading_anchors = 3
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the signatures show them; numpydoc's sections give the prose
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
html_theme = "alabaster"
html_static_path = []
suppress_warnings = ["ref.python"]  # several modules export a name of the same spelling (e.g. fit)
