"""The episode helpers every compiled learner inlines: start, environment step, ε-greedy, traces.

One set of helpers, inlined at numba's IR level (``inline="always"``: no compiled call per step),
serves the Sarsa(λ)/SarsaLandmark kernels (:mod:`landmark_rl.agents.kernels`), the history-window
kernels, the beyond-trace-cutting kernel, QMDP, the continuous-control kernels and the
benchmarks' floor and roofline. They consume the ``np.random.Generator`` in the order of
:mod:`landmark_rl.agents.kernels`' protocol:

* the episode's start (:func:`start_episode`) and the per-episode outputs (:func:`batch_outputs`);
* the environment step (:func:`env_step`, or :func:`advance` on the tuple of :func:`sim_arrays`):
  s', then o', then the reward and whether s' is terminal; its plain-Python twin is
  :func:`landmark_rl.model.sample_step`, tied to it bit for bit by tests/test_env_step.py;
* the ε-greedy action (:func:`select_action`, inlined as :func:`epsilon_greedy`);
* the replacing trace by age (:func:`trace_decay`, :func:`trace_table`), the lazy catch-up
  (:func:`catch_up`, :func:`track_big`) and the eager window (:func:`window_arrays`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from landmark_rl.model import sample_row as model_sample_row

#: :func:`landmark_rl.model.sample_row` compiled: one source for the kernels and the reference.
sample_row = njit(cache=True)(model_sample_row)


# ``env`` is the model's :class:`~landmark_rl.model.KernelArrays`. What each helper form cost,
# measured against the written-out loop (docs/history.md, session 6): a helper that reads an array
# chosen by a branch ran the floor at 0.6-0.8 of its speed (reference counting per step), a tuple of
# arrays built in the loop at 0.78; one that writes several arrays under a branch (the window's
# swap-remove) cost the window kernel 15%. The helpers here measured neutral, :func:`advance` too
# (a tuple built once per batch, unpacked inside the inlined helper); the rest stays written out.


@njit(cache=True, inline="always")
def batch_outputs(env, n_episodes):  # pragma: no cover - compiled
    """Per-episode outputs (steps, returns, success) and the start distribution as a CSR row."""
    steps = np.zeros(n_episodes, dtype=np.int64)
    returns = np.zeros(n_episodes, dtype=np.float64)
    success = np.zeros(n_episodes, dtype=np.bool_)
    start_ptr = np.empty(2, dtype=np.int64)
    start_ptr[0] = 0
    start_ptr[1] = env.start_states.shape[0]
    return steps, returns, success, start_ptr


@njit(cache=True, inline="always")
def reward_table(env):  # pragma: no cover - compiled
    """One flat reward array for :func:`env_step` and the stride of o' in it (0: R(s, a, s'))."""
    if env.reward_sao.shape[0] > 0:
        return env.reward_sao.reshape(-1), env.reward_sao.shape[3]
    return env.trans_reward, 0


@njit(cache=True, inline="always")
def sim_arrays(env):  # pragma: no cover - compiled
    """What :func:`env_step` reads, taken out of ``env`` at a kernel's entry: ``(n_actions,
    n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id, obs_cum, terminal, reward,
    n_obs)``."""
    reward, n_obs = reward_table(env)
    return (
        env.n_actions, env.n_states, env.trans_ptr, env.trans_next, env.trans_cum, env.obs_ptr,
        env.obs_id, env.obs_cum, env.terminal, reward, n_obs,
    )  # fmt: skip


@njit(cache=True, inline="always")
def start_episode(rng, env, start_ptr):  # pragma: no cover - compiled
    """Protocol step 1: the start state s_0 and the first observation o_0."""
    s = env.start_states[sample_row(rng, start_ptr, env.start_cum, 0)]
    o = env.init_obs_id[sample_row(rng, env.init_obs_ptr, env.init_obs_cum, s)]
    return s, o


@njit(cache=True, inline="always")
def env_step(  # pragma: no cover - compiled
    rng, s, a, n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id, obs_cum,
    terminal, reward, n_obs,
):  # fmt: skip
    """Protocol step 3 for action ``a`` in state ``s``: (s', o', reward, s' terminal?).

    The arrays are ``env``'s, taken out of it once per batch (:func:`sim_arrays`); ``reward,
    n_obs`` from :func:`reward_table`: R(s, a, s', o') is ``reward_sao[a, s, s', o']`` flattened,
    R(s, a, s') is ``trans_reward`` at the transition's entry.
    """
    k = sample_row(rng, trans_ptr, trans_cum, s * n_actions + a)
    s2 = trans_next[k]
    o2 = obs_id[sample_row(rng, obs_ptr, obs_cum, s2 * n_actions + a)]
    r = reward[((a * n_states + s) * n_states + s2) * n_obs + o2 if n_obs > 0 else k]
    return s2, o2, r, terminal[s2]


@njit(cache=True, inline="always")
def explores(rng, epsilon):  # pragma: no cover - compiled
    """The ε-greedy draw of :func:`select_action`: does this step explore?"""
    return rng.random() < epsilon


@njit(cache=True)
def select_action(rng, q, o, n_actions, epsilon):  # pragma: no cover - compiled
    """ε-greedy action for observation ``o`` from the flat Q table, ties broken uniformly."""
    if explores(rng, epsilon):
        return explore_action(rng, n_actions)
    return greedy_action(rng, q, o, n_actions)


@njit(cache=True)
def explore_action(rng, n_actions):  # pragma: no cover - compiled
    """The uniformly random action of an ε-greedy step that explores."""
    a = int(rng.random() * n_actions)
    return a if a < n_actions else n_actions - 1


@njit(cache=True)
def greedy_action(rng, q, o, n_actions):  # pragma: no cover - compiled
    """A maximiser of Q(o, ·), ties broken uniformly (one draw only when there are ties).

    Two passes over the row instead of a tie buffer: the compiled loop stays in registers.
    """
    base = o * n_actions
    best = q[base]
    best_a = 0
    n_ties = 1
    for a in range(1, n_actions):
        v = q[base + a]
        if v > best:
            best = v
            best_a = a
            n_ties = 1
        elif v == best:
            n_ties += 1
    if n_ties == 1:
        return best_a
    k = int(rng.random() * n_ties)
    if k >= n_ties:
        k = n_ties - 1
    for a in range(best_a, n_actions):
        if q[base + a] == best:
            if k == 0:
                return a
            k -= 1
    return best_a


@njit(cache=True, inline="always")
def trace_decay(rule, gamma, lam):  # pragma: no cover - compiled
    """(landmark rule?, a trace's decay per step): γλ by eq. (2), γ off landmarks by eq. (5)."""
    landmark_rule = rule == 1
    return landmark_rule, gamma if landmark_rule else gamma * lam


#: Scale of the exact "settled" test: |x| ≤ |q|·2^-55 (with |q| ≥ 2^-1000) is below half an ulp
#: of q even after rounding, so fl(q + x) == q.
_SETTLE_SCALE = 2.0**55
_SETTLE_FLOOR = 2.0**-1000
#: Traces at or above this are always applied without testing (the test cannot pass for them
#: unless |q| ≫ |α·δ|): it only saves the test's cost.
_SETTLE_FROM = 2.0**-30
_MAX_FINITE = 1.7976931348623157e308


@njit(cache=True, inline="always")
def trace_table(decay, max_steps, trace_cutoff):  # pragma: no cover - compiled
    """The replacing trace by age: ``(table, table_settle, n_table, check_from)``.

    ``table[k] = fl(table[k-1] · decay)`` from ``table[0] = 1`` (the reference's very
    multiplications) for k < ``n_table``, which ends before the first value that is 0 or below
    ``trace_cutoff``; ``table_settle = table · 2^55``; ``check_from``, the first age whose trace
    is below ``_SETTLE_FROM`` (``max_steps + 1``: none).
    """
    table = np.empty(max_steps + 1, dtype=np.float64)
    table_settle = np.empty(max_steps + 1, dtype=np.float64)
    table[0] = 1.0
    table_settle[0] = _SETTLE_SCALE
    n_table = 1
    check_from = max_steps + 1
    while n_table < max_steps + 1:
        e = table[n_table - 1] * decay
        if e < trace_cutoff or e == 0.0:
            break
        if e < _SETTLE_FROM and check_from > n_table:
            check_from = n_table
        table[n_table] = e
        table_settle[n_table] = e * _SETTLE_SCALE
        n_table += 1
    return table, table_settle, n_table, check_from


@njit(cache=True, inline="always")
def track_big(big, step):  # pragma: no cover - compiled
    """max(big, |α·δ|) of the episode so far; NaN (no exact skip) after a NaN or infinite α·δ."""
    m = abs(step)
    if big == big and not m <= big:
        return m if m <= _MAX_FINITE else np.nan
    return big


@njit(cache=True, inline="always")
def catch_up(  # pragma: no cover - compiled
    p, upto, visit, done, q, steps_of, table, table_settle, n_table, check_from, big
):
    """Pair ``p`` receives its pending additions through time ``upto``.

    The lazy update of :func:`~landmark_rl.agents.kernels.lazy_kernel` (see its docstring).

    Inlined at numba's IR level (``inline="always"``), so no compiled call per pair.
    """
    v = visit[p]
    tau = done[p] + 1
    if v < 0 or tau > upto:
        return
    done[p] = upto
    age = tau - v
    last = upto - v
    if last >= n_table:
        last = n_table - 1  # older traces are 0: nothing to add
    if age > last:
        return
    qp = q[p]
    stop = last + 1 if last < check_from else check_from
    while age < stop:
        qp = qp + steps_of[v + age] * table[age]
        age += 1
    while age <= last:
        # Exact skip: see landmark_rl.agents.kernels.lazy_kernel's docstring.
        bound = big * table_settle[age]
        if bound < _SETTLE_FLOOR:
            bound = _SETTLE_FLOOR
        if abs(qp) >= bound:
            break
        qp = qp + steps_of[v + age] * table[age]
        age += 1
    q[p] = qp


#: Steps a trace stays in the eager window of :func:`~landmark_rl.agents.kernels.window_kernel`
#: after its visit.
WINDOW = 1024


@njit(cache=True, inline="always")
def window_arrays(n_pairs, n_table):  # pragma: no cover - compiled
    """The eager window: ``(K, mask, ring, slot_of, slot_pair, slot_e, slot_q)``.

    ``K``, the steps a trace stays young; ``ring[t & mask]``, the pair visited at step t (for
    the last ``K`` steps); ``slot_of[p]``, p's slot (-1: none); by slot, its pair, trace and Q.
    """
    K = WINDOW if WINDOW < n_table else n_table
    R = 1
    while R < K:
        R *= 2
    ring = np.zeros(R, dtype=np.int64)
    slot_of = np.full(n_pairs, -1, dtype=np.int64)
    slot_pair = np.empty(K + 1, dtype=np.int64)
    slot_e = np.empty(K + 1, dtype=np.float64)
    slot_q = np.empty(K + 1, dtype=np.float64)
    return K, R - 1, ring, slot_of, slot_pair, slot_e, slot_q


@njit(cache=True, inline="always")
def advance(rng, sim, s, a):  # pragma: no cover - compiled
    """:func:`env_step` on ``sim``, the tuple of :func:`sim_arrays` (unpacked here, inlined).

    Measured as fast as :func:`env_step` with the arrays written out, on the inlined floor of
    benchmarks/kernel_floor.py.
    """
    n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id, obs_cum, terminal, \
        reward, n_obs = sim  # fmt: skip
    return env_step(
        rng, s, a, n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id, obs_cum,
        terminal, reward, n_obs,
    )  # fmt: skip


#: :func:`explore_action` and :func:`greedy_action` compiled again to be inlined: one source, no
#: compiled call per step (an out-of-line call costs more than the rest of a floor step).
explore_action_inline = njit(cache=True, inline="always")(explore_action.py_func)
greedy_action_inline = njit(cache=True, inline="always")(greedy_action.py_func)


@njit(cache=True, inline="always")
def epsilon_greedy(rng, q, o, n_actions, epsilon):  # pragma: no cover - compiled
    """:func:`select_action` inlined: its draws and its action, no compiled call."""
    if explores(rng, epsilon):
        return explore_action_inline(rng, n_actions)
    return greedy_action_inline(rng, q, o, n_actions)
