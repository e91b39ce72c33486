"""The one tabular model every part of landmark-rl runs on: a finite POMDP.

Axis conventions follow Cassandra's ``.POMDP`` format, so a file maps onto the arrays directly:

* ``transitions[a, s, s2]`` = T(s2 | s, a)
* ``observations[a, s2, o]`` = O(o | a, s2) — the observation depends on the action taken and the
  state it led to.
* ``rewards[a, s, s2]`` = R(s, a, s2), or ``rewards[a, s, s2, o]`` when the reward also depends on
  the observation received (``R: a : s : s' : o`` lines of a ``.POMDP`` file).

The model is stored sparsely (CSR rows of the positive probabilities, the nonzero rewards); the
dense arrays above are built on demand for models up to :data:`MAX_DENSE_ENTRIES` entries, and
everything in the package works from the sparse form, so models of a million states fit in memory.

Episodes start in a state drawn from ``start``; the first observation is drawn from
``observations[0, s0]`` (the file format has no initial observation; every domain shipped here
observes independently of the action, so the choice matters only for imported files). An episode
ends when it enters a ``terminal`` state; it counts as a success (a positive bag for landmark
discovery) when that state is also a ``goal``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import FrozenInstanceError
from functools import cached_property
from typing import Any

import numpy as np

from landmark_rl.model import kernel_layout
from landmark_rl.model import truth as ground_truth
from landmark_rl.model.kernel_layout import KernelArrays
from landmark_rl.model.layout import GridLayout
from landmark_rl.model.parts import ModelNames, Presentation
from landmark_rl.model.sparse import (
    MAX_DENSE_ENTRIES,
    Coo,
    ModelError,
    as_coo,
    as_discount,
    as_names,
    as_observation_indices,
    as_places,
    as_size,
    as_start,
    check_nonnegative,
    check_row_sums,
    csr_from_keys,
    dense_action_rows,
    episode_ends,
    model_shape,
    reward_entries,
    row_entries,
    triples_coo,
    unique_ints,
)
from landmark_rl.model.truth import DomainTruth

_DYNAMICS = ("transitions", "observations", "rewards")
#: The constructor's arguments, in its order.
_ARGUMENTS = (*_DYNAMICS, "start", "terminal", "goal", "discount", "names", "places",
              "designer_landmarks", "presentation")  # fmt: skip
#: Attribute name → field of the bundle it belongs to, for :meth:`FinitePOMDP.replace`.
_BUNDLE_PARTS = {
    "names": {"state_names": "states", "action_names": "actions",
              "observation_names": "observations"},
    "presentation": {"name": "name", "layout": "layout", "card": "card"},
}  # fmt: skip
_FIELDS = ", ".join((*_ARGUMENTS, *(f for parts in _BUNDLE_PARTS.values() for f in parts)))

# scipy.sparse (about 0.1 s) and scipy.sparse.csgraph (another 0.1 s) are imported inside the
# functions that use them: every CLI start imports this module, most never build a model.


class FinitePOMDP:
    """A finite POMDP with episode ends, goals and, optionally, places and a grid layout.

    The model is stored sparsely: transitions and observations as CSR rows ``s * A + a`` of their
    positive entries (columns ascending, the layout of :class:`KernelArrays`), rewards as their
    nonzero entries. Memory therefore grows with the number of possible transitions, not with
    S². The dense arrays :attr:`transitions`, :attr:`observations` and :attr:`rewards` are built on
    demand for models up to :data:`MAX_DENSE_ENTRIES` entries; past that they raise
    :class:`ModelError` and code uses the sparse accessors (:attr:`sparse_transitions`,
    :attr:`sparse_observations`, :meth:`transition_triples`, :meth:`reward_triples`,
    :attr:`emission_matrix`, :attr:`observation_graph_matrix`).

    Construct it with dense arrays, with one scipy.sparse matrix per action, or from coordinate
    triples with :meth:`from_triples`; inputs are copied, validated and frozen. Everything else —
    landmark observations, landmark states, the observation transition graph, kernel arrays — is
    derived.

    Everything after ``terminal`` is keyword-only. The attributes keep each part on its own
    (``state_names``, ``name``, ``layout``, ``card``...); :attr:`names` and :attr:`presentation`
    give the bundles back, so ``FinitePOMDP(..., names=model.names,
    presentation=model.presentation)`` rebuilds a model's parts, and :meth:`replace` changes a
    single one (``model.replace(name="other")``). ``==`` is identity; two models with equal
    :attr:`fingerprint` run alike (a ``.POMDP`` export read back has its model's fingerprint).

    Args:
        transitions: (A, S, S) array, ``transitions[a, s, s2]`` = T(s2 | s, a), or a sequence of
            A scipy.sparse (S, S) matrices.
        observations: (A, S, O) array, ``observations[a, s2, o]`` = O(o | a, s2), or a sequence
            of A scipy.sparse (S, O) matrices.
        rewards: (A, S, S) or (A, S, S, O) array of rewards, or a sequence of A scipy.sparse
            (S, S) matrices.
        start: (S,) start distribution.
        terminal: (S,) bool, states that end an episode (absorbing).
        goal: (S,) bool, terminal states that count as success; defaults to ``terminal``.
        discount: the model's discount factor in [0, 1].
        names: a :class:`ModelNames` with the names of the states, actions and observations;
            ``None``, or a part left ``None``, means ``s0, s1, ...``, ``a0, ...``, ``o0, ...``.
        places: (S,) int, the place of each state; states that differ only in a variable the agent
            never senses share a place (docs/semantics.md#landmarks). Defaults to one place per
            state.
        designer_landmarks: observation indices SarsaLandmark is given by the domain's designer;
            ``None`` means "the ground-truth landmark observations".
        presentation: a :class:`Presentation`: the name for listings, the :class:`GridLayout` of a
            grid world, the model card. ``None`` means ``Presentation()`` (name ``"pomdp"``). The
            only argument the :attr:`fingerprint` leaves out: it changes no run.
    """

    n_states: int
    n_actions: int
    n_observations: int
    start: np.ndarray
    terminal: np.ndarray
    goal: np.ndarray
    discount: float
    state_names: tuple[str, ...]
    action_names: tuple[str, ...]
    observation_names: tuple[str, ...]
    places: np.ndarray
    name: str
    layout: GridLayout | None
    designer_landmarks: tuple[int, ...] | None
    card: str
    # The stored form: CSR rows s * A + a of T and O, rewards as sorted row-major flat keys.
    _t_ptr: np.ndarray
    _t_col: np.ndarray
    _t_val: np.ndarray
    _o_ptr: np.ndarray
    _o_col: np.ndarray
    _o_val: np.ndarray
    _r_shape: tuple[int, ...]
    _r_key: np.ndarray
    _r_val: np.ndarray

    def __init__(
        self,
        transitions: Any,
        observations: Any,
        rewards: Any,
        start: Any,
        terminal: Any,
        *,
        goal: Any = None,
        discount: float = 1.0,
        names: ModelNames | None = None,
        places: Any = None,
        designer_landmarks: Any = None,
        presentation: Presentation | None = None,
    ) -> None:
        """Copy, validate and freeze the model (see the class docstring for the arguments).

        Raises:
            ModelError: an array's shape, kind or value, a name, or a bundle's type is wrong;
                one line naming the argument and what was expected.
        """
        names = _bundle(names, ModelNames, "names", "ModelNames(states=, actions=, observations=)")
        presentation = _bundle(
            presentation, Presentation, "presentation", "Presentation(name=, layout=, card=)"
        )
        stored = _stored_dynamics(transitions, observations, rewards)
        S, A, n_obs = stored["n_states"], stored["n_actions"], stored["n_observations"]
        start = as_start(start, S)
        terminal, goal = episode_ends(terminal, goal, start, S)
        places = as_places(places, S)
        discount = as_discount(discount)
        designer_landmarks = as_observation_indices(designer_landmarks, n_obs)
        layout = presentation.layout
        if layout is not None and np.asarray(layout.positions).shape != (S, 2):
            raise ModelError(f"layout positions must have shape ({S}, 2)")
        for arr in (start, terminal, goal, places):
            arr.setflags(write=False)
        fields = {
            **stored,
            "start": start, "terminal": terminal, "goal": goal, "places": places,
            "discount": discount,
            "state_names": as_names(names.states, S, "s", "state_names"),
            "action_names": as_names(names.actions, A, "a", "action_names"),
            "observation_names": as_names(names.observations, n_obs, "o", "observation_names"),
            "name": presentation.name, "layout": layout, "designer_landmarks": designer_landmarks,
            "card": presentation.card,
        }  # fmt: skip
        for key, value in fields.items():
            object.__setattr__(self, key, value)

    def __setattr__(self, key: str, value: Any) -> None:
        raise FrozenInstanceError(f"cannot assign to field {key!r}")

    def __delattr__(self, key: str) -> None:
        raise FrozenInstanceError(f"cannot delete field {key!r}")

    def __repr__(self) -> str:
        return (
            f"FinitePOMDP(name={self.name!r}, states={self.n_states}, actions={self.n_actions}, "
            f"observations={self.n_observations})"
        )

    @classmethod
    def from_triples(
        cls,
        n_states: int,
        n_actions: int,
        n_observations: int,
        *,
        transitions: tuple[Any, Any, Any, Any],
        observations: tuple[Any, Any, Any, Any],
        rewards: tuple[Any, ...] | None = None,
        reward_depends_on_observation: bool = False,
        **fields: Any,
    ) -> FinitePOMDP:
        """Build a model from coordinate triples, without any dense array.

        Entries given twice are summed; entries that are zero are dropped.

        Args:
            n_states, n_actions, n_observations: S, A and O, integers >= 1 (an integral float
                such as ``4.0`` is taken; ``4.5``, ``"4"`` and ``True`` are refused).
            transitions: ``(a, s, s2, p)``, four equally long 1-D arrays: T(s2 | s, a) = p.
                Index arrays hold integers (integral floats are taken, ``1.9`` is refused, not
                truncated); value arrays hold real numbers.
            observations: ``(a, s2, o, p)``: O(o | a, s2) = p.
            rewards: ``(a, s, s2, r)`` for R(s, a, s2) = r, or ``(a, s, s2, o, r)`` with
                ``reward_depends_on_observation``; ``None`` means every reward is 0.
            reward_depends_on_observation: rewards are R(s, a, s2, o) (shape (A, S, S, O)).
            **fields: ``start``, ``terminal`` and the optional arguments of the constructor.

        Raises:
            ModelError: a size, an array's kind or shape, or an index is wrong, or the model is
                invalid; one line naming the argument and what was expected.
        """
        S = as_size(n_states, "n_states")
        A = as_size(n_actions, "n_actions")
        n_obs = as_size(n_observations, "n_observations")
        r_shape = (A, S, S, n_obs) if reward_depends_on_observation else (A, S, S)
        if rewards is None:
            empty = np.zeros(0, dtype=np.int64)
            reward_coo = Coo(r_shape, (empty,) * len(r_shape), np.zeros(0))
        else:
            reward_coo = triples_coo(rewards, r_shape, "rewards")
        return cls(
            triples_coo(transitions, (A, S, S), "transitions"),
            triples_coo(observations, (A, S, n_obs), "observations"),
            reward_coo,
            **fields,
        )

    # ------------------------------------------------------------------ sizes
    @property
    def reward_depends_on_observation(self) -> bool:
        return len(self._r_shape) == 4

    # ------------------------------------------------------------ sparse access
    def _row_triples(self, ptr: np.ndarray, col: np.ndarray, val: np.ndarray) -> tuple:
        """``(a, s, column, value)`` of the stored CSR rows ``s * A + a``, in row order."""
        rows = np.repeat(np.arange(self.n_states * self.n_actions), np.diff(ptr))
        return rows % self.n_actions, rows // self.n_actions, col.copy(), val.copy()

    def transition_triples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(a, s, s2, p)`` of every positive T(s2 | s, a), in row order (s, a), s2 ascending."""
        return self._row_triples(self._t_ptr, self._t_col, self._t_val)

    def observation_triples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(a, s2, o, p)`` of every positive O(o | a, s2), in row order (s2, a), o ascending."""
        return self._row_triples(self._o_ptr, self._o_col, self._o_val)

    def reward_triples(self) -> tuple[np.ndarray, ...]:
        """``(a, s, s2, r)`` (or ``(a, s, s2, o, r)``) of every nonzero reward, row-major order."""
        return (*np.unravel_index(self._r_key, self._r_shape), self._r_val.copy())

    @property
    def reward_shape(self) -> tuple[int, ...]:
        """(A, S, S), or (A, S, S, O) when rewards depend on the observation."""
        return self._r_shape

    @cached_property
    def max_abs_reward(self) -> float:
        """The largest |reward| of the model (0.0 when every reward is 0)."""
        return float(np.abs(self._r_val).max()) if len(self._r_val) else 0.0

    def reward(self, a: int, s: int, s2: int, o: int | None = None) -> float:
        """R(s, a, s2) (or R(s, a, s2, o) when rewards depend on the observation).

        Raises:
            ModelError: an index outside the model (a flat key would alias another entry).
        """
        S = self.n_states
        a, s, s2 = (
            _index(a, self.n_actions, "action"),
            _index(s, S, "state"),
            _index(s2, S, "state"),
        )
        key = (a * S + s) * S + s2
        if self.reward_depends_on_observation:
            o = _index(0 if o is None else o, self.n_observations, "observation")
            key = key * self.n_observations + o
        i = int(np.searchsorted(self._r_key, key))
        return float(self._r_val[i]) if i < len(self._r_key) and self._r_key[i] == key else 0.0

    @cached_property
    def sparse_transitions(self) -> Any:
        """scipy.sparse CSR (S·A, S): row ``s * A + a`` holds T(· | s, a)."""
        from scipy.sparse import csr_array

        S, A = self.n_states, self.n_actions
        return csr_array((self._t_val, self._t_col, self._t_ptr), shape=(S * A, S))

    @cached_property
    def sparse_observations(self) -> Any:
        """scipy.sparse CSR (S·A, O): row ``s2 * A + a`` holds O(· | a, s2)."""
        from scipy.sparse import csr_array

        S, A = self.n_states, self.n_actions
        return csr_array(
            (self._o_val, self._o_col, self._o_ptr), shape=(S * A, self.n_observations)
        )

    def transition_matrix(self, a: int) -> Any:
        """scipy.sparse CSR (S, S) of action ``a``: entry (s, s2) = T(s2 | s, a)."""
        return self.sparse_transitions[_index(a, self.n_actions, "action") :: self.n_actions]

    def observation_matrix(self, a: int) -> Any:
        """scipy.sparse CSR (S, O) of action ``a``: entry (s2, o) = O(o | a, s2)."""
        return self.sparse_observations[_index(a, self.n_actions, "action") :: self.n_actions]

    # ----------------------------------------------------- dense, on demand
    def _dense_cap(self, what: str, shape: tuple[int, ...]) -> None:
        entries = int(np.prod(shape, dtype=object))
        if entries > MAX_DENSE_ENTRIES:
            raise ModelError(
                f"{self.name}: {what} as a dense array {shape} would have {entries} entries, more "
                f"than the cap MAX_DENSE_ENTRIES={MAX_DENSE_ENTRIES}; use the sparse form "
                "(sparse_transitions, sparse_observations, reward_triples, emission_matrix)"
            )

    def _dense_block(self, kind: str, a: int) -> np.ndarray:
        """Action ``a``'s slice of the dense transitions, observations or rewards."""
        A, S, n_obs = self.n_actions, self.n_states, self.n_observations
        if kind == "rewards":
            block_shape = self._r_shape[1:]
            size = int(np.prod(block_shape))
            lo, hi = np.searchsorted(self._r_key, [a * size, (a + 1) * size])
            block = np.zeros(size)
            block[self._r_key[lo:hi] - a * size] = self._r_val[lo:hi]
            return block.reshape(block_shape)
        ptr, col, val, n_cols = (
            (self._t_ptr, self._t_col, self._t_val, S)
            if kind == "transitions"
            else (self._o_ptr, self._o_col, self._o_val, n_obs)
        )
        return dense_action_rows(ptr, col, val, A, a, n_cols)

    def _dense(self, kind: str, shape: tuple[int, ...]) -> np.ndarray:
        self._dense_cap(kind, shape)
        arr = np.stack([self._dense_block(kind, a) for a in range(self.n_actions)])
        arr.setflags(write=False)
        return arr

    @cached_property
    def transitions(self) -> np.ndarray:
        """Dense (A, S, S) T, built on demand; :class:`ModelError` past the cap."""
        return self._dense("transitions", (self.n_actions, self.n_states, self.n_states))

    @cached_property
    def observations(self) -> np.ndarray:
        """Dense (A, S, O) O, built on demand; :class:`ModelError` past the cap."""
        return self._dense("observations", (self.n_actions, self.n_states, self.n_observations))

    @cached_property
    def rewards(self) -> np.ndarray:
        """Dense (A, S, S) or (A, S, S, O) R, built on demand; :class:`ModelError` past the cap."""
        return self._dense("rewards", self._r_shape)

    # ------------------------------------------------------------- derived facts
    @cached_property
    def emission_matrix(self) -> Any:
        """scipy.sparse CSR (S, O) bool: state s emits o with positive probability under some
        action."""
        from scipy.sparse import csr_array

        S, A, n_obs = self.n_states, self.n_actions, self.n_observations
        rows = np.repeat(np.arange(S * A, dtype=np.int64), np.diff(self._o_ptr)) // A
        key = unique_ints(rows * n_obs + self._o_col)
        ptr, col = csr_from_keys(key, S, n_obs)
        return csr_array((np.ones(len(col), dtype=bool), col, ptr), shape=(S, n_obs))

    @cached_property
    def _emission_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """(s, o) of every emission, s ascending then o ascending (read by every ground-truth
        property and by :meth:`states_emitting` once per observation: computed once)."""
        m = self.emission_matrix
        states, observations = np.repeat(np.arange(self.n_states), np.diff(m.indptr)), m.indices
        states.setflags(write=False)
        observations = np.array(observations)
        observations.setflags(write=False)
        return states, observations

    def states_emitting(self, observation: int) -> np.ndarray:
        """Sorted states that emit ``observation`` under some action."""
        s, o = self._emission_pairs
        return s[o == _index(observation, self.n_observations, "observation")]

    def landmark_emitters(self) -> dict[int, np.ndarray]:
        """Each landmark observation (ascending) with its sorted emitting states, in one pass
        over the emissions (:meth:`states_emitting` per landmark would scan them once each)."""
        s, o = self._emission_pairs
        keep = self.landmark_mask[o]
        s, o = s[keep], o[keep]
        order = np.argsort(o, kind="stable")  # s stays ascending within each observation
        s, o = s[order], o[order]
        observations, starts = np.unique(o, return_index=True)
        groups = np.split(s, starts[1:]) if len(s) else []
        return {int(obs): group for obs, group in zip(observations, groups, strict=True)}

    @cached_property
    def emission(self) -> np.ndarray:
        """Dense (S, O) bool :attr:`emission_matrix`; :class:`ModelError` past the cap."""
        self._dense_cap("emission", (self.n_states, self.n_observations))
        return self.emission_matrix.toarray()

    @cached_property
    def landmark_observations(self) -> np.ndarray:
        """Sorted indices of the ground-truth landmark observations.

        An observation is a landmark when exactly one place emits it with positive probability
        (docs/semantics.md#landmarks); by default every state is its own place.
        """
        s, o = self._emission_pairs
        return ground_truth.landmark_observations(s, o, self.places, self.n_observations)

    @cached_property
    def landmark_mask(self) -> np.ndarray:
        """(O,) bool mask of :attr:`landmark_observations`."""
        return ground_truth.observation_mask(self.landmark_observations, self.n_observations)

    @cached_property
    def landmark_states(self) -> np.ndarray:
        """Sorted indices of the states that emit a landmark observation (Table 1 counts these)."""
        return ground_truth.emitting_states(*self._emission_pairs, self.landmark_mask)

    @cached_property
    def goal_observations(self) -> np.ndarray:
        """Observations emitted by goal states."""
        return ground_truth.emitted_observations(*self._emission_pairs, self.goal)

    @cached_property
    def designer_landmark_mask(self) -> np.ndarray:
        """(O,) bool: the landmarks SarsaLandmark is given (designer set, else ground truth)."""
        if self.designer_landmarks is None:
            return self.landmark_mask.copy()
        return ground_truth.observation_mask(self.designer_landmarks, self.n_observations)

    @cached_property
    def designer_landmark_states(self) -> np.ndarray:
        """Sorted states that emit one of the observations of :attr:`designer_landmark_mask`."""
        return ground_truth.emitting_states(*self._emission_pairs, self.designer_landmark_mask)

    @cached_property
    def truth(self) -> DomainTruth:
        """Sizes, landmarks and fingerprint as plain data (what a sweep stores of its domains)."""
        return DomainTruth.of(self)

    @cached_property
    def observation_graph_matrix(self) -> Any:
        """scipy.sparse CSR (O, O) bool adjacency of the observation transition graph.

        o -> o2 when some non-terminal state emitting o reaches, under some action a, a state s2
        with O(o2 | a, s2) > 0. Computed with sparse products over the stored rows: nothing of
        size S × S is formed.
        """
        return observation_adjacency(self)

    @cached_property
    def observation_graph(self) -> np.ndarray:
        """Dense (O, O) bool :attr:`observation_graph_matrix`; :class:`ModelError` past the cap."""
        self._dense_cap("observation graph", (self.n_observations, self.n_observations))
        return self.observation_graph_matrix.toarray()

    @cached_property
    def observation_distances(self) -> np.ndarray:
        """(O, O) hop distances in :attr:`observation_graph` (``inf`` where unreachable).

        Used by MDD as the distances "given before learning". Dense (O²): refused past the cap.
        """
        from scipy.sparse.csgraph import shortest_path

        self._dense_cap("observation distances", (self.n_observations, self.n_observations))
        return shortest_path(self.observation_graph_matrix, unweighted=True, directed=True)

    @cached_property
    def fingerprint(self) -> str:
        """16 hex digits of SHA-256 over everything that shapes an episode or its scoring
        (:func:`landmark_rl.model.truth.fingerprint`): equal fingerprints, equal runs."""
        return ground_truth.fingerprint(self)

    def _stored_arrays(self) -> tuple[np.ndarray, ...]:
        """The sparse form as stored: CSR of T, CSR of O, reward keys and values."""
        return (self._t_ptr, self._t_col, self._t_val, self._o_ptr, self._o_col, self._o_val,
                self._r_key, self._r_val)  # fmt: skip

    @cached_property
    def kernel_arrays(self) -> KernelArrays:
        """The model laid out for numba kernels (:func:`~landmark_rl.model.kernel_arrays`).

        Raises:
            ModelError: rewards depend on the observation and their dense (A, S, S, O) table,
                which the kernels index, would pass :data:`MAX_DENSE_ENTRIES`.
        """
        return kernel_layout.kernel_arrays(self)

    # ----------------------------------------------------------------- helpers
    def observation_index(self, name_or_index: str | int) -> int:
        """Index of an observation given by name or index; raises ModelError when unknown."""
        return _lookup(name_or_index, self.observation_names, "observation")

    def state_index(self, name_or_index: str | int) -> int:
        """Index of a state given by name or index; raises ModelError when unknown."""
        return _lookup(name_or_index, self.state_names, "state")

    def _coo(self, kind: str) -> Coo:
        A, S, n_obs = self.n_actions, self.n_states, self.n_observations
        if kind == "rewards":
            *index, values = self.reward_triples()
            return Coo(self._r_shape, tuple(np.asarray(i, dtype=np.int64) for i in index), values)
        if kind == "transitions":
            a, s, s2, p = self.transition_triples()
            return Coo((A, S, S), (a, s, s2), p)
        a, s2, o, p = self.observation_triples()
        return Coo((A, S, n_obs), (a, s2, o), p)

    @property
    def names(self) -> ModelNames:
        """The names of the states, actions and observations as one :class:`ModelNames`."""
        return ModelNames(self.state_names, self.action_names, self.observation_names)

    @property
    def presentation(self) -> Presentation:
        """The name, layout and card as one :class:`Presentation`."""
        return Presentation(self.name, self.layout, self.card)

    def replace(self, **changes: Any) -> FinitePOMDP:
        """A copy with some parts changed (validated again); works on the sparse form.

        Takes the constructor's keywords, or a single part of a bundle by the name of its
        attribute: ``state_names``, ``action_names``, ``observation_names`` (parts of
        ``names``), ``name``, ``layout``, ``card`` (parts of ``presentation``).

        Raises:
            ModelError: an unknown keyword, a bundle given together with one of its parts, or
                an invalid result.
        """
        for bundle, parts in _BUNDLE_PARTS.items():
            given = [field for field in parts if field in changes]
            if given and bundle in changes:
                raise ModelError(f"replace: {bundle}= and {', '.join(given)} together; give one")
            if given:
                new_parts = {parts[field]: changes.pop(field) for field in given}
                changes[bundle] = dataclasses.replace(getattr(self, bundle), **new_parts)
        unknown = sorted(set(changes) - set(_ARGUMENTS))
        if unknown:
            raise ModelError(f"replace: unknown field {unknown[0]!r}; expected one of {_FIELDS}")
        for name in _ARGUMENTS:
            if name not in changes:
                changes[name] = self._coo(name) if name in _DYNAMICS else getattr(self, name)
        return FinitePOMDP(**changes)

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


def observation_adjacency(model: FinitePOMDP) -> Any:
    """The observation transition graph of ``model`` as a scipy.sparse CSR (O, O) bool matrix.

    o -> o2 when some non-terminal state s emitting o reaches, under some action a, a state s2 with
    O(o2 | a, s2) > 0. Computed afresh on every call (:attr:`FinitePOMDP.observation_graph_matrix`
    caches it): (S × S·A) "s reaches row s2·A + a" times the (S·A × O) observation rows gives which
    observations each state can see next, and the emission matrix folds states into observations;
    no S × S array is formed.
    """
    from scipy.sparse import csr_array

    S, A = model.n_states, model.n_actions
    a, s, s2, _ = model.transition_triples()
    acting = ~model.terminal[s]  # the agent never acts from a terminal state
    reach = csr_array(
        (np.ones(int(acting.sum())), (s[acting], s2[acting] * A + a[acting])), shape=(S, S * A)
    )
    follow = model.sparse_observations.astype(np.float64)
    sees_next = reach @ follow  # (S, O)
    emits = model.emission_matrix.astype(np.float64)
    adjacency = (emits.T @ sees_next).tocsr()
    adjacency.data = adjacency.data > 0
    adjacency = adjacency.astype(bool)
    adjacency.eliminate_zeros()
    adjacency.sort_indices()
    return adjacency


def _index(value: Any, size: int, what: str) -> int:
    """``value`` as an index in 0..size-1 (a Python or numpy integer), else one ModelError line."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ModelError(f"{what} index must be an integer in 0..{size - 1}, got {value!r}")
    if not 0 <= value < size:
        raise ModelError(f"{what} index {value} is out of range 0..{size - 1}")
    return int(value)


def _lookup(key: str | int, names: tuple[str, ...], what: str) -> int:
    if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
        return _index(key, len(names), what)
    key = str(key)
    if key in names:
        return names.index(key)
    if key.isascii() and key.isdigit() and int(key) < len(names):
        return int(key)
    import difflib  # only on this error path

    folded = {name.casefold(): name for name in names}
    close = folded.get(key.casefold()) or next(
        iter(difflib.get_close_matches(key, names, n=1)), None
    )
    hint = f" (did you mean {close!r}?)" if close is not None else ""
    raise ModelError(
        f"unknown {what} {key!r}; expected one of the model's {len(names)} {what} names or an "
        f"index 0..{len(names) - 1}{hint}"
    )


def _bundle(value: Any, kind: type, argument: str, expected: str) -> Any:
    """``value``, or ``kind()`` for ``None``; a value of another type is refused in one line."""
    if value is None:
        return kind()
    if not isinstance(value, kind):
        raise ModelError(f"{argument} must be a {expected} or None, found {type(value).__name__}")
    return value


def _stored_dynamics(transitions: Any, observations: Any, rewards: Any) -> dict[str, Any]:
    """Sizes and the stored sparse form of T, O and R (checked and frozen), by field name.

    T and O become CSR rows ``s * A + a`` of their positive entries; R its nonzero entries as
    sorted row-major flat keys.
    """
    T = as_coo(transitions, "transitions")
    O_ = as_coo(observations, "observations")
    R = as_coo(rewards, "rewards")
    A, S, n_obs = model_shape(T, O_, R)
    r_key, r_val = reward_entries(R)
    t_key, t_val = row_entries(T, A)
    o_key, o_val = row_entries(O_, A)
    check_nonnegative("transitions", t_key, t_val, A, S, S)
    check_nonnegative("observations", o_key, o_val, A, S, n_obs)
    t_ptr, t_col = csr_from_keys(t_key, S * A, S)
    o_ptr, o_col = csr_from_keys(o_key, S * A, n_obs)
    check_row_sums("transition", t_ptr, t_col, t_val, A, S)
    check_row_sums("observation", o_ptr, o_col, o_val, A, n_obs)
    for arr in (t_ptr, t_col, t_val, o_ptr, o_col, o_val, r_key, r_val):
        arr.setflags(write=False)
    return {
        "n_states": S, "n_actions": A, "n_observations": n_obs,
        "_t_ptr": t_ptr, "_t_col": t_col, "_t_val": t_val,
        "_o_ptr": o_ptr, "_o_col": o_col, "_o_val": o_val,
        "_r_shape": tuple(R.shape), "_r_key": r_key, "_r_val": r_val,
    }  # fmt: skip
