"""Plain-Python reference of the learning rules, written line by line from the paper's equations.

It keeps a dense trace table over every (observation, action) pair and loops over all of them at
every step, which makes it slow and obviously correct. The compiled kernels
(:mod:`landmark_rl.agents.kernels`) must give identical results for the same seed: the tests
check step counts and Q tables. :class:`TabularSarsa` is also the learner of the Gymnasium path
of :func:`landmark_rl.agents.learn`.
"""

from __future__ import annotations

import numpy as np

from landmark_rl.agents.params import RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK, LearningParams
from landmark_rl.model import FinitePOMDP, sample_start, sample_step


def episode_outputs(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zeroed per-episode outputs of ``n`` episodes: (steps int64, returns float64, success bool).

    The outputs of the compiled kernels' ``batch_outputs``, for the loops in plain Python.
    """
    return np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.float64), np.zeros(n, dtype=bool)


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
        # Counted for the benchmarks' exact-update roofline; they change nothing.
        self.additions = 0  # additions of eq. (3)/(6) performed (non-zero trace)
        self.changed_additions = 0  # of those, the ones that changed the Q value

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
                new = q[p] + step * trace[p]  # eq. (3) / (6)
                self.additions += 1
                if new != q[p]:
                    self.changed_additions += 1
                q[p] = new


def reference_run(
    model: FinitePOMDP,
    rule: int,
    params: LearningParams,
    landmark: np.ndarray,
    epsilons: np.ndarray,
    rng: np.random.Generator,
    q: np.ndarray | None = None,
    counts: dict[str, int] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run ``len(epsilons)`` episodes on ``model`` in plain Python.

    Returns (steps, returns, success, q) with q the final (O, A) table. When ``counts`` is
    given, its ``"additions"`` and ``"changed_additions"`` are set to the number of Q additions
    performed and of those that changed a value (the benchmarks' exact-update roofline).
    """
    ka = model.kernel_arrays
    n_actions = model.n_actions
    goal = model.goal
    learner = TabularSarsa(model.n_observations, n_actions, rule, params, landmark, q)
    n = len(epsilons)
    steps, returns, success = episode_outputs(n)
    for episode in range(n):
        epsilon = float(epsilons[episode])
        learner.start_episode()
        s, o = sample_start(rng, ka)
        a = learner.select_action(rng, o, epsilon)
        t, total = 0, 0.0
        while True:
            s2, o2, r, done = sample_step(rng, ka, s, a)
            total += r
            t += 1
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
    if counts is not None:
        counts["additions"] = learner.additions
        counts["changed_additions"] = learner.changed_additions
    return steps, returns, success, learner.q_table()


class WindowSarsa(TabularSarsa):
    """Sarsa(λ) keyed by the window of the last k observations (and the actions between them).

    The rows are the windows in the order first seen (a dict from the window's tuple to its
    row); a new row starts at Q = 0 with no trace. ``update``/``select_action`` take row indices.
    """

    def __init__(self, n_actions: int, params: LearningParams) -> None:
        super().__init__(0, n_actions, RULE_SARSA_LAMBDA, params, np.zeros(0, dtype=bool))
        self.window = params.window
        self.with_actions = params.window_actions
        self.rows: dict[tuple[int, ...], int] = {}

    def row(self, observations: list[int], actions: list[int]) -> int:
        """The row of the window ending with the last observation (added when new); the history
        before the episode's start is padded with -1."""
        k = self.window
        obs = ([-1] * k + observations)[-k:]
        key: tuple[int, ...] = tuple(obs)
        if self.with_actions and k > 1:
            key += tuple(([-1] * k + actions)[-(k - 1) :])
        if key not in self.rows:
            self.rows[key] = len(self.rows)
            self.n_observations += 1
            self.q += [0.0] * self.n_actions
            self.trace += [0.0] * self.n_actions
        return self.rows[key]


def reference_window_run(
    model: FinitePOMDP,
    params: LearningParams,
    epsilons: np.ndarray,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[tuple[int, ...]]]:
    """``sarsa_window`` in plain Python: :func:`reference_run` with the window's row as the key.

    Returns (steps, returns, success, q, windows): q is (rows, A) with rows in first-seen order,
    ``windows[row]`` the window's observations (then actions), -1 for the padding.
    """
    ka = model.kernel_arrays
    n_actions = model.n_actions
    learner = WindowSarsa(n_actions, params)
    n = len(epsilons)
    steps, returns, success = episode_outputs(n)
    for episode in range(n):
        epsilon = float(epsilons[episode])
        learner.start_episode()
        s, o = sample_start(rng, ka)
        seen_o: list[int] = [o]
        seen_a: list[int] = []
        h = learner.row(seen_o, seen_a)
        a = learner.select_action(rng, h, epsilon)
        t, total = 0, 0.0
        while True:
            s2, o2, r, done = sample_step(rng, ka, s, a)
            total += r
            t += 1
            h2 = 0
            if not done:
                seen_o.append(o2)
                seen_a.append(a)
                h2 = learner.row(seen_o, seen_a)
            a2 = 0 if done else learner.select_action(rng, h2, epsilon)
            learner.update(h, a, r, h2, a2, done)
            if done:
                success[episode] = bool(model.goal[s2])
                break
            if t >= params.max_steps:
                break
            s, h, a = s2, h2, a2
        steps[episode] = t
        returns[episode] = total
    windows = sorted(learner.rows, key=learner.rows.__getitem__)
    return steps, returns, success, learner.q_table(), windows


def reference_qmdp_run(
    model: FinitePOMDP,
    q_star: np.ndarray,
    epsilons: np.ndarray,
    max_steps: int,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """QMDP episodes in plain Python (:mod:`landmark_rl.agents.qmdp`): the Bayes filter over
    dicts of the model's transition and observation triples. Returns (steps, returns, success).
    """
    ka = model.kernel_arrays
    S, A = model.n_states, model.n_actions
    succ: dict[int, list[tuple[int, float]]] = {}
    for a, s, s2, p in zip(*model.transition_triples(), strict=True):
        succ.setdefault(int(s) * A + int(a), []).append((int(s2), float(p)))
    emit: dict[tuple[int, int], float] = {}
    for a, s2, o, p in zip(*model.observation_triples(), strict=True):
        emit[(int(s2) * A + int(a), int(o))] = float(p)
    q = [[float(x) for x in row] for row in np.asarray(q_star)]
    start = [float(x) for x in model.start]
    n = len(epsilons)
    steps, returns, success = episode_outputs(n)
    chooser = TabularSarsa(1, A, RULE_SARSA_LAMBDA, LearningParams(), np.zeros(1, dtype=bool))
    for episode in range(n):
        epsilon = float(epsilons[episode])
        s, o = sample_start(rng, ka)
        belief = [start[x] * emit.get((x * A, o), 0.0) for x in range(S)]
        total = sum(belief)
        belief = [b / total for b in belief]
        t, ret = 0, 0.0
        while True:
            values = [0.0] * A
            for x in range(S):
                if belief[x] > 0.0:
                    for a in range(A):
                        values[a] += belief[x] * q[x][a]
            chooser.q = values  # ε-greedy with the kernels' draws, on the QMDP values
            a = chooser.select_action(rng, 0, epsilon)
            s2, o2, r, done = sample_step(rng, ka, s, a)
            ret += r
            t += 1
            if done:
                success[episode] = bool(model.goal[s2])
                break
            if t >= max_steps:
                break
            predicted = [0.0] * S
            for x in range(S):
                if belief[x] > 0.0:
                    for x2, p in succ[x * A + a]:
                        predicted[x2] += belief[x] * p
            for x2 in range(S):
                if predicted[x2] > 0.0:
                    predicted[x2] = predicted[x2] * emit.get((x2 * A + a, o2), 0.0)
            total = sum(predicted)
            belief = [b / total for b in predicted]
            s = s2
        steps[episode] = t
        returns[episode] = ret
    return steps, returns, success
