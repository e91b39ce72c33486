"""The fully observable optimum: hand-made MDPs with known answers, and the five paper domains
against an independent value iteration written here (plain Python, Gauss-Seidel)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from landmark_rl.baselines import fully_observable, optimal_steps
from landmark_rl.domains import load_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP
from small_models import corridor


def slip_model(p_fast: float, p_slow: float, reward: float = 1.0) -> FinitePOMDP:
    """State 0 (start), 1 (terminal goal). Action 0 reaches 1 w.p. p_fast, action 1 w.p. p_slow;
    otherwise the agent stays. Reaching the goal pays ``reward``."""
    a = [0, 0, 1, 1, 0, 1]
    s = [0, 0, 0, 0, 1, 1]
    s2 = [1, 0, 1, 0, 1, 1]
    p = [p_fast, 1 - p_fast, p_slow, 1 - p_slow, 1.0, 1.0]
    return FinitePOMDP.from_triples(
        2, 2, 1,
        transitions=(a, s, s2, p),
        observations=([0, 0, 1, 1], [0, 1, 0, 1], [0, 0, 0, 0], [1.0] * 4),
        rewards=([0, 1], [0, 0], [1, 1], [reward, reward]),
        start=[1.0, 0.0], terminal=[False, True], discount=0.9,
    )  # fmt: skip


def test_corridor_needs_n_minus_one_steps():
    opt = optimal_steps(corridor(7))
    assert opt.steps == pytest.approx(6.0, abs=1e-12)
    assert opt.state_steps.tolist() == pytest.approx([6, 5, 4, 3, 2, 1, 0])
    assert opt.q_steps[0].tolist() == pytest.approx([6.0, 7.0])  # east, then west (wall: stay)
    assert opt.discounted_return == 0.0  # the corridor has no rewards


def test_slip_mdp_geometric_answers():
    opt = optimal_steps(slip_model(0.25, 0.1), gamma=0.9)
    assert opt.steps == pytest.approx(4.0, rel=1e-10)  # 1 / 0.25
    assert opt.q_steps[0, 1] == pytest.approx(1 + 0.9 * 4.0, rel=1e-10)
    # V = p r + γ (1 - p) V → V = p r / (1 - γ (1 - p))
    assert opt.discounted_return == pytest.approx(0.25 / (1 - 0.9 * 0.75), rel=1e-10)


def test_discount_and_reward_sign_change_the_best_action():
    # With a cost on reaching the goal the discounted optimum prefers to postpone it: the slow
    # action; the min-steps policy still takes the fast one.
    opt = optimal_steps(slip_model(0.5, 0.1, reward=-1.0), gamma=0.9)
    assert opt.q_values[0].argmax() == 1
    assert opt.q_steps[0].argmin() == 0
    assert opt.steps == pytest.approx(2.0, rel=1e-10)


def test_unreachable_terminal_is_infinite():
    # State 1 is a trap (absorbing, not terminal); state 2 the goal; start split between 0 and 1.
    model = FinitePOMDP.from_triples(
        3, 1, 1,
        transitions=([0, 0, 0], [0, 1, 2], [2, 1, 2], [1.0, 1.0, 1.0]),
        observations=([0, 0, 0], [0, 1, 2], [0, 0, 0], [1.0] * 3),
        start=[0.5, 0.5, 0.0], terminal=[False, False, True], discount=0.5,
    )  # fmt: skip
    opt = optimal_steps(model)
    assert opt.state_steps[0] == 1.0
    assert math.isinf(opt.state_steps[1])
    assert math.isinf(opt.steps)


def test_bad_gamma_is_one_line_error():
    with pytest.raises(LandmarkRLError, match="gamma must lie"):
        optimal_steps(corridor(3), gamma=1.5)


def independent_min_steps(model: FinitePOMDP) -> float:
    """Gauss-Seidel value iteration over the transition triples, in plain Python."""
    S, A = model.n_states, model.n_actions
    succ: dict[tuple[int, int], list[tuple[int, float]]] = {}
    for a, s, s2, p in zip(*model.transition_triples(), strict=True):
        succ.setdefault((int(s), int(a)), []).append((int(s2), float(p)))
    terminal = [bool(x) for x in model.terminal]
    v = [0.0] * S
    for _ in range(100_000):
        worst = 0.0
        for s in range(S):
            if terminal[s]:
                continue
            best = min(1.0 + sum(p * v[s2] for s2, p in succ[(s, a)]) for a in range(A))
            worst = max(worst, abs(best - v[s]))
            v[s] = best
        if worst < 1e-11:
            break
    return sum(float(p) * v[s] for s, p in enumerate(model.start) if p > 0)


#: The issue's numbers, as printed there (the test rounds ours to the same digits).
ISSUE_NUMBERS = {
    "four_rooms": "12.4",
    "zigzag": "46.0",
    "virtual_office": "20.8",
    "large_landmark_grid": "38.25",
    "elevator_escape": "27.1",
}


@pytest.mark.parametrize("domain", list(ISSUE_NUMBERS))
def test_paper_domains_match_independent_value_iteration(domain):
    model = load_domain(domain)
    ours = optimal_steps(model).steps
    assert ours == pytest.approx(independent_min_steps(model), abs=1e-6)
    printed = ISSUE_NUMBERS[domain]
    digits = len(printed.split(".")[1])
    assert f"{ours:.{digits}f}" == printed


def test_fully_observable_sees_the_state():
    model = load_domain("four_rooms")
    mdp = fully_observable(model)
    assert mdp.n_observations == model.n_states
    assert (mdp.emission_matrix.toarray() == np.eye(model.n_states, dtype=bool)).all()
    assert optimal_steps(mdp).steps == pytest.approx(optimal_steps(model).steps, abs=1e-12)
    assert mdp.transition_triples()[3].tolist() == model.transition_triples()[3].tolist()


def lava_model() -> FinitePOMDP:
    """Start 0; action 0 steps into lava (state 1, terminal, not a goal), action 1 walks
    0 → 2 → 3 (the goal)."""
    return FinitePOMDP.from_triples(
        4, 2, 1,
        transitions=([0, 1, 0, 1, 0, 1, 0, 1], [0, 0, 1, 1, 2, 2, 3, 3],
                     [1, 2, 1, 1, 1, 3, 3, 3], [1.0] * 8),
        observations=([0] * 4 + [1] * 4, [0, 1, 2, 3] * 2, [0] * 8, [1.0] * 8),
        start=[1.0, 0, 0, 0], terminal=[False, True, False, True], goal=[False, False, False, True],
    )  # fmt: skip


def test_steps_count_to_a_goal_unless_asked_for_any_terminal():
    model = lava_model()
    assert optimal_steps(model).steps == pytest.approx(2.0)  # around the lava to the goal
    assert optimal_steps(model, to="terminal").steps == pytest.approx(1.0)  # into the lava
    assert math.isinf(optimal_steps(model).state_steps[1])  # the lava is a dead end
    with pytest.raises(LandmarkRLError, match="to must be one of"):
        optimal_steps(model, to="anywhere")
