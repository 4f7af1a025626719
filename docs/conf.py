"""Sphinx configuration of the sphysics2d documentation.

Build with ``python -m sphinx -W --keep-going -b html docs docs/_build/html``
(``pip install '.[docs]'`` installs what it needs).  The pages are MyST
Markdown; the API reference is read from the docstrings of the installed
package, so the compiled core must be importable (install the package first;
an editable install shows the tree's own docstrings).
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

try:
    import sphysics2d
except ImportError:  # not installed: the pure-Python modules of the tree
    sys.path.insert(0, str(ROOT / "python"))
    import sphysics2d

project = "sphysics2d"
author = "the sphysics2d authors"
copyright = "sphysics2d authors; GPL-3.0-or-later"
release = sphysics2d.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
]

source_suffix = {".md": "markdown"}
root_doc = "index"

# Not pages: the report files and figures that the pages include or show
# (docs/accuracy, docs/stability and docs/movable_bed are written by
# `sphysics2d report` and the benchmarks), and the build itself.
exclude_patterns = [
    "_build",
    "accuracy/**",
    "stability/**",
    "movable_bed/**",
    "**/.ipynb_checkpoints",
]

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
# headings down to ### get anchors that [text](page.md#anchor) links can use
myst_heading_anchors = 3

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": True}
napoleon_numpy_docstring = True
napoleon_google_docstring = True

html_theme = "pydata_sphinx_theme"
html_title = f"sphysics2d {release}"
html_theme_options = {
    "navigation_depth": 2,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_static_path: list[str] = []
