import json
import pickle

import numpy as np
import pytest

from rlcourse.config import QLearningConfig
from rlcourse.storage import load, save
from rlcourse.training import train
from tests import fake_env  # noqa: F401  (registers Corridor-v0)


@pytest.fixture(scope="module")
def box_result():
    cfg = QLearningConfig(episodes=20, bins=5, alpha=0.5, gamma=0.9)
    return train("Corridor-v0", cfg, seeds=(0, 3), env_kwargs={"continuous": True})


def test_round_trip_keeps_everything(tmp_path, box_result):
    path = tmp_path / "run.npz"
    save(box_result, path)
    loaded = load(path)
    np.testing.assert_array_equal(loaded.q, box_result.q)
    np.testing.assert_array_equal(loaded.returns, box_result.returns)
    np.testing.assert_array_equal(loaded.lengths, box_result.lengths)
    assert loaded.config == box_result.config
    assert loaded.seeds == box_result.seeds
    assert loaded.env_id == box_result.env_id
    assert loaded.env_kwargs == {"continuous": True}
    assert loaded.discretizer == box_result.discretizer
    assert loaded.steps == box_result.steps
    assert loaded.engine == box_result.engine


def test_round_trip_of_a_discrete_environment(tmp_path):
    result = train(
        "FrozenLake-v1", QLearningConfig(episodes=5), env_kwargs={"map_name": "4x4"}
    )
    save(result, tmp_path / "lake.npz")
    loaded = load(tmp_path / "lake.npz")
    assert loaded.discretizer is None
    assert loaded.config.bins is None


def test_a_truncated_file_is_refused(tmp_path, box_result):
    path = tmp_path / "run.npz"
    save(box_result, path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="not a valid rlcourse file"):
        load(path)


def test_a_foreign_npz_is_refused(tmp_path):
    np.savez(tmp_path / "other.npz", weights=np.ones(3))
    with pytest.raises(ValueError, match="lacks the fields"):
        load(tmp_path / "other.npz")


def test_a_single_npy_array_is_refused(tmp_path):
    np.save(tmp_path / "array.npy", np.ones(3))
    with pytest.raises(ValueError, match="not an .npz archive"):
        load(tmp_path / "array.npy")


class Payload:
    """Unpickling this would create a file: the proof that it never runs."""

    marker = None

    def __reduce__(self):
        return (open, (str(Payload.marker), "w"))


def test_a_pickle_bearing_npz_is_refused_and_never_executed(tmp_path, box_result):
    Payload.marker = tmp_path / "pwned"
    path = tmp_path / "evil.npz"
    save(box_result, path)
    tamper(path, q=np.array([Payload()], dtype=object))  # np.savez pickles it
    with pytest.raises(ValueError, match="not a valid rlcourse file"):
        load(path)
    assert not Payload.marker.exists()


def test_a_plain_pickle_file_is_refused_and_never_executed(tmp_path):
    Payload.marker = tmp_path / "pwned"
    path = tmp_path / "evil.npz"
    path.write_bytes(pickle.dumps(Payload()))
    with pytest.raises(ValueError, match="not a valid rlcourse file"):
        load(path)
    assert not Payload.marker.exists()


def tamper(path, **changes):
    with np.load(path) as data:
        fields = {name: data[name] for name in data.files}
    fields.update(changes)
    np.savez(path, **fields)


def test_tampered_shapes_are_refused(tmp_path, box_result):
    path = tmp_path / "run.npz"
    save(box_result, path)
    tamper(path, q=np.zeros((2, 7, 2)))
    with pytest.raises(ValueError, match="7 states but the bins give 5"):
        load(path)


def test_tampered_config_is_refused_with_the_field(tmp_path, box_result):
    path = tmp_path / "run.npz"
    save(box_result, path)
    with np.load(path) as data:
        meta = json.loads(str(data["meta"]))
    meta["config"]["alpha"] = 7
    tamper(path, meta=np.array(json.dumps(meta)))
    with pytest.raises(ValueError, match="`alpha` must be in"):
        load(path)


def test_a_wrong_format_tag_is_refused(tmp_path, box_result):
    path = tmp_path / "run.npz"
    save(box_result, path)
    tamper(path, meta=np.array(json.dumps({"format": "something-else"})))
    with pytest.raises(ValueError, match="not written by rlcourse.save"):
        load(path)


def test_nan_in_a_table_is_refused(tmp_path, box_result):
    path = tmp_path / "run.npz"
    save(box_result, path)
    q = box_result.q.copy()
    q[0, 0, 0] = np.nan
    tamper(path, q=q)
    with pytest.raises(ValueError, match="NaN"):
        load(path)


def test_a_missing_file_raises_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        load(tmp_path / "nothing.npz")


def test_env_kwargs_must_be_json(tmp_path, box_result):
    odd = box_result.__class__(**{**box_result.__dict__, "env_kwargs": {"f": object()}})
    with pytest.raises(TypeError, match="JSON"):
        save(odd, tmp_path / "odd.npz")
