"""Oracle runs, work counts, the CPU pass and the diagnostics of the report."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from landmark_rl.agents import learn
from landmark_rl.discovery.diverse_density import DiverseDensity
from landmark_rl.domains import load_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments import cpu_pass
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.experiments.store import RunRecord, RunStore
from landmark_rl.experiments.worker import execute_run, run_seed
from landmark_rl.report.build import build_report, write_report
from landmark_rl.report.diagnostics import (
    NOT_DISTINGUISHABLE,
    DiscoveryRun,
    bootstrap_mean,
    bootstrap_ratio,
    combine_outcomes,
    cpu_claim,
    cpu_outcome,
    cpu_table,
    identification_timeline,
)

SPEC = """
name = "diag"
root_seed = 7
runs = 2
domains = ["four_rooms", "zigzag"]
algorithms = ["sarsa_landmark_mdd", "sarsa_landmark_ddcf"]
[episodes]
four_rooms = 80
zigzag = 60
[discovery]
episodes = 40
"""


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """A spec directory with every run of SPEC, run in this process."""
    spec = parse_spec(SPEC, source="diag.toml")
    store = RunStore(tmp_path_factory.mktemp("results"), spec)
    store.prepare()
    (store.root / "spec.toml").write_text(SPEC)
    for address in store.addresses():
        store.write(address, execute_run(spec, address))
    return spec, store


# ----------------------------------------------------------------------------- oracles


def test_oracle_runs_are_sarsa_landmark_given_the_sets_from_the_start(stored):
    spec, store = stored
    address = next(a for a in store.addresses() if a.domain == "zigzag")
    record = store.read(address)
    data = record.data
    model = load_domain("zigzag")
    truth = set(model.landmark_observations.tolist())
    identified = set(data["landmarks"].tolist())
    clean = set(data["oracle_clean_landmarks"].tolist())
    assert clean == identified & truth
    for key, landmarks in (
        ("oracle_identified_steps", sorted(identified)),
        ("oracle_clean_steps", sorted(clean)),
        ("oracle_truth_steps", sorted(truth)),
    ):
        mask = np.zeros(model.n_observations, dtype=bool)
        mask[landmarks] = True
        again = learn(
            model, "sarsa_landmark", episodes=60, seed=run_seed(spec, address), landmarks=mask
        )
        np.testing.assert_array_equal(data[key], again.steps)
    assert record.timing["oracle_cpu_seconds"] > 0


def test_no_landmarks_from_the_start_is_the_discovery_run_that_finds_none():
    """The oracles share the run's random stream: a discovery run that identifies nothing (here:
    no identification episodes) is exactly SarsaLandmark given the empty set on the same seed."""
    from landmark_rl.discovery import DiscoveryParams

    seed = np.random.SeedSequence(3, spawn_key=(1, 2, 0))
    run = learn("four_rooms", "sarsa_landmark_ddcf", episodes=40, seed=seed,
                discovery=DiscoveryParams(episodes=0))  # fmt: skip
    given = learn("four_rooms", "sarsa_landmark", episodes=40, seed=seed, landmarks=[])
    np.testing.assert_array_equal(run.steps, given.steps)
    np.testing.assert_array_equal(run.q, given.q)


# ----------------------------------------------------------------------------- work counts


def _bags(dd, episodes):
    for obs, success in episodes:
        dd.add_bag(np.asarray(obs, dtype=np.int64), len(obs) - 1, success)


def test_work_counts_of_the_dd_kernels():
    n = 6
    dd = DiverseDensity(n)
    distances = np.abs(np.subtract.outer(np.arange(n), np.arange(n))).astype(float)
    dd.set_distances(distances)
    episodes = [([0, 1, 2], True), ([0, 1, 1, 3, 4], False), ([2, 5], True)]
    _bags(dd, episodes)
    concepts = np.array([0, 2, 5])
    sizes = [len(set(obs)) for obs, _ in episodes]
    dd.log_dd(concepts, full=True)
    assert dd.work.tolist() == [3, 3 * 3, 3 * sum(sizes)]
    dd.log_dd(concepts, full=True)  # full mode recomputes everything
    assert dd.work.tolist() == [6, 18, 6 * sum(sizes)]
    dd.log_dd(concepts)  # incremental: first time, every bag
    assert dd.work.tolist() == [9, 27, 9 * sum(sizes)]
    dd.log_dd(concepts)  # nothing new: cached sums, no work
    assert dd.work.tolist() == [9, 27, 9 * sum(sizes)]
    _bags(dd, [([3, 4, 5, 4], True)])
    dd.log_dd(concepts)  # one new bag of 3 instances per concept
    assert dd.work.tolist() == [12, 30, 9 * sum(sizes) + 3 * 3]


def test_work_counts_are_stored_and_full_mode_does_more_of_the_same_work():
    from landmark_rl.discovery import DiscoveryParams

    counts = {}
    for mode in ("incremental", "full"):
        result = learn("zigzag", "sarsa_landmark_ddcf", episodes=50, seed=4,
                       discovery=DiscoveryParams(dd_update=mode))  # fmt: skip
        counts[mode] = result.discovery
    inc, full = counts["incremental"], counts["full"]
    assert inc.landmarks == full.landmarks
    assert inc.dd_evaluations == full.dd_evaluations > 0
    assert full.dd_bag_terms > 5 * inc.dd_bag_terms
    assert inc.graph_edges_added == full.graph_edges_added > 0
    assert inc.distance_entries_changed == full.distance_entries_changed > 0


# ----------------------------------------------------------------------------- CPU pass


def test_cpu_pass_replays_every_discovery_run(stored):
    _spec, store = stored
    content = cpu_pass.measure(store.root, repeats=2)
    assert len(content["runs"]) == 8
    for row in content["runs"]:
        assert len(row["seconds"]) == 2 * cpu_pass.PASSES
        assert row["min_seconds"] <= row["median_seconds"]
        assert len(row["pass_medians"]) == cpu_pass.PASSES
        data = store.read(
            next(
                a
                for a in store.addresses()
                if (a.domain, a.algorithm, a.run) == (row["domain"], row["algorithm"], row["run"])
            )
        ).data
        # The replay is the run's own identification: the same work, count for count.
        for name, value in row["work"].items():
            assert value == int(data[f"discovery_{name}"]), name
    cpu_pass.write(store.root, content)
    assert cpu_pass.load(store.root, 2) is not None
    assert cpu_pass.load(store.root) is not None
    assert cpu_pass.load(store.root, 5) is None  # another repeat count: measure again


def test_cpu_pass_refuses_a_run_it_cannot_replay(stored, tmp_path):
    spec, store = stored
    other = RunStore(tmp_path, spec)
    other.prepare()
    (other.root / "spec.toml").write_text(SPEC)
    address = store.addresses()[0]
    record = store.read(address)
    data = dict(record.data)
    data["steps"] = data["steps"] + 1
    other.write(address, RunRecord(data=data, timing=record.timing, meta=dict(record.meta)))
    with pytest.raises(LandmarkRLError, match="regenerated discovery episodes differ"):
        cpu_pass.measure(other.root, repeats=1)


def test_cpu_pass_rejects_bad_repeats(stored):
    with pytest.raises(LandmarkRLError, match="repeats must be a positive integer"):
        cpu_pass.measure(stored[1].root, repeats=0)


# ----------------------------------------------------------------------------- CPU verdict


def test_cpu_outcome_reads_the_ratio_interval():
    assert cpu_outcome({"ci_low": 0.5, "ci_high": 0.9}) == "holds"
    assert cpu_outcome({"ci_low": 1.1, "ci_high": 1.4}) == "does not hold"
    assert cpu_outcome({"ci_low": 0.9, "ci_high": 1.1}) == NOT_DISTINGUISHABLE
    assert cpu_outcome({"ci_low": None, "ci_high": None}) == "not measured"
    assert combine_outcomes(["holds", "holds"]) == "holds"
    assert combine_outcomes(["holds", NOT_DISTINGUISHABLE]) == NOT_DISTINGUISHABLE
    assert combine_outcomes([NOT_DISTINGUISHABLE, "does not hold"]) == "does not hold"
    assert combine_outcomes([]) == "not measured"


def _runs(domain, mdd, ddcf):
    return [
        DiscoveryRun(domain, alg, i, 10.0, in_sweep_seconds=s)
        for alg, values in (("sarsa_landmark_mdd", mdd), ("sarsa_landmark_ddcf", ddcf))
        for i, s in enumerate(values)
    ]


def test_a_tie_within_noise_is_not_distinguishable_and_a_clear_gap_holds():
    rng = np.random.default_rng(0)
    same = rng.normal(0.010, 0.001, 20), rng.normal(0.010, 0.001, 20)
    apart = rng.normal(0.020, 0.001, 20), rng.normal(0.010, 0.001, 20)
    runs = _runs("tie", *same) + _runs("apart", *apart)
    rows = cpu_table(runs, ["tie", "apart"], None)
    assert [r["outcome"] for r in rows] == [NOT_DISTINGUISHABLE, "holds"]
    claim = cpu_claim(rows, None)
    assert claim["verdict"] == NOT_DISTINGUISHABLE
    assert claim["paper_verdict"] == "not computable"
    assert "in-sweep" in claim["rule"]


def test_cpu_table_prefers_the_cpu_pass():
    runs = _runs("d", [0.01, 0.011, 0.012], [0.02, 0.021, 0.022])  # in sweep: DDCF slower
    measured = {
        "runs": [
            {"domain": "d", "algorithm": r.algorithm, "run": r.run,
             "median_seconds": 0.02 if r.algorithm.endswith("mdd") else 0.01,
             "min_seconds": 0.009, "max_seconds": 0.021}
            for r in runs
        ]
    }  # fmt: skip
    (row,) = cpu_table(runs, ["d"], measured)
    assert row["source"] == "cpu pass" and row["outcome"] == "holds"
    (row,) = cpu_table(runs, ["d"], None)
    assert row["source"] == "in sweep" and row["outcome"] == "does not hold"


def test_bootstrap_intervals_contain_the_mean_and_handle_small_samples():
    est = bootstrap_mean([1.0, 2.0, 3.0, 10.0])
    assert est["ci_low"] <= est["mean"] <= est["ci_high"]
    assert bootstrap_mean([5.0])["ci_low"] is None
    assert bootstrap_mean([2.0, 2.0, 2.0])["ci_low"] == 2.0
    assert bootstrap_mean([])["mean"] is None
    ratio = bootstrap_ratio([1.0, 1.1, 0.9], [2.0, 2.2, 1.8])
    assert ratio["ci_high"] < 1 and math.isclose(ratio["mean"], 0.5)


# ----------------------------------------------------------------------------- timeline, report


def test_timeline_splits_true_and_false_landmarks():
    truth = set(load_domain("four_rooms").landmark_observations.tolist())
    true_o = min(truth)
    false_o = next(o for o in range(40) if o not in truth)
    runs = [
        DiscoveryRun("four_rooms", "sarsa_landmark_mdd", 0, 50.0,
                     landmarks=np.array([true_o, false_o]), landmark_episodes=np.array([20, 33])),
        DiscoveryRun("four_rooms", "sarsa_landmark_mdd", 1, 50.0,
                     landmarks=np.array([true_o]), landmark_episodes=np.array([25])),
    ]  # fmt: skip
    (row,) = identification_timeline(
        runs, ["four_rooms"], {"four_rooms": load_domain("four_rooms").truth}
    )
    assert row["true"] == [[0, 20, true_o], [1, 25, true_o]]
    assert row["false"] == [[0, 33, false_o]]
    assert row["median_episode_true"] == 22.5 and row["median_episode_false"] == 33.0


def test_report_has_the_diagnostics(stored, tmp_path):
    spec, store = stored
    cpu_pass.write(store.root, cpu_pass.measure(store.root, repeats=1))
    md = write_report(store.root, tmp_path / "report")
    content = json.loads((tmp_path / "report" / "report.json").read_text())
    assert {(r["domain"], r["algorithm"]) for r in content["oracle"]} == {
        (d, a) for d in spec.domains for a in spec.algorithms
    }
    for row in content["oracle"]:
        assert row["n"] == 2
        cost = row["false_landmark_cost"]["mean"]
        parts = row["false_landmark_cost_from_start"]["mean"] + row["online_cost"]["mean"]
        assert math.isclose(cost, parts, rel_tol=1e-9, abs_tol=1e-9)
    (claim,) = [c for c in content["claims"] if c["id"] == "ddcf_less_cpu"]
    assert "CPU pass" in claim["rule"] and {c["source"] for c in claim["checks"]} == {"cpu pass"}
    assert content["cpu_pass"]["repeats"] == 1
    text = md.read_text()
    assert "## Oracle diagnostics of the automatic variants" in text
    assert "## Identification CPU time, measured apart (Figure 4)" in text
    for domain in spec.domains:
        assert (tmp_path / "report" / "figures" / f"timeline_{domain}.png").exists()


def test_cpu_pass_on_a_sweep_with_both_presets_times_every_preset(tmp_path):
    # Regression: the full reproduction's pass stopped at the first *_improved entry (rule_of
    # knew only learn()'s names). The pass times both presets' runs, and the presets table's
    # CPU × paper ratio comes from it (docs/decisions.md#cpu-pass-presets).
    text = SPEC.replace('domains = ["four_rooms", "zigzag"]', 'domains = ["four_rooms"]')
    text = text.replace("zigzag = 60\n", "").replace(
        "runs = 2", 'runs = 1\ndiscovery_presets = ["paper", "improved"]'
    )
    spec = parse_spec(text, source="presets.toml")
    store = RunStore(tmp_path, spec)
    store.prepare()
    (store.root / "spec.toml").write_text(text)
    addresses = list(store.addresses())
    assert {a.algorithm for a in addresses} >= {"sarsa_landmark_ddcf_improved"}
    for address in addresses:
        store.write(address, execute_run(spec, address))
    content = cpu_pass.measure(store.root, repeats=1)
    assert sorted(row["algorithm"] for row in content["runs"]) == [
        "sarsa_landmark_ddcf",
        "sarsa_landmark_ddcf_improved",
        "sarsa_landmark_mdd",
        "sarsa_landmark_mdd_improved",
    ]
    (store.root / cpu_pass.CPU_PASS_FILE).write_text(json.dumps(content))
    presets = build_report(store.root).discovery_presets
    improved = [r for r in presets if r["discovery_preset"] == "improved"]
    assert len(improved) == 2
    assert {r["identification_cpu_source"] for r in improved} == {"cpu pass"}
    seconds = {r["algorithm"]: r["median_seconds"] for r in content["runs"]}
    for row in improved:
        base = row["algorithm"].removesuffix("_improved")
        expected = seconds[row["algorithm"]] / seconds[base]
        assert row["identification_cpu_ratio_to_paper"]["mean"] == pytest.approx(expected)
