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
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from landmark_rl.discovery.history_test import _EMPTY, _rehash, _slot

#: Steps of one chunk of the stored episodes (a longer episode gets a chunk of its own).
CHUNK_STEPS = 2**16
#: ``settle`` of :class:`PurityTest` as the compiled code reads it.
SETTLE_CODES = {None: 0, "noisy": 1, "aliased": 2}


@njit(cache=True)
def _lower(c, share, score, single, value, first, lowest, has_value, has_first):
    if not has_value[c] or share < value[c]:
        value[c] = share
    if not has_value[c] or score < lowest[c]:
        lowest[c] = score
    has_value[c] = True
    if single and (not has_first[c] or share < first[c]):
        first[c] = share
        has_first[c] = True


#: Columns of a group's row in the node table after its A successors (``A + k``).
TOTAL, MOST, END, END_COUNT, NEXT, SINGLE = range(6)


@njit(cache=True)
def purity_episode(
    observations, actions, begin, end, tracked, n_observations, depth, samples, margin, counters,
    root, nodes, head, pair_keys, pair_counts, value, first, lowest, has_value, has_first, stale,
    early, settled,
):  # fmt: skip
    """Add the (concept, action sequence, end observation) counts of steps ``begin..end-1``.

    ``observations`` and ``actions`` are episodes one after another, each o_0..o_T with
    a_0..a_{T-1} and a ``-1`` action after its last step (sequences stop there); only concepts
    with ``tracked[c]`` are counted. ``counters`` is (groups so far, pairs in the hash table).
    ``root`` (O, A) holds the groups of single actions; row g of ``nodes`` (groups, A + 6) is
    group g: its A one-action-longer successors (``-1``: none yet), then its total, the count
    of its most frequent end observation, its first end observation and that one's count, the
    next group of its concept and whether it is a single action (columns ``A +`` :data:`TOTAL`
    ...). One row is one or two cache lines: a step reads ``depth`` rows. ``lowest`` is the
    smallest share + ``margin``/√total (:func:`group_score`). With ``early`` (the ``"aliased"``
    settling) a concept stops being counted at its first sampled group with a share below 1
    (``tracked[c]`` cleared, ``settled[c]`` and ``stale[c]`` set): its purity is then below 1
    for good, whatever follows, so the filter's verdict is known. Arrays change in place.

    Returns:
        ``end`` when every step is counted; else the first step not counted, because the node
        table (``depth`` more groups) or the pair table (``depth`` more pairs, under half
        full) has no room: the caller grows them and calls again from there.
    """
    n_actions = root.shape[1]
    total_, most_, end_ = n_actions + TOTAL, n_actions + MOST, n_actions + END
    count_, next_, single_ = n_actions + END_COUNT, n_actions + NEXT, n_actions + SINGLE
    capacity = nodes.shape[0]
    pair_room = len(pair_keys) // 2
    exact = margin == 0.0
    for t in range(begin, end):
        c = observations[t]
        if not tracked[c]:
            continue
        if counters[0] + depth > capacity or counters[1] + depth > pair_room:
            return t
        g = -1
        for j in range(depth):
            if t + j >= end or actions[t + j] < 0:
                break
            a = actions[t + j]
            x = observations[t + j + 1]
            successor = root[c, a] if j == 0 else nodes[g, a]
            if successor < 0:
                successor = counters[0]
                counters[0] = successor + 1
                if j == 0:
                    root[c, a] = successor
                else:
                    nodes[g, a] = successor
                for b in range(n_actions):
                    nodes[successor, b] = -1
                nodes[successor, total_] = 0
                nodes[successor, most_] = 0
                nodes[successor, end_] = x
                nodes[successor, count_] = 0
                nodes[successor, next_] = head[c]
                nodes[successor, single_] = j == 0
                head[c] = successor
            g = successor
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
                tracked[c] = False
                settled[c] = stale[c] = True
                break
            if old_total + 1 < samples or stale[c]:
                continue
            share = most / (old_total + 1)
            score = group_score(most, old_total + 1, margin)
            single = nodes[g, single_] != 0
            # A share (or score) that rises from the concept's minimum may raise the minimum.
            if sampled and (
                (share > old_share and old_share == value[c])
                or (share > old_share and single and old_share == first[c])
                or (score > old_score and old_score == lowest[c])
            ):
                stale[c] = True
                continue
            _lower(c, share, score, single, value, first, lowest, has_value, has_first)
    return end


@njit(cache=True)
def _answer(c, samples, margin, settle, head, nodes, minima, flags):
    """(purity, single-action purity, lowest score) of c: stale minima walked, a settled
    concept (``settle``: :data:`SETTLE_CODES`) no longer tracked. ``minima`` is (value, first,
    lowest), ``flags`` (has_value, has_first, stale, tracked)."""
    value, first, lowest = minima
    has_value, has_first, stale, tracked = flags
    if stale[c]:
        v, f, low, has_v, has_f = purity_walk(c, samples, margin, head, nodes, nodes.shape[1] - 6)
        value[c], first[c], lowest[c], has_value[c], has_first[c] = v, f, low, has_v, has_f
        stale[c] = False
    if not has_value[c]:
        return 0.0, 0.0, 0.0
    v = value[c]
    f = first[c] if has_first[c] else 0.0
    if (settle == 1 and 0.0 < f < 1.0) or (settle == 2 and 0.0 < v < 1.0):
        tracked[c] = False
    return v, f, lowest[c]


@njit(cache=True)
def purity_answers(
    concepts, samples, margin, settle, head, nodes, value, first, lowest, has_value, has_first,
    stale, tracked, out,
):  # fmt: skip
    """:func:`_answer` of each concept into ``out`` (n, 3): what :meth:`PurityTest.shares` and
    :meth:`PurityTest.noisy_purity` give. Every concept must have been asked before (its counts
    built)."""
    for k in range(len(concepts)):
        out[k, 0], out[k, 1], out[k, 2] = _answer(
            concepts[k], samples, margin, settle, head, nodes, (value, first, lowest),
            (has_value, has_first, stale, tracked),
        )  # fmt: skip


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
    mask, invert, rho, theta, samples, margin, settle, head, nodes, value, first, lowest,
    has_value, has_first, stale, tracked, asked, min_purity, noisy, aliased, noisy_pass, impure,
):  # fmt: skip
    """Judge the concepts c with ``mask[c] != invert`` and ρ_c + 1 > ``theta`` by the aliasing
    filter: ``impure[c]`` is True for those that fail, False for every other concept. A verdict
    is what ``Identifier._pure`` answers one concept at a time, settling ``aliased`` and
    ``noisy_pass`` the same way (``noisy``: ``noisy_purity``, NaN for ``None``; ``min_purity``,
    ``margin``: the identifier's).

    Returns:
        (concepts judged that were never asked before, concepts failing). With the first
        nonzero nothing is judged: the caller builds their counts (:meth:`PurityTest.ask`) and
        calls again.
    """
    n = len(mask)
    unasked = 0
    for c in range(n):
        if (mask[c] != invert) and rho[c] + 1.0 > theta:
            if not asked[c] and not aliased[c] and not noisy_pass[c]:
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
            v, f, low = _answer(
                c, samples, margin, settle, head, nodes, (value, first, lowest),
                (has_value, has_first, stale, tracked),
            )  # fmt: skip
            passes = _verdict(c, v, f, low, min_purity, noisy, margin, aliased, noisy_pass)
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
def purity_walk(c, samples, margin, head, nodes, n_actions):
    """(purity, single-action purity, lowest score, any sampled, any single sampled) of c."""
    value, first, lowest = 0.0, 0.0, 0.0
    has_value, has_first = False, False
    g = head[c]
    while g >= 0:
        total = nodes[g, n_actions + TOTAL]
        if total >= samples:
            most = nodes[g, n_actions + MOST]
            share = most / total
            score = group_score(most, total, margin)
            if not has_value or share < value:
                value = share
            if not has_value or score < lowest:
                lowest = score
            has_value = True
            if nodes[g, n_actions + SINGLE] != 0 and (not has_first or share < first):
                first, has_first = share, True
        g = nodes[g, n_actions + NEXT]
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
        if self.n_observations >= 2**31 or self.n_actions >= 2**31:
            raise ValueError("purity test: O and A must fit in 32 bits")
        self._pair_keys, self._pair_counts = self._table(1024)
        self.counters = np.zeros(2, dtype=np.int64)  # (groups, pairs in the table)
        n, size = self.n_observations, 512
        self._root = np.full((n, self.n_actions), -1, dtype=np.int32)
        # Counts fit in 32 bits: a run stores fewer than 2³¹ steps (see purity_episode).
        self._nodes = np.zeros((size, self.n_actions + 6), dtype=np.int32)
        self._head = np.full(n, -1, dtype=np.int64)
        self._value, self._first, self._lowest = np.zeros(n), np.zeros(n), np.zeros(n)
        self._has_value = np.zeros(n, dtype=np.bool_)
        self._has_first = np.zeros(n, dtype=np.bool_)
        self._stale = np.zeros(n, dtype=np.bool_)
        self._settled = np.zeros(n, dtype=np.bool_)  # counting stopped at a share below 1
        self._early = settle == "aliased"
        self._tracked = np.zeros(n, dtype=np.bool_)
        self._asked = np.zeros(n, dtype=np.bool_)
        # Every episode, padded (see purity_episode), in chunks of whole episodes: growing
        # never copies (fresh memory costs a page fault per page written: 32-bit entries).
        self._chunks: list[tuple[np.ndarray, np.ndarray]] = []
        self._used: list[int] = []  # steps used of each chunk
        self._stored = 0
        self._answers = np.zeros((n, 3))
        self._impure = np.zeros(n, dtype=np.bool_)
        self._no_rho = np.zeros(n)

    @property
    def n_groups(self) -> int:
        """Groups (concept, action sequence) counted so far."""
        return int(self.counters[0])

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
    def _table(size: int) -> tuple[np.ndarray, np.ndarray]:
        return np.full(size, _EMPTY, dtype=np.int64), np.zeros(size, dtype=np.int64)

    def _grow(self) -> None:
        """Room for one more step: ``depth`` more groups and pairs (the table under half full)."""
        groups, pairs = int(self.counters[0]), int(self.counters[1])
        size = len(self._nodes)
        if groups + self.depth > size:
            nodes = np.zeros((2 * size, self.n_actions + 6), dtype=np.int32)
            nodes[:size] = self._nodes
            self._nodes = nodes
        if pairs + self.depth > len(self._pair_keys) // 2:
            keys, counts = self._table(2 * len(self._pair_keys))
            _rehash(self._pair_keys, self._pair_counts, keys, counts)
            self._pair_keys, self._pair_counts = keys, counts

    def _count(
        self, chunk: tuple[np.ndarray, np.ndarray], begin: int, end: int, tracked: np.ndarray,
        early: bool | None = None,
    ) -> None:  # fmt: skip
        """Count the steps ``begin..end-1`` of a stored chunk of the ``tracked`` concepts."""
        early = self._early if early is None else early
        while begin < end:
            begin = purity_episode(
                chunk[0], chunk[1], begin, end, tracked, self.n_observations, self.depth,
                self.samples, self.margin, self.counters, self._root, self._nodes, self._head,
                self._pair_keys, self._pair_counts, self._value, self._first, self._lowest,
                self._has_value, self._has_first, self._stale, early, self._settled,
            )  # fmt: skip
            if begin < end:
                self._grow()

    def add(self, observations: np.ndarray, actions: np.ndarray) -> None:
        """Store and count one episode: o_0..o_T and a_0..a_{T-1}."""
        steps = len(observations)
        if not self._chunks or self._used[-1] + steps > len(self._chunks[-1][0]):
            size = max(CHUNK_STEPS, steps)
            self._chunks.append((np.zeros(size, np.int32), np.zeros(size, np.int32)))
            self._used.append(0)
        chunk = self._chunks[-1]
        begin, end = self._used[-1], self._used[-1] + steps
        chunk[0][begin:end] = observations
        chunk[1][begin:end] = -1  # after the last action: sequences stop there
        chunk[1][begin : begin + len(actions)] = actions
        self._used[-1] = end
        self._stored += steps
        self._count(chunk, begin, end, self._tracked)

    def _count_stored(self, only: np.ndarray, early: bool | None = None) -> None:
        for chunk, end in zip(self._chunks, self._used, strict=True):
            self._count(chunk, 0, end, only, early)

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
        for c in concepts[self._settled[concepts]].tolist():
            self._recount(c)  # exact shares, not those where counting stopped
        out = self._answers[: len(concepts)]
        purity_answers(
            concepts, self.samples, self.margin, self._settle_code, self._head, self._nodes,
            self._value, self._first, self._lowest, self._has_value, self._has_first,
            self._stale, self._tracked, out,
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
        noisy = math.nan if params.noisy_purity is None else float(params.noisy_purity)
        while True:
            unasked, failing = purity_judge(
                mask, invert, rho, theta, self.samples, self.margin, self._settle_code,
                self._head, self._nodes, self._value, self._first, self._lowest,
                self._has_value, self._has_first, self._stale, self._tracked, self._asked,
                float(params.min_purity), noisy, aliased, noisy_pass, self._impure,
            )  # fmt: skip
            if not unasked:
                return self._impure, int(failing)
            judged = (mask != invert) & (rho + 1.0 > theta)
            self.ask(np.flatnonzero(judged & ~aliased & ~noisy_pass))

    def _recount(self, c: int) -> None:
        """Count concept c again from the stored episodes, to the end: its exact shares where
        its counting stopped at the first share below 1 (its old groups are left unused)."""
        self._root[c] = -1
        self._head[c] = -1
        self._has_value[c] = self._has_first[c] = self._stale[c] = self._settled[c] = False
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
        return float(self._lowest[c]) if self._has_value[c] else 0.0

    def shares(self, c: int) -> tuple[float, float]:
        """(purity over sequences of 1..depth actions, the same over single actions only)."""
        answer = self.answers(np.array([c], dtype=np.int64))[0]
        return (float(answer[0]), float(answer[1]))
