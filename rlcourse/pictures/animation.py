"""Watching an agent: episodes recorded as frames, shown inline as a GIF.

``render_mode="human"`` needs a display, absent on servers and Colab: here
``rgb_array`` frames become a small GIF in the notebook (:func:`animate`).

Example:
    >>> frames = record_episode("CartPole-v1", seed=0, max_steps=3)
    >>> len(frames), frames[0].shape  # the reset frame plus 3 steps
    (4, (400, 600, 3))
    >>> animate(frames, fps=10).data.startswith("<img")
    True
"""

from __future__ import annotations

import dataclasses
import io
import os
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from IPython.display import HTML
from PIL import Image

from rlcourse.core.environments import make_env
from rlcourse.core.tiles import TileCoder, tile_values
from rlcourse.core.validation import check_int, check_range
from rlcourse.pictures.descriptions import img_tag

if TYPE_CHECKING:
    from rlcourse.core.training import TrainingResult

#: A policy: observation -> action.
Policy = Callable[[Any], int]

#: How many times an animation plays before it stops on its last frame.
LOOPS = 3


def greedy_policy(result: TrainingResult, seed_index: int = 0) -> Policy:
    """The greedy policy ``obs -> action`` of seed ``seed_index``'s table (a row
    of ``result.q``), ties to the lowest action.

    Example:
        >>> from rlcourse import QLearningConfig, train
        >>> result = train("FrozenLake-v1", QLearningConfig(episodes=5))
        >>> greedy_policy(result)(0) in range(4)
        True
    """
    q = result.q[seed_index]
    encode = result.discretizer
    if encode is None:
        return lambda obs: int(np.argmax(q[int(obs)]))
    if isinstance(encode, TileCoder):  # Q is the sum of the active weights
        return lambda obs: int(np.argmax(tile_values(q, encode.index(obs))))
    return lambda obs: int(np.argmax(q[encode(obs)]))


@dataclasses.dataclass(frozen=True)
class Episode:
    """One played episode: ``steps + 1`` observations (from the reset on), the
    actions and rewards of each step, and whether it terminated (not cut off)."""

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminated: bool

    @property
    def total_reward(self) -> float:
        """The episode's return (undiscounted)."""
        return float(self.rewards.sum())


def play_episode(
    env_id: str,
    policy: Policy | None = None,
    *,
    seed: int = 0,
    env_kwargs: dict | None = None,
    max_steps: int | None = None,
    frame_every: int | None = None,
    frame_scale: float = 1.0,
) -> tuple[Episode, list[np.ndarray]]:
    """Play one episode; return ``(episode, frames)``, frames if ``frame_every`` is set.

    Args:
        policy: A function ``obs -> action``; None takes random actions.
        seed: Seeds the reset (and the random actions).
        max_steps: Stop after this many steps (None: the env's time limit).
        frame_every: Also render a frame every this many steps, from the reset
            to the last step (None: no frames).
        frame_scale: Shrink each frame by this factor, in (0, 1], as it is
            rendered; show them with ``animate(frames, scale=1)``.

    Example:
        >>> episode, _ = play_episode("MountainCar-v0", policy=lambda obs: 2)
        >>> episode.observations.shape, episode.total_reward
        ((201, 2), -200.0)
    """
    every = 0 if frame_every is None else check_int("frame_every", frame_every, 1)
    check_range("frame_scale", frame_scale, 0, 1, low_open=True)
    render = every > 0
    if render:  # pygame draws off-screen
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    extra = {"render_mode": "rgb_array"} if render else {}
    env = make_env(env_id, env_kwargs, **extra)
    try:
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        observations, actions, rewards = [obs], [], []  # type: list, list, list
        frames = [_render(env, frame_scale)] if render else []
        terminated = False
        while max_steps is None or len(actions) < max_steps:
            action = env.action_space.sample() if policy is None else policy(obs)
            obs, reward, terminated, truncated, _ = env.step(action)
            observations.append(obs)
            actions.append(action)
            rewards.append(reward)
            if render and len(actions) % every == 0:
                frames.append(_render(env, frame_scale))
            if terminated or truncated:
                break
        if render and len(actions) % every != 0:
            frames.append(_render(env, frame_scale))  # always show the ending
    finally:
        env.close()
    episode = Episode(
        observations=np.asarray(observations),
        actions=np.asarray(actions, dtype=np.int64),
        rewards=np.asarray(rewards, dtype=np.float64),
        terminated=bool(terminated),
    )
    return episode, frames


def _shrunk(frame: np.ndarray, scale: float) -> Image.Image:
    """A frame as an image, shrunk by ``scale`` (at least 1 x 1 pixel)."""
    image = Image.fromarray(np.asarray(frame, dtype=np.uint8))
    width, height = image.size
    size = (max(1, round(width * scale)), max(1, round(height * scale)))
    return image.resize(size, Image.Resampling.BILINEAR)


def _render(env: Any, scale: float) -> np.ndarray:
    """The environment's current ``rgb_array`` frame, shrunk by ``scale``."""
    frame = np.asarray(env.render())
    return frame if scale == 1 else np.asarray(_shrunk(frame, scale))


def record_episode(
    env_id: str, policy: Policy | None = None, *, every: int = 1, **options: Any
) -> list[np.ndarray]:
    """The ``(height, width, 3)`` uint8 ``rgb_array`` frames of one episode,
    from the reset to the end: every ``every``-th one, and the last (the other
    arguments as for :func:`play_episode`)."""
    check_int("every", every, minimum=1)
    return play_episode(env_id, policy, frame_every=every, **options)[1]


def frames_to_gif(
    frames: Sequence[np.ndarray],
    *,
    fps: float = 30,
    scale: float = 0.5,
    max_frames: int = 200,
) -> bytes:
    """Encode frames as an animated GIF (bytes), small enough for a notebook.

    Arguments as for :func:`animate`: a long episode plays faster, not longer.

    Example:
        >>> frames = [np.full((40, 60, 3), v, dtype=np.uint8) for v in (0, 255)]
        >>> frames_to_gif(frames, scale=0.5)[:6]
        b'GIF89a'
    """
    if len(frames) == 0:
        raise ValueError("`frames` is empty: there is nothing to animate")
    check_range("scale", scale, 0, 1, low_open=True)
    check_int("max_frames", max_frames, minimum=2)
    if fps <= 0:
        raise ValueError(f"`fps` must be > 0, got {fps!r}")
    if len(frames) > max_frames:
        keep = np.unique(np.linspace(0, len(frames) - 1, max_frames).round())
        frames = [frames[int(i)] for i in keep]
    # Palette images, as a GIF stores them, made one at a time.
    images = (
        _shrunk(frame, scale).convert("P", palette=Image.Palette.ADAPTIVE)
        for frame in frames
    )
    buffer = io.BytesIO()
    next(images).save(
        buffer,
        format="GIF",
        save_all=True,
        append_images=images,
        duration=round(1000 / fps),
        optimize=True,
        loop=LOOPS - 1,  # a GIF's loop count is the repeats after the first play
    )
    return buffer.getvalue()


def animate(
    frames: Sequence[np.ndarray],
    *,
    alt: str | None = None,
    fps: float = 30,
    scale: float = 0.5,
    max_frames: int = 200,
) -> HTML:
    """Show frames inline in a notebook: an animated GIF with alt text, as
    ``IPython.display.HTML``.

    Args:
        frames: ``(height, width, 3)`` uint8 images, e.g. from :func:`record_episode`.
        alt: Its alt text (None: its frames); either way it ends with its timing.
        fps, scale, max_frames: Frames shown per second; a downscaling factor in
            (0, 1]; at most this many frames kept (evenly spaced).
    """
    gif = frames_to_gif(frames, fps=fps, scale=scale, max_frames=max_frames)
    shown = min(len(frames), max_frames)
    height, width = np.asarray(frames[0]).shape[:2]
    what = alt or (
        f"Animation of an episode: {len(frames)} rendered frames "
        f"({shown} shown), {width} x {height} pixels before scaling"
    )
    timing = (
        f"{shown / fps:.1f} s at {fps:g} frames per second, played {LOOPS} "
        "times, then it stops on the last frame"
    )
    return HTML(img_tag(gif, f"{what.rstrip('.')}; {timing}.", mime="image/gif"))
