"""The one tabular model every part of landmark-rl runs on: a finite POMDP.

Axis conventions follow Cassandra's ``.POMDP`` format, so a file maps onto the arrays directly:

* ``transitions[a, s, s2]`` = T(s2 | s, a)
* ``observations[a, s2, o]`` = O(o | a, s2) — the observation depends on the action taken and the
  state it led to.
* ``rewards[a, s, s2]`` = R(s, a, s2), or ``rewards[a, s, s2, o]`` when the reward also depends on
  the observation received (``R: a : s : s' : o`` lines of a ``.POMDP`` file).

Episodes start in a state drawn from ``start``; the first observation is drawn from
``observations[0, s0]`` (the file format has no initial observation; every domain shipped here
observes independently of the action, so the choice matters only for imported files). An episode
ends when it enters a ``terminal`` state; it counts as a success (a positive bag for landmark
discovery) when that state is also a ``goal``.

Sampling protocol (shared by the compiled kernels, the reference implementations and the
Gymnasium wrapper, so that all of them consume a ``np.random.Generator`` identically): a
categorical row with a single entry is taken without drawing; otherwise one ``rng.random()``
``u`` is drawn and the first entry whose cumulative probability exceeds ``u`` is taken. See
:func:`sample_row`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np

from landmark_rl.errors import LandmarkRLError

#: Rows of T and O (and the start distribution) must sum to 1 within this tolerance.
PROBABILITY_TOLERANCE = 1e-6


class ModelError(LandmarkRLError):
    """A FinitePOMDP (or a file describing one) is malformed; the message says what and where."""


class KernelArrays(NamedTuple):
    """A FinitePOMDP laid out for compiled code: CSR rows of cumulative probabilities.

    Row ``s * A + a`` of the transition CSR lists the successors of (s, a); row ``s2 * A + a`` of
    the observation CSR lists the observations possible after action a lands in s2. Cumulative
    probabilities end at exactly 1.0 in every row.
    """

    n_states: int
    n_actions: int
    n_observations: int
    trans_ptr: np.ndarray  # int64 (S*A + 1,)
    trans_next: np.ndarray  # int64 (nnz,)
    trans_cum: np.ndarray  # float64 (nnz,)
    trans_reward: np.ndarray  # float64 (nnz,): R(s, a, s2), used when reward_sao is empty
    obs_ptr: np.ndarray  # int64 (S*A + 1,)
    obs_id: np.ndarray  # int64 (nnz,)
    obs_cum: np.ndarray  # float64 (nnz,)
    reward_sao: np.ndarray  # float64 (A, S, S, O) when rewards depend on o, else shape (0, 0, 0, 0)
    start_states: np.ndarray  # int64
    start_cum: np.ndarray  # float64
    init_obs_ptr: np.ndarray  # int64 (S + 1,): first observation, drawn from observations[0, s0]
    init_obs_id: np.ndarray
    init_obs_cum: np.ndarray
    terminal: np.ndarray  # bool (S,)
    goal: np.ndarray  # bool (S,)


@dataclass(frozen=True)
class GridLayout:
    """Where the states of a grid world are, for drawing it and for naming positions.

    Attributes:
        cells: the map, one string per row, with the characters of the map format
            (``#`` wall, ``.`` free, ``D`` doorway, ``G`` goal, ``L`` designer landmark, ...).
        positions: int array (S, 2) with the (row, column) of every state.
        phase: optional int array (S,) for domains with several layers over one grid
            (elevator_escape: 0 dark, 1 lit, 2 button pressed); zeros otherwise.
    """

    cells: tuple[str, ...]
    positions: np.ndarray
    phase: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.cells), max((len(row) for row in self.cells), default=0)


def _as_names(names: Any, count: int, prefix: str, what: str) -> tuple[str, ...]:
    if names is None:
        return tuple(f"{prefix}{i}" for i in range(count))
    names = tuple(str(n) for n in names)
    if len(names) != count:
        raise ModelError(f"{what}: {len(names)} names given for {count} entries")
    if len(set(names)) != len(names):
        seen: set[str] = set()
        dup = next(n for n in names if n in seen or seen.add(n))
        raise ModelError(f"{what}: name {dup!r} is used twice")
    return names


@dataclass(frozen=True, eq=False)
class FinitePOMDP:
    """A finite POMDP with episode ends, goals and, optionally, places and a grid layout.

    Construct it with arrays (they are copied, validated and frozen). Everything else — landmark
    observations, landmark states, the observation transition graph, kernel arrays — is derived.

    Args:
        transitions: (A, S, S) array, ``transitions[a, s, s2]`` = T(s2 | s, a).
        observations: (A, S, O) array, ``observations[a, s2, o]`` = O(o | a, s2).
        rewards: (A, S, S) or (A, S, S, O) array of rewards.
        start: (S,) start distribution.
        terminal: (S,) bool, states that end an episode (absorbing).
        goal: (S,) bool, terminal states that count as success; defaults to ``terminal``.
        discount: the model's discount factor in [0, 1].
        state_names, action_names, observation_names: names (defaults ``s0``, ``a0``, ``o0``...).
        places: (S,) int, the place of each state; states that differ only in a variable the agent
            never senses share a place (docs/semantics.md#landmarks). Defaults to one place per
            state.
        name: a short name for listings.
        layout: a :class:`GridLayout` for grid worlds, used by figures and renderers.
        designer_landmarks: observation indices SarsaLandmark is given by the domain's designer;
            ``None`` means "the ground-truth landmark observations".
        card: the domain's model card (markdown), if any.
    """

    transitions: np.ndarray
    observations: np.ndarray
    rewards: np.ndarray
    start: np.ndarray
    terminal: np.ndarray
    goal: np.ndarray | None = None
    discount: float = 1.0
    state_names: tuple[str, ...] | None = None
    action_names: tuple[str, ...] | None = None
    observation_names: tuple[str, ...] | None = None
    places: np.ndarray | None = None
    name: str = "pomdp"
    layout: GridLayout | None = field(default=None, repr=False)
    designer_landmarks: tuple[int, ...] | None = None
    card: str = field(default="", repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        T = np.array(self.transitions, dtype=np.float64)
        O_ = np.array(self.observations, dtype=np.float64)
        R = np.array(self.rewards, dtype=np.float64)
        if T.ndim != 3 or T.shape[1] != T.shape[2]:
            raise ModelError(f"transitions must have shape (A, S, S), got {T.shape}")
        A, S, _ = T.shape
        if A == 0 or S == 0:
            raise ModelError("a POMDP needs at least one state and one action")
        if O_.ndim != 3 or O_.shape[:2] != (A, S) or O_.shape[2] == 0:
            raise ModelError(f"observations must have shape (A={A}, S={S}, O>0), got {O_.shape}")
        n_obs = O_.shape[2]
        if R.shape not in ((A, S, S), (A, S, S, n_obs)):
            raise ModelError(
                f"rewards must have shape {(A, S, S)} or {(A, S, S, n_obs)}, got {R.shape}"
            )
        for label, arr in (("transitions", T), ("observations", O_), ("rewards", R)):
            if not np.all(np.isfinite(arr)):
                raise ModelError(f"{label} contains a non-finite value")
        if (T < 0).any():
            a, s, s2 = np.argwhere(T < 0)[0]
            raise ModelError(f"transitions[{a}, {s}, {s2}] = {T[a, s, s2]} is negative")
        if (O_ < 0).any():
            a, s2, o = np.argwhere(O_ < 0)[0]
            raise ModelError(f"observations[{a}, {s2}, {o}] = {O_[a, s2, o]} is negative")
        t_sums = T.sum(axis=2)
        bad = np.argwhere(np.abs(t_sums - 1.0) > PROBABILITY_TOLERANCE)
        if len(bad):
            a, s = bad[0]
            raise ModelError(
                f"transition row (action {a}, state {s}) sums to {t_sums[a, s]:.9g}, expected 1"
            )
        o_sums = O_.sum(axis=2)
        bad = np.argwhere(np.abs(o_sums - 1.0) > PROBABILITY_TOLERANCE)
        if len(bad):
            a, s2 = bad[0]
            raise ModelError(
                f"observation row (action {a}, state {s2}) sums to {o_sums[a, s2]:.9g}, expected 1"
            )
        start = np.array(self.start, dtype=np.float64).reshape(-1)
        if start.shape != (S,):
            raise ModelError(f"start must have shape ({S},), got {start.shape}")
        if (start < 0).any() or not np.isfinite(start).all():
            raise ModelError("start distribution has a negative or non-finite entry")
        if start.sum() <= 0:
            raise ModelError("start distribution has no start state")
        if abs(start.sum() - 1.0) > PROBABILITY_TOLERANCE:
            raise ModelError(f"start distribution sums to {start.sum():.9g}, expected 1")
        terminal = np.array(self.terminal, dtype=bool).reshape(-1)
        if terminal.shape != (S,):
            raise ModelError(f"terminal must have shape ({S},), got {terminal.shape}")
        goal = terminal.copy() if self.goal is None else np.array(self.goal, dtype=bool).reshape(-1)
        if goal.shape != (S,):
            raise ModelError(f"goal must have shape ({S},), got {goal.shape}")
        if (goal & ~terminal).any():
            s = int(np.argmax(goal & ~terminal))
            raise ModelError(f"goal state {s} is not terminal")
        if terminal[start > 0].all():
            raise ModelError("every start state is terminal")
        if self.places is None:
            places = np.arange(S, dtype=np.int64)
        else:
            places = np.array(self.places, dtype=np.int64).reshape(-1)
            if places.shape != (S,) or (places < 0).any():
                raise ModelError(f"places must be ({S},) non-negative integers")
        if not (0.0 <= float(self.discount) <= 1.0):
            raise ModelError(f"discount must lie in [0, 1], got {self.discount}")
        if self.designer_landmarks is not None:
            dl = tuple(int(o) for o in self.designer_landmarks)
            for o in dl:
                if not 0 <= o < n_obs:
                    raise ModelError(
                        f"designer landmark {o} is not an observation index (0..{n_obs - 1})"
                    )
            set_(self, "designer_landmarks", dl)
        if self.layout is not None and np.asarray(self.layout.positions).shape != (S, 2):
            raise ModelError(f"layout positions must have shape ({S}, 2)")
        for arr in (T, O_, R, start, terminal, goal, places):
            arr.setflags(write=False)
        set_(self, "transitions", T)
        set_(self, "observations", O_)
        set_(self, "rewards", R)
        set_(self, "start", start)
        set_(self, "terminal", terminal)
        set_(self, "goal", goal)
        set_(self, "places", places)
        set_(self, "discount", float(self.discount))
        set_(self, "state_names", _as_names(self.state_names, S, "s", "state_names"))
        set_(self, "action_names", _as_names(self.action_names, A, "a", "action_names"))
        set_(
            self,
            "observation_names",
            _as_names(self.observation_names, n_obs, "o", "observation_names"),
        )

    # ------------------------------------------------------------------ sizes
    @property
    def n_states(self) -> int:
        return self.transitions.shape[1]

    @property
    def n_actions(self) -> int:
        return self.transitions.shape[0]

    @property
    def n_observations(self) -> int:
        return self.observations.shape[2]

    @property
    def reward_depends_on_observation(self) -> bool:
        return self.rewards.ndim == 4

    # ------------------------------------------------------------- derived facts
    @cached_property
    def emission(self) -> np.ndarray:
        """(S, O) bool: state s emits o with positive probability under some action."""
        return (self.observations > 0).any(axis=0)

    @cached_property
    def landmark_observations(self) -> np.ndarray:
        """Sorted indices of the ground-truth landmark observations.

        An observation is a landmark when exactly one place emits it with positive probability
        (docs/semantics.md#landmarks); by default every state is its own place.
        """
        n_places = int(self.places.max()) + 1
        place_emits = np.zeros((n_places, self.n_observations), dtype=bool)
        np.logical_or.at(place_emits, self.places, self.emission)
        return np.flatnonzero(place_emits.sum(axis=0) == 1)

    @cached_property
    def landmark_mask(self) -> np.ndarray:
        """(O,) bool mask of :attr:`landmark_observations`."""
        mask = np.zeros(self.n_observations, dtype=bool)
        mask[self.landmark_observations] = True
        return mask

    @cached_property
    def landmark_states(self) -> np.ndarray:
        """Sorted indices of the states that emit a landmark observation (Table 1 counts these)."""
        return np.flatnonzero(self.emission[:, self.landmark_mask].any(axis=1))

    @cached_property
    def goal_observations(self) -> np.ndarray:
        """Observations emitted by goal states."""
        return np.flatnonzero(self.emission[self.goal].any(axis=0))

    @cached_property
    def designer_landmark_mask(self) -> np.ndarray:
        """(O,) bool: the landmarks SarsaLandmark is given (designer set, else ground truth)."""
        if self.designer_landmarks is None:
            return self.landmark_mask.copy()
        mask = np.zeros(self.n_observations, dtype=bool)
        mask[list(self.designer_landmarks)] = True
        return mask

    @cached_property
    def observation_graph(self) -> np.ndarray:
        """(O, O) bool adjacency of the observation transition graph.

        o -> o2 when some non-terminal state emitting o reaches, under some action a, a state s2
        with O(o2 | a, s2) > 0.
        """
        emit = self.emission.astype(np.float64)
        emit[self.terminal] = 0.0  # the agent never acts from a terminal state
        adj = np.zeros((self.n_observations, self.n_observations), dtype=bool)
        for a in range(self.n_actions):
            reach = (self.transitions[a] > 0).astype(np.float64)
            follow = (self.observations[a] > 0).astype(np.float64)
            adj |= (emit.T @ reach @ follow) > 0
        return adj

    @cached_property
    def observation_distances(self) -> np.ndarray:
        """(O, O) hop distances in :attr:`observation_graph` (``inf`` where unreachable).

        Used by MDD as the distances "given before learning".
        """
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import shortest_path

        return shortest_path(csr_matrix(self.observation_graph), unweighted=True, directed=True)

    @cached_property
    def fingerprint(self) -> str:
        """16 hex digits of SHA-256 over everything that shapes an episode or its scoring.

        Dynamics, rewards, start and episode ends, places, designer landmarks and names: two
        models with the same fingerprint give the same runs. Sweeps fold it into their spec hash,
        so results of an older version of a domain are never mixed with a newer one's.
        """
        import hashlib
        import json

        digest = hashlib.sha256()
        for array in (self.transitions, self.observations, self.rewards, self.start,
                      self.terminal, self.goal, self.places):  # fmt: skip
            digest.update(str(array.shape).encode())
            digest.update(np.ascontiguousarray(array).tobytes())
        names = [self.state_names, self.action_names, self.observation_names]
        extra = {"discount": self.discount, "designer": self.designer_landmarks, "names": names}
        digest.update(json.dumps(extra, sort_keys=True).encode())
        return digest.hexdigest()[:16]

    @cached_property
    def kernel_arrays(self) -> KernelArrays:
        """The model laid out for numba kernels (see :class:`KernelArrays`)."""
        A, S, n_obs = self.n_actions, self.n_states, self.n_observations
        # (s, a) rows: transitions[a, s, :] -> order (s, a)
        T_sa = np.transpose(self.transitions, (1, 0, 2)).reshape(S * A, S)
        trans_ptr, trans_next, trans_cum = _csr_cumulative(T_sa)
        rows = np.repeat(np.arange(S * A), np.diff(trans_ptr))
        s_of_row, a_of_row = rows // A, rows % A
        if self.rewards.ndim == 3:
            trans_reward = self.rewards[a_of_row, s_of_row, trans_next].astype(np.float64)
            reward_sao = np.zeros((0, 0, 0, 0), dtype=np.float64)
        else:
            trans_reward = np.zeros(len(trans_next), dtype=np.float64)
            reward_sao = np.ascontiguousarray(self.rewards)
        O_sa = np.transpose(self.observations, (1, 0, 2)).reshape(S * A, n_obs)
        obs_ptr, obs_id, obs_cum = _csr_cumulative(O_sa)
        _, start_states, start_cum = _csr_cumulative(self.start[None, :])
        init_ptr, init_id, init_cum = _csr_cumulative(self.observations[0])
        arrays = KernelArrays(
            S, A, n_obs, trans_ptr, trans_next, trans_cum, trans_reward, obs_ptr, obs_id, obs_cum,
            reward_sao, start_states, start_cum, init_ptr, init_id, init_cum,
            self.terminal.copy(), self.goal.copy(),
        )  # fmt: skip
        for arr in arrays[3:]:
            arr.setflags(write=False)
        return arrays

    # ----------------------------------------------------------------- helpers
    def observation_index(self, name_or_index: str | int) -> int:
        """Index of an observation given by name or index; raises ModelError when unknown."""
        return _lookup(name_or_index, self.observation_names, "observation")

    def state_index(self, name_or_index: str | int) -> int:
        """Index of a state given by name or index; raises ModelError when unknown."""
        return _lookup(name_or_index, self.state_names, "state")

    def replace(self, **changes: Any) -> FinitePOMDP:
        """A copy with some fields changed (validated again)."""
        fields = {
            name: getattr(self, name)
            for name in (
                "transitions", "observations", "rewards", "start", "terminal", "goal", "discount",
                "state_names", "action_names", "observation_names", "places", "name", "layout",
                "designer_landmarks", "card",
            )
        }  # fmt: skip
        fields.update(changes)
        return FinitePOMDP(**fields)

    def summary(self) -> dict[str, Any]:
        """Sizes and landmark counts, as plain data."""
        return {
            "name": self.name,
            "states": self.n_states,
            "actions": self.n_actions,
            "observations": self.n_observations,
            "landmarks": len(self.landmark_states),
            "landmark_observations": [
                self.observation_names[o] for o in self.landmark_observations
            ],
            "discount": self.discount,
        }


def corridor(n: int, *, name: str = "corridor") -> FinitePOMDP:
    """A fully observable corridor: a small problem for tests and kernel warm-ups.

    States 0 … n − 1 on a line; action 0 moves east, action 1 west (a wall at either end);
    observation = state; start in state 0; state n − 1 is the terminal goal; no rewards.
    """
    transitions = np.zeros((2, n, n))
    transitions[0, np.arange(n), np.minimum(np.arange(n) + 1, n - 1)] = 1.0
    transitions[1, np.arange(n), np.maximum(np.arange(n) - 1, 0)] = 1.0
    observations = np.zeros((2, n, n))
    observations[:, np.arange(n), np.arange(n)] = 1.0
    start = np.zeros(n)
    start[0] = 1.0
    terminal = np.zeros(n, dtype=bool)
    terminal[-1] = True
    return FinitePOMDP(transitions, observations, np.zeros((2, n, n)), start, terminal, name=name)


def _lookup(key: str | int, names: tuple[str, ...], what: str) -> int:
    if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
        if 0 <= int(key) < len(names):
            return int(key)
        raise ModelError(f"{what} index {key} is out of range 0..{len(names) - 1}")
    key = str(key)
    if key in names:
        return names.index(key)
    if key.isdigit() and int(key) < len(names):
        return int(key)
    raise ModelError(f"unknown {what} {key!r}")


def _csr_cumulative(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CSR of the positive entries of each row, with cumulative probabilities ending at 1.0."""
    positive = matrix > 0
    ptr = np.zeros(matrix.shape[0] + 1, dtype=np.int64)
    np.cumsum(positive.sum(axis=1), out=ptr[1:])
    rows, cols = np.nonzero(positive)
    probs = matrix[rows, cols]
    cum = np.empty_like(probs)
    for r in range(matrix.shape[0]):
        lo, hi = ptr[r], ptr[r + 1]
        if hi > lo:
            c = np.cumsum(probs[lo:hi])
            cum[lo:hi] = c / c[-1]
            cum[hi - 1] = 1.0
    return ptr, cols.astype(np.int64), cum


def sample_row(rng: np.random.Generator, ptr: np.ndarray, cum: np.ndarray, row: int) -> int:
    """Entry index of a draw from CSR row ``row`` (the protocol of the module docstring).

    :mod:`landmark_rl.agents.kernels` compiles this very function with numba, so it must stay
    within what ``njit`` accepts.
    """
    lo, hi = int(ptr[row]), int(ptr[row + 1])
    if hi - lo == 1:
        return lo
    u = rng.random()
    for k in range(lo, hi - 1):
        if u < cum[k]:
            return k
    return hi - 1
