"""The report's statistics layer on hand-made data: Holm, TOST, paired comparisons, ties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as scipy_stats

from landmark_rl.report.stats import (
    DIFFERENT,
    EQUIVALENT,
    INCONCLUSIVE,
    greater,
    holm,
    paired_comparison,
    paired_t_p,
    sd_from_ci,
    tied,
    tost,
    tost_from_stats,
)


def test_holm_against_the_definition_worked_by_hand() -> None:
    # m = 4; sorted raw p: 0.005, 0.01, 0.03, 0.04 get factors 4, 3, 2, 1:
    # 0.02, 0.03, 0.06, 0.04 -> running maximum 0.02, 0.03, 0.06, 0.06; back in the given order.
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])


def test_holm_caps_at_one_keeps_order_and_skips_nan() -> None:
    raw = [0.5, math.nan, 0.2, 0.9]
    adjusted = holm(raw)
    # m = 3 finite: 0.2*3 = 0.6, 0.5*2 = 1.0, 0.9*1 = 0.9 -> running max 0.6, 1.0, 1.0.
    assert math.isnan(adjusted[1])
    assert adjusted[0] == pytest.approx(1.0) and adjusted[2] == pytest.approx(0.6)
    assert adjusted[3] == pytest.approx(1.0)
    assert all(a >= r for a, r in zip(adjusted, raw, strict=True) if math.isfinite(r))


def test_holm_evenly_spaced_table() -> None:
    # m = 5, raw p already sorted: factors 5, 4, 3, 2, 1 give 0.05, 0.08, 0.09, 0.08, 0.05;
    # the running maximum makes them 0.05, 0.08, 0.09, 0.09, 0.09.
    assert holm([0.01, 0.02, 0.03, 0.04, 0.05]) == pytest.approx([0.05, 0.08, 0.09, 0.09, 0.09])


def test_holm_of_one_p_is_itself_and_of_none_is_empty() -> None:
    assert holm([0.03]) == [0.03]
    assert holm([]) == []


def _sample(seed: int, n: int = 40, loc: float = 100.0, scale: float = 10.0) -> np.ndarray:
    return np.random.default_rng(seed).normal(loc, scale, n)


def test_tost_equal_samples_are_equivalent() -> None:
    ref = _sample(1)
    treat = ref + np.random.default_rng(2).normal(0.0, 1.0, ref.size)
    result = tost(treat, ref)
    assert result.verdict == EQUIVALENT
    assert result.p_equivalence < 0.05
    assert result.margin == pytest.approx(0.05 * abs(ref.mean()))


def test_tost_shifted_samples_are_different() -> None:
    ref = _sample(1)
    treat = ref + 20.0 + np.random.default_rng(2).normal(0.0, 1.0, ref.size)
    result = tost(treat, ref)
    assert result.verdict == DIFFERENT
    assert result.p_equivalence > 0.05 and result.p_difference < 0.05


def test_tost_noisy_samples_are_inconclusive() -> None:
    ref = _sample(1, n=10)
    treat = ref + np.random.default_rng(3).normal(0.0, 40.0, ref.size)
    result = tost(treat, ref)
    assert result.verdict == INCONCLUSIVE


def test_tost_p_values_match_two_one_sided_t_tests() -> None:
    ref = _sample(4, n=15)
    treat = ref + np.random.default_rng(5).normal(1.0, 3.0, ref.size)
    result = tost(treat, ref, margin=0.05)
    d = treat - ref
    m = 0.05 * ref.mean()
    lower = scipy_stats.ttest_1samp(d, -m, alternative="greater").pvalue
    upper = scipy_stats.ttest_1samp(d, m, alternative="less").pvalue
    assert result.p_lower == pytest.approx(lower)
    assert result.p_upper == pytest.approx(upper)
    assert result.p_difference == pytest.approx(scipy_stats.ttest_rel(treat, ref).pvalue)


def test_tost_from_stats_matches_welch_and_recovers_sd() -> None:
    sd = sd_from_ci(2.0, 50)
    assert 2.0 == pytest.approx(scipy_stats.t.ppf(0.975, 49) * sd / math.sqrt(50))
    same = tost_from_stats(100.0, sd, 50, 100.5, sd, 50)
    assert same.verdict == EQUIVALENT
    far = tost_from_stats(130.0, sd, 50, 100.0, sd, 50)
    assert far.verdict == DIFFERENT
    welch = scipy_stats.ttest_ind_from_stats(130.0, sd, 50, 100.0, sd, 50, equal_var=False)
    assert far.p_difference == pytest.approx(welch.pvalue)
    wide = tost_from_stats(103.0, 60.0, 50, 100.0, 60.0, 50)
    assert wide.verdict == INCONCLUSIVE


def test_identical_runs_compare_as_equivalent_with_zero_difference() -> None:
    ref = _sample(7)
    result = paired_comparison(ref.copy(), ref)
    assert result.identical and result.tie
    assert result.difference.mean == 0.0
    assert (result.difference.low, result.difference.high) == (0.0, 0.0)
    assert result.ratio.mean == 1.0
    assert result.p_value == 1.0
    assert result.equivalence == EQUIVALENT


def test_all_zero_differences_give_p_one_without_warning() -> None:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert paired_t_p(np.zeros(10)) == 1.0
        assert paired_t_p(np.full(10, 2.0)) == 0.0


def test_paired_comparison_intervals_cover_the_shift() -> None:
    ref = _sample(8, n=50)
    treat = 0.8 * ref + np.random.default_rng(9).normal(0.0, 1.0, ref.size)
    result = paired_comparison(treat, ref)
    assert result.difference.low < treat.mean() - ref.mean() < result.difference.high
    assert result.ratio.low < 0.8 + 0.02 and result.ratio.high > 0.8 - 0.02
    assert result.ratio.high < 1.0
    assert result.equivalence == DIFFERENT
    assert result.p_value == pytest.approx(scipy_stats.ttest_rel(treat, ref).pvalue)
    again = paired_comparison(treat, ref)
    assert again == result  # a function of its values (fixed bootstrap seed)
    js = result.to_json()
    assert js["difference"]["ci_low"] == result.difference.low and js["equivalence"] == DIFFERENT


def test_paired_comparison_drops_incomplete_pairs_and_rejects_unequal_lengths() -> None:
    result = paired_comparison([1.0, math.nan, 3.0, 4.0], [1.0, 2.0, math.nan, 4.0])
    assert result.n == 2 and result.identical
    with pytest.raises(ValueError, match="length"):
        paired_comparison([1.0, 2.0], [1.0])


def test_ties_within_relative_tolerance_are_not_higher() -> None:
    a, b = 0.5866666666666667, 0.5866666666666666
    assert a > b  # the floating-point order the tie hides
    assert tied(a, b) and not greater(a, b)
    assert greater(0.59, 0.58) and not tied(0.59, 0.58)
    assert tied(0.0, 0.0) and not tied(math.nan, math.nan)
    assert not tied(1.0, 1.01, tolerance=1e-3) and tied(1.0, 1.01, tolerance=0.02)
    ref = np.array([a] * 5)
    assert paired_comparison(ref, np.array([b] * 5)).tie
