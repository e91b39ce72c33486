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

Traces are kept as a list of live (observation, action) pairs, so the cost of a step does not
depend on the size of the Q table; a trace that decays below ``trace_cutoff`` is set to 0 and
dropped (the reference applies the same rule).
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
    """
    n_episodes = epsilons.shape[0]
    steps = np.zeros(n_episodes, dtype=np.int64)
    returns = np.zeros(n_episodes, dtype=np.float64)
    success = np.zeros(n_episodes, dtype=np.bool_)
    n_pairs = q.shape[0]
    live_trace = np.zeros(n_pairs, dtype=np.float64)
    slot_of = np.full(n_pairs, -1, dtype=np.int64)
    # Live traces as a compact list: pair index and trace value by slot, and the slot of each
    # pair (-1 when its trace is 0). Dropping swaps the last slot in.
    live = np.empty(n_pairs, dtype=np.int64)
    n_live = 0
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
        for i in range(n_live):
            slot_of[live[i]] = -1
        n_live = 0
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
                for i in range(n_live):
                    slot_of[live[i]] = -1
                n_live = 0
            else:
                # Take the current pair out first; it gets the replacing trace below.
                j = slot_of[pair]
                if j >= 0:
                    n_live -= 1
                    last = live[n_live]
                    live[j] = last
                    live_trace[j] = live_trace[n_live]
                    slot_of[last] = j
                    slot_of[pair] = -1
                i = 0
                # eq. (2) / (5) then eq. (3) / (6) for every other live pair, in one pass.
                while i < n_live:
                    p = live[i]
                    e = live_trace[i] * decay
                    if e < trace_cutoff or e == 0.0:
                        n_live -= 1
                        last = live[n_live]
                        live[i] = last
                        live_trace[i] = live_trace[n_live]
                        slot_of[last] = i
                        slot_of[p] = -1
                    else:
                        live_trace[i] = e
                        q[p] += step * e
                        i += 1
            # eq. (1) / (4): replacing trace, then its share of eq. (3) / (6).
            slot_of[pair] = n_live
            live[n_live] = pair
            live_trace[n_live] = 1.0
            n_live += 1
            q[pair] += step * 1.0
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
