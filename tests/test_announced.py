"""Tests for rlcourse.announced: precomputed settings, read safely."""

from __future__ import annotations

import json
import os
import zipfile

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

from rlcourse import announced, widgets  # noqa: E402
from rlcourse.announced import check_owner, load_announced, precompute  # noqa: E402
from rlcourse.experiment import run_experiment  # noqa: E402
from rlcourse.result_cache import result_key  # noqa: E402
from tests.configs import CLIFF  # noqa: E402
from tests.test_result_cache import same_arrays  # noqa: E402

SETTINGS = ({"alpha": 0.3}, {"alpha": 0.3, "gamma": 0.9})


@pytest.fixture
def lesson(tmp_path):
    path = tmp_path / "lesson.zip"
    precompute(path, "CliffWalking-v1", SETTINGS, CLIFF, seeds=(0, 1), eval_episodes=1)
    os.chmod(path, 0o644)
    return path


def test_a_precomputed_result_equals_fresh_training_bit_for_bit(lesson):
    found = load_announced(lesson)
    assert len(found) == 2
    for setting in SETTINGS:
        config = CLIFF.__class__(**{**vars(CLIFF), **setting})
        fresh = run_experiment("CliffWalking-v1", config, (0, 1), "auto", 1)
        key = result_key("CliffWalking-v1", config, (0, 1), 1, "auto")
        stored = found[key].experiment
        assert same_arrays(stored, fresh)
        assert stored.evaluation.referee == fresh.evaluation.referee
        assert stored.summary() == fresh.summary()


def test_an_explorer_shows_an_announced_setting_without_training(lesson):
    panel = widgets.explorer(
        "CliffWalking-v1", CLIFF, seeds=(0, 1), controls=("alpha",),
        eval_episodes=1, announced=lesson,
    )  # fmt: skip
    assert panel.source == "trained"  # alpha 0.5 was not announced
    panel.sliders["alpha"].value = 0.3
    assert panel.source == "announced" and "announced by the instructor" in (
        panel.status.value
    )
    assert panel.seconds["train"] == 0
    fresh = run_experiment("CliffWalking-v1", panel.config, (0, 1), "auto", 1)
    assert same_arrays(panel.experiment, fresh)


def rendered(monkeypatch) -> list:
    """Counts the explorer figures' PNG renders from now on."""
    calls: list = []
    render = widgets.ExperimentFigure.png
    monkeypatch.setattr(
        widgets.ExperimentFigure, "png", lambda self: calls.append(1) or render(self)
    )
    return calls


def test_an_announced_picture_is_a_new_explorers_and_is_shown_unrendered(
    lesson, monkeypatch
):
    options = {"seeds": (0, 1), "controls": ("alpha",), "eval_episodes": 1}
    panel = widgets.explorer("CliffWalking-v1", CLIFF, **options, announced=lesson)
    calls = rendered(monkeypatch)
    panel.sliders["alpha"].value = 0.3
    assert panel.source == "announced" and calls == []
    config = CLIFF.__class__(**{**vars(CLIFF), "alpha": 0.3})
    new = widgets.explorer("CliffWalking-v1", config, **options)  # trained, drawn
    assert panel.png == new.png and len(calls) == 1
    assert panel.picture.description == new.picture.description


def test_an_explorer_drawn_otherwise_renders_the_announced_result(lesson, monkeypatch):
    options = {"seeds": (0, 1), "controls": ("alpha",), "eval_episodes": 1}
    panel = widgets.explorer(
        "CliffWalking-v1", CLIFF, **options, window=10, announced=lesson
    )
    calls = rendered(monkeypatch)
    panel.sliders["alpha"].value = 0.3
    assert panel.source == "announced" and calls == [1]  # its own window
    key = result_key("CliffWalking-v1", panel.config, (0, 1), 1, "auto")
    assert panel.png != load_announced(lesson)[key].png


def test_the_environment_variable_names_the_file(lesson, monkeypatch):
    monkeypatch.setenv(announced.ENVIRONMENT_VARIABLE, str(lesson))
    panel = widgets.explorer(
        "CliffWalking-v1", CLIFF, seeds=(0, 1), controls=("alpha",), eval_episodes=1
    )
    assert len(panel.announced) == 2 and panel.announced_note == ""


def test_a_file_others_may_write_is_refused_and_the_explorer_says_why(lesson):
    os.chmod(lesson, 0o666)
    with pytest.raises(PermissionError, match="written by others.*chmod go-w"):
        load_announced(lesson)
    os.chmod(lesson, 0o664)
    with pytest.raises(PermissionError, match="written by others"):
        load_announced(lesson)
    panel = widgets.explorer(
        "CliffWalking-v1", CLIFF, seeds=(0, 1), controls=("alpha",),
        eval_episodes=1, announced=lesson,
    )  # fmt: skip
    assert panel.announced == {} and "announced settings not used" in (
        panel.status.value
    )
    panel.sliders["alpha"].value = 0.3
    assert panel.source == "trained"


def test_a_file_of_another_user_is_refused(lesson):
    info = os.stat(lesson)
    other = os.stat_result((info.st_mode, *info[1:4], os.getuid() + 1, *info[5:]))
    with pytest.raises(PermissionError, match="neither this user"):
        check_owner(other, lesson)
    rooted = os.stat_result((info.st_mode, *info[1:4], 0, *info[5:]))
    check_owner(rooted, lesson)  # root's file is the instructor's


def rewrite(path, change) -> None:
    """Rewrite the archive with ``change(name, data)`` applied to each member."""
    with zipfile.ZipFile(path) as archive:
        members = {n: archive.read(n) for n in archive.namelist()}
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            if (data := change(name, data)) is not None:
                archive.writestr(name, data)


def edit_index(**fields):
    def change(name, data):
        if name != "index.json":
            return data
        index = json.loads(data)
        index["settings"][0].update(fields)
        return json.dumps(index)

    return change


def edit_drawing(drawn_as):
    def change(name, data):
        if name != "index.json":
            return data
        return json.dumps({**json.loads(data), "drawn_as": drawn_as})

    return change


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (edit_index(returns=[[1.0, 2.0]] * 2), "not of shape"),
        (edit_index(returns=[["NaN"], [1.0]]), "could not convert|NaN"),
        (edit_index(threshold="high"), "not a number"),
        (edit_index(member="missing.npz"), "missing.npz"),
        (lambda name, data: None if name == "index.json" else data, "index.json"),
        (lambda name, data: data[:100] if name == "0.npz" else data, "not a valid"),
        (lambda name, data: b"GIF89a" if name == "1.png" else data, "not a PNG"),
        (edit_index(png="missing.png"), "missing.png"),
        (edit_drawing([100, 10.0, 3.6, 90]), "5 numbers"),
        (edit_drawing([100, 10.0, 3.6, 90, "big"]), "5 numbers"),
    ],
)
def test_a_damaged_file_is_refused(lesson, change, message):
    rewrite(lesson, change)
    with pytest.raises(ValueError, match=message):
        load_announced(lesson)


def test_members_are_read_within_max_bytes(lesson):
    with pytest.raises(ValueError, match="more than 1000 bytes"):
        load_announced(lesson, max_bytes=1000)


def test_the_command_writes_a_file_the_explorer_reads(tmp_path, capsys):
    path = tmp_path / "cli.zip"
    base = json.dumps({"episodes": 40, "alpha": 0.5, "gamma": 1.0,
                       "epsilon_start": 0.1, "epsilon_decay": 1.0})  # fmt: skip
    announced.main(["precompute", str(path), "CliffWalking-v1", '{"alpha": 0.3}',
                    "--base", base, "--seeds", "0", "1",
                    "--eval-episodes", "1"])  # fmt: skip
    assert "wrote 1 settings" in capsys.readouterr().out
    os.chmod(path, 0o600)
    assert len(load_announced(path)) == 1
    with pytest.raises(SystemExit):
        announced.main(["precompute", str(path), "CliffWalking-v1", "[1]"])


def test_the_file_is_written_for_its_owner_only_whatever_the_umask(tmp_path):
    old = os.umask(0o002)  # a group-writable default
    try:
        path = tmp_path / "lesson.zip"
        precompute(path, "CliffWalking-v1", SETTINGS[:1], CLIFF, seeds=(0,),
                   eval_episodes=1)  # fmt: skip
    finally:
        os.umask(old)
    assert os.stat(path).st_mode & 0o022 == 0
    assert len(load_announced(path)) == 1
