"""Sphinx configuration: the API from the numpy-style docstrings (numpydoc),
the Markdown pages through MyST, and a gallery of short examples run at build time."""
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MPLBACKEND", "Agg")

import dispersion  # noqa: E402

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
# the write-ups link each other and the source tree by relative path (read on GitHub too);
# docstrings are written for the terminal first: their reST quirks are not the site's
suppress_warnings = ["myst.xref_missing", "myst.header", "autosummary", "docutils",
                     "ref.python", "autodoc", "toc.not_included", "misc.highlighting_failure",
                     "myst.domains", "app.add_directive"]
nitpicky = False
html_theme = "alabaster"
html_static_path = []
sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
}
