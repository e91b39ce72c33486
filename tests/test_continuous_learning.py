"""Learning on discretised continuous envs: the compiled kernel equals its plain-Python
reference bit for bit; ``learn()`` and the CLI take ``gym:`` Box targets."""

from __future__ import annotations

import json

import numpy as np
import pytest

from landmark_rl.agents import learn
from landmark_rl.agents.api import make_gym_env
from landmark_rl.agents.continuous import compiled_run, python_loop_run, reference_run
from landmark_rl.agents.params import RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK, LearningParams
from landmark_rl.cli import main
from landmark_rl.errors import LandmarkRLError

TARGETS = [
    "gym:CartPole-v1?observe=0,2&bins=6",
    "gym:MountainCar-v0?bins=8",
    "gym:Acrobot-v1?observe=0,1,2,3&bins=3",
]


@pytest.mark.parametrize("target_text", TARGETS)
@pytest.mark.parametrize("rule", [RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK])
def test_kernel_equals_reference_bit_for_bit(target_text, rule):
    target = make_gym_env(target_text)
    params = LearningParams(max_steps=300)
    n = 12
    epsilons = params.epsilons(n)
    # Some landmarks so that SarsaLandmark's landmark branch runs too.
    landmark = np.zeros(target.n_observations, dtype=bool)
    landmark[:: max(1, target.n_observations // 5)] = True
    q_kernel = np.zeros((target.n_observations, target.n_actions))
    q_ref = q_kernel.copy()
    got = compiled_run(target, rule, params, q_kernel, landmark, epsilons, np.random.default_rng(3))
    want = reference_run(target, rule, params, q_ref, landmark, epsilons, np.random.default_rng(3))
    assert np.array_equal(got.steps, want.steps)
    assert np.array_equal(got.returns, want.returns)
    assert np.array_equal(got.success, want.success)
    assert np.array_equal(q_kernel.view(np.int64), q_ref.view(np.int64))
    assert np.abs(q_kernel).max() > 0


def test_recorded_trajectory_equals_the_reference():
    target = make_gym_env(TARGETS[0])
    params = LearningParams(max_steps=200)
    args = (target, RULE_SARSA_LANDMARK, params)
    mask = np.zeros(target.n_observations, dtype=bool)
    q1 = np.zeros((target.n_observations, target.n_actions))
    q2 = q1.copy()
    got = compiled_run(*args, q1, mask, np.array([0.3]), np.random.default_rng(5), record=True)
    want = reference_run(*args, q2, mask, np.array([0.3]), np.random.default_rng(5), record=True)
    assert np.array_equal(got.observations, want.observations)
    assert np.array_equal(got.actions, want.actions)
    assert len(got.observations) == got.steps[0] + 1


def test_learn_is_reproducible_and_learns_cartpole():
    a = learn("gym:CartPole-v1", "sarsa_lambda", episodes=400, seed=11)
    b = learn("gym:CartPole-v1", "sarsa_lambda", episodes=400, seed=11)
    assert np.array_equal(a.steps, b.steps) and np.array_equal(a.q, b.q)
    assert a.domain == "gym:CartPole-v1" and a.success_rule == "reached_time_limit"
    # A uniformly random CartPole policy lasts about 22 steps; learning must beat that clearly.
    assert a.steps[-100:].mean() > 2 * 22


def test_ddcf_on_discretised_observations_has_no_ground_truth():
    result = learn("gym:Acrobot-v1?observe=0,1,2,3&bins=4", "sarsa_landmark_ddcf", episodes=60)
    assert result.discovery is not None
    assert np.isnan(result.discovery.precision) and np.isnan(result.discovery.recall)
    assert set(result.landmark_episodes) == set(result.landmarks.tolist())


def test_mdd_refused_with_one_line():
    with pytest.raises(LandmarkRLError, match="needs the true observation graph") as info:
        learn("gym:CartPole-v1", "sarsa_landmark_mdd", episodes=5)
    assert "\n" not in str(info.value)


def test_python_loop_for_other_box_envs(capsys, monkeypatch):
    monkeypatch.setattr("landmark_rl.agents.continuous._said_slow", set())
    result = learn("gym:Pendulum-v1?actions=3&bins=4", "sarsa_lambda", episodes=2, seed=0)
    assert result.steps.tolist() == [200, 200]
    err = capsys.readouterr().err
    assert err.count("no compiled dynamics") == 1
    learn("gym:Pendulum-v1?actions=3&bins=4", "sarsa_lambda", episodes=1, seed=0)
    assert "no compiled dynamics" not in capsys.readouterr().err  # said once


def test_python_loop_on_cartpole_runs_gymnasiums_step():
    target = make_gym_env("gym:CartPole-v1?observe=2,3&bins=5")
    params = LearningParams(max_steps=500)
    q = np.zeros((target.n_observations, target.n_actions))
    batch = python_loop_run(
        target, RULE_SARSA_LAMBDA, params, q, np.zeros(25, bool), params.epsilons(5),
        np.random.default_rng(0),
    )  # fmt: skip
    assert (batch.steps > 0).all() and np.array_equal(batch.returns, batch.steps.astype(float))


@pytest.mark.parametrize("command", ["run"])
def test_cli_run_plain_cartpole(command, capsys):
    code = main([command, "gym:CartPole-v1", "--episodes", "50", "--json", "--no-progress"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["domain"] == "gym:CartPole-v1" and summary["episodes"] == 50


def test_cli_refuses_pendulum_with_one_line(capsys):
    code = main(["run", "gym:Pendulum-v1", "--episodes", "5"])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "actions=N" in err and "\n" not in err
