"""Every notebook, as a student sees it: JupyterLab in a real (headless) browser.

nbval proves that the kernel side runs; this test looks at the page. For each
notebook in ``notebooks/`` it restarts the kernel and runs all cells through
JupyterLab's own menu, then asserts that

* no output area shows a traceback, an error or "Error displaying widget";
* axe-core's WCAG 2 A and AA rules find no serious or critical violation in
  the course's content (``tests/browser/axe.py``: the scan runs on this page,
  after the run and before any slider moves, so one run of the notebook
  serves both; every violation is printed and kept in ``artifacts/axe/``);
* every explorer renders its alpha slider, its gamma slider and its bins
  control where the explorer has them;
* moving a slider in each explorer (typed into its readout, as a student
  would) retrains and redraws: the explorer's figure changes;

and saves a full-page screenshot to ``artifacts/screenshots/NN_name.png``
(plus ``NN_name-explorerK.png`` of each explorer after its slider moved).
One page serves every notebook in turn: JupyterLab loads once, and each
notebook is opened from File > Open from Path and closed unsaved.

It runs only with ``RLCOURSE_BROWSER_TEST=1`` (``.ci/run`` sets it). Then it
fails, rather than skips, when Chromium or the ``playwright`` package is
missing. The browser is Debian's ``chromium`` (``apt-get install chromium``),
driven by the Python ``playwright`` package through ``executable_path``;
``playwright install`` is never needed. The JupyterLab server (``lab.py``,
one for the session, started by ``conftest.py``'s ``jupyterlab`` fixture)
holds copies of the notebooks in a temporary directory, so that nothing it
saves can touch the repository.

With ``RLCOURSE_BROWSER_STUDENT=1`` (``.ci/run`` sets it) the server holds
the *student copies* (``rlcourse.teaching.student``) instead, and the test also asserts
that every exercise check prints its "not written yet" line. That one run then
does the work of ``tests/test_student.py``'s execution of the copies, which
skips, so CI does not run every notebook twice for the same checks; nbval runs
the instructor's notebooks, solutions included. With ``RLCOURSE_EXECUTED_DIR``
as well (``.ci/run`` sets it), each copy, once run and scanned and before any
slider moves, is saved with its widgets' state into that folder, beside what
its kernel says of its explorers (``NN_name.capture.json``, from
``site/explorer_grid.py``'s capture): ``site/build.py --executed`` builds
the course site from them instead of running every notebook again.

Environment variables: ``RLCOURSE_CHROMIUM`` (default ``/usr/bin/chromium``),
``RLCOURSE_EXECUTED_DIR`` (where the executed student copies go),
``RLCOURSE_BROWSER_NOTEBOOKS`` (another folder of notebooks, for development),
``RLCOURSE_BROWSER_STUDENT`` (serve the student copies),
``RLCOURSE_AXE_NOTEBOOKS`` (scan only these, a comma-separated list of names).
"""

from __future__ import annotations

import ast
import json
import os
import re
import sys
import time
from pathlib import Path

import pytest

from tests.browser import axe, lab
from tests.browser.lab import (
    LAB_SETTINGS,  # noqa: F401 - tests/test_hub.py's
    ROOT,
    STUDENT,
    notebooks,
)
from tests.browser.lab import shut_down_kernels as _shut_down_kernels

SITE = ROOT / "site"

SCREENSHOTS = ROOT / "artifacts" / "screenshots"
ENABLED = os.environ.get("RLCOURSE_BROWSER_TEST") == "1"
NOT_WRITTEN = "is not written yet"
EXECUTED = os.environ.get("RLCOURSE_EXECUTED_DIR")
RUN_ALL_TIMEOUT_S = 300
REDRAW_TIMEOUT_S = 90
#: axe's scroll-through of one notebook, at most (about 12 s on the 2-core
#: machine for the longest, 02).
AXE_TIMEOUT_S = 120

pytestmark = pytest.mark.skipif(
    not ENABLED,
    reason="browser test: set RLCOURSE_BROWSER_TEST=1 (needs Debian's chromium "
    "and the playwright package; .ci/run installs both)",
)

ERROR_LINE = re.compile(r"^\s*\w*(Error|Exception)\b.*", re.MULTILINE)
# A widget displayed as a cell output: its view is the output's direct child.
WIDGET_VIEW = ".jp-Notebook .jp-OutputArea-output > .jupyter-widgets"


def _explorer_cells(notebook: Path) -> list[dict]:
    """The explorer calls in a notebook's code: which controls each one has.

    Returns one dict per ``explorer(...)`` call, with ``"bins"`` True when the
    call's controls include bins (the default does) and its environment has a
    continuous observation space (bins only apply there), and ``"gamma"`` True
    when they include gamma (notebook 08's are alpha and the planning steps).
    """
    found = []
    data = json.loads(notebook.read_text(encoding="utf-8"))
    for cell in data["cells"]:
        if cell["cell_type"] != "code":
            continue
        source = "".join(cell["source"])
        lines = [
            line for line in source.splitlines() if not line.lstrip().startswith("%")
        ]
        try:
            tree = ast.parse("\n".join(lines))
        except SyntaxError:
            continue
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            name = getattr(node.func, "attr", getattr(node.func, "id", None))
            if name != "explorer":
                continue
            controls = ("alpha", "gamma", "bins")
            for keyword in node.keywords:
                if keyword.arg == "controls":
                    try:
                        controls = tuple(ast.literal_eval(keyword.value))
                    except ValueError:
                        pass
            env_id = None
            if node.args and isinstance(node.args[0], ast.Constant):
                env_id = node.args[0].value
            found.append(
                {
                    "env_id": env_id,
                    "bins": "bins" in controls and _is_box(env_id),
                    "gamma": "gamma" in controls,
                }
            )
    return found


def _is_box(env_id: str | None) -> bool:
    if env_id is None:
        return True
    import gymnasium as gym

    env = gym.make(env_id)
    try:
        return isinstance(env.observation_space, gym.spaces.Box)
    finally:
        env.close()


def _accept_dialogs(page, timeout_ms: int = 1500) -> None:
    """Accept any JupyterLab dialog (kernel choice, restart confirmation)."""
    dialog = page.locator(".jp-Dialog")
    try:
        dialog.first.wait_for(state="visible", timeout=timeout_ms)
    except Exception:
        return
    page.locator(".jp-Dialog .jp-Dialog-button.jp-mod-accept").first.click()
    dialog.first.wait_for(state="detached", timeout=10_000)


def _load_lab(page, url: str) -> None:
    """JupyterLab, afresh (``?reset``: no tab of an earlier run reopens)."""
    page.goto(f"{url}/lab?reset")
    page.locator(".jp-Launcher").first.wait_for(timeout=60_000)


def _menu(page, menu: str, item: str) -> None:
    """Click ``item`` (the start of its label) in the menu bar's ``menu``."""
    page.locator(".lm-MenuBar-itemLabel", has_text=re.compile(f"^{menu}$")).click()
    page.locator(".lm-Menu-itemLabel", has_text=re.compile(f"^{item}")).click()


def _open(page, notebook: Path) -> None:
    """Open a notebook of the server's ``notebooks/`` from File > Open from Path."""
    _menu(page, "File", "Open from Path")
    dialog = page.locator(".jp-Dialog")
    dialog.locator("input").fill(f"notebooks/{notebook.name}")
    dialog.locator(".jp-Dialog-button.jp-mod-accept").click()
    page.locator(".jp-Notebook .jp-Cell").first.wait_for(timeout=60_000)


def _close_all(page, url: str) -> None:
    """Close every tab without saving; on any trouble, load JupyterLab afresh."""
    try:
        page.keyboard.press("Escape")
        _menu(page, "File", "Close All Tabs")
        page.wait_for_function(  # closed, or "Save your work?" asked
            """() => !document.querySelector('.jp-Notebook')
                || !!document.querySelector('.jp-Dialog')""",
            timeout=10_000,
        )
        discard = page.locator(".jp-Dialog .jp-Dialog-button.jp-mod-warn")
        if discard.count():
            discard.first.click()
        page.wait_for_function(
            "() => !document.querySelector('.jp-Notebook')", timeout=10_000
        )
    except Exception:
        _load_lab(page, url)


def _keep_executed(page, url: str, notebook: Path, folder: Path) -> None:
    """Save the notebook just run, with its widgets' state, into ``folder``,
    beside what its kernel says of its explorers (``NAME.capture.json``).

    The capture runs in the notebook's own kernel through a second client
    (its output never reaches the page); each file is written whole, the
    capture last, so that a reader that sees the capture sees both.
    """
    import shutil

    from jupyter_client import BlockingKernelClient

    sys.path.insert(0, str(SITE))
    try:
        import explorer_grid
    finally:
        sys.path.remove(str(SITE))
    sessions = page.evaluate("async () => (await fetch('/api/sessions')).json()")
    kernel = next(
        s["kernel"]["id"] for s in sessions if s["path"].endswith(notebook.name)
    )
    client = BlockingKernelClient(
        connection_file=str(lab.FOLDERS[url] / "runtime" / f"kernel-{kernel}.json")
    )
    client.load_connection_file()
    client.start_channels()
    outputs: list[dict] = []

    def keep(message: dict) -> None:
        if message["msg_type"] == "stream":
            outputs.append(message["content"])

    try:
        client.execute_interactive(
            explorer_grid.CAPTURE_SOURCE, output_hook=keep, timeout=120
        )
    finally:
        client.stop_channels()
    described = explorer_grid.read_captured(outputs)
    page.keyboard.press("Escape")  # command mode, then File > Save
    page.keyboard.press("Control+s")
    page.wait_for_function(
        "() => !document.querySelector('.lm-DockPanel-tabBar .jp-mod-dirty')",
        timeout=60_000,
    )
    folder.mkdir(parents=True, exist_ok=True)
    saved = lab.FOLDERS[url] / "root" / "notebooks" / notebook.name
    shutil.copyfile(saved, folder / f".{notebook.name}.part")
    os.replace(folder / f".{notebook.name}.part", folder / notebook.name)
    capture = folder / f"{notebook.stem}.capture.json"
    (folder / f".{capture.name}.part").write_text(json.dumps(described))
    os.replace(folder / f".{capture.name}.part", capture)


@pytest.fixture(scope="module")
def lab_page(jupyterlab, browser):
    """One JupyterLab page for every notebook of this module: the app loads once."""
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    page = context.new_page()
    _load_lab(page, jupyterlab)
    try:
        yield page
    finally:
        context.close()


def _must_run(data: dict) -> list[int]:
    """The code cells whose input prompt must show a run: not empty, not folded.

    A cell whose source is folded (``jupyter.source_hidden``, 06's
    ``value_within``) shows no input prompt to read; Run All runs in order, so
    a later cell's prompt says that it ran.
    """
    return [
        index
        for index, cell in enumerate(data["cells"])
        if cell["cell_type"] == "code"
        and "".join(cell["source"]).strip()
        and not cell.get("metadata", {}).get("jupyter", {}).get("source_hidden")
    ]


def _wait_until_run(page, must_run: list[int], timeout_s: float) -> None:
    """Wait until the kernel is idle and every non-empty code cell has run."""
    page.wait_for_function(
        """(mustRun) => {
            const status = document.querySelector('#jp-main-statusbar');
            if (!status || !status.textContent.includes('| Idle')) return false;
            const cells = document.querySelectorAll('.jp-Notebook .jp-Cell');
            const prompts = [
                ...document.querySelectorAll('.jp-Notebook .jp-InputPrompt')];
            if (prompts.some(p => p.textContent.includes('[*]'))) return false;
            // Run All stops at an error: then the later cells never run.
            const failed = [...document.querySelectorAll(
                '.jp-Notebook .jp-OutputArea-output')]
                .some(o => o.textContent.includes('Traceback'));
            if (failed) return true;
            for (const index of mustRun) {
                const cell = cells[index];
                const prompt = cell && cell.querySelector('.jp-InputPrompt');
                if (!prompt || !/\\[\\d+\\]/.test(prompt.textContent)) return false;
            }
            return true;
        }""",
        arg=must_run,
        timeout=timeout_s * 1000,
        polling=500,
    )


def _wait_idle(page, timeout_s: float = 60) -> None:
    page.wait_for_function(
        """() => {
            const s = document.querySelector('#jp-main-statusbar');
            return s && s.textContent.includes('| Idle');
        }""",
        timeout=timeout_s * 1000,
        polling=250,
    )


def _errors_on_page(page) -> list[str]:
    """Texts of output areas that show an error."""
    problems = []
    outputs = page.locator(".jp-Notebook .jp-OutputArea-output")
    for index in range(outputs.count()):
        output = outputs.nth(index)
        text = output.inner_text()
        mime = output.get_attribute("data-mime-type") or ""
        if "Error displaying widget" in text:
            problems.append(text)
        elif "Traceback" in text:
            problems.append(text)
        elif mime == "application/vnd.jupyter.stderr" and ERROR_LINE.search(text):
            problems.append(text)
        elif re.match(r"^\s*(\w+\(children=\(|\w*Slider\(|Output\()", text):
            problems.append("a widget printed as text (no widget front end?): " + text)
    return [problem[:2000] for problem in problems]


def _explorers(page):
    """The rendered explorers: the widget boxes the package marks as explorers."""
    roots = page.locator(".rlcourse-explorer")
    return [roots.nth(i) for i in range(roots.count())]


def _control_labels(explorer) -> list[str]:
    labels = explorer.locator(".widget-label")
    return [labels.nth(i).inner_text().strip() for i in range(labels.count())]


def _slider(explorer, name: str):
    """The control for config field ``name`` (its CSS class ``rlcourse-<name>``)."""
    return explorer.locator(f".rlcourse-{name}").first


def _figure_sources(explorer) -> list[str]:
    """The sources of the images (the matplotlib figure) the explorer shows now."""
    images = explorer.locator("img")
    return [images.nth(i).get_attribute("src") or "" for i in range(images.count())]


def _is_idle(page) -> bool:
    return "| Idle" in page.locator("#jp-main-statusbar").inner_text()


def _new_value(slider) -> str:
    """A different, valid value for a slider, formatted like its readout."""
    handle = slider.locator(".noUi-handle").first
    low = float(handle.get_attribute("aria-valuemin"))
    high = float(handle.get_attribute("aria-valuemax"))
    readout = slider.locator(".widget-readout").first.inner_text().strip()
    current = float(readout)
    decimals = len(readout.split(".")[1]) if "." in readout else 0
    for candidate in (0.5, 0.3, 0.9, (low + high) / 2, low, high):
        candidate = round(candidate, decimals)
        if low <= candidate <= high and abs(candidate - current) > 10**-decimals / 2:
            return f"{candidate:.{decimals}f}"
    raise AssertionError(f"cannot find a new value for a slider at {readout}")


def _move(slider, value: str) -> None:
    """Type a value into a slider's readout and confirm it, as a student would."""
    readout = slider.locator(".widget-readout").first
    readout.click()
    readout.press("Control+A")
    readout.type(value)
    readout.press("Enter")


def _screenshot(page, notebook: Path) -> Path:
    """A full-page screenshot of the whole notebook (the viewport made tall)."""
    height = page.evaluate(
        """() => Math.max(...[...document.querySelectorAll(
            '.jp-NotebookPanel-notebook, .jp-WindowedPanel-outer, .jp-Notebook')]
            .map(e => e.scrollHeight), 800)"""
    )
    page.set_viewport_size({"width": 1280, "height": min(int(height) + 200, 16000)})
    page.wait_for_timeout(500)
    page.evaluate(
        """() => document.querySelectorAll(
            '.jp-NotebookPanel-notebook, .jp-WindowedPanel-outer, .jp-Notebook')
            .forEach(e => { e.scrollTop = 0; })"""
    )
    page.wait_for_timeout(500)
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    path = SCREENSHOTS / f"{notebook.stem}.png"
    page.screenshot(path=str(path), full_page=True)
    return path


@pytest.mark.parametrize("notebook", notebooks(), ids=lambda path: path.stem)
@pytest.mark.timeout(RUN_ALL_TIMEOUT_S + AXE_TIMEOUT_S + 300)  # the waits fail first
def test_notebook_in_jupyterlab(jupyterlab, lab_page, capsys, notebook):
    data = json.loads(notebook.read_text(encoding="utf-8"))
    must_run = _must_run(data)
    expected = _explorer_cells(notebook)
    scanned = notebook.stem in axe.NOTEBOOKS
    violations: list[str] = []  # axe's serious and critical ones, in the course's

    page = lab_page
    page.set_viewport_size({"width": 1280, "height": 900})
    page_errors: list[str] = []

    def on_error(error) -> None:
        page_errors.append(str(error))

    page.on("pageerror", on_error)
    started = time.monotonic()
    try:
        _open(page, notebook)
        _accept_dialogs(page, timeout_ms=3000)  # "Select Kernel", if asked
        _wait_idle(page, timeout_s=60)

        page.locator(".lm-MenuBar-itemLabel", has_text=re.compile(r"^Kernel$")).click()
        page.locator(
            ".lm-Menu-itemLabel",
            has_text=re.compile(r"^Restart Kernel and Run All Cells"),
        ).click()
        _accept_dialogs(page, timeout_ms=10_000)
        try:
            _wait_until_run(page, must_run, RUN_ALL_TIMEOUT_S)
        except Exception:
            _screenshot(page, notebook)
            raise AssertionError(
                f"{notebook.name}: not every cell ran within {RUN_ALL_TIMEOUT_S} s; "
                f"errors on the page: {_errors_on_page(page)}"
            ) from None
        run_seconds = time.monotonic() - started

        errors = _errors_on_page(page)
        assert not errors, f"{notebook.name} shows errors:\n" + "\n---\n".join(errors)
        if STUDENT:
            checks = [
                cell
                for cell in data["cells"]
                if cell["cell_type"] == "code"
                and re.search(r"\bchecks\.check_\w+\(", "".join(cell["source"]))
            ]
            said = page.locator(".jp-OutputArea-output", has_text=NOT_WRITTEN).count()
            assert said >= len(checks), (
                f"student copy of {notebook.name}: {len(checks)} exercise checks but "
                f"only {said} outputs say '{NOT_WRITTEN}'"
            )
        if scanned:  # axe on the page just run, before any slider moves
            violations = _scan(page, capsys, notebook, data, started)
        if STUDENT and EXECUTED:  # the site's copy: as run, no slider moved
            _keep_executed(page, jupyterlab, notebook, Path(EXECUTED))

        explorers = _explorers(page)
        redraws: list[float] = []  # Enter in a slider's readout -> new figure shown
        assert len(explorers) >= len(expected), (
            f"{notebook.name} calls explorer() {len(expected)} times but "
            f"{len(explorers)} explorers rendered (see the screenshot)"
        )
        for number, explorer in enumerate(explorers):
            explorer.scroll_into_view_if_needed()
            labels = _control_labels(explorer)
            where = f"{notebook.name}, explorer {number + 1}"
            # Labelled in words, never by a bare config name (issue 20).
            assert not {"alpha", "gamma"} & set(labels), (where, labels)
            assert not any(label.startswith("bins[") for label in labels), labels
            wants_gamma = expected[number]["gamma"] if number < len(expected) else True
            sliders = (
                (("alpha", "α"), ("gamma", "γ")) if wants_gamma else (("alpha", "α"),)
            )
            for name, words in sliders:  # alpha always: the test moves it
                assert _slider(explorer, name).locator(".noUi-handle").count() == 1
                label = _slider(explorer, name).locator(".widget-label").inner_text()
                assert words in label, (where, name, label)
            wants_bins = expected[number]["bins"] if number < len(expected) else False
            if wants_bins:
                bins = explorer.locator('[class*="rlcourse-bins"] .widget-label')
                assert bins.count() >= 1, (where, labels)
                assert all(
                    bins.nth(i).inner_text().strip().startswith("bins")
                    for i in range(bins.count())
                ), (where, labels)

            before = _figure_sources(explorer)
            assert any(before), f"{where}: the explorer shows no figure"
            slider = _slider(explorer, "alpha")
            value = _new_value(slider)
            _move(slider, value)
            moved = time.monotonic()  # Enter pressed: the slider is "released"
            readout = slider.locator(".widget-readout").first
            # Done when the kernel is idle again and a new figure is shown (the
            # explorer may show "training..." or no figure while it works).
            deadline = time.monotonic() + REDRAW_TIMEOUT_S
            while True:
                shown = explorer.inner_text()
                assert "Traceback" not in shown, f"{where}: {shown[:2000]}"
                now = _figure_sources(explorer)
                if any(now) and now != before and _is_idle(page):
                    break
                assert time.monotonic() < deadline, (
                    f"{where}: alpha set to {value} (readout now "
                    f"{readout.inner_text()!r}) but the figure did not change within "
                    f"{REDRAW_TIMEOUT_S} s"
                )
                page.wait_for_timeout(50)
            redraws.append(time.monotonic() - moved)
            assert readout.inner_text().strip() == value, (where, value)
            SCREENSHOTS.mkdir(parents=True, exist_ok=True)
            explorer.screenshot(
                path=str(SCREENSHOTS / f"{notebook.stem}-explorer{number + 1}.png")
            )
            text = explorer.inner_text()
            assert "Traceback" not in text and "Error" not in text, (where, text[:2000])

        errors = _errors_on_page(page)
        assert not errors, f"{notebook.name} shows errors:\n" + "\n---\n".join(errors)
        print(
            f"{notebook.name}: ran in {run_seconds:.1f} s, {len(explorers)} explorers "
            f"moved (new figure on screen {', '.join(f'{s:.2f}' for s in redraws)} s "
            f"after Enter, polled every 50 ms), {time.monotonic() - started:.1f} s "
            f"in all"
        )
    finally:
        try:
            _screenshot(page, notebook)
        finally:
            _shut_down_kernels(page, jupyterlab)
            _close_all(page, jupyterlab)
            page.remove_listener("pageerror", on_error)
    assert not page_errors, f"{notebook.name}: JavaScript errors: {page_errors}"
    assert not violations, (
        f"{notebook.stem} in JupyterLab: {len(violations)} serious or critical "
        "WCAG 2 A/AA violations in the course's content:\n" + "\n".join(violations)
    )


def _scan(page, capsys, notebook: Path, data: dict, started: float) -> list[str]:
    """axe-core's WCAG 2 A/AA rules on the notebook that has just run.

    Prints and keeps every violation (``tests/browser/axe.py``) and returns
    the serious and critical ones in the course's content. The page is then
    as before the scan, but for a full-height ``<body>`` (which changes
    nothing on screen) and the editor left in command mode.
    """
    if any("explorer(" in "".join(cell["source"]) for cell in data["cells"]):
        page.locator(".rlcourse-explorer img").first.wait_for(timeout=60_000)
    page.keyboard.press("Escape")  # command mode: no cell's editor focused
    axe.tall_viewport(page)
    checked = time.monotonic()
    results = axe.run_axe(
        page,
        content=axe.LAB_CONTENT,
        chrome=axe.LAB_CHROME,
        chrome_by_rule=axe.LAB_CHROME_BY_RULE,
        scan=".jp-WindowedPanel-outer",
    )
    copy = "student copy" if STUDENT else "instructor's notebook"
    axe.report(
        capsys,
        results,
        f"JupyterLab, {notebook.stem} ({copy}; axe took "
        f"{time.monotonic() - checked:.1f} s, {time.monotonic() - started:.0f} s "
        "in all)",
        f"jupyterlab-{notebook.stem}",
    )
    page.set_viewport_size({"width": 1280, "height": 900})
    return axe.failures(results)
