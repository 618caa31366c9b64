"""Sphinx configuration of the freqscoot documentation site.

Build:  python -m sphinx -W -b html docs docs/_build/html    (tests/test_docs.py does the same)

* Pages: every ``docs/*.md`` (MyST Markdown), picked up by the glob in ``index.md``.
* API reference: generated from the numpydoc docstrings (autodoc + napoleon), one page per
  module, found recursively (``api.md``), so new modules appear without edits.
* Gallery: the notebooks of ``notebooks/`` (``docs/gallery`` links there), rendered by
  myst-nb WITHOUT executing them: the suite already executes every notebook
  (tests/test_notebooks.py), and executing them here would take minutes, so the gallery
  shows their text and code, not their outputs.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import freqscoot  # noqa: E402

project = "freqscoot"
author = "freqscoot contributors"
copyright = "freqscoot contributors, BSD-3-Clause"
version = release = freqscoot.__version__

extensions = [
    "myst_nb",                  # Markdown (myst-parser) and notebooks
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",      # numpydoc-style sections
]

# .rst first: autosummary writes its generated pages with the first suffix.
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "**/.ipynb_checkpoints", "Thumbs.db", ".DS_Store"]
templates_path = ["_templates"]

# Notebooks: rendered as stored (see the module docstring for why not executed).
nb_execution_mode = "off"
# Headings get anchors, so pages can link to sections (page.md#section).
myst_heading_anchors = 3

autosummary_generate = True
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"      # the docstrings state types and units
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
# Parameter types as text, not cross-references: types such as "array (n,)" would otherwise
# link "n" to whichever attribute of that name the package happens to have.
napoleon_use_param = False
# Optional extras that may be missing in a docs-only environment are mocked, so the API
# pages build from the docstrings either way.
autodoc_mock_imports = [m for m in ("ipywidgets", "voila", "dask", "distributed", "nptdms", "IPython")
                        if importlib.util.find_spec(m) is None]

html_theme = "alabaster"
html_title = f"freqscoot {release}"
html_static_path: list[str] = []

# A re-exported name has one page, its defining module's: ``:ignore-module-all:`` in
# _templates/autosummary/module.rst documents only what a module defines itself, so the
# packages' __all__ lists add no second copy.
suppress_warnings = [
    # Docstrings list their literature under "References" and cite it by author and year
    # in the text ("Welch (1967)"), not with reST citation markup.
    "ref.citation",
    # Types in numpydoc "Attributes" sections ("ndarray, shape (n,)") become cross-references
    # word by word; a bare "n" then matches attributes of unrelated classes. Parameter types
    # are plain text (napoleon_use_param = False); this silences the attribute types' ambiguity.
    "ref.python",
]

import re  # noqa: E402

_LITERAL = re.compile(r"(``.*?``)")


def _escape_bars(text: str) -> str:
    """``|x|`` outside inline literals → ``\\|x\\|``: an absolute value, not a substitution."""
    parts = _LITERAL.split(text)
    return "".join(p if p.startswith("``") else p.replace("|", r"\|") for p in parts)


_RELATIVE_MOD = re.compile(r":mod:`\.([\w.]+)`")


def absolute_module_refs(what, name, obj, lines):
    """``:mod:`.sibling``` means, as in a relative import, a module of the same package; Sphinx
    would search every package for it (ambiguous once two have a module of that name)."""
    modname = name if what == "module" else getattr(obj, "__module__", None) or ""
    package = modname if what == "module" and hasattr(obj, "__path__") else modname.rpartition(".")[0]
    if package:
        for i, line in enumerate(lines):
            lines[i] = _RELATIVE_MOD.sub(lambda m: f":mod:`~{package}.{m.group(1)}`", line)


def escape_absolute_values(app, what, name, obj, options, lines):
    """Docstrings write absolute values as plain ``|x|`` (they are read in terminals and
    ``help()`` too); reStructuredText takes ``|x|`` for a substitution reference. Escape the
    bars, except in literal blocks (after ``::``) and doctest blocks (``>>>``), which are
    shown verbatim."""
    absolute_module_refs(what, name, obj, lines)
    literal_indent = None
    for i, line in enumerate(lines):
        indent = len(line) - len(line.lstrip())
        if literal_indent is not None:
            if line.strip() and indent <= literal_indent:
                literal_indent = None
            else:
                continue
        if line.lstrip().startswith(">>>") or line.lstrip().startswith("..."):
            continue
        lines[i] = _escape_bars(line)
        if line.rstrip().endswith("::"):
            literal_indent = indent


def setup(app):
    app.connect("autodoc-process-docstring", escape_absolute_values)
