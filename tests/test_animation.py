"""Tests for rlcourse.pictures.animation: headless frames, greedy policies, GIFs."""

from __future__ import annotations

import base64
import io
import re

import numpy as np
import pytest
from PIL import Image

from rlcourse.core.config import QLearningConfig
from rlcourse.core.environments import CARTPOLE_BOUNDS
from rlcourse.engines import evaluate, train
from rlcourse.pictures import animation


def gif_frames(data: bytes) -> list[Image.Image]:
    image = Image.open(io.BytesIO(data))
    frames = []
    for i in range(image.n_frames):
        image.seek(i)
        frames.append(image.convert("RGB"))
    return frames


def test_record_episode_renders_rgb_frames_headless():
    frames = animation.record_episode("CartPole-v1", seed=0, max_steps=5)
    assert len(frames) == 6  # reset + 5 steps
    assert all(f.shape == (400, 600, 3) and f.dtype == np.uint8 for f in frames)


def test_random_policy_is_seeded():
    one, _ = animation.play_episode("CartPole-v1", seed=3)
    two, _ = animation.play_episode("CartPole-v1", seed=3)
    other, _ = animation.play_episode("CartPole-v1", seed=4)
    np.testing.assert_array_equal(one.actions, two.actions)
    np.testing.assert_array_equal(one.observations, two.observations)
    assert not np.array_equal(one.observations[0], other.observations[0])


def test_play_episode_records_the_whole_episode():
    episode, frames = animation.play_episode("MountainCar-v0", lambda obs: 1, seed=0)
    assert frames == []
    assert episode.observations.shape == (201, 2)  # the time limit of 200 steps
    assert episode.total_reward == -200.0 and not episode.terminated
    assert set(episode.actions.tolist()) == {1}


def test_every_keeps_the_first_and_last_frames():
    all_frames = animation.record_episode("CartPole-v1", seed=1, max_steps=7)
    some = animation.record_episode("CartPole-v1", seed=1, max_steps=7, every=3)
    assert len(some) == 4  # steps 0, 3, 6 and the last one, 7
    for kept, index in zip(some, [0, 3, 6, 7], strict=True):
        np.testing.assert_array_equal(kept, all_frames[index])
    with pytest.raises(ValueError, match="every"):
        animation.record_episode("CartPole-v1", every=0)
    with pytest.raises(ValueError, match="frame_every"):
        animation.play_episode("CartPole-v1", frame_every=0)


def test_greedy_policy_plays_like_evaluate():
    config = QLearningConfig(
        episodes=30,
        bins=(1, 1, 4, 4),
        low=CARTPOLE_BOUNDS[0],
        high=CARTPOLE_BOUNDS[1],
        epsilon_end=0.0,
    )
    result = train("CartPole-v1", config, seeds=(0, 1), engine="gymnasium")
    expected = evaluate(result, episodes=1, seed=123).returns
    for i in range(2):
        policy = animation.greedy_policy(result, seed_index=i)
        episode, _ = animation.play_episode("CartPole-v1", policy, seed=123)
        assert episode.total_reward == expected[i, 0]


def test_greedy_policy_of_tile_coded_weights_plays_like_evaluate():
    # It used to call the TileCoder as if it were a Discretizer: a TypeError.
    config = QLearningConfig(episodes=20, bins=(4, 4), tilings=4, epsilon_end=0.0)
    result = train("MountainCar-v0", config, seeds=(0,), engine="gymnasium")
    expected = evaluate(result, episodes=1, seed=7, engine="gymnasium").returns
    policy = animation.greedy_policy(result)
    episode, _ = animation.play_episode("MountainCar-v0", policy, seed=7)
    assert episode.total_reward == expected[0, 0]


def test_greedy_policy_on_a_discrete_space():
    config = QLearningConfig(episodes=2)
    result = train("FrozenLake-v1", config)
    q = result.q[0]
    policy = animation.greedy_policy(result)
    assert [policy(s) for s in range(16)] == q.argmax(axis=1).tolist()


def test_gif_is_downscaled_and_subsampled():
    frames = [np.full((40, 60, 3), i, dtype=np.uint8) for i in range(0, 250, 10)]
    data = animation.frames_to_gif(frames, scale=0.5, max_frames=5)
    decoded = gif_frames(data)
    assert decoded[0].size == (30, 20)
    assert len(decoded) == 5
    firsts = [np.asarray(f)[0, 0, 0] for f in decoded]
    assert firsts[0] == 0 and firsts[-1] == 240  # first and last frames kept


def test_gif_arguments_are_checked():
    frame = np.zeros((4, 4, 3), dtype=np.uint8)
    with pytest.raises(ValueError, match="empty"):
        animation.frames_to_gif([])
    with pytest.raises(ValueError, match="scale"):
        animation.frames_to_gif([frame], scale=2)
    with pytest.raises(ValueError, match="max_frames"):
        animation.frames_to_gif([frame], max_frames=1)
    with pytest.raises(ValueError, match="fps"):
        animation.frames_to_gif([frame], fps=0)


def test_animate_embeds_a_gif_in_html():
    frames = animation.record_episode("CartPole-v1", seed=0, max_steps=3)
    html = animation.animate(frames, fps=10, scale=0.25).data
    prefix = '<img src="data:image/gif;base64,'
    assert html.startswith(prefix)
    data = base64.b64decode(html[len(prefix) :].split('"')[0])
    assert gif_frames(data)[0].size == (150, 100)


def test_an_animation_stops_after_a_few_plays_and_says_so_in_its_alt_text():
    from PIL import Image

    frames = [np.full((40, 60, 3), v, dtype=np.uint8) for v in (0, 120, 255)]
    gif = Image.open(io.BytesIO(animation.frames_to_gif(frames)))
    assert gif.info.get("loop") == animation.LOOPS - 1  # repeats after the first
    assert animation.LOOPS == 3
    shown = animation.animate(frames, fps=10).data
    alt = re.search(r'alt="([^"]*)"', shown).group(1)
    assert alt == (
        "Animation of an episode: 3 rendered frames (3 shown), 60 x 40 pixels "
        "before scaling; 0.3 s at 10 frames per second, played 3 times, then it "
        "stops on the last frame."
    )
    mine = animation.animate(frames, fps=10, alt="The cart holds the pole").data
    assert 'alt="The cart holds the pole; 0.3 s at 10 frames' in mine


def test_frames_shrunk_as_rendered_take_a_quarter_and_animate_the_same():
    full = animation.record_episode("CartPole-v1", seed=2, max_steps=6)
    half = animation.record_episode("CartPole-v1", seed=2, max_steps=6, frame_scale=0.5)
    assert full[0].nbytes == 400 * 600 * 3  # 720 kB a frame
    assert [f.shape for f in half] == [(200, 300, 3)] * 7
    assert sum(f.nbytes for f in half) * 4 == sum(f.nbytes for f in full)
    later = animation.frames_to_gif(full, scale=0.5)
    assert animation.frames_to_gif(half, scale=1) == later
    with pytest.raises(ValueError, match="frame_scale"):
        animation.play_episode("CartPole-v1", frame_every=1, frame_scale=0)


def test_gif_is_what_pillow_writes_from_the_rgb_frames():
    # frames_to_gif turns each frame into a palette image as it goes, to hold
    # a third of the memory; Pillow would make the same palettes itself.
    frames = animation.record_episode("CartPole-v1", seed=0, max_steps=8)
    small = [
        Image.fromarray(f).resize((300, 200), Image.Resampling.BILINEAR) for f in frames
    ]
    buffer = io.BytesIO()
    small[0].save(
        buffer,
        format="GIF",
        save_all=True,
        append_images=small[1:],
        duration=round(1000 / 30),
        optimize=True,
        loop=animation.LOOPS - 1,
    )
    assert animation.frames_to_gif(frames, scale=0.5) == buffer.getvalue()
