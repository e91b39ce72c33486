"""Bags of observations and their diverse density (eq. (7)–(9)), in log space.

A bag is the set of distinct observations of one finished episode, stored as a binary vector over
the observation space. With L = log1p(−P), where P[j, c] = Pr(instance j ∈ concept c), a bag b gives
log Π_j (1 − P[j, c]) = (b @ L)[c] for every concept at once. Negative bags contribute that value
(eq. (9), second line), positive bags log(1 − exp(that)) (first line), and log DD is the sum over
bags (eq. (8)). Per-concept sums are kept and brought up to date only when asked for: a new bag
costs one sum over its instances per requested concept, and a change of the concept's distances
costs, when its DD is next needed, the bags that hold an instance whose probability changed
(:mod:`~landmark_rl.discovery.bag_terms`). The kernels are in
:mod:`landmark_rl.discovery.dd_search`.
"""

from __future__ import annotations

import numpy as np

from landmark_rl.discovery import bag_terms, dd_search
from landmark_rl.errors import LandmarkRLError


def _every_pair(n: int) -> np.ndarray:
    """(n, ⌈n/64⌉) uint64 bit sets with bits 0 … n − 1 set in every row."""
    bits = np.zeros((n, (n + 63) // 64), dtype=np.uint64)
    bits[:, : n // 64] = np.uint64(0xFFFFFFFFFFFFFFFF)
    if n % 64:
        bits[:, n // 64] = np.uint64((1 << (n % 64)) - 1)
    return bits


class DiverseDensity:
    """Collects labelled bags and keeps log DD of every concept up to date.

    Labelling: an episode's bag is positive when the episode reached a goal and took at most the
    step threshold. With ``step_threshold=None`` (the default) the threshold is adaptive: the
    ``threshold_quantile`` quantile (default the median) of the lengths of all episodes observed
    so far (or of the last ``threshold_window`` ones), this one included. A label is fixed when
    the bag is made.

    Storage and arithmetic are those of :mod:`landmark_rl.discovery.dd_search` (compiled): bags as
    sorted instance lists, per-concept sums added bag by bag in order, so that
    ``log_dd(..., full=True)`` (recomputed over all bags) equals the incremental result exactly.

    Args:
        n_observations: size of the observation space.
        sigma: Gaussian width σ of Pr(B_ij ∈ c).
        p_max: cap of Pr(B_ij ∈ c), in (0, 1).
        step_threshold: a fixed step threshold, or ``None`` for the adaptive rule.
        threshold_quantile: quantile of the episode lengths used by the adaptive rule.
        threshold_window: the adaptive rule looks at the last this many episodes only
            (``None``: all of them).
        truncate_negatives: a negative bag holds only the observations of the first
            ⌊threshold⌋ steps (``DiscoveryParams.negative_bags="truncated"``).
    """

    def __init__(
        self,
        n_observations: int,
        sigma: float = 1.0,
        p_max: float = 0.99,
        step_threshold: int | None = None,
        threshold_quantile: float = 0.5,
        threshold_window: int | None = None,
        truncate_negatives: bool = False,
    ) -> None:
        if not 0.0 < p_max < 1.0:
            raise LandmarkRLError(f"p_max must lie in (0, 1), got {p_max!r}")
        if not sigma > 0:
            raise LandmarkRLError(f"sigma must be positive, got {sigma!r}")
        n = self.n_observations = int(n_observations)
        self.sigma = float(sigma)
        self.p_max = float(p_max)
        self.step_threshold = step_threshold
        self.threshold_quantile = float(threshold_quantile)
        self.threshold_window = threshold_window
        self.truncate_negatives = bool(truncate_negatives)
        self._step_threshold_code = -1 if step_threshold is None else int(step_threshold)
        self._window_code = int(threshold_window or 0)
        capacity = 16
        self._instances = np.zeros(capacity * max(n, 1), dtype=np.int64)
        self._offsets = np.zeros(capacity + 1, dtype=np.int64)
        self._labels = np.zeros(capacity, dtype=bool)
        self._lengths = np.zeros(capacity, dtype=np.int64)
        self._sorted_lengths = np.zeros(capacity, dtype=np.int64)
        self._counts = np.zeros(2, dtype=np.int64)  # n_bags, n_positive
        self._mark = np.zeros(n, dtype=bool)
        self._positive_counts = np.zeros(n)
        # log(1 − Pr) of every whole hop count: distances are looked up, not exponentiated.
        self._table = dd_search.log1m_table(n + 1, self.sigma, self.p_max)
        self._log1m_t = np.zeros((n, n))  # [c, j] = log(1 − Pr(instance j ∈ concept c))
        self._has_distances = False
        self._sums = np.zeros(n)
        self._valid_upto = np.zeros(n, dtype=np.int64)
        # Every bag's term of every concept's sum, the bags as bit sets and, per concept, the
        # instances whose probability changed since (dd_search.evaluate, bag_terms.py).
        words = (n + 63) // 64
        self._terms = np.zeros((n, capacity))
        self._bag_bits = np.zeros((capacity, words), dtype=np.uint64)
        self._pending = np.zeros((n, words), dtype=np.uint64)
        # Machine-independent work done so far (dd_search.WORK_COUNTS), incremented by the kernels.
        self.work = np.zeros(len(dd_search.WORK_COUNTS), dtype=np.int64)
        self.state = self._bundle()

    def _bundle(self) -> dd_search.DensityState:
        """The compiled kernels' view of the arrays (shared): made again when they grow."""
        # In the order of dd_search.DENSITY_ARRAYS.
        arrays = (
            self._instances, self._offsets, self._labels, self._lengths, self._sorted_lengths,
            self._counts, self._mark, self._positive_counts, self._bag_bits, self._log1m_t,
            self._sums, self._valid_upto, self._terms, self._pending, self.work,
        )  # fmt: skip
        rule = (
            self._step_threshold_code, self.threshold_quantile, self._window_code,
            self.truncate_negatives,
        )  # fmt: skip
        return dd_search.new_density_state(arrays, rule)

    # ------------------------------------------------------------------ bags
    @property
    def n_bags(self) -> int:
        return int(self._counts[0])

    @property
    def n_positive(self) -> int:
        return int(self._counts[1])

    @property
    def bags(self) -> np.ndarray:
        """(n_bags, O) 0/1 matrix of the bags so far (built on request)."""
        n_bags = self.n_bags
        bags = np.zeros((n_bags, self.n_observations))
        sizes = np.diff(self._offsets[: n_bags + 1])
        rows = np.repeat(np.arange(n_bags), sizes)
        bags[rows, self._instances[: self._offsets[n_bags]]] = 1.0
        return bags

    @property
    def labels(self) -> np.ndarray:
        """(n_bags,) bool: which bags are positive."""
        return self._labels[: self.n_bags]

    def positive_support(self) -> np.ndarray:
        """(O,) fraction of the positive bags that contain each observation (0 without any)."""
        n = self.n_positive
        return self._positive_counts / n if n else np.zeros(self.n_observations)

    def threshold(self) -> float:
        """The step threshold in force for the latest episode."""
        if self.step_threshold is not None:
            return float(self.step_threshold)
        n_bags = self.n_bags
        if not n_bags:
            return np.inf
        window = self.threshold_window
        if window:
            return float(np.quantile(self._lengths[max(0, n_bags - window) : n_bags],
                                     self.threshold_quantile))  # fmt: skip
        return dd_search.sorted_quantile(self._sorted_lengths, n_bags, self.threshold_quantile)

    def _reserve(self, n_instances: int) -> None:
        """Room for one more bag of up to ``n_instances`` instances (capacities double)."""
        n_bags = self.n_bags
        grown = False
        if n_bags + 1 >= len(self._offsets):
            grown = True
            grow = len(self._labels)
            self._offsets = np.concatenate([self._offsets, np.zeros(grow, dtype=np.int64)])
            self._labels = np.concatenate([self._labels, np.zeros(grow, dtype=bool)])
            self._lengths = np.concatenate([self._lengths, np.zeros(grow, dtype=np.int64)])
            self._sorted_lengths = np.concatenate(
                [self._sorted_lengths, np.zeros(grow, dtype=np.int64)]
            )
            self._terms = np.concatenate([self._terms, np.zeros((self.n_observations, grow))], 1)
            self._bag_bits = np.concatenate(
                [self._bag_bits, np.zeros((grow, self._bag_bits.shape[1]), dtype=np.uint64)]
            )
        needed = self._offsets[n_bags] + n_instances
        if needed > len(self._instances):
            size = max(needed, 2 * len(self._instances))
            instances = np.zeros(size, dtype=np.int64)
            instances[: len(self._instances)] = self._instances
            self._instances = instances
            grown = True
        if grown:
            self.state = self._bundle()

    def add_bag(self, observations: np.ndarray, steps: int, success: bool) -> bool:
        """Make the bag of one episode (its distinct observations) and return its label."""
        obs = np.asarray(observations, dtype=np.int64)
        self._reserve(min(len(obs), self.n_observations))
        return bool(dd_search.add_bag(obs, int(steps), bool(success), self.state))

    # ------------------------------------------------------------- densities
    def set_distances(self, distances: np.ndarray) -> None:
        """Use a new (O, O) distance matrix (instance → concept).

        The cached sum of a concept is dropped (and recomputed from all stored bags when next
        asked for) only when its column of instance probabilities changed.
        """
        self._refresh(distances, np.arange(self.n_observations), force=not self._has_distances)
        self._has_distances = True

    def update_distance_columns(
        self, distances: np.ndarray, columns: np.ndarray, pair_bits: np.ndarray | None = None
    ) -> None:
        """Take new distances to the given concepts only (the other columns are unchanged).

        Equivalent to :meth:`set_distances` when only ``distances[:, columns]`` changed. A
        changed column keeps its per-bag terms; when its DD is next needed, only the bags
        holding an instance whose probability changed are recomputed
        (:mod:`~landmark_rl.discovery.bag_terms`; the same sums as from all bags, to the bit).

        Args:
            distances: (O, O) instance → concept distances.
            columns: the concepts whose distances may have changed.
            pair_bits: (O, ⌈O/64⌉) uint64, bit j of row c set when the distance from instance
                j to concept c may have changed (default: every instance, for every column).
        """
        if not self._has_distances:
            self.set_distances(distances)
            return
        distances = np.asarray(distances, dtype=np.float64)
        if pair_bits is None:
            pair_bits = _every_pair(self.n_observations)
        bag_terms.mark_changed_columns(
            distances, np.asarray(columns, dtype=np.int64), pair_bits, self._table, self.sigma,
            self.p_max, self._log1m_t, self._pending,
        )  # fmt: skip

    def _refresh(self, distances: np.ndarray, columns: np.ndarray, *, force: bool) -> None:
        distances = np.asarray(distances, dtype=np.float64)
        if distances.shape != (self.n_observations, self.n_observations):
            raise LandmarkRLError(
                f"diverse density: distances must have shape ({self.n_observations}, "
                f"{self.n_observations}), got {distances.shape}"
            )
        dd_search.refresh_columns(
            distances, columns, self._table, self.sigma, self.p_max, force, self._log1m_t,
            self._sums, self._valid_upto, self._pending,
        )  # fmt: skip

    def log_dd(self, concepts: np.ndarray, *, full: bool = False) -> np.ndarray:
        """log DD of the given concept indices (``-inf`` where DD = 0), brought up to date.

        Only the requested columns are computed, each from the first bag it has not yet seen
        (``full=True``: from the first bag, as Algorithm 1 is written; the same values).
        """
        if not self._has_distances:
            raise LandmarkRLError("diverse density: set_distances() must be called first")
        concepts = np.asarray(concepts, dtype=np.int64)
        out = np.empty(len(concepts))
        dd_search.update_sums(concepts, bool(full), self.state, out)
        return out
