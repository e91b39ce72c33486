"""Bags of observations and their diverse density (eq. 7–9), in log space.

A bag is the set of distinct observations of one finished episode, stored as a binary vector over
the observation space. With L = log1p(−P), where P[j, c] = Pr(instance j ∈ concept c), a bag b gives
log Π_j (1 − P[j, c]) = (b @ L)[c] for every concept at once. Negative bags contribute that value
(eq. 9, second line), positive bags log(1 − exp(that)) (first line), and log DD is the sum over
bags (eq. 8). Per-concept sums are kept and brought up to date incrementally: a new bag costs one
vector–matrix product over the requested concepts, and only a change of the distance matrix
forces a recomputation from all bags.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from landmark_rl.errors import LandmarkRLError


def instance_probabilities(distances: np.ndarray, sigma: float, p_max: float) -> np.ndarray:
    """Pr(B_ij ∈ c) = min(exp(−(d(B_ij, c)/σ)²), p_max), and 0 where c is unreachable.

    The cap p_max < 1 is the remedy for the trap of SPEC §4: uncapped, a concept's own instance has
    probability exactly 1 and a single negative bag containing the concept (failed episodes pass
    through doorways too) would set its DD to 0 for good.

    Args:
        distances: hop distances, ``distances[j, c]`` from instance j to concept c (``inf`` when
            unreachable).
        sigma: the Gaussian width σ > 0.
        p_max: the cap, in (0, 1).
    """
    d = np.asarray(distances, dtype=np.float64)
    with np.errstate(invalid="ignore", over="ignore"):
        p = np.exp(-np.square(d / sigma))
    p[~np.isfinite(d)] = 0.0
    return np.minimum(p, p_max)


def log_diverse_density(
    bags: np.ndarray, positive: np.ndarray, log1m_probabilities: np.ndarray
) -> np.ndarray:
    """log DD(c) of every concept column (eq. 8–9), ``-inf`` where DD = 0.

    Args:
        bags: (n_bags, O) 0/1 matrix, row i the distinct observations of bag i.
        positive: (n_bags,) bool labels.
        log1m_probabilities: (O, C) matrix log(1 − Pr(instance j ∈ concept c)).

    Returns:
        (C,) float64 log DD.
    """
    bags = np.asarray(bags, dtype=np.float64)
    positive = np.asarray(positive, dtype=bool)
    log_none = bags @ log1m_probabilities  # log Π_j (1 − p_jc), one row per bag
    with np.errstate(divide="ignore"):
        log_pos = np.log(-np.expm1(log_none[positive]))  # log(1 − Π_j (1 − p_jc))
    return log_pos.sum(axis=0) + log_none[~positive].sum(axis=0)


def sorted_quantile(values: list[int], q: float) -> float:
    """``np.quantile(values, q)`` (its default "linear" method) of an already sorted list.

    The same arithmetic as numpy's, so thresholds are bit-identical, without sorting again.
    """
    n = len(values)
    virtual = (n - 1) * q
    if virtual >= n - 1:
        return float(values[-1])
    below = math.floor(virtual)
    gamma = virtual - below
    a, b = values[below], values[below + 1]
    diff = b - a
    # numpy's _lerp: from the nearer end, which keeps the result monotone in q.
    return float(b - diff * (1.0 - gamma)) if gamma >= 0.5 else float(a + diff * gamma)


class DiverseDensity:
    """Collects labelled bags and keeps log DD of every concept up to date.

    Labelling: an episode's bag is positive when the episode reached a goal and took at most the
    step threshold. With ``step_threshold=None`` (the default) the threshold is adaptive: the
    ``threshold_quantile`` quantile (default the median) of the lengths of all episodes observed
    so far (or of the last ``threshold_window`` ones), this one included. A label is fixed when
    the bag is made.

    Args:
        n_observations: size of the observation space.
        sigma: Gaussian width σ of Pr(B_ij ∈ c).
        p_max: cap of Pr(B_ij ∈ c), in (0, 1).
        step_threshold: a fixed step threshold, or ``None`` for the adaptive rule.
        threshold_quantile: quantile of the episode lengths used by the adaptive rule.
        threshold_window: the adaptive rule looks at the last this many episodes only
            (``None``: all of them).
    """

    def __init__(
        self,
        n_observations: int,
        sigma: float = 1.0,
        p_max: float = 0.99,
        step_threshold: int | None = None,
        threshold_quantile: float = 0.5,
        threshold_window: int | None = None,
    ) -> None:
        if not 0.0 < p_max < 1.0:
            raise LandmarkRLError(f"p_max must lie in (0, 1), got {p_max!r}")
        if not sigma > 0:
            raise LandmarkRLError(f"sigma must be positive, got {sigma!r}")
        self.n_observations = int(n_observations)
        self.sigma = float(sigma)
        self.p_max = float(p_max)
        self.step_threshold = step_threshold
        self.threshold_quantile = float(threshold_quantile)
        self.threshold_window = threshold_window
        self._bags = np.zeros((16, self.n_observations), dtype=np.float64)
        self._labels = np.zeros(16, dtype=bool)
        self.n_bags = 0
        self._lengths: list[int] = []
        self._positive_counts = np.zeros(self.n_observations)
        self._sorted_lengths: list[int] = []  # kept sorted: the running quantile costs O(log n)
        self._log1m: np.ndarray | None = None
        self._sums = np.zeros(self.n_observations)
        self._valid_upto = np.zeros(self.n_observations, dtype=np.int64)

    # ------------------------------------------------------------------ bags
    @property
    def bags(self) -> np.ndarray:
        """(n_bags, O) 0/1 matrix of the bags so far."""
        return self._bags[: self.n_bags]

    @property
    def labels(self) -> np.ndarray:
        """(n_bags,) bool: which bags are positive."""
        return self._labels[: self.n_bags]

    @property
    def n_positive(self) -> int:
        return int(self.labels.sum())

    def positive_support(self) -> np.ndarray:
        """(O,) fraction of the positive bags that contain each observation (0 without any)."""
        n = self.n_positive
        return self._positive_counts / n if n else np.zeros(self.n_observations)

    def threshold(self) -> float:
        """The step threshold in force for the latest episode."""
        if self.step_threshold is not None:
            return float(self.step_threshold)
        if not self._lengths:
            return np.inf
        window = self.threshold_window
        if window:
            return float(np.quantile(self._lengths[-window:], self.threshold_quantile))
        return sorted_quantile(self._sorted_lengths, self.threshold_quantile)

    def add_bag(self, observations: np.ndarray, steps: int, success: bool) -> bool:
        """Make the bag of one episode (its distinct observations) and return its label."""
        self._lengths.append(int(steps))
        bisect.insort(self._sorted_lengths, int(steps))
        positive = bool(success) and steps <= self.threshold()
        if self.n_bags == len(self._labels):
            self._bags = np.concatenate([self._bags, np.zeros_like(self._bags)])
            self._labels = np.concatenate([self._labels, np.zeros_like(self._labels)])
        row = self._bags[self.n_bags]
        row[np.asarray(observations, dtype=np.int64)] = 1.0
        self._labels[self.n_bags] = positive
        if positive:
            self._positive_counts += row
        self.n_bags += 1
        return positive

    # ------------------------------------------------------------- densities
    def set_distances(self, distances: np.ndarray) -> None:
        """Use a new (O, O) distance matrix (instance → concept).

        The cached sum of a concept is dropped (and recomputed from all stored bags when next
        asked for) only when its column of instance probabilities changed.
        """
        log1m = np.log1p(-instance_probabilities(distances, self.sigma, self.p_max))
        if self._log1m is None:
            changed = np.ones(self.n_observations, dtype=bool)
        else:
            changed = (log1m != self._log1m).any(axis=0)
        self._log1m = log1m
        self._sums[changed] = 0.0
        self._valid_upto[changed] = 0

    def update_distance_columns(self, distances: np.ndarray, columns: np.ndarray) -> None:
        """Take new distances to the given concepts only (the other columns are unchanged).

        Equivalent to :meth:`set_distances` when only ``distances[:, columns]`` changed; the
        cached sums of the columns whose probabilities changed are dropped.
        """
        if self._log1m is None:
            self.set_distances(distances)
            return
        columns = np.asarray(columns, dtype=np.int64)
        if not columns.size:
            return
        fresh = np.log1p(-instance_probabilities(distances[:, columns], self.sigma, self.p_max))
        changed = columns[(fresh != self._log1m[:, columns]).any(axis=0)]
        self._log1m[:, columns] = fresh
        self._sums[changed] = 0.0
        self._valid_upto[changed] = 0

    def log_dd(self, concepts: np.ndarray) -> np.ndarray:
        """log DD of the given concept indices (``-inf`` where DD = 0), brought up to date.

        Only the requested columns are computed, each from the first bag it has not yet seen.
        """
        if self._log1m is None:
            raise LandmarkRLError("diverse density: set_distances() must be called first")
        concepts = np.asarray(concepts, dtype=np.int64)
        stale = concepts[self._valid_upto[concepts] < self.n_bags]
        # Stale columns are grouped by how far they are up to date: normally all new bags since
        # the last call (one group) or all bags after a distance change (another group).
        for start in np.unique(self._valid_upto[stale]):
            cols = stale[self._valid_upto[stale] == start]
            self._sums[cols] += log_diverse_density(
                self._bags[start : self.n_bags],
                self._labels[start : self.n_bags],
                self._log1m[:, cols],
            )
            self._valid_upto[cols] = self.n_bags
        return self._sums[concepts].copy()
