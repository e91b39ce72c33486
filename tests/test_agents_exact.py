"""The default learner is the exact algorithm (docs/semantics.md#learning): kernel ≡ cutoff-free
reference, bitwise.

The compiled kernels — the lazy one (traces from a table by age, pairs catch up when read,
additions that provably round to nothing skipped) and the live list — are compared with the
plain-Python reference with ``trace_cutoff = 0`` (every trace kept until it underflows to
exactly 0) on all five paper domains, both rules, several seeds, with episodes long enough for
traces to reach the subnormal range, and on random POMDPs. Equality is of step counts, returns
and the bits of every Q value.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.agents import DEFAULT_TRACE_CUTOFF, LearningParams
from landmark_rl.agents.kernels import DEFAULT_KERNEL, KERNELS, run_with_params
from landmark_rl.agents.params import RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK
from landmark_rl.agents.reference import reference_run
from landmark_rl.domains import load_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP, Presentation

RULES = (RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK)
DOMAINS = ("four_rooms", "zigzag", "virtual_office", "large_landmark_grid", "elevator_escape")


def kernel(model, rule, params, landmark, epsilons, seed, name=None):
    q = np.zeros((model.n_observations, model.n_actions))
    batch = run_with_params(
        model, rule, params, q, landmark, epsilons, np.random.default_rng(seed), kernel=name
    )
    return batch, q


def assert_bit_identical(model, rule, params, landmark, epsilons, seed):
    """Every kernel with ``params`` ≡ the reference with no cutoff; returns (batch, q, q_ref)
    of the rule's default kernel."""
    exact = params.replace(trace_cutoff=0.0)
    steps, returns, success, q_ref = reference_run(
        model, rule, exact, landmark, epsilons, np.random.default_rng(seed)
    )
    for name in (None, *KERNELS):
        batch, q = kernel(model, rule, params, landmark, epsilons, seed, name)
        np.testing.assert_array_equal(batch.steps, steps, err_msg=str(name))
        np.testing.assert_array_equal(batch.returns, returns, err_msg=str(name))
        np.testing.assert_array_equal(batch.success, success, err_msg=str(name))
        np.testing.assert_array_equal(q.view(np.int64), q_ref.view(np.int64), err_msg=str(name))
        if name is None:
            default = (batch, q, q_ref)
    return default


def test_the_default_learner_has_no_cutoff():
    assert DEFAULT_TRACE_CUTOFF == 0.0
    assert LearningParams().trace_cutoff == 0.0
    assert set(DEFAULT_KERNEL) == set(RULES) and set(DEFAULT_KERNEL.values()) <= set(KERNELS)


@pytest.mark.parametrize("rule", RULES)
def test_without_a_kernel_name_run_episodes_runs_the_chosen_kernel(monkeypatch, rule):
    # The chosen-kernel path: kernel=None runs DEFAULT_KERNEL[rule], the kernel every
    # bit-identity test here also runs by name (and which the benchmark reports as "kernel").
    import landmark_rl.agents.kernels as kernels

    called = []
    chosen = KERNELS[DEFAULT_KERNEL[rule]]

    def recording(*args):
        called.append(DEFAULT_KERNEL[rule])
        return chosen(*args)

    monkeypatch.setitem(kernels.KERNELS, DEFAULT_KERNEL[rule], recording)
    model = slow_goal_pomdp(1)
    kernel(model, rule, LearningParams(max_steps=50), np.zeros(4, bool), [0.3], 0, None)
    assert called == [DEFAULT_KERNEL[rule]]


def test_unknown_kernel_is_an_error():
    model = slow_goal_pomdp(0)
    with pytest.raises(LandmarkRLError, match="kernel must be one of lazy, live_list"):
        kernel(model, 0, LearningParams(), np.zeros(4, bool), [0.1], 0, "fast")


@pytest.fixture(scope="module")
def domains():
    return {name: load_domain(name) for name in DOMAINS}


# Paper parameters (α = 0.01, γ = λ = 0.9); the first episodes, at ε ≈ 0.5 on an untrained Q,
# are long: traces pass 1e-8 after 87 steps and reach the subnormal range after ~3400 (γλ) /
# ~6700 (γ) steps. A second set decays faster (λ = 0.3, γ = 0.8, α = 0.1) so that far more
# traces underflow and Q moves more per step.
PARAMS = {
    "paper": LearningParams(),
    "fast_decay": LearningParams(alpha=0.1, gamma=0.8, lam=0.3),
}


@pytest.mark.parametrize("name", DOMAINS)
@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("which", sorted(PARAMS))
def test_default_kernel_is_bit_identical_to_the_cutoff_free_reference(domains, name, rule, which):
    model = domains[name]
    params = PARAMS[which].replace(max_steps=1500 if name == "elevator_escape" else 2500)
    n = 2 if name in ("elevator_escape", "large_landmark_grid", "zigzag") else 5
    # Episodes 0..n-1 of a 2000-episode schedule: ε ≈ 0.5, the long exploratory start; a
    # different seed for every case.
    epsilons = params.epsilons(2000)[:n]
    seed = 10 * DOMAINS.index(name) + 2 * rule + sorted(PARAMS).index(which)
    batch, _, _ = assert_bit_identical(
        model, rule, params, model.designer_landmark_mask, epsilons, seed
    )
    assert batch.steps.sum() > 200


@pytest.mark.parametrize("rule", RULES)
def test_long_episodes_reach_subnormal_traces_and_a_cutoff_would_change_q(domains, rule):
    # large_landmark_grid: step reward 0, so Q stays 0 off the goal's paths and the smallest
    # increments (subnormal traces on Q = 0) change Q: the exact kernel must apply them.
    model = domains["large_landmark_grid"]
    params = LearningParams(alpha=0.1, gamma=0.8, lam=0.8)
    landmark = np.zeros(model.n_observations, dtype=bool)
    epsilons = params.epsilons(2000)[:3]
    batch, _, q_ref = assert_bit_identical(model, rule, params, landmark, epsilons, 4)
    decay = params.gamma * (params.lam if rule == RULE_SARSA_LAMBDA else 1.0)
    subnormal_age = np.log(2.0**-1022) / np.log(decay)
    assert batch.steps.max() > subnormal_age, "episodes too short to reach subnormal traces"
    # The same run with the old default cutoff differs in Q: the comparison above is sharp.
    for name in KERNELS:
        cut = params.replace(trace_cutoff=1e-8)
        _, q_cut = kernel(model, rule, cut, landmark, epsilons, 4, name)
        assert not np.array_equal(q_cut.view(np.int64), q_ref.view(np.int64))


def slow_goal_pomdp(seed: int, n_states=7, n_actions=3, n_obs=4) -> FinitePOMDP:
    """A POMDP whose goal is rare (long episodes), stochastic observations, one goal reward."""
    rs = np.random.default_rng(seed)
    A, S, O = n_actions, n_states, n_obs
    T = rs.random((A, S, S)) + 0.05
    T[:, :, S - 1] = 0.004 * rs.random((A, S))
    T[:, S - 1, :] = 0.0
    T[:, S - 1, S - 1] = 1.0
    T /= T.sum(axis=2, keepdims=True)
    Ob = rs.random((A, S, O)) * (rs.random((A, S, O)) < 0.7) + 1e-3
    Ob /= Ob.sum(axis=2, keepdims=True)
    R = np.zeros((A, S, S))
    R[:, :, S - 1] = 1.0
    R[0, :, :] += rs.choice([0.0, -0.01], size=(S, S))
    terminal = np.zeros(S, dtype=bool)
    terminal[S - 1] = True
    start = rs.random(S) + 0.1
    start[S - 1] = 0.0
    return FinitePOMDP(
        T, Ob, R, start / start.sum(), terminal, presentation=Presentation(f"slow{seed}")
    )


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    rule=st.sampled_from(RULES),
    gamma=st.sampled_from([0.2, 0.5, 0.9, 1.0]),
    lam=st.sampled_from([0.0, 0.1, 0.6, 1.0]),
    alpha=st.sampled_from([0.01, 0.3, 1.0]),
    landmark_bits=st.integers(0, 15),
)
def test_kernel_is_bit_identical_on_random_long_episode_pomdps(
    seed, rule, gamma, lam, alpha, landmark_bits
):
    model = slow_goal_pomdp(seed)
    landmark = np.array([(landmark_bits >> i) & 1 for i in range(4)], dtype=bool)
    params = LearningParams(alpha=alpha, gamma=gamma, lam=lam, max_steps=700)
    assert_bit_identical(model, rule, params, landmark, params.epsilons(8), seed + 1)


@pytest.mark.parametrize("rule", RULES)
def test_window_kernels_traces_leave_the_window_and_catch_up_lazily(domains, rule):
    # Episodes far longer than the window, so pairs leave it (ring expiry) and are revisited
    # after it: the lazy half of the window kernels is exercised, and still bit-identical.
    from landmark_rl.agents.kernels import WINDOW

    model = domains["large_landmark_grid"]
    params = LearningParams(max_steps=3 * WINDOW)
    landmark = np.zeros(model.n_observations, dtype=bool)
    epsilons = params.epsilons(2000)[:2]
    batch, _, _ = assert_bit_identical(model, rule, params, landmark, epsilons, 7 + rule)
    assert batch.steps.max() > 2 * WINDOW
