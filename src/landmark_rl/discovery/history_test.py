"""A history-independence test of each observation (compiled): is it Markov in the agent's data?

An observation emitted by one place only (a landmark, docs/semantics.md#landmarks) is Markov:
given it and an action, the next observation's distribution is that of the place's successor,
whatever led there, even when readings are noisy. An aliased observation stands for several
places, and the history that led to it (which says, more or less, which place it is) then tends
to change what follows. So for every observation o and action a the test counts, over the
agent's own steps, the contingency table

    N[h, x] = #(steps o_t = o, a_t = a, o_{t+1} = x with history h = (o_{t-1}, a_{t-1})),

with a history of its own for o_0 (``h = O·A``), and computes the G statistic of independence
of the rows h and columns x,

    G(o, a) = 2 (Σ_hx N_hx ln N_hx − Σ_h N_h ln N_h − Σ_x N_x ln N_x + N ln N),

kept up to date per step in O(1): each of its sums of n ln n changes by (n+1) ln(n+1) − n ln n
when a count n goes up by one. The counts live in open-addressing hash tables (integer keys,
linear probing), so memory grows with the distinct (o, a, h, x) seen, not with O²·A².

The observation o is *history-dependent* when some action's table rejects independence:
G(o, a) > χ²_{1−α/A}(df) with df = (rows seen − 1)(columns seen − 1) > 0, the χ² quantile taken
by the Wilson–Hilferty approximation (z = the standard normal's upper α/A quantile, passed in);
α/A is Bonferroni over the A actions. It is a *candidate* (history-independent, with evidence)
when it is not dependent and was left at least ``min_visits`` times (Σ_a N(o, a)).

:func:`history_reference` is the plain-Python version (dicts, the same arithmetic in the same
order); the tests check both give identical counts, statistics and candidates.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_EMPTY = -1
#: An odd 64-bit multiplier (2⁶⁴/φ, as a signed integer) for Fibonacci hashing.
_GOLDEN = 0x9E3779B97F4A7C15 - 2**64


@njit(cache=True)
def _slot(keys, key):
    """Slot of ``key`` in the open-addressing table ``keys`` (its own or the free one to take)."""
    mask = len(keys) - 1
    h = key * _GOLDEN  # wraps: multiplicative hashing; len(keys) is a power of two
    i = (h ^ (h >> 32)) & mask
    while keys[i] != _EMPTY and keys[i] != key:
        i = (i + 1) & mask
    return i


@njit(cache=True)
def _bump(keys, counts, key):
    """Add 1 to the count of ``key``; the count before (0 for a new key)."""
    i = _slot(keys, key)
    if keys[i] == _EMPTY:
        keys[i] = key
    n = counts[i]
    counts[i] = n + 1
    return n


@njit(cache=True)
def _rehash(keys, counts, new_keys, new_counts):
    for i in range(len(keys)):
        if keys[i] != _EMPTY:
            j = _slot(new_keys, keys[i])
            new_keys[j] = keys[i]
            new_counts[j] = counts[i]


@njit(cache=True)
def _delta(n):
    """(n+1) ln(n+1) − n ln n, the change of a sum of n ln n when one count n goes up by one."""
    if n == 0:
        return 0.0
    return (n + 1) * math.log(n + 1) - n * math.log(n)


@njit(cache=True)
def history_episode(
    observations, actions, n_observations, n_actions, cell_keys, cell_counts, row_keys,
    row_counts, column_keys, column_counts, total, sum_cells, sum_rows, sum_columns, n_rows,
    n_columns, action_context=False,
):  # fmt: skip
    """Add one episode's steps to the tables and their G sums (all arrays updated in place).

    ``total``, ``sum_*`` and ``n_rows``/``n_columns`` are (O·A,) arrays indexed ``o·A + a``;
    the three hash tables need room for 3·T more keys (the caller grows them first). With
    ``action_context`` a history is the previous action only (``h = A`` for o_0).

    Returns:
        The number of new keys (cell, row, column) added, for the caller's load accounting.
    """
    histories = n_observations * n_actions + 1
    new = 0
    for t in range(len(actions)):
        o, a, x = observations[t], actions[t], observations[t + 1]
        if action_context:
            h = n_actions if t == 0 else actions[t - 1]
        elif t == 0:
            h = n_observations * n_actions
        else:
            h = observations[t - 1] * n_actions + actions[t - 1]
        table = o * n_actions + a
        n = _bump(cell_keys, cell_counts, (table * histories + h) * n_observations + x)
        sum_cells[table] += _delta(n)
        new += n == 0
        n = _bump(row_keys, row_counts, table * histories + h)
        sum_rows[table] += _delta(n)
        if n == 0:
            n_rows[table] += 1
            new += 1
        n = _bump(column_keys, column_counts, table * n_observations + x)
        sum_columns[table] += _delta(n)
        if n == 0:
            n_columns[table] += 1
            new += 1
        total[table] += 1
    return new


@njit(cache=True)
def history_candidates(
    total, sum_cells, sum_rows, sum_columns, n_rows, n_columns, n_actions, z, min_visits,
    candidate, dependent, statistic,
):  # fmt: skip
    """Fill ``candidate`` and ``dependent`` ((O,) bool) and ``statistic`` ((O·A,) G values)."""
    n_obs = len(candidate)
    for o in range(n_obs):
        visits = 0
        reject = False
        for a in range(n_actions):
            table = o * n_actions + a
            n = total[table]
            visits += n
            g = 0.0
            if n > 0:
                g = 2.0 * (
                    sum_cells[table] - sum_rows[table] - sum_columns[table] + n * math.log(n)
                )
            statistic[table] = g
            df = (n_rows[table] - 1) * (n_columns[table] - 1)
            if df > 0:
                v = 2.0 / (9.0 * df)
                critical = df * (1.0 - v + z * math.sqrt(v)) ** 3  # Wilson–Hilferty
                if g > critical:
                    reject = True
        dependent[o] = reject
        candidate[o] = (not reject) and visits >= min_visits


def history_reference(
    episodes,
    n_observations: int,
    n_actions: int,
    z: float,
    min_visits: int,
    action_context: bool = False,
) -> tuple[dict[tuple[int, ...], int], np.ndarray, np.ndarray, np.ndarray]:
    """Plain-Python version of the test over whole episodes: what the kernels compute.

    Args:
        episodes: (observations, actions) pairs, o_0..o_T and a_0..a_{T-1}.

    Returns:
        (cells, statistic, candidate, dependent): the counts ``{(o, a, h, x): n}``, the (O·A,)
        G values and the (O,) bool candidate and dependent masks.
    """
    cells: dict[tuple[int, ...], int] = {}
    rows: dict[tuple[int, ...], int] = {}
    columns: dict[tuple[int, ...], int] = {}
    size = n_observations * n_actions
    total = [0] * size
    sums = {name: [0.0] * size for name in ("cells", "rows", "columns")}

    def delta(n: int) -> float:
        return 0.0 if n == 0 else (n + 1) * math.log(n + 1) - n * math.log(n)

    for observations, actions in episodes:
        for t in range(len(actions)):
            o, a, x = int(observations[t]), int(actions[t]), int(observations[t + 1])
            if action_context:
                h = n_actions if t == 0 else int(actions[t - 1])
            else:
                h = size if t == 0 else int(observations[t - 1]) * n_actions + int(actions[t - 1])
            table = o * n_actions + a
            triples: tuple[tuple[str, dict[tuple[int, ...], int], tuple[int, ...]], ...] = (
                ("cells", cells, (o, a, h, x)),
                ("rows", rows, (o, a, h)),
                ("columns", columns, (o, a, x)),
            )
            for name, store, key in triples:
                n = store.get(key, 0)
                store[key] = n + 1
                sums[name][table] += delta(n)
            total[table] += 1
    n_rows, n_columns = [0] * size, [0] * size
    for o, a, _ in rows:
        n_rows[o * n_actions + a] += 1
    for o, a, _ in columns:
        n_columns[o * n_actions + a] += 1
    statistic = np.zeros(size)
    candidate = np.zeros(n_observations, dtype=bool)
    dependent = np.zeros(n_observations, dtype=bool)
    for o in range(n_observations):
        visits, reject = 0, False
        for a in range(n_actions):
            table = o * n_actions + a
            n = total[table]
            visits += n
            g = 0.0
            if n > 0:
                s = sums["cells"][table] - sums["rows"][table] - sums["columns"][table]
                g = 2.0 * (s + n * math.log(n))
            statistic[table] = g
            df = (n_rows[table] - 1) * (n_columns[table] - 1)
            if df > 0:
                v = 2.0 / (9.0 * df)
                if g > df * (1.0 - v + z * math.sqrt(v)) ** 3:
                    reject = True
        dependent[o] = reject
        candidate[o] = not reject and visits >= min_visits
    return cells, statistic, candidate, dependent


class HistoryTest:
    """The counts of the test for one run, extended episode by episode (see the module doc).

    Args:
        n_observations, n_actions: O and A of the model.
        alpha: the test's level α (Bonferroni over the A actions: α/A per table).
        min_visits: steps out of an observation needed before it can be a candidate.
        context: the rows' history (``DiscoveryParams.history_context``): the previous
            ``"observation_action"``, the previous ``"action"`` only, or ``"both"``: two tests,
            a concept dependent when either rejects and a candidate when both pass.
    """

    def __init__(
        self,
        n_observations: int,
        n_actions: int,
        alpha: float,
        min_visits: int,
        context: str = "observation_action",
    ):
        from scipy.stats import norm

        self.n_observations, self.n_actions = n_observations, n_actions
        self.z = float(norm.isf(alpha / n_actions))
        self.min_visits = int(min_visits)
        self.action_context = context == "action"
        self._second = (
            HistoryTest(n_observations, n_actions, alpha, min_visits, "action")
            if context == "both"
            else None
        )
        size = n_observations * n_actions
        self.total = np.zeros(size, dtype=np.int64)
        self.sum_cells, self.sum_rows, self.sum_columns = (
            np.zeros(size),
            np.zeros(size),
            np.zeros(size),
        )
        self.n_rows = np.zeros(size, dtype=np.int64)
        self.n_columns = np.zeros(size, dtype=np.int64)
        self._tables = [self._empty(1024) for _ in range(3)]
        self._used = 0  # keys over the three tables (each is kept under half full)
        self.candidate = np.zeros(n_observations, dtype=bool)
        self.dependent = np.zeros(n_observations, dtype=bool)
        self.statistic = np.zeros(size)

    @staticmethod
    def _empty(size: int) -> tuple[np.ndarray, np.ndarray]:
        return np.full(size, _EMPTY, dtype=np.int64), np.zeros(size, dtype=np.int64)

    def add(self, observations: np.ndarray, actions: np.ndarray) -> None:
        """Add one episode (o_0..o_T, a_0..a_{T-1}) and bring the candidates up to date."""
        steps = len(actions)
        smallest = min(len(keys) for keys, _ in self._tables)
        if self._used + 3 * steps > smallest // 2:  # keep every table under half full
            size = smallest
            while self._used + 3 * steps > size // 2:
                size *= 2
            grown = []
            for keys, counts in self._tables:
                if len(keys) < size:
                    new_keys, new_counts = self._empty(size)
                    _rehash(keys, counts, new_keys, new_counts)
                    keys, counts = new_keys, new_counts
                grown.append((keys, counts))
            self._tables = grown
        (ck, cc), (rk, rc), (xk, xc) = self._tables
        self._used += history_episode(
            observations, actions, self.n_observations, self.n_actions, ck, cc, rk, rc, xk, xc,
            self.total, self.sum_cells, self.sum_rows, self.sum_columns, self.n_rows,
            self.n_columns, self.action_context,
        )  # fmt: skip
        history_candidates(
            self.total, self.sum_cells, self.sum_rows, self.sum_columns, self.n_rows,
            self.n_columns, self.n_actions, self.z, self.min_visits, self.candidate,
            self.dependent, self.statistic,
        )  # fmt: skip
        if self._second is not None:
            self._second.add(observations, actions)
            self.candidate &= self._second.candidate
            self.dependent |= self._second.dependent

    def cells(self) -> dict[tuple[int, int, int, int], int]:
        """The counts ``{(o, a, h, x): n}`` (for tests)."""
        keys, counts = self._tables[0]
        histories = self.n_observations * self.n_actions + 1
        out = {}
        for key, n in zip(keys.tolist(), counts.tolist(), strict=True):
            if key == _EMPTY:
                continue
            table, x = divmod(key, self.n_observations)
            table, h = divmod(table, histories)
            o, a = divmod(table, self.n_actions)
            out[o, a, h, x] = n
        return out
