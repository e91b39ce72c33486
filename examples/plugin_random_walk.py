"""An example plug-in algorithm: the uniform random walk, in plain Python.

Put it beside the paper's algorithms in a spec (docs/experiments.md#plug-in-algorithms)::

    algorithms = ["sarsa_lambda", "sarsa_landmark_ddcf", "plugin_random_walk:random_walk"]

with this folder on ``PYTHONPATH`` (``PYTHONPATH=examples landmark-rl reproduce --spec my.toml``).
Its table entry is ``random_walk``. It learns nothing: every action is drawn uniformly, so its
steps per episode are the baseline any learner should beat. It also "identifies" landmarks by a
naive rule — the observations seen in every successful episode — which the report scores
against the ground truth beside MDD and DDCF.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def random_walk(
    model: Any,
    *,
    params: Any,
    episodes: int,
    rng: np.random.Generator,
    seed: np.random.SeedSequence,
) -> dict[str, np.ndarray]:
    """Run ``episodes`` episodes of the uniform random policy on ``model`` (a FinitePOMDP).

    Every random number comes from ``rng`` (the run's seed sequence), so the run is reproducible
    from its address like every built-in run.

    Returns:
        ``steps`` and ``returns`` per episode, ``success`` (ended in a goal state), and
        ``landmarks``: the observations seen in every successful episode (none without one).
    """
    transitions = model.sparse_transitions  # CSR rows s * A + a, columns s2
    emissions = model.sparse_observations  # CSR rows s2 * A + a, columns o
    n_actions = model.n_actions
    in_every_success: set[int] | None = None
    steps = np.zeros(episodes, dtype=np.int64)
    returns = np.zeros(episodes, dtype=np.float64)
    success = np.zeros(episodes, dtype=bool)
    for episode in range(episodes):
        state = int(rng.choice(model.n_states, p=model.start))
        total, taken, seen = 0.0, 0, set()
        while not model.terminal[state] and taken < params.max_steps:
            action = int(rng.integers(n_actions))
            row = state * n_actions + action
            lo, hi = transitions.indptr[row], transitions.indptr[row + 1]
            probabilities = transitions.data[lo:hi]
            following = int(transitions.indices[lo + rng.choice(hi - lo, p=probabilities)])
            total += float(model.reward(action, state, following))
            row = following * n_actions + action
            lo, hi = emissions.indptr[row], emissions.indptr[row + 1]
            seen.add(int(emissions.indices[lo + rng.choice(hi - lo, p=emissions.data[lo:hi])]))
            state, taken = following, taken + 1
        steps[episode], returns[episode] = taken, total
        success[episode] = bool(model.goal[state])
        if success[episode]:
            in_every_success = seen if in_every_success is None else in_every_success & seen
    landmarks = sorted(in_every_success or ())
    return {"steps": steps, "returns": returns, "success": success, "landmarks": landmarks}
