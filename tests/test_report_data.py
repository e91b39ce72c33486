"""The report reads its spec directory once (report/data.py): one pass over the run records, the
[layouts] runs apart from the committed maps', the CPU pass used only when current."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from landmark_rl.domains.layout_pools import is_layout_name
from landmark_rl.experiments import cpu_pass, store
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.experiments.store import RunRecord, RunStore
from landmark_rl.report.build import build_report
from landmark_rl.report.data import SweepData

SPEC = """
name = "data"
root_seed = 5
runs = 3
domains = ["four_rooms"]
algorithms = [
    "sarsa_lambda",
    "sarsa_landmark",
    "sarsa_landmark_mdd",
    "sarsa_landmark_ddcf",
    "sarsa_landmark_none",
]
discovery_presets = ["paper", "improved"]
[episodes]
four_rooms = 40
[layouts]
runs = 2
four_rooms = 2
"""


@pytest.fixture
def spec_dir(tmp_path):
    spec = parse_spec(SPEC, source="data.toml")
    runs = RunStore(tmp_path, spec)
    runs.prepare()
    rng = np.random.default_rng(1)
    for address in runs.addresses():
        steps = rng.integers(10, 200, spec.episodes.get(address.domain, 40)).astype(np.int64)
        data = {"steps": steps, "returns": -0.01 * steps, "success": rng.random(len(steps)) < 0.9}
        timing = {"learning_cpu_seconds": 0.5, "run_cpu_seconds": 0.7}
        if "mdd" in address.algorithm or "ddcf" in address.algorithm:
            data |= {
                "landmarks": np.asarray([1, 4], dtype=np.int64),
                "landmark_episodes": np.asarray([3, 9], dtype=np.int64),
                "discovery_precision": np.asarray(0.5),
                "discovery_recall": np.asarray(0.7),
            }
            timing["identification_cpu_seconds"] = 0.01 + 0.01 * rng.random()
        runs.write(address, RunRecord(data=data, timing=timing))
    return runs.root


def _count(monkeypatch, name: str) -> list[tuple]:
    """Replace ``experiments.store.<name>`` wherever it was imported; returns the list its calls
    are logged in."""
    calls: list[tuple] = []
    original = getattr(store, name)

    def counted(*args, **kwargs):
        calls.append((args, kwargs))
        return original(*args, **kwargs)

    for module in list(sys.modules.values()):
        if getattr(module, name, None) is original:
            monkeypatch.setattr(module, name, counted)
    return calls


def test_a_report_reads_the_run_records_in_one_pass(spec_dir, monkeypatch):
    records, truth = _count(monkeypatch, "iter_records"), _count(monkeypatch, "load_truth")
    content = build_report(spec_dir)
    assert len(records) == 1
    assert len(truth) == 1  # Table 1, the oracles and the timeline share it
    assert content.robustness is not None  # the [layouts] runs were read in that pass too
    assert content.runs_found == content.runs_expected == 5 * 3 + 2 * 3


def test_the_layouts_runs_are_kept_apart(spec_dir):
    sweep = SweepData.load(spec_dir)
    assert sweep.results.domains == ["four_rooms"]
    assert sweep.layouts.domains and all(is_layout_name(d) for d in sweep.layouts.domains)
    assert sweep.layouts.n_runs == 2 * 2 * 7  # 2 layouts × 2 runs × (5 entries + 2 improved)
    assert {r.algorithm for r in sweep.discovery_runs} == {
        "sarsa_landmark_mdd",
        "sarsa_landmark_ddcf",
    }
    assert all(r.domain == "four_rooms" for r in sweep.discovery_runs)


def test_the_cpu_pass_is_used_only_while_current(spec_dir):
    sweep = SweepData.load(spec_dir)
    measured = [(a, r) for a, r in store.iter_records(spec_dir) if cpu_pass.measures(a.algorithm)]
    assert {a.algorithm for a, _ in measured} == {
        "sarsa_landmark_mdd",
        "sarsa_landmark_ddcf",
        "sarsa_landmark_mdd_improved",
        "sarsa_landmark_ddcf_improved",
    }
    content = {
        "version": cpu_pass.CPU_PASS_VERSION,
        "spec_hash": sweep.manifest["spec_hash"],
        "repeats": 1,
        "runs": [
            {"domain": a.domain, "algorithm": a.algorithm, "run": a.run, "digest": r.digest}
            for a, r in measured
        ],
    }
    path = spec_dir / cpu_pass.CPU_PASS_FILE
    path.write_text(json.dumps(content))
    assert SweepData.load(spec_dir).cpu_pass == content == cpu_pass.load(spec_dir)
    content["runs"][0]["digest"] = "0" * 64  # a run measured is not the run stored
    path.write_text(json.dumps(content))
    assert SweepData.load(spec_dir).cpu_pass is None is cpu_pass.load(spec_dir)
    path.write_text("[1, 2]")  # not a pass at all
    assert SweepData.load(spec_dir).cpu_pass is None is cpu_pass.load(spec_dir)


def test_the_preset_cpu_ratio_comes_from_the_cpu_pass_while_current(spec_dir, tmp_path):
    """The CPU × paper column is the CPU pass's medians, runs paired, while the pass is current;
    the in-sweep seconds otherwise; the text says which."""
    from landmark_rl.report.presets import render_markdown
    from landmark_rl.report.stats import paired_comparison

    sweep = SweepData.load(spec_dir)
    records = [(a, r) for a, r in store.iter_records(spec_dir) if cpu_pass.measures(a.algorithm)]
    # The pass's seconds: the improved entries cost exactly 1.5 + run/10 times the paper ones.
    medians = {}
    for a, _ in records:
        factor = 1.5 + a.run / 10 if a.algorithm.endswith("_improved") else 1.0
        medians[(a.algorithm, a.run)] = 0.02 * factor
    content = {
        "version": cpu_pass.CPU_PASS_VERSION,
        "spec_hash": sweep.manifest["spec_hash"],
        "repeats": 1,
        "runs": [
            {
                "domain": a.domain,
                "algorithm": a.algorithm,
                "run": a.run,
                "digest": r.digest,
                "median_seconds": medians[(a.algorithm, a.run)],
                "min_seconds": medians[(a.algorithm, a.run)],
                "max_seconds": medians[(a.algorithm, a.run)],
                "pass_medians": [medians[(a.algorithm, a.run)]] * 2,
            }
            for a, r in records
        ],
    }
    (spec_dir / cpu_pass.CPU_PASS_FILE).write_text(json.dumps(content))
    with_pass = build_report(spec_dir).discovery_presets
    improved = [r for r in with_pass if r["discovery_preset"] == "improved"]
    assert len(improved) == 2
    runs = sorted({a.run for a, _ in records})
    expected = paired_comparison(
        [0.02 * (1.5 + i / 10) for i in runs], [0.02] * len(runs)
    ).ratio.to_dict()
    for row in improved:
        assert row["identification_cpu_source"] == "cpu pass"
        assert row["identification_cpu_ratio_to_paper"] == pytest.approx(expected)
    assert "CPU pass" in "\n".join(render_markdown(with_pass))
    (spec_dir / cpu_pass.CPU_PASS_FILE).unlink()
    without = build_report(spec_dir).discovery_presets
    for row in (r for r in without if r["discovery_preset"] == "improved"):
        assert row["identification_cpu_source"] == "in sweep"
        assert row["identification_cpu_ratio_to_paper"]["mean"] != pytest.approx(expected["mean"])
    assert "(in-sweep)" in "\n".join(render_markdown(without))


def test_report_json_holds_the_content_field_by_field(spec_dir, tmp_path):
    from dataclasses import fields

    from landmark_rl.report.build import ReportContent, write_report

    write_report(spec_dir, tmp_path / "out", figures=False)
    written = json.loads((tmp_path / "out" / "report.json").read_text(encoding="utf-8"))
    assert list(written) == [f.name for f in fields(ReportContent)]
    content = build_report(spec_dir)
    assert written["claims"] == json.loads(json.dumps(content.claims))
    assert written["findings"] == content.findings and written["figures"] == {}


def test_paired_values_are_those_of_the_run_indices_both_entries_have():
    from landmark_rl.report.results import Results, RunSummary

    def run(algorithm: str, index: int, mean: float) -> RunSummary:
        return RunSummary("four_rooms", algorithm, index, mean, -mean, np.zeros(1, np.int64))

    results = Results(
        [run("a", i, 10.0 + i) for i in (3, 0, 1, 4)]
        + [run("b", i, 20.0 + i) for i in (4, 1, 2, 0)]
    )
    first, second = results.paired("four_rooms", "a", "b")
    np.testing.assert_array_equal(first, [10.0, 11.0, 14.0])  # runs 0, 1, 4 in run order
    np.testing.assert_array_equal(second, [20.0, 21.0, 24.0])
    first, second = results.paired("four_rooms", "a", "b", runs=2)
    np.testing.assert_array_equal(first, [10.0, 11.0])
    np.testing.assert_array_equal(second, [20.0, 21.0])
    assert results.by_run("four_rooms", "b", "mean_return", runs=3) == {
        0: -20.0,
        1: -21.0,
        2: -22.0,
    }
    assert [len(x) for x in results.paired("four_rooms", "a", "missing")] == [0, 0]
