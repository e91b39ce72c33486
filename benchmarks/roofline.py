"""The exact-update roofline of ``make bench``: the least work an exact kernel must do per step.

An exact kernel must leave every Q value with the reference's bits, so it must perform at least
every addition of eq. (3)/(6) that *changes* a value: ``fl(q[p] + α·δ·η(p)) != q[p]``. Every
other addition of the reference (a zero trace, α·δ = 0, an increment below half an ulp of Q) can
be skipped by a kernel that proves it changes nothing, as the window and lazy kernels do. So

    roofline time per step = inlined floor per step + changed additions per step × cost of one

where the floor is :func:`kernel_floor.floor_kernel` (simulation and ε-greedy, no learning) and
the cost of one addition is measured in the tightest compiled loop there is
(:func:`addition_cost_ns`: contiguous trace and Q arrays, ``e = e·decay; q = q + α·δ·e``, which
LLVM vectorises). No exact kernel can beat it on this machine; it is a limit, not a target that
is reachable as it stands (a kernel must also find the pairs to update).

:func:`counting_run` counts the changed additions with a compiled twin of the plain-Python
reference (:class:`landmark_rl.agents.reference.TabularSarsa`, which counts the same numbers as
``additions`` / ``changed_additions``): the live traces as a compact list, the reference's very
operations on them, so Q and the counts equal the reference's (tests/test_benchmarks.py).
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from landmark_rl.agents.step import (
    advance,
    batch_outputs,
    epsilon_greedy,
    sim_arrays,
    start_episode,
    trace_decay,
)


@njit(cache=True)
def counting_kernel(  # pragma: no cover - compiled
    rng, env, landmark, q, epsilons, rule, alpha, gamma, lam, max_steps, trace_cutoff
):
    """The reference's episodes and updates; returns (steps, additions, changed additions).

    ``additions``: the reference's additions (pairs with a non-zero trace, every step);
    ``changed``: those that change the Q value they add to.
    """
    steps, _, _, start_ptr = batch_outputs(env, epsilons.shape[0])
    sim = sim_arrays(env)
    n_actions = env.n_actions
    landmark_rule, decay = trace_decay(rule, gamma, lam)
    n_pairs = q.shape[0]
    trace = np.zeros(n_pairs, dtype=np.float64)
    live = np.empty(n_pairs, dtype=np.int64)
    is_live = np.zeros(n_pairs, dtype=np.bool_)
    n_live = 0
    additions = 0
    changed = 0
    for episode in range(epsilons.shape[0]):
        epsilon = epsilons[episode]
        for i in range(n_live):
            trace[live[i]] = 0.0
            is_live[live[i]] = False
        n_live = 0
        s, o = start_episode(rng, env, start_ptr)
        a = epsilon_greedy(rng, q, o, n_actions, epsilon)
        t = 0
        while True:
            s2, o2, r, is_done = advance(rng, sim, s, a)
            t += 1
            pair = o * n_actions + a
            a2 = 0
            if is_done:
                delta = r - q[pair]
            else:
                a2 = epsilon_greedy(rng, q, o2, n_actions, epsilon)
                delta = r + gamma * q[o2 * n_actions + a2] - q[pair]
            if landmark_rule and landmark[o]:
                for i in range(n_live):
                    trace[live[i]] = 0.0
                    is_live[live[i]] = False
                n_live = 0
            else:
                i = 0
                while i < n_live:
                    p = live[i]
                    e = trace[p] * decay
                    if e < trace_cutoff or e == 0.0:
                        e = 0.0
                    trace[p] = e
                    if e == 0.0:
                        is_live[p] = False
                        n_live -= 1
                        live[i] = live[n_live]
                    else:
                        i += 1
            trace[pair] = 1.0
            if not is_live[pair]:
                is_live[pair] = True
                live[n_live] = pair
                n_live += 1
            step = alpha * delta
            for i in range(n_live):
                p = live[i]
                new = q[p] + step * trace[p]
                additions += 1
                if new != q[p]:
                    changed += 1
                q[p] = new
            if is_done or t >= max_steps:
                break
            s = s2
            o = o2
            a = a2
        steps[episode] = t
    return steps, additions, changed


def counting_run(model, rule, params, landmark, epsilons, seed, q=None):
    """Run :func:`counting_kernel` from ``q`` (zeros by default; updated in place).

    Returns (steps per episode, additions, changed additions, final Q as (O, A)).
    """
    shape = (model.n_observations, model.n_actions)
    q = np.zeros(shape) if q is None else q
    steps, additions, changed = counting_kernel(
        np.random.default_rng(seed), model.kernel_arrays,
        np.ascontiguousarray(landmark, dtype=np.bool_), q.reshape(-1),
        np.ascontiguousarray(epsilons, dtype=np.float64), int(rule), float(params.alpha),
        float(params.gamma), float(params.lam), int(params.max_steps),
        float(params.trace_cutoff),
    )  # fmt: skip
    return steps, int(additions), int(changed), q


@njit(cache=True)
def _addition_loop(q, e, decay, step, repeats):  # pragma: no cover - compiled
    for _ in range(repeats):
        for i in range(q.shape[0]):
            x = e[i] * decay
            e[i] = x
            q[i] = q[i] + step * x
        # Re-arm the traces so they never go subnormal (slow arithmetic) and the loop is not
        # optimised away.
        if e[0] < 1e-30:
            e[:] = 1.0


def addition_cost_ns(n: int = 128, repeats: int = 200_000, trials: int = 5) -> float:
    """CPU nanoseconds of one exact trace update (decay and Q addition) in a tight loop.

    ``n`` contiguous pairs (about the size of the kernels' window on the paper domains),
    median over ``trials`` timings.
    """
    q = np.zeros(n)
    e = np.ones(n)
    _addition_loop(q, e, 0.81, 1e-3, 10)
    samples = []
    for _ in range(trials):
        t0 = time.process_time()
        _addition_loop(q, e, 0.81, 1e-3, repeats)
        samples.append((time.process_time() - t0) / (n * repeats) * 1e9)
    return float(np.median(samples))


def roofline_steps_per_second(floor_steps_per_second, changed_per_step, add_ns):
    """Steps per second of an exact kernel doing only the floor's work and the changed additions."""
    return 1.0 / (1.0 / floor_steps_per_second + changed_per_step * add_ns * 1e-9)
