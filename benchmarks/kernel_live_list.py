"""Today's (before issue 11) live-list kernel, frozen for ``make bench``: the speed to beat.

This is ``landmark_rl.agents.kernels.run_episodes_kernel`` as of commit 765edd9: a compact list of
live traces, each decayed by multiplication every step and swap-removed when it falls below
``trace_cutoff`` (default then 1e-8) or reaches 0. ``benchmarks/kernel.py`` times it beside the
new default kernel in the same run; nothing in the package uses it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from landmark_rl.agents.kernels import sample_row, select_action


@njit(cache=True)
def live_list_kernel(  # pragma: no cover - compiled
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


def run_live_list(rng, arrays, q, landmark_mask, epsilons, rule, params):
    """``live_list_kernel`` called as ``landmark_rl.agents.kernels.run_with_params`` calls the
    package's kernel (no recording); returns (steps, returns, success)."""
    empty = np.empty(0, dtype=np.int64)
    steps, returns, success, _ = live_list_kernel(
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
        arrays.n_actions,
        np.ascontiguousarray(landmark_mask, dtype=np.bool_),
        q.reshape(-1),
        np.ascontiguousarray(epsilons, dtype=np.float64),
        int(rule),
        float(params.alpha),
        float(params.gamma),
        float(params.lam),
        int(params.max_steps),
        float(params.trace_cutoff),
        empty,
        empty,
    )
    return steps, returns, success
