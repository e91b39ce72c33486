"""Compiled episode kernels: simulate a FinitePOMDP and learn with Sarsa(λ) or SarsaLandmark.

Everything per step runs in numba-compiled code. The random stream is a ``np.random.Generator``
passed in (numba shares its state with numpy), consumed only through ``rng.random()`` in exactly
the order of :mod:`landmark_rl.agents.reference`, so both give identical episodes for a seed:

1. start state (``sample_row`` on the start distribution), first observation (``observations[0]``);
2. ε-greedy action: ``u = rng.random()``; explore if ``u < ε`` with action
   ``int(rng.random() * A)``; otherwise greedy, and when several actions tie for the maximum,
   ``ties[int(rng.random() * n_ties)]``;
3. each step: successor state, then observation (``sample_row`` each), then — unless the
   successor is terminal — the next action (step 2).

Traces are kept as a time-ordered list of live (observation, action) pairs with their values
read from a table by age (see :func:`run_episodes_kernel`), so the cost of a step does not
depend on the size of the Q table and no trace is ever decayed one by one. By default
(``trace_cutoff = 0``) the kernel is exact: every episode and every Q bit equals the reference
with no cutoff; a positive ``trace_cutoff`` drops traces below it (the reference applies the
same rule), an opt-in approximation.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from landmark_rl.agents.params import RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import KernelArrays
from landmark_rl.model import sample_row as model_sample_row

#: :func:`landmark_rl.model.sample_row` compiled: one source for the kernels and the reference.
sample_row = njit(cache=True)(model_sample_row)


@njit(cache=True)
def select_action(rng, q, o, n_actions, epsilon):  # pragma: no cover - compiled
    """ε-greedy action for observation ``o`` from the flat Q table, ties broken uniformly.

    Two passes over the row instead of a tie buffer: the compiled loop stays in registers.
    """
    u = rng.random()
    if u < epsilon:
        a = int(rng.random() * n_actions)
        return a if a < n_actions else n_actions - 1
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


#: Traces below this are "tiny": a trace table entry < 2^-960 times any step α·δ ≥ 2^-62 is still
#: a normal number, and the update it makes is skipped when it provably changes nothing.
TINY_TRACE = 2.0**-960
#: 2^54: |x| ≤ |q|·2^-54 is strictly below half an ulp of a normal q, so fl(q + x) == q.
_HALF_ULP_SCALE = 2.0**54
_SMALLEST_NORMAL = 2.0**-1022


@njit(cache=True)
def run_episodes_kernel(  # pragma: no cover - compiled
    rng,
    trans_ptr,
    trans_next,
    trans_cum,
    trans_reward,
    obs_ptr,
    obs_id,
    obs_cum,
    reward_sao,
    start_states,
    start_cum,
    init_obs_ptr,
    init_obs_id,
    init_obs_cum,
    terminal,
    goal,
    n_actions,
    landmark,
    q,
    epsilons,
    rule,
    alpha,
    gamma,
    lam,
    max_steps,
    trace_cutoff,
    record_obs,
    record_act,
):
    """Run ``len(epsilons)`` episodes, updating the flat Q table (O*A,) in place.

    Returns (steps, returns, success, trajectory_length). When ``record_obs`` is non-empty
    (length ``max_steps + 1``, with ``record_act`` of length ``max_steps``) the observations
    o_0..o_T and actions a_0..a_{T-1} of the last episode are written there.

    Traces by age. A replacing trace is 1 at a visit and is then multiplied by the same
    ``decay`` every step until the next visit (or a landmark, which zeroes it), so its value is
    ``table[age]`` with ``table[k] = fl(table[k-1] · decay)``: the same multiplications as the
    reference makes, hence bit-identical values, and no per-step decay work at all. The table
    ends at the first value that is 0 or below ``trace_cutoff`` (the reference drops the trace
    there) and grows on demand, so it never holds more ages than the episode reached.

    Live traces are a doubly linked list of pairs in visit order (oldest first): a visit
    unlinks the pair and appends it, the oldest traces die first (unlinked from the head), a
    landmark or a new episode empties the list. Every step costs O(live traces).

    Exact shortcuts (each leaves every Q bit-identical to the reference):
    - α·δ == 0 changes no Q (q + 0 == q; Q is never -0.0), so the Q loop is skipped;
    - a pair whose trace is tiny (< :data:`TINY_TRACE`, typically subnormal: slow on x86) is
      skipped when |q| ≥ max(|α·δ|·table[tiny_age]·2^54, 2^-1022): its increment is then below
      half an ulp of q and rounding gives q back.
    """
    n_episodes = epsilons.shape[0]
    steps = np.zeros(n_episodes, dtype=np.int64)
    returns = np.zeros(n_episodes, dtype=np.float64)
    success = np.zeros(n_episodes, dtype=np.bool_)
    n_pairs = q.shape[0]
    # Linked list over pairs 0..n_pairs-1 with sentinel n_pairs: nxt[end] is the oldest pair,
    # prv[end] the newest; visit[p] is the time of p's last visit, -1 when p has no trace.
    end = n_pairs
    nxt = np.empty(n_pairs + 1, dtype=np.int64)
    prv = np.empty(n_pairs + 1, dtype=np.int64)
    visit = np.full(n_pairs, -1, dtype=np.int64)
    nxt[end] = end
    prv[end] = end
    # Trace by age: table[0..n_table-1]; table_done once the next value would be dropped.
    table = np.empty(64, dtype=np.float64)
    table[0] = 1.0
    n_table = 1
    table_done = False
    tiny_age = max_steps + 1  # first age whose trace is tiny (beyond any age until reached)
    start_ptr = np.empty(2, dtype=np.int64)
    start_ptr[0] = 0
    start_ptr[1] = start_states.shape[0]
    reward_has_obs = reward_sao.shape[0] > 0
    recording = record_obs.shape[0] > 0
    landmark_rule = rule == 1
    # eq. (2): other traces decay by γλ; eq. (5): by γ away from landmarks (λ = 1).
    decay = gamma if landmark_rule else gamma * lam
    t = 0
    for episode in range(n_episodes):
        epsilon = epsilons[episode]
        p = nxt[end]
        while p != end:
            visit[p] = -1
            p = nxt[p]
        nxt[end] = end
        prv[end] = end
        s = start_states[sample_row(rng, start_ptr, start_cum, 0)]
        o = init_obs_id[sample_row(rng, init_obs_ptr, init_obs_cum, s)]
        a = select_action(rng, q, o, n_actions, epsilon)
        if recording:
            record_obs[0] = o
        t = 0
        total = 0.0
        while True:
            k = sample_row(rng, trans_ptr, trans_cum, s * n_actions + a)
            s2 = trans_next[k]
            o2 = obs_id[sample_row(rng, obs_ptr, obs_cum, s2 * n_actions + a)]
            if reward_has_obs:
                r = reward_sao[a, s, s2, o2]
            else:
                r = trans_reward[k]
            total += r
            t += 1
            if recording:
                record_act[t - 1] = a
                record_obs[t] = o2
            pair = o * n_actions + a
            done = terminal[s2]
            a2 = 0
            if done:
                # Q of a terminal observation is 0.
                delta = r - q[pair]
            else:
                a2 = select_action(rng, q, o2, n_actions, epsilon)
                delta = r + gamma * q[o2 * n_actions + a2] - q[pair]
            step = alpha * delta
            if landmark_rule and landmark[o]:
                # eq. (5), landmark case: every other trace is set to 0.
                p = nxt[end]
                while p != end:
                    visit[p] = -1
                    p = nxt[p]
                nxt[end] = end
                prv[end] = end
            else:
                # The current pair's old trace is replaced below (eq. 1 / 4): unlink it.
                if visit[pair] >= 0:
                    before = prv[pair]
                    after = nxt[pair]
                    nxt[before] = after
                    prv[after] = before
                # eq. (2) / (5): every other trace is now table[t - visit]; unlink the oldest
                # pairs whose trace the reference has dropped (0 or below the cutoff).
                while True:
                    p = nxt[end]
                    if p == end:
                        break
                    age = t - visit[p]
                    if age < n_table:
                        break
                    if table_done:
                        visit[p] = -1
                        after = nxt[p]
                        nxt[end] = after
                        prv[after] = end
                        continue
                    # Ages grow by one per step: extend the table by one value.
                    e = table[n_table - 1] * decay
                    if e < trace_cutoff or e == 0.0:
                        table_done = True
                        continue
                    if n_table == table.shape[0]:
                        bigger = np.empty(2 * n_table, dtype=np.float64)
                        bigger[:n_table] = table[:n_table]
                        table = bigger
                    if e < TINY_TRACE and tiny_age > n_table:
                        tiny_age = n_table
                    table[n_table] = e
                    n_table += 1
            # eq. (1) / (4): the replacing trace, table[0] = 1, appended as the newest.
            newest = prv[end]
            nxt[newest] = pair
            prv[pair] = newest
            nxt[pair] = end
            prv[end] = pair
            visit[pair] = t
            # eq. (3) / (6) for every live pair, newest first; α·δ = 0 would change nothing.
            if step != 0.0:
                p = pair
                while p != end:
                    age = t - visit[p]
                    if age >= tiny_age:
                        break
                    q[p] += step * table[age]
                    p = prv[p]
                if p != end:
                    bound = abs(step) * table[tiny_age] * _HALF_ULP_SCALE
                    if bound < _SMALLEST_NORMAL:
                        bound = _SMALLEST_NORMAL
                    while p != end:
                        qp = q[p]
                        if not abs(qp) >= bound:
                            q[p] = qp + step * table[t - visit[p]]
                        p = prv[p]
            if done:
                success[episode] = goal[s2]
                break
            if t >= max_steps:
                # Truncated, not terminal: the update above bootstrapped from Q(o', a').
                break
            s = s2
            o = o2
            a = a2
        steps[episode] = t
        returns[episode] = total
    return steps, returns, success, t


class BatchResult(NamedTuple):
    """What a batch of episodes produced."""

    steps: np.ndarray  # int64 (n,)
    returns: np.ndarray  # float64 (n,), undiscounted
    success: np.ndarray  # bool (n,), ended in a goal state
    observations: np.ndarray | None  # o_0..o_T of the last episode when recorded
    actions: np.ndarray | None  # a_0..a_{T-1} of the last episode when recorded


def run_episodes(
    rng: np.random.Generator,
    arrays: KernelArrays,
    q: np.ndarray,
    landmark_mask: np.ndarray,
    epsilons: np.ndarray,
    *,
    rule: int,
    alpha: float,
    gamma: float,
    lam: float,
    max_steps: int,
    trace_cutoff: float,
    record: bool = False,
) -> BatchResult:
    """Run one compiled batch of episodes (one ε per episode), updating ``q`` (O, A) in place.

    Args:
        rng: the random stream (advanced in place).
        arrays: ``model.kernel_arrays``.
        q: C-contiguous float64 (O, A) Q table, updated in place.
        landmark_mask: (O,) bool, the landmark observations SarsaLandmark uses.
        epsilons: float64 (n,), ε of each episode of the batch.
        rule: :data:`RULE_SARSA_LAMBDA` or :data:`RULE_SARSA_LANDMARK`.
        record: record the trajectory of the (last) episode; use with one episode.
    """
    n_obs, n_actions = arrays.n_observations, arrays.n_actions
    if q.shape != (n_obs, n_actions) or q.dtype != np.float64 or not q.flags.c_contiguous:
        raise LandmarkRLError(
            f"q must be a C-contiguous float64 array of shape {(n_obs, n_actions)}"
        )
    landmark_mask = np.ascontiguousarray(landmark_mask, dtype=np.bool_)
    if landmark_mask.shape != (n_obs,):
        raise LandmarkRLError(
            f"landmark mask must have shape ({n_obs},), got {landmark_mask.shape}"
        )
    if rule not in (RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK):
        raise LandmarkRLError(f"rule must be {RULE_SARSA_LAMBDA} or {RULE_SARSA_LANDMARK}")
    epsilons = np.ascontiguousarray(epsilons, dtype=np.float64).reshape(-1)
    if record:
        record_obs = np.empty(max_steps + 1, dtype=np.int64)
        record_act = np.empty(max_steps, dtype=np.int64)
    else:
        record_obs = np.empty(0, dtype=np.int64)
        record_act = np.empty(0, dtype=np.int64)
    steps, returns, success, length = run_episodes_kernel(
        rng,
        arrays.trans_ptr,
        arrays.trans_next,
        arrays.trans_cum,
        arrays.trans_reward,
        arrays.obs_ptr,
        arrays.obs_id,
        arrays.obs_cum,
        arrays.reward_sao,
        arrays.start_states,
        arrays.start_cum,
        arrays.init_obs_ptr,
        arrays.init_obs_id,
        arrays.init_obs_cum,
        arrays.terminal,
        arrays.goal,
        n_actions,
        landmark_mask,
        q.reshape(-1),
        epsilons,
        int(rule),
        float(alpha),
        float(gamma),
        float(lam),
        int(max_steps),
        float(trace_cutoff),
        record_obs,
        record_act,
    )
    if record and len(epsilons):
        return BatchResult(
            steps, returns, success, record_obs[: length + 1].copy(), record_act[:length].copy()
        )
    return BatchResult(steps, returns, success, None, None)


def run_with_params(model, rule, params, q, landmark_mask, epsilons, rng, record=False):
    """:func:`run_episodes` on ``model`` with the rule's constants taken from ``params``.

    Args:
        model: a FinitePOMDP (its ``kernel_arrays`` are used).
        params: a :class:`~landmark_rl.agents.params.LearningParams`.
        The others as in :func:`run_episodes`.
    """
    return run_episodes(
        rng,
        model.kernel_arrays,
        q,
        landmark_mask,
        epsilons,
        rule=rule,
        alpha=params.alpha,
        gamma=params.gamma,
        lam=params.lam,
        max_steps=params.max_steps,
        trace_cutoff=params.trace_cutoff,
        record=record,
    )
