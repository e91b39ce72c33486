"""The online-identifying learners beyond trace cutting take their discovery parameters as
SarsaLandmark's discovery entries do: the spec's [discovery], the entry's preset on top."""

from __future__ import annotations

import pytest

from landmark_rl.agents.beyond import BEYOND_ALGORITHMS, ONLINE_PRESETS
from landmark_rl.discovery import PRESETS, DiscoveryParams
from landmark_rl.experiments.spec import discovery_params, spec_from_mapping
from landmark_rl.experiments.store import RunAddress
from landmark_rl.experiments.worker import execute_run

SPEC_DISCOVERY = {**DiscoveryParams().to_dict(), "episodes": 3, "theta": 5.0}


@pytest.mark.parametrize("entry", sorted(ONLINE_PRESETS))
def test_spec_discovery_reaches_the_online_entries(entry):
    params = discovery_params(SPEC_DISCOVERY, entry)
    preset = BEYOND_ALGORITHMS[entry].preset
    assert preset == ("improved" if entry.endswith("_improved") else "paper")
    expected = DiscoveryParams(**{**SPEC_DISCOVERY, **PRESETS[preset]})
    assert params == expected
    assert params.episodes == 3 and params.theta == 5.0


def test_entries_identifying_nothing_get_none():
    for entry in ("q_lambda", "q_landmark", "sarsa_landmark_memory", "sarsa_landmark_none"):
        assert discovery_params(SPEC_DISCOVERY, entry) is None


def _spec(algorithms, **extra):
    return spec_from_mapping(
        {
            "root_seed": 7,
            "runs": 1,
            "domains": ["four_rooms"],
            "algorithms": algorithms,
            "episodes": {"four_rooms": 8},
            "discovery": {"episodes": 3},
            **extra,
        }
    )


def test_discovery_presets_expand_the_online_entries(monkeypatch):
    spec = _spec(
        ["q_landmark_mdd", "sarsa_landmark_memory_ddcf"], discovery_presets=["paper", "improved"]
    )
    assert spec.algorithms == (
        "q_landmark_mdd",
        "sarsa_landmark_memory_ddcf",
        "q_landmark_mdd_improved",
        "sarsa_landmark_memory_ddcf_improved",
    )
    # Hashed with the improved preset's values, as a spec running sarsa_landmark_*_improved is:
    # a changed preset never reuses old results.
    before = _spec(["q_landmark_mdd_improved"]).spec_hash
    monkeypatch.setitem(PRESETS, "improved", {**PRESETS["improved"], "purity_depth": 3})
    assert _spec(["q_landmark_mdd_improved"]).spec_hash != before


def test_a_stored_run_identifies_for_the_spec_episodes_only():
    spec = _spec(["sarsa_landmark_memory_ddcf_improved"])
    record = execute_run(spec, RunAddress(spec.spec_hash, "four_rooms", spec.algorithms[0], 0))
    assert record.meta["discovery"]["episodes"] == 3
    assert record.meta["discovery"]["min_purity"] == PRESETS["improved"]["min_purity"]
    assert all(0 <= e < 3 for e in record.data["landmark_episodes"])
