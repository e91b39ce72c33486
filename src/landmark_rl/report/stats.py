"""Statistics of the report: Student-t confidence intervals, Welch tests, smoothed curves."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: Confidence level of every interval in the report (the paper's: 95%).
CONFIDENCE = 0.95


@dataclass(frozen=True)
class Estimate:
    """A mean with its two-sided Student-t confidence interval over ``n`` runs.

    ``half_width`` is NaN when n < 2 (no interval from one run). NaN values (e.g. precision of a
    run that identified nothing) are left out, so ``n`` counts the values used.
    """

    mean: float
    half_width: float
    n: int

    @property
    def low(self) -> float:
        return self.mean - self.half_width

    @property
    def high(self) -> float:
        return self.mean + self.half_width

    def contains(self, value: float) -> bool:
        """Whether ``value`` lies in the interval (False when there is no interval)."""
        return bool(self.n >= 2 and self.low <= value <= self.high)

    def to_dict(self) -> dict[str, float | int | None]:
        return {
            "mean": _finite(self.mean),
            "ci_half_width": _finite(self.half_width),
            "ci_low": _finite(self.low),
            "ci_high": _finite(self.high),
            "n": self.n,
        }

    def format(self, digits: int = 2) -> str:
        if self.n == 0:
            return "–"
        if not math.isfinite(self.half_width):
            return f"{self.mean:.{digits}f}"
        return f"{self.mean:.{digits}f} ± {self.half_width:.{digits}f}"


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def mean_ci(values: np.ndarray | list[float], confidence: float = CONFIDENCE) -> Estimate:
    """Mean and Student-t interval half-width ``t_{(1+c)/2, n-1} · s / √n`` (s: sample std)."""
    x = np.asarray(values, dtype=np.float64).ravel()
    x = x[np.isfinite(x)]
    n = len(x)
    if n == 0:
        return Estimate(math.nan, math.nan, 0)
    mean = float(x.mean())
    if n < 2:
        return Estimate(mean, math.nan, 1)
    sem = float(x.std(ddof=1)) / math.sqrt(n)
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * sem
    return Estimate(mean, half, n)


def welch_less(a: np.ndarray | list[float], b: np.ndarray | list[float]) -> float:
    """One-sided Welch t-test p-value for mean(a) < mean(b); NaN when either has < 2 values.

    Two samples without any spread are compared exactly: p = 0 if mean(a) < mean(b), else 1.
    """
    x = np.asarray(a, dtype=np.float64)
    y = np.asarray(b, dtype=np.float64)
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    if len(x) < 2 or len(y) < 2:
        return math.nan
    if x.std() == 0 and y.std() == 0:
        return 0.0 if x.mean() < y.mean() else 1.0
    with warnings.catch_warnings():
        # Nearly constant samples (e.g. concept counts) warn about precision; the p-value is fine.
        warnings.simplefilter("ignore", RuntimeWarning)
        result = stats.ttest_ind(x, y, equal_var=False, alternative="less")
    return float(result.pvalue)


def smooth(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average (the first points average what exists so far); same length."""
    x = np.asarray(values, dtype=np.float64)
    if window <= 1 or len(x) == 0:
        return x.copy()
    cumulative = np.concatenate([[0.0], np.cumsum(x)])
    idx = np.arange(1, len(x) + 1)
    lo = np.maximum(0, idx - window)
    return (cumulative[idx] - cumulative[lo]) / (idx - lo)


def curve_band(
    curves: np.ndarray, confidence: float = CONFIDENCE
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pointwise mean and Student-t band of (runs, episodes) curves (band = mean when n = 1)."""
    curves = np.asarray(curves, dtype=np.float64)
    n = curves.shape[0]
    mean = curves.mean(axis=0)
    if n < 2:
        return mean, mean.copy(), mean.copy()
    half = (
        float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * curves.std(axis=0, ddof=1) / math.sqrt(n)
    )
    return mean, mean - half, mean + half
