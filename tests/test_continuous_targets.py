"""Discretiser edges and ``gym:<id>?...`` target parsing."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

from landmark_rl.agents.api import make_gym_env
from landmark_rl.continuous.discretise import Discretiser, observation_index
from landmark_rl.continuous.target import DEFAULT_DISCRETISATION, ContinuousTarget
from landmark_rl.errors import LandmarkRLError


def disc(bins=(4, 3), low=(-1.0, 0.0), high=(1.0, 3.0), observe=(0, 2), n_dims=3):
    return Discretiser(np.array(observe), np.array(low), np.array(high), np.array(bins), n_dims)


def test_bins_edges_and_clipping():
    d = disc()
    assert d.n_observations == 12
    # dim 0: [-1, 1] in 4 bins; dim 2: [0, 3] in 3 bins; dim 1 hidden.
    assert d.index([-1.0, 99.0, 0.0]) == 0
    assert d.index([-0.5, 99.0, 0.0]) == 1 * 3  # the lower edge of a bin belongs to it
    assert d.index([1.0, 0.0, 3.0]) == 3 * 3 + 2  # the upper bound is in the last bin
    assert d.index([-50.0, 0.0, 50.0]) == 0 * 3 + 2  # outside the bounds: the edge bins
    assert d.index([math.inf, 0.0, -math.inf]) == 3 * 3 + 0
    assert d.bin_of(11) == (3, 2)
    assert np.allclose(d.centre(0), [-0.75, 0.5])


def test_hidden_dimension_does_not_change_the_index():
    d = disc()
    assert d.index([0.3, -5.0, 1.2]) == d.index([0.3, 5.0, 1.2])


def test_compiled_index_equals_python_index():
    d = disc(bins=(7, 5), low=(-1.3, -0.2), high=(0.9, 2.9))
    values = np.random.default_rng(0).uniform(-3, 4, size=(5000, 3))
    for row in values:
        assert observation_index(row, d.observe, d.low, d.high, d.bins) == d.index(row)


def test_nan_observation_refused_with_one_line():
    with pytest.raises(LandmarkRLError, match=r"dimension 2 is NaN") as info:
        disc().index([0.0, 0.0, math.nan])
    assert "\n" not in str(info.value)
    # A NaN in a hidden dimension is not looked at.
    assert disc().index([0.0, math.nan, 0.0]) == 2 * 3


def test_infinite_bounds_need_given_bounds():
    with pytest.raises(LandmarkRLError, match="not finite; give low="):
        disc(low=(-math.inf, 0.0))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"low": (1.0, 0.0)}, "must be <"),
        ({"bins": (0, 3)}, "expected ≥ 1"),
        ({"observe": (0, 0)}, "distinct dimensions"),
        ({"observe": (0, 3)}, "distinct dimensions"),
    ],
)
def test_bad_discretisations_refused(kwargs, message):
    with pytest.raises(LandmarkRLError, match=message):
        disc(**kwargs)


def test_plain_cartpole_gets_the_documented_default():
    target = make_gym_env("gym:CartPole-v1")
    assert isinstance(target, ContinuousTarget) and target.compiled
    bins, low, high = DEFAULT_DISCRETISATION["CartPole-v1"]
    assert target.discretiser.bins.tolist() == [bins] * 4
    assert target.discretiser.low.tolist() == list(low)
    assert target.discretiser.high.tolist() == list(high)
    assert target.n_observations == bins**4 and target.n_actions == 2


def test_mask_and_bins_options():
    target = make_gym_env("gym:CartPole-v1?observe=0,2&bins=10")
    assert target.discretiser.observe.tolist() == [0, 2]
    assert target.n_observations == 100
    same = make_gym_env("gym:CartPole-v1?bins=10,10&observe=0,2")
    assert same.canonical == target.canonical
    given = make_gym_env("gym:MountainCar-v0?observe=1&bins=5&low=-2,-0.1&high=1,0.1")
    assert given.discretiser.low.tolist() == [-0.1]


def test_pendulum_needs_discretised_actions():
    with pytest.raises(LandmarkRLError, match="continuous; add actions=N") as info:
        make_gym_env("gym:Pendulum-v1")
    assert "\n" not in str(info.value)
    target = make_gym_env("gym:Pendulum-v1?actions=5")
    assert target.n_actions == 5 and not target.compiled
    assert target.action_values[:, 0].tolist() == [-2.0, -1.0, 0.0, 1.0, 2.0]


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("gym:CartPole-v1?bins=3,3", "expected 1 or 4 values"),
        ("gym:CartPole-v1?observe=0,9", "dimensions in 0..3"),
        ("gym:CartPole-v1?colour=red", "expected one of observe="),
        ("gym:CartPole-v1?bins=x", "comma-separated integers"),
        ("gym:CartPole-v1?low=1,2", "expected 4 values"),
        ("gym:CartPole-v1?actions=3", "discretises a Box action space"),
        ("gym:CartPole-v1?bins=4&bins=5", "given twice"),
    ],
)
def test_bad_target_options_refused_with_one_line(target, message):
    with pytest.raises(LandmarkRLError, match=message) as info:
        make_gym_env(target)
    assert "\n" not in str(info.value)


class _Drift(gymnasium.Env):
    """A 2-D Box env with unbounded observations; observation NaN from step ``nan_at`` on."""

    observation_space = gymnasium.spaces.Box(-np.inf, np.inf, shape=(2,), dtype=np.float64)
    action_space = gymnasium.spaces.Discrete(2)

    def __init__(self, nan_at: int = 10**9) -> None:
        self.nan_at = nan_at
        self.t = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(2), {}

    def step(self, action):
        self.t += 1
        value = math.nan if self.t >= self.nan_at else 0.1 * self.t
        return np.array([value, -value]), 0.0, self.t >= 5, False, {}


def test_unbounded_space_without_default_needs_given_bounds():
    from landmark_rl.agents import learn
    from landmark_rl.continuous.target import continuous_target

    with pytest.raises(LandmarkRLError, match="dimension 0: its bounds") as info:
        continuous_target("gym:Drift-v0", _Drift())
    assert "\n" not in str(info.value)
    target = continuous_target("gym:Drift-v0?bins=4&low=0,-1&high=1,0", _Drift())
    result = learn(target, "sarsa_lambda", episodes=3, seed=0)
    assert result.steps.tolist() == [5, 5, 5]


def test_nan_observation_from_an_env_is_refused_with_one_line():
    from landmark_rl.agents import learn
    from landmark_rl.continuous.target import continuous_target

    target = continuous_target("gym:Drift-v0?low=0,-1&high=1,0", _Drift(nan_at=3))
    with pytest.raises(LandmarkRLError, match="dimension 0 is NaN") as info:
        learn(target, "sarsa_lambda", episodes=2, seed=0)
    assert "\n" not in str(info.value)


def test_an_env_made_with_other_arguments_is_not_compiled():
    from landmark_rl.continuous.target import continuous_target

    assert continuous_target("gym:CartPole-v1", gymnasium.make("CartPole-v1")).compiled
    changed = gymnasium.make("CartPole-v1", sutton_barto_reward=True)
    assert not continuous_target("gym:CartPole-v1", changed).compiled
    shorter = gymnasium.make("CartPole-v1", max_episode_steps=100)
    assert not continuous_target("gym:CartPole-v1", shorter).compiled
