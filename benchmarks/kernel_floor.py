"""The no-learning floor of ``make bench``: the kernels' simulation and ε-greedy policy, no update.

:func:`floor_kernel` takes the kernels' arguments and does what they do per step except learning:
the same successor, observation and reward look-ups (``sample_row`` on the same CSR arrays), the
same ε-greedy action with uniform tie-breaking on a *fixed* Q table, the same episode ends
(terminal, ``max_steps``) and the same per-episode outputs. Every helper is inlined at numba's IR
level (no compiled call per step: an out-of-line ``select_action`` call costs more than the rest
of a step), so its steps per second bound what any learning kernel can reach on the machine.
``benchmarks/kernel.py`` runs it on the final Q of the learning run with the same seed and ε
schedule, so that its episodes look like the trained ones, and with ε = 1 (every action uniform:
the *pure simulation*, no Q read at all).
"""

from __future__ import annotations

from numba import njit

from landmark_rl.agents.step import (
    advance,
    batch_outputs,
    epsilon_greedy,
    sim_arrays,
    start_episode,
)


@njit(cache=True)
def floor_kernel(  # pragma: no cover - compiled
    rng,
    env,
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
    steps, returns, success, start_ptr = batch_outputs(env, epsilons.shape[0])
    sim = sim_arrays(env)
    n_actions = env.n_actions
    t = 0
    for episode in range(epsilons.shape[0]):
        epsilon = epsilons[episode]
        s, o = start_episode(rng, env, start_ptr)
        a = epsilon_greedy(rng, q, o, n_actions, epsilon)
        t = 0
        total = 0.0
        while True:
            s2, o2, r, is_done = advance(rng, sim, s, a)
            total += r
            t += 1
            if is_done:
                success[episode] = env.goal[s2]
                break
            a2 = epsilon_greedy(rng, q, o2, n_actions, epsilon)
            if t >= max_steps:
                break
            s = s2
            o = o2
            a = a2
        steps[episode] = t
        returns[episode] = total
    return steps, returns, success, t
