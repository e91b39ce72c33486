"""The two environment steps, bit for bit: the compiled one of the kernels and the plain-Python one.

The compiled learners start and step episodes with the inlined helpers of
:mod:`landmark_rl.agents.step` (``start_episode``, ``advance``), the Sarsa kernels with those of
:mod:`landmark_rl.agents.kernels` (``start_episode``, ``env_step``); the plain-Python references
and the Gymnasium wrapper with :func:`landmark_rl.model.sample_start` and
:func:`~landmark_rl.model.sample_step`.
Both walk the same action sequence from the same seed here, restarting at every terminal state,
and must give the same states, observations, reward bits, terminal flags and leave the generator
in the same state, on every paper domain and on a model whose rewards depend on o'.
"""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from landmark_rl.agents import step
from landmark_rl.agents.kernels import batch_outputs, env_step, sim_arrays, start_episode
from landmark_rl.domains import DOMAIN_NAMES, load_domain
from landmark_rl.env import FinitePOMDPEnv
from landmark_rl.model import FinitePOMDP, sample_start, sample_step

STEPS = 4000


@njit
def _compiled_walk(rng, env, actions, out_s, out_o, out_r, out_end):  # pragma: no cover
    # Row i: the state and observation after action i (a start replaces a terminal one).
    _, _, _, start_ptr = batch_outputs(env, 0)
    n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id, obs_cum, terminal, \
        reward, n_obs = sim_arrays(env)  # fmt: skip
    s, o = start_episode(rng, env, start_ptr)
    for i in range(actions.shape[0]):
        s2, o2, r, end = env_step(
            rng, s, actions[i], n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr,
            obs_id, obs_cum, terminal, reward, n_obs,
        )  # fmt: skip
        out_s[i], out_o[i], out_r[i], out_end[i] = s2, o2, r, end
        s, o = (start_episode(rng, env, start_ptr)) if end else (s2, o2)
    return s, o


@njit
def _advance_walk(rng, env, actions, out_s, out_o, out_r, out_end):  # pragma: no cover
    # As _compiled_walk, with the helpers of landmark_rl.agents.step.
    _, _, _, start_ptr = step.batch_outputs(env, 0)
    sim = step.sim_arrays(env)
    s, o = step.start_episode(rng, env, start_ptr)
    for i in range(actions.shape[0]):
        s2, o2, r, end = step.advance(rng, sim, s, actions[i])
        out_s[i], out_o[i], out_r[i], out_end[i] = s2, o2, r, end
        s, o = (step.start_episode(rng, env, start_ptr)) if end else (s2, o2)
    return s, o


def _python_walk(rng, arrays, actions):
    n = len(actions)
    out_s, out_o = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    out_r, out_end = np.empty(n), np.empty(n, dtype=np.bool_)
    s, o = sample_start(rng, arrays)
    for i, a in enumerate(actions):
        s2, o2, r, end = sample_step(rng, arrays, s, int(a))
        out_s[i], out_o[i], out_r[i], out_end[i] = s2, o2, r, end
        s, o = sample_start(rng, arrays) if end else (s2, o2)
    return (out_s, out_o, out_r, out_end), (s, o)


def _observation_rewards_model() -> FinitePOMDP:
    rs = np.random.default_rng(7)
    S, A, O = 7, 3, 4
    T = rs.random((A, S, S)) * (rs.random((A, S, S)) < 0.4)
    T[:, :, 0] += 0.05
    T[:, :, -1] += 0.05
    T /= T.sum(axis=2, keepdims=True)
    Ob = rs.random((A, S, O)) * (rs.random((A, S, O)) < 0.5)
    Ob[:, :, 1] += 0.1
    Ob /= Ob.sum(axis=2, keepdims=True)
    R = rs.normal(size=(A, S, S, O))
    start = np.full(S, 1.0 / (S - 1))
    start[-1] = 0.0
    return FinitePOMDP(T, Ob, R, start, np.eye(S, dtype=bool)[-1])


MODELS = [*DOMAIN_NAMES, "rewards_by_observation"]


def _model(name: str) -> FinitePOMDP:
    return _observation_rewards_model() if name == "rewards_by_observation" else load_domain(name)


@pytest.mark.parametrize("walk", [_compiled_walk, _advance_walk], ids=["kernels", "step"])
@pytest.mark.parametrize("name", MODELS)
def test_compiled_and_python_steps_are_bit_identical(name, walk):
    model = _model(name)
    arrays = model.kernel_arrays
    assert bool(arrays.reward_sao.size) == (name == "rewards_by_observation")
    actions = np.random.default_rng(1).integers(0, model.n_actions, STEPS)
    compiled = [np.empty(STEPS, dtype=np.int64), np.empty(STEPS, dtype=np.int64)]
    compiled += [np.empty(STEPS), np.empty(STEPS, dtype=np.bool_)]
    rng_c, rng_p = np.random.default_rng(2019), np.random.default_rng(2019)
    last_c = walk(rng_c, arrays, actions, *compiled)
    python, last_p = _python_walk(rng_p, arrays, actions)
    for c, p in zip(compiled, python, strict=True):
        assert c.dtype == p.dtype and c.tobytes() == p.tobytes()
    assert tuple(int(x) for x in last_c) == last_p
    assert rng_c.bit_generator.state == rng_p.bit_generator.state
    # The walk is not trivial: it moves; the small model also ends (and restarts) episodes.
    assert len(set(python[0].tolist())) > 1
    assert python[3].any() or name != "rewards_by_observation"


@pytest.mark.parametrize("name", MODELS)
def test_gymnasium_env_steps_as_the_python_step(name):
    model = _model(name)
    env = FinitePOMDPEnv(model)
    actions = np.random.default_rng(3).integers(0, model.n_actions, 500)
    env.reset(seed=11)
    rng = np.random.default_rng(11)
    (s_ref, o_ref, r_ref, end_ref), _ = _python_walk(rng, model.kernel_arrays, actions)
    for i, a in enumerate(actions):
        o, r, end, truncated, info = env.step(int(a))
        assert (info["state"], o, end, truncated) == (s_ref[i], o_ref[i], end_ref[i], False)
        assert np.float64(r).tobytes() == r_ref[i].tobytes()
        if end:
            env.reset()
