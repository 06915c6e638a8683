"""Dyna-Q and Dyna-Q+: Q-learning that also learns from a model (S&B chapter 8).

Each real step runs the boxed algorithm of section 8.2: (d) *direct RL*, its
Q-learning update; (e) *model learning*, ``Model(s, a) <- (r, s', terminated)``;
(f) *planning*, ``n`` more Q-learning updates on pairs drawn from experience,
with the outcome the model remembers (``n = 0``: Q-learning, to the last bit).
The model keeps one outcome per pair, so training refuses a stochastic world
(:func:`nondeterminism`). **Dyna-Q+** (section 8.3) adds ``kappa * sqrt(tau)``
to each planned reward, ``tau`` the real steps since the pair was last tried.
Planning draws from its own generator (:func:`planning_rng`), so the real
trajectory cannot depend on ``n`` until the values do.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from rlcourse.core.config import QLearningConfig
from rlcourse.core.environments import Resolved, encoder
from rlcourse.core.exploration import agent_rng, epsilon_greedy, epsilon_schedule
from rlcourse.core.training import take_turns
from rlcourse.core.update import q_update
from rlcourse.core.validation import check_int, check_range

#: Sutton & Barto's settings for Figure 8.2 on the Dyna maze (Example 8.1); the
#: book compares planning_steps 0, 5 and 50 over 30 runs.
DYNA_MAZE_CONFIG = QLearningConfig(
    episodes=50, alpha=0.1, gamma=0.95,
    epsilon_start=0.1, epsilon_end=0.1, epsilon_decay=1.0,
)  # fmt: skip


def planning_rng(seed: int) -> np.random.Generator:
    """The generator that draws the planning pairs for a training seed, seeded
    with ``(seed, 2)``: apart from the world's and the agent's (``(seed, 1)``)."""
    return np.random.default_rng([seed, 2])


def _draw(rng: np.random.Generator, choices: int) -> int:
    """An index below ``choices``: a draw from ``rng`` only if there is a choice."""
    return 0 if choices == 1 else int(rng.integers(0, choices))


class Model:
    """A deterministic model of the world: the last outcome of each pair tried.

    Args:
        n_states, n_actions: The size of the Q-table it serves.
        untried: Dyna-Q+'s footnote: a state's untried actions are in the
            model, leading back to the state with reward 0 (last tried at step 0).

    Attributes:
        outcomes: ``outcomes[s][a] = (reward, next_state, terminated)``, in
            the order first seen (states) and first tried (actions).
        last_tried: The real step at which each pair was last tried (0: never).
        steps: Real steps so far, the clock of ``tau``.

    Example:
        >>> model = Model(4, 2)
        >>> model.learn(3, 1, -1.0, 2, False)
        >>> model.outcomes, model.sample(np.random.default_rng(0))
        ({3: {1: (-1.0, 2, False)}}, (3, 1))
    """

    def __init__(self, n_states: int, n_actions: int, *, untried: bool = False):
        n_states = check_int("n_states", n_states, minimum=1)
        self.n_actions = check_int("n_actions", n_actions, minimum=1)
        self.untried = untried
        self.outcomes: dict[int, dict[int, tuple[float, int, bool]]] = {}
        self.last_tried = np.zeros((n_states, n_actions), dtype=np.int64)
        self.steps = 0

    def learn(
        self, state: int, action: int, reward: float, next_state: int, terminated: bool
    ) -> None:
        """Step (e): remember what ``action`` in ``state`` just did."""
        rows, columns = self.last_tried.shape
        state = check_int("state", state, 0, rows - 1)
        action = check_int("action", action, 0, columns - 1)
        next_state = check_int("next_state", next_state, 0, rows - 1)
        self.steps += 1
        if state not in self.outcomes:
            stay = (0.0, state, False)  # Dyna-Q+: untried actions lead back here
            actions = range(self.n_actions) if self.untried else ()
            self.outcomes[state] = {a: stay for a in actions}
        self.outcomes[state][action] = (reward, next_state, terminated)
        self.last_tried[state, action] = self.steps

    def sample(self, rng: np.random.Generator) -> tuple[int, int]:
        """A pair to plan on: a state seen, then one of its actions in the model."""
        if not self.outcomes:
            raise ValueError(
                "the model is empty: it must learn a real step (step (e)) before "
                "planning can draw from it (step (f))"
            )
        states = list(self.outcomes)
        state = states[_draw(rng, len(states))]
        actions = list(self.outcomes[state])
        return state, actions[_draw(rng, len(actions))]

    def bonus(self, state: int, action: int, kappa: float) -> float:
        """Dyna-Q+'s ``kappa * sqrt(tau)``, ``tau`` the steps since last tried."""
        return kappa * math.sqrt(self.steps - self.last_tried[state, action])


def dyna_q_step(
    q: np.ndarray, model: Model,
    state: int, action: int, reward: float, next_state: int, terminated: bool,
    n: int, alpha: float, gamma: float, rng: np.random.Generator,
    kappa: float = 0.0,
) -> float:  # fmt: skip
    """Learn from one real step, then plan ``n`` steps: steps (d)-(f) of the box.

    ``q`` and ``model`` are updated in place; ``rng`` is the planning generator
    (:func:`planning_rng`), ``kappa`` Dyna-Q+'s bonus weight (0: Dyna-Q).

    Example:
        >>> q, model = np.zeros((3, 2)), Model(3, 2)
        >>> dyna_q_step(q, model, 0, 1, 1.0, 2, True, n=3, alpha=0.5, gamma=0.9,
        ...             rng=planning_rng(0))  # the TD error of the real step
        1.0
        >>> float(q[0, 1])  # the real update, then 3 replays of it: 1 - 0.5**4
        0.9375
    """
    n = check_int("n", n, minimum=0)
    check_range("kappa", kappa, 0, math.inf)
    td_error = q_update(q, state, action, reward, next_state, terminated, alpha, gamma)
    model.learn(state, action, reward, next_state, terminated)
    for _ in range(n):
        s, a = model.sample(rng)
        r, s_next, ended = model.outcomes[s][a]
        if kappa > 0:
            r = r + model.bonus(s, a, kappa)
        q_update(q, s, a, r, s_next, ended, alpha, gamma)
    return td_error


def train_dyna_episode(
    env: gym.Env,
    q: np.ndarray,
    model: Model,
    epsilon: float,
    alpha: float,
    gamma: float,
    n: int,
    rng: np.random.Generator,
    plan_rng: np.random.Generator,
    seed: int | None = None,
    *,
    kappa: float = 0.0,
) -> tuple[float, int]:
    """Play one epsilon-greedy episode of Dyna-Q: (return, steps). Q-learning's
    loop with :func:`dyna_q_step` as the update; ``plan_rng`` draws the plans."""
    encode, _ = encoder(env, None)
    obs, _ = env.reset(seed=seed)
    state = encode(obs)
    total_reward, steps = 0.0, 0
    while True:
        action = epsilon_greedy(q[state], epsilon, rng)
        obs, r, terminated, truncated, _ = env.step(action)
        reward, next_state = float(r), encode(obs)
        dyna_q_step(q, model, state, action, reward, next_state, terminated,
                    n, alpha, gamma, plan_rng, kappa)  # fmt: skip
        total_reward += reward
        steps += 1
        if terminated or truncated:
            return total_reward, steps
        state = next_state


def nondeterminism(env: gym.Env) -> str | None:
    """Why a model that keeps one outcome per pair is wrong for ``env``, or None.

    Example:
        >>> print(nondeterminism(gym.make("FrozenLake-v1", is_slippery=False)))
        None
        >>> print(nondeterminism(gym.make("FrozenLake-v1")))
        state 0, action 0 has 2 outcomes: (0, 0.0, False), (4, 0.0, False)
    """
    world = env.unwrapped
    table = getattr(world, "P", None)
    if not isinstance(table, dict):
        return (
            "it has no transition table P that would show one outcome per pair "
            "(the toy-text worlds and the rlcourse mazes do)"
        )
    if getattr(world, "fickle_passenger", False):
        return "its fickle passenger changes destination at random, outside P"
    for state, row in table.items():
        for action, outcomes in row.items():
            live = sorted(
                {(int(s), float(r), bool(t)) for p, s, r, t in outcomes if p > 0}
            )
            if len(live) > 1:
                shown = ", ".join(map(str, live[:3])) + ", ..." * (len(live) > 3)
                return (
                    f"state {state}, action {action} has {len(live)} outcomes: {shown}"
                )
    return None


def check_deterministic(setup: Resolved) -> None:
    """Refuse to plan on a world where a pair has more than one outcome.

    Example:
        >>> from rlcourse.core.environments import resolve
        >>> check_deterministic(resolve("FrozenLake-v1", {"is_slippery": False}))
    """
    with setup.make() as env:
        reason = nondeterminism(env)
    if reason is not None:
        raise ValueError(
            f"Dyna-Q's model keeps only the last outcome of each (state, action) "
            f"pair, so on {setup.env_id} with env_kwargs={setup.env_kwargs!r} it "
            f"would plan as if one random outcome were certain: {reason}. Use a "
            f"deterministic world (FrozenLake-v1 with is_slippery=False, "
            f"CliffWalking-v1, Taxi-v4, the rlcourse mazes) or planning_steps=0."
        )


def train_reference(
    setup: Resolved, config: QLearningConfig, seeds: tuple[int, ...], bar
) -> tuple:
    """Dyna-Q on the real environment, as ``train`` checked it: ``(returns,
    lengths, q, done)``."""
    n_states, n_actions = setup.table_shape(config)
    q = np.full((len(seeds), n_states, n_actions), config.q_init)
    kappa = config.kappa or 0.0
    models = [Model(n_states, n_actions, untried=kappa > 0) for _ in seeds]
    rngs = [agent_rng(seed) for seed in seeds]
    plan_rngs = [planning_rng(seed) for seed in seeds]
    epsilons = epsilon_schedule(config)

    def play(i: int, env: gym.Env, k: int, first: int | None) -> tuple[float, int]:
        return train_dyna_episode(
            env, q[i], models[i], epsilons[k], config.alpha, config.gamma,
            config.planning_steps, rngs[i], plan_rngs[i], first, kappa=kappa,
        )  # fmt: skip

    returns, lengths, done = take_turns(setup, seeds, config.episodes, bar, play)
    return returns, lengths, q, done
