"""Sphinx configuration of the mjswim documentation.

Build (offline, warnings are errors)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

The pages that are generated from the code (the command reference from the parsers, the swimmer
file format from ``mjswim.swimmer_keys.FILE_KEYS``, the pictures of the shipped swimmer files, the
gallery of the compare/ studies) are made by the local extension ``_ext/mjswim_docs.py``; the
tutorials are MyST-NB pages executed at build time (a cell that raises fails the build).
"""

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

# Off-screen rendering in the tutorials (the kernel inherits the environment); Mesa's EGL.
os.environ.setdefault("MUJOCO_GL", "egl")
# matplotlib without a display, in the build and in the tutorials' kernel.
os.environ.setdefault("MPLBACKEND", "Agg")

from mjswim import __version__  # noqa: E402

project = "mjswim"
author = "the mjswim authors"
copyright = "the mjswim authors"
release = version = __version__

extensions = [
    "myst_nb",                 # Markdown pages and the executed tutorials (brings myst_parser)
    "sphinx.ext.autodoc",
    "sphinx.ext.doctest",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinxarg.ext",           # the command reference, from the parsers themselves
    "mjswim_docs",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb"}
root_doc = "index"
exclude_patterns = ["_build", "_generated/**", "Thumbs.db", ".DS_Store", "numbers.json"]
nitpicky = True                # a broken cross-reference is a warning, so an error with -W
nitpick_ignore_regex = [
    # Types named in annotations that are not documented here (third-party or builtin aliases).
    (r"py:class", r"(numpy|np|mujoco|argparse|pathlib|collections|typing|concurrent|os|types|"
                  r"threading|subprocess|dataclasses|enum|io)\..*"),
    (r"py:class", r"(ndarray|ArrayLike|NDArray|optional|callable|Path|PathLike).*"),
    # argparse's own docstring of ArgumentParser.error, inherited: "error(message: string)".
    (r"py:class", r"string"),
]
suppress_warnings = ["myst.header"]
if "doctest" in sys.argv:   # the doctest build checks the API's examples, not the tutorials,
    # which it does not run (unexecuted, a notebook has no language for its lexer)
    suppress_warnings.append("myst-nb.lexer")

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# Tutorials: executed every build, a raising cell fails the build (nb_execution_raise_on_error).
nb_execution_mode = "force" if "doctest" not in sys.argv else "off"
nb_execution_raise_on_error = True
nb_execution_timeout = 300
nb_execution_show_tb = True
nb_merge_streams = True

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_format = "short"
# Each object documented where it is defined (a package's __all__ re-exports are not repeated).
autodoc_default_options = {"members": True, "undoc-members": True, "ignore-module-all": True}
autodoc_preserve_defaults = True
python_use_unqualified_type_names = True

doctest_global_setup = """
import numpy as np
np.set_printoptions(precision=6, suppress=False)
"""

html_theme = "furo"
html_title = f"mjswim {release}"
html_static_path = []
smartquotes = False
