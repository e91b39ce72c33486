"""``sarsa_window`` on compiled continuous envs: the kernel equals its plain-Python reference bit
for bit (steps, returns, Q bits, rows in first-seen order), and ``learn()`` runs it."""

from __future__ import annotations

import numpy as np
import pytest

from landmark_rl.agents import learn
from landmark_rl.agents.api import make_gym_env
from landmark_rl.agents.continuous_window import compiled_window_run, reference_window_run
from landmark_rl.agents.history import HistoryTable, decode_window
from landmark_rl.agents.params import LearningParams
from landmark_rl.errors import LandmarkRLError

TARGETS = [
    "gym:CartPole-v1?observe=0,2&bins=6",
    "gym:MountainCar-v0?bins=8",
    "gym:Acrobot-v1?observe=0,1,2,3&bins=3",
]


@pytest.mark.parametrize("target_text", TARGETS)
@pytest.mark.parametrize(("window", "with_actions"), [(2, True), (3, True), (3, False)])
def test_window_kernel_equals_reference_bit_for_bit(target_text, window, with_actions):
    target = make_gym_env(target_text)
    params = LearningParams(max_steps=300, window=window, window_actions=with_actions)
    epsilons = params.epsilons(12)
    # A small first table, so that the kernel's growth between episodes runs too.
    table = HistoryTable.empty(target.n_actions, rows=8)
    got = compiled_window_run(target, params, table, epsilons, np.random.default_rng(3))
    want, q_ref, windows = reference_window_run(target, params, epsilons, np.random.default_rng(3))
    assert np.array_equal(got.steps, want.steps)
    assert np.array_equal(got.returns, want.returns)
    assert np.array_equal(got.success, want.success)
    assert table.q.shape == q_ref.shape
    assert np.array_equal(table.q.view(np.int64), q_ref.view(np.int64))
    assert np.abs(q_ref).max() > 0
    decoded = [
        tuple(o + a)
        for o, a in (
            decode_window(c, target.n_observations, target.n_actions, window, with_actions)
            for c in table.keys[: table.n_rows]
        )
    ]
    assert decoded == windows


def test_window_one_is_sarsa_lambda_on_a_continuous_env():
    target = "gym:Acrobot-v1?bins=3"
    params = LearningParams(max_steps=500, window=1)
    window = learn(target, "sarsa_window", episodes=15, seed=4, params=params)
    sarsa = learn(target, "sarsa_lambda", episodes=15, seed=4, params=params)
    assert np.array_equal(window.steps, sarsa.steps)
    assert np.array_equal(window.returns, sarsa.returns)
    # Rows are the observations in first-seen order.
    rows = window.windows[:, 0]
    assert np.array_equal(window.q.view(np.int64), sarsa.q[rows].view(np.int64))


def test_learn_sarsa_window_on_acrobot_is_reproducible():
    params = LearningParams(max_steps=500, window=3)
    a = learn("gym:Acrobot-v1?bins=3", "sarsa_window", episodes=10, seed=7, params=params)
    b = learn("gym:Acrobot-v1?bins=3", "sarsa_window", episodes=10, seed=7, params=params)
    assert a.rows == "windows"
    assert a.windows.shape == (a.q.shape[0], 3 + 2)
    assert np.array_equal(a.steps, b.steps)
    assert np.array_equal(a.q.view(np.int64), b.q.view(np.int64))


def test_window_cap_refused_with_one_line():
    params = LearningParams(max_steps=200, window_cap=5)
    with pytest.raises(LandmarkRLError, match="window_cap=5"):
        learn("gym:Acrobot-v1?bins=3", "sarsa_window", episodes=3, seed=0, params=params)
