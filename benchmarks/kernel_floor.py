"""The no-learning floor of ``make bench``: the kernels' simulation and ε-greedy policy, no update.

:func:`floor_kernel` takes the kernels' arguments and does what they do per step except learning:
the same successor, observation and reward look-ups (``sample_row`` on the same CSR arrays), the
same ε-greedy action with uniform tie-breaking on a *fixed* Q table, the same episode ends
(terminal, ``max_steps``) and the same per-episode outputs. Its steps per second bound what any
learning kernel can reach on the machine; ``benchmarks/kernel.py`` runs it on the final Q of the
learning run with the same seed and ε schedule, so that its episodes look like the trained ones.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from landmark_rl.agents.kernels import sample_row, select_action


@njit(cache=True)
def floor_kernel(  # pragma: no cover - compiled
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
    """The learning kernels' episodes on the fixed Q table ``q`` (not modified)."""
    n_episodes = epsilons.shape[0]
    steps = np.zeros(n_episodes, dtype=np.int64)
    returns = np.zeros(n_episodes, dtype=np.float64)
    success = np.zeros(n_episodes, dtype=np.bool_)
    start_ptr = np.empty(2, dtype=np.int64)
    start_ptr[0] = 0
    start_ptr[1] = start_states.shape[0]
    reward_has_obs = reward_sao.shape[0] > 0
    t = 0
    for episode in range(n_episodes):
        epsilon = epsilons[episode]
        s = start_states[sample_row(rng, start_ptr, start_cum, 0)]
        o = init_obs_id[sample_row(rng, init_obs_ptr, init_obs_cum, s)]
        a = select_action(rng, q, o, n_actions, epsilon)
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
            if terminal[s2]:
                success[episode] = goal[s2]
                break
            a2 = select_action(rng, q, o2, n_actions, epsilon)
            if t >= max_steps:
                break
            s = s2
            o = o2
            a = a2
        steps[episode] = t
        returns[episode] = total
    return steps, returns, success, t
