"""Sphinx configuration of flexmodel's documentation (``sphinx-build -W --keep-going docs docs/_build``).

The site is Markdown (MyST) for the guides, the notebooks of ``notebooks/`` rendered with the
outputs they were committed with (never executed here: the test suite runs them with nbmake),
and an API reference generated from the packages' ``__all__`` (``_ext/api_pages.py``) with
numpydoc's validation of every public function and class (``_ext/raises_check.py`` adds the
Raises section).  Everything builds offline.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(ROOT))

import flexmodel  # noqa: E402

project = "flexmodel"
author = "flexmodel developers"
copyright = "flexmodel developers"
release = flexmodel.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
    "api_pages",
    "gallery",
    "raises_check",
]

exclude_patterns = [
    "_build",
    "_templates",
    "_ext",
    "examples",
    "reproduce/report.md",
    "Thumbs.db",
    ".DS_Store",
]
templates_path = ["_templates"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}

# -- MyST and the notebooks -------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
# the notebooks are shown with the outputs they were committed with; the docs build runs none
nb_execution_mode = "off"
nb_output_stderr = "remove"

# -- API reference ------------------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": False}
autodoc_typehints = "none"
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_attributes_as_param_list = False

# numpydoc's validation: every public function and class of the reference has a docstring with a
# one-line summary, its parameters documented (none missing, none unknown, each described) and a
# Returns section where it returns a value.  The Raises section is checked by _ext/raises_check.py.
numpydoc_validation_checks = {
    "GL06",  # unknown section
    "GL07",  # sections in the wrong order
    "GL08",  # no docstring
    "SS01",  # no summary
    "PR01",  # parameters not documented
    "PR02",  # unknown parameters
    "PR07",  # parameter without a description
    "RT01",  # no Returns section
    "RT03",  # return value without a description
    "YD01",  # no Yields section
}
# Excluded from the validation (regular expressions on the object's full name), each with why:
numpydoc_validation_exclude = {
    r"\.__init__$",  # the class docstring documents the constructor
    r"\.__call__$",
    r"\.__post_init__$",
    # a dict constant: numpydoc validates the builtin dict's own docstring, not the constant's
    # ``#:`` comment that autodoc renders (the other constants are numbers, strings and tuples)
    r"^flexmodel\.control\.BRYSON_MAX$",
    r"^flexmodel\.control\.BRYSON_UNITS$",
    r"^flexmodel\.core\.DEFAULT_NOISE_SD$",
}
# Excluded from the validation by name while their docstrings are rewritten (none now);
# their pages are rendered all the same, and FLEXMODEL_DOCS_STRICT=1 validates them too.
PENDING: tuple[str, ...] = ()
if not os.environ.get("FLEXMODEL_DOCS_STRICT"):
    numpydoc_validation_exclude |= {"^" + re.escape(p) + r"(\.|$)" for p in PENDING}
numpydoc_validation_overrides: dict[str, list[str]] = {}

# -- HTML ---------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"flexmodel {release}"
html_static_path: list[str] = []
html_theme_options = {
    "navigation_with_keys": False,
    # the API reference has ~350 pages: a collapsed, shallow sidebar keeps each page's render short
    "collapse_navigation": True,
    "navigation_depth": 2,
    "show_toc_level": 2,
    "header_links_before_dropdown": 7,
    "footer_start": ["copyright"],
    "footer_end": [],
}
html_show_sourcelink = False
# no primary sidebar on the ~330 pages of single API names (their package page lists them): the
# sidebar's navigation tree is the slowest part of rendering a page with this theme
html_sidebars = {"api/generated/*": []}

suppress_warnings = ["mystnb.unknown_mime_type"]
