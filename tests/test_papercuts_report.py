"""Report papercuts: sections of methods a spec did not run, claim names, one wording for claims
whose entries were not run, ``oracles = 0``."""

from __future__ import annotations

import json

import pytest

import test_report
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.report import continuous, robustness
from landmark_rl.report.build import write_report
from landmark_rl.report.claim_rules import STEP_CLAIMS
from landmark_rl.report.render import NO_DISCOVERY_NOTE

NO_DISCOVERY_SPEC = test_report.SPEC.replace(
    '    "sarsa_landmark_mdd",\n    "sarsa_landmark_ddcf",\n', ""
)


@pytest.fixture
def without_discovery(tmp_path, monkeypatch):
    monkeypatch.setattr(test_report, "SPEC", NO_DISCOVERY_SPEC)
    store = test_report._fill(tmp_path / "results")
    md = write_report(store.root, figures=False)
    return md.read_text(), json.loads((store.root / "report.json").read_text())


def test_a_spec_without_mdd_or_ddcf_gets_notes_instead_of_empty_tables(without_discovery):
    text, _ = without_discovery
    assert "## Table 3" not in text and "## Identification" not in text
    assert NO_DISCOVERY_NOTE % "Table 3" in text
    assert NO_DISCOVERY_NOTE % "The identification section (Figures 4 and 5)" in text
    assert "| domain | method | CPU seconds" not in text


def test_the_cpu_claim_without_its_entries_is_not_computable_like_the_others(without_discovery):
    _, content = without_discovery
    verdicts = {c["id"]: c for c in content["claims"]}
    cpu = verdicts["ddcf_less_cpu"]
    assert cpu["verdict"] == verdicts["ddcf_more_precise"]["verdict"] == "not computable"
    assert set(cpu["missing_entries"]) == {"sarsa_landmark_mdd", "sarsa_landmark_ddcf"}


def test_a_spec_with_discovery_keeps_both_sections(tmp_path):
    store = test_report._fill(tmp_path / "results")
    text = write_report(store.root, figures=False).read_text()
    assert "## Table 3" in text and "## Identification" in text
    assert "is left out" not in text


def test_the_robustness_claim_table_names_claims_by_their_statement():
    claim = STEP_CLAIMS[0]
    section = {
        "domains": [
            {
                "domain": "four_rooms",
                "layouts": ["a", "b"],
                "runs_per_layout": 2,
                "effects": [],
                "claims": [
                    {
                        "id": claim.id,
                        "layouts_judged": 2,
                        "layouts_holding": 1,
                        "layouts_failing": 1,
                        "layouts_inconclusive": 0,
                        "fraction_holding": 0.5,
                        "committed_verdict": "holds",
                        "committed_typical": None,
                    }
                ],
            }
        ]
    }
    row = next(x for x in robustness.render(section) if x.startswith("| ") and "1/2" in x)
    assert row.startswith(f"| {claim.claim} |") and f"| {claim.id} |" not in row


def _continuous_report(with_bins: bool) -> dict:
    value = {"mean": 50.0, "ci95_half_width": 1.0}
    row = {"mean_steps": value, "last100_mean_steps": value, "last100_success_rate": value}
    algorithms = {"sarsa_lambda": dict(row)}
    if with_bins:
        algorithms["sarsa_landmark_ddcf"] = {
            **row,
            "landmarks_per_run": value,
            "identified_bins": [],
            "successful_discovery_episodes": 3,
        }
    return {
        "spec": "c",
        "description": "d",
        "runs": 2,
        "spec_hash": "h",
        "learning": {"alpha": 0.1},
        "last_episodes": 100,
        "domains": {
            "gym_x": {
                "target": "gym:MountainCar-v0",
                "observations": 10,
                "hidden_dimensions": [],
                "observed_dimensions": ["x"],
                "algorithms": algorithms,
            }
        },
    }


def test_the_continuous_report_leaves_out_empty_sections_with_a_note():
    text = continuous.markdown(_continuous_report(with_bins=False), figures=[])
    assert "## Identified bins" not in text and "Identified bins are left out" in text
    assert "## Figures" not in text
    full = continuous.markdown(_continuous_report(with_bins=True), figures=["figures/a.png"])
    assert "## Identified bins" in full and "## Figures" in full and "left out" not in full


def test_oracles_zero_means_no_oracle_runs_and_hashes_as_false():
    base = test_report.SPEC
    zero = parse_spec(base.replace("runs = 6", "runs = 6\noracles = 0"))
    off = parse_spec(base.replace("runs = 6", "runs = 6\noracles = false"))
    assert zero.oracles is False and zero.spec_hash == off.spec_hash
