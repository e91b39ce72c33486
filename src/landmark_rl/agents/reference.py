"""Plain-Python reference of the learning rules, written line by line from the paper's equations.

It keeps a dense trace table over every (observation, action) pair and loops over all of them at
every step, which makes it slow and obviously correct. The compiled kernels
(:mod:`landmark_rl.agents.kernels`) must give identical results for the same seed: the tests
check step counts and Q tables. :class:`TabularSarsa` is also the learner of the Gymnasium path
of :func:`landmark_rl.agents.learn`.
"""

from __future__ import annotations

import numpy as np

from landmark_rl.agents.params import RULE_SARSA_LANDMARK, LearningParams
from landmark_rl.model import FinitePOMDP, sample_row


class TabularSarsa:
    """Sarsa(λ) (eq. (1)–(3)) or SarsaLandmark (eq. (4)–(6)) on a tabular Q over (observation,
    action).

    Args:
        n_observations, n_actions: table size.
        rule: ``RULE_SARSA_LAMBDA`` or ``RULE_SARSA_LANDMARK``.
        params: α, γ, λ and the trace cutoff.
        landmark: (O,) bool, the landmark observations (used by SarsaLandmark only).
        q: optional initial (O, A) table; zeros otherwise.
    """

    def __init__(
        self,
        n_observations: int,
        n_actions: int,
        rule: int,
        params: LearningParams,
        landmark: np.ndarray,
        q: np.ndarray | None = None,
    ) -> None:
        self.n_observations = n_observations
        self.n_actions = n_actions
        self.rule = rule
        self.alpha = params.alpha
        self.gamma = params.gamma
        self.lam = params.lam
        self.trace_cutoff = params.trace_cutoff
        self.landmark = [bool(x) for x in landmark]
        n_pairs = n_observations * n_actions
        # Python lists of floats: IEEE doubles like numpy's, and much faster to index one by one.
        self.q = [0.0] * n_pairs if q is None else [float(x) for x in np.ravel(q)]
        self.trace = [0.0] * n_pairs

    def q_table(self) -> np.ndarray:
        """The Q table as an (O, A) float64 array."""
        return np.array(self.q, dtype=np.float64).reshape(self.n_observations, self.n_actions)

    def start_episode(self) -> None:
        """Traces are cleared at the start of every episode."""
        self.trace = [0.0] * len(self.trace)

    def select_action(self, rng: np.random.Generator, o: int, epsilon: float) -> int:
        """ε-greedy with uniform tie-breaking, drawing exactly as the kernels do."""
        u = rng.random()
        if u < epsilon:
            return min(int(rng.random() * self.n_actions), self.n_actions - 1)
        values = self.q[o * self.n_actions : (o + 1) * self.n_actions]
        best = max(values)
        ties = [a for a, v in enumerate(values) if v == best]
        if len(ties) == 1:
            return ties[0]
        return ties[min(int(rng.random() * len(ties)), len(ties) - 1)]

    def update(self, o: int, a: int, r: float, o2: int, a2: int, terminal: bool) -> None:
        """One transition <o, a, r, o2> followed by a2 (ignored when o2 is terminal)."""
        n_actions = self.n_actions
        current = o * n_actions + a
        if terminal:
            delta = r - self.q[current]  # Q of a terminal observation is 0
        else:
            delta = r + self.gamma * self.q[o2 * n_actions + a2] - self.q[current]
        trace = self.trace
        landmark_rule = self.rule == RULE_SARSA_LANDMARK
        at_landmark = landmark_rule and self.landmark[o]
        decay = self.gamma if landmark_rule else self.gamma * self.lam
        for p in range(len(trace)):
            if p == current:
                trace[p] = 1.0  # eq. (1) / (4)
            elif at_landmark:
                trace[p] = 0.0  # eq. (5), landmark case
            else:
                e = trace[p] * decay  # eq. (2) / (5), otherwise
                trace[p] = 0.0 if (e < self.trace_cutoff or e == 0.0) else e
        step = self.alpha * delta
        q = self.q
        for p in range(len(q)):
            if trace[p] != 0.0:  # adding step * 0 would change nothing
                q[p] += step * trace[p]  # eq. (3) / (6)


def reference_run(
    model: FinitePOMDP,
    rule: int,
    params: LearningParams,
    landmark: np.ndarray,
    epsilons: np.ndarray,
    rng: np.random.Generator,
    q: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run ``len(epsilons)`` episodes on ``model`` in plain Python.

    Returns (steps, returns, success, q) with q the final (O, A) table.
    """
    ka = model.kernel_arrays
    n_actions = model.n_actions
    goal = model.goal
    learner = TabularSarsa(model.n_observations, n_actions, rule, params, landmark, q)
    start_ptr = np.array([0, len(ka.start_states)], dtype=np.int64)
    n = len(epsilons)
    steps = np.zeros(n, dtype=np.int64)
    returns = np.zeros(n, dtype=np.float64)
    success = np.zeros(n, dtype=bool)
    for episode in range(n):
        epsilon = float(epsilons[episode])
        learner.start_episode()
        s = int(ka.start_states[sample_row(rng, start_ptr, ka.start_cum, 0)])
        o = int(ka.init_obs_id[sample_row(rng, ka.init_obs_ptr, ka.init_obs_cum, s)])
        a = learner.select_action(rng, o, epsilon)
        t, total = 0, 0.0
        while True:
            k = sample_row(rng, ka.trans_ptr, ka.trans_cum, s * n_actions + a)
            s2 = int(ka.trans_next[k])
            o2 = int(ka.obs_id[sample_row(rng, ka.obs_ptr, ka.obs_cum, s2 * n_actions + a)])
            if ka.reward_sao.size:
                r = float(ka.reward_sao[a, s, s2, o2])
            else:
                r = float(ka.trans_reward[k])
            total += r
            t += 1
            done = bool(model.terminal[s2])
            a2 = 0 if done else learner.select_action(rng, o2, epsilon)
            learner.update(o, a, r, o2, a2, done)
            if done:
                success[episode] = bool(goal[s2])
                break
            if t >= params.max_steps:
                break  # truncated: the update bootstrapped from Q(o2, a2)
            s, o, a = s2, o2, a2
        steps[episode] = t
        returns[episode] = total
    return steps, returns, success, learner.q_table()
