"""Uniform bins over the observed dimensions of a ``Box`` observation: one observation index.

Dimension ``i`` of the observation (only those in ``observe``; the others are hidden, which
makes the task partially observable) falls in bin ``floor((x - low_i) / (high_i - low_i) ·
bins_i)``, clipped to ``0 .. bins_i - 1`` (values outside the bounds go to the edge bins). The
observation index is the bins' mixed-radix number, the first observed dimension most
significant. :func:`observation_index` is the compiled form the kernels call; the Python
:meth:`Discretiser.index` computes the same float64 expression and refuses a NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from landmark_rl.errors import LandmarkRLError

#: Largest number of observation indices a discretisation may have (the Q table is O × A and
#: the identifiers keep O × O tables; far past this the tables would not fit anyway).
MAX_OBSERVATIONS = 1 << 22


@njit(cache=True, inline="always")
def observation_index(obs, observe, low, high, bins):  # pragma: no cover - compiled
    """The observation index of ``obs`` (float64, the full observation); -1 for a NaN."""
    index = 0
    for j in range(observe.shape[0]):
        x = obs[observe[j]]
        if x != x:
            return -1
        v = (x - low[j]) / (high[j] - low[j]) * bins[j]
        if v < 0.0:
            b = 0
        elif v >= bins[j]:
            b = bins[j] - 1
        else:
            b = int(v)  # v ≥ 0 here: truncation is the floor
        index = index * bins[j] + b
    return index


@dataclass(frozen=True, eq=False)
class Discretiser:
    """Uniform bins over the observed dimensions of a ``Box`` observation.

    Attributes:
        observe: int64 (D,), the observed dimensions of the full observation, in index order.
        low, high: float64 (D,), finite bounds of each observed dimension (``low < high``).
        bins: int64 (D,), bins of each observed dimension (≥ 1).
        n_dims: size of the full observation.
    """

    observe: np.ndarray
    low: np.ndarray
    high: np.ndarray
    bins: np.ndarray
    n_dims: int

    def __post_init__(self) -> None:
        for name in ("observe", "low", "high", "bins"):
            value = np.ascontiguousarray(
                getattr(self, name), dtype=np.int64 if name in ("observe", "bins") else np.float64
            )
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        d = len(self.observe)
        if d == 0:
            raise LandmarkRLError("observe: at least one dimension must be observed")
        if not (len(self.low) == len(self.high) == len(self.bins) == d):
            raise LandmarkRLError(
                "discretiser: observe, low, high and bins must have one entry each"
            )
        if len(set(self.observe.tolist())) != d or not all(
            0 <= i < self.n_dims for i in self.observe.tolist()
        ):
            raise LandmarkRLError(
                f"observe: expected distinct dimensions in 0..{self.n_dims - 1}, "
                f"got {','.join(map(str, self.observe.tolist()))}"
            )
        for j, i in enumerate(self.observe.tolist()):
            lo, hi = float(self.low[j]), float(self.high[j])
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise LandmarkRLError(
                    f"observation dimension {i}: its bounds [{lo}, {hi}] are not finite; "
                    "give low=...&high=... (one value per dimension) in the target"
                )
            if not lo < hi:
                raise LandmarkRLError(f"observation dimension {i}: low {lo} must be < high {hi}")
            if self.bins[j] < 1:
                raise LandmarkRLError(f"bins: expected ≥ 1 for dimension {i}, got {self.bins[j]}")
        if self.n_observations > MAX_OBSERVATIONS:
            raise LandmarkRLError(
                f"bins: {'x'.join(map(str, self.bins.tolist()))} = {self.n_observations} "
                f"observations, more than {MAX_OBSERVATIONS}; use fewer bins or observe fewer "
                "dimensions"
            )

    @property
    def n_observations(self) -> int:
        """Number of observation indices (the product of the bins)."""
        return math.prod(int(b) for b in self.bins)

    def index(self, obs: np.ndarray) -> int:
        """The observation index of one full observation.

        Raises:
            LandmarkRLError: the observation has the wrong size or a NaN in an observed dimension.
        """
        values = np.asarray(obs, dtype=np.float64).reshape(-1)
        if len(values) != self.n_dims:
            raise LandmarkRLError(f"observation: expected {self.n_dims} values, got {len(values)}")
        index = 0
        for j, i in enumerate(self.observe.tolist()):
            x = float(values[i])
            if math.isnan(x):
                raise LandmarkRLError(
                    f"observation: dimension {i} is NaN; a NaN observation has no bin"
                )
            bins = int(self.bins[j])
            v = (x - float(self.low[j])) / (float(self.high[j]) - float(self.low[j])) * bins
            b = 0 if v < 0.0 else bins - 1 if v >= bins else int(v)
            index = index * bins + b
        return index

    def bin_of(self, index: int) -> tuple[int, ...]:
        """The bin of each observed dimension for an observation index."""
        out = []
        for b in reversed(self.bins.tolist()):
            out.append(index % b)
            index //= b
        return tuple(reversed(out))

    def centre(self, index: int) -> np.ndarray:
        """The centre of an observation index's cell, one value per observed dimension."""
        bins = np.array(self.bin_of(index), dtype=np.float64)
        return self.low + (bins + 0.5) * (self.high - self.low) / self.bins

    def describe(self) -> str:
        """One line: ``observe=0,2 bins=10,10 low=... high=...``."""

        def join(values: np.ndarray) -> str:
            return ",".join(f"{v:g}" for v in values.tolist())

        return (
            f"observe={join(self.observe)} bins={join(self.bins)} low={join(self.low)} "
            f"high={join(self.high)}"
        )
