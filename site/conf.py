"""Sphinx configuration of the course site (built by ``bash .ci/site OUTDIR``).

site/build.py writes the executed notebooks and the index into a temporary
source folder and runs Sphinx on it with this folder as the configuration
(``sphinx-build -c site``). Nothing here is fetched from the network, at
build time or when the pages are read: the theme's assets are copied into the
site, and the equations are typeset into the pages as SVG (site/typeset.js).

The repository's address is read from pyproject.toml's ``[project.urls]``
``Repository`` line, the one place it is written: a fork changes that line and
the launch links (Binder, Colab) follow.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

SITE = Path(__file__).resolve().parent
ROOT = SITE.parent
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))[
    "project"
]
REPOSITORY = PROJECT["urls"]["Repository"]
if not re.fullmatch(r"https://github\.com/[\w.-]+/[\w.-]+", REPOSITORY):
    raise ValueError(
        f"pyproject.toml's [project.urls] Repository must be a GitHub address "
        f"like https://github.com/OWNER/NAME (Binder and Colab launch from it), "
        f"got {REPOSITORY!r}"
    )
#: The branch and folder the launch links open: the committed student copies
#: (``python -m rlcourse.teaching.student notebooks notebooks/student``; a test keeps
#: them in sync), so Binder and Colab open the exercises blank, as the page
#: shows them. Each page's copy there has the page's name.
BRANCH = "main"
NOTEBOOKS_IN_REPOSITORY = "notebooks/student"

project = "rlcourse"
author = "the rlcourse authors"
copyright = "the rlcourse authors, MIT licence"

extensions = ["myst_nb"]
myst_enable_extensions = ["dollarmath", "amsmath"]
nb_execution_mode = "off"  # site/build.py executed every notebook already
nb_merge_streams = True
exclude_patterns = ["_build", "**.ipynb_checkpoints"]
suppress_warnings = ["myst.header"]  # notebooks start at "# 01 ...", then "###"

html_theme = "sphinx_book_theme"
html_title = "rlcourse: tabular Q-learning, hands on"
html_static_path = ["static"]
html_css_files = ["rlcourse.css"]
# Tab stops on display equations too wide for the column (they scroll).
html_js_files = ["rlcourse.js"]
html_show_sourcelink = False
html_last_updated_fmt = None
html_theme_options = {
    "repository_url": REPOSITORY,
    "repository_branch": BRANCH,
    "path_to_docs": NOTEBOOKS_IN_REPOSITORY,
    "use_repository_button": True,
    "use_download_button": True,
    "use_fullscreen_button": False,
    "launch_buttons": {
        "binderhub_url": "https://mybinder.org",
        "colab_url": "https://colab.research.google.com",
        "notebook_interface": "jupyterlab",
    },
    "show_toc_level": 2,
    # Syntax highlighting that meets WCAG AA contrast in both colour schemes
    # (accessible-pygments' styles; tests/browser/test_axe.py checks every
    # highlighted token). The theme's defaults today, written here so that a
    # new theme default cannot change them unseen.
    "pygments_light_style": "a11y-high-contrast-light",
    "pygments_dark_style": "a11y-high-contrast-dark",
}

# The equations are typeset when the site is built, not in the reader's
# browser: Sphinx writes each one as TeX for MathJax, then site/typeset.js
# (MathJax 3 under node, installed by .ci/site with `npm ci` from
# site/package-lock.json) turns it into SVG in the page and removes Sphinx's
# MathJax script, so a page loads no MathJax (what that saves: typeset.js's
# header). The script name below is only Sphinx's placeholder: it is never
# copied into the site.
_MATHJAX = SITE / "node_modules" / "mathjax"
mathjax_path = "mathjax/tex-svg-full.js"


def _typeset_math(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    pages = sorted(str(page) for page in Path(app.outdir).rglob("*.html"))
    subprocess.run(["node", str(SITE / "typeset.js"), *pages], check=True)


def setup(app):
    if not (_MATHJAX / "es5" / "node-main.js").exists():
        raise RuntimeError(
            f"MathJax is not installed in {_MATHJAX}: run `npm ci --prefix site` "
            "(bash .ci/site does)"
        )
    app.connect("build-finished", _typeset_math)
