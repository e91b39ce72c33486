"""Plain-Python reference of the learners beyond trace cutting.

Written from the rules of docs/semantics.md#beyond-trace-cutting, step by step, with the traces
in a dict from pair to value; :mod:`landmark_rl.agents.beyond_kernel` must give identical
episodes, returns and Q bits for the same seed (tests/test_agents_qlambda.py,
tests/test_agents_landmark_memory.py).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from landmark_rl.agents.reference import episode_outputs
from landmark_rl.model import FinitePOMDP, sample_start, sample_step

if TYPE_CHECKING:
    from landmark_rl.agents.beyond import BeyondConfig
    from landmark_rl.agents.params import LearningParams


def _select(rng: np.random.Generator, row: list[float], epsilon: float) -> int:
    """ε-greedy with uniform tie-breaking, drawing as the kernels do."""
    n_actions = len(row)
    if rng.random() < epsilon:
        return min(int(rng.random() * n_actions), n_actions - 1)
    best = max(row)
    ties = [a for a, v in enumerate(row) if v == best]
    if len(ties) == 1:
        return ties[0]
    return ties[min(int(rng.random() * len(ties)), len(ties) - 1)]


def reference_beyond_run(
    model: FinitePOMDP,
    landmark: np.ndarray,
    slot_of: np.ndarray,
    phi: np.ndarray,
    q: np.ndarray,
    epsilons: np.ndarray,
    rng: np.random.Generator,
    *,
    config: BeyondConfig,
    params: LearningParams,
    used: set[int] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[int]]:
    """Episodes of the kernel's contract in plain Python.

    ``q`` is the (keys, A) table to start from (not changed). ``config`` says which learner
    (Q(λ) or Sarsa, traces cut at landmarks, the landmark memory); ``params`` gives α, γ, λ,
    ``max_steps``, ``trace_cutoff`` and ``memory_start``. With ``memory_start = "unsplit"``, a
    memory key (landmark slot ≥ 1) the learner enters for the first time (not in ``used``,
    which is updated) first takes the current values of the observation's slot-0 key. Returns
    (steps, returns, success, q, observations of the last episode).
    """
    q_learning, landmark_cut, memory = config.q_learning, config.landmark_cut, config.memory
    alpha, gamma, max_steps = params.alpha, params.gamma, params.max_steps
    trace_cutoff = params.trace_cutoff
    # Off landmarks a trace decays by γλ; with traces cut at landmarks λ = 1 (eq. (5)).
    decay = gamma if landmark_cut else gamma * params.lam
    unsplit_start = params.memory_start == "unsplit"
    used = set() if used is None else used
    ka = model.kernel_arrays
    n_o = model.n_observations
    is_landmark = [bool(x) for x in landmark]
    slots = [int(x) for x in slot_of]
    potential = [float(x) for x in phi]
    table = [[float(x) for x in row] for row in np.asarray(q)]
    n = len(epsilons)
    steps, returns, success = episode_outputs(n)
    seen: list[int] = []

    def key_of(o: int, m: int) -> int:
        key = m * n_o + o if memory else o
        if unsplit_start and m >= 1 and memory and key not in used:
            used.add(key)
            table[key] = list(table[o])
        return key

    for episode in range(n):
        epsilon = float(epsilons[episode])
        trace: dict[tuple[int, int], float] = {}
        s, o = sample_start(rng, ka)
        m = slots[o] if is_landmark[o] else 0  # slot of the last landmark seen (0: none)
        key = key_of(o, m)
        a = _select(rng, table[key], epsilon)
        a_was_greedy = table[key][a] == max(table[key])
        seen = [o]
        t, total = 0, 0.0
        while True:
            s2, o2, r, done = sample_step(rng, ka, s, a)
            total += r
            t += 1
            seen.append(o2)
            if done:
                # The terminal's value and potential are 0: F = 0 - Φ(current).
                delta = r - potential[m] - table[key][a]
                a2, m2, key2, a2_greedy = 0, m, 0, True
            else:
                m2 = slots[o2] if is_landmark[o2] else m
                key2 = key_of(o2, m2)
                a2 = _select(rng, table[key2], epsilon)
                best = max(table[key2])
                a2_greedy = table[key2][a2] == best
                shaped = r + (gamma * potential[m2] - potential[m])
                target = best if q_learning else table[key2][a2]
                delta = shaped + gamma * target - table[key][a]
            step = alpha * delta
            cut = (landmark_cut and is_landmark[o]) or (q_learning and not a_was_greedy)
            if cut:
                trace = {}
            else:
                for p in list(trace):
                    if p == (key, a):
                        continue
                    e = trace[p] * decay
                    if e < trace_cutoff or e == 0.0:
                        del trace[p]
                    else:
                        trace[p] = e
            trace[(key, a)] = 1.0  # replacing trace
            for (kk, aa), e in trace.items():
                table[kk][aa] += step * e
            if done:
                success[episode] = bool(model.goal[s2])
                break
            if t >= max_steps:
                break
            s, o, a, m, key, a_was_greedy = s2, o2, a2, m2, key2, a2_greedy
        steps[episode] = t
        returns[episode] = total
    q_out = np.array(table, dtype=np.float64).reshape(np.asarray(q).shape)
    return steps, returns, success, q_out, seen
