"""Common random numbers: entries that take the same decisions give bit-identical episodes, the
report compares them as equivalent with difference exactly 0, and oracles equal to another
entry's run are read from it rather than recomputed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from landmark_rl.agents import learn
from landmark_rl.domains import load_domain
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.experiments.store import RunAddress, RunStore, read_manifest
from landmark_rl.experiments.worker import execute_run, oracle_entries, run_seed
from landmark_rl.report.build import build_report
from landmark_rl.report.data import SweepData

#: improved DDCF on elevator_escape identifies nothing on these runs (checked below), so it
#: takes exactly the decisions of SarsaLandmark without landmarks.
ELEVATOR = """
name = "crn"
root_seed = 20190101
runs = 3
domains = ["elevator_escape"]
algorithms = ["sarsa_landmark_ddcf", "sarsa_landmark_none"]
discovery_presets = ["paper", "improved"]
[episodes]
elevator_escape = 300
[discovery]
episodes = 200
"""

ZIGZAG = """
name = "oracles"
root_seed = 3
runs = 2
domains = ["zigzag"]
algorithms = ["sarsa_landmark", "sarsa_landmark_mdd", "sarsa_landmark_none"]
[episodes]
zigzag = 60
[discovery]
episodes = 30
"""


def _fill(root, spec):
    store = RunStore(root, spec)
    store.prepare()
    for address in store.addresses():
        store.write(address, execute_run(spec, address))
    return store


@pytest.fixture(scope="module")
def elevator(tmp_path_factory):
    spec = parse_spec(ELEVATOR, source="crn.toml")
    return spec, _fill(tmp_path_factory.mktemp("crn"), spec)


def test_an_entry_with_the_same_decisions_gives_bit_identical_episodes(elevator):
    spec, store = elevator
    for run in range(spec.runs):
        ddcf = store.read(RunAddress(spec.spec_hash, "elevator_escape",
                                     "sarsa_landmark_ddcf_improved", run))  # fmt: skip
        none = store.read(RunAddress(spec.spec_hash, "elevator_escape", "sarsa_landmark_none", run))
        assert ddcf.data["landmarks"].size == 0  # identified nothing: same decisions as none
        for key in ("steps", "returns", "success", "q"):
            assert ddcf.data[key].tobytes() == none.data[key].tobytes(), (run, key)
        assert ddcf.meta["spawn_key"] == none.meta["spawn_key"] == [4, run]


def test_the_report_compares_them_as_equivalent_with_difference_exactly_zero(elevator):
    _spec, store = elevator
    content = build_report(store.root).to_dict()
    assert content["seeding"] == "common"
    row = next(
        r for r in content["discovery_presets"] if r["algorithm"] == "sarsa_landmark_ddcf_improved"
    )
    versus = row["versus_no_landmarks"]
    assert versus["equivalence"] == "equivalent"
    assert versus["difference"] == 0.0 and versus["identical"] is True
    assert (versus["ci_low"], versus["ci_high"]) == (0.0, 0.0)
    assert versus["p_value"] == 1.0
    assert versus["ratio"]["mean"] == 1.0


def test_the_truth_oracle_is_the_sarsa_landmark_run_and_is_not_recomputed(tmp_path):
    spec = parse_spec(ZIGZAG, source="oracles.toml")
    store = _fill(tmp_path, spec)
    model = load_domain("zigzag")
    # The entry SarsaLandmark is given exactly the ground truth here, so the share is exact.
    assert np.array_equal(model.designer_landmark_mask, model.landmark_mask)
    for run in range(spec.runs):
        address = RunAddress(spec.spec_hash, "zigzag", "sarsa_landmark_mdd", run)
        record = store.read(address)
        assert "oracle_truth_steps" not in record.data
        assert record.meta["oracle_sources"]["oracle_truth_steps"] == "sarsa_landmark"
        # What the oracle would have computed is, bit for bit, the sarsa_landmark run.
        mask = np.zeros(model.n_observations, dtype=bool)
        mask[model.landmark_observations] = True
        oracle = learn(model, "sarsa_landmark", episodes=60, seed=run_seed(spec, address),
                       landmarks=mask)  # fmt: skip
        given = store.read(address._replace(algorithm="sarsa_landmark")).data
        assert oracle.steps.tobytes() == given["steps"].tobytes()
        assert oracle.q.tobytes() == given["q"].tobytes()
    runs = SweepData.load(store.root).discovery_runs
    for r in runs:
        given = store.read(RunAddress(spec.spec_hash, "zigzag", "sarsa_landmark", r.run)).data
        assert r.oracle["truth_from_start"] == float(given["steps"].mean())
        assert set(r.oracle) == {"identified_from_start", "clean_from_start", "truth_from_start"}


def test_oracles_can_be_switched_off_and_the_former_design_still_computes_them(tmp_path):
    off = parse_spec(ZIGZAG.replace('name = "oracles"', 'name = "off"\noracles = false'))
    assert oracle_entries(off) == ()
    record = execute_run(off, RunAddress(off.spec_hash, "zigzag", "sarsa_landmark_mdd", 0))
    assert not any(k.startswith("oracle_") for k in record.data)
    assert off.spec_hash != parse_spec(ZIGZAG).spec_hash
    legacy = parse_spec('seeding = "per_algorithm"\n' + ZIGZAG)
    record = execute_run(legacy, RunAddress(legacy.spec_hash, "zigzag", "sarsa_landmark_mdd", 0))
    assert "oracle_truth_steps" in record.data and "oracle_sources" not in record.meta


def test_a_store_of_the_former_design_keeps_its_hash_and_is_reported_as_such(tmp_path):
    legacy = parse_spec('seeding = "per_algorithm"\n' + ZIGZAG)
    common = parse_spec(ZIGZAG)
    # The former design hashes (and normalises) as it did before the key existed.
    assert "seeding" not in legacy.normalised() and common.normalised()["seeding"] == "common"
    assert legacy.spec_hash != common.spec_hash
    spec = parse_spec('seeding = "per_algorithm"\n' + ZIGZAG.replace("runs = 2", "runs = 1"))
    store = _fill(tmp_path, spec)
    manifest = read_manifest(store.root)
    assert "seeding" not in manifest["spec"]  # as a store made before the key existed
    content = build_report(store.root).to_dict()
    assert content["seeding"] == "per_algorithm"
    assert "independent" in content["comparisons"]
    json.dumps(content["claims"])  # JSON-able
