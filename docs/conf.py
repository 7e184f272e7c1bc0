"""Sphinx configuration: the API from the numpy-style docstrings (numpydoc),
the Markdown pages through MyST, and a gallery of short examples run at build time."""
import os
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MPLBACKEND", "Agg")

import dispersion  # noqa: E402

_CODE = re.compile(r"(``.*?``|`[^`]*`)")


def _escape_bars(app, what, name, obj, options, lines):
    """The docstrings are written for the terminal, where |k| is an absolute value; in reST
    it would be a substitution reference.  Escape every bar outside literals (inline
    ``code``, roles such as :math:, literal blocks after ``::`` and doctest blocks)."""
    literal_indent = None
    doctest = False
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if literal_indent is not None:
            if stripped and indent <= literal_indent:
                literal_indent = None
            else:
                continue
        if stripped.startswith(">>>"):
            doctest = True
        elif not stripped:
            doctest = False
        if not doctest and "|" in line:
            lines[i] = "".join(part if _CODE.fullmatch(part) else part.replace("|", r"\|")
                               for part in _CODE.split(line))
        if not doctest and stripped.endswith("::"):
            literal_indent = indent


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars)

project = "Tensile"
copyright = "2026, the Tensile authors"
release = version = dispersion.__version__

extensions = ["sphinx.ext.autodoc", "sphinx.ext.autosummary",
              "sphinx.ext.mathjax", "sphinx.ext.viewcode", "myst_parser", "numpydoc",
              "sphinx_gallery.gen_gallery"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "examples/README.txt", "auto_examples/*.ipynb",
                    "auto_examples/*.py", "auto_examples/*.zip", "auto_examples/*.md5",
                    "auto_examples/*.json", "**.ipynb_checkpoints"]
autosummary_generate = True
autodoc_default_options = {"members": True, "undoc-members": False}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3
nitpicky = False
html_theme = "alabaster"
# wide enough for the 90-column code of the examples and the one-command answer unscrolled
html_theme_options = {"page_width": "1240px", "sidebar_width": "250px",
                      "body_max_width": "960px"}
html_static_path = []
sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
}
