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

kept up to date per step in O(1): each of its sums of n ln n changes by (n+1) ln(n+1) − n ln n when
a count n goes up by one (each such change computed once per run and remembered). A row (o, a, h)
seen gets a compact id, found by a dense (O·A·H,) index (H = O·A + 1 histories); its cells are a
short linked list (a row has one to a few next observations); the columns (o, a, x) are a dense
(O·A·O,) array. So a step costs a few array reads, and memory grows with the distinct (o, a, h, x)
seen but for the two dense arrays, which are used up to :data:`DENSE_ENTRIES` entries; beyond,
their positions are slots of open-addressing hash tables (integer keys, linear probing).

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
#: Largest key space (positions) counted in dense arrays; larger ones are hashed.
DENSE_ENTRIES = 2**22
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
def _position(keys, key, dense):
    """Where ``key``'s entry is: the key itself in a dense array, else its hash slot (taken)."""
    if dense:
        return key
    i = _slot(keys, key)
    keys[i] = key
    return i


@njit(cache=True)
def _extend(memo, filled, n):
    """Fill ``memo[m]`` = :func:`_delta` (m) from m = ``filled`` up to past n (at least doubling
    what is filled, within ``len(memo)``); the new count of filled entries."""
    end = min(len(memo), max(2 * filled, n + 1))
    for m in range(filled, end):
        memo[m] = _delta(m)
    return end


@njit(cache=True)
def history_episode(
    observations, actions, n_observations, n_actions, action_context, dense, row_keys,
    row_index, column_keys, column_counts, rows, cells, used, memo, tallies, sums, flags,
    statistic, z, min_visits,
):  # fmt: skip
    """Add one episode's steps to the counts and G sums, then bring the verdicts up to date.

    Every array is updated in place. A row (o, a, h) gets a compact id r on its first step
    (``row_index`` at the row's position holds r + 1); ``rows[r]`` = (key, count, first
    cell); its cells are a linked list, ``cells[j]`` = (next observation x, count, next
    cell), since a row has one to a few x. Positions: with ``dense`` the key itself
    (``row_index`` and ``column_counts`` are (O·A·H,) and (O·A·O,) arrays), else a slot of the
    hash tables ``row_keys`` / ``column_keys``. ``tallies`` (O·A, 3) = (steps N, rows seen,
    columns seen) and ``sums`` (O·A, 3) = the Σ n ln n of cells, rows and columns, indexed
    ``o·A + a``; ``flags`` (3, O) = (candidate, dependent, touched); ``statistic`` (O·A,) the
    G values. ``memo[n]`` = (n+1) ln(n+1) − n ln n, filled as counts reach n. ``used`` =
    [rows, cells, hashed keys, memo entries filled, the largest N]; the caller makes room for T
    more rows, cells and keys and sizes ``memo`` past the largest N + T. With
    ``action_context`` a history is the previous action only (``h = A`` for o_0).
    """
    histories = n_actions + 1 if action_context else n_observations * n_actions + 1
    n_rows, n_cells, hashed, filled, most = used[0], used[1], used[2], used[3], used[4]
    for t in range(len(actions)):
        o, a, x = observations[t], actions[t], observations[t + 1]
        if action_context:
            h = n_actions if t == 0 else actions[t - 1]
        elif t == 0:
            h = n_observations * n_actions
        else:
            h = observations[t - 1] * n_actions + actions[t - 1]
        table = o * n_actions + a
        key = table * histories + h
        i = _position(row_keys, key, dense)
        r = row_index[i] - 1
        if r < 0:  # a new row: its count is 0, it has no cells
            r = n_rows
            n_rows += 1
            hashed += not dense
            row_index[i] = r + 1
            rows[r, 0] = key
            rows[r, 1] = 0
            rows[r, 2] = -1
        j = rows[r, 2]
        while j >= 0 and cells[j, 0] != x:
            j = cells[j, 2]
        if j < 0:
            j = n_cells
            n_cells += 1
            cells[j, 0] = x
            cells[j, 1] = 0
            cells[j, 2] = rows[r, 2]
            rows[r, 2] = j
        # Every count here is below the table's N after this step, so below len(memo).
        n = tallies[table, 0]
        tallies[table, 0] = n + 1
        if n >= filled:
            filled = _extend(memo, filled, n)
        most = max(most, n + 1)
        n = cells[j, 1]
        cells[j, 1] = n + 1
        sums[table, 0] += memo[n]
        n = rows[r, 1]
        rows[r, 1] = n + 1
        sums[table, 1] += memo[n]
        if n == 0:
            tallies[table, 1] += 1
        i = _position(column_keys, table * n_observations + x, dense)
        n = column_counts[i]
        column_counts[i] = n + 1
        sums[table, 2] += memo[n]
        if n == 0:
            tallies[table, 2] += 1
            hashed += not dense
        flags[2, o] = True
    used[0], used[1], used[2], used[3], used[4] = n_rows, n_cells, hashed, filled, most
    history_candidates(tallies, sums, n_actions, z, min_visits, flags, statistic)


@njit(cache=True)
def history_candidates(tallies, sums, n_actions, z, min_visits, flags, statistic):
    """Bring the candidate and dependent flags and the G statistics up to date for the
    observations flagged touched (the others' counts did not change), and clear those flags."""
    for o in range(flags.shape[1]):
        if not flags[2, o]:
            continue
        flags[2, o] = False
        visits = 0
        reject = False
        for a in range(n_actions):
            table = o * n_actions + a
            n = tallies[table, 0]
            visits += n
            g = 0.0
            if n > 0:
                g = 2.0 * (sums[table, 0] - sums[table, 1] - sums[table, 2] + n * math.log(n))
            statistic[table] = g
            df = (tallies[table, 1] - 1) * (tallies[table, 2] - 1)
            if df > 0:
                v = 2.0 / (9.0 * df)
                critical = df * (1.0 - v + z * math.sqrt(v)) ** 3  # Wilson–Hilferty
                if g > critical:
                    reject = True
        flags[1, o] = reject
        flags[0, o] = (not reject) and visits >= min_visits


@njit(cache=True)
def history_round(verdicts, seen, rho, landmarks, theta, candidate, ready):
    """The history rule's round of Algorithm 1 up to the filters, on (O,) arrays in place.

    ``candidate`` = the test's candidates (``verdicts``) among the seen concepts; each adds 1 to
    its ρ; ``ready`` = the candidates not yet landmarks with ρ > θ.

    Returns:
        (seen concepts, candidates): the round's counts.
    """
    n_seen = 0
    n_candidates = 0
    for o in range(len(seen)):
        passed = verdicts[o] and seen[o]
        candidate[o] = passed
        n_seen += seen[o]
        if passed:
            n_candidates += 1
            rho[o] += 1.0
        ready[o] = passed and not landmarks[o] and rho[o] > theta
    return n_seen, n_candidates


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
        dense_entries: the largest index arrays kept dense (larger key spaces are hashed;
            the counts are the same either way).
    """

    def __init__(
        self,
        n_observations: int,
        n_actions: int,
        alpha: float,
        min_visits: int,
        context: str = "observation_action",
        dense_entries: int = DENSE_ENTRIES,
    ):
        from scipy.stats import norm

        self.n_observations, self.n_actions = n_observations, n_actions
        self.z = float(norm.isf(alpha / n_actions))
        self.min_visits = int(min_visits)
        self.action_context = context == "action"
        self._second = (
            HistoryTest(n_observations, n_actions, alpha, min_visits, "action", dense_entries)
            if context == "both"
            else None
        )
        size = n_observations * n_actions
        # (o·A + a, 3): one place per table for what a step updates (one cache line).
        self._tallies = np.zeros((size, 3), dtype=np.int64)
        self._sums = np.zeros((size, 3))
        #: (O·A,) views indexed o·A + a: steps N, the sums of n ln n, rows and columns seen.
        self.total, self.n_rows, self.n_columns = self._tallies.T
        self.sum_cells, self.sum_rows, self.sum_columns = self._sums.T
        self._histories = n_actions + 1 if self.action_context else size + 1
        row_space, column_space = size * self._histories, size * n_observations
        self.dense = max(row_space, column_space) <= dense_entries
        if self.dense:  # positions are the keys; np.zeros leaves unused pages untouched
            self._row_keys = self._column_keys = np.zeros(1, dtype=np.int64)
            self._row_index = np.zeros(row_space, dtype=np.int32)
            self._column_counts = np.zeros(column_space, dtype=np.int32)
        else:  # positions are slots of open-addressing tables, each kept under half full
            self._row_keys, self._column_keys = self._free(1024), self._free(1024)
            self._row_index = np.zeros(1024, dtype=np.int32)
            self._column_counts = np.zeros(1024, dtype=np.int32)
        self._rows = np.zeros((256, 3), dtype=np.int64)  # per row id: key, count, first cell
        self._cells = np.zeros((256, 3), dtype=np.int64)  # per cell: x, count, next cell
        # Rows, cells, keys in the hash tables, memo entries filled, the largest table count N.
        self._used = np.zeros(5, dtype=np.int64)
        self._memo = np.zeros(1024)  # (n+1) ln(n+1) − n ln n by n, filled as counts reach n
        self._flags = np.zeros((3, n_observations), dtype=bool)
        self._flags[2] = True  # touched: every verdict is computed on the first episode
        #: (O,) bool views: history-independent with evidence; history-dependent.
        self.candidate, self.dependent = self._flags[0], self._flags[1]
        self.statistic = np.zeros(size)

    @staticmethod
    def _free(size: int) -> np.ndarray:
        return np.full(size, _EMPTY, dtype=np.int64)

    @staticmethod
    def _grown(values: np.ndarray, needed: int) -> np.ndarray:
        """(n, 3) ``values`` in an array of at least ``needed`` rows (doubling; zeros)."""
        size = len(values)
        while needed > size:
            size *= 2
        grown = np.zeros((size, 3), dtype=values.dtype)
        grown[: len(values)] = values
        return grown

    def _make_room(self, steps: int) -> None:
        """Room for ``steps`` more rows, cells and hashed keys, and memo entries past every
        count the episode can reach."""
        rows, cells, hashed, filled, most = self._used.tolist()
        if most + steps >= len(self._memo):
            size = len(self._memo)
            while most + steps >= size:
                size *= 2
            memo = np.zeros(size)
            memo[:filled] = self._memo[:filled]
            self._memo = memo
        if rows + steps > len(self._rows):
            self._rows = self._grown(self._rows, rows + steps)
        if cells + steps > len(self._cells):
            self._cells = self._grown(self._cells, cells + steps)
        if not self.dense and hashed + 2 * steps > len(self._row_keys) // 2:
            size = len(self._row_keys)
            while hashed + 2 * steps > size // 2:
                size *= 2
            keys, index = self._free(size), np.zeros(size, dtype=np.int32)
            _rehash(self._row_keys, self._row_index, keys, index)
            self._row_keys, self._row_index = keys, index
            keys, counts = self._free(size), np.zeros(size, dtype=np.int32)
            _rehash(self._column_keys, self._column_counts, keys, counts)
            self._column_keys, self._column_counts = keys, counts

    def add(self, observations: np.ndarray, actions: np.ndarray) -> None:
        """Add one episode (o_0..o_T, a_0..a_{T-1}) and bring the candidates up to date."""
        self._make_room(len(actions))
        history_episode(
            observations, actions, self.n_observations, self.n_actions, self.action_context,
            self.dense, self._row_keys, self._row_index, self._column_keys, self._column_counts,
            self._rows, self._cells, self._used, self._memo, self._tallies, self._sums,
            self._flags, self.statistic, self.z, self.min_visits,
        )  # fmt: skip
        if self._second is not None:
            self._second.add(observations, actions)
            self.candidate &= self._second.candidate
            self.dependent |= self._second.dependent

    def cells(self) -> dict[tuple[int, int, int, int], int]:
        """The counts ``{(o, a, h, x): n}`` (for tests)."""
        out = {}
        keys, _, heads = self._rows.T.tolist()
        xs, counts, following = self._cells.T.tolist()
        for r in range(int(self._used[0])):
            table, h = divmod(keys[r], self._histories)
            o, a = divmod(table, self.n_actions)
            j = heads[r]
            while j >= 0:
                out[o, a, h, xs[j]] = counts[j]
                j = following[j]
        return out
