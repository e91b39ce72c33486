"""The baselines: sarsa_state, sarsa_window and qmdp — kernel ≡ plain-Python reference (steps,
returns, success, Q bits), sarsa_window with k = 1 ≡ sarsa_lambda, the acceptance levels of the
fully observable learner and of QMDP, and the greedy evaluation of any learned result."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from landmark_rl.agents import LearningParams, learn
from landmark_rl.agents.history import (
    HISTORY_KERNELS,
    WT_WINDOW,
    HistoryTable,
    run_window_episodes,
)
from landmark_rl.agents.kernels import WINDOW
from landmark_rl.agents.params import RULE_SARSA_LAMBDA
from landmark_rl.agents.qmdp import run_qmdp_episodes
from landmark_rl.agents.reference import reference_qmdp_run, reference_run, reference_window_run
from landmark_rl.baselines import fully_observable, optimal_steps
from landmark_rl.cli import main
from landmark_rl.domains import load_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP
from test_agents_exact import slow_goal_pomdp


def window_kernel_run(model, params, epsilons, seed, rows=2, kernel=None):
    table = HistoryTable.empty(model.n_actions, rows=rows)  # small: the table must grow
    out = run_window_episodes(
        np.random.default_rng(seed), model.kernel_arrays, table, epsilons, params,
        alpha=params.alpha, max_steps=params.max_steps, kernel=kernel,
    )  # fmt: skip
    return out, table


def assert_same_bits(a, b):
    assert a.shape == b.shape
    np.testing.assert_array_equal(a.view(np.int64), b.view(np.int64))


@pytest.mark.parametrize("kernel", list(HISTORY_KERNELS))
@pytest.mark.parametrize(
    ("window", "actions", "max_steps"),
    [(1, True, 3 * WINDOW), (2, True, 3 * WINDOW), (2, False, 3 * WINDOW), (3, True, 400)],
)
def test_window_kernel_is_bit_identical_to_the_reference(window, actions, max_steps, kernel):
    model = slow_goal_pomdp(3)
    params = LearningParams(alpha=0.3, window=window, window_actions=actions, max_steps=max_steps)
    epsilons = params.epsilons(6)
    (steps, returns, success), table = window_kernel_run(model, params, epsilons, 11, kernel=kernel)
    ref_steps, ref_returns, ref_success, ref_q, windows = reference_window_run(
        model, params, epsilons, np.random.default_rng(11)
    )
    np.testing.assert_array_equal(steps, ref_steps)
    np.testing.assert_array_equal(returns, ref_returns)
    np.testing.assert_array_equal(success, ref_success)
    assert_same_bits(table.q, ref_q)
    assert table.n_rows == len(windows) > 2  # the table grew past its first rows
    young = WINDOW if kernel == "window" else WT_WINDOW
    if max_steps > young:
        assert steps.max() > young  # traces left the eager window: the lazy path ran


def test_window_of_one_is_sarsa_lambda_bit_for_bit():
    params = LearningParams(window=1)
    window = learn("four_rooms", "sarsa_window", episodes=300, seed=4, params=params)
    plain = learn("four_rooms", "sarsa_lambda", episodes=300, seed=4, params=params)
    np.testing.assert_array_equal(window.steps, plain.steps)
    np.testing.assert_array_equal(window.returns, plain.returns)
    np.testing.assert_array_equal(window.success, plain.success)
    observation_of_row = window.windows[:, 0]
    assert_same_bits(window.q, plain.q[observation_of_row])
    unseen = np.setdiff1d(np.arange(plain.q.shape[0]), observation_of_row)
    assert (plain.q[unseen] == 0).all()


def test_window_keys_are_the_last_observations_and_actions():
    result = learn("four_rooms", "sarsa_window", episodes=20, seed=1)
    assert result.rows == "windows"
    assert result.windows.shape == (result.q.shape[0], 3)  # o_{t-1}, o_t, a_{t-1}
    assert len({tuple(w) for w in result.windows}) == len(result.windows)
    starts = result.windows[result.windows[:, 0] == -1]
    assert len(starts) and (starts[:, 2] == -1).all()  # padding before the start
    assert (result.windows[:, 1] >= 0).all()


def test_window_cap_is_refused_in_one_line():
    params = LearningParams(window=3, window_cap=50)
    with pytest.raises(LandmarkRLError, match="window_cap=50") as error:
        learn("four_rooms", "sarsa_window", episodes=50, seed=0, params=params)
    assert "\n" not in str(error.value)


def test_window_codes_too_large_for_int64_are_refused():
    params = LearningParams(window=20)
    with pytest.raises(LandmarkRLError, match="more than int64 holds"):
        learn("elevator_escape", "sarsa_window", episodes=2, seed=0, params=params)


def test_sarsa_state_is_sarsa_lambda_on_the_fully_observable_model():
    model = load_domain("zigzag")
    params = LearningParams(max_steps=3 * WINDOW)
    result = learn(model, "sarsa_state", episodes=4, seed=2, params=params)
    mdp = fully_observable(model)
    steps, returns, success, q = reference_run(
        mdp, RULE_SARSA_LAMBDA, params.replace(episodes=4),
        np.zeros(mdp.n_observations, dtype=bool), params.epsilons(4), np.random.default_rng(2),
    )  # fmt: skip
    np.testing.assert_array_equal(result.steps, steps)
    np.testing.assert_array_equal(result.returns, returns)
    np.testing.assert_array_equal(result.success, success)
    assert_same_bits(result.q, q)
    assert result.rows == "states" and result.q.shape == (model.n_states, model.n_actions)


def test_sarsa_state_learns_close_to_the_optimum_on_four_rooms():
    # The paper protocol (2000 episodes, §4.2 parameters), 5 seeds.
    optimum = optimal_steps(load_domain("four_rooms")).steps
    last100, greedy = [], []
    for seed in range(5):
        result = learn("four_rooms", "sarsa_state", seed=seed)
        last100.append(result.steps[-100:].mean())
        greedy.append(result.evaluate(episodes=200, seed=100 + seed).mean_steps)
    assert np.mean(last100) <= 1.2 * optimum
    assert np.mean(greedy) <= 1.2 * optimum
    assert np.mean(greedy) >= optimum - 1.0  # no learner beats the optimum beyond noise


@pytest.mark.parametrize("domain", ["four_rooms", "zigzag", "elevator_escape"])
@pytest.mark.parametrize("epsilon", [0.0, 0.2])
def test_qmdp_kernel_is_bit_identical_to_the_reference(domain, epsilon):
    model = load_domain(domain)
    q_star = optimal_steps(model, gamma=0.9).q_values
    epsilons = np.full(4, epsilon)
    ours = run_qmdp_episodes(np.random.default_rng(6), model, q_star, epsilons, 300)
    ref = reference_qmdp_run(model, q_star, epsilons, 300, np.random.default_rng(6))
    for a, b in zip(ours, ref, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("domain", ["four_rooms", "zigzag"])
def test_qmdp_reaches_the_goal_in_almost_every_episode(domain):
    result = learn(domain, "qmdp", episodes=300, seed=0)
    assert result.success.mean() >= 0.95
    optimum = optimal_steps(load_domain(domain)).steps
    assert result.steps.mean() >= optimum - 2.0  # it cannot beat the fully observable optimum


def test_qmdp_epsilon_is_a_parameter():
    greedy = learn("four_rooms", "qmdp", episodes=200, seed=0)
    noisy = learn(
        "four_rooms", "qmdp", episodes=200, seed=0, params=LearningParams(qmdp_epsilon=0.5)
    )
    assert noisy.steps.mean() > greedy.steps.mean()


def test_evaluate_runs_the_final_policy_without_learning():
    result = learn("four_rooms", "sarsa_landmark", episodes=300, seed=0)
    q_before = result.q.copy()
    first = result.evaluate(episodes=50, seed=9)
    again = result.evaluate(episodes=50, seed=9)
    np.testing.assert_array_equal(first.steps, again.steps)
    assert_same_bits(result.q, q_before)
    assert first.episodes == 50 and len(first.success) == 50
    assert first.mean_steps == pytest.approx(first.steps.mean())


def never_reaching_model() -> FinitePOMDP:
    """State 0 loops under every action; the goal (state 1) is never reached."""
    return FinitePOMDP.from_triples(
        2, 2, 1,
        transitions=([0, 1, 0, 1], [0, 0, 1, 1], [0, 0, 1, 1], [1.0] * 4),
        observations=([0, 0, 1, 1], [0, 1, 0, 1], [0, 0, 0, 0], [1.0] * 4),
        start=[1.0, 0.0], terminal=[False, True],
    )  # fmt: skip


@pytest.mark.parametrize("algorithm", ["sarsa_lambda", "sarsa_state", "sarsa_window"])
def test_a_policy_that_never_reaches_the_goal_gets_the_cap_as_a_failure(algorithm):
    params = LearningParams(max_steps=20)
    result = learn(never_reaching_model(), algorithm, episodes=3, seed=0, params=params)
    evaluation = result.evaluate(episodes=4, seed=0, max_steps=30)
    assert evaluation.steps.tolist() == [30] * 4
    assert evaluation.success_rate == 0.0
    assert evaluation.to_dict()["mean_steps"] == 30.0


def test_evaluate_needs_a_model():
    """A Gym env without a tabular model cannot be evaluated (a tabular one, such as FrozenLake,
    is evaluated on its compiled model: tests/test_probe_session8.py)."""
    result = learn(_ModelFreeEnv(), "sarsa_lambda", episodes=3, seed=0)
    with pytest.raises(LandmarkRLError, match="needs a FinitePOMDP"):
        result.evaluate(episodes=2)


def test_baselines_refuse_a_gym_env():
    """A Gymnasium env without a tabular model has no states to learn on."""
    import gymnasium

    with pytest.raises(LandmarkRLError, match="needs a FinitePOMDP"):
        learn(_ModelFreeEnv(), "sarsa_state", episodes=3)
    # FrozenLake carries its tabular model P: the baseline runs on the compiled model.
    assert len(learn(gymnasium.make("FrozenLake-v1"), "sarsa_state", episodes=3).steps) == 3


def test_cli_runs_a_baseline_with_a_window_and_an_evaluation(capsys):
    import json

    argv = ["run", "four_rooms", "--algorithm", "sarsa_window", "--window", "3", "--episodes"]
    assert main([*argv, "40", "--evaluate", "10", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["params"]["window"] == 3
    assert 0.0 <= data["greedy_success_rate"] <= 1.0
    assert data["greedy_mean_steps"] > 0


def test_unknown_history_kernel_is_an_error():
    model = slow_goal_pomdp(1)
    with pytest.raises(LandmarkRLError, match="kernel must be one of"):
        window_kernel_run(model, LearningParams(), np.zeros(1), 0, kernel="nope")


class _ModelFreeEnv(gymnasium.Env):
    """Discrete spaces and no tabular model ``P``: only the live loop can play it."""

    observation_space = gymnasium.spaces.Discrete(2)
    action_space = gymnasium.spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return 0, {}

    def step(self, action):
        return 1, 1.0, True, False, {}
