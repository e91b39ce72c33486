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

from landmark_rl.agents.kernels import (
    batch_outputs,
    env_step,
    explores,
    sim_arrays,
    start_episode,
)
from landmark_rl.agents.kernels import explore_action as _explore_action
from landmark_rl.agents.kernels import greedy_action as _greedy_action

# The kernels' own action helpers, compiled again to be inlined: one source, no call per step.
explore_action = njit(cache=True, inline="always")(_explore_action.py_func)
greedy_action = njit(cache=True, inline="always")(_greedy_action.py_func)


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
    n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id, obs_cum, terminal, \
        reward, n_obs = sim_arrays(env)  # fmt: skip
    t = 0
    for episode in range(epsilons.shape[0]):
        epsilon = epsilons[episode]
        s, o = start_episode(rng, env, start_ptr)
        if explores(rng, epsilon):
            a = explore_action(rng, n_actions)
        else:
            a = greedy_action(rng, q, o, n_actions)
        t = 0
        total = 0.0
        while True:
            s2, o2, r, is_done = env_step(
                rng, s, a, n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id,
                obs_cum, terminal, reward, n_obs,
            )  # fmt: skip
            total += r
            t += 1
            if is_done:
                success[episode] = env.goal[s2]
                break
            if explores(rng, epsilon):
                a2 = explore_action(rng, n_actions)
            else:
                a2 = greedy_action(rng, q, o2, n_actions)
            if t >= max_steps:
                break
            s = s2
            o = o2
            a = a2
        steps[episode] = t
        returns[episode] = total
    return steps, returns, success, t
