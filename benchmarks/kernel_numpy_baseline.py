"""Sarsa(λ) / SarsaLandmark as a researcher would write it with plain Python and numpy.

Dense Q and trace tables, whole-table numpy updates per step (``E *= γλ; Q += αδE``), sampling
with ``searchsorted`` on precomputed cumulative rows. This is the "plain Python + numpy" row of
the benchmark; it is written to be reasonable, not slow on purpose (no ``rng.choice(p=...)``
per draw, no Python loops over the table).
"""

from __future__ import annotations

import time

import numpy as np

from landmark_rl.agents import LearningParams
from landmark_rl.model import FinitePOMDP


def numpy_sarsa(
    model: FinitePOMDP,
    algorithm: str,
    params: LearningParams,
    n_steps: int,
    planned_episodes: int,
    seed: int = 0,
) -> tuple[int, float]:
    """Learn for about ``n_steps`` steps; return (steps taken, CPU seconds)."""
    rng = np.random.default_rng(seed)
    n_obs, n_actions = model.n_observations, model.n_actions
    t_cum = np.cumsum(model.transitions, axis=2)
    o_cum = np.cumsum(model.observations, axis=2)
    start_cum = np.cumsum(model.start)
    rewards = model.rewards
    by_obs = model.reward_depends_on_observation
    terminal = model.terminal
    landmark = model.designer_landmark_mask if algorithm == "sarsa_landmark" else None
    q = np.zeros((n_obs, n_actions))
    e = np.zeros_like(q)
    alpha, gamma, lam = params.alpha, params.gamma, params.lam
    eps_of = params.epsilons(planned_episodes)

    def draw(cum: np.ndarray) -> int:
        return min(int(np.searchsorted(cum, rng.random(), side="right")), len(cum) - 1)

    def choose(o: int, epsilon: float) -> int:
        if rng.random() < epsilon:
            return int(rng.integers(n_actions))
        row = q[o]
        return int(rng.choice(np.flatnonzero(row == row.max())))

    steps = 0
    episode = 0
    start = time.process_time()
    while steps < n_steps:
        epsilon = eps_of[min(episode, planned_episodes - 1)]
        e[:] = 0.0
        s = draw(start_cum)
        o = draw(o_cum[0, s])
        a = choose(o, epsilon)
        for _ in range(params.max_steps):
            s2 = draw(t_cum[a, s])
            o2 = draw(o_cum[a, s2])
            r = rewards[a, s, s2, o2] if by_obs else rewards[a, s, s2]
            steps += 1
            if terminal[s2]:
                delta = r - q[o, a]
            else:
                a2 = choose(o2, epsilon)
                delta = r + gamma * q[o2, a2] - q[o, a]
            if landmark is None:
                e *= gamma * lam
            elif landmark[o]:
                e[:] = 0.0
            else:
                e *= gamma
            e[o, a] = 1.0
            q += alpha * delta * e
            if terminal[s2] or steps >= n_steps:
                break
            s, o, a = s2, o2, a2
        episode += 1
    return steps, time.process_time() - start
