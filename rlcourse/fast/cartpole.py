"""CartPole-v1, step for step as Gymnasium computes it, compiled with numba.

This is Gymnasium's ``CartPoleEnv`` (``gymnasium/envs/classic_control/
cartpole.py``) rewritten on a float64 state array, with every constant and
every operation in the same order, so that the results agree to the last bit:

* :func:`reset` draws the four state variables from ``uniform(-0.05, 0.05)``
  on the environment's own Generator, as ``env.reset()`` does;
* :func:`step` applies one Euler step of the cart-pole physics and returns
  the reward (+1 on every step, the terminating one included) and whether the
  pole fell or the cart left the track;
* :func:`observe` writes the float32 observation that ``env.step`` returns.

The time limit (``gym.spec``'s) is not here: like Gymnasium's ``TimeLimit`` wrapper,
the training loop in :mod:`rlcourse.fast.engine` counts the steps.

Example:
    >>> import numpy as np
    >>> state, obs = np.empty(4), np.empty(4, dtype=np.float32)
    >>> reset(state, np.random.default_rng(0))
    >>> reward, terminated = step(state, 1)
    >>> observe(state, obs)
    >>> reward, bool(terminated), obs.dtype
    (1.0, False, dtype('float32'))
"""

from __future__ import annotations

import math

import numpy as np

from rlcourse.fast._jit import jit

N_OBS = 4
"""Observation: cart position, cart velocity, pole angle, pole angular velocity."""
N_ACTIONS = 2
"""Actions: 0 pushes the cart left, 1 pushes it right."""

GRAVITY = 9.8
MASSCART = 1.0
MASSPOLE = 0.1
TOTAL_MASS = MASSPOLE + MASSCART
LENGTH = 0.5  # half the pole's length
POLEMASS_LENGTH = MASSPOLE * LENGTH
FORCE_MAG = 10.0
TAU = 0.02  # seconds per step
THETA_THRESHOLD = 12 * 2 * math.pi / 360  # 12 degrees, in radians
X_THRESHOLD = 2.4


@jit
def reset(state: np.ndarray, rng: np.random.Generator) -> None:
    """Start an episode: each state variable uniform in ``[-0.05, 0.05)``.

    Args:
        state: The float64 state ``(x, x_dot, theta, theta_dot)``, overwritten.
        rng: The environment's Generator (``env.np_random``).
    """
    for i in range(4):
        state[i] = rng.uniform(-0.05, 0.05)


@jit
def step(state: np.ndarray, action: int) -> tuple[float, bool]:
    """Advance the cart-pole by one time step of ``TAU`` seconds, in place.

    Args:
        state: The float64 state ``(x, x_dot, theta, theta_dot)``, updated.
        action: 1 pushes right with ``FORCE_MAG`` newtons, 0 pushes left.

    Returns:
        ``(reward, terminated)``: reward 1.0, and whether ``|x| > 2.4`` or
        ``|theta| > 12 degrees`` after the step.
    """
    x, x_dot, theta, theta_dot = state[0], state[1], state[2], state[3]
    force = FORCE_MAG if action == 1 else -FORCE_MAG
    costheta = np.cos(theta)
    sintheta = np.sin(theta)

    temp = (force + POLEMASS_LENGTH * (theta_dot * theta_dot) * sintheta) / TOTAL_MASS
    thetaacc = (GRAVITY * sintheta - costheta * temp) / (
        LENGTH * (4.0 / 3.0 - MASSPOLE * (costheta * costheta) / TOTAL_MASS)
    )
    xacc = temp - POLEMASS_LENGTH * thetaacc * costheta / TOTAL_MASS

    # Explicit Euler: positions move with the *old* velocities.
    x = x + TAU * x_dot
    x_dot = x_dot + TAU * xacc
    theta = theta + TAU * theta_dot
    theta_dot = theta_dot + TAU * thetaacc
    state[0], state[1], state[2], state[3] = x, x_dot, theta, theta_dot

    terminated = bool(
        x < -X_THRESHOLD
        or x > X_THRESHOLD
        or theta < -THETA_THRESHOLD
        or theta > THETA_THRESHOLD
    )
    return 1.0, terminated


@jit
def observe(state: np.ndarray, obs: np.ndarray) -> None:
    """Write the observation Gymnasium returns: the state rounded to float32."""
    for i in range(4):
        obs[i] = np.float32(state[i])
