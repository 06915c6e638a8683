"""check_mdp_design passes worlds that make each route, and names the route of others.

The right answers are found here by value iteration over a grid of choices,
not typed in: each route the exercise asks for must have some, and each
wrong choice's message must name the route that value iteration gives it.
"""

import itertools

import numpy as np
import pytest

from rlcourse import checks
from rlcourse.checks.value_iteration import ASKED, check_mdp_design, hint
from rlcourse.core import design_grid
from rlcourse.core.design_grid import (
    CLIFF,
    CLOSE_RISKY,
    CLOSE_SAFE,
    DISTANT_RISKY,
    DISTANT_SAFE,
    NEVER,
    ROUTES,
)
from rlcourse.core.planning import value_iteration

GAMMAS = (0.1, 0.3, 0.5, 0.7, 0.9, 0.99)
NOISES = (0.0, 0.1, 0.2, 0.4)
LIVING = (-5.0, -1.0, 0.0, 0.5, 2.0)


def _routes():
    found = {}
    for choice in itertools.product(GAMMAS, NOISES, LIVING):
        route = design_grid.optimal_route(*choice)
        found.setdefault(route.name, []).append(choice)
    return found


#: Every choice of the grid above, by the route it gives (None: a tie).
FOUND = _routes()


def answer(**override):
    """A dict of right answers, found by value iteration, with ``override``."""
    worlds = {letter: FOUND[route][0] for letter, route in ASKED.items()}
    return {**worlds, **override}


def rejected(worlds, *fragments):
    with pytest.raises(checks.ExerciseError) as info:
        check_mdp_design(lambda: worlds)
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in:\n{message}"
    return message


def test_every_route_is_made_by_some_choice():
    assert set(ROUTES) <= set(FOUND), set(ROUTES) - set(FOUND)


def test_cs188s_answers_give_their_routes():
    # CS188's answers to question 3 (discount, noise, living reward) fit here too.
    assert design_grid.optimal_route(0.3, 0.0, 0.0).name == CLOSE_RISKY
    assert design_grid.optimal_route(0.3, 0.2, 0.0).name == CLOSE_SAFE
    assert design_grid.optimal_route(0.9, 0.0, 0.0).name == DISTANT_RISKY
    assert design_grid.optimal_route(0.9, 0.2, 0.0).name == DISTANT_SAFE
    assert design_grid.optimal_route(0.9, 0.2, 2.0).name == NEVER


@pytest.mark.parametrize("index", [0, -1])
def test_right_answers_pass(index):
    worlds = {letter: FOUND[route][index] for letter, route in ASKED.items()}
    verdict = check_mdp_design(lambda: worlds)
    assert verdict and repr(verdict) == "✓ mdp_design passes all 3 checks"


def test_numpy_numbers_and_lists_pass():
    worlds = {k: [np.float64(x) for x in v] for k, v in answer().items()}
    assert check_mdp_design(lambda: worlds)


@pytest.mark.parametrize(
    ("letter", "route"),
    [(letter, route) for letter in ASKED for route in ROUTES if route != ASKED[letter]],
)
def test_a_wrong_choice_names_the_route_it_gives(letter, route):
    choice = FOUND[route][0]
    message = rejected(answer(**{letter: choice}), f"got:      {route}:", "hint: ")
    assert f"case '{letter}: {ASKED[letter]}'" in message
    assert hint(ASKED[letter], route) in message
    assert (
        design_grid.picture(design_grid.optimal_route(*choice).cells)
        .split("\n")[3]
        .strip()
        in message
    )  # the route, drawn


def test_the_hints_say_which_parameter_moves_the_route():
    assert hint(CLOSE_RISKY, DISTANT_RISKY).startswith("lower gamma")
    assert hint(DISTANT_SAFE, CLOSE_SAFE).startswith("raise gamma")
    assert "raise the noise" in hint(DISTANT_SAFE, DISTANT_RISKY)
    assert "lower the noise" in hint(CLOSE_RISKY, CLOSE_SAFE)
    assert "living reward positive" in hint(NEVER, DISTANT_SAFE)
    assert "living reward smaller" in hint(DISTANT_SAFE, NEVER)
    assert "less negative" in hint(CLOSE_RISKY, CLIFF)


def test_the_route_is_that_of_value_iteration_itself():
    # The route follows the greedy policy of the package's value_iteration.
    gamma, noise, living = FOUND[DISTANT_SAFE][0]
    q = value_iteration(design_grid.transitions(noise, living), gamma)
    assert design_grid.route_of(q).name == DISTANT_SAFE
    path = design_grid.optimal_route(gamma, noise, living).cells
    assert path[0] == design_grid.START and path[1] == (2, 0)  # up, off the cliff row


@pytest.mark.parametrize(
    ("choice", "tied"),
    [
        ((0.9, 0.2, 1.0), (DISTANT_SAFE, NEVER)),  # 1 / (1 - 0.9) = 10, the +10
        ((1.0, 0.0, 0.0), (DISTANT_RISKY, DISTANT_SAFE, NEVER)),  # waiting is free
        ((0.0, 0.0, 0.0), ROUTES[:5]),  # gamma 0: only the next reward counts
    ],
)
def test_a_tie_is_named_with_the_routes_it_leaves_open(choice, tied):
    route = design_grid.optimal_route(*choice)
    assert route.name is None and set(tied) <= set(route.ties)
    message = rejected(answer(c=choice), "a tie", "break the tie", *tied)
    assert "case 'c: " in message


def test_gamma_one_with_a_positive_living_reward_is_refused_at_once():
    with pytest.raises(ValueError, match="no limit"):
        design_grid.solve(1.0, 0.2, 0.5)
    rejected(answer(c=(1.0, 0.2, 0.5)), "no limit", "gamma < 1")


def test_a_gamma_too_close_to_one_stops_within_the_sweeps():
    with pytest.raises(RuntimeError, match="did not converge"):
        design_grid.solve(0.99999, 0.2, 1.0)
    rejected(answer(c=(0.99999, 0.2, 1.0)), "did not converge", "0.999")


@pytest.mark.parametrize(
    ("choice", "says"),
    [
        ((1.5, 0.0, 0.0), "`gamma` must be in [0, 1], got 1.5"),
        ((-0.1, 0.0, 0.0), "`gamma` must be in [0, 1], got -0.1"),
        ((0.9, 1.0, 0.0), "`noise` must be in [0, 1), got 1.0"),
        ((0.9, -0.2, 0.0), "`noise` must be in [0, 1), got -0.2"),
        ((0.9, 0.2, float("inf")), "`living_reward` must be a finite number, got inf"),
        ((0.9, 0.2, float("nan")), "`living_reward` must be a finite number, got nan"),
        ((float("nan"), 0.2, 0.0), "`gamma` must be in [0, 1], got nan"),
        (("0.9", 0.2, 0.0), "`gamma` must be a number in [0, 1], got '0.9' (str)"),
        ((0.9, True, 0.0), "`noise` must be a number in [0, 1), got True (bool)"),
        ((0.9, 0.2, None), "`living_reward` must be a finite number, got None"),
    ],
)
def test_bad_numbers_are_refused_naming_the_argument_and_the_range(choice, says):
    rejected(answer(a=choice), says, "gamma in [0, 1], noise in [0, 1)")
    with pytest.raises((TypeError, ValueError)) as info:
        design_grid.check_design(*choice)
    assert says in str(info.value)


@pytest.mark.parametrize(
    ("got", "says"),
    [
        ([0.3, 0.0, 0.0], "a dict"),
        ({"b": (0.9, 0.2, 0.0)}, "the keys 'a', 'b', 'c'"),
        ({**answer(), "a": (0.3, 0.0)}, "three numbers"),
        ({**answer(), "a": 0.3}, "three numbers"),
    ],
)
def test_a_wrong_shape_is_refused(got, says):
    rejected(got, says)


def test_not_written_yet_is_one_line():
    def stub():
        raise NotImplementedError("Exercise: write it")

    verdict = check_mdp_design(stub)
    assert not verdict and "not written yet" in repr(verdict)


def test_it_is_exported_next_to_the_other_checks():
    assert checks.check_mdp_design is check_mdp_design
    assert "check_mdp_design" in checks.__all__


def test_the_model_is_a_table_value_iteration_reads():
    P = design_grid.transitions(noise=0.2, living_reward=-1.0)
    assert sorted(P) == list(range(design_grid.ROWS * design_grid.COLUMNS))
    for state, actions in P.items():
        for outcomes in actions.values():
            assert np.isclose(sum(p for p, *_ in outcomes), 1.0), state
    # From S, up: 0.8 up, 0.1 right (along the cliff), 0.1 left (a wall: stays).
    start = design_grid.START[0] * design_grid.COLUMNS + design_grid.START[1]
    assert P[start][design_grid.UP] == [
        (0.8, start - 5, -1.0, False),
        (0.1, start + 1, -1.0, False),
        (0.1, start, -1.0, False),
    ]
    assert design_grid.transitions(0.0, 0.0)[start][design_grid.DOWN] == [
        (1.0, start + 5, -10.0, True)  # into the cliff
    ]
