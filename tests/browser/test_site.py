"""The course site in a real (headless) browser: every page, every image.

``bash .ci/site OUTDIR`` builds the site; this test opens what it built. It
serves ``RLCOURSE_SITE`` (the built folder) from 127.0.0.1 and, in Chromium,
opens the index and one page per notebook in ``notebooks/``. On every page:

* every image has loaded (``naturalWidth > 0``): the figures, the animations,
  the frozen explorers, the theme's icons;
* no output shows a traceback, an error line on stderr, "Error displaying
  widget" or a widget printed as text;
* nothing was asked of another host (the site works offline: no CDN) and no
  request of the site's own failed; no JavaScript error;
* the launch links are there: Binder and Colab for this notebook, and the
  download of the executed notebook, which the server has.

The index must link to every notebook's page. The exercises must be the
student's: no solution marker on any page, each exercise check saying "not
written yet"; in a ``--solutions`` build each exercise has its folded solution.

It runs with ``RLCOURSE_BROWSER_TEST=1`` and ``RLCOURSE_SITE`` set (``.ci/run``
sets both after building ``artifacts/site/``); with the first but not the
second it skips, saying so. The browser comes from ``chromium.py``.
"""

from __future__ import annotations

import functools
import http.server
import json
import os
import re
import threading
from pathlib import Path

import pytest

from tests.browser.chromium import ENABLED

ROOT = Path(__file__).resolve().parents[2]
SITE = os.environ.get("RLCOURSE_SITE")
#: Set to 1 for a site built with --solutions: each exercise has its solution.
SOLUTIONS = os.environ.get("RLCOURSE_SITE_SOLUTIONS") == "1"
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
PAGES = ["index"] + [path.stem for path in NOTEBOOKS]
ERROR_LINE = re.compile(r"^\s*\w*(Error|Exception)\b.*", re.MULTILINE)
NOT_WRITTEN = "is not written yet"

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not ENABLED,
        reason="browser test: set RLCOURSE_BROWSER_TEST=1 (needs Debian's chromium "
        "and the playwright package; .ci/run installs both)",
    ),
    pytest.mark.skipif(
        ENABLED and not SITE,
        reason="site test: build the site (bash .ci/site artifacts/site) and set "
        "RLCOURSE_SITE=artifacts/site, as .ci/run does",
    ),
]


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002 (the base class's name)
        pass


@pytest.fixture(scope="module")
def site_url():
    """The built site, served from 127.0.0.1 on a free port; yields its URL."""
    root = Path(SITE).resolve()
    if not (root / "index.html").is_file():
        pytest.fail(f"RLCOURSE_SITE={SITE} has no index.html: run bash .ci/site {SITE}")
    handler = functools.partial(_QuietHandler, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


def _exercise_checks(notebook: Path) -> int:
    """How many exercise checks a notebook calls (each says "not written yet")."""
    cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
    return sum(
        1
        for cell in cells
        if cell["cell_type"] == "code"
        and re.search(r"\bchecks\.check_\w+\(", "".join(cell["source"]))
    )


def _solutions(notebook: Path) -> list[list[str]]:
    """Each exercise's solution: its code lines that the student copy lacks.

    A line such as ``break`` or the loop's ``env.step`` call can be in the
    student copy too (shown in another cell); only the others give the
    solution away.
    """
    from rlcourse.student import make_student_notebook

    data = json.loads(notebook.read_text(encoding="utf-8"))
    student = "\n".join(
        "".join(cell["source"]) for cell in make_student_notebook(data)["cells"]
    )
    found = []
    for cell in data["cells"]:
        if cell["cell_type"] != "code":
            continue
        lines, inside = [], False
        for line in "".join(cell["source"]).splitlines():
            if "BEGIN SOLUTION" in line or "END SOLUTION" in line:
                inside = "BEGIN SOLUTION" in line
            elif inside and line.strip() and line.strip() not in student:
                lines.append(line.strip())
        if lines:
            found.append(lines)
    return found


def _errors_on_page(page) -> list[str]:
    problems = []
    outputs = page.locator(".cell_output .output")
    for index in range(outputs.count()):
        output = outputs.nth(index)
        classes = output.get_attribute("class") or ""
        text = output.inner_text()
        if "traceback" in classes or "Traceback (most recent call last)" in text:
            problems.append(text)
        elif "stderr" in classes and ERROR_LINE.search(text):
            problems.append(text)
        elif "Error displaying widget" in text:
            problems.append(text)
        elif re.match(r"^\s*(\w+\(children=\(|\w*Slider\(|Output\()", text):
            problems.append("a widget printed as text: " + text)
    return [problem[:2000] for problem in problems]


def _broken_images(page) -> list[str]:
    """The images that did not load, after waiting for each to finish."""
    return page.evaluate(
        """async () => {
            const images = [...document.images];
            await Promise.all(images.map(i => i.decode().catch(() => null)));
            return images.filter(i => !(i.complete && i.naturalWidth > 0))
                         .map(i => (i.getAttribute('src') || '').slice(0, 120));
        }"""
    )


@pytest.mark.parametrize("name", PAGES)
def test_site_page(site_url, browser, name):
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    page = context.new_page()
    elsewhere: list[str] = []
    failed: list[str] = []
    page_errors: list[str] = []
    page.on(
        "request",
        lambda request: (
            elsewhere.append(request.url)
            if not request.url.startswith((site_url, "data:", "blob:"))
            else None
        ),
    )
    page.on("requestfailed", lambda request: failed.append(request.url))
    page.on(
        "response",
        lambda response: (
            failed.append(f"{response.status} {response.url}")
            if response.status >= 400 and not response.url.endswith("/favicon.ico")
            else None
        ),
    )
    page.on("pageerror", lambda error: page_errors.append(str(error)))
    try:
        response = page.goto(f"{site_url}/{name}.html", wait_until="networkidle")
        assert response is not None and response.ok, f"{name}.html is not there"

        images = page.evaluate("document.images.length")
        broken = _broken_images(page)
        assert not broken, f"{name}: {len(broken)} of {images} images did not load"
        # Every figure says what it shows, in words of its own (issue 20).
        alts = page.evaluate("[...document.images].map(i => i.getAttribute('alt'))")
        assert all(alt and alt.strip() for alt in alts), f"{name}: an image has no alt"
        assert len(set(alts)) == len(alts), f"{name}: two images share an alt text"
        errors = _errors_on_page(page)
        assert not errors, f"{name} shows errors:\n" + "\n---\n".join(errors)
        html = page.content()
        assert "BEGIN SOLUTION" not in html, f"{name} shows a solution marker"

        if name == "index":
            links = page.locator("article a").evaluate_all(
                "links => links.map(a => a.getAttribute('href'))"
            )
            for notebook in NOTEBOOKS:
                assert f"{notebook.stem}.html" in links, (notebook.stem, links)
        else:
            notebook = ROOT / "notebooks" / f"{name}.ipynb"
            assert images >= 1, f"{name} has no figure at all"
            hrefs = page.locator("a").evaluate_all(
                "links => links.map(a => a.getAttribute('href') || '')"
            )
            binder = [h for h in hrefs if h.startswith("https://mybinder.org/v2/gh/")]
            colab = [
                h for h in hrefs if h.startswith("https://colab.research.google.com/")
            ]
            download = [h for h in hrefs if h.endswith(f"_sources/{name}.ipynb")]
            assert any(h.endswith(f"/{name}.ipynb") for h in binder), hrefs
            assert any(h.endswith(f"/{name}.ipynb") for h in colab), hrefs
            assert download, f"{name}: no download link to its notebook"
            status = page.evaluate(
                "async url => (await fetch(url)).status", f"_sources/{name}.ipynb"
            )
            assert status == 200, f"{name}: the download link gives {status}"
            said = page.locator(".cell_output", has_text=NOT_WRITTEN).count()
            assert said >= _exercise_checks(notebook), (
                f"{name}: {_exercise_checks(notebook)} exercise checks but only "
                f"{said} outputs say '{NOT_WRITTEN}'"
            )
            solutions = _solutions(notebook)
            toggles = page.get_by_text("Show the solution", exact=True).count()
            assert toggles == (len(solutions) if SOLUTIONS else 0), (
                f"{name}: {toggles} solution toggles for {len(solutions)} exercises "
                f"(RLCOURSE_SITE_SOLUTIONS={int(SOLUTIONS)})"
            )
            # textContent: folded and highlighted code included, as plain text.
            text = page.evaluate("document.querySelector('article').textContent")
            for lines in solutions:
                shown = [line for line in lines if line in text]
                if SOLUTIONS:
                    assert shown == lines, (name, sorted(set(lines) - set(shown)))
                else:
                    assert not shown, f"{name} shows solution lines: {shown}"

        assert not elsewhere, f"{name} asked other hosts for {elsewhere}"
        assert not failed, f"{name}: requests failed: {failed}"
        assert not page_errors, f"{name}: JavaScript errors: {page_errors}"
    finally:
        context.close()
