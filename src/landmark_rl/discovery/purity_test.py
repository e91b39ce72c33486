"""The aliasing filter's counts kept up to date per episode in compiled code.

:class:`PurityTest` gives exactly what :class:`landmark_rl.discovery.identify.AliasingTest` (the
plain numpy version, kept as the reference) gives: for a concept c, over the *groups* (c, an
action sequence of 1..depth actions taken from c) seen at least ``samples`` times, the smallest
share of the group's most frequent end observation (the purity), and the same over groups of
one action. The reference re-sorts a concept's records whenever it is asked; here every step of
every episode updates the counts at once (two hash look-ups per step and sequence length), and
each concept's two minima are kept up to date as its groups change:

- a group's share max/total is recomputed after each of its updates (the same float division
  as the reference, so the minima are bit-identical);
- a new or lower share lowers the minimum at once;
- a share that rises from the concept's minimum may have raised the minimum: the concept is
  marked stale and its groups are walked (a linked list per concept) when it is next asked.

In the presets that use the filter a concept whose shares fall below 1 is settled for good and
not asked again, so stale concepts are rarely walked.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from landmark_rl.discovery.history_test import _EMPTY, _rehash, _slot


@njit(cache=True)
def _group_id(keys, ids, key, n_groups):
    """Id of group ``key`` in the table (``-1`` with its slot when new): (id, slot)."""
    i = _slot(keys, key)
    if keys[i] == _EMPTY:
        return -1, i
    return ids[i], i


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


@njit(cache=True)
def purity_episode(
    observations, actions, n_actions, n_observations, depth, stride, samples, margin, pair_keys,
    pair_counts, group_keys, group_ids, group_total, group_max, group_next, group_single, head,
    n_groups, value, first, lowest, has_value, has_first, stale, tracked,
):  # fmt: skip
    """Add the (concept, action sequence, end observation) counts of steps (arrays in place).

    ``observations`` and ``actions`` are episodes one after another, each o_0..o_T with
    a_0..a_{T-1} and a ``-1`` action after its last step (sequences stop there); only concepts
    with ``tracked[c]`` are counted. ``n_groups`` is a (1,) array (the groups so far); the group
    arrays and both hash tables need room for ``depth``·T more entries (the caller grows them).
    ``lowest`` is the smallest share + ``margin``/√total (:func:`group_score`).

    Returns:
        The number of new pair keys added, for the caller's load accounting.
    """
    horizon = len(actions)
    new_pairs = 0
    for t in range(horizon):
        c = observations[t]
        if not tracked[c]:
            continue
        code = 0
        for j in range(depth):
            if t + j >= horizon or actions[t + j] < 0:
                break
            code = code * n_actions + actions[t + j]
            x = observations[t + j + 1]
            key = (c * depth + j) * stride + code
            g, slot = _group_id(group_keys, group_ids, key, n_groups[0])
            if g < 0:
                g = n_groups[0]
                n_groups[0] = g + 1
                group_keys[slot] = key
                group_ids[slot] = g
                group_total[g] = 0
                group_max[g] = 0
                group_single[g] = j == 0
                group_next[g] = head[c]
                head[c] = g
            pair = g * n_observations + x
            i = _slot(pair_keys, pair)
            if pair_keys[i] == _EMPTY:
                pair_keys[i] = pair
                new_pairs += 1
            n = pair_counts[i] + 1
            pair_counts[i] = n
            old_total = group_total[g]
            sampled = old_total >= samples
            old_share = group_max[g] / old_total if sampled else -1.0
            old_score = group_score(group_max[g], old_total, margin) if sampled else -1.0
            group_total[g] = old_total + 1
            if n > group_max[g]:
                group_max[g] = n
            if old_total + 1 < samples or stale[c]:
                continue
            share = group_max[g] / (old_total + 1)
            score = group_score(group_max[g], old_total + 1, margin)
            # A share (or score) that rises from the concept's minimum may raise the minimum.
            if sampled and (
                (share > old_share and old_share == value[c])
                or (share > old_share and group_single[g] and old_share == first[c])
                or (score > old_score and old_score == lowest[c])
            ):
                stale[c] = True
                continue
            _lower(c, share, score, group_single[g], value, first, lowest, has_value, has_first)
    return new_pairs


@njit(cache=True)
def group_score(most, total, margin):
    """A group's share of its most frequent end observation plus ``margin``/√total: above
    ``noisy_purity`` unless the share is below it by more than its sampling error."""
    return most / total + margin / np.sqrt(total)


@njit(cache=True)
def purity_walk(c, samples, margin, head, group_next, group_total, group_max, group_single):
    """(purity, single-action purity, lowest score, any sampled, any single sampled) of c."""
    value, first, lowest = 0.0, 0.0, 0.0
    has_value, has_first = False, False
    g = head[c]
    while g >= 0:
        total = group_total[g]
        if total >= samples:
            share = group_max[g] / total
            score = group_score(group_max[g], total, margin)
            if not has_value or share < value:
                value = share
            if not has_value or score < lowest:
                lowest = score
            has_value = True
            if group_single[g] and (not has_first or share < first):
                first, has_first = share, True
        g = group_next[g]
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
        self.margin = float(margin)
        self.stride = self.n_actions**self.depth  # codes of sequences of up to `depth` actions
        if (self.n_observations * self.depth + 1) * self.stride * self.n_observations >= 2**62:
            raise ValueError("purity test: O² · depth · A^depth does not fit in 64-bit keys")
        self._pairs = self._table(1024)
        self._groups = self._table(1024)
        self._n_pairs = 0
        self.n_groups = np.zeros(1, dtype=np.int64)
        self._group_total = np.zeros(512, dtype=np.int64)
        self._group_max = np.zeros(512, dtype=np.int64)
        self._group_next = np.zeros(512, dtype=np.int64)
        self._group_single = np.zeros(512, dtype=np.bool_)
        n = self.n_observations
        self._head = np.full(n, -1, dtype=np.int64)
        self._value, self._first, self._lowest = np.zeros(n), np.zeros(n), np.zeros(n)
        self._has_value = np.zeros(n, dtype=np.bool_)
        self._has_first = np.zeros(n, dtype=np.bool_)
        self._stale = np.zeros(n, dtype=np.bool_)
        self._tracked = np.zeros(n, dtype=np.bool_)
        self._asked = np.zeros(n, dtype=np.bool_)
        self._obs = np.zeros(1024, dtype=np.int64)  # every episode, padded (see purity_episode)
        self._acts = np.zeros(1024, dtype=np.int64)
        self._stored = 0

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

    @staticmethod
    def _grown(table: tuple[np.ndarray, np.ndarray], needed: int) -> tuple[np.ndarray, np.ndarray]:
        keys, values = table
        if needed <= len(keys) // 2:  # keep the table under half full
            return table
        size = len(keys)
        while needed > size // 2:
            size *= 2
        new_keys, new_values = PurityTest._table(size)
        _rehash(keys, values, new_keys, new_values)
        return new_keys, new_values

    def _count(self, obs: np.ndarray, acts: np.ndarray, tracked: np.ndarray) -> None:
        room = self.depth * int(np.count_nonzero(tracked[obs]))  # steps that are counted
        if not room:
            return
        self._pairs = self._grown(self._pairs, self._n_pairs + room)
        groups = int(self.n_groups[0])
        self._groups = self._grown(self._groups, groups + room)
        if groups + room > len(self._group_total):
            size = len(self._group_total)
            while groups + room > size:
                size *= 2
            for name in ("_group_total", "_group_max", "_group_next", "_group_single"):
                old = getattr(self, name)
                grown = np.zeros(size, dtype=old.dtype)
                grown[: len(old)] = old
                setattr(self, name, grown)
        (pk, pc), (gk, gi) = self._pairs, self._groups
        self._n_pairs += purity_episode(
            obs, acts, self.n_actions, self.n_observations, self.depth, self.stride, self.samples,
            self.margin, pk, pc, gk, gi, self._group_total, self._group_max, self._group_next,
            self._group_single, self._head, self.n_groups, self._value, self._first,
            self._lowest, self._has_value, self._has_first, self._stale, tracked,
        )  # fmt: skip

    def add(self, observations: np.ndarray, actions: np.ndarray) -> None:
        """Store and count one episode: o_0..o_T and a_0..a_{T-1}."""
        obs = np.asarray(observations, dtype=np.int64)
        acts = np.full(len(obs), -1, dtype=np.int64)
        acts[: len(actions)] = actions
        end = self._stored + len(obs)
        if end > len(self._obs):
            size = len(self._obs)
            while end > size:
                size *= 2
            for name in ("_obs", "_acts"):
                grown = np.zeros(size, dtype=np.int64)
                grown[: self._stored] = getattr(self, name)[: self._stored]
                setattr(self, name, grown)
        self._obs[self._stored : end] = obs
        self._acts[self._stored : end] = acts
        self._stored = end
        if self._tracked.any():
            self._count(obs, acts, self._tracked)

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
        if not self._asked[c]:
            self._asked[c] = self._tracked[c] = True
            only = np.zeros(self.n_observations, dtype=np.bool_)
            only[c] = True
            self._count(self._obs[: self._stored], self._acts[: self._stored], only)
        if self._stale[c]:
            value, first, lowest, has_value, has_first = purity_walk(
                c, self.samples, self.margin, self._head, self._group_next, self._group_total,
                self._group_max, self._group_single,
            )  # fmt: skip
            self._value[c], self._first[c], self._lowest[c] = value, first, lowest
            self._has_value[c], self._has_first[c] = has_value, has_first
            self._stale[c] = False
        if not self._has_value[c]:
            return (0.0, 0.0)
        value = float(self._value[c])
        first = float(self._first[c]) if self._has_first[c] else 0.0
        if (self.settle == "noisy" and 0.0 < first < 1.0) or (
            self.settle == "aliased" and 0.0 < value < 1.0
        ):
            self._tracked[c] = False
        return (value, first)
