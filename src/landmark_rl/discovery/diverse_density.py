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

    def threshold(self) -> float:
        """The step threshold in force for the latest episode."""
        if self.step_threshold is not None:
            return float(self.step_threshold)
        if not self._lengths:
            return np.inf
        window = self.threshold_window
        lengths = self._lengths[-window:] if window else self._lengths
        return float(np.quantile(lengths, self.threshold_quantile))

    def add_bag(self, observations: np.ndarray, steps: int, success: bool) -> bool:
        """Make the bag of one episode (its distinct observations) and return its label."""
        self._lengths.append(int(steps))
        positive = bool(success) and steps <= self.threshold()
        if self.n_bags == len(self._labels):
            self._bags = np.concatenate([self._bags, np.zeros_like(self._bags)])
            self._labels = np.concatenate([self._labels, np.zeros_like(self._labels)])
        row = self._bags[self.n_bags]
        row[np.asarray(observations, dtype=np.int64)] = 1.0
        self._labels[self.n_bags] = positive
        self.n_bags += 1
        return positive

    # ------------------------------------------------------------- densities
    def set_distances(self, distances: np.ndarray) -> None:
        """Use a new (O, O) distance matrix (instance → concept); drops the cached sums."""
        p = instance_probabilities(distances, self.sigma, self.p_max)
        self._log1m = np.log1p(-p)
        self._sums[:] = 0.0
        self._valid_upto[:] = 0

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
