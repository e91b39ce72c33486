"""The committed report (docs/results/report.json) is reproduced by the code as it is now: the
same spec hash (so the same normalised spec, results schema and domain fingerprints), the same
Table 1, and, for a few runs, the same identified landmarks at the same episodes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from landmark_rl.agents import learn
from landmark_rl.domains import load_domain
from landmark_rl.experiments.spec import load_packaged_spec
from landmark_rl.experiments.store import RunAddress
from landmark_rl.experiments.worker import run_params, run_seed

REPORT = Path(__file__).resolve().parents[1] / "docs" / "results" / "report.json"

pytestmark = pytest.mark.skipif(not REPORT.exists(), reason="no committed report")


@pytest.fixture(scope="module")
def report():
    return json.loads(REPORT.read_text(encoding="utf-8"))


def test_the_spec_hash_is_the_committed_one(report):
    spec = load_packaged_spec(report["name"])
    assert spec.spec_hash == report["spec_hash"]


def test_table1_is_the_committed_one(report):
    for row in report["table1"]:
        model = load_domain(row["domain"])
        assert (model.n_states, model.n_actions, model.n_observations) == (
            row["states"],
            row["actions"],
            row["observations"],
        )
        assert len(model.landmark_states) == row["landmarks"]


@pytest.mark.parametrize(
    ("domain", "algorithm", "run"),
    [
        ("four_rooms", "sarsa_landmark_mdd", 0),
        ("four_rooms", "sarsa_landmark_ddcf", 0),
        ("virtual_office", "sarsa_landmark_ddcf", 3),
    ],
)
def test_identified_landmarks_are_the_committed_ones(report, domain, algorithm, run):
    spec = load_packaged_spec(report["name"])
    (row,) = [
        r
        for r in report["identification_timeline"]
        if r["domain"] == domain and r["algorithm"] == algorithm
    ]
    committed = {(e, o) for r, e, o in row["true"] + row["false"] if r == run}
    learning, discovery = run_params(spec, algorithm)
    result = learn(
        load_domain(domain),
        algorithm,
        episodes=spec.episodes[domain],
        seed=run_seed(spec, RunAddress(spec.spec_hash, domain, algorithm, run)),
        params=learning,
        discovery=discovery,
        progress=False,
    )
    ours = {(int(e), int(o)) for o, e in result.landmark_episodes.items()}
    assert committed and ours == committed
