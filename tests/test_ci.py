"""CI runs what the README tells a new user to run; the hosted set-ups are sound."""

from __future__ import annotations

import ast
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def readme_commands() -> list[str]:
    """The README's one-line set-up commands (those that create .venv)."""
    readme = ROOT / "README.md"
    if not readme.exists():
        pytest.skip("README.md is not written yet")
    return [
        line.strip()
        for line in readme.read_text(encoding="utf-8").splitlines()
        if line.strip().startswith("python3 -m venv .venv")
    ]


def test_readme_has_the_three_quick_start_commands():
    student, *others = readme_commands()
    # A student's comes first and opens the student copies, not the solutions.
    assert student.endswith(" && .venv/bin/jupyter lab student/"), student
    assert "notebooks/" not in student.replace(
        "rlcourse.teaching.student notebooks ", ""
    )
    assert any(command.endswith("-m pytest") for command in others)
    # The instructors' opens the notebooks with the solutions.
    assert any(command.endswith("jupyter lab notebooks/") for command in others)


def _students_copy_command() -> tuple[str, str, str]:
    """The student's command: (source, destination, the folder JupyterLab opens)."""
    student = readme_commands()[0]
    command = r"\.venv/bin/python -m rlcourse\.teaching\.student (\S+) (\S+) && "
    copy = re.search(command, student)
    opened = re.search(r"\.venv/bin/jupyter lab (\S+)$", student)
    assert copy and opened, student
    return copy[1], copy[2], opened[1]


def test_the_students_command_opens_the_copies_it_writes():
    source, destination, opened = _students_copy_command()
    assert (ROOT / source).resolve() == ROOT / "notebooks"
    assert opened.rstrip("/") == destination
    # A student's work is not committed by mistake.
    ignored = (ROOT / ".gitignore").read_text(encoding="utf-8").splitlines()
    assert f"/{destination}/" in ignored
    # And the README says how to open them again.
    lines = ROOT.joinpath("README.md").read_text(encoding="utf-8").splitlines()
    assert f".venv/bin/jupyter lab {opened}" in lines


def test_running_the_students_command_again_keeps_their_work(tmp_path):
    """The README says: the copy step never overwrites an edited copy, and stops."""
    source, destination, _ = _students_copy_command()
    command = [sys.executable, "-m", "rlcourse.teaching.student", str(ROOT / source)]
    copies = tmp_path / destination
    first = subprocess.run([*command, str(copies)], capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    again = subprocess.run([*command, str(copies)], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr  # nothing edited: written again
    edited = copies / NOTEBOOKS[0].name
    work = json.loads(edited.read_text(encoding="utf-8"))
    work["cells"][-1]["source"] = ["my own work"]
    edited.write_text(json.dumps(work), encoding="utf-8")
    before = edited.read_bytes()
    third = subprocess.run([*command, str(copies)], capture_output=True, text=True)
    assert third.returncode != 0  # so `&& jupyter lab` does not run
    assert edited.name in third.stderr
    assert edited.read_bytes() == before


def test_readme_commands_install_the_pinned_versions():
    for command in readme_commands():
        assert "-c constraints.txt" in command, command


def test_readme_commands_install_jupyterlab_through_the_lab_extra():
    # JupyterLab is not a dependency of the package, so the README's commands
    # (which open it, and run the browser test in CI) must ask for [lab].
    for command in readme_commands():
        assert '-e ".[lab,test]"' in command, command


def _project() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))[
        "project"
    ]


# Import names that differ from their distribution's name on PyPI.
DISTRIBUTION_OF = {"PIL": "pillow", "IPython": "ipython"}


def third_party_imports() -> dict[str, str]:
    """{top-level module: first file importing it} for rlcourse's non-stdlib imports."""
    found: dict[str, str] = {}
    for path in sorted((ROOT / "rlcourse").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top != "rlcourse" and top not in sys.stdlib_module_names:
                    found.setdefault(top, str(path.relative_to(ROOT)))
    return found


def test_dependencies_are_what_the_package_imports():
    declared = {
        canonicalize_name(Requirement(line).name) for line in _project()["dependencies"]
    }
    imported = {
        canonicalize_name(DISTRIBUTION_OF.get(module, module)): where
        for module, where in third_party_imports().items()
    }
    missing = {name: where for name, where in imported.items() if name not in declared}
    unused = sorted(declared - set(imported))
    assert not missing, f"imported by rlcourse but not in dependencies: {missing}"
    assert not unused, (
        f"in [project].dependencies but never imported by rlcourse: {unused}; "
        "what only the course's users need belongs in an extra such as [lab]"
    )


def test_jupyterlab_is_an_extra_not_a_dependency():
    project = _project()
    names = {
        canonicalize_name(Requirement(line).name) for line in project["dependencies"]
    }
    assert "jupyterlab" not in names
    lab = project["optional-dependencies"]["lab"]
    assert any(Requirement(line).name == "jupyterlab" for line in lab)


def test_ci_installs_the_lowest_direct_versions_and_runs_notebooks():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    lines = [line.strip() for line in ci.splitlines()]
    install = [line for line in lines if "--resolution lowest-direct" in line]
    assert install and all(".venv-lowest" in line for line in install), install
    # The README's selection at the floors: every test path pyproject.toml
    # names (the notebooks among them), less the slow tests.
    runs = [line for line in lines if ".venv-lowest/bin/python -m pytest" in line]
    assert runs, "the floors run no tests"
    assert any(line.endswith('-m "not slow" || code=$?') for line in runs), runs
    options = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert "notebooks" in options["tool"]["pytest"]["ini_options"]["testpaths"]


def _collected(*args: str) -> tuple[list[str], str]:
    """pytest's selection from ROOT with ARGS: (the test ids, the summary line)."""
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={k: v for k, v in os.environ.items() if k != "PYTEST_ADDOPTS"},
    )
    # 5: every test deselected.
    assert done.returncode in (0, 5), done.stdout[-2000:] + done.stderr[-2000:]
    lines = done.stdout.splitlines()
    return [line for line in lines if "::" in line], lines[-1]


def test_the_readme_command_runs_the_notebooks_and_ci_the_slow_tests():
    """pytest's default selection leaves out the slow tests, not the notebooks:
    the README's command runs every notebook; .ci/run runs the slow ones."""
    notebook = "notebooks/01_agent_environment_loop.ipynb"
    slow = "tests/test_presets.py::test_the_mountaincar_preset_on_32_fresh_seeds"
    ids, summary = _collected(notebook, slow)
    assert any(i.startswith(notebook + "::") for i in ids), ids
    assert slow not in ids and "1 deselected" in summary, summary
    # The quick loop's marker: the root conftest marks every notebook cell.
    import conftest

    class Item:
        def __init__(self, path: str):
            self.path, self.nodeid, self.marks = ROOT / path, f"{path}::x", []

        def add_marker(self, mark):
            self.marks.append(mark.name)

    # ... and runs the long scopes first: the browser pass, then the notebooks.
    paths = ["tests/test_ci.py", notebook, "tests/browser/test_axe.py"]
    items = [Item(path) for path in paths]
    conftest.pytest_collection_modifyitems(None, items)
    assert [item.path.relative_to(ROOT).as_posix() for item in items] == paths[::-1]
    assert [item.marks for item in items] == [[], ["notebook"], []]
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert any(".venv/bin/python -m pytest -m slow" in line for line in ci), ci


def test_a_notebook_and_the_browser_pass_each_stay_on_one_worker():
    """pytest-xdist hands a worker a whole scope: a notebook's cells share one
    kernel, and tests/browser/ shares one JupyterLab."""
    import conftest

    scopes = [
        conftest.scope_of(nodeid)
        for nodeid in (
            "notebooks/01_agent_environment_loop.ipynb::Cell 0",
            "notebooks/01_agent_environment_loop.ipynb::Cell 7",
            "notebooks/02_q_learning_update.ipynb::Cell 0",
            "tests/browser/test_jupyterlab.py::test_notebook_in_jupyterlab[01]",
            "tests/browser/test_axe.py::test_site_page_has_no_serious_violation",
            "tests/test_ci.py::test_a",
            "tests/test_ci.py::test_b[x::y]",
        )
    ]
    one, again, two, lab, axe, ci, ci_again = scopes
    assert one == again == "notebooks/01_agent_environment_loop.ipynb" != two
    assert lab == axe == "tests/browser/"
    assert ci == ci_again == "tests/test_ci.py"
    options = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert "-n auto" in options["tool"]["pytest"]["ini_options"]["addopts"]


def test_ci_runs_the_readme_test_command_verbatim():
    test_commands = [c for c in readme_commands() if c.endswith("-m pytest")]
    assert len(test_commands) == 1, test_commands
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    run_lines = [line.strip() for line in ci.splitlines()]
    assert any(line.startswith(test_commands[0]) for line in run_lines), (
        f".ci/run does not run the README's test command {test_commands[0]!r}"
    )


def test_ci_enables_the_browser_test_and_uses_system_chromium():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "set -euo pipefail" in ci
    assert "export RLCOURSE_BROWSER_TEST=1" in ci
    assert "apt-get install -y --no-install-recommends chromium" in ci
    assert "playwright install" not in ci.replace("`playwright install`", "")


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash, as .ci/run does")
def test_ci_stops_its_background_steps_and_removes_its_scratch_folder(tmp_path):
    """.ci/run's exit trap, run for real: a background step still running is
    stopped, the scratch folder goes, and the script's exit status stays."""
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    cleanup = re.search(r"^stop_and_clean\(\) \{\n.*?^\}\n", ci, re.S | re.M)
    assert cleanup and "trap stop_and_clean EXIT" in ci
    work = tmp_path / "rlcourse-ci.test"
    (work / "venv-site").mkdir(parents=True)
    script = (
        "set -euo pipefail\n"
        f"work={str(work)!r}\nbackground=()\n{cleanup.group(0)}"
        "trap stop_and_clean EXIT\n"
        'sleep 300 & background+=("$!")\n'
        'echo "$!"\nexit 3\n'
    )
    done = subprocess.run(
        ["bash", "-c", script], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 3, done.stderr
    assert not work.exists()
    sleeper = int(done.stdout.split()[-1])
    with pytest.raises(ProcessLookupError):
        os.kill(sleeper, 0)  # stopped, and waited for: not even a zombie


def test_binder_installs_the_package_with_the_pins():
    requirements = (ROOT / "binder" / "requirements.txt").read_text(encoding="utf-8")
    lines = [line.strip() for line in requirements.splitlines()]
    assert "-c ../constraints.txt" in lines
    # [lab]: Binder's server runs the JupyterLab the course was tested with.
    assert "-e .[lab]" in lines
    runtime = (ROOT / "binder" / "runtime.txt").read_text(encoding="utf-8").strip()
    assert runtime.startswith("python-3.")


NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


@pytest.mark.skipif(not NOTEBOOKS, reason="notebooks/ has no notebooks yet")
@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda path: path.stem)
def test_first_cell_installs_only_where_rlcourse_is_missing(notebook, monkeypatch):
    cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
    first = cells[0]
    source = "".join(first["source"])
    assert first["cell_type"] == "code"
    assert "setup" in first["metadata"].get("tags", []), "tag the first cell 'setup'"
    assert 'importlib.util.find_spec("rlcourse") is None' in source
    assert "%pip install" in source
    # Run it here, where rlcourse is installed: the install line must not run.
    code = "\n".join(
        line[: len(line) - len(line.lstrip())] + "raise AssertionError('installs')"
        if line.lstrip().startswith("%")
        else line
        for line in source.splitlines()
    )
    monkeypatch.delenv("SDL_VIDEODRIVER", raising=False)
    exec(compile(code, f"{notebook.name}: first cell", "exec"), {})
    assert os.environ["SDL_VIDEODRIVER"] == "dummy"


def test_ci_checks_the_layer_contract():
    pyproject = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert "[tool.importlinter]" in pyproject
    assert "[[tool.importlinter.contracts]]" in pyproject
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    # In the site's venv, which holds the [lint] extra, pinned; and the test
    # that breaks the contract on purpose, which every other step skips.
    assert '&& "$work/venv-site/bin/lint-imports" \\' in ci
    layers = '&& "$work/venv-site/bin/python" -m pytest -n 0 tests/test_layers.py \\'
    assert layers in ci
    # ... and the site scripts' doctests, which no other step collects.
    assert ci[ci.index(layers) + 1] == "site/build.py site/explorer_grid.py \\"
    assert any('-e ".[site,lint,test]"' in line for line in ci), ci


def test_ci_builds_the_site_and_opens_every_page():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    lines = [line.strip() for line in ci.splitlines()]
    assert any(line.startswith("bash .ci/site artifacts/site ") for line in lines)
    # from the browser pass's copies, which the README step says it has ended
    assert 'bash .ci/site artifacts/site --executed "$work/executed" \\' in lines
    assert 'export RLCOURSE_EXECUTED_DIR="$work/executed"' in lines
    assert (
        'touch "$work/executed.done"  # the site builds whatever copies it did not get'
        in lines
    )
    assert any(
        line.startswith("&& RLCOURSE_SITE=artifacts/site")
        and "tests/browser/test_site.py" in line
        for line in lines
    )
    assert (ROOT / ".ci" / "site").is_file()
    assert (ROOT / "site" / "conf.py").is_file()
    assert (ROOT / "site" / "package-lock.json").is_file()


def test_the_repository_address_is_written_once_for_the_site():
    repository = _project()["urls"]["Repository"]
    assert repository.startswith("https://github.com/")
    for path in [ROOT / "site" / "conf.py", ROOT / "site" / "build.py"]:
        assert repository not in path.read_text(encoding="utf-8"), path


def _site_build():
    """site/build.py as a module (it is a script, not part of the package)."""
    import importlib.util

    pytest.importorskip("nbclient")
    if str(ROOT / "site") not in sys.path:  # it imports explorer_grid beside it
        sys.path.insert(0, str(ROOT / "site"))
    spec = importlib.util.spec_from_file_location(
        "site_build", ROOT / "site" / "build.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _tiny_course(folder: Path) -> None:
    """One notebook: a title, an exercise, and a check that says how it went."""
    import nbformat

    notebook = nbformat.v4.new_notebook()
    notebook.cells = [
        nbformat.v4.new_markdown_cell("# 01 · Tiny\n\nOne exercise."),
        nbformat.v4.new_code_cell(
            "def plus_one(x):\n"
            "    ### BEGIN SOLUTION\n"
            "    # Add one.\n"
            "    return x + 1\n"
            "    ### END SOLUTION"
        ),
        nbformat.v4.new_code_cell(
            "try:\n    print('solved' if plus_one(1) == 2 else 'wrong')\n"
            "except NotImplementedError:\n    print('plus_one is not written yet')"
        ),
    ]
    nbformat.write(notebook, folder / "01_tiny.ipynb")


@pytest.mark.parametrize("solutions", [False, True])
def test_site_pages_are_the_executed_student_copy(tmp_path, solutions):
    build = _site_build()
    (tmp_path / "notebooks").mkdir()
    (tmp_path / "pages").mkdir()
    _tiny_course(tmp_path / "notebooks")
    pages = build.prepare(
        tmp_path / "notebooks", tmp_path / "pages", solutions, tmp_path / "figures"
    )
    assert pages == [("01_tiny", "01 · Tiny", "One exercise.")]
    cells = json.loads((tmp_path / "pages" / "01_tiny.ipynb").read_text())["cells"]
    sources = ["".join(cell["source"]) for cell in cells]
    printed = "".join(
        "".join(output.get("text", ""))
        for cell in cells
        if cell["cell_type"] == "code"
        for output in cell["outputs"]
    )
    # The student's outputs, with or without the solutions folded in after.
    assert printed == "plus_one is not written yet\n"
    assert "raise NotImplementedError" in sources[1]
    folded = [cell for cell in cells if "solution" in cell["metadata"].get("tags", [])]
    if solutions:
        assert len(folded) == 1 and folded[0] is cells[2]
        assert "return x + 1" in sources[2] and "SOLUTION" not in sources[2]
        assert "hide-input" in folded[0]["metadata"]["tags"]
        assert folded[0]["outputs"] == []
    else:
        assert not folded
        assert not any("return x + 1" in source for source in sources)


def test_ci_checks_the_types():
    pyproject = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert "[tool.mypy]" in pyproject and 'files = ["rlcourse"]' in pyproject
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert '&& "$work/venv-site/bin/mypy" \\' in ci  # the [lint] extra, pinned
