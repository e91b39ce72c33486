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

from landmark_rl.agents.kernels import (
    batch_outputs,
    env_step,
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
def qmdp_values(belief, q_star, n_states, n_actions, vals):  # pragma: no cover - compiled
    """vals[a] = Σ_s b(s) Q*(s, a), s ascending."""
    for a in range(n_actions):
        vals[a] = 0.0
    for s in range(n_states):
        b = belief[s]
        if b > 0.0:
            for a in range(n_actions):
                vals[a] += b * q_star[s * n_actions + a]


@njit(cache=True)
def qmdp_kernel(  # pragma: no cover - compiled
    rng, env, q_star, t_ptr, t_col, t_val, o_ptr, o_col, o_val, start, epsilons, max_steps
):
    """Run ``len(epsilons)`` QMDP episodes; returns (steps, returns, success, status).

    ``q_star`` is the flat (S·A,) Q*; ``t_*`` and ``o_*`` the model's CSR rows ``s·A + a`` of
    T and O (the probabilities themselves, not cumulative). ``status`` 1: an observation the
    belief gave probability 0 (an inconsistent model).
    """
    steps, returns, success, start_ptr = batch_outputs(env, epsilons.shape[0])
    n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id, obs_cum, terminal, \
        reward, n_obs = sim_arrays(env)  # fmt: skip
    belief = np.zeros(n_states, dtype=np.float64)
    nb = np.zeros(n_states, dtype=np.float64)
    vals = np.empty(n_actions, dtype=np.float64)
    for episode in range(epsilons.shape[0]):
        epsilon = epsilons[episode]
        s, o = start_episode(rng, env, start_ptr)
        total = 0.0
        for x in range(n_states):
            belief[x] = start[x] * observation_probability(o_ptr, o_col, o_val, x * n_actions, o)
            total += belief[x]
        if not total > 0.0:
            return steps, returns, success, 1
        for x in range(n_states):
            belief[x] = belief[x] / total
        t = 0
        ret = 0.0
        while True:
            if explores(rng, epsilon):
                a = explore_action(rng, n_actions)
            else:
                qmdp_values(belief, q_star, n_states, n_actions, vals)
                a = greedy_action(rng, vals, 0, n_actions)
            s2, o2, r, is_done = env_step(
                rng, s, a, n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id,
                obs_cum, terminal, reward, n_obs,
            )  # fmt: skip
            ret += r
            t += 1
            if is_done:
                success[episode] = env.goal[s2]
                break
            if t >= max_steps:
                break
            # The Bayes filter: predict through T(· | s, a), weigh by O(o' | a, s'), normalise.
            for x in range(n_states):
                nb[x] = 0.0
            for x in range(n_states):
                b = belief[x]
                if b > 0.0:
                    row = x * n_actions + a
                    for k in range(t_ptr[row], t_ptr[row + 1]):
                        nb[t_col[k]] += b * t_val[k]
            total = 0.0
            for x in range(n_states):
                if nb[x] > 0.0:
                    nb[x] = nb[x] * observation_probability(
                        o_ptr, o_col, o_val, x * n_actions + a, o2
                    )
                    total += nb[x]
            if not total > 0.0:
                return steps, returns, success, 1
            for x in range(n_states):
                belief[x] = nb[x] / total
            s = s2
        steps[episode] = t
        returns[episode] = ret
    return steps, returns, success, 0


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
    steps, returns, success, status = qmdp_kernel(
        rng, model.kernel_arrays, q_flat,
        trans.indptr.astype(np.int64), trans.indices.astype(np.int64), trans.data,
        obs.indptr.astype(np.int64), obs.indices.astype(np.int64), obs.data,
        np.ascontiguousarray(model.start, dtype=np.float64), epsilons, int(max_steps),
    )  # fmt: skip
    if status:
        raise LandmarkRLError(
            f"{model.name}: qmdp: an observation had probability 0 under the model's own filter"
        )
    return steps, returns, success
