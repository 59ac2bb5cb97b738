"""Sphinx configuration: MyST markdown pages and the notebooks (myst-nb), references
generated from the code.

Build: ``.venv/bin/python -m sphinx -W -b html docs docs/_build/html`` (warnings are errors).
The scenario, command-line and API references are written at build time from the
dataclasses, the argument parser and the blocks' modules (``_ext/references.py``).
"""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent))

project = "grinding"
author = "the grinding developers"
copyright = "the grinding developers"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "references",
    "pydrake_system",
    "docstrings",
]
exclude_patterns = ["_build"]
nb_execution_mode = "off"  # the notebooks are stored without outputs; the tests run them
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_typehints = "none"
html_theme = "alabaster"
html_title = "grinding"
html_static_path = []
