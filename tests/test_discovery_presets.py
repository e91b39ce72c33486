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
    with pytest.raises(LandmarkRLError, match="expected one of paper, improved"):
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


def test_improved_entries_run_the_same_learner_with_the_preset(tmp_path):
    from landmark_rl.experiments.runner import execute_run
    from landmark_rl.experiments.store import RunAddress

    spec = parse_spec(
        SPEC + 'discovery_presets = ["paper", "improved"]\n[episodes]\nfour_rooms = 250\n'
    )
    record = execute_run(spec, RunAddress("x", "four_rooms", "sarsa_landmark_ddcf_improved", 0))
    assert record.meta["discovery"] == DiscoveryParams.preset("improved").to_dict()
    assert record.meta["spawn_key"][1] == algorithm_index("sarsa_landmark_ddcf_improved")
    paper = execute_run(spec, RunAddress("x", "four_rooms", "sarsa_landmark_ddcf", 0))
    assert paper.meta["discovery"] == DiscoveryParams().to_dict()


def test_difference_interval_covers_a_known_shift():
    from landmark_rl.report.presets import difference_ci

    rng = np.random.default_rng(0)
    a, b = rng.normal(10.0, 1.0, 40), rng.normal(12.0, 1.0, 40)
    d = difference_ci(a, b)
    assert d["ci_low"] < -2.0 < d["ci_high"] and d["ci_high"] < 0
    assert difference_ci(a[:1], b)["ci_low"] is None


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
