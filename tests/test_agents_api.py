"""learn(): targets, seeds, landmarks, the discovery hook, the Gym path and the paper's claim."""

from __future__ import annotations

import json
import time
import types

import gymnasium as gym
import numpy as np
import pytest
from scipy import stats

import landmark_rl
from landmark_rl.agents import LearningParams, LearningResult, learn
from landmark_rl.errors import LandmarkRLError
from test_agents_kernels import four_rooms, random_pomdp


def test_top_level_exports():
    assert landmark_rl.learn is learn
    assert landmark_rl.LearningParams is LearningParams
    assert landmark_rl.LearningResult is LearningResult


def test_learn_on_a_model_fills_the_result():
    model = random_pomdp(1)
    result = learn(model, "sarsa_landmark", episodes=30, seed=3, landmarks=[0, "o2"])
    assert result.domain == model.name and result.episodes == 30 and result.seed == 3
    assert result.steps.dtype == np.int64 and result.steps.shape == (30,)
    assert result.returns.dtype == np.float64 and result.returns.shape == (30,)
    assert result.q.shape == (4, 3)
    np.testing.assert_array_equal(result.greedy_policy, np.argmax(result.q, axis=1))
    np.testing.assert_array_equal(result.landmarks, [0, 2])
    assert result.landmark_episodes == {0: 0, 2: 0}
    assert result.discovery is None
    assert result.learning_cpu_seconds <= result.wall_seconds + 0.05
    summary = result.summary()
    json.dumps(summary)
    assert summary["mean_steps"] == pytest.approx(result.steps.mean())
    assert summary["last100_mean_steps"] == pytest.approx(result.steps.mean())
    assert summary["total_steps"] == result.steps.sum()


def test_learn_is_reproducible_for_all_seed_forms():
    model = random_pomdp(2)
    a = learn(model, "sarsa_lambda", episodes=40, seed=7)
    b = learn(model, "sarsa_lambda", episodes=40, seed=np.random.SeedSequence(7))
    c = learn(model, "sarsa_lambda", episodes=40, seed=np.random.default_rng(7))
    for other in (b, c):
        np.testing.assert_array_equal(a.steps, other.steps)
        np.testing.assert_array_equal(a.q, other.q)
    assert b.seed == {"entropy": 7, "spawn_key": []}
    assert c.seed is None
    d = learn(model, "sarsa_lambda", episodes=40, seed=8)
    assert not np.array_equal(a.steps, d.steps)


def test_progress_bar_chunks_give_identical_results():
    model = random_pomdp(5)
    plain = learn(model, "sarsa_landmark", episodes=250, seed=1)
    shown = learn(model, "sarsa_landmark", episodes=250, seed=1, progress=True)
    np.testing.assert_array_equal(plain.steps, shown.steps)
    np.testing.assert_array_equal(plain.q, shown.q)


def test_episodes_default_and_params():
    model = four_rooms()
    from landmark_rl.domains import DEFAULT_EPISODES

    p = LearningParams(max_steps=5)
    assert learn("four_rooms", params=p).episodes == DEFAULT_EPISODES["four_rooms"]
    assert learn(model, params=p.replace(episodes=12)).episodes == 12
    assert learn(model, params=p.replace(episodes=12), episodes=3).episodes == 3
    assert (learn(model, params=p, episodes=3).steps <= 5).all()


def test_designer_landmarks_are_the_default():
    model = four_rooms()
    result = learn(model, "sarsa_landmark", episodes=3)
    np.testing.assert_array_equal(result.landmarks, np.flatnonzero(model.designer_landmark_mask))
    assert len(learn(model, "sarsa_lambda", episodes=3).landmarks) == 0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"algorithm": "q_learning"}, "unknown algorithm 'q_learning'"),
        ({"episodes": 0}, "episodes must be a positive integer"),
        ({"landmarks": [99]}, "out of range"),
        ({"landmarks": ["nowhere"]}, "unknown observation 'nowhere'"),
        ({"seed": 1.5}, "seed: expected an int"),
        ({"params": {"alpha": 0.1}}, "params: expected LearningParams"),
    ],
)
def test_learn_rejects_bad_input(kwargs, message):
    with pytest.raises(LandmarkRLError, match=message):
        learn(random_pomdp(1), **kwargs)


def test_learn_rejects_bad_targets():
    with pytest.raises(LandmarkRLError, match="target: expected"):
        learn(42)
    # A Box observation space is discretised (docs/continuous.md); Box actions need actions=N.
    with pytest.raises(LandmarkRLError, match="is continuous; add actions=N"):
        learn(gym.make("Pendulum-v1"), "sarsa_lambda", episodes=1)
    with pytest.raises(LandmarkRLError, match="needs a FinitePOMDP"):
        learn(_ModelFreeEnv(), "sarsa_landmark_ddcf", episodes=1)
    # A tabular env carries its model (P): discovery runs on the compiled model.
    assert learn(gym.make("CliffWalking-v1"), "sarsa_landmark_ddcf", episodes=1).discovery


class _ModelFreeEnv(gym.Env):
    """Discrete spaces and no tabular model ``P``: only the live loop can play it."""

    observation_space = gym.spaces.Discrete(2)
    action_space = gym.spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return 0, {}

    def step(self, action):
        return 1, 1.0, True, False, {}


# ------------------------------------------------------------------------ discovery hook
class TinyIdentifier:
    """Marks the first observation of episode ``at`` as a landmark after that episode."""

    def __init__(self, model, params, at, burn=0.0):
        self.n = model.n_observations
        self.at = at
        self.burn = burn
        self.seen = []
        self._mask = np.zeros(self.n, dtype=bool)
        self._episodes = {}

    def observe_episode(self, observations, actions, steps, success):
        start = time.process_time()
        while time.process_time() - start < self.burn:
            pass
        self.seen.append((np.array(observations), np.array(actions), steps, success))
        if len(self.seen) - 1 == self.at:
            o = int(observations[0])
            self._mask[o] = True
            self._episodes[o] = self.at

    @property
    def landmark_mask(self):
        return self._mask.copy()

    @property
    def landmark_episodes(self):
        return dict(self._episodes)

    def stats(self):
        return {"observed": len(self.seen)}


@pytest.fixture
def tiny_discovery(monkeypatch):
    made = []

    def make_identifier(kind, model, params):
        identifier = TinyIdentifier(model, params, at=getattr(params, "at", 10**9), burn=0.0)
        made.append((kind, identifier))
        return identifier

    from landmark_rl.agents import api

    fake_params = lambda **kw: types.SimpleNamespace(**{"episodes": 10, **kw})  # noqa: E731
    monkeypatch.setattr(api, "DiscoveryParams", fake_params)
    monkeypatch.setattr(api, "make_identifier", make_identifier)
    return made


def test_discovery_hook_that_finds_nothing_equals_sarsa_landmark_without_landmarks(tiny_discovery):
    model = random_pomdp(3)
    found = learn(model, "sarsa_landmark_mdd", episodes=60, seed=4)
    plain = learn(model, "sarsa_landmark", episodes=60, seed=4, landmarks=[])
    np.testing.assert_array_equal(found.steps, plain.steps)
    np.testing.assert_array_equal(found.q, plain.q)
    kind, identifier = tiny_discovery[0]
    assert kind == "mdd" and len(identifier.seen) == 10
    for (obs, acts, steps, success), n, ok in zip(
        identifier.seen, found.steps[:10], found.success[:10], strict=True
    ):
        assert steps == n and len(obs) == n + 1 and len(acts) == n and success == ok
    assert found.discovery == {"observed": 10}
    assert len(found.landmarks) == 0


def test_discovery_hook_uses_identified_landmarks(tiny_discovery):
    model = random_pomdp(3)
    found = learn(
        model, "sarsa_landmark_ddcf", episodes=60, seed=4, discovery={"episodes": 20, "at": 5}
    )
    kind, identifier = tiny_discovery[0]
    assert kind == "ddcf" and len(identifier.seen) == 20
    o = int(identifier.seen[5][0][0])
    np.testing.assert_array_equal(found.landmarks, [o])
    assert found.landmark_episodes == {o: 5}
    # Episodes 0..5 ran without landmarks: identical to plain SarsaLandmark(no landmarks) there.
    plain = learn(model, "sarsa_landmark", episodes=60, seed=4, landmarks=[])
    np.testing.assert_array_equal(found.steps[:6], plain.steps[:6])
    with pytest.raises(LandmarkRLError, match="identifies its landmarks itself"):
        learn(model, "sarsa_landmark_mdd", episodes=5, landmarks=[0])


def test_identification_cpu_is_not_learning_cpu(monkeypatch):
    model = random_pomdp(3)
    from landmark_rl.agents import api

    monkeypatch.setattr(api, "DiscoveryParams", lambda **kw: types.SimpleNamespace(episodes=5))
    monkeypatch.setattr(
        api, "make_identifier", lambda kind, m, p: TinyIdentifier(m, p, at=99, burn=0.04)
    )
    result = learn(model, "sarsa_landmark_mdd", episodes=20, seed=0)
    assert result.wall_seconds >= 0.2
    assert result.learning_cpu_seconds < 0.1


def test_real_discovery_smoke():
    from landmark_rl import discovery

    model = four_rooms()
    result = learn(
        model, "sarsa_landmark_ddcf", episodes=60, seed=0, discovery=discovery.DiscoveryParams()
    )
    assert result.discovery is not None
    assert set(result.landmark_episodes) == set(result.landmarks.tolist())
    assert all(0 <= e < 60 for e in result.landmark_episodes.values())


# ------------------------------------------------------------------------------- gym path
def test_gym_cliff_walking_one_step_sarsa():
    """Acceptance (b): Sutton & Barto's cliff walk, on-line return of Sarsa ≈ −25."""
    params = LearningParams(
        alpha=0.5, gamma=1.0, lam=0.0, epsilon_start=0.1, epsilon_schedule="constant"
    )
    last100 = []
    for seed in range(10):
        env = gym.make("CliffWalking-v1")
        result = learn(env, "sarsa_lambda", episodes=500, seed=seed, params=params)
        assert result.domain == "CliffWalking-v1"
        last100.append(result.returns[-100:].mean())
    assert -32.0 <= np.mean(last100) <= -20.0


def test_gym_path_on_our_env_matches_the_model_kernel_statistically():
    # Same model through env.step: the learning rules are the same code as the reference.
    model = random_pomdp(6)
    from landmark_rl.env import FinitePOMDPEnv

    env = FinitePOMDPEnv(model)
    via_gym = [learn(env, "sarsa_lambda", episodes=150, seed=s).steps.mean() for s in range(6)]
    via_kernel = [learn(model, "sarsa_lambda", episodes=150, seed=s).steps.mean() for s in range(6)]
    assert abs(np.mean(via_gym) - np.mean(via_kernel)) < 0.25 * np.mean(via_kernel) + 1.0


# --------------------------------------------------------------------- the ablation
@pytest.mark.parametrize(
    ("target", "episodes", "seed"),
    [("four_rooms", 300, 0), ("four_rooms", 300, 7), ("elevator_escape", 40, 2), (None, 80, 3)],
)
def test_sarsa_landmark_none_is_sarsa_with_lambda_one(target, episodes, seed):
    """With no landmarks, SarsaLandmark (eq. (4)–(6)) is Sarsa(λ) with λ = 1, episode for
    episode."""
    model = random_pomdp(5) if target is None else target
    none = learn(model, "sarsa_landmark_none", episodes=episodes, seed=seed)
    lam1 = learn(
        model, "sarsa_lambda", episodes=episodes, seed=seed, params=LearningParams(lam=1.0)
    )
    empty = learn(model, "sarsa_landmark", episodes=episodes, seed=seed, landmarks=[])
    assert none.algorithm == "sarsa_landmark_none" and len(none.landmarks) == 0
    for other in (lam1, empty):
        np.testing.assert_array_equal(none.steps, other.steps)
        np.testing.assert_array_equal(none.returns, other.returns)
        np.testing.assert_array_equal(none.q, other.q)
    # The test can fail: λ = 0.9 (the default) is a different learner on the same seed.
    default = learn(model, "sarsa_lambda", episodes=episodes, seed=seed)
    assert not np.array_equal(none.q, default.q)


def test_sarsa_landmark_none_refuses_landmarks():
    with pytest.raises(LandmarkRLError, match="runs without landmarks"):
        learn(random_pomdp(1), "sarsa_landmark_none", episodes=2, landmarks=[0])


# --------------------------------------------------------------------- the paper's claim
def test_sarsa_landmark_beats_sarsa_lambda_on_four_rooms():
    """Acceptance (c): paired over 10 seeds, 2000 episodes, paper parameters, 95% t CI."""
    model = four_rooms()
    lam = np.array(
        [learn(model, "sarsa_lambda", episodes=2000, seed=s).steps.mean() for s in range(10)]
    )
    lmk = np.array(
        [learn(model, "sarsa_landmark", episodes=2000, seed=s).steps.mean() for s in range(10)]
    )
    diff = lam - lmk
    half = stats.t.ppf(0.975, len(diff) - 1) * diff.std(ddof=1) / np.sqrt(len(diff))
    assert diff.mean() - half > 0, (lam.mean(), lmk.mean(), half)


def test_learn_on_a_pomdp_file(tmp_path):
    from landmark_rl import io

    model = random_pomdp(2, obs_reward=False)
    path = tmp_path / "tiny.POMDP"
    io.write_pomdp(model, path)
    from_file = learn(str(path), "sarsa_lambda", episodes=20, seed=1)
    direct = learn(model, "sarsa_lambda", episodes=20, seed=1)
    np.testing.assert_array_equal(from_file.steps, direct.steps)
