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

Sampling protocol (shared by the compiled kernels, the reference implementations and the
Gymnasium wrapper, so that all of them consume a ``np.random.Generator`` identically): a
categorical row with a single entry is taken without drawing; otherwise one ``rng.random()``
``u`` is drawn and the first entry whose cumulative probability exceeds ``u`` is taken. See
:func:`sample_row`.
"""

from __future__ import annotations

from dataclasses import FrozenInstanceError, dataclass
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np

from landmark_rl.errors import LandmarkRLError

# scipy.sparse (about 0.1 s) and scipy.sparse.csgraph (another 0.1 s) are imported inside the
# functions that use them: every CLI start imports this module, most never build a model.

#: Rows of T and O (and the start distribution) must sum to 1 within this tolerance.
PROBABILITY_TOLERANCE = 1e-6
#: Rewards larger than this in magnitude are refused: any run's return (at most ~1e9 steps of it)
#: and the learner's value estimates then stay far below the float64 overflow at 1.8e308.
MAX_ABS_REWARD = 1e100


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
        # The first repeat in order (linear: state names can number millions).
        seen: set[str] = set()
        for dup in names:
            if dup in seen:
                raise ModelError(f"{what}: name {dup!r} is used twice")
            seen.add(dup)
    return names


#: Largest dense array (in entries, 2²⁴ = 128 MiB of float64) a model builds on demand: the
#: dense properties (:attr:`FinitePOMDP.transitions` and the like), the ``.POMDP`` reader's
#: arrays and observation-dependent rewards for the compiled kernels. Past it a model exists only
#: in its sparse form, and asking for the dense array raises one clear :class:`ModelError`.
MAX_DENSE_ENTRIES = 2**24
#: Largest flat index of a sparse model entry (a, s, s2[, o]); keeps every key within int64.
_MAX_FLAT_ENTRIES = 2**62


class _Coo(NamedTuple):
    """Coordinate entries of a model array: its shape, one int64 index array per axis, values."""

    shape: tuple[int, ...]
    # Not ``index``: that would shadow tuple.index, which mypy rejects as an incompatible override.
    coords: tuple[np.ndarray, ...]
    values: np.ndarray


def _is_sparse_sequence(value: Any) -> bool:
    from scipy.sparse import issparse

    return isinstance(value, (list, tuple)) and len(value) > 0 and all(issparse(m) for m in value)


def _as_coo(value: Any, label: str) -> _Coo:
    """The coordinate entries of a dense array, a sequence of per-action scipy.sparse matrices
    or a :class:`_Coo` (from :meth:`FinitePOMDP.from_triples`)."""
    if isinstance(value, _Coo):
        return value
    if _is_sparse_sequence(value):
        shapes = {tuple(m.shape) for m in value}
        if len(shapes) != 1:
            raise ModelError(f"{label}: the per-action sparse matrices have different shapes")
        rows_cols = shapes.pop()
        a_parts, r_parts, c_parts, v_parts = [], [], [], []
        for a, matrix in enumerate(value):
            coo = matrix.tocoo()
            a_parts.append(np.full(coo.nnz, a, dtype=np.int64))
            r_parts.append(np.asarray(coo.row, dtype=np.int64))
            c_parts.append(np.asarray(coo.col, dtype=np.int64))
            v_parts.append(np.asarray(coo.data, dtype=np.float64))
        index = tuple(np.concatenate(p) for p in (a_parts, r_parts, c_parts))
        return _Coo((len(value), *rows_cols), index, np.concatenate(v_parts))
    arr = np.asarray(value, dtype=np.float64)
    index = tuple(np.asarray(i, dtype=np.int64) for i in np.nonzero(arr))
    return _Coo(tuple(arr.shape), index, arr[index] if arr.ndim else arr.reshape(-1))


def _flat_keys(coo: _Coo) -> np.ndarray:
    """Row-major (C order) flat index of every entry of ``coo``."""
    key = np.zeros(len(coo.values), dtype=np.int64)
    for size, idx in zip(coo.shape, coo.coords, strict=True):
        key = key * size + idx
    return key


def _canonical(key: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Keys sorted ascending, duplicates summed, exact zeros dropped (negatives are kept)."""
    order = np.argsort(key, kind="stable")
    key, values = key[order], values[order]
    if len(key) > 1 and (key[1:] == key[:-1]).any():
        key, first = np.unique(key, return_index=True)
        values = np.add.reduceat(values, first)
    keep = values != 0
    return key[keep], values[keep]


def _unique_ints(values: np.ndarray) -> np.ndarray:
    """Sorted distinct values of an int array (a sort and a mask: faster than ``np.unique``'s
    hashing on millions of keys)."""
    ordered = np.sort(values)
    if len(ordered) < 2:
        return ordered
    keep = np.empty(len(ordered), dtype=bool)
    keep[0] = True
    np.not_equal(ordered[1:], ordered[:-1], out=keep[1:])
    return ordered[keep]


def _check_index_range(coo: _Coo, label: str) -> None:
    for axis, (size, idx) in enumerate(zip(coo.shape, coo.coords, strict=True)):
        if len(idx) and (idx.min() < 0 or idx.max() >= size):
            bad = int(idx[(idx < 0) | (idx >= size)][0])
            raise ModelError(f"{label}: index {bad} on axis {axis} is outside 0..{size - 1}")


def _csr_from_keys(key: np.ndarray, n_rows: int, n_cols: int) -> tuple[np.ndarray, np.ndarray]:
    """(ptr, col) of sorted unique flat keys ``row * n_cols + col``."""
    ptr = np.zeros(n_rows + 1, dtype=np.int64)
    np.cumsum(np.bincount(key // n_cols, minlength=n_rows), out=ptr[1:])
    return ptr, (key % n_cols).astype(np.int64)


def _row_cumulative(ptr: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Cumulative probabilities of every CSR row, normalised by the row's total, last = 1.0.

    Rows of equal length are done together: ``np.cumsum`` along an axis adds sequentially, so each
    row gets exactly the bits a per-row ``np.cumsum(row) / total`` gives (the kernels' CSR arrays
    stay byte-identical to the former dense construction).
    """
    cum = np.empty(len(values), dtype=np.float64)
    lengths = np.diff(ptr)
    for length in np.unique(lengths):
        if length == 0:
            continue
        rows = np.flatnonzero(lengths == length)
        idx = ptr[rows][:, None] + np.arange(length)
        c = np.cumsum(values[idx], axis=1)
        c = c / c[:, -1:]
        c[:, -1] = 1.0
        cum[idx] = c
    return cum


def _dense_action_rows(
    ptr: np.ndarray, col: np.ndarray, val: np.ndarray, n_actions: int, a: int, n_cols: int
) -> np.ndarray:
    """Dense (S, n_cols) block of action ``a`` from CSR rows ``s * n_actions + a``."""
    n_states = (len(ptr) - 1) // n_actions
    block = np.zeros((n_states, n_cols))
    rows = np.arange(n_states) * n_actions + a
    lengths = ptr[rows + 1] - ptr[rows]
    offsets = np.zeros(n_states + 1, dtype=np.int64)
    np.cumsum(lengths, out=offsets[1:])
    idx = np.repeat(ptr[rows] - offsets[:-1], lengths) + np.arange(offsets[-1])
    block[np.repeat(np.arange(n_states), lengths), col[idx]] = val[idx]
    return block


def _as_flags(value: Any, label: str) -> np.ndarray:
    """A bool array from bools or 0/1 numbers; ``[0, 0, 0, 5]`` is refused, not read as True."""
    arr = np.asarray(value)
    if arr.dtype.kind != "b" and arr.size:
        if arr.dtype.kind not in "iuf":
            raise ModelError(f"{label} must hold booleans (or 0/1), got dtype {arr.dtype}")
        flat = arr.reshape(-1)
        bad = np.flatnonzero((flat != 0) & (flat != 1))
        if len(bad):
            value, at = flat[bad[0]].item(), int(bad[0])
            raise ModelError(f"{label} must hold booleans (or 0/1), got {value!r} at index {at}")
    return np.array(arr, dtype=bool).reshape(-1)


def _as_size(value: Any, label: str) -> int:
    """``value`` as a size >= 1: an int (Python or numpy) or an integral float, never a bool or a
    string (``int("4")`` and ``int(4.5)`` would hide a caller's mistake)."""
    if isinstance(value, (float, np.floating)) and np.isfinite(value) and float(value).is_integer():
        value = int(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ModelError(f"{label} must be an integer >= 1, got {value!r}")
    if value < 1:
        raise ModelError(f"{label} must be an integer >= 1, got {value}")
    return int(value)


#: Names of the arrays of each kind of triples, for error messages.
_TRIPLE_NAMES = {
    "transitions": ("a", "s", "s2", "p"),
    "observations": ("a", "s2", "o", "p"),
    "rewards": ("a", "s", "s2", "r"),
    "rewards (by observation)": ("a", "s", "s2", "o", "r"),
}


def _triples_coo(parts: Any, shape: tuple[int, ...], label: str) -> _Coo:
    """The :class:`_Coo` of ``len(shape)`` 1-D index arrays and one value array.

    Refuses, with one :class:`ModelError` line naming ``label`` and the array, anything that is
    not such a sequence: strings, objects, complex values, 2-D arrays, non-integral float indices.
    Integer arrays pass with one dtype check each (the million-state maps build through here).
    """
    key = "rewards (by observation)" if label == "rewards" and len(shape) == 4 else label
    names = _TRIPLE_NAMES[key]
    listed = ", ".join(names)
    if not isinstance(parts, (tuple, list)):
        raise ModelError(
            f"{label}: expected a tuple of {len(names)} 1-D arrays ({listed}), "
            f"got {type(parts).__name__}"
        )
    if len(parts) != len(names):
        raise ModelError(f"{label}: expected {len(names)} arrays ({listed}), got {len(parts)}")
    arrays = []
    for name, part in zip(names, parts, strict=True):
        try:
            arr = np.asarray(part)
        except (TypeError, ValueError):  # ragged nested lists and the like
            raise ModelError(f"{label}: {name} is not a 1-D array of numbers") from None
        if arr.ndim != 1:
            raise ModelError(f"{label}: {name} must be a 1-D array, got shape {arr.shape}")
        # An empty list becomes float64; only a non-empty array says what its caller meant.
        if arr.size and arr.dtype.kind not in "iuf":
            what = "real numbers" if name == names[-1] else "integer indices"
            raise ModelError(f"{label}: {name} must hold {what}, got dtype {arr.dtype}")
        arrays.append(arr)
    if len({len(p) for p in arrays}) != 1:
        raise ModelError(f"{label}: the coordinate arrays differ in length")
    index = []
    for axis, (name, arr) in enumerate(zip(names, arrays[:-1], strict=False)):
        if arr.dtype.kind == "f":
            # Truncating 1.9 to 1 would move the entry to another state without a word.
            whole = np.isfinite(arr) & (arr == np.trunc(arr))
            if not whole.all():
                raise ModelError(
                    f"{label}: {name} index {arr[~whole][0].item()!r} is not an integer"
                )
            outside = (arr < 0) | (arr >= shape[axis])
            if outside.any():  # before the int64 cast, which would wrap 1e30
                raise ModelError(
                    f"{label}: index {arr[outside][0]:g} on axis {axis} is outside "
                    f"0..{shape[axis] - 1}"
                )
        index.append(np.asarray(arr, dtype=np.int64))
    return _Coo(shape, tuple(index), np.asarray(arrays[-1], dtype=np.float64))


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
        goal: Any = None,
        discount: float = 1.0,
        state_names: Any = None,
        action_names: Any = None,
        observation_names: Any = None,
        places: Any = None,
        name: str = "pomdp",
        layout: GridLayout | None = None,
        designer_landmarks: Any = None,
        card: str = "",
    ) -> None:
        set_ = object.__setattr__
        T = _as_coo(transitions, "transitions")
        if len(T.shape) != 3 or T.shape[1] != T.shape[2]:
            raise ModelError(f"transitions must have shape (A, S, S), got {T.shape}")
        A, S, _ = T.shape
        if A == 0 or S == 0:
            raise ModelError("a POMDP needs at least one state and one action")
        O_ = _as_coo(observations, "observations")
        if len(O_.shape) != 3 or O_.shape[:2] != (A, S) or O_.shape[2] == 0:
            raise ModelError(f"observations must have shape (A={A}, S={S}, O>0), got {O_.shape}")
        n_obs = O_.shape[2]
        R = _as_coo(rewards, "rewards")
        if R.shape not in ((A, S, S), (A, S, S, n_obs)):
            raise ModelError(
                f"rewards must have shape {(A, S, S)} or {(A, S, S, n_obs)}, got {R.shape}"
            )
        if A * S * S * (n_obs if len(R.shape) == 4 else 1) >= _MAX_FLAT_ENTRIES:
            raise ModelError(
                f"a model of {S} states, {A} actions and {n_obs} observations is too large"
            )
        for label, coo in (("transitions", T), ("observations", O_), ("rewards", R)):
            _check_index_range(coo, label)
            if not np.all(np.isfinite(coo.values)):
                raise ModelError(f"{label} contains a non-finite value")
        r_key, r_val = _canonical(_flat_keys(R), R.values)
        if len(r_val) and np.abs(r_val).max() > MAX_ABS_REWARD:
            k = int(np.argmax(np.abs(r_val)))
            where = tuple(int(i) for i in np.unravel_index(int(r_key[k]), R.shape))
            raise ModelError(
                f"rewards{list(where)} = {r_val[k]:g} exceeds the cap MAX_ABS_REWARD="
                f"{MAX_ABS_REWARD:g} in magnitude (sums of such rewards overflow value estimates)"
            )
        # Rows s * A + a, as the kernels read them; the flat key is row * n_cols + column.
        t_key, t_val = _canonical((T.coords[1] * A + T.coords[0]) * S + T.coords[2], T.values)
        o_key, o_val = _canonical(
            (O_.coords[1] * A + O_.coords[0]) * n_obs + O_.coords[2], O_.values
        )
        for label, key, val, n_cols in (
            ("transitions", t_key, t_val, S),
            ("observations", o_key, o_val, n_obs),
        ):
            negative = np.flatnonzero(val < 0)
            if len(negative):
                row, col = key[negative] // n_cols, key[negative] % n_cols
                first = int(np.argmin((row % A) * (S * n_cols) + (row // A) * n_cols + col))
                a, s, c = int(row[first] % A), int(row[first] // A), int(col[first])
                raise ModelError(f"{label}[{a}, {s}, {c}] = {val[negative[first]]} is negative")
        t_ptr, t_col = _csr_from_keys(t_key, S * A, S)
        o_ptr, o_col = _csr_from_keys(o_key, S * A, n_obs)
        for label, ptr, col, val, n_cols in (
            ("transition", t_ptr, t_col, t_val, S),
            ("observation", o_ptr, o_col, o_val, n_obs),
        ):
            if A * S * n_cols <= MAX_DENSE_ENTRIES:
                # numpy's pairwise sum over the dense rows, as models were checked when stored
                # densely: a file whose rows sum to 1 within the tolerance only that way still
                # loads.
                sums = np.stack(
                    [_dense_action_rows(ptr, col, val, A, a, n_cols).sum(axis=1) for a in range(A)]
                )
            else:
                rows = np.repeat(np.arange(S * A, dtype=np.int64), np.diff(ptr))
                sums = np.bincount(rows, weights=val, minlength=S * A).reshape(S, A).T
            bad = np.argwhere(np.abs(sums - 1.0) > PROBABILITY_TOLERANCE)
            if len(bad):
                a, s = bad[0]
                raise ModelError(
                    f"{label} row (action {a}, state {s}) sums to {sums[a, s]:.9g}, expected 1"
                )
        start_in = np.asarray(start)
        if start_in.size and start_in.dtype.kind not in "biuf":
            raise ModelError(f"start must hold real numbers, got dtype {start_in.dtype}")
        start = np.array(start_in, dtype=np.float64).reshape(-1)
        if start.shape != (S,):
            raise ModelError(f"start must have shape ({S},), got {start.shape}")
        if (start < 0).any() or not np.isfinite(start).all():
            raise ModelError("start distribution has a negative or non-finite entry")
        if start.sum() <= 0:
            raise ModelError("start distribution has no start state")
        if abs(start.sum() - 1.0) > PROBABILITY_TOLERANCE:
            raise ModelError(f"start distribution sums to {start.sum():.9g}, expected 1")
        terminal = _as_flags(terminal, "terminal")
        if terminal.shape != (S,):
            raise ModelError(f"terminal must have shape ({S},), got {terminal.shape}")
        goal = terminal.copy() if goal is None else _as_flags(goal, "goal")
        if goal.shape != (S,):
            raise ModelError(f"goal must have shape ({S},), got {goal.shape}")
        if (goal & ~terminal).any():
            s = int(np.argmax(goal & ~terminal))
            raise ModelError(f"goal state {s} is not terminal")
        if terminal[start > 0].all():
            raise ModelError("every start state is terminal")
        if places is None:
            places = np.arange(S, dtype=np.int64)
        else:
            places = np.array(places, dtype=np.int64).reshape(-1)
            if places.shape != (S,) or (places < 0).any():
                raise ModelError(f"places must be ({S},) non-negative integers")
        if not (0.0 <= float(discount) <= 1.0):
            raise ModelError(f"discount must lie in [0, 1], got {discount}")
        if designer_landmarks is not None:
            designer_landmarks = tuple(int(o) for o in designer_landmarks)
            for o in designer_landmarks:
                if not 0 <= o < n_obs:
                    raise ModelError(
                        f"designer landmark {o} is not an observation index (0..{n_obs - 1})"
                    )
        if layout is not None and np.asarray(layout.positions).shape != (S, 2):
            raise ModelError(f"layout positions must have shape ({S}, 2)")
        arrays = (t_ptr, t_col, t_val, o_ptr, o_col, o_val, r_key, r_val, start, terminal, goal)
        for arr in (*arrays, places):
            arr.setflags(write=False)
        set_(self, "n_states", S)
        set_(self, "n_actions", A)
        set_(self, "n_observations", n_obs)
        set_(self, "_t_ptr", t_ptr)
        set_(self, "_t_col", t_col)
        set_(self, "_t_val", t_val)
        set_(self, "_o_ptr", o_ptr)
        set_(self, "_o_col", o_col)
        set_(self, "_o_val", o_val)
        set_(self, "_r_shape", tuple(R.shape))
        set_(self, "_r_key", r_key)
        set_(self, "_r_val", r_val)
        set_(self, "start", start)
        set_(self, "terminal", terminal)
        set_(self, "goal", goal)
        set_(self, "places", places)
        set_(self, "discount", float(discount))
        set_(self, "state_names", _as_names(state_names, S, "s", "state_names"))
        set_(self, "action_names", _as_names(action_names, A, "a", "action_names"))
        set_(
            self,
            "observation_names",
            _as_names(observation_names, n_obs, "o", "observation_names"),
        )
        set_(self, "name", name)
        set_(self, "layout", layout)
        set_(self, "designer_landmarks", designer_landmarks)
        set_(self, "card", card)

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
        S = _as_size(n_states, "n_states")
        A = _as_size(n_actions, "n_actions")
        n_obs = _as_size(n_observations, "n_observations")
        r_shape = (A, S, S, n_obs) if reward_depends_on_observation else (A, S, S)
        if rewards is None:
            empty = np.zeros(0, dtype=np.int64)
            reward_coo = _Coo(r_shape, (empty,) * len(r_shape), np.zeros(0))
        else:
            reward_coo = _triples_coo(rewards, r_shape, "rewards")
        return cls(
            _triples_coo(transitions, (A, S, S), "transitions"),
            _triples_coo(observations, (A, S, n_obs), "observations"),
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
        """R(s, a, s2) (or R(s, a, s2, o) when rewards depend on the observation)."""
        S = self.n_states
        key = (int(a) * S + int(s)) * S + int(s2)
        if self.reward_depends_on_observation:
            key = key * self.n_observations + int(0 if o is None else o)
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
        return self.sparse_transitions[int(a) :: self.n_actions]

    def observation_matrix(self, a: int) -> Any:
        """scipy.sparse CSR (S, O) of action ``a``: entry (s2, o) = O(o | a, s2)."""
        return self.sparse_observations[int(a) :: self.n_actions]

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
        return _dense_action_rows(ptr, col, val, A, a, n_cols)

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
        key = _unique_ints(rows * n_obs + self._o_col)
        ptr, col = _csr_from_keys(key, S, n_obs)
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
        return s[o == int(observation)]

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
        place_obs = _unique_ints(self.places[s] * self.n_observations + o)
        counts = np.bincount(place_obs % self.n_observations, minlength=self.n_observations)
        return np.flatnonzero(counts == 1)

    @cached_property
    def landmark_mask(self) -> np.ndarray:
        """(O,) bool mask of :attr:`landmark_observations`."""
        mask = np.zeros(self.n_observations, dtype=bool)
        mask[self.landmark_observations] = True
        return mask

    @cached_property
    def landmark_states(self) -> np.ndarray:
        """Sorted indices of the states that emit a landmark observation (Table 1 counts these)."""
        s, o = self._emission_pairs
        return _unique_ints(s[self.landmark_mask[o]])

    @cached_property
    def goal_observations(self) -> np.ndarray:
        """Observations emitted by goal states."""
        s, o = self._emission_pairs
        return _unique_ints(o[self.goal[s]])

    @cached_property
    def designer_landmark_mask(self) -> np.ndarray:
        """(O,) bool: the landmarks SarsaLandmark is given (designer set, else ground truth)."""
        if self.designer_landmarks is None:
            return self.landmark_mask.copy()
        mask = np.zeros(self.n_observations, dtype=bool)
        mask[list(self.designer_landmarks)] = True
        return mask

    @cached_property
    def designer_landmark_states(self) -> np.ndarray:
        """Sorted states that emit one of the observations of :attr:`designer_landmark_mask`."""
        s, o = self._emission_pairs
        return _unique_ints(s[self.designer_landmark_mask[o]])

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
        """16 hex digits of SHA-256 over everything that shapes an episode or its scoring.

        Dynamics, rewards, start and episode ends, places, designer landmarks and names: two
        models with the same fingerprint give the same runs. Sweeps fold it into their spec hash,
        so results of an older version of a domain are never mixed with a newer one's.

        Models whose dense arrays fit :data:`MAX_DENSE_ENTRIES` hash those arrays, one action at a
        time (the digest of the former dense storage, so stored sweeps keep their hashes); larger
        models hash their sparse form.
        """
        import hashlib
        import json

        A, S, n_obs = self.n_actions, self.n_states, self.n_observations
        shapes = {"transitions": (A, S, S), "observations": (A, S, n_obs), "rewards": self._r_shape}
        digest = hashlib.sha256()
        if all(int(np.prod(shape, dtype=object)) <= MAX_DENSE_ENTRIES for shape in shapes.values()):
            for kind, shape in shapes.items():
                digest.update(str(shape).encode())
                for a in range(A):
                    digest.update(np.ascontiguousarray(self._dense_block(kind, a)).tobytes())
        else:
            digest.update(b"sparse-v1")
            for kind, shape in shapes.items():
                digest.update(f"{kind}{shape}".encode())
            for array in (self._t_ptr, self._t_col, self._t_val, self._o_ptr, self._o_col,
                          self._o_val, self._r_key, self._r_val):  # fmt: skip
                digest.update(str(array.shape).encode())
                digest.update(np.ascontiguousarray(array).tobytes())
        for array in (self.start, self.terminal, self.goal, self.places):
            digest.update(str(array.shape).encode())
            digest.update(np.ascontiguousarray(array).tobytes())
        names = [self.state_names, self.action_names, self.observation_names]
        extra = {"discount": self.discount, "designer": self.designer_landmarks, "names": names}
        digest.update(json.dumps(extra, sort_keys=True).encode())
        return digest.hexdigest()[:16]

    @cached_property
    def kernel_arrays(self) -> KernelArrays:
        """The model laid out for numba kernels (see :class:`KernelArrays`).

        Raises:
            ModelError: rewards depend on the observation and their dense (A, S, S, O) table,
                which the kernels index, would pass :data:`MAX_DENSE_ENTRIES`.
        """
        A, S, n_obs = self.n_actions, self.n_states, self.n_observations
        trans_ptr, trans_next = self._t_ptr.copy(), self._t_col.copy()
        trans_cum = _row_cumulative(trans_ptr, self._t_val)
        if self.reward_depends_on_observation:
            trans_reward = np.zeros(len(trans_next), dtype=np.float64)
            self._dense_cap("observation-dependent rewards for the kernels", self._r_shape)
            reward_sao = np.ascontiguousarray(self.rewards)
        else:
            rows = np.repeat(np.arange(S * A, dtype=np.int64), np.diff(trans_ptr))
            key = ((rows % A) * S + rows // A) * S + trans_next
            i = np.minimum(np.searchsorted(self._r_key, key), max(len(self._r_key) - 1, 0))
            hit = self._r_key[i] == key if len(self._r_key) else np.zeros(len(key), dtype=bool)
            trans_reward = np.where(hit, self._r_val[i] if len(self._r_key) else 0.0, 0.0)
            trans_reward = trans_reward.astype(np.float64)
            reward_sao = np.zeros((0, 0, 0, 0), dtype=np.float64)
        obs_ptr, obs_id = self._o_ptr.copy(), self._o_col.copy()
        obs_cum = _row_cumulative(obs_ptr, self._o_val)
        start_states = np.flatnonzero(self.start > 0).astype(np.int64)
        start_cum = _row_cumulative(
            np.array([0, len(start_states)], dtype=np.int64), self.start[start_states]
        )
        # The first observation comes from observations[0, s0]: rows s * A + 0 of the O CSR.
        rows0 = np.arange(S, dtype=np.int64) * A
        lengths = obs_ptr[rows0 + 1] - obs_ptr[rows0]
        init_ptr = np.zeros(S + 1, dtype=np.int64)
        np.cumsum(lengths, out=init_ptr[1:])
        idx = np.repeat(obs_ptr[rows0] - init_ptr[:-1], lengths) + np.arange(init_ptr[-1])
        init_id, init_cum = obs_id[idx], obs_cum[idx]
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

    def _coo(self, kind: str) -> _Coo:
        A, S, n_obs = self.n_actions, self.n_states, self.n_observations
        if kind == "rewards":
            *index, values = self.reward_triples()
            return _Coo(self._r_shape, tuple(np.asarray(i, dtype=np.int64) for i in index), values)
        if kind == "transitions":
            a, s, s2, p = self.transition_triples()
            return _Coo((A, S, S), (a, s, s2), p)
        a, s2, o, p = self.observation_triples()
        return _Coo((A, S, n_obs), (a, s2, o), p)

    def replace(self, **changes: Any) -> FinitePOMDP:
        """A copy with some fields changed (validated again); works on the sparse form."""
        fields: dict[str, Any] = {
            name: getattr(self, name)
            for name in (
                "start", "terminal", "goal", "discount", "state_names", "action_names",
                "observation_names", "places", "name", "layout", "designer_landmarks", "card",
            )
        }  # fmt: skip
        for kind in ("transitions", "observations", "rewards"):
            if kind not in changes:
                fields[kind] = self._coo(kind)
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
    states = np.arange(n)
    east, west = np.minimum(states + 1, n - 1), np.maximum(states - 1, 0)
    ones = np.ones(n)
    start = np.zeros(n)
    start[0] = 1.0
    terminal = np.zeros(n, dtype=bool)
    terminal[-1] = True
    return FinitePOMDP.from_triples(
        n, 2, n,
        transitions=(np.repeat([0, 1], n), np.tile(states, 2), np.concatenate([east, west]),
                     np.tile(ones, 2)),
        observations=(np.repeat([0, 1], n), np.tile(states, 2), np.tile(states, 2),
                      np.tile(ones, 2)),
        start=start, terminal=terminal, name=name,
    )  # fmt: skip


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
