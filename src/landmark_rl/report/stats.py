"""Statistics of the report: paired comparisons, equivalence tests, Holm, intervals, curves.

Every comparison of two entries of one spec is *paired*: runs with the same (domain, run index)
share their random stream (common random numbers, docs/semantics.md#seeding), so
:func:`paired_comparison` works on the per-run differences: a paired bootstrap interval of the
mean difference and of the ratio of means, a paired t-test, an equivalence verdict (:func:`tost`)
and a tie flag. :func:`holm` adjusts a family of p-values; :func:`tost_from_stats` is the unpaired
form for numbers known only as summaries (the paper's Table 2).

The report's tables use :func:`bootstrap_ci` (BCa bootstrap of the mean, clipped to the
quantity's range): steps, precision, recall, success rates and CPU seconds are bounded or skewed,
and a symmetric t interval of a few runs leaves their range (recall 0.95 ± 0.11). The Student-t
interval (:func:`mean_ci`) stays available and is reported beside Table 2, the form of the
paper's own "± 95% CI".
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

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


# ----------------------------------------------------------------------------- paired comparisons

EQUIVALENT, DIFFERENT, INCONCLUSIVE = "equivalent", "different", "inconclusive"
#: The three outcomes of an equivalence verdict.
EQUIVALENCE_VERDICTS = (EQUIVALENT, DIFFERENT, INCONCLUSIVE)
#: Default equivalence margin, relative to the reference mean (±5%).
EQUIVALENCE_MARGIN = 0.05
#: Default relative tolerance under which two means count as tied.
TIE_TOLERANCE = 1e-9


def _alpha(confidence: float) -> float:
    # 1 − 0.95 is 0.050000000000000044 in binary; the level is meant as written.
    return round(1.0 - confidence, 12)


def tied(a: float, b: float, tolerance: float = TIE_TOLERANCE) -> bool:
    """Whether ``a`` and ``b`` are equal within ``tolerance`` relative to the larger magnitude.

    ``tied(0.5866666666666667, 0.5866666666666666)`` is True: a floating-point tie of two
    averages of the same values summed in another order is no difference.
    """
    if not (math.isfinite(a) and math.isfinite(b)):
        return False
    return abs(a - b) <= tolerance * max(abs(a), abs(b))


def greater(a: float, b: float, tolerance: float = TIE_TOLERANCE) -> bool:
    """``a > b`` and not :func:`tied` (a tie-safe "higher")."""
    return bool(a > b and not tied(a, b, tolerance))


def equivalence_verdict(p_equivalence: float, p_difference: float, alpha: float) -> str:
    """The three-outcome verdict from a TOST p-value and a two-sided difference p-value.

    ``equivalent`` when TOST rejects "outside the margin" (p_equivalence < alpha); otherwise
    ``different`` when the two-sided test rejects "no difference" (p_difference < alpha);
    otherwise ``inconclusive`` (the data can tell neither). NaN p-values give ``inconclusive``.
    Equivalence is decided first: a difference that is significant but lies inside the margin
    is too small to matter, by the choice of the margin.
    """
    if math.isfinite(p_equivalence) and p_equivalence < alpha:
        return EQUIVALENT
    if math.isfinite(p_difference) and p_difference < alpha:
        return DIFFERENT
    return INCONCLUSIVE


@dataclass(frozen=True)
class Tost:
    """Result of a two one-sided tests (TOST) equivalence test of a mean difference.

    The hypotheses are ``|difference| ≥ margin`` (not equivalent) against ``|difference| <
    margin``; ``p_equivalence`` is the larger of the two one-sided p-values, ``p_difference`` the
    two-sided p-value of "no difference" from the same t statistic. ``margin`` is absolute
    (``relative_margin × |reference mean|``).
    """

    difference: float
    margin: float
    relative_margin: float
    p_lower: float
    p_upper: float
    p_difference: float
    df: float
    test: str
    alpha: float

    @property
    def p_equivalence(self) -> float:
        return max(self.p_lower, self.p_upper)

    @property
    def verdict(self) -> str:
        return equivalence_verdict(self.p_equivalence, self.p_difference, self.alpha)

    def to_json(self) -> dict[str, Any]:
        return {
            "difference": _finite(self.difference),
            "margin": _finite(self.margin),
            "relative_margin": self.relative_margin,
            "p_lower": _finite(self.p_lower),
            "p_upper": _finite(self.p_upper),
            "p_equivalence": _finite(self.p_equivalence),
            "p_difference": _finite(self.p_difference),
            "df": _finite(self.df),
            "test": self.test,
            "alpha": self.alpha,
            "verdict": self.verdict,
        }


@dataclass(frozen=True)
class MeanDifference:
    """A mean difference with its standard error and degrees of freedom: what every t-based test
    of the report needs (paired: the per-run differences; Welch: two summaries).

    ``se == 0`` means the difference is known exactly (no spread): the tests then give p = 0 or 1.
    ``df`` is NaN when there are too few values for a test.
    """

    mean: float
    se: float
    df: float
    test: str

    @property
    def testable(self) -> bool:
        return bool(math.isfinite(self.se) and math.isfinite(self.df) and self.df > 0)

    def p_below(self, bound: float = 0.0) -> float:
        """One-sided p of H0 "difference ≥ bound" (small when the difference is below bound)."""
        if not self.testable:
            return math.nan
        if self.se == 0.0:
            return 0.0 if self.mean < bound else 1.0
        return float(stats.t.cdf((self.mean - bound) / self.se, self.df))

    def p_above(self, bound: float = 0.0) -> float:
        """One-sided p of H0 "difference ≤ bound" (small when the difference is above bound)."""
        if not self.testable:
            return math.nan
        if self.se == 0.0:
            return 0.0 if self.mean > bound else 1.0
        return float(stats.t.sf((self.mean - bound) / self.se, self.df))

    def p_two_sided(self) -> float:
        """Two-sided p of H0 "difference = 0"."""
        if not self.testable:
            return math.nan
        if self.se == 0.0:
            return 0.0 if self.mean != 0.0 else 1.0
        return float(min(1.0, 2 * stats.t.sf(abs(self.mean) / self.se, self.df)))

    def tost(self, margin: float, relative_margin: float, alpha: float) -> Tost:
        """TOST of ``|difference| < margin`` (absolute margin)."""
        if self.se == 0.0 and self.testable:
            inside = abs(self.mean) < margin or self.mean == 0.0
            p_eq = 0.0 if inside else 1.0
            return Tost(
                self.mean, margin, relative_margin, p_eq, p_eq, self.p_two_sided(), self.df,
                f"{self.test} (TOST)", alpha,
            )  # fmt: skip
        return Tost(
            self.mean,
            margin,
            relative_margin,
            self.p_above(-margin),  # H0: difference ≤ −margin
            self.p_below(margin),  # H0: difference ≥ +margin
            self.p_two_sided(),
            self.df,
            f"{self.test} (TOST)",
            alpha,
        )


def paired_difference(
    treatment: np.ndarray | list[float], reference: np.ndarray | list[float]
) -> MeanDifference:
    """The paired mean difference treatment − reference (pairs with a NaN left out)."""
    t, r = _pairs(treatment, reference)
    d = t - r
    if len(d) < 2:
        return MeanDifference(
            float(d.mean()) if len(d) else math.nan, math.nan, math.nan, "paired t"
        )
    se = 0.0 if float(d.max()) == float(d.min()) else float(d.std(ddof=1)) / math.sqrt(len(d))
    return MeanDifference(float(d.mean()), se, len(d) - 1.0, "paired t")


def welch_difference(
    treatment_mean: float,
    treatment_sd: float,
    treatment_n: int,
    reference_mean: float,
    reference_sd: float,
    reference_n: int,
) -> MeanDifference:
    """The unpaired mean difference of two summaries, Welch–Satterthwaite degrees of freedom."""
    difference = float(treatment_mean) - float(reference_mean)
    if (
        treatment_n < 2
        or reference_n < 2
        or not (math.isfinite(treatment_sd) and math.isfinite(reference_sd))
    ):
        return MeanDifference(difference, math.nan, math.nan, "Welch t")
    va, vb = treatment_sd**2 / treatment_n, reference_sd**2 / reference_n
    se = math.sqrt(va + vb)
    if se == 0.0:
        return MeanDifference(difference, 0.0, float(treatment_n + reference_n - 2), "Welch t")
    df = (va + vb) ** 2 / (va**2 / (treatment_n - 1) + vb**2 / (reference_n - 1))
    return MeanDifference(difference, se, df, "Welch t")


def tost(
    treatment: np.ndarray | list[float],
    reference: np.ndarray | list[float],
    *,
    margin: float = EQUIVALENCE_MARGIN,
    confidence: float = CONFIDENCE,
    absolute_margin: float | None = None,
) -> Tost:
    """Paired TOST of the mean difference treatment − reference against ±margin × |mean ref|.

    Pairs where either value is NaN are left out. Each one-sided test is a paired t-test at
    ``alpha = 1 − confidence`` (TOST at level alpha ⇔ the (1 − 2·alpha) interval of the
    difference lies inside the margin). All-zero differences: p_equivalence = 0, p_difference = 1.
    ``absolute_margin`` replaces the relative margin when given.
    """
    t, r = _pairs(treatment, reference)
    absolute = (
        absolute_margin
        if absolute_margin is not None
        else (margin * abs(float(r.mean())) if len(r) else math.nan)
    )
    return paired_difference(t, r).tost(absolute, margin, _alpha(confidence))


def sd_from_ci(half_width: float, n: int, confidence: float = CONFIDENCE) -> float:
    """Standard deviation behind a Student-t interval: ``half · √n / t_{(1+c)/2, n−1}``."""
    if n < 2:
        raise ValueError(f"a confidence interval needs n >= 2 runs, got {n}")
    return float(half_width) * math.sqrt(n) / float(stats.t.ppf(0.5 + confidence / 2, n - 1))


def tost_from_stats(
    treatment_mean: float,
    treatment_sd: float,
    treatment_n: int,
    reference_mean: float,
    reference_sd: float,
    reference_n: int,
    *,
    margin: float = EQUIVALENCE_MARGIN,
    confidence: float = CONFIDENCE,
    absolute_margin: float | None = None,
) -> Tost:
    """Unpaired (Welch) TOST from summary statistics, for numbers known only as mean ± CI.

    The paper's Table 2 gives a mean and a 95% CI per cell (n = 50 runs, sd by
    :func:`sd_from_ci`); its runs cannot be paired, so the Welch–Satterthwaite t is used.
    """
    absolute = absolute_margin if absolute_margin is not None else margin * abs(reference_mean)
    difference = welch_difference(
        treatment_mean, treatment_sd, treatment_n, reference_mean, reference_sd, reference_n
    )
    return difference.tost(absolute, margin, _alpha(confidence))


@dataclass(frozen=True)
class PairedComparison:
    """A paired comparison of two entries over the same run indices.

    Attributes:
        n: pairs used (pairs with a NaN on either side are left out).
        treatment_mean, reference_mean: the means over those pairs.
        difference: mean of treatment − reference with its paired bootstrap interval.
        ratio: mean(treatment) / mean(reference) with its paired bootstrap interval.
        p_value: two-sided paired t-test of "no difference" (1 when every difference is 0).
        test: the test's name.
        equivalence: ``equivalent`` / ``different`` / ``inconclusive`` (TOST at ±margin ×
            |reference mean|, see :func:`equivalence_verdict`).
        tie: the two means are equal within ``tie_tolerance`` (relative).
        identical: every pair is exactly equal (the runs took the same decisions).
        tost: the underlying :class:`Tost`.
    """

    n: int
    treatment_mean: float
    reference_mean: float
    difference: Interval
    ratio: Interval
    p_value: float
    test: str
    equivalence: str
    tie: bool
    identical: bool
    margin: float
    tie_tolerance: float
    confidence: float
    tost: Tost
    estimate: MeanDifference

    def to_json(self) -> dict[str, Any]:
        return {
            "n": self.n,
            "treatment_mean": _finite(self.treatment_mean),
            "reference_mean": _finite(self.reference_mean),
            "difference": self.difference.to_dict(),
            "ratio": self.ratio.to_dict(),
            "p_value": _finite(self.p_value),
            "test": self.test,
            "equivalence": self.equivalence,
            "margin": self.margin,
            "tie": self.tie,
            "tie_tolerance": self.tie_tolerance,
            "identical": self.identical,
            "confidence": self.confidence,
            "tost": self.tost.to_json(),
        }


def _pairs(
    treatment: np.ndarray | list[float], reference: np.ndarray | list[float]
) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(treatment, dtype=np.float64).ravel()
    r = np.asarray(reference, dtype=np.float64).ravel()
    if t.shape != r.shape:
        raise ValueError(f"paired samples differ in length: {t.size} and {r.size}")
    keep = np.isfinite(t) & np.isfinite(r)
    return t[keep], r[keep]


def paired_t_p(differences: np.ndarray) -> float:
    """Two-sided paired t-test p-value of mean(differences) = 0; exact when there is no spread.

    All-zero differences give p = 1 (no warning); a constant non-zero difference gives p = 0.
    NaN with fewer than two differences.
    """
    d = np.asarray(differences, dtype=np.float64)
    return paired_difference(d, np.zeros_like(d)).p_two_sided()


def _ratio_interval(
    t: np.ndarray, r: np.ndarray, confidence: float, n_resamples: int, seed: int
) -> Interval:
    n = len(t)
    if n == 0 or float(r.mean()) == 0.0:
        return Interval(math.nan, math.nan, math.nan, n, "none")
    ratio = float(t.mean()) / float(r.mean())
    if n < 2:
        return Interval(ratio, math.nan, math.nan, 1, "none")
    if np.array_equal(t, r) or (float(t.max()) == float(t.min()) and r.max() == r.min()):
        return Interval(ratio, ratio, ratio, n, "degenerate")
    low = high = math.nan
    method = "none"
    for scipy_method in (BOOTSTRAP_METHOD, "percentile"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = stats.bootstrap(
                (t, r),
                lambda a, b, axis=-1: np.mean(a, axis=axis) / np.mean(b, axis=axis),
                paired=True,
                vectorized=True,
                confidence_level=confidence,
                n_resamples=n_resamples,
                method=scipy_method,
                rng=np.random.default_rng(seed),
            )
        low = float(result.confidence_interval.low)
        high = float(result.confidence_interval.high)
        if math.isfinite(low) and math.isfinite(high):
            method = f"paired {scipy_method} bootstrap"
            break
    return Interval(ratio, low, high, n, method)


def paired_comparison(
    treatment: np.ndarray | list[float],
    reference: np.ndarray | list[float],
    *,
    margin: float = EQUIVALENCE_MARGIN,
    tie_tolerance: float = TIE_TOLERANCE,
    confidence: float = CONFIDENCE,
    seed: int = 0,
    n_resamples: int = BOOTSTRAP_RESAMPLES,
) -> PairedComparison:
    """Compare two entries run by run: ``treatment[i]`` and ``reference[i]`` share run index i.

    Args:
        treatment, reference: one value per run index (e.g. mean steps per episode), same length.
        margin: equivalence margin relative to the reference mean (±5% by default).
        tie_tolerance: relative tolerance under which the two means count as tied.
        confidence: level of the intervals; the tests use alpha = 1 − confidence.
        seed: seed of the bootstrap stream (the same values always give the same interval).
        n_resamples: bootstrap resamples.

    The difference interval is the BCa bootstrap of the mean of the per-run differences (the
    percentile bootstrap where BCa is undefined); the ratio interval resamples run indices, the
    pairs kept together. Every difference exactly 0 gives a degenerate interval [0, 0], p = 1 and
    ``equivalent``.
    """
    t, r = _pairs(treatment, reference)
    d = t - r
    n = len(d)
    difference = bootstrap_ci(d, confidence=confidence, n_resamples=n_resamples, seed=seed)
    ratio = _ratio_interval(t, r, confidence, n_resamples, seed)
    estimate = paired_difference(t, r)
    p = estimate.p_two_sided()
    absolute = margin * abs(float(r.mean())) if n else math.nan
    equivalence_test = estimate.tost(absolute, margin, _alpha(confidence))
    t_mean = float(t.mean()) if n else math.nan
    r_mean = float(r.mean()) if n else math.nan
    return PairedComparison(
        n=n,
        treatment_mean=t_mean,
        reference_mean=r_mean,
        difference=difference,
        ratio=ratio,
        p_value=p,
        test="paired t",
        equivalence=equivalence_verdict(equivalence_test.p_equivalence, p, _alpha(confidence)),
        tie=tied(t_mean, r_mean, tie_tolerance) if n else False,
        identical=bool(n > 0 and np.array_equal(t, r)),
        margin=margin,
        tie_tolerance=tie_tolerance,
        confidence=confidence,
        tost=equivalence_test,
        estimate=estimate,
    )


def holm(p_values: Iterable[float]) -> list[float]:
    """Holm–Bonferroni adjusted p-values, in the order given.

    With the m finite p-values sorted ascending p₍₁₎ ≤ … ≤ p₍ₘ₎, the adjusted value of p₍ᵢ₎ is
    ``max_{j ≤ i} min(1, (m − j + 1) · p₍ⱼ₎)`` (Holm 1979): monotone in the raw order and capped
    at 1. NaN entries (tests that could not be computed) stay NaN and do not count in m.
    """
    raw = [float(p) for p in p_values]
    finite = [i for i, p in enumerate(raw) if math.isfinite(p)]
    order = sorted(finite, key=lambda i: raw[i])
    m = len(order)
    out = [math.nan] * len(raw)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * raw[i]))
        out[i] = running
    return out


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
