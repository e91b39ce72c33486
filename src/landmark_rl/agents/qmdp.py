"""QMDP: an exact Bayes filter on the known model and the action rule of the MDP's Q*.

It learns nothing. It is the reference for *what knowing the model buys*: an agent that tracks
its belief b over the true states exactly and acts by ``argmax_a Σ_s b(s) Q*(s, a)`` (Q* of the
fully observable MDP, :func:`landmark_rl.baselines.optimal_steps`), i.e. as if all uncertainty
vanished after one step. It does not act to gain information, so it can be beaten by a learner
on tasks where sensing pays, and it is not an upper bound on what a POMDP agent can do; the
fully observable optimum is.

Per episode (the random protocol of :mod:`landmark_rl.agents.kernels`):
b_0(s) ∝ start(s) · O(o_0 | a_0 = 0, s); each step ε-greedy on the QMDP values (ties uniform),
then s', o' are sampled and b'(s') ∝ O(o' | a, s') Σ_s T(s' | s, a) b(s).

## Description
A planner with the model, not a learner: belief tracking plus the QMDP rule.

## Observation space (of the agent)
The belief over the model's states, from the observations ``Discrete(O)``.

## Action space
The model's ``Discrete(A)``.

## Rewards, starting state, episode end
The model's; s_0 from the start distribution; a terminal state or ``max_steps`` actions.

## Arguments
``LearningParams.qmdp_epsilon`` (ε, default 0), ``gamma`` (of Q*), ``max_steps``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from landmark_rl.agents.step import (
    advance,
    batch_outputs,
    explore_action,
    explores,
    greedy_action,
    sim_arrays,
    start_episode,
)
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP


@njit(cache=True, inline="always")
def observation_probability(obs_ptr, obs_col, obs_val, row, o):  # pragma: no cover
    """O(o | ·) of the observation CSR's ``row`` (0 when o is not listed)."""
    for k in range(obs_ptr[row], obs_ptr[row + 1]):
        if obs_col[k] == o:
            return obs_val[k]
    return 0.0


@njit(cache=True, inline="always")
def qmdp_values(belief, support, n_support, q_star, n_actions, vals):  # pragma: no cover
    """vals[a] = Σ_s b(s) Q*(s, a) over the belief's support, s ascending."""
    for a in range(n_actions):
        vals[a] = 0.0
    for i in range(n_support):
        s = support[i]
        b = belief[s]
        for a in range(n_actions):
            vals[a] += b * q_star[s * n_actions + a]


@njit(cache=True)
def qmdp_kernel(  # pragma: no cover - compiled
    rng, env, q_star, t_ptr, t_col, t_val, o_ptr, o_col, o_val, start, first_ptr, first_state,
    epsilons, max_steps,
):  # fmt: skip
    """Run ``len(epsilons)`` QMDP episodes; returns (steps, returns, success, status).

    ``q_star`` is the flat (S·A,) Q*; ``t_*`` and ``o_*`` the model's CSR rows ``s·A + a`` of
    T and O (the probabilities themselves, not cumulative); ``first_ptr``/``first_state`` a CSR
    by observation o of the start states that can emit o first, ascending. ``status`` 1: an
    observation the belief gave probability 0 (an inconsistent model).

    The belief is kept on its support (the states of positive belief, ascending), so a step
    costs the support's transitions, not S; every sum runs in ascending state order, the order
    of the reference, which makes the two bit-identical.
    """
    steps, returns, success, start_ptr = batch_outputs(env, epsilons.shape[0])
    sim = sim_arrays(env)
    n_actions, n_states = env.n_actions, env.n_states
    belief = np.zeros(n_states, dtype=np.float64)
    nb = np.zeros(n_states, dtype=np.float64)
    marked = np.zeros(n_states, dtype=np.bool_)
    support = np.empty(n_states, dtype=np.int64)
    candidates = np.empty(n_states, dtype=np.int64)
    n_support = 0
    vals = np.empty(n_actions, dtype=np.float64)
    for episode in range(epsilons.shape[0]):
        epsilon = epsilons[episode]
        s, o = start_episode(rng, env, start_ptr)
        for i in range(n_support):
            belief[support[i]] = 0.0
        total = 0.0
        for i in range(first_ptr[o], first_ptr[o + 1]):
            x = first_state[i]
            nb[x] = start[x] * observation_probability(o_ptr, o_col, o_val, x * n_actions, o)
            total += nb[x]
        if not total > 0.0:
            return steps, returns, success, 1
        n_support = 0
        for i in range(first_ptr[o], first_ptr[o + 1]):
            x = first_state[i]
            value = nb[x] / total
            if value > 0.0:
                belief[x] = value
                support[n_support] = x
                n_support += 1
        t = 0
        ret = 0.0
        while True:
            if explores(rng, epsilon):
                a = explore_action(rng, n_actions)
            else:
                qmdp_values(belief, support, n_support, q_star, n_actions, vals)
                a = greedy_action(rng, vals, 0, n_actions)
            s2, o2, r, is_done = advance(rng, sim, s, a)
            ret += r
            t += 1
            if is_done:
                success[episode] = env.goal[s2]
                break
            if t >= max_steps:
                break
            # The Bayes filter: predict through T(· | s, a), weigh by O(o' | a, s'), normalise.
            n_candidates = 0
            for i in range(n_support):
                x = support[i]
                b = belief[x]
                row = x * n_actions + a
                for k in range(t_ptr[row], t_ptr[row + 1]):
                    y = t_col[k]
                    if not marked[y]:
                        marked[y] = True
                        nb[y] = 0.0
                        candidates[n_candidates] = y
                        n_candidates += 1
                    nb[y] += b * t_val[k]
            ordered = candidates[:n_candidates]
            # Insertion sort: few candidates, nearly sorted (successors of sorted states).
            for i in range(1, n_candidates):
                y = ordered[i]
                j = i - 1
                while j >= 0 and ordered[j] > y:
                    ordered[j + 1] = ordered[j]
                    j -= 1
                ordered[j + 1] = y
            total = 0.0
            for i in range(n_candidates):
                y = ordered[i]
                marked[y] = False
                if nb[y] > 0.0:
                    nb[y] = nb[y] * observation_probability(
                        o_ptr, o_col, o_val, y * n_actions + a, o2
                    )
                    total += nb[y]
            if not total > 0.0:
                return steps, returns, success, 1
            for i in range(n_support):
                belief[support[i]] = 0.0
            n_support = 0
            for i in range(n_candidates):
                y = ordered[i]
                value = nb[y] / total
                if value > 0.0:
                    belief[y] = value
                    support[n_support] = y
                    n_support += 1
            s = s2
        steps[episode] = t
        returns[episode] = ret
    return steps, returns, success, 0


def _first_observation_states(model: FinitePOMDP) -> tuple[np.ndarray, np.ndarray]:
    """CSR by observation o: the start states that can emit o as the first observation
    (O(o | a = 0, s) > 0, the kernels' first draw), ascending."""
    A, n_obs = model.n_actions, model.n_observations
    starts = np.flatnonzero(np.asarray(model.start) > 0)
    obs = model.sparse_observations[starts * A]  # rows s·A + 0 of the start states
    rows = np.repeat(starts, np.diff(obs.indptr))
    cols = obs.indices[obs.data > 0] if obs.data.size else obs.indices
    rows = rows[obs.data > 0] if obs.data.size else rows
    order = np.lexsort((rows, cols))
    ptr = np.zeros(n_obs + 1, dtype=np.int64)
    np.add.at(ptr, cols.astype(np.int64) + 1, 1)
    return np.cumsum(ptr), rows[order].astype(np.int64)


def run_qmdp_episodes(
    rng: np.random.Generator,
    model: FinitePOMDP,
    q_star: np.ndarray,
    epsilons: np.ndarray,
    max_steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run QMDP episodes on ``model`` with ``q_star`` (S, A); returns (steps, returns, success).

    Raises:
        LandmarkRLError: the model emitted an observation its own filter rules out.
    """
    trans, obs = model.sparse_transitions, model.sparse_observations
    q_flat = np.ascontiguousarray(q_star, dtype=np.float64).reshape(-1)
    if q_flat.shape[0] != model.n_states * model.n_actions:
        raise LandmarkRLError(f"q_star must have shape {(model.n_states, model.n_actions)}")
    epsilons = np.ascontiguousarray(epsilons, dtype=np.float64).reshape(-1)
    first_ptr, first_state = _first_observation_states(model)
    steps, returns, success, status = qmdp_kernel(
        rng, model.kernel_arrays, q_flat,
        trans.indptr.astype(np.int64), trans.indices.astype(np.int64), trans.data,
        obs.indptr.astype(np.int64), obs.indices.astype(np.int64), obs.data,
        np.ascontiguousarray(model.start, dtype=np.float64), first_ptr, first_state, epsilons,
        int(max_steps),
    )  # fmt: skip
    if status:
        raise LandmarkRLError(
            f"{model.name}: qmdp: an observation had probability 0 under the model's own filter"
        )
    return steps, returns, success
