"""Writer for Cassandra's ``.POMDP`` format: a FinitePOMDP as text that reads back exactly.

Numbers are written with ``repr`` (the shortest text that parses to the same double), so
``parse_pomdp(format_pomdp(m))`` reproduces every array bit for bit. What the format cannot say is
kept in comment lines of the form ``# landmark-rl key: value`` that other tools ignore and
:func:`landmark_rl.io.read_pomdp` reads back:

* ``terminal`` / ``goal``: state indices of the terminal and goal masks;
* ``reward-axes``: present when rewards are (A, S, S, O) but do not vary with o;
* ``name``, ``places``, ``designer-landmarks``, ``layout-cells``/``-positions``/``-phase``,
  ``card``;
* ``state-names`` (likewise actions, observations): a JSON list, used instead of an inline list
  when a name is not a valid pomdp-solve identifier (``[A-Za-z][A-Za-z0-9_-]*``, not reserved).

T and O rows are written as single entries when sparse and as full rows otherwise; O uses the
``*`` action when every action observes alike. Rewards are written as a base value
(``R: * : * : * : *``), then per-target-state and per-source-state overrides, then single entries,
relying on "the last specification wins".

Models too large for dense arrays (more than :data:`~landmark_rl.model.MAX_DENSE_ENTRIES`
entries in T, O or R) are written from their sparse form: T and O row by row as above, rewards as
a base of 0 and one line per nonzero reward. landmark-rl's reader cannot read such a file back
(its dense caps refuse it), so :func:`write_pomdp` refuses it, before writing anything, unless it
is asked for a file for other tools (``readable=False``); :func:`format_pomdp` always formats.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from landmark_rl.errors import LandmarkRLError
from landmark_rl.files import write_text_atomically
from landmark_rl.io import reader
from landmark_rl.model import MAX_DENSE_ENTRIES, FinitePOMDP

_IDENT_RE = re.compile(r"[A-Za-z][A-Za-z0-9_-]*")
_RESERVED = frozenset(
    {
        "discount",
        "values",
        "states",
        "actions",
        "observations",
        "T",
        "O",
        "R",
        "uniform",
        "identity",
        "reward",
        "cost",
        "start",
        "include",
        "exclude",
        "reset",
    }
)


def _exact_number(x: float) -> str:
    return repr(float(x))


def _row(values: np.ndarray) -> str:
    return " ".join(map(_exact_number, values.tolist()))


def _names_ok(names: tuple[str, ...]) -> bool:
    return all(_IDENT_RE.fullmatch(n) and n not in _RESERVED for n in names)


def _ints(values: np.ndarray) -> str:
    return " ".join(str(int(v)) for v in np.asarray(values).reshape(-1))


def _declare(lines: list[str], keyword: str, kind: str, names: tuple[str, ...]) -> None:
    if _names_ok(names):
        lines.append(f"{keyword}: {' '.join(names)}")
    else:
        lines.append(f"# landmark-rl {kind}-names: {json.dumps(list(names))}")
        lines.append(f"{keyword}: {len(names)}")


def _probability_rows(lines: list[str], letter: str, a: str, P: np.ndarray, cols: tuple) -> None:
    """Rows of a (rows, cols) stochastic matrix: sparse rows as entries, dense ones in full."""
    row_names, col_names = cols
    width = P.shape[1]
    for i, row in enumerate(P):
        nonzero = np.flatnonzero(row)
        if 4 * len(nonzero) <= width:
            for j in nonzero:
                lines.append(
                    f"{letter}: {a} : {row_names[i]} : {col_names[j]} {_exact_number(row[j])}"
                )
        else:
            lines.append(f"{letter}: {a} : {row_names[i]}")
            lines.append(_row(row))


def _sparse_probability_rows(lines: list[str], letter: str, a: str, P, cols: tuple) -> None:
    """:func:`_probability_rows` of a scipy.sparse CSR matrix, a row at a time."""
    row_names, col_names = cols
    width = P.shape[1]
    for i in range(P.shape[0]):
        lo, hi = int(P.indptr[i]), int(P.indptr[i + 1])
        nonzero, values = P.indices[lo:hi], P.data[lo:hi]
        if 4 * len(nonzero) <= width:
            for j, v in zip(nonzero.tolist(), values.tolist(), strict=True):
                lines.append(f"{letter}: {a} : {row_names[i]} : {col_names[j]} {_exact_number(v)}")
        else:
            row = np.zeros(width)
            row[nonzero] = values
            lines.append(f"{letter}: {a} : {row_names[i]}")
            lines.append(_row(row))


def _sparse_rewards(
    lines: list[str], model: FinitePOMDP, s_ref: list[str], a_ref: list[str], o_ref: list[str]
) -> None:
    lines.append("R: * : * : * : * 0.0")
    *index, values = model.reward_triples()
    for entry in zip(*(i.tolist() for i in index), values.tolist(), strict=True):
        a, s, s2 = entry[0], entry[1], entry[2]
        o = o_ref[entry[3]] if len(index) == 4 else "*"
        lines.append(f"R: {a_ref[a]} : {s_ref[s]} : {s_ref[s2]} : {o} {_exact_number(entry[-1])}")


def _dense_entries(model: FinitePOMDP) -> int:
    """Entries of the model's largest dense array (T, O or R)."""
    A, S, n_obs = model.n_actions, model.n_states, model.n_observations
    return max(A * S * S, A * S * n_obs, int(np.prod(model.reward_shape, dtype=object)))


def _fits_dense(model: FinitePOMDP) -> bool:
    return _dense_entries(model) <= MAX_DENSE_ENTRIES


def _mode(values: np.ndarray) -> float:
    uniq, counts = np.unique(values, return_counts=True)
    return float(uniq[np.argmax(counts)])


def _rewards(
    lines: list[str], model: FinitePOMDP, s_ref: list[str], a_ref: list[str], o_ref: list[str]
) -> None:
    R = model.rewards
    base = _mode(R)
    lines.append(f"R: * : * : * : * {_exact_number(base)}")
    written = np.full(R.shape, base)
    if R.ndim == 3:
        # Whole target columns R[:, :, s2], then whole source blocks R[:, s, :], then entries.
        for s2 in range(R.shape[2]):
            col = R[:, :, s2]
            if (col == col.flat[0]).all() and col.flat[0] != base:
                lines.append(f"R: * : * : {s_ref[s2]} : * {_exact_number(col.flat[0])}")
                written[:, :, s2] = col.flat[0]
        for s in range(R.shape[1]):
            block = R[:, s, :]
            if (block == block.flat[0]).all() and (written[:, s, :] != block).any():
                lines.append(f"R: * : {s_ref[s]} : * : * {_exact_number(block.flat[0])}")
                written[:, s, :] = block.flat[0]
        for a, s, s2 in np.argwhere(written != R):
            lines.append(
                f"R: {a_ref[a]} : {s_ref[s]} : {s_ref[s2]} : * {_exact_number(R[a, s, s2])}"
            )
    else:
        for a, s, s2, o in np.argwhere(written != R):
            lines.append(
                f"R: {a_ref[a]} : {s_ref[s]} : {s_ref[s2]} : {o_ref[o]} "
                f"{_exact_number(R[a, s, s2, o])}"
            )


def _check_model(model: object) -> None:
    if not isinstance(model, FinitePOMDP):
        raise LandmarkRLError(
            "expected a FinitePOMDP to write (landmark_rl.domains.load_domain(name), "
            f"load_map(path) or read_pomdp(path)), got {type(model).__name__}"
        )


def format_pomdp(model: FinitePOMDP) -> str:
    """The model as ``.POMDP`` text (see the module docstring for the encoding).

    Raises:
        LandmarkRLError: ``model`` is not a FinitePOMDP.
    """
    _check_model(model)
    S, A = model.n_states, model.n_actions
    lines = [
        f"# {model.name}: written by landmark-rl ({S} states, {A} actions, "
        f"{model.n_observations} observations)"
    ]
    lines.append(f"# landmark-rl name: {model.name}")
    lines.append(f"# landmark-rl terminal: {_ints(np.flatnonzero(model.terminal))}")
    lines.append(f"# landmark-rl goal: {_ints(np.flatnonzero(model.goal))}")
    if not np.array_equal(model.places, np.arange(S)):
        lines.append(f"# landmark-rl places: {_ints(model.places)}")
    if model.designer_landmarks is not None:
        lines.append(
            f"# landmark-rl designer-landmarks: {_ints(np.array(model.designer_landmarks))}"
        )
    if model.layout is not None:
        lines.append(f"# landmark-rl layout-cells: {json.dumps(list(model.layout.cells))}")
        lines.append(f"# landmark-rl layout-positions: {_ints(model.layout.positions)}")
        if model.layout.phase is not None:
            lines.append(f"# landmark-rl layout-phase: {_ints(model.layout.phase)}")
    dense = _fits_dense(model)
    if (
        dense
        and model.reward_depends_on_observation
        and (model.rewards == model.rewards[..., :1]).all()
    ):
        lines.append("# landmark-rl reward-axes: a s s' o")  # else read back as (A, S, S)
    if model.card:
        lines.append(f"# landmark-rl card: {json.dumps(model.card)}")
    lines.append(f"discount: {_exact_number(model.discount)}")
    lines.append("values: reward")
    names = {}
    for keyword, kind, attr in (
        ("states", "state", "state_names"),
        ("actions", "action", "action_names"),
        ("observations", "observation", "observation_names"),
    ):
        own = getattr(model, attr)
        _declare(lines, keyword, kind, own)
        names[kind] = list(own) if _names_ok(own) else [str(j) for j in range(len(own))]
    s_ref, a_ref, o_ref = names["state"], names["action"], names["observation"]
    starts = np.flatnonzero(model.start)
    if len(starts) == 1 and model.start[starts[0]] == 1.0 and _names_ok(model.state_names):
        lines.append(f"start: {s_ref[starts[0]]}")
    else:
        lines.append("start:")
        lines.append(_row(model.start))
    if not dense:
        for a in range(A):
            _sparse_probability_rows(
                lines, "T", a_ref[a], model.transition_matrix(a), (s_ref, s_ref)
            )
        for a in range(A):
            _sparse_probability_rows(
                lines, "O", a_ref[a], model.observation_matrix(a), (s_ref, o_ref)
            )
        _sparse_rewards(lines, model, s_ref, a_ref, o_ref)
        return "\n".join(lines) + "\n"
    for a in range(A):
        if np.array_equal(model.transitions[a], np.eye(S)):
            lines.append(f"T: {a_ref[a]}")
            lines.append("identity")
        else:
            _probability_rows(lines, "T", a_ref[a], model.transitions[a], (s_ref, s_ref))
    O_ = model.observations
    if all(np.array_equal(O_[0], O_[a]) for a in range(1, A)):
        _probability_rows(lines, "O", "*", O_[0], (s_ref, o_ref))
    else:
        for a in range(A):
            _probability_rows(lines, "O", a_ref[a], O_[a], (s_ref, o_ref))
    _rewards(lines, model, s_ref, a_ref, o_ref)
    return "\n".join(lines) + "\n"


def check_readable(model: FinitePOMDP) -> None:
    """Refuse, with one line naming the reader's cap, a model :func:`~landmark_rl.io.read_pomdp`
    could not read back: a count past ``MAX_COUNT`` or an array past ``MAX_DENSE_ENTRIES``.

    Cheap (sizes only): it runs before the model is formatted, which takes minutes and gigabytes
    for the million-state maps. The file-size cap can only be checked on the text (see
    :func:`write_pomdp`).

    Raises:
        LandmarkRLError: the model is past one of the reader's caps.
    """
    A, S, n_obs = model.n_actions, model.n_states, model.n_observations
    where = f"{model.name}: {S} states, {A} actions, {n_obs} observations"
    for kind, count in (("states", S), ("actions", A), ("observations", n_obs)):
        if count > reader.MAX_COUNT:
            raise LandmarkRLError(
                f"{where}: landmark-rl could not read the .POMDP file back ({count} {kind}, more "
                f"than the reader's cap MAX_COUNT={reader.MAX_COUNT}); not written"
            )
    entries = _dense_entries(model)
    if entries > reader.MAX_DENSE_ENTRIES:
        raise LandmarkRLError(
            f"{where}: landmark-rl could not read the .POMDP file back (its arrays need "
            f"{entries} entries, more than the reader's cap MAX_DENSE_ENTRIES="
            f"{reader.MAX_DENSE_ENTRIES}); not written"
        )


def write_pomdp(model: FinitePOMDP, path: str | Path, *, readable: bool = True) -> Path:
    """Write ``model`` to ``path`` as a ``.POMDP`` file; returns the path.

    Args:
        model: the model.
        path: the file to write (replaced atomically).
        readable: refuse, before anything is written, a model or a file that landmark-rl's
            reader refuses (:func:`check_readable`, and text past ``MAX_FILE_BYTES``). ``False``
            writes such models too, from their sparse form, for other tools.

    Raises:
        LandmarkRLError: ``readable`` and the file could not be read back.
    """
    _check_model(model)
    path = Path(path)
    if readable:
        check_readable(model)
    text = format_pomdp(model)
    if readable:
        size = len(text.encode("utf-8"))
        if size > reader.MAX_FILE_BYTES:
            raise LandmarkRLError(
                f"{model.name}: the .POMDP text has {size} bytes, more than the reader's cap "
                f"MAX_FILE_BYTES={reader.MAX_FILE_BYTES}; not written to {path}"
            )
    return write_text_atomically(path, text)
