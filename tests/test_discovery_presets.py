"""Discovery presets (issue 13): the API, the spec entries, the CLI and the report's section."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import landmark_rl as lrl
from landmark_rl.discovery import PRESET_NAMES, PRESETS, DiscoveryParams
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import (
    ALGORITHM_TABLE,
    DOMAIN_TABLE,
    algorithm_index,
    algorithm_preset,
    discovery_params,
    parse_spec,
)

SPEC = """
name = "t"
root_seed = 1
runs = 2
domains = ["four_rooms"]
algorithms = ["sarsa_landmark_none", "sarsa_landmark_ddcf"]
"""


def test_paper_preset_is_the_defaults_and_improved_differs():
    assert PRESET_NAMES[0] == "paper"
    assert DiscoveryParams.preset("paper") == DiscoveryParams()
    assert lrl.discovery.DiscoveryParams.preset("improved") != DiscoveryParams()
    assert DiscoveryParams.preset("improved", theta=9.0).theta == 9.0
    for name, changes in PRESETS.items():
        assert set(changes) <= set(DiscoveryParams().to_dict()), name


def test_bad_preset_and_options_raise_one_line():
    with pytest.raises(LandmarkRLError, match="expected one of paper, improved, history"):
        DiscoveryParams.preset("best")
    with pytest.raises(LandmarkRLError, match="remove_below"):
        DiscoveryParams(remove_below=9.0)
    with pytest.raises(LandmarkRLError, match="need peak_neighbourhood='graph'"):
        DiscoveryParams(start_filter=True, peak_neighbourhood="adjacent")
    with pytest.raises(LandmarkRLError, match="start_filter"):
        DiscoveryParams(start_filter="yes")


def test_spec_presets_add_entries_and_keep_the_paper_seeds():
    plain = parse_spec(SPEC)
    both = parse_spec(SPEC + 'discovery_presets = ["paper", "improved"]\n')
    assert plain.algorithms == ("sarsa_landmark_none", "sarsa_landmark_ddcf")
    assert both.algorithms == (*plain.algorithms, "sarsa_landmark_ddcf_improved")
    # the paper entries keep their places in the seeding table (so their spawn keys)
    assert ALGORITHM_TABLE[:5] == (
        "sarsa_lambda",
        "sarsa_landmark",
        "sarsa_landmark_mdd",
        "sarsa_landmark_ddcf",
        "sarsa_landmark_none",
    )
    assert algorithm_index("sarsa_landmark_ddcf") == 3
    assert algorithm_preset("sarsa_landmark_ddcf_improved") == ("sarsa_landmark_ddcf", "improved")
    assert algorithm_preset("sarsa_landmark_ddcf") == ("sarsa_landmark_ddcf", "paper")
    assert discovery_params(both.discovery, "sarsa_landmark_ddcf") == DiscoveryParams()
    assert discovery_params(
        both.discovery, "sarsa_landmark_ddcf_improved"
    ) == DiscoveryParams.preset("improved")
    assert discovery_params(both.discovery, "sarsa_landmark_none") is None
    with pytest.raises(LandmarkRLError, match="discovery_presets"):
        parse_spec(SPEC + 'discovery_presets = ["paper", "best"]\n')


def test_a_changed_preset_changes_the_hash_of_specs_that_run_it(monkeypatch):
    plain = parse_spec(SPEC)
    both = parse_spec(SPEC + 'discovery_presets = ["paper", "improved"]\n')
    before = plain.spec_hash, both.spec_hash
    monkeypatch.setitem(PRESETS, "improved", {**PRESETS["improved"], "theta": 9.0})
    assert plain.spec_hash == before[0]  # no preset entry: the hash does not look at presets
    assert both.spec_hash != before[1]  # old results of the old preset are not reused


def test_improved_entries_run_the_same_learner_with_the_preset(tmp_path):
    from landmark_rl.experiments.store import RunAddress
    from landmark_rl.experiments.worker import execute_run

    spec = parse_spec(
        SPEC + 'discovery_presets = ["paper", "improved"]\n[episodes]\nfour_rooms = 250\n'
    )
    record = execute_run(spec, RunAddress("x", "four_rooms", "sarsa_landmark_ddcf_improved", 0))
    assert record.meta["discovery"] == DiscoveryParams.preset("improved").to_dict()
    # Common random numbers: the improved entry shares the paper entry's stream (domain, run).
    assert record.meta["spawn_key"] == [DOMAIN_TABLE.index("four_rooms"), 0]
    paper = execute_run(spec, RunAddress("x", "four_rooms", "sarsa_landmark_ddcf", 0))
    assert paper.meta["discovery"] == DiscoveryParams().to_dict()


def test_cli_run_prints_precision_recall_and_preset(tmp_path):
    def run(*extra):
        done = subprocess.run(
            [sys.executable, "-m", "landmark_rl", "run", "four_rooms", "--episodes", "250",
             "--json", *extra],
            capture_output=True, text=True, check=True,
        )  # fmt: skip
        return json.loads(done.stdout)

    improved = run("--algorithm", "sarsa_landmark_ddcf", "--discovery-preset", "improved")
    assert improved["discovery_preset"] == "improved"
    assert "precision" in improved and "recall" in improved
    default = run("--algorithm", "sarsa_landmark_mdd")
    assert default["discovery_preset"] == "paper"
    assert "precision" not in run("--algorithm", "sarsa_landmark")


def test_aliasing_test_sees_what_follows_an_observation():
    from landmark_rl.discovery.identify import AliasingTest

    test = AliasingTest(n_actions=2, n_observations=4, depth=2, samples=2)
    assert test.purity(0) == 0.0  # no evidence yet
    test.add(np.array([0, 1, 2]), np.array([0, 0]))
    assert test.purity(0) == 0.0  # one sample is not enough
    test.add(np.array([0, 1, 3]), np.array([0, 0]))
    # after 0, action 0 always gives 1, but actions (0, 0) give 2 or 3: 0 is aliased at depth 2
    assert test.purity(0) == 0.5
    assert test.purity(1) == 0.5
    shallow = AliasingTest(n_actions=2, n_observations=4, depth=1, samples=2)
    shallow.add(np.array([0, 1, 2]), np.array([0, 0]))
    shallow.add(np.array([0, 1, 3]), np.array([0, 0]))
    assert shallow.purity(0) == 1.0 and shallow.purity(1) == 0.5
    # extended incrementally: the same as built at once
    test.add(np.array([0, 1, 2, 0, 1, 2]), np.array([0, 0, 1, 0, 0]))
    fresh = AliasingTest(n_actions=2, n_observations=4, depth=2, samples=2)
    for obs, acts in test._episodes:
        fresh.add(obs, acts)
    assert fresh.purity(0) == test.purity(0) and fresh.purity(1) == test.purity(1)


def test_improved_preset_is_more_precise_on_design_maps():
    """On three maps of the design set (1 seed each) the improved preset's DDCF identifies
    fewer false landmarks than the paper's (measured on the whole set:
    docs/decisions.md#improved-evaluation)."""
    from landmark_rl.agents import learn
    from landmark_rl.domains import generator

    def precision(preset):
        values = []
        for kind, seed in generator.DESIGN_SET[:6:2]:
            model = generator.generate(kind, seed)
            run = learn(model, "sarsa_landmark_ddcf", episodes=300, seed=0,
                        discovery=DiscoveryParams.preset(preset))  # fmt: skip
            values.append(run.discovery.precision)
        return np.nanmean(values)

    assert precision("improved") > precision("paper") + 0.2


def _synthetic_store(root, presets: bool):
    from landmark_rl.experiments.store import RunRecord, RunStore

    text = SPEC.replace('"sarsa_landmark_ddcf"]', '"sarsa_landmark_ddcf", "sarsa_landmark"]')
    text += "[episodes]\nfour_rooms = 40\n"
    if presets:
        text = text.replace("[episodes]", 'discovery_presets = ["paper", "improved"]\n[episodes]')
    spec = parse_spec(text)
    store = RunStore(root, spec)
    store.prepare()
    levels = {"sarsa_landmark_none": 100.0, "sarsa_landmark": 90.0, "sarsa_landmark_ddcf": 150.0,
              "sarsa_landmark_ddcf_improved": 95.0}  # fmt: skip
    for address in store.addresses():
        rng = np.random.default_rng(address.run)  # the same numbers with or without presets
        level = levels[address.algorithm]
        steps = np.maximum(1, rng.normal(level, 5.0, 40)).astype(np.int64)
        data = {"steps": steps, "returns": -0.01 * steps, "success": np.ones(40, dtype=bool)}
        if "ddcf" in address.algorithm:
            improved = address.algorithm.endswith("improved")
            data |= {
                "discovery_mean_concepts": np.asarray(40.0),
                "discovery_mean_filtered_concepts": np.asarray(12.0),
                "discovery_precision": np.asarray(0.95 if improved else 0.4),
                "discovery_recall": np.asarray(0.5),
            }
        store.write(address, RunRecord(data=data, timing={"wall_seconds": 1.0}))
    return store


def test_report_sets_the_presets_side_by_side_and_judges_claims_on_paper(tmp_path):
    from landmark_rl.report.build import build_report
    from landmark_rl.report.render import render_markdown

    plain = build_report(_synthetic_store(tmp_path / "a", presets=False).root).to_dict()
    both = build_report(_synthetic_store(tmp_path / "b", presets=True).root).to_dict()
    assert plain["discovery_presets"] == []
    assert [c["verdict"] for c in plain["claims"]] == [c["verdict"] for c in both["claims"]]
    presets = {r["discovery_preset"] for r in both["table2"] if "ddcf" in r["algorithm"]}
    assert presets == {"paper", "improved"}
    assert {r["discovery_preset"] for r in both["table2"] if "ddcf" not in r["algorithm"]} == {None}
    rows = {r["algorithm"]: r for r in both["discovery_presets"]}
    improved = rows["sarsa_landmark_ddcf_improved"]
    assert improved["precision"]["mean"] == pytest.approx(0.95)
    versus = improved["versus_no_landmarks"]
    # 95 against 100 steps, the same noise per run index (as under common random numbers):
    # paired, the difference is about -5 with a tight interval.
    assert versus["ci_low"] <= versus["difference"] <= versus["ci_high"] < 0
    assert versus["difference"] == pytest.approx(-5.0, abs=1.0)
    assert versus["n"] == 2 and versus["equivalence"] in ("different", "equivalent")
    text = render_markdown(both)
    assert "## Discovery presets: paper and improved" in text and "improved" in text
