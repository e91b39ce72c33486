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
    INCONCLUSIVE,
    LANDMARK,
    MDD,
    NOT_COMPUTABLE,
    NOT_MEASURED,
    SARSA,
    PairedRuns,
    judge_family,
    step_claims,
)
from landmark_rl.report.paper import PAPER_TABLE2
from landmark_rl.report.plots import curve_limits
from landmark_rl.report.stats import (
    DIFFERENT,
    EQUIVALENT,
    bootstrap_ci,
    mean_ci,
    positive_curve_band,
)

DOMAINS = list(PAPER_TABLE2)


def by_id(claims):
    return {c["id"]: c for c in claims}


def runs(cells, n=30, shared=20.0, own=2.0, seed=0):
    """Hand-made paired runs: {(domain, algorithm): mean}; every run index of a domain shares a
    noise term (as common random numbers do), and each run adds its own noise."""
    rng = np.random.default_rng(seed)
    common = {d: rng.normal(0.0, shared, n) for d, _ in cells}
    return PairedRuns(
        {
            (d, a): dict(enumerate(mean + common[d] + rng.normal(0.0, own, n)))
            for (d, a), mean in cells.items()
        }
    )


# ----------------------------------------------------------------------------- the paper's table


def test_rules_on_the_papers_table2():
    claims = by_id(step_claims(PairedRuns({}), DOMAINS))
    assert {k: c["paper_verdict"] for k, c in claims.items()} == {
        "landmark_beats_sarsa": HOLDS,
        "automatic_beat_sarsa": HOLDS,
        # MDD on four_rooms: 72.22 ± 5.0 vs 71.25 ± 5.1 — the data cannot show the excess is
        # below half the gap (6.65 steps).
        "automatic_close_to_landmark": INCONCLUSIVE,
        # The paper's own numbers contradict its §4.3 sentence everywhere but on four_rooms,
        # where its 50 runs cannot show equivalence within ±5% either.
        "automatic_no_significant_difference": FAILS,
        "automatic_beat_landmark_large": HOLDS,
        "ddcf_steps_le_mdd": HOLDS,
    }
    outcomes = {
        (c["domain"], c["algorithm"]): c["outcome"]
        for c in claims["automatic_no_significant_difference"]["paper_checks"]
    }
    assert outcomes == {
        (d, a): INCONCLUSIVE if d == "four_rooms" else DIFFERENT
        for d in DOMAINS
        for a in (MDD, DDCF)
    }
    gaps = [c["gap_closed"] for c in claims["automatic_close_to_landmark"]["paper_checks"]]
    assert min(gaps) == pytest.approx((150.08 - 85.21) / (150.08 - 48.76))  # 0.64, MDD office
    large = claims["automatic_beat_landmark_large"]["paper_checks"]
    assert {c["domain"] for c in large} == {"large_landmark_grid", "elevator_escape"}
    assert all(c["test"].startswith("Welch") for c in large)
    # Our side has no runs: every claim is not computable, never "holds".
    assert {c["verdict"] for c in claims.values()} == {NOT_COMPUTABLE}


def test_welch_on_the_paper_by_hand():
    """elevator_escape, MDD 376.78 ± 5.97 vs SarsaLandmark 412.35 ± 7.20, n = 50: by hand."""
    t975 = stats.t.ppf(0.975, 49)
    s1, s2 = 5.97 * math.sqrt(50) / t975, 7.20 * math.sqrt(50) / t975
    v1, v2 = s1**2 / 50, s2**2 / 50
    t = (376.78 - 412.35) / math.sqrt(v1 + v2)
    dof = (v1 + v2) ** 2 / (v1**2 / 49 + v2**2 / 49)
    p_two = 2 * stats.t.sf(abs(t), dof)
    claim = by_id(step_claims(PairedRuns({}), DOMAINS))["automatic_no_significant_difference"]
    check = next(
        c
        for c in claim["paper_checks"]
        if c["domain"] == "elevator_escape" and c["algorithm"] == MDD
    )
    assert check["p_value"] == pytest.approx(p_two, rel=1e-9) and p_two < 1e-9
    # TOST by hand: the larger one-sided p of |d| < 0.05 × 412.35.
    m = 0.05 * 412.35
    se = math.sqrt(v1 + v2)
    d = 376.78 - 412.35
    tost = max(stats.t.sf((d + m) / se, dof), stats.t.cdf((d - m) / se, dof))
    assert check["p_equivalence"] == pytest.approx(tost, rel=1e-9)


def test_paper_verdict_covers_the_same_domains_as_ours():
    ours = runs(
        {("four_rooms", a): m for a, m in ((SARSA, 90), (LANDMARK, 70), (MDD, 70.5), (DDCF, 70.2))}
    )
    claims = by_id(step_claims(ours, ["four_rooms"]))
    nsd = claims["automatic_no_significant_difference"]
    assert nsd["verdict"] == HOLDS and nsd["paper_verdict"] == INCONCLUSIVE  # four_rooms only
    assert {c["domain"] for c in nsd["paper_checks"]} == {"four_rooms"}
    large = claims["automatic_beat_landmark_large"]
    assert large["verdict"] == large["paper_verdict"] == NOT_MEASURED  # out of scope here


# ----------------------------------------------------------------------------- hand-made runs


def test_no_significant_difference_is_an_equivalence_verdict():
    base = {("d", SARSA): 300.0, ("d", LANDMARK): 100.0}
    same = by_id(step_claims(runs({**base, ("d", MDD): 100.5, ("d", DDCF): 99.5}), ["d"]))
    claim = same["automatic_no_significant_difference"]
    assert claim["verdict"] == HOLDS
    assert [c["outcome"] for c in claim["checks"]] == [EQUIVALENT, EQUIVALENT]
    far = by_id(step_claims(runs({**base, ("d", MDD): 100.5, ("d", DDCF): 130.0}), ["d"]))
    claim = far["automatic_no_significant_difference"]
    assert claim["verdict"] == FAILS
    assert [c["outcome"] for c in claim["checks"]] == [EQUIVALENT, DIFFERENT]
    noisy = runs({**base, ("d", MDD): 103.0, ("d", DDCF): 97.0}, n=5, own=40.0, seed=3)
    claim = by_id(step_claims(noisy, ["d"]))["automatic_no_significant_difference"]
    assert claim["verdict"] == INCONCLUSIVE
    assert {c["outcome"] for c in claim["checks"]} == {INCONCLUSIVE}


def test_identical_runs_are_equivalent_with_difference_zero():
    base = runs({("d", SARSA): 300.0, ("d", LANDMARK): 100.0})
    cells = dict(base.cells)
    cells[("d", MDD)] = dict(cells[("d", LANDMARK)])
    cells[("d", DDCF)] = dict(cells[("d", LANDMARK)])
    claim = by_id(step_claims(PairedRuns(cells), ["d"]))["automatic_no_significant_difference"]
    for check in claim["checks"]:
        assert check["outcome"] == EQUIVALENT
        assert check["effect"]["difference"]["mean"] == 0.0
        assert check["effect"]["identical"] is True


def test_beat_landmark_in_the_large_problems_rule():
    cells = {}
    for d in ("large_landmark_grid", "elevator_escape", "zigzag"):
        cells |= {(d, SARSA): 900.0, (d, LANDMARK): 400.0, (d, MDD): 350.0, (d, DDCF): 360.0}
    domains = ["large_landmark_grid", "elevator_escape", "zigzag"]
    claim = by_id(step_claims(runs(cells), domains))["automatic_beat_landmark_large"]
    assert claim["verdict"] == HOLDS
    # zigzag is not a large problem: losing there changes nothing.
    cells[("zigzag", MDD)] = 800.0
    claim = by_id(step_claims(runs(cells), domains))["automatic_beat_landmark_large"]
    assert claim["verdict"] == HOLDS and len(claim["checks"]) == 4
    # As fast as SarsaLandmark within ±5% (own noise SD 5) is no win: equivalent, so it fails.
    cells[("elevator_escape", DDCF)] = 401.0
    claim = by_id(step_claims(runs(cells, own=5.0), domains))["automatic_beat_landmark_large"]
    assert claim["verdict"] == FAILS
    failing = [c for c in claim["checks"] if c["holds"] is False]
    assert [(c["domain"], c["first"]) for c in failing] == [("elevator_escape", DDCF)]
    assert all("p_value_adjusted" in c and "effect" in c for c in claim["checks"])


def test_close_and_le_rules():
    cells = {("d", SARSA): 300.0, ("d", LANDMARK): 100.0, ("d", MDD): 190.0, ("d", DDCF): 210.0}
    claims = by_id(step_claims(runs(cells), ["d"]))
    close = claims["automatic_close_to_landmark"]
    assert [c["gap_closed"] for c in close["checks"]] == pytest.approx([0.55, 0.45], abs=0.01)
    assert [c["outcome"] for c in close["checks"]] == ["close", "not close"]
    assert close["verdict"] == FAILS
    assert "Looser than what §4.3 states" in close["rule"]
    zig = {("zigzag", MDD): 500.0, ("zigzag", DDCF): 400.0}
    assert by_id(step_claims(runs(zig), ["zigzag"]))["ddcf_steps_le_mdd"]["verdict"] == HOLDS
    zig[("zigzag", DDCF)] = 501.0  # equal within ±5%: "≤" holds
    assert by_id(step_claims(runs(zig), ["zigzag"]))["ddcf_steps_le_mdd"]["verdict"] == HOLDS
    zig[("zigzag", DDCF)] = 600.0
    assert by_id(step_claims(runs(zig), ["zigzag"]))["ddcf_steps_le_mdd"]["verdict"] == FAILS


def test_a_claim_whose_entries_were_not_run_is_not_computable():
    # A spec without MDD: DDCF alone beating Sarsa(λ) must not make the claim hold.
    cells = {("d", SARSA): 300.0, ("d", LANDMARK): 100.0, ("d", DDCF): 110.0}
    claims = by_id(step_claims(runs(cells), ["d"]))
    claim = claims["automatic_beat_sarsa"]
    assert claim["verdict"] == NOT_COMPUTABLE and claim["missing_entries"] == [MDD]
    assert claims["landmark_beats_sarsa"]["verdict"] == HOLDS
    for cid in ("automatic_close_to_landmark", "automatic_no_significant_difference"):
        assert claims[cid]["verdict"] == NOT_COMPUTABLE


def test_holm_adjusted_p_decides_the_check():
    def check(p):
        return {
            "domain": "d", "first": DDCF, "second": MDD, "relation": "lower",
            "mean_first": 1.0, "mean_second": 2.0, "p_value": p, "p_other": 0.99,
            "p_equivalence": 0.9,
        }  # fmt: skip

    alone = [check(0.03)]
    judge_family(alone)
    assert alone[0]["holds"] is True and alone[0]["p_value_adjusted"] == pytest.approx(0.03)
    family = [check(0.03), check(0.04)]
    judge_family(family)
    # Holm: 2 × 0.03 = 0.06, max(0.06, 1 × 0.04) = 0.06: neither is significant any more.
    assert [c["p_value_adjusted"] for c in family] == pytest.approx([0.06, 0.06])
    assert [c["outcome"] for c in family] == [INCONCLUSIVE, INCONCLUSIVE]


def test_higher_is_tie_safe():
    a, b = 0.5866666666666667, 0.5866666666666666
    source = PairedRuns(
        {("d", DDCF): {i: a for i in range(5)}, ("d", MDD): {i: b for i in range(5)}}
    )
    checks = [rules.compare_check(source, "d", DDCF, MDD, "higher")]
    judge_family(checks)
    assert checks[0]["holds"] is False and checks[0]["outcome"] == "no"


def test_paper_verdicts_of_the_other_claims():
    claims = [{"id": i} for i in rules.NOT_COMPUTABLE_REASONS] + [
        {"id": "some_future_claim"},
        {"id": "landmark_beats_sarsa", "paper_verdict": HOLDS},
    ]
    out = by_id(rules.add_paper_verdicts(claims, DOMAINS))
    for cid in ("ddcf_less_cpu", "ddcf_more_precise", "ddcf_recall_generally_higher"):
        assert out[cid]["paper_verdict"] == NOT_COMPUTABLE and "Figure" in out[cid]["paper_note"]
    assert out["some_future_claim"]["paper_verdict"] == NOT_COMPUTABLE
    assert out["landmark_beats_sarsa"]["paper_verdict"] == HOLDS  # left alone
    assert all(c["paper_verdict"] in rules.VERDICTS for c in out.values())


def test_only_holds_against_does_not_hold_is_a_disagreement():
    ours = [{"id": "a", "verdict": HOLDS}, {"id": "b", "verdict": INCONCLUSIVE},
            {"id": "c", "verdict": FAILS}]  # fmt: skip
    other = [{"id": "a", "verdict": FAILS}, {"id": "b", "verdict": HOLDS},
             {"id": "c", "verdict": FAILS}]  # fmt: skip
    assert rules.disagreements(ours, other) == [
        {"id": "a", "verdict": HOLDS, "other_verdict": FAILS}
    ]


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
