"""Tests for rlcourse.teaching.announced: precomputed settings, read safely.

The attacks run for real: files this user may write, a student's process
(as root: a child that became ``nobody``) reading a file or folder it may
write, a member named by every setting, lies in the index and a relabelled
Q-table.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pwd
import shutil
import stat
import tempfile
import tracemalloc
import zipfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from rlcourse.core.environments import config_for, resolve  # noqa: E402
from rlcourse.core.training import TrainingResult  # noqa: E402
from rlcourse.experiment import (
    result_key,  # noqa: E402
    run_experiment,  # noqa: E402
)
from rlcourse.explorer import widgets  # noqa: E402
from rlcourse.storage import load, save  # noqa: E402
from rlcourse.teaching import announced
from rlcourse.teaching.announced import (  # noqa: E402
    TRUST_VARIABLE,
    check_out_of_reach,
    load_announced,
    precompute,
)
from tests.configs import CARTPOLE, CLIFF  # noqa: E402
from tests.test_result_cache import same_arrays  # noqa: E402

SETTINGS = ({"alpha": 0.3}, {"alpha": 0.3, "gamma": 0.9})
ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
OPTIONS = {"seeds": (0, 1), "controls": ("alpha",), "eval_episodes": 1}


@pytest.fixture
def trusted(monkeypatch):
    """This user's own files are read (tmp_path is this user's to write)."""
    monkeypatch.setenv(TRUST_VARIABLE, "1")


@pytest.fixture(scope="module")
def precomputed(tmp_path_factory) -> Path:
    """:data:`SETTINGS` precomputed once for the module; tests get a copy."""
    path = tmp_path_factory.mktemp("announced") / "lesson.zip"
    precompute(path, "CliffWalking-v1", SETTINGS, CLIFF, seeds=(0, 1), eval_episodes=1)
    return path


@pytest.fixture
def lesson(tmp_path, trusted, precomputed):
    """A copy of :func:`precomputed` in this test's own folder, mode 644."""
    path = tmp_path / "lesson.zip"
    shutil.copyfile(precomputed, path)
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
        assert stored.result.engine == fresh.result.engine
        assert stored.summary() == fresh.summary()


def test_an_explorer_shows_an_announced_setting_without_training(lesson):
    panel = widgets.explorer("CliffWalking-v1", CLIFF, **OPTIONS, announced=lesson)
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
    panel = widgets.explorer("CliffWalking-v1", CLIFF, **OPTIONS, announced=lesson)
    calls = rendered(monkeypatch)
    panel.sliders["alpha"].value = 0.3
    assert panel.source == "announced" and calls == []
    config = CLIFF.__class__(**{**vars(CLIFF), "alpha": 0.3})
    new = widgets.explorer("CliffWalking-v1", config, **OPTIONS)  # trained, drawn
    assert panel.png == new.png and len(calls) == 1
    assert panel.picture.description == new.picture.description


def test_an_explorer_drawn_otherwise_renders_the_announced_result(lesson, monkeypatch):
    panel = widgets.explorer(
        "CliffWalking-v1", CLIFF, **OPTIONS, window=10, announced=lesson
    )
    calls = rendered(monkeypatch)
    panel.sliders["alpha"].value = 0.3
    assert panel.source == "announced" and calls == [1]  # its own window
    key = result_key("CliffWalking-v1", panel.config, (0, 1), 1, "auto")
    assert panel.png != load_announced(lesson)[key].png


def test_the_environment_variable_names_the_file(lesson, monkeypatch):
    monkeypatch.setenv(announced.ENVIRONMENT_VARIABLE, str(lesson))
    panel = widgets.explorer("CliffWalking-v1", CLIFF, **OPTIONS)
    assert len(panel.announced) == 2 and panel.announced_note == ""


def test_a_file_others_may_write_is_refused_and_the_explorer_says_why(lesson):
    os.chmod(lesson, 0o666)
    with pytest.raises(PermissionError, match="written by others.*chmod go-w"):
        load_announced(lesson)
    os.chmod(lesson, 0o664)
    with pytest.raises(PermissionError, match="written by others"):
        load_announced(lesson)
    panel = widgets.explorer("CliffWalking-v1", CLIFF, **OPTIONS, announced=lesson)
    assert panel.announced == {} and "announced settings not used" in (
        panel.status.value
    )
    panel.sliders["alpha"].value = 0.3
    assert panel.source == "trained"


# --- Out of the students' reach ------------------------------------------------


def test_a_file_this_user_may_write_is_refused_by_default(lesson, monkeypatch):
    monkeypatch.delenv(TRUST_VARIABLE)
    with pytest.raises(PermissionError, match="this user may write it.*planted"):
        load_announced(lesson)
    with pytest.raises(PermissionError, match="trust_own=True or set RLCOURSE_ANN"):
        check_out_of_reach(lesson)
    if not ROOT:  # root may write it whatever its mode
        os.chmod(lesson, 0o444)
        with pytest.raises(PermissionError, match="may write the folder"):
            load_announced(lesson)
    assert len(load_announced(lesson, trust_own=True)) == 2  # one's own file
    panel = widgets.explorer("CliffWalking-v1", CLIFF, **OPTIONS, announced=lesson)
    assert panel.announced == {} and "could have planted" in panel.announced_note


@pytest.mark.skipif(not ROOT, reason="root sees every file as writable")
def test_as_root_the_refusal_says_why_and_how(lesson, monkeypatch):
    monkeypatch.delenv(TRUST_VARIABLE)
    os.chmod(lesson, 0o444)
    with pytest.raises(PermissionError, match="runs as root.*read-only"):
        load_announced(lesson)


def nobody() -> pwd.struct_passwd:
    try:
        return pwd.getpwnam("nobody")
    except KeyError:
        pytest.skip("this machine has no user `nobody` to play the student")


@pytest.fixture
def instructors_folder():
    """A folder only root may write, on a path of such folders (not /tmp)."""
    if not ROOT:
        pytest.skip("a folder a student cannot write, on a path he cannot, needs root")
    for parent in ("/run", "/srv", "/opt"):
        if os.path.isdir(parent) and os.stat(parent).st_mode & 0o022 == 0:
            break
    else:
        pytest.skip("no root-only folder to make one in")
    folder = tempfile.mkdtemp(prefix="rlcourse-test-announced-", dir=parent)
    os.chmod(folder, 0o755)
    yield Path(folder)
    shutil.rmtree(folder)


def checked_as_nobody(path) -> str:
    """What ``check_out_of_reach(path)`` says in a process of user ``nobody``.

    A forked child that gives up root for good, then checks: a student's
    kernel, as far as the check can tell. (The interpreter may lie where
    ``nobody`` cannot run it, so not a new one.)
    """
    student = nobody()
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child
        try:
            os.close(read)
            os.setgroups([])
            os.setgid(student.pw_gid)
            os.setuid(student.pw_uid)
            try:
                check_out_of_reach(path)
                said = "accepted"
            except PermissionError as error:
                said = str(error)
            os.write(write, said.encode())
        finally:
            os._exit(0)
    os.close(write)
    with os.fdopen(read) as answer:
        said = answer.read()
    os.waitpid(pid, 0)
    return said


def test_a_students_kernel_reads_the_instructors_file_and_refuses_a_plantable_one(
    instructors_folder,
):
    path = instructors_folder / "lesson.zip"
    path.write_bytes(b"the instructor's")
    os.chmod(path, 0o644)
    assert checked_as_nobody(path).strip() == "accepted"
    os.chmod(path, 0o666)  # the student may write the file
    assert "this user may write it" in checked_as_nobody(path)
    os.chmod(path, 0o644)
    os.chmod(instructors_folder, 0o777)  # or the folder it lies in
    assert "may write the folder" in checked_as_nobody(path)
    os.chmod(instructors_folder, 0o1777)  # sticky, as /tmp: he could plant it first
    assert "may write the folder" in checked_as_nobody(path)


def test_a_link_to_the_instructors_file_is_judged_by_the_file(instructors_folder):
    path = instructors_folder / "lesson.zip"
    path.write_bytes(b"the instructor's")
    os.chmod(path, 0o644)
    shared = Path(tempfile.mkdtemp())  # a student's link, where he may write
    os.chmod(shared, 0o1777)
    try:
        (shared / "today.zip").symlink_to(path)
        assert checked_as_nobody(shared / "today.zip").strip() == "accepted"
    finally:
        shutil.rmtree(shared)


# --- Damaged and lying files --------------------------------------------------


def rewrite(path, change) -> None:
    """Rewrite the archive with ``change(name, data)`` applied to each member."""
    with zipfile.ZipFile(path) as archive:
        members = {n: archive.read(n) for n in archive.namelist()}
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            if (data := change(name, data)) is not None:
                archive.writestr(name, data)


def edit_index(**fields):
    """Set ``fields`` in setting 0; a callable value gets the setting."""

    def change(name, data):
        if name != "index.json":
            return data
        index = json.loads(data)
        entry = index["settings"][0]
        entry.update({k: v(entry) if callable(v) else v for k, v in fields.items()})
        for name in (entry.pop("drop"),) if "drop" in fields else ():
            del entry[name]
        return json.dumps(index)

    return change


def edit_top(**fields):
    def change(name, data):
        if name != "index.json":
            return data
        return json.dumps({**json.loads(data), **fields})

    return change


def edit_text(old, new):
    def change(name, data):
        return (
            data.replace(old.encode(), new.encode(), 1)
            if name == "index.json"
            else data
        )

    return change


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (edit_index(returns=[[1.0, 2.0]] * 2), "rows of 1 values"),
        (edit_index(returns=[["NaN"], [1.0]]), "finite numbers, got 'NaN'"),
        (edit_text('"returns": [[', '"returns": [[NaN, '), "holds NaN"),
        (edit_text('"returns": [[', '"returns": [[1e400], ['), "finite numbers"),
        (edit_index(returns=[[True], [1.0]]), "finite numbers, got True"),
        (edit_index(lengths=[[-3], [1000]]), "lengths must hold ints >= 0, got -3"),
        (edit_index(lengths=[[2.5], [1000]]), "lengths must hold ints >= 0, got 2.5"),
        (edit_index(lengths=[[1000.0], [1000]]), "ints >= 0, got 1000.0"),
        (edit_index(terminated=[[0], [False]]), "true or false, got 0"),
        (edit_index(threshold="high"), "threshold` must be a number"),
        (edit_text('"threshold": null', '"threshold": NaN'), "holds NaN"),
        (edit_index(threshold=True), "threshold` must be a number"),
        (edit_text('"threshold": null', '"threshold": 1e400'), "threshold inf; re-pl"),
        (edit_index(engine={"fast": 1}), r"engine must be one of \('auto'"),
        (edit_index(engine="warp"), "engine must be one of"),
        (edit_index(evaluation_engine="auto"), "evaluation_engine must be one of"),
        (edit_index(eval_episodes=0), r"eval_episodes` must be an int in \[1,"),
        (edit_index(eval_episodes=1.0), "eval_episodes` must be an int"),
        (edit_index(eval_episodes=True), "eval_episodes` must be an int"),
        (
            edit_index(referee_episodes=999),
            r"referee_episodes` must be an int in \[0, 1\]",
        ),
        (edit_index(referee_episodes=-1), "referee_episodes` must be an int"),
        (edit_index(referee_episodes=0.5), "referee_episodes` must be an int"),
        (edit_index(member=5), "member must be a member's name"),
        (edit_index(member="missing.npz"), "no member 'missing.npz'"),
        (edit_index(png="missing.png"), "no member 'missing.png'"),
        (edit_index(extra=1), "has unknown 'extra'"),
        (edit_index(returns=None, drop="returns"), "lacks returns"),
        (edit_top(extra=1), "index.json must hold exactly"),
        (edit_top(version=True), "format version True"),
        (edit_top(settings=[]), "list of 1 to 256"),
        (edit_top(settings=[[]]), r"settings\[0\] must be a JSON object"),
        (lambda name, data: None if name == "index.json" else data, "index.json"),
        (lambda name, data: data[:100] if name == "0.npz" else data, "not a valid"),
        (lambda name, data: b"GIF89a" if name == "1.png" else data, "not a PNG"),
        (edit_top(drawn_as=[100, 10.0, 3.6, 90]), "5 numbers"),
        (edit_top(drawn_as=[100, 10.0, 3.6, 90, "big"]), r"projector scale\)` must be"),
        (edit_top(drawn_as=[0, 10.0, 3.6, 90, 1.0]), r"the window\)` must be an int"),
        (edit_top(drawn_as=[100, 10.0, 3.6, 1000, 1.0]), "over 10000000 pixels"),
        (edit_top(drawn_as=[100, 1e9, 3.6, 90, 1.0]), r"the width\)` must be"),
    ],
)
def test_a_damaged_file_is_refused(lesson, change, message):
    rewrite(lesson, change)
    with pytest.raises(ValueError, match=message):
        load_announced(lesson)


def test_a_member_may_be_named_once_across_all_settings(lesson):
    for fields in ({"member": "1.npz"}, {"png": "1.png"}, {"png": "index.json"}):
        rewrite(lesson, edit_index(**fields))
        with pytest.raises(ValueError, match="named more than once"):
            load_announced(lesson)


def big_result(bins) -> TrainingResult:
    """A CartPole result whose Q-table, all zeros, compresses a thousandfold."""
    config = dataclasses.replace(CARTPOLE, bins=bins)
    episodes = config.episodes
    return TrainingResult(
        returns=np.ones((1, episodes)), lengths=np.ones((1, episodes), np.int64),
        q=np.zeros((1, int(np.prod(bins)), 2)), config=config, seeds=(0,),
        env_id="CartPole-v1", env_kwargs={},
        discretizer=resolve("CartPole-v1").coder(config), steps=episodes,
        seconds=0.0, engine="fast",
    )  # fmt: skip


def handmade(path, result, members_of) -> None:
    """An announced file holding ``result`` for each (npz, png) of ``members_of``."""
    scratch = path.with_suffix(".npz")
    save(result, scratch)
    entries = []
    for k, (npz, png) in enumerate(members_of):
        episodes = k + 1  # distinct settings: distinct keys
        entries.append({
            "member": npz, "png": png, "eval_episodes": episodes, "engine": "auto",
            "threshold": 475.0, "evaluation_engine": "fast", "referee_episodes": 1,
            "returns": [[10.0] * episodes], "lengths": [[10] * episodes],
            "terminated": [[True] * episodes],
        })  # fmt: skip
    index = {"format": "rlcourse-announced", "version": 2, "settings": entries,
             "drawn_as": [100, 10.0, 3.6, 90.0, 1.0]}  # fmt: skip
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("index.json", json.dumps(index))
        for npz, png in members_of:
            if npz not in archive.namelist():
                archive.writestr(npz, scratch.read_bytes())
            archive.writestr(png, announced.PNG_SIGNATURE)
    scratch.unlink()


def test_settings_that_all_name_one_compressed_member_are_refused_unread(
    tmp_path, trusted
):
    path = tmp_path / "bomb.zip"  # 4 settings x a 32 MiB table, from one member
    handmade(
        path, big_result((64, 64, 64, 8)), [("0.npz", f"{k}.png") for k in range(4)]
    )
    assert path.stat().st_size < 0.1 * 2**20
    with pytest.raises(ValueError):  # once, for the imports on the way
        load_announced(path)
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match="'0.npz' is named more than once"):
            load_announced(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 4 * 2**20  # no table was read


def test_the_budget_counts_every_results_arrays_together(tmp_path, trusted):
    path = tmp_path / "two.zip"  # 2 members of 16 MiB tables each, for 24 MiB
    members = [(f"{k}.npz", f"{k}.png") for k in range(2)]
    handmade(path, big_result((64, 64, 32, 8)), members)
    with pytest.raises(
        ValueError, match=r"member '1.npz' is not a valid.*more than max_bytes"
    ):
        load_announced(path, max_bytes=24 * 2**20)


def test_members_are_read_within_max_bytes(lesson):
    with pytest.raises(ValueError, match="more than the .* left of max_bytes=1000"):
        load_announced(lesson, max_bytes=1000)


@pytest.mark.parametrize(
    ("max_bytes", "error"), [(0, ValueError), (-5, ValueError), ("big", TypeError)]
)
def test_a_bad_max_bytes_is_a_bad_argument_not_a_bad_file(lesson, max_bytes, error):
    with pytest.raises(error, match="max_bytes") as caught:
        load_announced(lesson, max_bytes=max_bytes)
    assert "announced-settings file" not in str(caught.value)
    with pytest.raises(TypeError, match="trust_own"):
        load_announced(lesson, trust_own="yes")


def test_deep_json_is_a_clear_error_for_load_and_for_the_explorer(lesson):
    rewrite(lesson, lambda name, data: b"[" * 100_000 if name == "index.json" else data)
    with pytest.raises(ValueError, match="nests too deeply"):
        load_announced(lesson)
    panel = widgets.Explorer("CliffWalking-v1", CLIFF, **OPTIONS, announced=lesson)
    assert "nests too deeply" in panel.announced_note and panel.source == "trained"


def stored(path, name):
    with zipfile.ZipFile(path) as archive:
        return json.loads(archive.read("index.json"))["settings"][0][name]


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"returns": [[-13.0], [-13.0]]}, "seed 0, episode 0 has returns -13.0 in"),
        ({"lengths": lambda e: [[e["lengths"][0][0] - 1], e["lengths"][1]]}, "lengths"),
        ({"terminated": lambda e: [[not e["terminated"][0][0]], e["terminated"][1]]},
         "terminated"),
        ({"referee_episodes": 0}, "says referee_episodes 0; re-played, it is 1"),
        ({"evaluation_engine": "gymnasium", "referee_episodes": 0},
         "says referee_episodes 0; re-played, it is 1 .all episodes played on gym"),
        ({"threshold": -20.0}, "threshold -20.0; re-played, it is None"),
    ],
)  # fmt: skip
def test_an_evaluation_its_q_tables_do_not_give_is_refused(lesson, fields, message):
    assert stored(lesson, "returns") != [[-13.0], [-13.0]]  # a fabrication
    rewrite(lesson, edit_index(**fields))
    with pytest.raises(ValueError, match=rf"setting 0 \(0.npz: .*alpha=0.3.*{message}"):
        load_announced(lesson)


def relabelled(path, folder, **fields) -> None:
    """Setting 0's result as if trained with ``fields``: its numbers unchanged."""
    with zipfile.ZipFile(path) as archive:
        (folder / "r.npz").write_bytes(archive.read("0.npz"))
    result = load(folder / "r.npz")
    label = dataclasses.replace(result.config, **fields)
    save(dataclasses.replace(result, config=label), folder / "r.npz")
    data = (folder / "r.npz").read_bytes()
    rewrite(path, lambda name, old: data if name == "0.npz" else old)


@pytest.mark.parametrize(
    ("env_id", "config"),
    [
        ("CliffWalking-v1", CLIFF),
        ("CliffWalking-v1", config_for("CliffWalking-v1")),
        ("CartPole-v1", dataclasses.replace(config_for("CartPole-v1"), episodes=100)),
    ],
)
def test_a_q_table_trained_at_alpha_05_labelled_03_is_refused(
    tmp_path, trusted, env_id, config
):
    path = tmp_path / "lesson.zip"
    precompute(path, env_id, [{"alpha": 0.5}], config, seeds=(0,), eval_episodes=1)
    assert len(load_announced(path)) == 1  # the honest file is read
    relabelled(path, tmp_path, alpha=0.3)
    with pytest.raises(ValueError, match=r"alpha=0.3.*training is not its config's"):
        load_announced(path)


def test_a_planted_picture_is_refused(lesson):
    with zipfile.ZipFile(lesson) as archive:
        first, second = archive.read("0.png"), archive.read("1.png")
    assert first != second  # both real PNGs, each of the other setting
    swap = {"0.png": second, "1.png": first}
    rewrite(lesson, lambda name, data: swap.get(name, data))
    with pytest.raises(ValueError, match="'0.png' is not the explorer's drawing"):
        load_announced(lesson)


def test_pictures_drawn_at_another_projector_scale_are_not_shown(lesson):
    with zipfile.ZipFile(lesson) as archive:
        drawn_as = json.loads(archive.read("index.json"))["drawn_as"]
    rewrite(lesson, edit_top(drawn_as=[*drawn_as[:4], 1.6]))
    rewrite(
        lesson,
        lambda name, data: b"\x89PNG\r\n\x1a\nplanted" if name == "0.png" else data,
    )
    found = load_announced(lesson)  # the results are checked; the pictures unused
    assert {(a.png, a.drawn_as) for a in found.values()} == {(b"", ())}


def test_the_command_writes_a_file_the_explorer_reads(tmp_path, trusted, capsys):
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


def test_the_file_is_written_for_its_owner_only_whatever_the_umask(
    tmp_path, trusted, monkeypatch
):
    renamed, replace = [], os.replace

    def spy(src, dst, **dir_fds):  # the file's mode as it arrives at `path`
        info = os.stat(src, dir_fd=dir_fds.get("src_dir_fd"))
        renamed.append(stat.S_IMODE(info.st_mode))
        replace(src, dst, **dir_fds)

    monkeypatch.setattr(os, "replace", spy)
    old = os.umask(0o002)  # a group-writable default
    try:
        path = tmp_path / "lesson.zip"
        precompute(path, "CliffWalking-v1", SETTINGS[:1], CLIFF, seeds=(0,),
                   eval_episodes=1)  # fmt: skip
    finally:
        os.umask(old)
    assert renamed[-1] == 0o644  # never group-writable, not for a moment
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o644
    assert len(load_announced(path)) == 1


def test_an_interrupted_training_is_not_announced(tmp_path, monkeypatch):
    real = announced.run_experiment

    def interrupted(*args, **kwargs):
        experiment = real(*args, **kwargs)
        result = experiment.result  # as after Ctrl-C at episode 10
        cut = dataclasses.replace(
            result, returns=result.returns[:, :10], lengths=result.lengths[:, :10],
            interrupted=True,
        )  # fmt: skip
        return dataclasses.replace(experiment, result=cut)

    monkeypatch.setattr(announced, "run_experiment", interrupted)
    with pytest.raises(KeyboardInterrupt):
        precompute(tmp_path / "cut.zip", "CliffWalking-v1", SETTINGS[:1], CLIFF,
                   seeds=(0,), eval_episodes=1)  # fmt: skip
    assert list(tmp_path.iterdir()) == []


def test_without_the_fast_engine_every_episode_is_replayed_on_gym_make(
    lesson, monkeypatch
):
    from rlcourse import engines

    monkeypatch.setattr(engines, "choose_engine", lambda *_: "gymnasium")
    found = load_announced(lesson)  # its claim, 1 of 1 replayed, more than checked
    assert {a.experiment.evaluation.engine for a in found.values()} == {"fast"}
