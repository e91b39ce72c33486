"""The aliasing filter's counts kept up to date per episode in compiled code.

:class:`PurityTest` gives exactly what :class:`landmark_rl.discovery.identify.AliasingTest` (the
plain numpy version, kept as the reference) gives: for a concept c, over the *groups* (c, an
action sequence of 1..depth actions taken from c) seen at least ``samples`` times, the smallest
share of the group's most frequent end observation (the purity), and the same over groups of
one action. The reference re-sorts a concept's records whenever it is asked; here every step of
every episode updates the counts at once, and each concept's two minima are kept up to date as
its groups change:

- the groups of a concept form a trie of action sequences: a group's one-action-longer
  successors are a dense row of A ids, so a step walks ``depth`` array reads, no hashing;
- a group seen once has no row (with ``samples`` >= 2 it moves no minimum, nor do its
  successors, all seen once by the same visit): its parent points at the visit in the stored
  episodes, and a second visit makes its row from there, so a step stops at the first group
  it is the first to see (most action sequences of 8 steps are seen once);
- a group remembers the first end observation it saw and how often it saw it; only the other
  end observations (the rare ones where next observations are single-valued) are counted in a
  hash table of (group, observation) pairs;
- a group's share max/total is recomputed after each of its updates (the same float division
  as the reference, so the minima are bit-identical);
- a new or lower share lowers the minimum at once;
- a share that rises from the concept's minimum may have raised the minimum: the concept is
  marked stale and its groups are walked (a linked list per concept) when it is next asked.

In the presets that use the filter a concept whose shares fall below 1 is settled for good and
not asked again, so stale concepts are rarely walked. The concepts asked for the first time in
one round are counted from the stored episodes together, in one pass (:meth:`PurityTest.ask`).

Under the ``"aliased"`` settling with ``samples`` = 2 (the improved preset) the verdict needs no
count at all: a concept fails for good at its first group with two end observations and passes
while some group is seen twice and none has two, so :func:`purity_verdict_episode` keeps the
trie of groups seen twice and each one's first end observation only; exact shares, when asked
(:meth:`PurityTest.shares`), come from a test without settling over the same stored episodes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from landmark_rl.discovery.history_test import _EMPTY, _rehash, _slot

#: Steps the stored episodes have room for at first (doubled as needed).
STORED_STEPS = 2**20
#: ``settle`` of :class:`PurityTest` as the compiled code reads it.
SETTLE_CODES = {None: 0, "noisy": 1, "aliased": 2}
#: Rows of the (3, O) minima of the concepts: purity, single-action purity, lowest score.
VALUE, FIRST, LOWEST = range(3)
#: Rows of the (6, O) flags of the concepts: a purity / a single-action purity exists, the
#: minima are stale, counting stopped at a share below 1, counted, asked about before.
HAS_VALUE, HAS_FIRST, STALE, SETTLED, TRACKED, ASKED = range(6)
#: Columns of a group's row in the node table after its A successors (``A + k``).
TOTAL, MOST, END, END_COUNT, NEXT = range(5)
#: Columns of a row: the A successors and these.
EXTRA_COLUMNS = 5
#: A successor that is none yet; a successor below it, ``-2 - p``: a group seen once, by the
#: visit at stored step p.
NONE = -1


@njit(cache=True)
def _lower(c, share, score, single, minima, flags):
    if not flags[HAS_VALUE, c] or share < minima[VALUE, c]:
        minima[VALUE, c] = share
    if not flags[HAS_VALUE, c] or score < minima[LOWEST, c]:
        minima[LOWEST, c] = score
    flags[HAS_VALUE, c] = True
    if single and (not flags[HAS_FIRST, c] or share < minima[FIRST, c]):
        minima[FIRST, c] = share
        flags[HAS_FIRST, c] = True


@njit(cache=True)
def _new_group(nodes, counters, head, c, j, end, count):
    """A row for a group of c at depth j (j + 1 actions), seen ``count`` times (0 or 1) with
    end observation ``end``; first in c's list (a group of one action: ``j`` = 0)."""
    g = counters[0]
    counters[0] = g + 1
    n_actions = nodes.shape[1] - EXTRA_COLUMNS
    for b in range(n_actions):
        nodes[g, b] = NONE
    nodes[g, n_actions + TOTAL] = count
    nodes[g, n_actions + MOST] = count
    nodes[g, n_actions + END] = end
    nodes[g, n_actions + END_COUNT] = count
    # The list of c's groups (-1 ends it); a group of one action links by -3 - next.
    nodes[g, n_actions + NEXT] = -3 - head[c] if j == 0 else head[c]
    head[c] = g
    return g


@njit(cache=True)
def purity_episode(
    episode_observations, episode_actions, observations, actions, begin, end, only, counters,
    nodes, head, pairs, minima, flags, settings,
):  # fmt: skip
    """Add the (concept, action sequence, end observation) counts of stored steps
    ``begin..end-1`` (of the concepts c with ``only[c]``), storing them first when
    ``episode_observations`` is not empty (o_0..o_T, ``episode_actions`` a_0..a_{T-1}).

    ``observations`` and ``actions`` are the stored episodes one after another, each o_0..o_T
    with a_0..a_{T-1} and a ``-1`` action after its last step (sequences stop there).
    ``counters`` is (groups so far, pairs in the hash table ``pairs``: (2, size) keys and
    counts of (group, end observation) pairs other than a group's first). Row c < O of
    ``nodes`` holds the groups of single actions of concept c (A columns used); row g >= O is
    group g: its A one-action-longer successors (:data:`NONE`: none yet; ``-2 - p``: a group
    seen once, by the visit at stored step p), then its total, the count of its most frequent
    end observation, its first end observation and that one's count, the next group of its
    concept (columns ``A +`` :data:`TOTAL` ...). ``head`` is each concept's first group.
    ``minima`` and ``flags`` are the concepts' (:data:`VALUE` ..., :data:`HAS_VALUE` ...);
    ``lowest`` is the smallest share + ``margin``/√total (:func:`group_score`). ``settings``
    is (depth, samples, margin, early): with ``early`` (the ``"aliased"`` settling) a concept
    stops being counted at its first sampled group with a share below 1 (``only[c]``
    cleared, settled and stale set): its purity is then below 1 for good, whatever follows,
    so the filter's verdict is known. Arrays change in place.

    Returns:
        ``end`` when every step is counted; else the first step not counted, because the node
        table (``depth`` more groups) or the pair table (``depth`` more pairs, under half
        full) has no room: the caller grows them and calls again from there.
    """
    steps = len(episode_observations)
    for k in range(steps):
        observations[begin + k] = episode_observations[k]
    taken = min(len(episode_actions), steps - 1)
    for k in range(taken):
        actions[begin + k] = episode_actions[k]
    for k in range(max(taken, 0), steps):
        actions[begin + k] = -1  # after the last action: sequences stop there
    depth, samples, margin, early = int(settings[0]), int(settings[1]), settings[2], settings[3]
    early = early != 0.0
    n_actions = nodes.shape[1] - EXTRA_COLUMNS
    total_, most_, end_ = n_actions + TOTAL, n_actions + MOST, n_actions + END
    count_ = n_actions + END_COUNT
    n_observations = len(head)
    capacity = nodes.shape[0]
    pair_keys, pair_counts = pairs[0], pairs[1]
    pair_room = len(pair_keys) // 2
    exact = margin == 0.0
    lazy = samples >= 2
    live = 0  # concepts still counted: none left, nothing more to count
    for c in range(len(only)):
        live += only[c]
    t = begin - 1 if live else end
    while True:
        t += 1
        while t < end and not only[observations[t]]:
            t += 1  # (a tight loop: most steps are of concepts not counted)
        if t >= end:
            break
        c = observations[t]
        if counters[0] + depth > capacity or counters[1] + depth > pair_room:
            return t
        parent = c
        for j in range(depth):
            if t + j >= end or actions[t + j] < 0:
                break
            a = actions[t + j]
            x = observations[t + j + 1]
            g = nodes[parent, a]
            if g < NONE:
                # The group seen once, by the visit at p: its row now, as counting that
                # visit would have left it, its successor seen once by p in turn.
                p = -2 - g
                g = _new_group(nodes, counters, head, c, j, observations[p + j + 1], 1)
                if j + 1 < depth and actions[p + j + 1] >= 0:
                    nodes[g, actions[p + j + 1]] = -2 - p
                nodes[parent, a] = g
            elif g == NONE:
                if lazy:
                    # A group seen once changes no minimum (samples >= 2), nor do its
                    # successors, seen once too: the visit's position stands for them all.
                    nodes[parent, a] = -2 - t
                    break
                g = _new_group(nodes, counters, head, c, j, x, 0)
                nodes[parent, a] = g
            parent = g
            # (Element reads, not a row view: a view costs a reference count per group.)
            if nodes[g, end_] == x:
                n = nodes[g, count_] + 1
                nodes[g, count_] = n
            else:
                pair = g * n_observations + x
                i = _slot(pair_keys, pair)
                if pair_keys[i] == _EMPTY:
                    pair_keys[i] = pair
                    counters[1] += 1
                n = pair_counts[i] + 1
                pair_counts[i] = n
            old_total = nodes[g, total_]
            sampled = old_total >= samples
            nodes[g, total_] = old_total + 1
            if exact and sampled and n == old_total + 1:
                # One end observation so far: the share stays 1 (and the score, without a
                # margin), so no minimum of c moves.
                nodes[g, most_] = n
                continue
            most = nodes[g, most_]
            old_share = most / old_total if sampled else -1.0
            old_score = group_score(most, old_total, margin) if sampled else -1.0
            if n > most:
                most = n
                nodes[g, most_] = n
            if early and old_total + 1 >= samples and most < old_total + 1:
                only[c] = False
                flags[SETTLED, c] = flags[STALE, c] = True
                live -= 1
                break
            if old_total + 1 < samples or flags[STALE, c]:
                continue
            share = most / (old_total + 1)
            score = group_score(most, old_total + 1, margin)
            single = j == 0
            # A share (or score) that rises from the concept's minimum may raise the minimum.
            if sampled and (
                (share > old_share and old_share == minima[VALUE, c])
                or (share > old_share and single and old_share == minima[FIRST, c])
                or (score > old_score and old_score == minima[LOWEST, c])
            ):
                flags[STALE, c] = True
                continue
            _lower(c, share, score, single, minima, flags)
        if not live:
            break
    return end


@njit(cache=True)
def purity_verdict_episode(
    episode_observations, episode_actions, observations, actions, begin, end, only, counters,
    nodes, flags, depth,
):  # fmt: skip
    """:func:`purity_episode` for the ``"aliased"`` settling with ``samples`` = 2: what the
    verdict needs only. Under it a concept fails for good at its first group with two end
    observations, and passes while it has a group seen twice and none with two: so a group's
    row (made at its second visit, as in :func:`purity_episode`) holds its A successors and its
    first end observation, nothing is counted, and a visit stops at the first group it is the
    first to see. ``flags[HAS_VALUE, c]``: c has a group seen twice; at a group with a second
    end observation c is settled (``flags[SETTLED, c]``, ``only[c]`` cleared). The node table
    is (rows, A + 1); the return value that of :func:`purity_episode`."""
    steps = len(episode_observations)
    for k in range(steps):
        observations[begin + k] = episode_observations[k]
    taken = min(len(episode_actions), steps - 1)
    for k in range(taken):
        actions[begin + k] = episode_actions[k]
    for k in range(max(taken, 0), steps):
        actions[begin + k] = -1
    end_ = nodes.shape[1] - 1
    capacity = nodes.shape[0]
    live = 0  # concepts still counted: none left, nothing more to count
    for c in range(len(only)):
        live += only[c]
    t = begin - 1 if live else end
    while True:
        t += 1
        while t < end and not only[observations[t]]:
            t += 1
        if t >= end:
            break
        c = observations[t]
        if counters[0] + depth > capacity:
            return t
        parent = c
        for j in range(depth):
            if t + j >= end or actions[t + j] < 0:
                break
            a = actions[t + j]
            g = nodes[parent, a]
            if g == NONE:
                nodes[parent, a] = -2 - t
                break
            if g < NONE:
                p = -2 - g
                g = counters[0]
                counters[0] = g + 1
                for b in range(end_):
                    nodes[g, b] = NONE
                nodes[g, end_] = observations[p + j + 1]
                if j + 1 < depth and actions[p + j + 1] >= 0:
                    nodes[g, actions[p + j + 1]] = -2 - p
                nodes[parent, a] = g
                flags[HAS_VALUE, c] = True
            if nodes[g, end_] != observations[t + j + 1]:
                only[c] = False
                flags[SETTLED, c] = True
                live -= 1
                break
            parent = g
        if not live:
            break
    return end


@njit(cache=True)
def _answer(c, samples, margin, settle, head, nodes, minima, flags):
    """(purity, single-action purity, lowest score) of c: stale minima walked, a settled
    concept (``settle``: :data:`SETTLE_CODES`) no longer counted."""
    if flags[STALE, c]:
        v, f, low, has_v, has_f = purity_walk(c, samples, margin, head, nodes)
        minima[VALUE, c], minima[FIRST, c], minima[LOWEST, c] = v, f, low
        flags[HAS_VALUE, c], flags[HAS_FIRST, c] = has_v, has_f
        flags[STALE, c] = False
    if not flags[HAS_VALUE, c]:
        return 0.0, 0.0, 0.0
    v = minima[VALUE, c]
    f = minima[FIRST, c] if flags[HAS_FIRST, c] else 0.0
    if (settle == 1 and 0.0 < f < 1.0) or (settle == 2 and 0.0 < v < 1.0):
        flags[TRACKED, c] = False
    return v, f, minima[LOWEST, c]


@njit(cache=True)
def purity_answers(concepts, samples, margin, settle, head, nodes, minima, flags, out):
    """:func:`_answer` of each concept into ``out`` (n, 3): what :meth:`PurityTest.shares` and
    :meth:`PurityTest.noisy_purity` give. Every concept must have been asked before (its counts
    built)."""
    for k in range(len(concepts)):
        out[k, 0], out[k, 1], out[k, 2] = _answer(
            concepts[k], samples, margin, settle, head, nodes, minima, flags
        )


@njit(cache=True)
def _verdict(c, value, first, lowest, min_purity, noisy, margin, aliased, noisy_pass):
    """``Identifier._pure`` of c from its answer (``noisy``: NaN for ``None``); settles c in
    ``aliased`` or ``noisy_pass`` as it does."""
    has_noisy = not np.isnan(noisy)
    threshold = min_purity
    if has_noisy and 0.0 < first < 1.0:
        threshold = noisy
        if noisy == 0.0:
            noisy_pass[c] = True
        elif margin > 0:
            value = lowest
    elif has_noisy and first < 1.0:
        threshold = noisy
    if not has_noisy and threshold == 1.0 and 0.0 < value < 1.0:
        aliased[c] = True
    return value >= threshold


@njit(cache=True)
def purity_judge(
    mask, invert, rho, theta, settings, head, nodes, minima, flags, aliased, noisy_pass, impure,
):  # fmt: skip
    """Judge the concepts c with ``mask[c] != invert`` and ρ_c + 1 > ``theta`` by the aliasing
    filter: ``impure[c]`` is True for those that fail, False for every other concept. A verdict
    is what ``Identifier._pure`` answers one concept at a time, settling ``aliased`` and
    ``noisy_pass`` the same way. ``settings`` is (samples, margin, settle code, min_purity,
    noisy_purity: NaN for ``None``), the identifier's.

    Returns:
        (concepts judged that were never asked before, concepts failing). With the first
        nonzero nothing is judged: the caller builds their counts (:meth:`PurityTest.ask`) and
        calls again.
    """
    samples, margin, settle = int(settings[0]), settings[1], int(settings[2])
    min_purity, noisy = settings[3], settings[4]
    n = len(mask)
    unasked = 0
    for c in range(n):
        if (mask[c] != invert) and rho[c] + 1.0 > theta:
            if not flags[ASKED, c] and not aliased[c] and not noisy_pass[c]:
                unasked += 1
    if unasked:
        return unasked, 0
    failing = 0
    for c in range(n):
        impure[c] = False
        if mask[c] == invert or not rho[c] + 1.0 > theta:
            continue
        if aliased[c]:
            passes = False
        elif noisy_pass[c]:
            passes = True
        else:
            v, f, low = _answer(c, samples, margin, settle, head, nodes, minima, flags)
            passes = _verdict(c, v, f, low, min_purity, noisy, margin, aliased, noisy_pass)
        if not passes:
            impure[c] = True
            failing += 1
    return 0, failing


@njit(cache=True)
def purity_verdict_judge(mask, invert, rho, theta, flags, aliased, noisy_pass, impure):
    """:func:`purity_judge` of the counts of :func:`purity_verdict_episode` (the ``"aliased"``
    settling, ``samples`` = 2): a concept's purity is below 1 (settled), 1 (a group seen twice)
    or 0 (none): what ``_verdict`` decides with min_purity = 1 and no noisy_purity."""
    n = len(mask)
    unasked = 0
    for c in range(n):
        if (mask[c] != invert) and rho[c] + 1.0 > theta:
            if not flags[ASKED, c] and not aliased[c] and not noisy_pass[c]:
                unasked += 1
    if unasked:
        return unasked, 0
    failing = 0
    for c in range(n):
        impure[c] = False
        if mask[c] == invert or not rho[c] + 1.0 > theta:
            continue
        if aliased[c]:
            passes = False
        elif noisy_pass[c]:
            passes = True
        else:
            passes = flags[HAS_VALUE, c] and not flags[SETTLED, c]
            if flags[SETTLED, c]:
                aliased[c] = True
                flags[TRACKED, c] = False
        if not passes:
            impure[c] = True
            failing += 1
    return 0, failing


@njit(cache=True)
def group_score(most, total, margin):
    """A group's share of its most frequent end observation plus ``margin``/√total: above
    ``noisy_purity`` unless the share is below it by more than its sampling error."""
    return most / total + margin / np.sqrt(total)


@njit(cache=True)
def purity_walk(c, samples, margin, head, nodes):
    """(purity, single-action purity, lowest score, any sampled, any single sampled) of c."""
    n_actions = nodes.shape[1] - EXTRA_COLUMNS
    value, first, lowest = 0.0, 0.0, 0.0
    has_value, has_first = False, False
    g = head[c]
    while g >= 0:
        total = nodes[g, n_actions + TOTAL]
        link = nodes[g, n_actions + NEXT]
        single = link <= -2
        if total >= samples:
            most = nodes[g, n_actions + MOST]
            share = most / total
            score = group_score(most, total, margin)
            if not has_value or share < value:
                value = share
            if not has_value or score < lowest:
                lowest = score
            has_value = True
            if single and (not has_first or share < first):
                first, has_first = share, True
        g = -3 - link if single else link
    return value, first, lowest, has_value, has_first


def purity_reference(
    episodes, n_actions: int, depth: int, samples: int, margin: float, c: int
) -> tuple[float, float, float]:
    """Plain-Python (purity, single-action purity, lowest score) of concept c over episodes,
    0.0 each without a sampled group (what :class:`PurityTest` computes)."""
    counts: dict[tuple[int, ...], dict[int, int]] = {}
    for observations, actions in episodes:
        for t in range(len(actions)):
            if int(observations[t]) != c:
                continue
            sequence: tuple[int, ...] = ()
            for j in range(min(depth, len(actions) - t)):
                sequence += (int(actions[t + j]),)
                ends = counts.setdefault(sequence, {})
                x = int(observations[t + j + 1])
                ends[x] = ends.get(x, 0) + 1
    shares, singles, scores = [], [], []
    for sequence, ends in counts.items():
        total = sum(ends.values())
        if total < samples:
            continue
        most = max(ends.values())
        shares.append(most / total)
        scores.append(most / total + margin / np.sqrt(total))
        if len(sequence) == 1:
            singles.append(most / total)
    if not shares:
        return (0.0, 0.0, 0.0)
    return (min(shares), min(singles) if singles else 0.0, min(scores))


class PurityTest:
    """Compiled :class:`~landmark_rl.discovery.identify.AliasingTest`: the same ``shares``.

    Episodes are stored as they come (one padded buffer); a concept's counts are built from them
    the first time it is asked about and then extended by every later episode, as the reference
    does. A concept whose answer settles it for the identifier (``settle``) is no longer counted.

    Args:
        n_actions, n_observations: A and O of the model.
        depth: longest action sequence followed from a concept (``DiscoveryParams.purity_depth``).
        samples: visits a sequence needs before its share counts (``purity_samples``).
        margin: the sampling-error margin of :meth:`noisy_purity` (``purity_margin``).
        settle: ``"noisy"``: a concept with a single-action share strictly between 0 and 1 is
            settled (``noisy_purity`` = 0: it passes for good); ``"aliased"``: one with a share
            strictly between 0 and 1 (``min_purity`` = 1 without ``noisy_purity``: it fails for
            good); ``None``: none is. The identifier never asks about a settled concept again.
    """

    def __init__(
        self, n_actions: int, n_observations: int, depth: int, samples: int,
        settle: str | None = None, margin: float = 0.0,
    ) -> None:  # fmt: skip
        self.n_actions, self.n_observations = int(n_actions), int(n_observations)
        self.depth, self.samples = int(depth), int(samples)
        self.settle = settle
        self._settle_code = SETTLE_CODES[settle]
        self.margin = float(margin)
        if self.n_observations >= 2**30 or self.n_actions >= 2**31:
            raise ValueError("purity test: O and A must fit in 32 bits")
        self._early = settle == "aliased"
        self._settings = np.array([self.depth, self.samples, self.margin, float(self._early)])
        # The verdicts alone where they need no counts (see purity_verdict_episode); exact
        # shares, when asked, from a test of its own over the same stored episodes.
        self._light = self._early and self.samples == 2
        self._exact: PurityTest | None = None
        columns = self.n_actions + (1 if self._light else EXTRA_COLUMNS)
        self._pairs = self._table(1024)
        n = self.n_observations
        # Rows 0..O-1: each concept's groups of one action; then the groups. Counts fit in 32
        # bits: a run stores fewer than 2³¹ steps (see purity_episode).
        size = 512
        while size < 2 * n:
            size *= 2
        self._nodes = np.full((size, columns), NONE, dtype=np.int32)
        self.counters = np.array([n, 0], dtype=np.int64)  # (rows used, pairs in the table)
        self._head = np.full(n, -1, dtype=np.int64)
        self._minima = np.zeros((3, n))
        self._flags = np.zeros((6, n), dtype=np.bool_)
        self._settled = self._flags[SETTLED]  # counting stopped at a share below 1
        self._tracked = self._flags[TRACKED]
        self._asked = self._flags[ASKED]
        # Every episode, padded (see purity_episode), one after another: a group seen once
        # is the position of its visit here. 32-bit entries, doubling: few pages to fault in.
        self._observations = np.zeros(STORED_STEPS, dtype=np.int32)
        self._actions = np.zeros(STORED_STEPS, dtype=np.int32)
        self._stored = 0
        self._answers = np.zeros((n, 3))
        self._impure = np.zeros(n, dtype=np.bool_)
        self._no_rho = np.zeros(n)

    @property
    def n_groups(self) -> int:
        """Groups (concept, action sequence) seen at least twice so far (or once, with
        ``samples`` = 1), and those no longer used."""
        return int(self.counters[0]) - self.n_observations

    @classmethod
    def for_params(cls, n_actions: int, n_observations: int, params: Any) -> PurityTest:
        """The test of a ``DiscoveryParams``, settling what ``Identifier._pure`` settles."""
        settle = None
        if params.noisy_purity == 0.0:
            settle = "noisy"  # a single-action share in (0, 1) passes for good
        elif params.noisy_purity is None and params.min_purity == 1.0:
            settle = "aliased"  # a share in (0, 1) fails for good
        return cls(
            n_actions, n_observations, params.purity_depth, params.purity_samples, settle,
            params.purity_margin,
        )  # fmt: skip

    @staticmethod
    def _table(size: int) -> np.ndarray:
        table = np.zeros((2, size), dtype=np.int64)
        table[0] = _EMPTY
        return table

    def _grow(self) -> None:
        """Room for one more step: ``depth`` more groups and pairs (the table under half full)."""
        rows, pairs = int(self.counters[0]), int(self.counters[1])
        size = len(self._nodes)
        if rows + self.depth > size:
            nodes = np.empty((2 * size, self._nodes.shape[1]), dtype=np.int32)
            nodes[:rows] = self._nodes[:rows]  # (a new row is written whole when made)
            self._nodes = nodes
        if pairs + self.depth > self._pairs.shape[1] // 2:
            table = self._table(2 * self._pairs.shape[1])
            _rehash(self._pairs[0], self._pairs[1], table[0], table[1])
            self._pairs = table

    def _count(
        self, begin: int, end: int, only: np.ndarray, early: bool | None = None,
        episode: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:  # fmt: skip
        """Count the stored steps ``begin..end-1`` of the concepts of ``only`` (storing
        ``episode`` there first)."""
        settings = self._settings
        if early is not None and early != self._early:
            settings = settings.copy()
            settings[3] = float(early)
        observations, actions = _NO_STEPS if episode is None else episode
        while begin < end and self._light:
            begin = purity_verdict_episode(
                observations, actions, self._observations, self._actions, begin, end, only,
                self.counters, self._nodes, self._flags, self.depth,
            )  # fmt: skip
            observations, actions = _NO_STEPS
            if begin < end:
                self._grow()
        while begin < end:
            begin = purity_episode(
                observations, actions, self._observations, self._actions, begin, end, only,
                self.counters, self._nodes, self._head, self._pairs, self._minima,
                self._flags, settings,
            )  # fmt: skip
            observations, actions = _NO_STEPS
            if begin < end:
                self._grow()

    def add(self, observations: np.ndarray, actions: np.ndarray) -> None:
        """Store and count one episode: o_0..o_T and a_0..a_{T-1} (int64)."""
        begin = self._stored
        end = begin + len(observations)
        if end > len(self._observations):
            size = 2 * len(self._observations)
            while end > size:
                size *= 2
            for name in ("_observations", "_actions"):
                grown = np.empty(size, dtype=np.int32)
                grown[:begin] = getattr(self, name)[:begin]
                setattr(self, name, grown)
        self._stored = end
        self._count(begin, end, self._tracked, episode=(observations, actions))

    def _count_stored(self, only: np.ndarray, early: bool | None = None) -> None:
        self._count(0, self._stored, only, early)

    def ask(self, concepts: np.ndarray) -> None:
        """Build the counts of the concepts not asked about before, in one pass over the stored
        episodes (each concept's counts are its own: the same as one pass per concept)."""
        new = concepts[~self._asked[concepts]]
        if not len(new):
            return
        self._asked[new] = self._tracked[new] = True
        only = np.zeros(self.n_observations, dtype=np.bool_)
        only[new] = True
        self._count_stored(only)

    def answers(self, concepts: np.ndarray) -> np.ndarray:
        """(n, 3): :meth:`shares` and :meth:`noisy_purity` of each concept (asked first)."""
        concepts = np.asarray(concepts, dtype=np.int64)
        self.ask(concepts)
        if self._light:
            out = self._exact_test().answers(concepts)
            # Settled as the verdict would settle it (no longer counted).
            self._tracked[concepts[(out[:, 0] > 0.0) & (out[:, 0] < 1.0)]] = False
            return out
        for c in concepts[self._settled[concepts]].tolist():
            self._recount(c)  # exact shares, not those where counting stopped
        out = self._answers[: len(concepts)]
        purity_answers(
            concepts, self.samples, self.margin, self._settle_code, self._head, self._nodes,
            self._minima, self._flags, out,
        )  # fmt: skip
        return out

    def impure(
        self, mask: np.ndarray, params: Any, aliased: np.ndarray, noisy_pass: np.ndarray,
        rho: np.ndarray | None = None, invert: bool = False,
    ) -> tuple[np.ndarray, int]:  # fmt: skip
        """(O,) bool of the judged concepts that fail the aliasing filter of ``params`` (a
        ``DiscoveryParams``), and their number. Judged: those of ``mask`` (with ``invert``: those
        outside it) and, given ``rho``, with ρ + 1 > θ only. A verdict is what
        ``Identifier._pure`` answers one concept at a time, settling ``aliased`` and
        ``noisy_pass`` (the identifier's arrays, in place) the same way; the concepts asked for
        the first time are counted together (:meth:`ask`). The array is reused by the next
        call."""
        if rho is None:
            rho, theta = self._no_rho, -math.inf
        else:
            theta = float(params.theta)
        settings = self._judge_settings
        if settings is None or self._judge_params is not params:
            noisy = math.nan if params.noisy_purity is None else float(params.noisy_purity)
            if self._light and (params.min_purity != 1.0 or params.noisy_purity is not None):
                raise ValueError("purity test: the aliased settling judges min_purity = 1 only")
            settings = np.array([
                self.samples, self.margin, self._settle_code, float(params.min_purity), noisy,
            ])  # fmt: skip
            self._judge_settings, self._judge_params = settings, params
        while True:
            if self._light:
                unasked, failing = purity_verdict_judge(
                    mask, invert, rho, theta, self._flags, aliased, noisy_pass, self._impure
                )
            else:
                unasked, failing = purity_judge(
                    mask, invert, rho, theta, settings, self._head, self._nodes, self._minima,
                    self._flags, aliased, noisy_pass, self._impure,
                )  # fmt: skip
            if not unasked:
                return self._impure, int(failing)
            judged = (mask != invert) & (rho + 1.0 > theta)
            self.ask(np.flatnonzero(judged & ~aliased & ~noisy_pass))

    _judge_settings: np.ndarray | None = None
    _judge_params: Any = None

    def _exact_test(self) -> PurityTest:
        """A test without settling over the same stored episodes, counted up to them: the
        exact shares of the concepts asked of it (each counted from its first question on)."""
        if self._exact is None:
            self._exact = PurityTest(
                self.n_actions, self.n_observations, self.depth, self.samples, None, self.margin
            )
        exact = self._exact
        exact._observations, exact._actions = self._observations, self._actions
        exact._count(exact._stored, self._stored, exact._tracked)
        exact._stored = self._stored
        return exact

    def _recount(self, c: int) -> None:
        """Count concept c again from the stored episodes, to the end: its exact shares where
        its counting stopped at the first share below 1 (its old groups are left unused)."""
        self._nodes[c, : self.n_actions] = NONE
        self._head[c] = -1
        for flag in (HAS_VALUE, HAS_FIRST, STALE, SETTLED):
            self._flags[flag, c] = False
        only = np.zeros(self.n_observations, dtype=np.bool_)
        only[c] = True
        self._count_stored(only, early=False)

    def purity(self, c: int) -> float:
        """The smallest share of the most frequent end observation over the action sequences
        from c with enough samples; 0.0 when none has enough samples yet (no evidence)."""
        return self.shares(c)[0]

    def noisy_purity(self, c: int) -> float:
        """The smallest share + ``margin``/√samples over c's sampled sequences (0.0: none);
        call after :meth:`shares` of the same round."""
        if self._light:
            return self._exact_test().noisy_purity(c)
        return float(self._minima[LOWEST, c]) if self._flags[HAS_VALUE, c] else 0.0

    def shares(self, c: int) -> tuple[float, float]:
        """(purity over sequences of 1..depth actions, the same over single actions only)."""
        answer = self.answers(np.array([c], dtype=np.int64))[0]
        return (float(answer[0]), float(answer[1]))


#: No episode to store (:meth:`PurityTest._count` of steps already stored).
_NO_STEPS = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
