"""Claim rules on hand-made step tables and on the paper's own Table 2; intervals in range."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from landmark_rl.report import claim_rules as rules
from landmark_rl.report.claim_rules import (
    DDCF,
    FAILS,
    HOLDS,
    LANDMARK,
    MDD,
    NOT_COMPUTABLE,
    NOT_MEASURED,
    SARSA,
    Sample,
    paper_table,
    step_claims,
    welch_p,
)
from landmark_rl.report.paper import PAPER_TABLE2
from landmark_rl.report.plots import curve_limits
from landmark_rl.report.stats import bootstrap_ci, mean_ci, positive_curve_band

DOMAINS = list(PAPER_TABLE2)


def by_id(claims):
    return {c["id"]: c for c in claims}


def table(cells, sd=5.0, n=50):
    """A hand-made step table: {(domain, algorithm): mean} with one SD and n for every cell."""
    return {key: Sample(mean, sd, n) for key, mean in cells.items()}


# ----------------------------------------------------------------------------- summaries


def test_sd_is_recovered_from_a_student_t_interval():
    x = np.random.default_rng(0).normal(100, 17, 50)
    half = stats.t.ppf(0.975, 49) * stats.sem(x)
    sample = Sample.from_ci(x.mean(), half, 50)
    assert sample.sd == pytest.approx(x.std(ddof=1), rel=1e-12)
    # The paper's four_rooms Sarsa(λ) cell: 84.54 ± 6.69 over 50 runs.
    paper = paper_table()[("four_rooms", SARSA)]
    assert paper.n == 50 and paper.sd == pytest.approx(6.69 * math.sqrt(50) / 2.00958, rel=1e-4)
    with pytest.raises(ValueError, match="n >= 2"):
        Sample.from_ci(1.0, 1.0, 1)


@pytest.mark.parametrize("alternative", ["less", "greater", "two-sided"])
def test_welch_from_summaries_equals_welch_on_the_runs(alternative):
    rng = np.random.default_rng(1)
    a, b = rng.normal(50, 5, 12), rng.normal(54, 9, 20)
    expected = stats.ttest_ind(a, b, equal_var=False, alternative=alternative).pvalue
    assert welch_p(Sample.of(a), Sample.of(b), alternative) == pytest.approx(expected, rel=1e-9)


def test_welch_from_summaries_edge_cases():
    assert math.isnan(welch_p(Sample(1.0, math.nan, 1), Sample(2.0, 1.0, 5), "less"))
    assert welch_p(Sample(1.0, 0.0, 3), Sample(2.0, 0.0, 3), "less") == 0.0
    assert welch_p(Sample(1.0, 0.0, 3), Sample(1.0, 0.0, 3), "two-sided") == 1.0
    assert Sample.of([math.nan]) is None


# ----------------------------------------------------------------------------- the paper's table


def test_rules_on_the_papers_table2():
    claims = by_id(step_claims(paper_table(), DOMAINS))
    assert {k: c["paper_verdict"] for k, c in claims.items()} == {
        "landmark_beats_sarsa": HOLDS,
        "automatic_beat_sarsa": HOLDS,
        "automatic_close_to_landmark": HOLDS,
        # The paper's own numbers contradict its §4.3 sentence everywhere but on four_rooms.
        "automatic_no_significant_difference": FAILS,
        "automatic_beat_landmark_large": HOLDS,
        "ddcf_steps_le_mdd": HOLDS,
    }
    same = {
        (c["domain"], c["algorithm"]): c["holds"]
        for c in claims["automatic_no_significant_difference"]["paper_checks"]
    }
    assert same == {(d, a): d == "four_rooms" for d in DOMAINS for a in (MDD, DDCF)}
    gaps = [c["gap_closed"] for c in claims["automatic_close_to_landmark"]["paper_checks"]]
    assert min(gaps) == pytest.approx((150.08 - 85.21) / (150.08 - 48.76))  # 0.64, MDD office
    large = claims["automatic_beat_landmark_large"]["paper_checks"]
    assert {c["domain"] for c in large} == {"large_landmark_grid", "elevator_escape"}


def test_welch_on_the_paper_by_hand():
    """elevator_escape, MDD 376.78 ± 5.97 vs SarsaLandmark 412.35 ± 7.20, n = 50: by hand."""
    t975 = stats.t.ppf(0.975, 49)
    s1, s2 = 5.97 * math.sqrt(50) / t975, 7.20 * math.sqrt(50) / t975
    v1, v2 = s1**2 / 50, s2**2 / 50
    t = (376.78 - 412.35) / math.sqrt(v1 + v2)
    dof = (v1 + v2) ** 2 / (v1**2 / 49 + v2**2 / 49)
    p_two = 2 * stats.t.sf(abs(t), dof)
    check = next(
        c
        for c in by_id(step_claims(paper_table(), DOMAINS))["automatic_no_significant_difference"][
            "paper_checks"
        ]
        if c["domain"] == "elevator_escape" and c["algorithm"] == MDD
    )
    assert check["p_value_two_sided"] == pytest.approx(p_two, rel=1e-9) and p_two < 1e-9


def test_paper_verdict_covers_the_same_domains_as_ours():
    ours = table({("four_rooms", a): m for a, m in ((SARSA, 90), (LANDMARK, 70), (MDD, 71))})
    claims = by_id(step_claims(ours, ["four_rooms"]))
    nsd = claims["automatic_no_significant_difference"]
    assert nsd["verdict"] == HOLDS and nsd["paper_verdict"] == HOLDS  # four_rooms only
    assert {c["domain"] for c in nsd["paper_checks"]} == {"four_rooms"}
    large = claims["automatic_beat_landmark_large"]
    assert large["verdict"] == large["paper_verdict"] == NOT_MEASURED  # out of scope here


# ----------------------------------------------------------------------------- hand-made tables


def test_no_significant_difference_rule():
    base = {("d", SARSA): 300.0, ("d", LANDMARK): 100.0}
    close = by_id(step_claims(table({**base, ("d", MDD): 101.0, ("d", DDCF): 99.0}), ["d"]))
    assert close["automatic_no_significant_difference"]["verdict"] == HOLDS
    far = by_id(step_claims(table({**base, ("d", MDD): 101.0, ("d", DDCF): 110.0}), ["d"]))
    claim = far["automatic_no_significant_difference"]
    assert claim["verdict"] == FAILS
    assert [c["holds"] for c in claim["checks"]] == [True, False]  # MDD then DDCF
    # Better than SarsaLandmark is a significant difference too (two-sided).
    better = by_id(step_claims(table({**base, ("d", MDD): 80.0, ("d", DDCF): 100.0}), ["d"]))
    assert better["automatic_no_significant_difference"]["verdict"] == FAILS
    one_run = by_id(step_claims(table({**base, ("d", MDD): 100.0}, n=1), ["d"]))
    assert one_run["automatic_no_significant_difference"]["verdict"] == NOT_MEASURED
    assert by_id(step_claims({}, ["d"]))["automatic_no_significant_difference"]["verdict"] == (
        NOT_MEASURED
    )


def test_beat_landmark_in_the_large_problems_rule():
    cells = {}
    for d in ("large_landmark_grid", "elevator_escape", "zigzag"):
        cells |= {(d, SARSA): 900.0, (d, LANDMARK): 400.0, (d, MDD): 350.0, (d, DDCF): 360.0}
    domains = ["large_landmark_grid", "elevator_escape", "zigzag"]
    assert by_id(step_claims(table(cells), domains))["automatic_beat_landmark_large"][
        "verdict"
    ] == (HOLDS)
    # zigzag is not a large problem: losing there changes nothing.
    cells[("zigzag", MDD)] = 800.0
    claim = by_id(step_claims(table(cells), domains))["automatic_beat_landmark_large"]
    assert claim["verdict"] == HOLDS and len(claim["checks"]) == 4
    # Faster but not significantly (1 step, SD 5, n = 50) does not count.
    cells[("elevator_escape", DDCF)] = 399.0
    claim = by_id(step_claims(table(cells), domains))["automatic_beat_landmark_large"]
    assert claim["verdict"] == FAILS
    failing = [c for c in claim["checks"] if not c["holds"]]
    assert [(c["domain"], c["better"]) for c in failing] == [("elevator_escape", DDCF)]


def test_close_and_le_rules():
    cells = {("d", SARSA): 300.0, ("d", LANDMARK): 100.0, ("d", MDD): 190.0, ("d", DDCF): 210.0}
    claims = by_id(step_claims(table(cells), ["d", "zigzag"]))
    close = claims["automatic_close_to_landmark"]
    assert [c["gap_closed"] for c in close["checks"]] == pytest.approx([0.55, 0.45])
    assert close["verdict"] == FAILS
    assert "Looser than what §4.3 states" in close["rule"]
    zig = {("zigzag", MDD): 500.0, ("zigzag", DDCF): 400.0}
    assert by_id(step_claims(table(zig), ["zigzag"]))["ddcf_steps_le_mdd"]["verdict"] == HOLDS
    zig[("zigzag", DDCF)] = 501.0
    assert by_id(step_claims(table(zig), ["zigzag"]))["ddcf_steps_le_mdd"]["verdict"] == FAILS


def test_paper_verdicts_of_the_other_claims():
    claims = [{"id": i} for i in rules.NOT_COMPUTABLE_REASONS] + [
        {"id": "ddcf_fewer_concepts"},
        {"id": "some_future_claim"},
        {"id": "landmark_beats_sarsa", "paper_verdict": HOLDS},
    ]
    out = by_id(rules.add_paper_verdicts(claims, DOMAINS))
    concepts = out["ddcf_fewer_concepts"]
    assert concepts["paper_verdict"] == HOLDS and len(concepts["paper_checks"]) == 5  # Table 3
    for cid in ("ddcf_less_cpu", "ddcf_more_precise", "ddcf_recall_generally_higher"):
        assert out[cid]["paper_verdict"] == NOT_COMPUTABLE and "Figure" in out[cid]["paper_note"]
    assert out["some_future_claim"]["paper_verdict"] == NOT_COMPUTABLE
    assert out["landmark_beats_sarsa"]["paper_verdict"] == HOLDS  # left alone
    assert all(c["paper_verdict"] in rules.VERDICTS for c in out.values())


# ----------------------------------------------------------------------------- intervals


@pytest.mark.parametrize(
    ("values", "bounds"),
    [
        ([1.0] * 9 + [0.5], (0.0, 1.0)),  # recall: all 1 but one
        ([0.0] * 9 + [1.0], (0.0, 1.0)),  # precision: all 0 but one
        ([1.0, 1.0, 0.2], (0.0, 1.0)),
        ([0.99, 1.0, 1.0, 0.98, 1.0], (0.0, 1.0)),  # success rates
        ([1.0, 1.0, 1.0, 1.0, 600.0], (1.0, math.inf)),  # skewed steps
    ],
)
def test_bootstrap_intervals_stay_in_range(values, bounds):
    est = bootstrap_ci(values, bounds)
    assert est.n == len(values) and est.method.endswith("bootstrap")
    assert bounds[0] <= est.low <= est.mean <= est.high <= bounds[1]
    assert est.low < est.high
    assert bootstrap_ci(values, bounds) == est  # seeded: the report is deterministic


def test_the_t_interval_leaves_the_range_where_the_bootstrap_does_not():
    """The case of the issue: recall 0.95 ± 0.11 from one run at 0.5 among nine at 1.0."""
    values = [1.0] * 9 + [0.5]
    assert mean_ci(values).high > 1.0
    assert bootstrap_ci(values, (0.0, 1.0)).high <= 1.0


def test_bootstrap_degenerate_and_tiny_samples():
    assert bootstrap_ci([]).n == 0
    one = bootstrap_ci([0.3])
    assert one.n == 1 and math.isnan(one.low) and not one.contains(0.3)
    same = bootstrap_ci([0.7] * 6, (0.0, 1.0))
    assert same.low == same.high == same.mean == pytest.approx(0.7) and same.method == "degenerate"
    assert bootstrap_ci([1.0, math.nan, 3.0]).n == 2


def test_curve_bands_stay_on_the_log_axis():
    rng = np.random.default_rng(3)
    # Three very different runs: a t band on the raw values reaches below zero.
    curves = np.vstack([np.full(50, 2.0), np.full(50, 3.0), rng.uniform(2000, 5000, 50)])
    raw_half = stats.t.ppf(0.975, 2) * curves.std(axis=0, ddof=1) / math.sqrt(3)
    assert np.all(curves.mean(axis=0) - raw_half < 0)
    mean, low, high = positive_curve_band(curves, floor=1.0)
    assert np.all(low >= 1.0) and np.all(low <= mean) and np.all(mean <= high)
    bottom, top = curve_limits(float(low.min()), float(high.max()))
    assert 0 < bottom <= low.min() and high.max() <= top
    _, low, high = positive_curve_band(curves, floor=1.0, ceiling=5000.0)
    assert np.all(high <= 5000.0) and np.all(low >= 1.0)  # no band above max_steps either
