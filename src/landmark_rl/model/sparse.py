"""Building and checking the sparse arrays of a model: coordinate entries, CSR rows, inputs.

Everything :class:`~landmark_rl.model.FinitePOMDP` is built from passes through here: dense
arrays, per-action scipy.sparse matrices and coordinate triples become canonical sorted keys,
then CSR rows ``s * A + a``; each input is checked with one :class:`ModelError` line naming the
argument and what was expected.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from landmark_rl.errors import LandmarkRLError

#: Rows of T and O (and the start distribution) must sum to 1 within this tolerance.
PROBABILITY_TOLERANCE = 1e-6
#: Rewards larger than this in magnitude are refused: any run's return (at most ~1e9 steps of it)
#: and the learner's value estimates then stay far below the float64 overflow at 1.8e308.
MAX_ABS_REWARD = 1e100


class ModelError(LandmarkRLError):
    """A FinitePOMDP (or a file describing one) is malformed; the message says what and where."""


#: Largest dense array (in entries, 2²⁴ = 128 MiB of float64) a model builds on demand: the
#: dense properties (:attr:`FinitePOMDP.transitions` and the like), the ``.POMDP`` reader's
#: arrays and observation-dependent rewards for the compiled kernels. Past it a model exists only
#: in its sparse form, and asking for the dense array raises one clear :class:`ModelError`.
MAX_DENSE_ENTRIES = 2**24
#: Largest flat index of a sparse model entry (a, s, s2[, o]); keeps every key within int64.
MAX_FLAT_ENTRIES = 2**62


def as_names(names: Any, count: int, prefix: str, what: str) -> tuple[str, ...]:
    if names is None:
        return tuple(f"{prefix}{i}" for i in range(count))
    names = tuple(str(n) for n in names)
    if len(names) != count:
        raise ModelError(f"{what}: {len(names)} names given for {count} entries")
    if "" in names:
        # A .POMDP file has no way to write an empty name: write_pomdp's file would not read back.
        raise ModelError(f"{what}: name {names.index('')} is empty; expected a non-empty name")
    if len(set(names)) != len(names):
        # The first repeat in order (linear: state names can number millions).
        seen: set[str] = set()
        for dup in names:
            if dup in seen:
                raise ModelError(f"{what}: name {dup!r} is used twice")
            seen.add(dup)
    return names


class Coo(NamedTuple):
    """Coordinate entries of a model array: its shape, one int64 index array per axis, values."""

    shape: tuple[int, ...]
    # Not ``index``: that would shadow tuple.index, which mypy rejects as an incompatible override.
    coords: tuple[np.ndarray, ...]
    values: np.ndarray


def _is_sparse_sequence(value: Any) -> bool:
    from scipy.sparse import issparse

    return isinstance(value, (list, tuple)) and len(value) > 0 and all(issparse(m) for m in value)


def as_coo(value: Any, label: str) -> Coo:
    """The coordinate entries of a dense array, a sequence of per-action scipy.sparse matrices
    or a :class:`Coo` (from :meth:`FinitePOMDP.from_triples`)."""
    if isinstance(value, Coo):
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
        return Coo((len(value), *rows_cols), index, np.concatenate(v_parts))
    try:
        given = np.asarray(value)
        if given.size and given.dtype.kind not in "biufO":
            # Complex values would lose their imaginary part, strings would be parsed as numbers.
            raise TypeError(f"dtype {given.dtype}; expected real numbers")
        arr = np.asarray(given, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ModelError(
            f"{label}: expected an array of probabilities or rewards (dense, per-action "
            f"scipy.sparse, or from_triples), got {type(value).__name__}: {error}"
        ) from None
    index = tuple(np.asarray(i, dtype=np.int64) for i in np.nonzero(arr))
    return Coo(tuple(arr.shape), index, arr[index] if arr.ndim else arr.reshape(-1))


def flat_keys(coo: Coo) -> np.ndarray:
    """Row-major (C order) flat index of every entry of ``coo``."""
    key = np.zeros(len(coo.values), dtype=np.int64)
    for size, idx in zip(coo.shape, coo.coords, strict=True):
        key = key * size + idx
    return key


def canonical(key: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Keys sorted ascending, duplicates summed, exact zeros dropped (negatives are kept)."""
    order = np.argsort(key, kind="stable")
    key, values = key[order], values[order]
    if len(key) > 1 and (key[1:] == key[:-1]).any():
        key, first = np.unique(key, return_index=True)
        values = np.add.reduceat(values, first)
    keep = values != 0
    return key[keep], values[keep]


def unique_ints(values: np.ndarray) -> np.ndarray:
    """Sorted distinct values of an int array (a sort and a mask: faster than ``np.unique``'s
    hashing on millions of keys)."""
    ordered = np.sort(values)
    if len(ordered) < 2:
        return ordered
    keep = np.empty(len(ordered), dtype=bool)
    keep[0] = True
    np.not_equal(ordered[1:], ordered[:-1], out=keep[1:])
    return ordered[keep]


def check_index_range(coo: Coo, label: str) -> None:
    for axis, (size, idx) in enumerate(zip(coo.shape, coo.coords, strict=True)):
        if len(idx) and (idx.min() < 0 or idx.max() >= size):
            bad = int(idx[(idx < 0) | (idx >= size)][0])
            raise ModelError(f"{label}: index {bad} on axis {axis} is outside 0..{size - 1}")


def csr_from_keys(key: np.ndarray, n_rows: int, n_cols: int) -> tuple[np.ndarray, np.ndarray]:
    """(ptr, col) of sorted unique flat keys ``row * n_cols + col``."""
    ptr = np.zeros(n_rows + 1, dtype=np.int64)
    np.cumsum(np.bincount(key // n_cols, minlength=n_rows), out=ptr[1:])
    return ptr, (key % n_cols).astype(np.int64)


def row_cumulative(ptr: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Cumulative probabilities of every CSR row, normalised by the row's total, last = 1.0.

    Rows of equal length are done together: ``np.cumsum`` along an axis adds sequentially, so each
    row gets exactly the bits a per-row ``np.cumsum(row) / total`` gives, whatever the grouping
    (the committed runs' draws depend on these bits).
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


def dense_action_rows(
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


def as_flags(value: Any, label: str) -> np.ndarray:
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


def as_size(value: Any, label: str) -> int:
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


def triples_coo(parts: Any, shape: tuple[int, ...], label: str) -> Coo:
    """The :class:`Coo` of ``len(shape)`` 1-D index arrays and one value array.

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
    return Coo(shape, tuple(index), np.asarray(arrays[-1], dtype=np.float64))


# --------------------------------------------------------- checks of a model's arrays


def model_shape(T: Coo, O_: Coo, R: Coo) -> tuple[int, int, int]:
    """(A, S, O) of transitions, observations and rewards that agree in shape; else ModelError."""
    if len(T.shape) != 3 or T.shape[1] != T.shape[2]:
        raise ModelError(f"transitions must have shape (A, S, S), got {T.shape}")
    A, S, _ = T.shape
    if A == 0 or S == 0:
        raise ModelError("a POMDP needs at least one state and one action")
    if len(O_.shape) != 3 or O_.shape[:2] != (A, S) or O_.shape[2] == 0:
        raise ModelError(f"observations must have shape (A={A}, S={S}, O>0), got {O_.shape}")
    n_obs = O_.shape[2]
    if R.shape not in ((A, S, S), (A, S, S, n_obs)):
        raise ModelError(
            f"rewards must have shape {(A, S, S)} or {(A, S, S, n_obs)}, got {R.shape}"
        )
    if A * S * S * (n_obs if len(R.shape) == 4 else 1) >= MAX_FLAT_ENTRIES:
        raise ModelError(
            f"a model of {S} states, {A} actions and {n_obs} observations is too large"
        )
    for label, coo in (("transitions", T), ("observations", O_), ("rewards", R)):
        check_index_range(coo, label)
        if not np.all(np.isfinite(coo.values)):
            raise ModelError(f"{label} contains a non-finite value")
    return A, S, n_obs


def reward_entries(R: Coo) -> tuple[np.ndarray, np.ndarray]:
    """Sorted row-major flat keys and values of the nonzero rewards, within MAX_ABS_REWARD."""
    r_key, r_val = canonical(flat_keys(R), R.values)
    if len(r_val) and np.abs(r_val).max() > MAX_ABS_REWARD:
        k = int(np.argmax(np.abs(r_val)))
        where = tuple(int(i) for i in np.unravel_index(int(r_key[k]), R.shape))
        raise ModelError(
            f"rewards{list(where)} = {r_val[k]:g} exceeds the cap MAX_ABS_REWARD="
            f"{MAX_ABS_REWARD:g} in magnitude (sums of such rewards overflow value estimates)"
        )
    return r_key, r_val


def row_entries(coo: Coo, n_actions: int) -> tuple[np.ndarray, np.ndarray]:
    """Canonical flat keys ``row * n_cols + column`` of rows ``s * A + a`` (the kernels' order),
    and their values, of an (A, S, n_cols) array."""
    a, s, col = coo.coords
    return canonical((s * n_actions + a) * coo.shape[2] + col, coo.values)


def check_nonnegative(label: str, key: np.ndarray, val: np.ndarray, A: int, S: int, n_cols: int):
    """ModelError naming the first negative entry in (a, s, column) order, if any."""
    negative = np.flatnonzero(val < 0)
    if len(negative):
        row, col = key[negative] // n_cols, key[negative] % n_cols
        first = int(np.argmin((row % A) * (S * n_cols) + (row // A) * n_cols + col))
        a, s, c = int(row[first] % A), int(row[first] // A), int(col[first])
        raise ModelError(f"{label}[{a}, {s}, {c}] = {val[negative[first]]} is negative")


def check_row_sums(
    label: str, ptr: np.ndarray, col: np.ndarray, val: np.ndarray, A: int, n_cols: int
) -> None:
    """ModelError naming the first CSR row (s * A + a) whose probabilities do not sum to 1."""
    S = (len(ptr) - 1) // A
    if A * S * n_cols <= MAX_DENSE_ENTRIES:
        # numpy's pairwise sum over the dense rows: it decides which files load, and a file whose
        # rows sum to 1 within the tolerance only when added this way must keep loading.
        sums = np.stack(
            [dense_action_rows(ptr, col, val, A, a, n_cols).sum(axis=1) for a in range(A)]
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


def as_start(start: Any, S: int) -> np.ndarray:
    """The (S,) float64 start distribution; ModelError unless it is one."""
    start_in = np.asarray(start)
    if start_in.size and start_in.dtype.kind not in "biuf":
        raise ModelError(f"start must hold real numbers, got dtype {start_in.dtype}")
    out = np.array(start_in, dtype=np.float64).reshape(-1)
    if out.shape != (S,):
        raise ModelError(f"start must have shape ({S},), got {out.shape}")
    if (out < 0).any() or not np.isfinite(out).all():
        raise ModelError("start distribution has a negative or non-finite entry")
    if out.sum() <= 0:
        raise ModelError("start distribution has no start state")
    if abs(out.sum() - 1.0) > PROBABILITY_TOLERANCE:
        raise ModelError(f"start distribution sums to {out.sum():.9g}, expected 1")
    return out


def episode_ends(
    terminal: Any, goal: Any, start: np.ndarray, S: int
) -> tuple[np.ndarray, np.ndarray]:
    """(terminal, goal) as (S,) bool arrays; goal defaults to terminal and must lie inside it."""
    terminal = as_flags(terminal, "terminal")
    if terminal.shape != (S,):
        raise ModelError(f"terminal must have shape ({S},), got {terminal.shape}")
    goal = terminal.copy() if goal is None else as_flags(goal, "goal")
    if goal.shape != (S,):
        raise ModelError(f"goal must have shape ({S},), got {goal.shape}")
    if (goal & ~terminal).any():
        s = int(np.argmax(goal & ~terminal))
        raise ModelError(f"goal state {s} is not terminal")
    if terminal[start > 0].all():
        raise ModelError("every start state is terminal")
    return terminal, goal


def as_places(places: Any, S: int) -> np.ndarray:
    """(S,) int64 place of every state; one place per state when ``places`` is None."""
    if places is None:
        return np.arange(S, dtype=np.int64)
    given = np.asarray(places)
    expected = f"places must be ({S},) non-negative integers"
    if given.size and given.dtype.kind not in "iuf":
        raise ModelError(f"{expected}, got dtype {given.dtype}")
    if given.dtype.kind == "f":
        # Truncating 0.5 to 0 would merge states into a place the caller never named.
        flat = given.reshape(-1)
        bad = flat[~(np.isfinite(flat) & (flat == np.trunc(flat)))]
        if len(bad):
            raise ModelError(f"{expected}, got {bad[0].item()!r}")
    out = np.array(given, dtype=np.int64).reshape(-1)
    if out.shape != (S,) or (out < 0).any():
        raise ModelError(expected)
    return out


def as_discount(discount: Any) -> float:
    """The discount as a float in [0, 1]."""
    if isinstance(discount, (bool, np.bool_)) or not isinstance(
        discount, (int, float, np.integer, np.floating)
    ):
        raise ModelError(f"discount must be a number in [0, 1], got {discount!r}")
    if not (0.0 <= float(discount) <= 1.0):
        raise ModelError(f"discount must lie in [0, 1], got {discount}")
    return float(discount)


def as_observation_indices(designer_landmarks: Any, n_obs: int) -> tuple[int, ...] | None:
    """Designer landmark observations as a tuple of indices in 0..O-1 (None stays None)."""
    if designer_landmarks is None:
        return None
    if isinstance(designer_landmarks, (str, bytes)):
        # Iterating "12" would give the landmarks 1 and 2.
        raise ModelError(
            f"designer_landmarks: expected a sequence of observation indices, got "
            f"{designer_landmarks!r}"
        )
    try:
        items = np.asarray(
            designer_landmarks
            if isinstance(designer_landmarks, np.ndarray)
            else list(designer_landmarks)  # a set or a generator too
        ).reshape(-1)
    except (TypeError, ValueError):
        raise ModelError(
            f"designer_landmarks: expected a sequence of observation indices, got "
            f"{designer_landmarks!r}"
        ) from None
    for item in items.tolist() if items.dtype.kind not in "iu" else ():
        # int(0.5) would be 0: a landmark the caller never named.
        if isinstance(item, bool) or not (isinstance(item, float) and item.is_integer()):
            raise ModelError(
                f"designer landmark {item!r} is not an observation index (0..{n_obs - 1})"
            )
    out = tuple(int(o) for o in items)
    for o in out:
        if not 0 <= o < n_obs:
            raise ModelError(f"designer landmark {o} is not an observation index (0..{n_obs - 1})")
    return out
