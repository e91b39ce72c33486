"""The compiled classic-control dynamics replay Gymnasium's own ``step()`` bit for bit."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from landmark_rl.continuous import dynamics

REPLAY_STEPS = 10_000


@pytest.mark.parametrize("env_id", sorted(dynamics.COMPILED_ENVS))
def test_replay_matches_gymnasium_step_bit_for_bit(env_id):
    """Same start state (from reset(seed)) and action sequence: every observation, the internal
    state, reward, termination and truncation equal, on ≥ 10 000 steps."""
    kind = dynamics.COMPILED_ENVS[env_id]
    env = gymnasium.make(env_id)
    actions = np.random.default_rng(7)
    state = np.zeros(4)
    obs = np.zeros(6)
    n_obs = dynamics.OBS_SIZE[kind]
    total, episodes, terminations, truncations = 0, 0, 0, 0
    while total < REPLAY_STEPS:
        env.reset(seed=1000 + episodes)
        dynamics.set_state(kind, state, env.unwrapped.state)
        episodes += 1
        t = 0
        while True:
            a = int(actions.integers(dynamics.N_ACTIONS[kind]))
            expected, reward, terminated, truncated, _ = env.step(a)
            got_reward, got_terminated = dynamics.step(kind, state, a, obs)
            t += 1
            total += 1
            got_truncated = t >= dynamics.TIME_LIMIT[kind] and not got_terminated
            assert np.array_equal(obs[:n_obs], np.asarray(expected, dtype=np.float64)), (t, a)
            assert np.array_equal(
                state[: dynamics.STATE_SIZE[kind]],
                np.asarray(env.unwrapped.state, dtype=np.float64),
            )
            assert got_reward == reward
            assert bool(got_terminated) == terminated
            assert got_truncated == truncated
            if terminated or truncated:
                terminations += terminated
                truncations += truncated
                break
    assert total >= REPLAY_STEPS
    assert terminations + truncations == episodes


@pytest.mark.parametrize("env_id", sorted(dynamics.COMPILED_ENVS))
def test_start_state_is_gymnasiums_for_the_same_stream(env_id):
    """reset_state draws numpy's uniform formula: default_rng(s) starts where reset(seed=s) does."""
    kind = dynamics.COMPILED_ENVS[env_id]
    env = gymnasium.make(env_id)
    for seed in range(20):
        expected, _ = env.reset(seed=seed)
        state, obs = np.zeros(4), np.zeros(6)
        dynamics.reset_state(kind, np.random.default_rng(seed), state, obs)
        assert np.array_equal(obs[: dynamics.OBS_SIZE[kind]], expected.astype(np.float64))
        assert np.array_equal(
            state[: dynamics.STATE_SIZE[kind]], np.asarray(env.unwrapped.state, dtype=np.float64)
        )


def test_acrobot_squares_with_the_c_librarys_pow():
    """The squares are pow(x, 2.0) as numpy's ``**`` computes them, not x * x (they differ
    in the last bit for some x; the replay above depends on it)."""
    from numba import njit

    @njit
    def squares(x, out):
        for i in range(x.shape[0]):
            out[i] = dynamics._sq(x[i])

    x = np.random.default_rng(0).uniform(-10, 10, 20000)
    out = np.zeros_like(x)
    squares(x, out)
    numpy_pow = np.array([v**2 for v in x])
    if dynamics.POW_SYMBOL == "pow":
        pytest.skip("no glibc powf64 alias: squares agree to float tolerance only")
    assert np.array_equal(out, numpy_pow)
