"""axe-core's WCAG 2 A and AA rules on the course site; the scanner's self-test.

The scanner is ``tests/browser/axe.py``: it injects axe-core into a page,
places every element it reports in the course's content or around it, prints
every violation and keeps the results in ``artifacts/axe/``; a test fails on
any *serious* or *critical* violation inside the course's content.

* On the site (``RLCOURSE_SITE``, built by ``bash .ci/site``): every page, in
  the light and the dark theme, the whole page, its live explorers' controls
  included (the test checks they are there: one per explorer the notebook
  builds); the theme is the course's choice and ``site/conf.py`` and
  ``site/static/rlcourse.css`` set it, so nothing is left out there.
* In JupyterLab: every course notebook is scanned by
  ``tests/browser/test_jupyterlab.py`` on the page where it has just run
  (restarted and run through the Kernel menu), so that each notebook is
  executed once for both; ``RLCOURSE_AXE_NOTEBOOKS`` (a comma-separated list
  of names) picks some.

A self-test checks on a small page that the checker does find and classify
a missing alt text and too little contrast, so a pass is not a checker that
finds nothing.

It runs only with ``RLCOURSE_BROWSER_TEST=1``, with the browser fixture of
``tests/browser/conftest.py`` and the site server of
``tests/browser/test_site.py``.
"""

from __future__ import annotations

import time

import pytest

from tests.browser.axe import SITE_CONTENT, failures, report, run_axe
from tests.browser.chromium import ENABLED
from tests.browser.test_site import (  # noqa: F401 - site_url: the fixture
    PAGES,
    SITE,
    explorers_built,
    site_url,
)

pytestmark = pytest.mark.skipif(
    not ENABLED,
    reason="browser test: set RLCOURSE_BROWSER_TEST=1 (needs Debian's chromium "
    "and the playwright package; .ci/run installs both)",
)


SELF_TEST_PAGE = """<!doctype html><html lang="en"><head><title>t</title></head>
<body><main><h1>Self-test</h1>
<div class="ours"><img src="data:image/gif;base64,R0lGODlhAQABAAAAACw=">
<p style="color:#aaa;background:#fff">too pale</p></div>
<div class="theirs"><img src="data:image/gif;base64,R0lGODlhAQABAAAAACw="></div>
</main></body></html>"""


def test_the_checker_finds_and_places_violations(browser):
    page = browser.new_page()
    try:
        page.set_content(SELF_TEST_PAGE)
        results = run_axe(page, content=".ours")
    finally:
        page.close()
    rules = {rule["id"]: rule for rule in results["violations"]}
    assert {"image-alt", "color-contrast"} <= set(rules), sorted(rules)
    assert [node["ours"] for node in rules["image-alt"]["nodes"]] == [True, False]
    found = failures(results)
    assert len(found) == 2, found  # the alt-less image and the pale text in .ours
    assert any(line.startswith("image-alt [critical]") for line in found), found
    assert any(line.startswith("color-contrast [serious]") for line in found), found


@pytest.mark.skipif(
    not SITE,
    reason="site test: build the site (bash .ci/site artifacts/site) and set "
    "RLCOURSE_SITE=artifacts/site, as .ci/run does",
)
@pytest.mark.parametrize("scheme", ["light", "dark"])
@pytest.mark.parametrize("name", PAGES)
def test_site_page_has_no_serious_violation(
    site_url,  # noqa: F811 - the fixture imported above
    browser,
    capsys,
    name,
    scheme,
):
    context = browser.new_context(
        viewport={"width": 1280, "height": 900}, color_scheme=scheme
    )
    page = context.new_page()
    try:
        response = page.goto(f"{site_url}/{name}.html", wait_until="networkidle")
        page.wait_for_load_state("load")  # networkidle can come first
        assert response is not None and response.ok, f"{name}.html is not there"
        # The live explorers' controls are part of what axe checks.
        live = page.locator(".rlcourse-live-explorer[data-live=ready]")
        expected = 0 if name == "index" else explorers_built(name)
        assert live.count() == expected, f"{name}: {live.count()} live explorers"
        controls = page.locator(".rlcourse-live-explorer :is(input, select)").count()
        assert controls >= expected, f"{name}: {controls} live controls"
        height = page.evaluate("document.documentElement.scrollHeight")
        page.set_viewport_size({"width": 1280, "height": min(int(height), 16000)})
        page.wait_for_timeout(300)
        checked = time.monotonic()
        results = run_axe(page, content=SITE_CONTENT)
        report(
            capsys,
            results,
            f"the site, {name}.html, {scheme} theme (axe took "
            f"{time.monotonic() - checked:.1f} s)",
            f"site-{name}-{scheme}",
        )
    finally:
        context.close()
    found = failures(results)
    assert not found, (
        f"{name}.html ({scheme}): {len(found)} serious or critical WCAG 2 A/AA "
        "violations:\n" + "\n".join(found)
    )
