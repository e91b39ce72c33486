"""Compiled kernel of the learners beyond trace cutting (docs/semantics.md#beyond-trace-cutting).

One episode loop serves Watkins's Q(λ) (``q_lambda``), Q(λ) with the landmark rule
(``q_landmark``), the landmark memory (``sarsa_landmark_memory``) and SarsaLandmark with
landmark-order shaping. It reuses the inlined episode helpers of :mod:`landmark_rl.agents.step`
and draws random numbers in their order, so :mod:`landmark_rl.agents.beyond_reference` gives the
same episodes, returns and Q bits for a seed. Traces are kept as a compact live list (the
``live_list_kernel`` scheme): exact, and short because traces die at landmarks and, for Q(λ), at
exploratory actions.

The table key of observation ``o`` with landmark memory ``m`` (the slot of the last landmark
observed in the episode up to and including ``o``; slot 0: none yet) is ``m · O + o`` when
``memory`` is set, else ``o``. With ``unsplit_start`` a key with m ≥ 1 not ``used`` yet takes,
the moment the learner enters it, the current values of key ``o`` (``memory_start =
"unsplit"``). The shaping potential is ``phi[m]`` (0 for the terminal).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from landmark_rl.agents.step import (
    advance,
    batch_outputs,
    epsilon_greedy,
    sim_arrays,
    start_episode,
)


@njit(cache=True, inline="always")
def _row_max(q, row, n_actions):  # pragma: no cover - compiled
    best = q[row]
    for a in range(1, n_actions):
        if q[row + a] > best:
            best = q[row + a]
    return best


@njit(cache=True, inline="always")
def _enter(q, used, key, o, n_o, n_actions, unsplit_start):  # pragma: no cover - compiled
    # A split key's first use: it starts from what the unsplit key has learned so far.
    if unsplit_start and key >= n_o and not used[key]:
        used[key] = True
        for b in range(n_actions):
            q[key * n_actions + b] = q[o * n_actions + b]


@njit(cache=True)
def beyond_kernel(  # pragma: no cover - compiled
    rng,
    env,
    landmark,
    slot_of,
    phi,
    q,
    epsilons,
    q_learning,
    landmark_cut,
    memory,
    alpha,
    gamma,
    decay,
    max_steps,
    trace_cutoff,
    record_obs,
    record_act,
    unsplit_start,
    used,
):
    """Run ``len(epsilons)`` episodes, updating the flat Q table in place.

    Args:
        landmark: (O,) bool, the landmark observations in use.
        slot_of: (O,) int64, the memory slot (≥ 1) of each landmark observation.
        phi: (slots,) float64, the shaping potential of each slot (all 0: no shaping).
        q_learning: Watkins's target max Q(o', ·) and traces cut after an exploratory action;
            otherwise Sarsa's target Q(o', a').
        landmark_cut: traces of other pairs are zeroed at a landmark (eq. (5)).
        memory: the key holds the landmark slot.
        decay: a trace's decay per step (γλ, or γ for the landmark rule).
        unsplit_start: a memory key (m ≥ 1) first entered starts from key ``o``'s values.
        used: (keys,) bool, the memory keys entered so far (updated in place).

    Returns (steps, returns, success, trajectory_length) as the kernels of
    :mod:`landmark_rl.agents.kernels` do; returns are the environment's rewards (unshaped).
    """
    steps, returns, success, start_ptr = batch_outputs(env, epsilons.shape[0])
    sim = sim_arrays(env)
    n_actions = env.n_actions
    n_o = env.n_observations
    recording = record_obs.shape[0] > 0
    n_pairs = q.shape[0]
    live_trace = np.zeros(n_pairs, dtype=np.float64)
    slot_of_pair = np.full(n_pairs, -1, dtype=np.int64)
    live = np.empty(n_pairs, dtype=np.int64)
    n_live = 0
    t = 0
    for episode in range(epsilons.shape[0]):
        epsilon = epsilons[episode]
        for i in range(n_live):
            slot_of_pair[live[i]] = -1
        n_live = 0
        s, o = start_episode(rng, env, start_ptr)
        m = slot_of[o] if landmark[o] else 0
        key = (m * n_o + o) if memory else o
        _enter(q, used, key, o, n_o, n_actions, unsplit_start)
        a = epsilon_greedy(rng, q, key, n_actions, epsilon)
        greedy_now = q[key * n_actions + a] == _row_max(q, key * n_actions, n_actions)
        if recording:
            record_obs[0] = o
        t = 0
        total = 0.0
        while True:
            s2, o2, r, is_done = advance(rng, sim, s, a)
            total += r
            t += 1
            if recording:
                record_act[t - 1] = a
                record_obs[t] = o2
            pair = key * n_actions + a
            a2 = 0
            m2 = m
            key2 = 0
            greedy_next = True
            if is_done:
                delta = (r - phi[m]) - q[pair]  # Φ(terminal) = 0
            else:
                if landmark[o2]:
                    m2 = slot_of[o2]
                key2 = (m2 * n_o + o2) if memory else o2
                _enter(q, used, key2, o2, n_o, n_actions, unsplit_start)
                row2 = key2 * n_actions
                a2 = epsilon_greedy(rng, q, key2, n_actions, epsilon)
                best2 = _row_max(q, row2, n_actions)
                greedy_next = q[row2 + a2] == best2
                shaped = r + (gamma * phi[m2] - phi[m])  # F = γΦ(next) − Φ(current)
                target = best2 if q_learning else q[row2 + a2]
                delta = shaped + gamma * target - q[pair]
            step = alpha * delta
            cut = (landmark_cut and landmark[o]) or (q_learning and not greedy_now)
            if cut:
                for i in range(n_live):
                    slot_of_pair[live[i]] = -1
                n_live = 0
            else:
                j = slot_of_pair[pair]
                if j >= 0:
                    n_live -= 1
                    last = live[n_live]
                    live[j] = last
                    live_trace[j] = live_trace[n_live]
                    slot_of_pair[last] = j
                    slot_of_pair[pair] = -1
                i = 0
                while i < n_live:
                    p = live[i]
                    e = live_trace[i] * decay
                    if e < trace_cutoff or e == 0.0:
                        n_live -= 1
                        last = live[n_live]
                        live[i] = last
                        live_trace[i] = live_trace[n_live]
                        slot_of_pair[last] = i
                        slot_of_pair[p] = -1
                    else:
                        live_trace[i] = e
                        q[p] += step * e
                        i += 1
            slot_of_pair[pair] = n_live
            live[n_live] = pair
            live_trace[n_live] = 1.0
            n_live += 1
            q[pair] += step * 1.0
            if is_done:
                success[episode] = env.goal[s2]
                break
            if t >= max_steps:
                break
            s = s2
            o = o2
            a = a2
            m = m2
            key = key2
            greedy_now = greedy_next
        steps[episode] = t
        returns[episode] = total
    return steps, returns, success, t
