"""Sphinx configuration of the subsymbolic documentation.

Build with ``python -m sphinx -W -b html docs docs/_build`` (the ``docs`` extra installs what it
needs). The pages are the Markdown files of ``docs/`` (MyST); the API reference is generated from
the package's numpydoc docstrings by ``sphinx.ext.autosummary`` walking ``subsymbolic``
recursively, so a module that moves or is added appears without editing these files.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from sphinx.application import Sphinx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))  # the checkout's package, also without an editable install
os.environ.setdefault("MPLBACKEND", "Agg")  # importing the figure modules opens no window
# The API pages are generated afresh each build: a module that moved or went leaves no stale page.
shutil.rmtree(Path(__file__).resolve().parent / "api_generated", ignore_errors=True)

from subsymbolic import __version__  # noqa: E402

project = "subsymbolic"
author = "the subsymbolic developers"
copyright = f"2026, {author}"
version = release = __version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}  # .rst: autosummary's pages
root_doc = "index"
exclude_patterns = ["_build", "_templates"]
templates_path = ["_templates"]

# MyST: anchors for ``[text](#heading)`` links inside a page, code fences as in GitHub.
myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence", "deflist"]

# API reference: one page per module under api_generated/ (git-ignored, rebuilt every time).
autosummary_generate = True
autosummary_generate_overwrite = True
autosummary_ignore_module_all = True
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "description"
autodoc_preserve_defaults = True

# numpydoc-style docstrings (Parameters / Returns / Raises / Examples sections).
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
napoleon_use_ivar = True  # "Attributes" as fields: autodoc documents the attributes themselves
napoleon_preprocess_types = False

html_theme = "furo"
html_title = f"subsymbolic {release}"
html_static_path = ["_static"]


def _skip_namedtuple_fields(
    app: Sphinx, what: str, name: str, obj: object, skip: bool, options: object
) -> bool | None:
    """Leave out a NamedTuple's generated field accessors ("Alias for field number N").

    The class docstring's ``Attributes`` section already describes each field.
    """
    doc = getattr(obj, "__doc__", None) or ""
    return True if doc.startswith("Alias for field number") else None


def setup(app: Sphinx) -> None:
    """Connect the hooks above; ```` ```csv ```` blocks of the pages render as plain text."""
    from pygments.lexers.special import TextLexer

    app.add_lexer("csv", TextLexer)  # GitHub highlights these; Pygments has no CSV lexer
    app.connect("autodoc-skip-member", _skip_namedtuple_fields)
