"""Landmark order: a precedence graph over landmarks and the shaping potential it gives.

From every successful episode, the landmarks in the order they are first reached. Two counts are
kept: ``precedence[i, j]``, the successful episodes in which landmark slot ``i`` was first
reached before slot ``j``, and each slot's positions ``(k + 1) / n`` (k-th of the episode's n
distinct landmarks, from 0). The potential of slot ``l`` is its mean position times a scale,
Φ(l) = scale · mean position (0 for "no landmark yet" and for a landmark never met in a
successful episode), used for potential-based shaping F = γΦ(next) − Φ(current) (Ng, Harada &
Russell 1999; docs/semantics.md#beyond-trace-cutting).
"""

from __future__ import annotations

import numpy as np


class LandmarkOrder:
    """Counts of the order in which landmark slots are reached in successful episodes.

    Args:
        n_slots: slots, including slot 0 ("no landmark"); grows with :meth:`grow`.
    """

    def __init__(self, n_slots: int) -> None:
        self.precedence = np.zeros((n_slots, n_slots), dtype=np.int64)
        self.position_sum = np.zeros(n_slots, dtype=np.float64)
        self.position_count = np.zeros(n_slots, dtype=np.int64)
        self.episodes = 0

    @property
    def n_slots(self) -> int:
        return int(self.position_sum.shape[0])

    def grow(self, n_slots: int) -> None:
        """Make room for ``n_slots`` slots (new slots start with no counts)."""
        extra = n_slots - self.n_slots
        if extra <= 0:
            return
        self.precedence = np.pad(self.precedence, ((0, extra), (0, extra)))
        self.position_sum = np.pad(self.position_sum, (0, extra))
        self.position_count = np.pad(self.position_count, (0, extra))

    def observe(self, slots_in_order: list[int]) -> None:
        """One successful episode: the slots of its landmark observations, in the order seen
        (repeats allowed; only each slot's first visit counts)."""
        first: list[int] = []
        for slot in slots_in_order:
            if slot > 0 and slot not in first:
                first.append(slot)
        self.episodes += 1
        n = len(first)
        for k, slot in enumerate(first):
            self.position_sum[slot] += (k + 1) / n
            self.position_count[slot] += 1
            for later in first[k + 1 :]:
                self.precedence[slot, later] += 1

    def potential(self, scale: float) -> np.ndarray:
        """Φ per slot: ``scale`` times the slot's mean position (0 where it has none)."""
        phi = np.zeros(self.n_slots, dtype=np.float64)
        seen = self.position_count > 0
        phi[seen] = scale * (self.position_sum[seen] / self.position_count[seen])
        phi[0] = 0.0
        return phi
