"""Specs take every TARGET the command line takes, and plug-in algorithms beside the paper's."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments import load_spec, parse_spec, run_sweep
from landmark_rl.experiments.store import RunAddress
from landmark_rl.experiments.worker import run_seed
from landmark_rl.report.build import build_report, write_report
from landmark_rl.targets import load_target

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"

#: A three-state chain: a0 moves right, a1 stays; s2 is the goal (entered: reward 1).
TINY_POMDP = """# landmark-rl terminal: 2
# landmark-rl goal: 2
discount: 0.9
values: reward
states: 3
actions: 2
observations: 2
start: 1.0 0.0 0.0
T: 0 : 0 : 1 1.0
T: 0 : 1 : 2 1.0
T: 0 : 2 : 2 1.0
T: 1 : 0 : 0 1.0
T: 1 : 1 : 1 1.0
T: 1 : 2 : 2 1.0
O: * : 0 : 0 1.0
O: * : 1 : 0 1.0
O: * : 2 : 1 1.0
R: 0 : 1 : 2 : * 1.0
"""


def _write_spec(folder: Path, algorithms: str, domains: str, episodes: str = "") -> Path:
    path = folder / "spec.toml"
    path.write_text(
        f"""name = "mine"
root_seed = 7
runs = 2
oracles = false
domains = {domains}
algorithms = {algorithms}

[episodes]
{episodes}

[learning]
max_steps = 200
"""
    )
    return path


@pytest.fixture
def targets_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "spec"
    (folder / "maps").mkdir(parents=True)
    shutil.copy(EXAMPLES / "two_rooms.map", folder / "maps" / "corridor.map")
    (folder / "chain.POMDP").write_text(TINY_POMDP)
    return folder


DOMAINS = '["maps/corridor.map", "chain.POMDP", "generate:rooms_row?seed=3", "gym:FrozenLake-v1"]'
EPISODES = """"maps/corridor.map" = 30
"chain.POMDP" = 30
"generate:rooms_row?seed=3" = 30
"gym:FrozenLake-v1" = 30
"""
ALGORITHMS = (
    '["sarsa_lambda", "sarsa_landmark_ddcf", "sarsa_landmark_none", '
    '"plugin_random_walk:random_walk"]'
)


def test_spec_names_every_target(targets_folder: Path, monkeypatch) -> None:
    monkeypatch.syspath_prepend(str(EXAMPLES))
    spec = load_spec(_write_spec(targets_folder, ALGORITHMS, DOMAINS, EPISODES))
    assert spec.domains == (
        "map_corridor", "pomdp_chain", "gen_rooms_row_3", "tabular_FrozenLake-v1",
    )  # fmt: skip
    assert spec.targets["map_corridor"] == str((targets_folder / "maps/corridor.map").resolve())
    assert spec.plugins == {"random_walk": "plugin_random_walk:random_walk"}
    assert spec.episodes["tabular_FrozenLake-v1"] == 30
    # The stored copy of the spec (in another folder) names the same files and hashes the same.
    copy = targets_folder.parent / "elsewhere" / "spec.toml"
    copy.parent.mkdir()
    copy.write_text(spec.to_toml())
    assert load_spec(copy).spec_hash == spec.spec_hash


def test_seed_is_the_name_and_hash_the_content(targets_folder: Path, monkeypatch) -> None:
    """Editing the map gives a new spec hash (a new results directory); the run's seed address
    depends on the domain's name only, so it stays."""
    monkeypatch.syspath_prepend(str(EXAMPLES))
    path = _write_spec(targets_folder, ALGORITHMS, DOMAINS, EPISODES)
    before = load_spec(path)
    address = RunAddress(before.spec_hash, "map_corridor", "random_walk", 1)
    seed_before = run_seed(before, address).spawn_key
    hash_before = before.spec_hash
    map_path = targets_folder / "maps" / "corridor.map"
    text = map_path.read_text()
    map_path.write_text(text.replace("step=-0.01", "step=-0.02"))
    assert map_path.read_text() != text
    after = load_spec(path)
    assert after.spec_hash != hash_before
    assert run_seed(after, address).spawn_key == seed_before


def test_sweep_and_report_with_every_target_and_a_plugin(
    targets_folder: Path, tmp_path: Path, monkeypatch
) -> None:
    monkeypatch.syspath_prepend(str(EXAMPLES))
    monkeypatch.setenv("PYTHONPATH", str(EXAMPLES))
    spec = load_spec(_write_spec(targets_folder, ALGORITHMS, DOMAINS, EPISODES))
    out = tmp_path / "results"
    outcome = run_sweep(spec, out, workers=1, progress=False)
    assert outcome.complete and not outcome.errors
    content = build_report(out / spec.spec_hash).to_dict()
    rows = [r for r in content["table2"] if r["algorithm"] == "random_walk"]
    assert {r["domain"] for r in rows} == set(spec.domains)
    # Its identified landmarks are scored in the identification table, beside DDCF's.
    scored = {r["algorithm"] for r in content["identification"]}
    assert {"random_walk", "sarsa_landmark_ddcf"} <= scored
    md = write_report(out / spec.spec_hash, tmp_path / "report").read_text()
    tables = re.findall(r"(?:^\|.*\n)+", md, flags=re.MULTILINE)
    # Every table that lists the entries lists the plug-in; the claims table and the ablation
    # ladder compare fixed pairs of the paper's entries (their columns are those pairs).
    fixed = ("| claim |", "| domain | Sarsa(λ) | λ = 1, no landmarks |")
    with_algorithms = [
        t for t in tables if ("Sarsa(λ)" in t or "sarsa_lambda" in t) and not t.startswith(fixed)
    ]
    assert len(with_algorithms) >= 2
    missing = [t.splitlines()[0] for t in with_algorithms if "random_walk" not in t]
    assert not missing, missing


def test_unknown_domain_lists_every_form(tmp_path: Path) -> None:
    with pytest.raises(LandmarkRLError) as error:
        load_spec(_write_spec(tmp_path, '["sarsa_lambda"]', '["corridor"]'))
    message = str(error.value)
    for form in (".map", ".POMDP", "generate:", "gym:", "minigrid:", "four_rooms"):
        assert form in message, form
    assert "\n" not in message


@pytest.mark.parametrize(
    ("algorithm", "expected"),
    [
        ('"no_such_module_xyz:run"', "cannot import module 'no_such_module_xyz'"),
        ('"plugin_random_walk:missing"', "has no 'missing'"),
        ('"not-a-reference:"', "expected module:function"),
        ('"no_entry_point_named_so"', "unknown name 'no_entry_point_named_so'"),
    ],
)
def test_plugin_failures_are_one_line(
    tmp_path: Path, monkeypatch, algorithm: str, expected: str
) -> None:
    monkeypatch.syspath_prepend(str(EXAMPLES))
    with pytest.raises(LandmarkRLError) as error:
        load_spec(_write_spec(tmp_path, f'["sarsa_lambda", {algorithm}]', '["four_rooms"]'))
    assert expected in str(error.value)
    assert "\n" not in str(error.value)


def test_sarsa_landmark_refused_without_ground_truth() -> None:
    """A live Gymnasium env has no ground truth: sarsa_landmark without landmarks would be the
    no-landmark ablation under another name."""
    from landmark_rl import learn

    with pytest.raises(LandmarkRLError, match="without ground-truth landmarks") as error:
        learn("gym:CliffWalking-v1", "sarsa_landmark", episodes=2)
    assert "\n" not in str(error.value)
    given = learn("gym:CliffWalking-v1", "sarsa_landmark", episodes=2, landmarks=[0])
    assert list(given.landmarks) == [0]


def test_missing_file_target(tmp_path: Path) -> None:
    with pytest.raises(LandmarkRLError, match="no such file"):
        parse_spec(
            'root_seed = 1\nruns = 1\ndomains = ["nope.map"]\nalgorithms = ["sarsa_lambda"]\n',
            source=str(tmp_path / "s.toml"),
        )


def test_plugin_run_is_seeded_by_its_address(targets_folder: Path, monkeypatch) -> None:
    """The plug-in draws from the run's SeedSequence: the run equals a direct call with that
    generator, and runs of other indices differ."""
    monkeypatch.syspath_prepend(str(EXAMPLES))
    from plugin_random_walk import random_walk

    from landmark_rl.agents import LearningParams
    from landmark_rl.experiments.worker import execute_run

    spec = load_spec(_write_spec(targets_folder, ALGORITHMS, DOMAINS, EPISODES))
    address = RunAddress(spec.spec_hash, "map_corridor", "random_walk", 1)
    record = execute_run(spec, address)
    seed = run_seed(spec, address)
    direct = random_walk(
        load_target(str(targets_folder / "maps" / "corridor.map")),
        params=LearningParams(max_steps=200, episodes=30),
        episodes=30,
        rng=np.random.default_rng(seed),
        seed=seed,
    )
    assert np.array_equal(record.data["steps"], direct["steps"])
    assert np.array_equal(record.data["returns"], direct["returns"])
    assert record.data["landmarks"].tolist() == direct["landmarks"]
    other = execute_run(spec, address._replace(run=0))
    assert not np.array_equal(other.data["steps"], record.data["steps"])
    assert record.data["greedy_steps"].shape == (100,)


def test_entry_point_plugin(tmp_path: Path, monkeypatch) -> None:
    """A name registered under the entry-point group is a plug-in entry of that name."""
    import importlib.metadata

    from landmark_rl.agents import plugins

    monkeypatch.syspath_prepend(str(EXAMPLES))
    point = importlib.metadata.EntryPoint(
        name="walk", value="plugin_random_walk:random_walk", group=plugins.ENTRY_POINT_GROUP
    )
    real = importlib.metadata.entry_points

    def entry_points(**selection):
        if selection.get("group") == plugins.ENTRY_POINT_GROUP:
            return importlib.metadata.EntryPoints([point])
        return real(**selection)

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
    plugins.resolve_plugin.cache_clear()
    spec = load_spec(_write_spec(tmp_path, '["sarsa_lambda", "walk"]', '["four_rooms"]'))
    assert spec.algorithms == ("sarsa_lambda", "walk") and spec.plugins == {"walk": "walk"}
    plugins.resolve_plugin.cache_clear()


def test_generated_and_tabular_names_are_targets() -> None:
    assert (
        load_target("gen_rooms_row_3").fingerprint
        == load_target("generate:rooms_row?seed=3").fingerprint
    )
    assert load_target("tabular_FrozenLake-v1").n_states == 16


def test_cli_says_a_plugin_import_failure_in_one_error_line(tmp_path: Path, capsys) -> None:
    from landmark_rl.cli import main

    spec = _write_spec(tmp_path, '["sarsa_lambda", "no_such_module_xyz:run"]', '["four_rooms"]')
    assert main(["reproduce", "--spec", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "\n" not in err and "no_such_module_xyz" in err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_episodes_key_may_be_the_domain_name(targets_folder: Path) -> None:
    spec = load_spec(
        _write_spec(
            targets_folder,
            '["sarsa_lambda"]',
            '["maps/corridor.map", "gym:Taxi-v4"]',
            "map_corridor = 12\ntabular_Taxi-v4 = 13\n",
        )
    )
    assert dict(spec.episodes) == {"map_corridor": 12, "tabular_Taxi-v4": 13}
