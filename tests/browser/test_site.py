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
* the page opens with its title, the set-up cell folded below it;
* the launch links are there: Binder and Colab for this notebook, and the
  download of the executed notebook, which the server has;
* no websocket is opened and nothing is asked of a kernel (no ``/api/``
  request): the page works from static files alone;
* every equation was typeset when the site was built (``site/typeset.js``):
  SVG and its MathML in the page, no TeX left and no MathJax script;
* every explorer the notebook builds is live (its controls, figure, status
  line and table of settings are there), and every other widget is frozen
  under the launch note.

Each page must load (its ``load`` event, in a new browser context) within
:data:`LOAD_BUDGET_MS`, the fastest of :data:`ATTEMPTS` loads: a load slowed by
other work on the machine is tried again. Each live explorer is then worked as
a student would
(:func:`test_live_explorer_answers_each_key`), on a desktop and on a phone
(390 x 844, by touch too): a key press on each control (a range, a select, a
checkbox) must show the new setting's figure, alt text and status line within
:data:`KEY_BUDGET_MS`, timed in the page from the key's event to the frame
after the new figure is decoded; every control and the figure must fit the
viewport. Screenshots of each explorer go to ``artifacts/screenshots/``.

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
#: A key press to the new figure on screen, at most (issue 30).
KEY_BUDGET_MS = 100
#: A page's load event after navigation starts, from a local server, at most.
LOAD_BUDGET_MS = 2000
SCREENSHOTS = ROOT / "artifacts" / "screenshots"
#: Loads of a page, or presses of one control, of which the fastest must be
#: within its budget: one delayed by other work on the machine is tried again.
ATTEMPTS = 3
VIEWPORTS = {"desktop": (1280, 900), "phone": (390, 844)}


def explorers_built(name: str) -> int:
    """How many explorers notebook ``name`` builds (calls of widgets.explorer)."""
    notebook = ROOT / "notebooks" / f"{name}.ipynb"
    cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
    return sum(
        "".join(cell["source"]).count("widgets.explorer(")
        for cell in cells
        if cell["cell_type"] == "code"
    )


EXPLORER_PAGES = [p.stem for p in NOTEBOOKS if explorers_built(p.stem)]

pytestmark = [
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
    from rlcourse.teaching.student import make_student_notebook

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
    sockets: list[str] = []
    page.on("websocket", lambda socket: sockets.append(socket.url))
    asked: list[str] = []
    page.on("request", lambda request: asked.append(request.url))
    try:
        response = page.goto(f"{site_url}/{name}.html", wait_until="networkidle")
        page.wait_for_load_state("load")  # networkidle can come first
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
            # The page opens with its title; the set-up cell comes after, folded.
            order = page.evaluate(
                """() => {
                    const title = document.querySelector('article h1');
                    const cell = document.querySelector('article .cell');
                    return [!!title, !!cell && !!(title.compareDocumentPosition(cell)
                            & Node.DOCUMENT_POSITION_FOLLOWING)];
                }"""
            )
            assert order == [True, True], f"{name}: a code cell above the title"
            setup = page.locator("article .cell").first
            assert setup.get_by_text("Show the set-up cell").count() == 1, name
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

        _check_widgets(page, name)
        assert not sockets, f"{name} opened websockets: {sockets}"
        kernel = [url for url in asked if "/api/" in url]
        assert not kernel, f"{name} asked for a kernel: {kernel}"
        assert not elsewhere, f"{name} asked other hosts for {elsewhere}"
        assert not failed, f"{name}: requests failed: {failed}"
        assert not page_errors, f"{name}: JavaScript errors: {page_errors}"
    finally:
        context.close()


def _check_widgets(page, name: str) -> None:
    """Every explorer live, every other widget frozen under the launch note."""
    explorers = page.locator(".rlcourse-live-explorer")
    expected = 0 if name == "index" else explorers_built(name)
    assert explorers.count() == expected, (
        f"{name}: {explorers.count()} live explorers, the notebook builds {expected}"
    )
    for index in range(expected):
        root = explorers.nth(index)
        assert root.get_attribute("data-live") == "ready", f"{name}: not connected"
        assert root.locator("input, select").count() >= 1, f"{name}: no controls"
        note = root.locator(".rlcourse-live-note").inner_text()
        assert re.search(r"\d+ settings", note) and "Binder" in note, note
    frozen = page.locator(".rlcourse-frozen-widget")
    for index in range(frozen.count()):
        widget = frozen.nth(index)
        assert widget.locator(".rlcourse-launch-note").count() == 1, (
            f"{name}: a frozen widget without the launch note: "
            f"{widget.inner_text()[:200]}"
        )
    assert "application/vnd.jupyter.widget" not in page.content(), name


#: Set up in the page before a key press: the time from the key's event to
#: the frame after the explorer shows its next setting, decoded.
_TIME_NEXT_SETTING = """(root) => {
    window.__next = null;
    let pressed = null;
    document.addEventListener("keydown", (e) => { pressed = e.timeStamp; },
                              {once: true, capture: true});
    document.addEventListener("pointerdown", (e) => { pressed = e.timeStamp; },
                              {once: true, capture: true});
    const figure = root.querySelector("img.rlcourse-live-figure");
    const watch = new MutationObserver(async () => {
        watch.disconnect();
        await figure.decode();
        requestAnimationFrame(() => {
            window.__next = {
                ms: performance.now() - pressed,
                setting: Number(root.dataset.setting),
                src: figure.getAttribute("src"),
                alt: figure.alt,
                summary: root.querySelector(".rlcourse-live-summary").textContent,
            };
        });
    });
    watch.observe(root, {attributes: true, attributeFilter: ["data-setting"]});
}"""


def _table(root) -> dict:
    return json.loads(root.locator("script.rlcourse-live-grid").text_content())


#: Each control's position among its values, as the page's inputs hold it (a
#: control the page does not show stays at its start), and the figure's file.
_POSITIONS = """(root, controls) => [controls.map(([name, start]) => {
    const found = root.querySelector(`[data-control="${name}"]`);
    if (!found) return start;
    if (found.type === "checkbox") return Number(found.checked);
    return parseInt(found.value, 10);
}), root.querySelector("img.rlcourse-live-figure").getAttribute("src")]"""


def _positions(root, table: dict) -> tuple[list[int], str]:
    """Each control's position among its values, and the figure's ``src``: read
    in one call (a round trip to the browser per input would take longer than
    the press it checks)."""
    controls = [[control["name"], control["start"]] for control in table["controls"]]
    positions, src = root.evaluate(_POSITIONS, controls)
    return positions, src


#: A range input's aria-valuetext and the text of its <output>.
_RANGE_TEXTS = """(root, name) => {
    const input = root.querySelector(`[data-control="${name}"]`);
    const output = root.querySelector(`output[for="${input.id}"]`);
    return [input.getAttribute("aria-valuetext"), output ? output.innerText : null];
}"""


def _index(table: dict, positions: list[int]) -> int:
    index = 0
    for control, position in zip(table["controls"], positions, strict=True):
        index = index * len(control["texts"]) + position
    return index


def _press(page, root, control: dict, how: str) -> None:
    """Move one control by a key press, or by a tap on a phone."""
    element = root.locator(f'[data-control="{control["name"]}"]')
    last = len(control["texts"]) - 1
    if control["kind"] == "checkbox":
        element.focus()
        page.keyboard.press("Space") if how == "key" else element.tap()
        return
    at = int(element.input_value())
    if how == "tap" and control["kind"] == "range":
        box = element.bounding_box()
        x = box["x"] + (2 if at == last else box["width"] - 2)  # the far end
        page.touchscreen.tap(x, box["y"] + box["height"] / 2)
        return
    element.focus()
    if control["kind"] == "range":
        page.keyboard.press("ArrowLeft" if at == last else "ArrowRight")
    else:  # a select: the arrow keys choose the next option, and it is kept
        page.keyboard.press("ArrowUp" if at == last else "ArrowDown")


def _fits(page, root, viewport: tuple[int, int], where: str) -> None:
    width = viewport[0]
    boxes = root.locator("input, select, label, img.rlcourse-live-figure")
    for index in range(boxes.count()):
        box = boxes.nth(index).bounding_box()
        assert box is not None and box["width"] > 0, f"{where}: a hidden control"
        assert box["x"] >= 0 and box["x"] + box["width"] <= width + 0.5, (
            f"{where}: {boxes.nth(index).evaluate('e => e.outerHTML')[:120]} "
            f"spans {box['x']:.0f} to {box['x'] + box['width']:.0f} px of {width}"
        )
    figure = root.locator("img.rlcourse-live-figure").bounding_box()
    outer = root.bounding_box()
    assert figure["width"] <= outer["width"] + 0.5, where
    assert figure["height"] > 0.3 * figure["width"], f"{where}: the figure is squashed"
    for control in root.locator("input[type=range], select").all():
        box = control.bounding_box()
        assert box["height"] >= 24 and box["width"] >= 44, (
            f"{where}: a control too small to use: {box}"
        )


def _move(page, root, table: dict, control: dict, how: str, where: str) -> dict:
    """Move ``control`` once; check the page shows that setting; return its timing.

    Returns:
        ``{"ms", "changed"}``: the press to the new figure on screen, and
        whether the figure is another file (settings may share a figure).
    """
    before, old_src = _positions(root, table)
    page.evaluate(_TIME_NEXT_SETTING, root.element_handle())
    _press(page, root, control, how)
    page.wait_for_function("window.__next !== null", timeout=10_000)
    shown = page.evaluate("window.__next")
    after, _ = _positions(root, table)
    assert after != before, f"{where}: {how} did not move {control['name']}"
    expected = _index(table, after)
    png, summary, alt = table["settings"][expected]
    assert shown["setting"] == expected, (where, shown, expected)
    assert shown["src"] == f"{table['folder']}/{png}", where
    assert (shown["alt"], shown["summary"]) == (alt, summary), where
    if control["kind"] == "range":
        position = after[table["controls"].index(control)]
        spoken, written = root.evaluate(_RANGE_TEXTS, control["name"])
        assert spoken == control["texts"][position], where  # aria-valuetext
        assert written == control["texts"][position], where  # its <output>
    return {"ms": shown["ms"], "changed": shown["src"] != old_src}


@pytest.mark.parametrize("viewport", sorted(VIEWPORTS))
@pytest.mark.parametrize("name", EXPLORER_PAGES)
def test_live_explorer_answers_each_key(site_url, browser, name, viewport):
    size = VIEWPORTS[viewport]
    phone = viewport == "phone"
    context = browser.new_context(
        viewport={"width": size[0], "height": size[1]},
        has_touch=phone,
        is_mobile=phone,
        device_scale_factor=2 if phone else 1,
    )
    page = context.new_page()
    sockets: list[str] = []
    page.on("websocket", lambda socket: sockets.append(socket.url))
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    timings: list[float] = []
    try:
        page.goto(f"{site_url}/{name}.html", wait_until="networkidle")
        page.wait_for_load_state("load")  # networkidle can come first
        explorers = page.locator(".rlcourse-live-explorer")
        assert explorers.count() == explorers_built(name)
        for number in range(explorers.count()):
            root = explorers.nth(number)
            where = f"{name} explorer {number} ({viewport})"
            root.scroll_into_view_if_needed()
            _fits(page, root, size, where)
            shot = SCREENSHOTS / f"site-{name}-{number}-{viewport}.png"
            root.screenshot(path=str(shot))
            table = _table(root)
            changed = 0
            for control in table["controls"]:
                if control["kind"] == "fixed":
                    continue
                label = root.locator(f'label[for$="-{control["name"]}"]')
                assert label.inner_text().strip(), f"{where}: {control['name']}"
                for how in ["key", "tap"] if phone else ["key"]:
                    tried = []
                    for _ in range(ATTEMPTS):
                        moved = _move(page, root, table, control, how, where)
                        tried.append(moved["ms"])
                        changed += moved["changed"]
                        if moved["ms"] <= KEY_BUDGET_MS:
                            break
                    timings += tried
                    assert min(tried) <= KEY_BUDGET_MS, (
                        f"{where}: {control['name']} by {how}: the figure came "
                        f"{', '.join(f'{ms:.0f}' for ms in tried)} ms after each "
                        f"press (budget {KEY_BUDGET_MS} ms)"
                    )
            assert changed, f"{where}: no press changed the figure"
            root.screenshot(path=str(shot.with_name(shot.stem + "-moved.png")))
        assert not sockets, f"{name} opened websockets: {sockets}"
    finally:
        context.close()
    over = sum(ms > KEY_BUDGET_MS for ms in timings)
    print(
        f"\n{name} ({viewport}): {len(timings)} presses, median "
        f"{sorted(timings)[len(timings) // 2]:.0f} ms, slowest {max(timings):.0f} "
        f"ms, {over} over {KEY_BUDGET_MS} ms (tried again)"
    )


#: Desktop widths at which every display equation must fit its column; on a
#: phone a wide one scrolls, reachable by keyboard (a tab stop).
EQUATION_WIDTHS = (1400, 1280)


@pytest.mark.parametrize("name", [p.stem for p in NOTEBOOKS])
def test_display_equations_fit_on_a_desktop_and_scroll_on_a_phone(
    site_url, browser, name
):
    measured = """() => [...document.querySelectorAll('mjx-container[display="true"]')]
        .map((m) => ({over: m.scrollWidth - m.clientWidth, tab: m.tabIndex,
                      text: m.textContent.slice(0, 60)}))"""
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    page = context.new_page()
    try:
        page.goto(f"{site_url}/{name}.html", wait_until="networkidle")
        page.wait_for_load_state("load")  # networkidle can come first
        for width in (*EQUATION_WIDTHS, 390):
            page.set_viewport_size({"width": width, "height": 900})
            page.wait_for_timeout(600)  # the page's resize handler waits 300 ms
            for math in page.evaluate(measured):
                if width in EQUATION_WIDTHS:
                    assert math["over"] <= 0, (
                        f"{name} at {width} px: a display equation is cut off by "
                        f"{math['over']} px: {math['text']}"
                    )
                else:
                    assert math["over"] <= 0 or math["tab"] == 0, (name, math)
    finally:
        context.close()


@pytest.mark.parametrize("name", PAGES)
def test_page_loads_within_budget(site_url, browser, name):
    took = []
    for _ in range(ATTEMPTS):
        context = browser.new_context(viewport={"width": 1280, "height": 900})
        try:
            page = context.new_page()
            page.goto(f"{site_url}/{name}.html", wait_until="load")
            took.append(
                page.evaluate(
                    "performance.getEntriesByType('navigation')[0].loadEventEnd"
                )
            )
        finally:
            context.close()
        if took[-1] <= LOAD_BUDGET_MS:
            break
    print(f"\n{name}.html: loaded in {', '.join(f'{ms:.0f}' for ms in took)} ms")
    assert 0 < min(took) <= LOAD_BUDGET_MS, (
        f"{name}.html: loaded in {', '.join(f'{ms:.0f}' for ms in took)} ms "
        f"(budget {LOAD_BUDGET_MS} ms)"
    )


@pytest.mark.parametrize("name", PAGES)
def test_equations_are_typeset_when_the_site_is_built(site_url, browser, name):
    # site/typeset.js: SVG in the page, its MathML for screen readers, no TeX
    # left for a browser to typeset and no MathJax script.
    found = """() => {
        const math = [...document.querySelectorAll('.math')];
        const used = [...document.querySelectorAll('mjx-container use')]
            .map((u) => u.getAttribute('xlink:href') || u.getAttribute('href'));
        return {
            math: math.length,
            typeset: math.filter((m) => m.querySelector(
                ':scope > mjx-container > svg[role=img]')
                && m.querySelector('mjx-assistive-mml > math')).length,
            tex: math.filter((m) => /\\\\[(\\[]/.test(m.textContent)).length,
            missing: used.filter((id) => !document.querySelector(id)).length,
            glyphs: used.length,
            scripts: [...document.scripts].filter((s) => /mathjax/i.test(s.src)
                || /window\\.MathJax/.test(s.textContent)).length,
        };
    }"""
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    try:
        page = context.new_page()
        page.goto(f"{site_url}/{name}.html", wait_until="load")
        seen = page.evaluate(found)
    finally:
        context.close()
    assert seen["math"] > 0, f"{name}.html has no equation"
    assert seen["typeset"] == seen["math"], seen
    assert seen["tex"] == 0 and seen["scripts"] == 0, seen
    assert seen["glyphs"] > 0 and seen["missing"] == 0, seen
