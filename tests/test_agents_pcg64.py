"""The inlined PCG64 (agents/pcg64.py) draws numpy's very stream, and the kernels on it give the
episodes they give on the Generator, leaving the Generator in the same state."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from landmark_rl.agents import LearningParams
from landmark_rl.agents.kernels import KERNELS, run_with_params
from landmark_rl.agents.params import RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK
from landmark_rl.agents.pcg64 import give_back, take_state
from landmark_rl.agents.reference import reference_run
from landmark_rl.domains import load_domain


@njit(cache=True)
def _draws(source, n):  # pragma: no cover - compiled
    out = np.empty(n)
    for i in range(n):
        out[i] = source.random()
    return out


def _bits(x):
    return np.asarray(x, dtype=np.float64).view(np.uint64)


def _with_state(state: int, inc: int) -> np.random.Generator:
    rng = np.random.default_rng(0)
    full = rng.bit_generator.state
    full["state"] = {"state": state, "inc": inc}
    rng.bit_generator.state = full
    return rng


@pytest.mark.parametrize("seed", [0, 1, 12345, 2**63])
def test_millions_of_draws_equal_numpys_and_the_generator_continues(seed):
    rng = np.random.default_rng(seed)
    twin = np.random.default_rng(seed)
    st_ = take_state(rng)
    ours = _draws(st_, 2_000_000)
    give_back(rng, st_)
    np.testing.assert_array_equal(_bits(ours), _bits(twin.random(2_000_000)))
    assert rng.bit_generator.state == twin.bit_generator.state
    np.testing.assert_array_equal(_bits(rng.random(10)), _bits(twin.random(10)))


# Edge states: 0, all ones (the multiply-add wraps mod 2^128), one word zero, the top 6 bits (the
# rotation) 0 and 63; increments even and odd (numpy's own are odd, its setter takes any).
EDGE = [0, 1, 2**64 - 1, 2**64, 2**128 - 1, 2**122 - 1, 63 << 122, (2**64 - 1) << 64]


@settings(max_examples=60, deadline=None)
@given(
    state=st.one_of(st.sampled_from(EDGE), st.integers(0, 2**128 - 1)),
    inc=st.one_of(st.sampled_from(EDGE), st.integers(0, 2**128 - 1)),
)
def test_draws_equal_numpys_from_any_state(state, inc):
    rng, twin = _with_state(state, inc), _with_state(state, inc)
    st_ = take_state(rng)
    ours = _draws(st_, 2000)
    give_back(rng, st_)
    np.testing.assert_array_equal(_bits(ours), _bits(twin.random(2000)))
    assert rng.bit_generator.state == twin.bit_generator.state


def test_the_buffered_uint32_is_left_as_it_was():
    rng, twin = np.random.default_rng(5), np.random.default_rng(5)
    for g in (rng, twin):
        g.integers(0, 1000, dtype=np.uint32)  # leaves a buffered uint32 (has_uint32 = 1)
    assert rng.bit_generator.state["has_uint32"] == 1
    st_ = take_state(rng)
    _draws(st_, 1000)
    give_back(rng, st_)
    twin.random(1000)
    assert rng.bit_generator.state == twin.bit_generator.state
    np.testing.assert_array_equal(
        rng.integers(0, 2**32, size=5, dtype=np.uint32),
        twin.integers(0, 2**32, size=5, dtype=np.uint32),
    )


def test_other_bit_generators_are_not_taken():
    assert take_state(np.random.Generator(np.random.MT19937(0))) is None
    assert take_state(np.random.Generator(np.random.PCG64DXSM(0))) is None


@pytest.fixture(scope="module")
def four_rooms():
    return load_domain("four_rooms")


@pytest.mark.parametrize("rule", [RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK])
@pytest.mark.parametrize("name", sorted(KERNELS))
def test_kernels_on_the_inlined_pcg64_give_the_generators_episodes(four_rooms, rule, name):
    model = four_rooms
    params = LearningParams(max_steps=1500)
    epsilons = params.epsilons(2000)[::200]  # long exploratory episodes and short greedy ones
    shape = (model.n_observations, model.n_actions)
    out = {}
    for inline in (False, True):
        rng = np.random.default_rng(3 + rule)
        rng.integers(0, 10, dtype=np.uint32)  # a buffered uint32 too
        q = np.zeros(shape)
        batch = run_with_params(
            model, rule, params, q, model.designer_landmark_mask, epsilons, rng,
            kernel=name, inline_rng=inline,
        )  # fmt: skip
        out[inline] = (batch, q, rng.bit_generator.state, rng.random())
    (b0, q0, s0, r0), (b1, q1, s1, r1) = out[False], out[True]
    np.testing.assert_array_equal(b1.steps, b0.steps)
    np.testing.assert_array_equal(b1.returns, b0.returns)
    np.testing.assert_array_equal(b1.success, b0.success)
    np.testing.assert_array_equal(q1.view(np.int64), q0.view(np.int64))
    assert s1 == s0 and r1 == r0
    assert b0.steps.sum() > 1000


def test_inlined_pcg64_equals_the_reference_and_falls_back_on_other_generators(four_rooms):
    model = four_rooms
    params = LearningParams(max_steps=800)
    epsilons = params.epsilons(2000)[:3]
    mask = model.designer_landmark_mask
    for make in (np.random.default_rng, lambda s: np.random.Generator(np.random.MT19937(s))):
        steps, _, _, q_ref = reference_run(
            model, RULE_SARSA_LANDMARK, params, mask, epsilons, make(9)
        )
        q = np.zeros((model.n_observations, model.n_actions))
        batch = run_with_params(
            model, RULE_SARSA_LANDMARK, params, q, mask, epsilons, make(9), inline_rng=True
        )
        np.testing.assert_array_equal(batch.steps, steps)
        np.testing.assert_array_equal(q.view(np.int64), q_ref.view(np.int64))
