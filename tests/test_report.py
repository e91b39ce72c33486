"""The report: statistics, tables, claims and the files written, from synthetic stored runs."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from landmark_rl.experiments.spec import parse_spec
from landmark_rl.experiments.store import RunAddress, RunRecord, RunStore
from landmark_rl.report.build import (
    CLOSE_GAP_FRACTION,
    build_report,
    out_of_range,
    write_report,
)
from landmark_rl.report.paper import PAPER_TABLE2
from landmark_rl.report.stats import curve_band, mean_ci, smooth, welch_less

SPEC = """
name = "synthetic"
root_seed = 3
runs = 6
domains = ["four_rooms", "zigzag"]
algorithms = [
    "sarsa_lambda",
    "sarsa_landmark",
    "sarsa_landmark_mdd",
    "sarsa_landmark_ddcf",
    "sarsa_landmark_none",
]
[episodes]
four_rooms = 50
zigzag = 60
"""

#: Mean steps per episode of the synthetic runs: landmarks help, DDCF is better than MDD, and
#: λ = 1 alone (no landmarks) brings most of the gain.
LEVELS = {
    "sarsa_lambda": 300.0,
    "sarsa_landmark": 100.0,
    "sarsa_landmark_mdd": 150.0,
    "sarsa_landmark_ddcf": 120.0,
    "sarsa_landmark_none": 130.0,
}


def _fill(root, levels=LEVELS, runs=None, skip=(), extra=None):
    spec = parse_spec(SPEC, source="synthetic.toml")
    store = RunStore(root, spec)
    store.prepare()
    rng = np.random.default_rng(0)
    for address in store.addresses():
        if (address.domain, address.algorithm) in skip or (
            runs is not None and address.run >= runs
        ):
            continue
        n = spec.episodes[address.domain]
        level = levels[address.algorithm]
        steps = np.maximum(1, rng.normal(level, level * 0.1, n)).astype(np.int64)
        data = {
            "steps": steps,
            "returns": -0.01 * steps.astype(np.float64),
            "success": rng.random(n) < 0.97,
        }
        timing = {"wall_seconds": 1.0, "learning_cpu_seconds": 0.5}
        if address.algorithm.endswith(("mdd", "ddcf")):
            ddcf = address.algorithm.endswith("ddcf")
            data |= {
                "discovery_mean_concepts": np.asarray(40.0),
                "discovery_mean_filtered_concepts": np.asarray(
                    12.0 + rng.random() if ddcf else 40.0
                ),
                "discovery_precision": np.asarray(0.6 + 0.1 * rng.random() if ddcf else 0.3),
                "discovery_recall": np.asarray(0.9 if ddcf else 0.8 + 0.05 * rng.random()),
            }
            timing["identification_cpu_seconds"] = 0.05 if ddcf else 0.2 + 0.01 * rng.random()
        if extra is not None:
            data |= extra(address)
        store.write(address, RunRecord(data=data, timing=timing))
    return store


@pytest.fixture
def filled(tmp_path):
    return _fill(tmp_path / "results")


# ----------------------------------------------------------------------------- statistics


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=60))
def test_mean_ci_is_the_student_t_interval(values):
    est = mean_ci(values)
    x = np.asarray(values)
    assert est.n == len(x)
    assert math.isclose(est.mean, x.mean(), rel_tol=1e-9, abs_tol=1e-9)
    sem = stats.sem(x)
    if sem > 0:
        low, high = stats.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=sem)
        assert math.isclose(est.low, low, rel_tol=1e-6, abs_tol=1e-6)
        assert math.isclose(est.high, high, rel_tol=1e-6, abs_tol=1e-6)


def test_mean_ci_edge_cases():
    assert mean_ci([]).n == 0
    one = mean_ci([3.0])
    assert one.mean == 3.0 and math.isnan(one.half_width) and not one.contains(3.0)
    with_nan = mean_ci([1.0, float("nan"), 3.0])
    assert with_nan.n == 2 and with_nan.mean == 2.0


def test_welch_less_direction_and_degenerate_samples():
    rng = np.random.default_rng(1)
    low, high = rng.normal(0, 1, 30), rng.normal(3, 1, 30)
    assert welch_less(low, high) < 0.001 < 0.999 < welch_less(high, low)
    assert welch_less([1, 1, 1], [2, 2, 2]) == 0.0
    assert welch_less([2, 2], [1, 1]) == 1.0
    assert math.isnan(welch_less([1.0], [2.0, 3.0]))


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0, 1e4), min_size=1, max_size=80), st.integers(1, 20))
def test_smooth_is_a_trailing_mean(values, window):
    out = smooth(np.asarray(values), window)
    for i in (0, len(values) // 2, len(values) - 1):
        expected = np.mean(values[max(0, i - window + 1) : i + 1])
        assert math.isclose(out[i], expected, rel_tol=1e-9, abs_tol=1e-6)


def test_curve_band_brackets_the_mean():
    curves = np.random.default_rng(2).random((5, 20))
    mean, low, high = curve_band(curves)
    assert np.all(low <= mean) and np.all(mean <= high)
    np.testing.assert_allclose(mean, curves.mean(axis=0))


# ----------------------------------------------------------------------------- tables, claims


def test_table2_matches_an_independent_computation(filled):
    content = build_report(filled.root).to_dict()
    rows = {(r["domain"], r["algorithm"]): r for r in content["table2"]}
    assert len(rows) == 10 and content["runs_found"] == content["runs_expected"] == 60
    for (domain, algorithm), row in rows.items():
        means = [
            filled.read(RunAddress(filled.spec_hash, domain, algorithm, i)).data["steps"].mean()
            for i in range(6)
        ]
        boot = stats.bootstrap(
            (np.asarray(means),), np.mean, n_resamples=9999, rng=np.random.default_rng(20190101)
        ).confidence_interval
        t_low, t_high = stats.t.interval(0.95, 5, loc=np.mean(means), scale=stats.sem(means))
        assert row["n"] == 6 and row["ci_method"] == "BCa bootstrap"
        assert math.isclose(row["ci_low"], boot.low, rel_tol=1e-9)
        assert math.isclose(row["ci_high"], boot.high, rel_tol=1e-9)
        assert math.isclose(row["t_ci_half_width"], (t_high - t_low) / 2, rel_tol=1e-9)
        assert 0.9 < row["success_rate"]["mean"] <= row["success_rate"]["ci_high"] <= 1.0
        paper = PAPER_TABLE2[domain].get(algorithm)
        if paper is None:  # the ablation is not in the paper
            assert algorithm == "sarsa_landmark_none" and row["paper_in_our_ci"] is None
            continue
        assert row["paper_mean"] == paper[0]
        assert row["paper_in_our_ci"] == (boot.low <= paper[0] <= boot.high)


def test_claims_hold_when_the_data_say_so(filled):
    verdicts = {c["id"]: c["verdict"] for c in build_report(filled.root).to_dict()["claims"]}
    assert verdicts == {
        "landmark_beats_sarsa": "holds",
        "automatic_beat_sarsa": "holds",
        "automatic_close_to_landmark": "holds",  # MDD closes 0.75 of the gap, DDCF 0.9
        # 150 and 120 against 100 steps, runs with little spread: clearly different.
        "automatic_no_significant_difference": "does not hold",
        "automatic_beat_landmark_large": "not measured",  # neither large domain is in the spec
        "ddcf_steps_le_mdd": "holds",
        "ddcf_less_cpu": "holds",
        "ddcf_more_precise": "holds",
        "ddcf_recall_generally_higher": "holds",
    }


def test_the_report_is_a_function_of_the_stored_runs(filled):
    """Same runs, same report: seeded bootstrap, no timing in any verdict on steps."""
    first, second = build_report(filled.root).to_dict(), build_report(filled.root).to_dict()
    for key in ("table2", "table3", "identification", "claims", "what_drives_the_gain"):
        assert first[key] == second[key]


def test_intervals_of_bounded_quantities_stay_in_range(tmp_path):
    """Recall 1 on every run but one (0.5), precision 0 on all but one: t intervals leave [0, 1]."""

    def extra(address):
        if not address.algorithm.endswith(("mdd", "ddcf")):
            return {}
        first = address.run == 0
        return {
            "discovery_recall": np.asarray(0.5 if first else 1.0),
            "discovery_precision": np.asarray(1.0 if first else 0.0),
        }

    store = _fill(tmp_path, extra=extra)
    content = build_report(store.root).to_dict()
    assert out_of_range(content) == []
    for row in content["identification"]:
        recall, precision = row["recall"], row["precision"]
        assert recall["mean"] == pytest.approx(11 / 12) and recall["ci_high"] <= 1.0
        assert precision["mean"] == pytest.approx(1 / 6) and precision["ci_low"] >= 0.0
        t_recall = mean_ci([0.5] + [1.0] * 5)
        assert t_recall.high > 1.0  # what the Student-t interval would have shown
    # The checker finds an interval out of range (it can fail).
    content["identification"][0]["recall"]["ci_high"] = 1.02
    assert len(out_of_range(content)) == 1


REPORT_JSON = Path(__file__).resolve().parents[1] / "docs" / "results" / "report.json"


def test_the_committed_report_has_every_claim_and_intervals_in_range():
    content = json.loads(REPORT_JSON.read_text())
    assert out_of_range(content) == []
    assert {r["domain"] for r in content["table2"] if r["algorithm"] == "sarsa_landmark_none"} == {
        r["domain"] for r in content["table2"]
    }
    ids = {c["id"] for c in content["claims"]}
    assert {"automatic_no_significant_difference", "automatic_beat_landmark_large"} <= ids
    assert all("paper_verdict" in c for c in content["claims"])


def test_claims_fail_when_the_data_say_so(tmp_path):
    levels = dict(LEVELS, sarsa_landmark=320.0, sarsa_landmark_mdd=100.0, sarsa_landmark_ddcf=305.0)
    claims = {c["id"]: c for c in build_report(_fill(tmp_path, levels).root).to_dict()["claims"]}
    assert claims["landmark_beats_sarsa"]["verdict"] == "does not hold"
    assert claims["automatic_beat_sarsa"]["verdict"] == "does not hold"  # DDCF is worse
    assert claims["ddcf_steps_le_mdd"]["verdict"] == "does not hold"
    ddcf_checks = [
        c for c in claims["automatic_beat_sarsa"]["checks"] if c["first"].endswith("ddcf")
    ]
    assert all(c["p_value"] is not None for c in ddcf_checks)


def test_close_to_uses_the_gap_fraction(tmp_path):
    # MDD closes (300 - 210) / (300 - 100) = 0.45 of the gap: below the threshold.
    levels = dict(LEVELS, sarsa_landmark_mdd=210.0)
    claim = next(
        c
        for c in build_report(_fill(tmp_path, levels).root).to_dict()["claims"]
        if c["id"] == "automatic_close_to_landmark"
    )
    assert claim["verdict"] == "does not hold"
    mdd = [c for c in claim["checks"] if c["algorithm"] == "sarsa_landmark_mdd"]
    for check in mdd:
        assert check["gap_closed"] < CLOSE_GAP_FRACTION and check["holds"] is False


def test_partial_results_are_reported_as_far_as_they_go(tmp_path):
    store = _fill(tmp_path, runs=1, skip={("zigzag", "sarsa_landmark_ddcf")})
    content = build_report(store.root).to_dict()
    assert content["runs_found"] == 9  # 2 domains x 5 algorithms x 1 run, one cell missing
    assert all(r["n"] == 1 and r["ci_low"] is None for r in content["table2"])
    assert all(r["ci_method"] == "none" and r["t_ci_half_width"] is None for r in content["table2"])
    verdicts = {c["id"]: c["verdict"] for c in content["claims"]}
    assert verdicts["landmark_beats_sarsa"] == "not measured"  # one run: no test possible
    # DDCF was not run on zigzag: every claim that needs it is not computable, never "holds".
    for cid in ("automatic_beat_sarsa", "ddcf_steps_le_mdd", "ddcf_more_precise"):
        assert verdicts[cid] == "not computable"


# ----------------------------------------------------------------------------- files


def test_write_report_writes_markdown_json_and_figures(filled):
    md = write_report(filled.root)
    text = md.read_text()
    for heading in (
        "## Claims of the paper",
        "## Table 1",
        "## Table 2",
        "## Table 3",
        "## Figures",
    ):
        assert heading in text
    assert "84.54 ± 6.69" in text  # the paper's value beside ours
    assert "## What drives the gain" in text and "| claim | our runs | paper's numbers |" in text
    assert "| SarsaLandmark, no landmarks (λ = 1) |" in text  # the wide Table 2's fifth column
    content = json.loads((filled.root / "report.json").read_text())
    assert {r["algorithm"] for r in content["table2"]} == set(LEVELS)
    ids = {c["id"] for c in content["claims"]}
    assert {"automatic_no_significant_difference", "automatic_beat_landmark_large"} <= ids
    for claim in content["claims"]:
        assert claim["verdict"] in ("holds", "does not hold", "not measured", "inconclusive")
        assert claim["paper_verdict"] in (
            "holds",
            "does not hold",
            "inconclusive",
            "not measured",
            "not computable",
        )
    gain = {r["domain"]: r for r in content["what_drives_the_gain"]}
    assert set(gain) == {"four_rooms", "zigzag"}
    for row in gain.values():  # (300 - 130) / (300 - 100), up to the runs' noise
        assert row["lambda_one_share"] == pytest.approx(0.85, abs=0.03)
        outcomes = {c["algorithm"]: c["outcome"] for c in row["versus_no_landmarks"]}
        assert outcomes == {
            "sarsa_landmark": "faster",
            "sarsa_landmark_mdd": "slower",
            "sarsa_landmark_ddcf": "faster",
        }
    figures = filled.root / "figures"
    for stem in (
        "figure4_cpu_time",
        "figure5_precision_recall",
        "learning_four_rooms",
        "learning_zigzag",
        "what_drives_the_gain",
    ):
        for ext in ("png", "svg"):
            assert (figures / f"{stem}.{ext}").stat().st_size > 1000
    for files in content["figures"].values():
        assert all((filled.root / f).exists() for f in files)


def test_report_cli_covers_every_spec_under_a_root(tmp_path):
    first = _fill(tmp_path / "results")
    other_spec = parse_spec(SPEC.replace("root_seed = 3", "root_seed = 4"))
    second = RunStore(tmp_path / "results", other_spec)
    second.prepare()
    result = subprocess.run(
        [sys.executable, "-m", "landmark_rl", "report", str(tmp_path / "results"), "--no-figures"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert (first.root / "report.md").exists() and (second.root / "report.md").exists()
    empty = json.loads((second.root / "report.json").read_text())
    assert empty["runs_found"] == 0 and empty["table2"] == []


def test_report_cli_rejects_a_directory_without_results(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "landmark_rl", "report", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    assert result.stderr.strip() == f"error: {tmp_path}: no results found (no */manifest.json)"


def test_episode_counts_that_differ_from_the_papers_are_said_beside_every_paper_comparison(filled):
    content = build_report(filled.root).to_dict()
    # The synthetic spec runs 50 and 60 episodes where the paper runs 2000 and 10000.
    assert content["episodes_differ_from_paper"] == {
        "four_rooms": {"episodes": 50, "paper_episodes": 2000},
        "zigzag": {"episodes": 60, "paper_episodes": 10000},
    }
    judged = [c for c in content["claims"] if c["paper_verdict"] != "not computable"]
    assert judged and all("4 rooms 50 (paper 2000)" in c["paper_episodes_note"] for c in judged)
    from landmark_rl.report.render import render_markdown

    text = render_markdown(content)
    rows = {c["claim"]: c for c in content["claims"]}
    claims_table = [line for line in text.splitlines() if line[2:].split(" | ")[0] in rows]
    assert len(claims_table) == len(rows)
    for line in claims_table:
        claim = rows[line[2:].split(" | ")[0]]
        noted = "episodes per run differ from the paper's" in line
        assert noted == (claim["paper_verdict"] != "not computable"), line
    assert "Beside the paper's values: episodes per run differ" in text
