"""axe-core in a page: the one scanner of the browser tests' accessibility checks.

axe-core (the npm package, ``site/package.json``, installed by ``npm ci
--prefix site``) is injected into a page and run with the rules tagged
``wcag2a`` and ``wcag2aa``, colour contrast of the syntax highlighting
included. :func:`run_axe` places every element it reports in the course's
content or around it, :func:`report` prints each violation (rule id, impact,
how many elements, where, the first targets) past pytest's capture and keeps
the results as JSON in ``artifacts/axe/``, and :func:`failures` lists the
*serious* and *critical* ones inside the course's content, which fail a test.

Two tests use it: ``tests/browser/test_jupyterlab.py`` scans each notebook on
the page it has just run in JupyterLab (one run a notebook serves both the
JupyterLab checks and the scan), and ``tests/browser/test_axe.py`` scans every
page of the built site and checks the scanner itself on a small page.

In JupyterLab the content is each cell's rendered Markdown, its code
(JupyterLab's editor with the course's code in it) and its outputs (figures,
printed results, the explorer's widgets). JupyterLab's own chrome (menus,
side bar, status bar, the cell toolbars and prompts), its code editor's
missing name and ipywidgets' unnamed slider handles (:data:`LAB_CHROME`,
:data:`LAB_CHROME_BY_RULE`) are checked and printed too, but do not fail:
environment-notes.md lists them. Colour contrast that axe cannot decide
(text on an image, an element partly covered) is "incomplete" in axe's
terms, and is printed, not failed. axe measures contrast only on what is on
screen, so in JupyterLab the viewport is made tall (:func:`tall_viewport`, up
to 16,000 px) and the notebook is scrolled through a window at a time (each
overlapping the last by 600 px), contrast checked in each window; the log
says on how many elements contrast was measured.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

AXE = ROOT / "site" / "node_modules" / "axe-core" / "axe.min.js"
TAGS = ["wcag2a", "wcag2aa"]
FAILING = ("serious", "critical")
REPORTS = ROOT / "artifacts" / "axe"
#: The notebooks scanned in JupyterLab: every course notebook, unless
#: RLCOURSE_AXE_NOTEBOOKS (a comma-separated list of names) picks some.
NOTEBOOKS = [
    name.strip()
    for name in os.environ.get(
        "RLCOURSE_AXE_NOTEBOOKS",
        ",".join(p.stem for p in sorted(ROOT.glob("notebooks/[0-9][0-9]_*.ipynb"))),
    ).split(",")
    if name.strip()
]
#: The course's content in JupyterLab: each cell of the open notebook.
LAB_CONTENT = ".jp-Notebook .jp-Cell"
#: What in a cell is JupyterLab's, not the course's, for every rule: the
#: prompts ("[3]:", and the heading's collapse button in the prompt), the cell
#: toolbar, the collapser bars, and the "¶" anchor JupyterLab adds to every
#: rendered heading (shown on hover: axe's link-in-text-block found the one
#: under the pointer in notebook 02).
LAB_CHROME = (
    ".jp-InputPrompt, .jp-OutputPrompt, .jp-cell-toolbar, .jp-Collapser, "
    ".jp-cell-menu, .jp-InternalAnchorLink"
)
#: JupyterLab's for one rule only. Its code editor (CodeMirror 6, the
#: ``.cm-content`` of each code cell) is a ``role="textbox"`` with no
#: accessible name, which no notebook can give it; the code's colour contrast
#: inside it is still the course's and still checked.
#: ipywidgets' slider (8.1.9) draws its handle as a ``role="slider"`` div of
#: noUiSlider's without an ``aria-label``; its visible label (the course's
#: words, "learning rate α") is a ``<label>`` a div cannot be named by, and no
#: widget trait reaches the handle. Listed in environment-notes.md.
#: The colours of JupyterLab's code editor are its theme's (JupyterLab
#: Light: numbers #008800 and comments #408080 on #f5f5f5, 4.25:1 and
#: 4.17:1); no notebook can change them. The code's other tokens pass, and
#: the contrast of everything else in a cell (Markdown, outputs, the
#: explorer) stays the course's.
LAB_CHROME_BY_RULE = {
    "aria-input-field-name": ".jp-InputArea-editor .cm-content, .noUi-handle",
    "color-contrast": ".jp-InputArea-editor .cm-content",
}
#: The course's content on the site: the whole page.
SITE_CONTENT = "html"


def _inject_axe(page) -> None:
    if not AXE.is_file():
        pytest.fail(
            f"RLCOURSE_BROWSER_TEST=1 but axe-core is not installed ({AXE}): "
            "npm ci --prefix site"
        )
    page.add_script_tag(path=str(AXE))


def run_axe(
    page,
    content: str,
    chrome: str = "",
    chrome_by_rule: dict | None = None,
    scan: str = "",
) -> dict:
    """axe's WCAG 2 A/AA results on the page, each element placed in or out.

    Args:
        page: a playwright page, loaded.
        content: a CSS selector: an element inside a match is the course's.
        chrome: a CSS selector of what, inside ``content``, is not the
            course's (JupyterLab's prompts, say).
        chrome_by_rule: rule id -> a CSS selector of what is not the
            course's for that rule only.
        scan: a CSS selector of a scrolling box (JupyterLab's notebook) to
            scroll through, a window at a time (600 px of overlap),
            checking colour contrast in each: axe measures contrast only on what is on
            screen, and a notebook with its figures is taller than any
            viewport.

    Returns:
        ``{"violations": [...], "incomplete": [...], "version": str,
        "contrast_checked": {"ours", "code", "all"}}``; each rule has its
        ``id``, ``impact``, ``help`` and ``nodes``, a list of ``{"target",
        "ours", "summary", "html"}``. ``contrast_checked`` counts the elements
        whose text colour contrast axe measured and passed (``code``: in
        highlighted code, JupyterLab's editor or the site's code blocks).
    """
    _inject_axe(page)
    return page.evaluate(
        """async ([tags, content, chrome, byRule, scan]) => {
            const options = {runOnly: {type: 'tag', values: tags}, elementRef: true};
            // With a scroll box, contrast is measured window by window below.
            if (scan) options.rules = {'color-contrast': {enabled: false}};
            const results = await axe.run(document, options);
            const inScan = (element) => !!scan && !!element && !!element.closest(scan);
            if (scan) {  // contrast again, window by window, each one on screen
                const box = document.querySelector(scan);
                const found = {violations: new Map(), passes: new Map(),
                               incomplete: new Map()};
                const only = {runOnly: {type: 'rule', values: ['color-contrast']},
                              elementRef: true};
                // Windows overlap by 600 px: a line of text cut by one
                // window's edge is whole in the next.
                const step = Math.max(200, box.clientHeight - 600);
                for (let top = 0; ; top += step) {
                    box.scrollTop = top;
                    await new Promise((done) => setTimeout(done, 300));
                    const partial = await axe.run(document, only);
                    for (const kind of Object.keys(found)) {
                        for (const rule of partial[kind]) {
                            for (const node of rule.nodes) {
                                found[kind].set(node.element, [rule, node]);
                            }
                        }
                    }
                    if (top + box.clientHeight >= box.scrollHeight) break;
                }
                // Seen in several windows: a violation once is one; else a pass.
                for (const element of found.violations.keys()) {
                    found.passes.delete(element);
                    found.incomplete.delete(element);
                }
                for (const element of found.passes.keys()) {
                    found.incomplete.delete(element);
                }
                for (const kind of Object.keys(found)) {
                    results[kind] = results[kind].filter(
                        (r) => r.id !== 'color-contrast');
                    const pairs = [...found[kind].values()];
                    if (pairs.length) {
                        results[kind].push({...pairs[0][0],
                                            nodes: pairs.map(([, node]) => node)});
                    }
                }
            }
            const ours = (element, rule) => !!element && !!element.closest(content)
                && !(chrome && element.closest(chrome))
                && !(byRule[rule] && element.closest(byRule[rule]));
            const keep = (rules) => rules.filter((rule) => rule.nodes.length)
                .map((rule) => ({
                    id: rule.id, impact: rule.impact, help: rule.help,
                    nodes: rule.nodes.map((node) => ({
                        target: node.target.map(String).join(' >> '),
                        ours: ours(node.element, rule.id),
                        summary: (node.failureSummary || '').slice(0, 300),
                        html: (node.html || '').slice(0, 200),
                    })),
                }));
            const contrast = results.passes.find((r) => r.id === 'color-contrast');
            const passed = contrast ? contrast.nodes : [];
            return {violations: keep(results.violations),
                    incomplete: keep(results.incomplete),
                    contrast_checked: {
                        ours: passed.filter((n) => ours(n.element, 'color-contrast'))
                            .length,
                        all: passed.length,
                        code: passed.filter((n) => n.element && n.element.closest(
                            '.cm-content, .highlight')).length},
                    version: axe.version};
        }""",
        [TAGS, content, chrome, chrome_by_rule or {}, scan],
    )


def _lines(results: dict, where: str) -> list[str]:
    """One line per rule and place (the course's or around it), then targets."""
    checked = results["contrast_checked"]
    lines = [
        f"axe-core {results['version']} on {where}: colour contrast passed on "
        f"{checked['ours']} elements of the course's content ({checked['code']} "
        f"in highlighted code; {checked['all']} on the page)"
    ]
    for kind in ("violations", "incomplete"):
        for rule in results[kind]:
            for ours in (True, False):
                nodes = [node for node in rule["nodes"] if node["ours"] == ours]
                if not nodes:
                    continue
                place = "course content" if ours else "not the course's (not failed)"
                targets = "; ".join(node["target"] for node in nodes[:3])
                more = f" (+{len(nodes) - 3} more)" if len(nodes) > 3 else ""
                lines.append(
                    f"  {kind[:-1] if kind == 'violations' else kind}: {rule['id']} "
                    f"[{rule['impact']}] x{len(nodes)} in {place}: {targets}{more}"
                )
    if len(lines) == 1:
        lines.append("  no violations")
    return lines


def failures(results: dict) -> list[str]:
    """The serious and critical violations inside the course's content."""
    found = []
    for rule in results["violations"]:
        if rule["impact"] not in FAILING:
            continue
        for node in rule["nodes"]:
            if node["ours"]:
                found.append(
                    f"{rule['id']} [{rule['impact']}] {rule['help']}: "
                    f"{node['target']}\n    {node['html']}\n    {node['summary']}"
                )
    return found


def report(capsys, results: dict, where: str, name: str) -> None:
    """Print the results past pytest's capture (CI's log), and keep them as JSON."""
    with capsys.disabled():
        print("\n" + "\n".join(_lines(results, where)))
    REPORTS.mkdir(parents=True, exist_ok=True)
    (REPORTS / f"{name}.json").write_text(json.dumps(results, indent=1))


def tall_viewport(page) -> None:
    """Make the viewport as tall as the notebook, so every cell is on screen."""
    height = page.evaluate(
        """() => Math.max(...[...document.querySelectorAll(
            '.jp-NotebookPanel-notebook, .jp-WindowedPanel-outer, .jp-Notebook')]
            .map(e => e.scrollHeight), 900)"""
    )
    page.set_viewport_size({"width": 1280, "height": min(int(height) + 200, 16000)})
    # JupyterLab's shell is positioned absolutely in a <body> of height 0 with
    # overflow: hidden, which axe takes to clip every cell: then it measures
    # no text's contrast at all. A full-height body changes nothing on screen.
    page.add_style_tag(content="html, body { height: 100%; }")
    page.wait_for_timeout(500)
