"""The findings that open report.md are built from report.json's numbers: regenerated from the
written report.json they come out the same, and every number they quote is the value at its path,
shown as the text says."""

from __future__ import annotations

import json

import numpy as np
import pytest

from landmark_rl.experiments.spec import parse_spec
from landmark_rl.experiments.store import RunRecord, RunStore
from landmark_rl.report.build import write_report
from landmark_rl.report.findings import findings, resolve

SPEC = """
name = "findings"
root_seed = 3
runs = 8
domains = ["four_rooms", "zigzag"]
algorithms = ["sarsa_lambda", "sarsa_landmark", "sarsa_landmark_mdd", "sarsa_landmark_ddcf",
              "sarsa_landmark_none"]
discovery_presets = ["paper", "improved"]
[episodes]
four_rooms = 50
zigzag = 60
"""

LEVELS = {
    "sarsa_lambda": 300.0,
    "sarsa_landmark": 100.0,
    "sarsa_landmark_mdd": 150.0,
    "sarsa_landmark_ddcf": 120.0,
    "sarsa_landmark_none": 130.0,
    "sarsa_landmark_mdd_improved": 128.0,
    "sarsa_landmark_ddcf_improved": 131.0,
}


def _fill(root, algorithms=None):
    text = SPEC
    if algorithms is not None:
        text = text.replace(
            text[text.index("algorithms") : text.index("discovery_presets")],
            f"algorithms = {json.dumps(algorithms)}\n",
        )
    spec = parse_spec(text, source="findings.toml")
    store = RunStore(root, spec)
    store.prepare()
    for address in store.addresses():
        rng = np.random.default_rng([address.run, len(address.algorithm)])
        n = spec.episodes[address.domain]
        level = LEVELS[address.algorithm]
        steps = np.maximum(1, rng.normal(level, 10.0, n)).astype(np.int64)
        data = {"steps": steps, "returns": -0.01 * steps, "success": np.ones(n, dtype=bool)}
        timing = {"wall_seconds": 1.0, "learning_cpu_seconds": 0.5, "run_cpu_seconds": 0.6}
        if "mdd" in address.algorithm or "ddcf" in address.algorithm:
            improved = address.algorithm.endswith("improved")
            data |= {
                "discovery_mean_concepts": np.asarray(40.0),
                "discovery_mean_filtered_concepts": np.asarray(12.0 + rng.random()),
                "discovery_precision": np.asarray(0.5 + 0.1 * rng.random()),
                "discovery_recall": np.asarray(0.5 + 0.1 * rng.random()),
            }
            timing["identification_cpu_seconds"] = (2.0 if improved else 0.1) + 0.01 * rng.random()
            timing["oracle_cpu_seconds"] = 0.05
        store.write(address, RunRecord(data=data, timing=timing))
    return store


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    store = _fill(tmp_path_factory.mktemp("findings"))
    md = write_report(store.root, figures=False)
    return md.read_text(encoding="utf-8"), json.loads((store.root / "report.json").read_text())


def test_findings_come_first_and_are_five_to_eight_sentences(written):
    text, content = written
    sentences = content["findings"]
    assert 5 <= len(sentences) <= 8
    lines = text.splitlines()
    assert lines[2] == "## Findings"
    assert lines[4] == " ".join(s["text"] for s in sentences)


def test_findings_regenerate_from_report_json(written):
    _text, content = written
    assert findings(content) == content["findings"]


def test_every_quoted_number_is_the_value_at_its_path(written):
    _text, content = written
    for sentence in content["findings"]:
        for value in sentence["values"]:
            assert resolve(content, value["path"]) == value["value"], value["path"]
            assert value["shown"] in sentence["text"], (sentence["id"], value["shown"])
    cpu = next(s for s in content["findings"] if s["id"] == "cpu_split")
    oracles = next(v for v in cpu["values"] if v["path"].endswith("/oracles"))
    assert oracles["shown"] == f"{100 * content['cpu_split']['fractions']['oracles']:.0f}%"
    improved = next(s for s in content["findings"] if s["id"] == "improved_identification_cpu")
    assert all(v["value"] > 10 for v in improved["values"])  # 2 s against 0.1 s per run


def test_the_counts_in_a_sentence_are_recomputed_from_the_report(written):
    _text, content = written
    sentence = next(s for s in content["findings"] if s["id"] == "landmarks_versus_lambda_one")
    tests = [
        t
        for row in content["what_drives_the_gain"]
        for t in row["versus_no_landmarks"]
        if t["algorithm"] == "sarsa_landmark"
    ]
    slower_or_equal = sum(t["outcome"] != "faster" for t in tests)
    assert sentence["text"].startswith(f"On {slower_or_equal} of {len(tests)} domains")
    claims = next(s for s in content["findings"] if s["id"] == "claim_verdicts")
    assert f"Of the paper's {len(content['claims'])} claims" in claims["text"]


def test_a_spec_without_the_ablation_gets_fewer_sentences(tmp_path):
    from landmark_rl.report.build import build_report

    store = _fill(tmp_path, ["sarsa_lambda", "sarsa_landmark", "sarsa_landmark_mdd",
                             "sarsa_landmark_ddcf"])  # fmt: skip
    ids = [s["id"] for s in build_report(store.root).to_dict()["findings"]]
    assert "landmarks_versus_lambda_one" not in ids and "lambda_one_share" not in ids
    assert "claim_verdicts" in ids
