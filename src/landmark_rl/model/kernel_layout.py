"""A model laid out for compiled code, and the one sampling protocol every episode loop uses.

Sampling protocol (shared by the compiled kernels, the reference implementations and the
Gymnasium wrapper, so that all of them consume a ``np.random.Generator`` identically): a
categorical row with a single entry is taken without drawing; otherwise one ``rng.random()``
``u`` is drawn and the first entry whose cumulative probability exceeds ``u`` is taken. See
:func:`sample_row`.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from landmark_rl.model.sparse import row_cumulative


class KernelArrays(NamedTuple):
    """A FinitePOMDP laid out for compiled code: CSR rows of cumulative probabilities.

    Row ``s * A + a`` of the transition CSR lists the successors of (s, a); row ``s2 * A + a`` of
    the observation CSR lists the observations possible after action a lands in s2. Cumulative
    probabilities end at exactly 1.0 in every row.
    """

    n_states: int
    n_actions: int
    n_observations: int
    trans_ptr: np.ndarray  # int64 (S*A + 1,)
    trans_next: np.ndarray  # int64 (nnz,)
    trans_cum: np.ndarray  # float64 (nnz,)
    trans_reward: np.ndarray  # float64 (nnz,): R(s, a, s2), used when reward_sao is empty
    obs_ptr: np.ndarray  # int64 (S*A + 1,)
    obs_id: np.ndarray  # int64 (nnz,)
    obs_cum: np.ndarray  # float64 (nnz,)
    reward_sao: np.ndarray  # float64 (A, S, S, O) when rewards depend on o, else shape (0, 0, 0, 0)
    start_states: np.ndarray  # int64
    start_cum: np.ndarray  # float64
    init_obs_ptr: np.ndarray  # int64 (S + 1,): first observation, drawn from observations[0, s0]
    init_obs_id: np.ndarray
    init_obs_cum: np.ndarray
    terminal: np.ndarray  # bool (S,)
    goal: np.ndarray  # bool (S,)


def kernel_arrays(model: Any) -> KernelArrays:
    """A FinitePOMDP laid out for numba kernels, every array read-only (see :class:`KernelArrays`).

    Raises:
        ModelError: rewards depend on the observation and their dense (A, S, S, O) table, which
            the kernels index, would pass :data:`~landmark_rl.model.MAX_DENSE_ENTRIES`.
    """
    A, S, n_obs = model.n_actions, model.n_states, model.n_observations
    t_ptr, t_col, t_val, o_ptr, o_col, o_val, r_key, r_val = model._stored_arrays()
    trans_ptr, trans_next = t_ptr.copy(), t_col.copy()
    trans_cum = row_cumulative(trans_ptr, t_val)
    if model.reward_depends_on_observation:
        trans_reward = np.zeros(len(trans_next), dtype=np.float64)
        model._dense_cap("observation-dependent rewards for the kernels", model.reward_shape)
        reward_sao = np.ascontiguousarray(model.rewards)
    else:
        rows = np.repeat(np.arange(S * A, dtype=np.int64), np.diff(trans_ptr))
        key = ((rows % A) * S + rows // A) * S + trans_next
        i = np.minimum(np.searchsorted(r_key, key), max(len(r_key) - 1, 0))
        hit = r_key[i] == key if len(r_key) else np.zeros(len(key), dtype=bool)
        trans_reward = np.where(hit, r_val[i] if len(r_key) else 0.0, 0.0)
        trans_reward = trans_reward.astype(np.float64)
        reward_sao = np.zeros((0, 0, 0, 0), dtype=np.float64)
    obs_ptr, obs_id = o_ptr.copy(), o_col.copy()
    obs_cum = row_cumulative(obs_ptr, o_val)
    start_states = np.flatnonzero(model.start > 0).astype(np.int64)
    start_cum = row_cumulative(
        np.array([0, len(start_states)], dtype=np.int64), model.start[start_states]
    )
    # The first observation comes from observations[0, s0]: rows s * A + 0 of the O CSR.
    rows0 = np.arange(S, dtype=np.int64) * A
    lengths = obs_ptr[rows0 + 1] - obs_ptr[rows0]
    init_ptr = np.zeros(S + 1, dtype=np.int64)
    np.cumsum(lengths, out=init_ptr[1:])
    idx = np.repeat(obs_ptr[rows0] - init_ptr[:-1], lengths) + np.arange(init_ptr[-1])
    arrays = KernelArrays(
        n_states=S,
        n_actions=A,
        n_observations=n_obs,
        trans_ptr=trans_ptr,
        trans_next=trans_next,
        trans_cum=trans_cum,
        trans_reward=trans_reward,
        obs_ptr=obs_ptr,
        obs_id=obs_id,
        obs_cum=obs_cum,
        reward_sao=reward_sao,
        start_states=start_states,
        start_cum=start_cum,
        init_obs_ptr=init_ptr,
        init_obs_id=obs_id[idx],
        init_obs_cum=obs_cum[idx],
        terminal=model.terminal.copy(),
        goal=model.goal.copy(),
    )
    for arr in arrays[3:]:
        arr.setflags(write=False)
    return arrays


def sample_row(rng: np.random.Generator, ptr: np.ndarray, cum: np.ndarray, row: int) -> int:
    """Entry index of a draw from CSR row ``row`` (the protocol of the module docstring).

    :mod:`landmark_rl.agents.kernels` compiles this very function with numba, so it must stay
    within what ``njit`` accepts.
    """
    lo, hi = int(ptr[row]), int(ptr[row + 1])
    if hi - lo == 1:
        return lo
    u = rng.random()
    for k in range(lo, hi - 1):
        if u < cum[k]:
            return k
    return hi - 1


def sample_start(rng: np.random.Generator, arrays: KernelArrays) -> tuple[int, int]:
    """An episode's start in plain Python: the start state s_0, then the first observation o_0.

    The draws of the compiled learners' ``start_episode`` (:mod:`landmark_rl.agents.step`);
    the plain-Python references and the Gymnasium wrapper start their episodes here.
    """
    start_ptr = np.array([0, len(arrays.start_states)], dtype=np.int64)
    s = int(arrays.start_states[sample_row(rng, start_ptr, arrays.start_cum, 0)])
    o = int(arrays.init_obs_id[sample_row(rng, arrays.init_obs_ptr, arrays.init_obs_cum, s)])
    return s, o


def sample_step(
    rng: np.random.Generator, arrays: KernelArrays, s: int, a: int
) -> tuple[int, int, float, bool]:
    """One environment step in plain Python: ``(s', o', reward, s' terminal?)`` for ``a`` in ``s``.

    The successor state is drawn first, then the observation (:func:`sample_row` each); the
    reward is R(s, a, s', o') when rewards depend on the observation, else R(s, a, s'). The
    compiled learners' ``env_step`` (:mod:`landmark_rl.agents.step`) makes the same draws and
    look-ups; tests/test_env_step.py ties the two bit for bit on every paper domain.
    """
    n_actions = arrays.n_actions
    k = sample_row(rng, arrays.trans_ptr, arrays.trans_cum, s * n_actions + a)
    s2 = int(arrays.trans_next[k])
    o2 = int(arrays.obs_id[sample_row(rng, arrays.obs_ptr, arrays.obs_cum, s2 * n_actions + a)])
    if arrays.reward_sao.size:
        r = float(arrays.reward_sao[a, s, s2, o2])
    else:
        r = float(arrays.trans_reward[k])
    return s2, o2, r, bool(arrays.terminal[s2])
