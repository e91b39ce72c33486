"""Statistics of the report: bootstrap and Student-t intervals, Welch tests, smoothed curves.

The report's tables use :func:`bootstrap_ci` (BCa bootstrap of the mean, clipped to the
quantity's range): steps, precision, recall, success rates and CPU seconds are bounded or skewed,
and a symmetric t interval of a few runs leaves their range (recall 0.95 ± 0.11). The Student-t
interval (:func:`mean_ci`) stays available and is reported beside Table 2, the form of the
paper's own "± 95% CI".
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: Confidence level of every interval in the report (the paper's: 95%).
CONFIDENCE = 0.95
#: Bootstrap resamples per interval, and the seed of their stream: a fixed seed makes the report
#: a function of the stored runs (the same runs give the same intervals, digit for digit).
BOOTSTRAP_RESAMPLES = 9999
BOOTSTRAP_SEED = 20190101
#: How the bootstrap interval is formed: bias-corrected and accelerated (Efron 1987), which
#: corrects the percentile interval for the skew of run-level means of few runs.
BOOTSTRAP_METHOD = "BCa"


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


@dataclass(frozen=True)
class Interval:
    """A mean with a (possibly asymmetric) confidence interval over ``n`` runs.

    ``method`` names how the interval was formed: ``"BCa bootstrap"``, ``"percentile bootstrap"``
    (where BCa is undefined, e.g. very few distinct values), ``"degenerate"`` (every run equal:
    the interval is the point) or ``"none"`` (fewer than two runs: no interval).
    """

    mean: float
    low: float
    high: float
    n: int
    method: str

    def contains(self, value: float) -> bool:
        """Whether ``value`` lies in the interval (False when there is no interval)."""
        return bool(self.n >= 2 and self.low <= value <= self.high)

    def to_dict(self) -> dict[str, float | int | str | None]:
        return {
            "mean": _finite(self.mean),
            "ci_low": _finite(self.low),
            "ci_high": _finite(self.high),
            "ci_method": self.method,
            "n": self.n,
        }


def bootstrap_ci(
    values: np.ndarray | list[float],
    bounds: tuple[float, float] = (-math.inf, math.inf),
    confidence: float = CONFIDENCE,
    n_resamples: int = BOOTSTRAP_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> Interval:
    """Mean and BCa bootstrap interval of the mean (``scipy.stats.bootstrap``), clipped to bounds.

    NaN values are left out (``n`` counts what is used). The resampling stream is seeded with
    ``seed`` on every call, so an interval is a function of its values. Where BCa is undefined
    (its jackknife or bias estimate degenerates, e.g. one value differing from all others among
    few runs) the percentile interval is used, and ``method`` says so. The interval is clipped to
    ``bounds``, the quantity's range (precision in [0, 1], steps ≥ 1, ...); a bootstrap interval
    of the mean lies within the range of the values anyway, so clipping only guards rounding.
    """
    x = np.asarray(values, dtype=np.float64).ravel()
    x = x[np.isfinite(x)]
    n = len(x)
    lo_bound, hi_bound = bounds
    if n == 0:
        return Interval(math.nan, math.nan, math.nan, 0, "none")
    mean = float(x.mean())
    if n < 2:
        return Interval(mean, math.nan, math.nan, 1, "none")
    if float(x.max()) == float(x.min()):
        return Interval(mean, mean, mean, n, "degenerate")
    low = high = math.nan
    method = f"{BOOTSTRAP_METHOD} bootstrap"
    for scipy_method in (BOOTSTRAP_METHOD, "percentile"):
        with warnings.catch_warnings():
            # BCa warns (and returns NaN) on data it cannot handle; the fallback covers that.
            warnings.simplefilter("ignore")
            result = stats.bootstrap(
                (x,),
                np.mean,
                confidence_level=confidence,
                n_resamples=n_resamples,
                method=scipy_method,
                rng=np.random.default_rng(seed),
            )
        low = float(result.confidence_interval.low)
        high = float(result.confidence_interval.high)
        if math.isfinite(low) and math.isfinite(high):
            method = f"{scipy_method} bootstrap" if scipy_method != BOOTSTRAP_METHOD else method
            break
    low = float(np.clip(low, lo_bound, hi_bound))
    high = float(np.clip(high, lo_bound, hi_bound))
    return Interval(float(np.clip(mean, lo_bound, hi_bound)), low, high, n, method)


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


def positive_curve_band(
    curves: np.ndarray,
    floor: float = 1.0,
    ceiling: float = math.inf,
    confidence: float = CONFIDENCE,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pointwise geometric mean and band of (runs, episodes) curves of positive values.

    The band is the Student-t interval of the mean of ``log(curve)``, exponentiated: a band for
    the geometric mean that is positive by construction, so it never leaves a log axis; it is
    clipped to [``floor``, ``ceiling``] (an episode takes at least one step and at most
    max_steps). Band = mean when n = 1.
    """
    curves = np.asarray(curves, dtype=np.float64)
    logs = np.log(np.maximum(curves, floor))
    n = curves.shape[0]
    centre = logs.mean(axis=0)
    mean = np.exp(centre)
    if n < 2:
        return mean, mean.copy(), mean.copy()
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * logs.std(axis=0, ddof=1) / math.sqrt(n)
    low = np.clip(np.exp(centre - half), floor, ceiling)
    return mean, low, np.clip(np.exp(centre + half), floor, ceiling)
