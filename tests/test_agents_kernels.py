"""Compiled kernels ≡ plain-Python reference, sampling twins, ε-greedy and parameters."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.agents import LearningParams
from landmark_rl.agents.kernels import (
    TraceSettings,
    run_episodes,
    run_with_params,
    sample_row,
    select_action,
)
from landmark_rl.agents.params import RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK
from landmark_rl.agents.reference import TabularSarsa, reference_run
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP, Presentation
from landmark_rl.model import sample_row as python_sample_row

RULES = (RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK)


def random_pomdp(seed: int, n_states=6, n_actions=3, n_obs=4, obs_reward=True) -> FinitePOMDP:
    """A small POMDP with stochastic transitions and observations and one absorbing goal."""
    rs = np.random.default_rng(seed)
    A, S, O = n_actions, n_states, n_obs
    T = rs.random((A, S, S)) * (rs.random((A, S, S)) < 0.5)
    T[:, :, S - 1] += 0.05  # the goal is reachable from everywhere
    T[:, S - 1, :] = 0.0
    T[:, S - 1, S - 1] = 1.0
    T /= T.sum(axis=2, keepdims=True)
    Ob = rs.random((A, S, O)) * (rs.random((A, S, O)) < 0.6)
    Ob[:, :, rs.integers(O)] += 0.05
    Ob /= Ob.sum(axis=2, keepdims=True)
    R = rs.normal(size=(A, S, S, O) if obs_reward else (A, S, S))
    terminal = np.zeros(S, dtype=bool)
    terminal[S - 1] = True
    start = rs.random(S) + 0.1
    start[S - 1] = 0.0
    return FinitePOMDP(
        T, Ob, R, start / start.sum(), terminal, presentation=Presentation(f"random{seed}")
    )


def four_rooms() -> FinitePOMDP:
    """The domains package's four_rooms."""
    from landmark_rl.domains import load_domain

    return load_domain("four_rooms")


def kernel_run(model, rule, params, landmark, epsilons, seed):
    q = np.zeros((model.n_observations, model.n_actions))
    batch = run_with_params(model, rule, params, q, landmark, epsilons, np.random.default_rng(seed))
    return batch, q


def assert_identical(model, rule, params, landmark, epsilons, seed):
    batch, q = kernel_run(model, rule, params, landmark, epsilons, seed)
    steps, returns, success, q_ref = reference_run(
        model, rule, params, landmark, epsilons, np.random.default_rng(seed)
    )
    np.testing.assert_array_equal(batch.steps, steps)
    np.testing.assert_allclose(batch.returns, returns, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(batch.success, success)
    np.testing.assert_allclose(q, q_ref, rtol=0, atol=1e-12)
    return batch, q


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    rule=st.sampled_from(RULES),
    obs_reward=st.booleans(),
    landmark_bits=st.integers(0, 15),
    max_steps=st.integers(1, 40),
)
def test_kernel_equals_reference_on_random_pomdps(seed, rule, obs_reward, landmark_bits, max_steps):
    model = random_pomdp(seed, obs_reward=obs_reward)
    landmark = np.array([(landmark_bits >> i) & 1 for i in range(4)], dtype=bool)
    params = LearningParams(alpha=0.2, max_steps=max_steps)
    epsilons = params.epsilons(15)
    batch, q = assert_identical(model, rule, params, landmark, epsilons, seed + 1)
    assert (batch.steps <= max_steps).all()
    assert np.any(q != 0.0)


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("cutoff", [0.0, 1e-6, 0.3])
def test_kernel_equals_reference_with_cutoffs_and_truncation(rule, cutoff):
    model = random_pomdp(7, n_states=9, n_actions=4, n_obs=5)
    params = LearningParams(
        alpha=0.3, gamma=0.95, lam=0.8, max_steps=12, trace_cutoff=cutoff, epsilon_end=0.1
    )
    batch, _ = assert_identical(
        model, rule, params, np.array([1, 0, 0, 1, 0], bool), params.epsilons(60), 3
    )
    assert (batch.steps == 12).any(), "some episodes should be truncated"
    assert (batch.steps < 12).any()


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("with_landmarks", [False, True])
def test_kernel_equals_reference_on_four_rooms(rule, with_landmarks):
    model = four_rooms()
    landmark = (
        model.designer_landmark_mask if with_landmarks else np.zeros(model.n_observations, bool)
    )
    params = LearningParams(max_steps=400, alpha=0.1)
    batch, _ = assert_identical(model, rule, params, landmark, params.epsilons(25), 11)
    assert batch.steps.sum() > 1000


def test_landmark_rule_with_every_observation_a_landmark_is_sarsa_zero():
    # SarsaLandmark with all observations landmarks ≡ Sarsa(0) (paper §3.2), λ = 0 kernel path.
    model = random_pomdp(3)
    every = np.ones(model.n_observations, dtype=bool)
    params = LearningParams(alpha=0.2, max_steps=30)
    eps = params.epsilons(40)
    b1, q1 = kernel_run(model, RULE_SARSA_LANDMARK, params, every, eps, 5)
    b0, q0 = kernel_run(model, RULE_SARSA_LAMBDA, params.replace(lam=0.0), every, eps, 5)
    np.testing.assert_array_equal(b1.steps, b0.steps)
    np.testing.assert_allclose(q1, q0, rtol=0, atol=1e-12)


def test_landmark_rule_without_landmarks_is_sarsa_one():
    model = random_pomdp(4)
    none = np.zeros(model.n_observations, dtype=bool)
    params = LearningParams(alpha=0.2, max_steps=30)
    eps = params.epsilons(40)
    b1, q1 = kernel_run(model, RULE_SARSA_LANDMARK, params, none, eps, 5)
    b0, q0 = kernel_run(model, RULE_SARSA_LAMBDA, params.replace(lam=1.0), none, eps, 5)
    np.testing.assert_array_equal(b1.steps, b0.steps)
    np.testing.assert_allclose(q1, q0, rtol=0, atol=1e-12)


def test_one_step_update_by_hand():
    # One transition into the goal: δ = r − Q(o, a) = r, so Q(o, a) = α r exactly.
    T = np.zeros((1, 2, 2))
    T[0, :, 1] = 1.0
    Ob = np.zeros((1, 2, 2))
    Ob[0, 0, 0] = Ob[0, 1, 1] = 1.0
    R = np.zeros((1, 2, 2))
    R[0, 0, 1] = 5.0
    model = FinitePOMDP(T, Ob, R, [1.0, 0.0], [False, True])
    params = LearningParams(alpha=0.25)
    batch, q = kernel_run(model, RULE_SARSA_LAMBDA, params, np.zeros(2, bool), [0.0, 0.0], 0)
    assert list(batch.steps) == [1, 1] and list(batch.returns) == [5.0, 5.0]
    assert q[0, 0] == pytest.approx(0.25 * 5 + 0.25 * (5 - 0.25 * 5))


def test_record_trajectory():
    model = random_pomdp(9)
    q = np.zeros((model.n_observations, model.n_actions))
    batch = run_episodes(
        np.random.default_rng(0), model.kernel_arrays, q, np.zeros(4, bool), [0.3],
        rule=0, trace=TraceSettings(0.1, 0.9, 0.9, 50, 1e-6), record=True,
    )  # fmt: skip
    t = int(batch.steps[0])
    assert batch.observations.shape == (t + 1,) and batch.actions.shape == (t,)
    assert batch.observations.max() < model.n_observations
    assert batch.actions.max() < model.n_actions
    # Same seed without recording: identical episode.
    q2 = np.zeros_like(q)
    again = run_episodes(
        np.random.default_rng(0), model.kernel_arrays, q2, np.zeros(4, bool), [0.3],
        rule=0, trace=TraceSettings(0.1, 0.9, 0.9, 50, 1e-6),
    )  # fmt: skip
    assert again.steps[0] == t and again.observations is None
    np.testing.assert_array_equal(q, q2)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32), n=st.integers(1, 6), data=st.data())
def test_sample_row_twin_consumes_identically(seed, n, data):
    probs = np.array(data.draw(st.lists(st.floats(0.01, 1.0), min_size=n, max_size=n)))
    cum = np.cumsum(probs) / probs.sum()
    cum[-1] = 1.0
    ptr = np.array([0, n], dtype=np.int64)
    r1, r2 = np.random.default_rng(seed), np.random.default_rng(seed)
    for _ in range(5):
        assert sample_row(r1, ptr, cum, 0) == python_sample_row(r2, ptr, cum, 0)
    assert r1.random() == r2.random()


def test_select_action_matches_reference_and_breaks_ties_uniformly():
    q = np.array([1.0, 3.0, 3.0, 0.0, 3.0, 2.0])
    learner = TabularSarsa(1, 6, 0, LearningParams(), np.zeros(1, bool), q=q[None, :])
    r1, r2 = np.random.default_rng(1), np.random.default_rng(1)
    counts = np.zeros(6, dtype=int)
    for i in range(3000):
        epsilon = 0.2 if i % 2 else 0.0
        a = select_action(r1, q, 0, 6, epsilon)
        assert a == learner.select_action(r2, 0, epsilon)
        if epsilon == 0.0:
            counts[a] += 1
    assert counts[[0, 3, 5]].sum() == 0
    # 1500 greedy picks among 3 ties: each ≈ 500, binomial sd ≈ 18; allow 5 sd.
    assert np.all(np.abs(counts[[1, 2, 4]] - 500) < 90)


def test_kernel_is_deterministic_for_a_seed_and_differs_across_seeds():
    model = random_pomdp(2)
    params = LearningParams(max_steps=30)
    a, qa = kernel_run(model, 0, params, np.zeros(4, bool), params.epsilons(30), 1)
    b, qb = kernel_run(model, 0, params, np.zeros(4, bool), params.epsilons(30), 1)
    c, _ = kernel_run(model, 0, params, np.zeros(4, bool), params.epsilons(30), 2)
    np.testing.assert_array_equal(a.steps, b.steps)
    np.testing.assert_array_equal(qa, qb)
    assert not np.array_equal(a.steps, c.steps)


def test_run_episodes_rejects_bad_q_and_mask():
    model = random_pomdp(1)
    with pytest.raises(LandmarkRLError, match="q must be"):
        run_episodes(
            np.random.default_rng(0), model.kernel_arrays, np.zeros((2, 2)), np.zeros(4, bool),
            [0.1], rule=0, trace=TraceSettings(0.1, 0.9, 0.9, 5, 0.0),
        )  # fmt: skip
    with pytest.raises(LandmarkRLError, match="landmark mask"):
        run_episodes(
            np.random.default_rng(0), model.kernel_arrays, np.zeros((4, 3)), np.zeros(3, bool),
            [0.1], rule=0, trace=TraceSettings(0.1, 0.9, 0.9, 5, 0.0),
        )  # fmt: skip


# ------------------------------------------------------------------------------ parameters
def test_epsilon_schedules():
    p = LearningParams()
    eps = p.epsilons(2000)
    assert eps[0] == 0.5 and eps[-1] == 0.0
    assert np.all(np.diff(eps) < 0)
    assert eps[1000] == pytest.approx(0.5 - 0.5 * 1000 / 1999)
    assert LearningParams().epsilons(1)[0] == 0.5
    const = LearningParams(epsilon_start=0.1, epsilon_schedule="constant").epsilons(10)
    assert np.all(const == 0.1)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("alpha", 0.0, r"alpha must lie in \(0, 1\]"),
        ("alpha", 1.5, r"alpha must lie in \(0, 1\]"),
        ("gamma", -0.1, r"gamma must lie in \[0, 1\]"),
        ("lam", 2.0, r"lam must lie in \[0, 1\]"),
        ("epsilon_start", 1.1, r"epsilon_start must lie in \[0, 1\]"),
        ("epsilon_end", float("nan"), r"epsilon_end must lie in \[0, 1\]"),
        ("episodes", 0, "episodes must be a positive integer"),
        ("max_steps", -3, "max_steps must be a positive integer"),
        ("max_steps", 2.5, "max_steps must be a positive integer"),
        ("trace_cutoff", 1.0, r"trace_cutoff must lie in \[0, 1\)"),
        ("epsilon_schedule", "cosine", "epsilon_schedule: unknown schedule 'cosine'"),
        ("alpha", "abc", "alpha: expected a number"),
    ],
)
def test_learning_params_validation(field, value, message):
    with pytest.raises(LandmarkRLError, match=message):
        LearningParams(**{field: value})


def test_learning_params_defaults_are_the_papers():
    p = LearningParams()
    assert (p.alpha, p.gamma, p.lam, p.epsilon_start, p.epsilon_end) == (0.01, 0.9, 0.9, 0.5, 0.0)
    assert p.max_steps == 5000 and p.episodes is None
    assert LearningParams(**p.to_dict()) == p
