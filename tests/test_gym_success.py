"""Success on Gymnasium environments: info["is_success"] when given, else the documented rule.

The rule (``landmark_rl.agents.api.GYM_SUCCESS_RULES``) for the toy_text environments: the episode
ends by a terminating transition with the best reward of any terminating transition of their
tabular model ``P`` (FrozenLake: the goal, not a hole; CliffWalking: the goal; Taxi: the drop-off).
"""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

import landmark_rl as lrl
from landmark_rl.cli import main

#: One-step Sarsa with a fixed exploration rate: learns these small envs in a few hundred episodes.
ONE_STEP = lrl.LearningParams(
    alpha=0.5, gamma=0.99, lam=0.0, epsilon_schedule="constant", epsilon_start=0.1
)


def test_frozen_lake_slippery_success_rate_is_the_fraction_of_episodes_with_return_1():
    env = gym.make("FrozenLake-v1")  # is_slippery=True by default
    assert env.unwrapped.spec.kwargs.get("is_slippery", True)
    result = lrl.learn(env, "sarsa_lambda", episodes=1500, seed=0, params=ONE_STEP)
    summary = result.summary()
    reached_goal = result.returns == 1.0
    # Holes end episodes with reward 0: they must not count (the old rule counted every end).
    assert 0.05 < reached_goal.mean() < 0.95
    np.testing.assert_array_equal(result.success, reached_goal)
    assert summary["success_rate"] == pytest.approx(reached_goal.mean())
    assert summary["success_rule"] == "best_terminal_reward"


def test_frozen_lake_gym_target_string_gives_the_same_run_as_the_env_object():
    by_string = lrl.learn("gym:FrozenLake-v1", "sarsa_lambda", episodes=200, seed=3)
    by_env = lrl.learn(gym.make("FrozenLake-v1"), "sarsa_lambda", episodes=200, seed=3)
    np.testing.assert_array_equal(by_string.steps, by_env.steps)
    np.testing.assert_array_equal(by_string.success, by_env.success)
    assert by_string.domain == "FrozenLake-v1"


class _RecordEnds(gym.Wrapper):
    """Records, per episode, whether it terminated and the reward of its last step."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.ends: list[tuple[bool, float]] = []
        self._last = (False, 0.0)

    def reset(self, **kwargs):
        if self._started:
            self.ends.append(self._last)
        self._started = True
        return self.env.reset(**kwargs)

    _started = False

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._last = (bool(terminated), float(reward))
        return obs, reward, terminated, truncated, info

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        ends = [*self.ends, self._last]
        return np.array([t for t, _ in ends]), np.array([r for _, r in ends])


def test_cliff_walking_success_is_reaching_the_goal_although_its_reward_is_negative():
    # Every CliffWalking step pays -1, the goal too; the cliff sends the agent back to the start
    # without ending the episode. With a cap of 40 steps, episodes end at the goal or at the cap.
    env = _RecordEnds(gym.make("CliffWalking-v1"))
    params = ONE_STEP.replace(max_steps=40)
    result = lrl.learn(env, "sarsa_lambda", episodes=300, seed=0, params=params)
    terminated, last_reward = env.finish()
    assert result.success_rule == "best_terminal_reward"
    assert 0 < result.success.sum() < len(result.success)  # both outcomes occur
    np.testing.assert_array_equal(result.success, terminated)
    assert (last_reward[result.success] == -1).all()


def test_taxi_success_is_the_drop_off_not_the_time_limit_nor_an_illegal_drop_off():
    env = _RecordEnds(gym.make("Taxi-v4"))
    result = lrl.learn(env, "sarsa_lambda", episodes=150, seed=0, params=ONE_STEP)
    terminated, last_reward = env.finish()
    assert result.success_rule == "best_terminal_reward"
    assert 0 < result.success.sum() < len(result.success)  # both outcomes occur
    np.testing.assert_array_equal(result.success, terminated & (last_reward == 20))
    np.testing.assert_array_equal(result.success, result.steps < 200)  # else its TimeLimit


class _OneStepEnv(gym.Env):
    """Ends after one step with reward 1; says is_success=False unless told otherwise."""

    observation_space = spaces.Discrete(1)
    action_space = spaces.Discrete(1)

    def __init__(self, info: dict | None = None, terminated: bool = True) -> None:
        self._info = {"is_success": False} if info is None else info
        self._terminated = terminated

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return 0, {}

    def step(self, action):
        return 0, 1.0, self._terminated, not self._terminated, dict(self._info)


def test_info_is_success_wins_over_the_reward():
    result = lrl.learn(_OneStepEnv(), "sarsa_lambda", episodes=5, seed=0)
    assert result.success_rule == "info_is_success"
    assert not result.success.any()
    truncated_success = lrl.learn(
        _OneStepEnv({"is_success": True}, terminated=False), "sarsa_lambda", episodes=5, seed=0
    )
    assert truncated_success.success.all()


def test_without_info_and_without_a_tabular_model_a_positive_terminal_reward_is_success():
    result = lrl.learn(_OneStepEnv(info={}), "sarsa_lambda", episodes=5, seed=0)
    assert result.success_rule == "terminated_positive_reward"
    assert result.success.all()
    truncated = lrl.learn(_OneStepEnv(info={}, terminated=False), "sarsa_lambda", episodes=5)
    assert not truncated.success.any()  # a time limit is never a success without info


def test_models_report_the_goal_state_rule():
    result = lrl.learn("four_rooms", "sarsa_lambda", episodes=20, seed=0)
    assert result.summary()["success_rule"] == "goal_state"


def test_run_json_names_the_success_rule(capsys):
    status = main(
        ["run", "gym:FrozenLake-v1", "--algorithm", "sarsa_lambda", "--episodes", "50", "--json"]
    )
    assert status == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["success_rule"] == "best_terminal_reward"
    assert summary["success_rate"] <= 1.0
