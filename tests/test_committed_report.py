"""The committed report (docs/results/report.json) is reproduced by the code as it is now: the
same spec hash (so the same normalised spec, results schema and domain fingerprints), the same
Table 1, for a few runs the same identified landmarks at the same episodes, findings that
regenerate from its numbers, and (when a quick reproduction is at hand) verdicts a quick run does
not contradict.

A committed report made under the former seeding design (no ``seeding`` in its spec: independent
streams per entry) cannot match the packaged spec, which uses common random numbers: these tests
then fail with a message saying so — the remedy is to rerun the full reproduction and commit
docs/results, never to edit the committed numbers."""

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


#: Where ``make reproduce`` (the quick spec) leaves its report, if a user ran it.
QUICK_REPORT = Path(__file__).resolve().parents[1] / "results" / "quick" / "report.json"
#: Claims whose verdict rests on CPU timings: measured, so allowed to differ between runs.
CPU_TIMED = {"ddcf_less_cpu"}

STALE = (
    "docs/results/report.json was made under the former seeding design (per_algorithm: no "
    "'seeding' in its spec), but the packaged paper spec uses common random numbers "
    "(seeding = 'common'): rerun `landmark-rl reproduce --full` and commit docs/results"
)


@pytest.fixture(scope="module")
def committed():
    return json.loads(REPORT.read_text(encoding="utf-8"))


@pytest.fixture
def report(committed):
    """The committed report, failing (with what to do) when it predates the seeding design."""
    if committed.get("spec", {}).get("seeding") != load_packaged_spec(committed["name"]).seeding:
        pytest.fail(STALE)
    return committed


def test_the_spec_hash_is_the_committed_one(report):
    spec = load_packaged_spec(report["name"])
    assert spec.spec_hash == report["spec_hash"]


def test_table1_is_the_committed_one(committed):
    for row in committed["table1"]:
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


def test_the_findings_regenerate_from_the_committed_numbers(report):
    from landmark_rl.report.findings import findings, resolve

    assert report.get("findings"), "the committed report has no findings"
    assert findings(report) == report["findings"]
    for sentence in report["findings"]:
        for value in sentence["values"]:
            assert resolve(report, value["path"]) == value["value"]
            assert value["shown"] in sentence["text"]


@pytest.mark.skipif(not QUICK_REPORT.exists(), reason="no quick reproduction (make reproduce)")
def test_a_quick_reproduction_does_not_contradict_the_committed_verdicts(report):
    """Agreement: no claim that is not CPU-timed holds in one and does not hold in the other;
    "inconclusive" in the quick run (10 runs per cell) is not a disagreement."""
    from landmark_rl.report.claim_rules import disagreements

    quick = json.loads(QUICK_REPORT.read_text(encoding="utf-8"))
    found = [
        d for d in disagreements(quick["claims"], report["claims"]) if d["id"] not in CPU_TIMED
    ]
    assert found == []
