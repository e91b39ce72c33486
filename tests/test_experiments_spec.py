"""Experiment specs: parsing, validation messages, hashing, packaged copies."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import (
    ALGORITHM_TABLE,
    DOMAIN_TABLE,
    HASHED_NAMES,
    _hashed_names,
    algorithm_index,
    domain_index,
    load_packaged_spec,
    load_spec,
    packaged_spec_path,
    parse_spec,
)

REPO = Path(__file__).resolve().parents[1]

BASE = """
name = "t"
root_seed = 7
runs = 2
domains = ["four_rooms", "zigzag"]
algorithms = ["sarsa_lambda", "sarsa_landmark"]

[episodes]
four_rooms = 30
zigzag = 40

[learning]
alpha = 0.01

[discovery]
theta = 8.8
"""


def test_paper_spec_is_the_papers_protocol():
    spec = load_packaged_spec("paper")
    assert spec.runs == 50
    # The registry's entries beyond trace cutting that the full sweep leaves out (their cost).
    left_out = {"q_landmark_mdd", "q_landmark_ddcf", "q_landmark_mdd_improved",
                "sarsa_landmark_memory_mdd", "sarsa_landmark_memory_mdd_improved"}  # fmt: skip
    listed = [a for a in spec.algorithms if "+" not in a]
    assert spec.domains == DOMAIN_TABLE and set(listed) == set(ALGORITHM_TABLE) - left_out
    sweep = [f"sarsa_lambda+lam+{lam}" for lam in (0.0, 0.5, 0.9, 0.95, 0.99, 1.0)]
    assert [a for a in spec.algorithms if "+" in a] == sweep
    # 5 domains x [(4 + the ablation + MDD and DDCF with the improved preset + sarsa_state) x 50
    # + (sarsa_window, sarsa_window_3, qmdp) x 20 + the λ sweep 6 x 10
    # + 7 entries beyond trace cutting x 50 + sarsa_landmark_shaped x 10]
    headline = 5 * (8 * 50 + 3 * 20 + 6 * 10 + 7 * 50 + 10)
    # then the [layouts] sweep: 142 pool layouts x their runs x the 7 entries of LAYOUT_ENTRIES
    layout_runs = 40 * 10 + 12 * 3 + 30 * 10 + 30 * 4 + 30 * 5
    assert spec.total_runs == headline + 7 * layout_runs
    assert {d: spec.episodes[d] for d in spec.domains} == {
        "four_rooms": 2000,
        "zigzag": 10_000,
        "virtual_office": 2000,
        "large_landmark_grid": 10_000,
        "elevator_escape": 10_000,
    }
    learning = spec.learning
    assert (learning["alpha"], learning["gamma"], learning["lam"]) == (0.01, 0.9, 0.9)
    assert (learning["epsilon_start"], learning["epsilon_end"]) == (0.5, 0.0)
    assert learning["epsilon_schedule"] == "linear" and learning["max_steps"] == 5000
    discovery = spec.discovery
    assert (discovery["episodes"], discovery["theta"], discovery["rho_decay"]) == (200, 8.8, 0.9)


def test_quick_spec_is_a_smaller_paper_sweep():
    quick, paper = load_packaged_spec("quick"), load_packaged_spec("paper")
    assert quick.runs < paper.runs
    assert quick.domains == paper.domains
    assert set(quick.algorithms) <= set(paper.algorithms)
    assert quick.total_runs < paper.total_runs
    assert quick.learning == paper.learning and quick.discovery == paper.discovery
    assert quick.spec_hash != paper.spec_hash


@pytest.mark.parametrize("name", ["paper", "quick"])
def test_repository_copies_match_the_packaged_specs(name):
    shipped = packaged_spec_path(name).read_text(encoding="utf-8")
    assert (REPO / "experiments" / f"{name}.toml").read_text(encoding="utf-8") == shipped


def test_missing_episodes_fall_back_to_the_papers_counts():
    spec = parse_spec(BASE.replace("zigzag = 40\n", ""))
    assert spec.episodes["zigzag"] == 10_000 and spec.episodes["four_rooms"] == 30


def test_defaults_are_resolved_into_the_normalised_spec():
    spec = parse_spec(BASE)
    assert spec.learning["gamma"] == 0.9  # not in the file, taken from LearningParams
    assert "episodes" not in spec.learning  # set per domain by [episodes]
    assert spec.discovery["episodes"] == 200


def test_hash_ignores_formatting_name_and_redundant_defaults():
    a = parse_spec(BASE)
    b = parse_spec(
        BASE.replace('name = "t"', 'name = "other"\ndescription = "x"')
        .replace("alpha = 0.01", "alpha = 0.01\ngamma = 0.9")
        .replace("[episodes]", "# comment\n[episodes]")
    )
    assert a.spec_hash == b.spec_hash
    assert len(a.spec_hash) == 12


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("root_seed = 7", "root_seed = 8"),
        ("runs = 2", "runs = 3"),
        ("zigzag = 40", "zigzag = 41"),
        ("alpha = 0.01", "alpha = 0.02"),
        ("theta = 8.8", "theta = 9.0"),
        ('"sarsa_lambda", "sarsa_landmark"', '"sarsa_lambda"'),
        ("runs = 2", 'runs = 2\nseeding = "per_algorithm"'),
        ("runs = 2", "runs = 2\noracles = false"),
        ("runs = 2", "runs = 2\noracles = 1"),
    ],
)
def test_hash_changes_with_content(old, new):
    assert parse_spec(BASE).spec_hash != parse_spec(BASE.replace(old, new)).spec_hash


def test_int_and_float_spellings_hash_the_same():
    a = parse_spec(BASE.replace("theta = 8.8", "theta = 9"))
    b = parse_spec(BASE.replace("theta = 8.8", "theta = 9.0"))
    assert a.spec_hash == b.spec_hash


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        (
            "runs = 2",
            "runz = 2",
            r"spec\.toml:\d+:1: unknown key 'runz' in top level; allowed: name, ",
        ),
        ("alpha = 0.01", "alpah = 0.01", r"unknown key 'alpah' in \[learning\]; allowed: alpha"),
        ("theta = 8.8", "thta = 8.8", r"unknown key 'thta' in \[discovery\]; allowed: episodes"),
        ('"zigzag"]', '"zigzog"]', r"'domains' has unknown name 'zigzog'; allowed: four_rooms"),
        ('"sarsa_landmark"]', '"sarsa"]', r"unknown name 'sarsa'; allowed: sarsa_lambda"),
        ("zigzag = 40", "zigzag = 0", r"\[episodes\] 'zigzag' must be an integer >= 1, got 0"),
        ("four_rooms = 30", "four_rooms = 30\nvirtual_office = 5", r"unknown key 'virtual_office'"),
        ("runs = 2", "runs = 0", r"'runs' must be an integer >= 1, got 0"),
        ("runs = 2", 'runs = "2"', r"'runs' must be an integer >= 1"),
        ("alpha = 0.01", "alpha = 2.0", r"\[learning\] alpha must lie in \(0, 1\]"),
        ("alpha = 0.01", 'alpha = "x"', r"\[learning\] 'alpha' must be a number"),
        ("alpha = 0.01", "episodes = 5", r"\[learning\] 'episodes' is not allowed here"),
        ("runs = 2", "", r"missing key 'runs'"),
        ("runs = 2", "runs = [", r"spec\.toml:\d+:\d+: invalid TOML: "),
        ("runs = 2", 'runs = 2\nseeding = "crn"', r"'seeding' must be one of common"),
        ("runs = 2", 'runs = 2\noracles = "yes"', r"'oracles' must be true, false or a number"),
        ("runs = 2", "runs = 2\noracles = -1", r"'oracles' must be true, false or a number"),
    ],
)
def test_bad_specs_are_rejected_with_one_clear_line(tmp_path, old, new, expected):
    path = tmp_path / "spec.toml"
    path.write_text(BASE.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(LandmarkRLError, match=expected) as info:
        load_spec(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message


def test_unreadable_spec_file_is_reported(tmp_path):
    with pytest.raises(LandmarkRLError, match="cannot read spec"):
        load_spec(tmp_path / "nope.toml")


def test_unknown_packaged_spec_lists_the_shipped_ones():
    with pytest.raises(LandmarkRLError, match="shipped: paper, quick"):
        load_packaged_spec("fast")


def test_to_toml_round_trips():
    spec = parse_spec(BASE)
    spec_without_text = type(spec)(**{**spec.__dict__, "text": ""})
    again = parse_spec(spec_without_text.to_toml())
    assert again.spec_hash == spec.spec_hash
    assert tomllib.loads(spec_without_text.to_toml())["runs"] == 2


def test_seed_indices_come_from_fixed_tables():
    assert [domain_index(d) for d in DOMAIN_TABLE] == list(range(len(DOMAIN_TABLE)))
    assert [algorithm_index(a) for a in ALGORITHM_TABLE] == list(range(11 + 13))
    assert ALGORITHM_TABLE[11:13] == ("q_lambda", "q_landmark")
    # Appended, never inserted: earlier entries keep the indices (and seeds) they always had.
    assert ALGORITHM_TABLE[:4] == (
        "sarsa_lambda",
        "sarsa_landmark",
        "sarsa_landmark_mdd",
        "sarsa_landmark_ddcf",
    )
    assert ALGORITHM_TABLE[4:11] == (
        "sarsa_landmark_none",
        "sarsa_landmark_mdd_improved",
        "sarsa_landmark_ddcf_improved",
        "sarsa_state",
        "sarsa_window",
        "sarsa_window_3",
        "qmdp",
    )
    # A sweep entry's index is fixed by its name, far past the table.
    assert algorithm_index("sarsa_lambda+lam+0.5") == algorithm_index("sarsa_lambda+lam+0.5")
    assert algorithm_index("sarsa_lambda+lam+0.5") > 10**12
    assert domain_index("some_new_domain") >= 1000
    assert domain_index("some_new_domain") == domain_index("some_new_domain")


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32),
    runs=st.integers(1, 100),
    episodes=st.integers(1, 10**5),
    alpha=st.floats(1e-4, 1.0),
)
def test_hash_is_a_function_of_content(seed, runs, episodes, alpha):
    text = (
        BASE.replace("root_seed = 7", f"root_seed = {seed}")
        .replace("runs = 2", f"runs = {runs}")
        .replace("zigzag = 40", f"zigzag = {episodes}")
        .replace("alpha = 0.01", f"alpha = {alpha!r}")
    )
    a, b = parse_spec(text), parse_spec(text)
    assert a.spec_hash == b.spec_hash
    assert a.normalised()["learning"]["alpha"] == alpha


def test_hash_is_the_same_in_another_process():
    code = (
        "from landmark_rl.experiments import load_packaged_spec as l; print(l('paper').spec_hash)"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.stdout.strip() == load_packaged_spec("paper").spec_hash


# ------------------------------------------------------------- the renamed rho_decay (was decay)


def test_former_decay_key_is_read_with_one_warning_and_the_same_hash():
    """A spec that still says ``decay`` runs and hashes like one that says ``rho_decay``."""
    new = parse_spec(BASE + "rho_decay = 0.8\n")
    with pytest.warns(FutureWarning, match="'decay' is deprecated, use 'rho_decay'") as caught:
        old = parse_spec(BASE + "decay = 0.8\n")
    assert len(caught) == 1
    assert old.discovery["rho_decay"] == 0.8 and "decay" not in old.discovery
    assert old.spec_hash == new.spec_hash


def test_rho_decay_is_hashed_under_its_former_name():
    """The value is hashed (another value, another hash) under the key ``decay``: the name the
    committed results' hash ac86ab97bc22 was computed with (tests/test_committed_report.py)."""
    assert parse_spec(BASE + "rho_decay = 0.8\n").spec_hash != parse_spec(BASE).spec_hash
    assert HASHED_NAMES == {"rho_decay": "decay"}
    hashed = _hashed_names(parse_spec(BASE).normalised()["discovery"])
    assert hashed["decay"] == 0.9 and "rho_decay" not in hashed


def test_both_names_of_rho_decay_is_an_error():
    with pytest.raises(LandmarkRLError, match="both 'rho_decay' and 'decay'"):
        parse_spec(BASE + "rho_decay = 0.8\ndecay = 0.8\n")


def test_seeding_defaults_to_common_and_explicit_defaults_hash_the_same():
    plain = parse_spec(BASE)
    assert plain.seeding == "common" and plain.oracles is True
    explicit = parse_spec(BASE.replace("runs = 2", 'runs = 2\nseeding = "common"\noracles = true'))
    assert explicit.spec_hash == plain.spec_hash
    legacy = parse_spec(BASE.replace("runs = 2", 'runs = 2\nseeding = "per_algorithm"'))
    assert "seeding" not in legacy.normalised()  # hashed as before the key existed
    assert parse_spec(legacy.to_toml()).spec_hash == legacy.spec_hash


SWEEP_SPEC = """
root_seed = 3
runs = 4
domains = ["four_rooms"]
algorithms = ["sarsa_lambda", "qmdp", "sarsa_window_3"]
entry_runs = { qmdp = 2 }

[episodes]
four_rooms = 30

[sweep]
runs = 3
lam = [0, 0.5, 1]
epsilon_schedule = ["constant"]
"""


def test_sweep_entries_have_stable_names_runs_and_parameters():
    from landmark_rl.experiments.spec import algorithm_preset, entry_learning, parse_spec
    from landmark_rl.experiments.worker import run_params

    spec = parse_spec(SWEEP_SPEC)
    sweep = (
        "sarsa_lambda+lam+0.0",
        "sarsa_lambda+lam+0.5",
        "sarsa_lambda+lam+1.0",
        "sarsa_lambda+epsilon_schedule+constant",
    )
    assert spec.algorithms == ("sarsa_lambda", "qmdp", "sarsa_window_3", *sweep)
    assert [spec.runs_of(a) for a in spec.algorithms] == [4, 2, 4, 3, 3, 3, 3]
    assert spec.total_runs == 22
    assert entry_learning("sarsa_lambda+lam+0.5") == {"lam": 0.5}
    assert algorithm_preset("sarsa_lambda+lam+0.5") == ("sarsa_lambda", "paper")
    assert algorithm_preset("sarsa_window_3") == ("sarsa_window", "paper")
    assert run_params(spec, "sarsa_window_3")[0].window == 3
    assert run_params(spec, "sarsa_lambda+epsilon_schedule+constant")[0].epsilon_schedule == (
        "constant"
    )
    # The sweep is part of the hash: another value is another spec.
    other = parse_spec(SWEEP_SPEC.replace("lam = [0, 0.5, 1]", "lam = [0, 0.5, 0.9]"))
    assert other.spec_hash != spec.spec_hash
    fewer = parse_spec(SWEEP_SPEC.replace("runs = 3", "runs = 2"))
    assert fewer.spec_hash != spec.spec_hash


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("lam = [2.0]", "lam must lie"),
        ("bogus = [1]", "unknown key 'bogus'"),
        ("lam = []", "non-empty list"),
        ("lam = [0.5, 0.5]", "twice"),
        ('algorithm = "sarsa_landmark_mdd"\nlam = [0.5]', "algorithm must be one of"),
        ("runs = 0\nlam = [0.5]", "must be an integer >= 1"),
    ],
)
def test_bad_sweep_is_one_line_error(table, message):
    from landmark_rl.experiments.spec import parse_spec

    text = SWEEP_SPEC.split("[sweep]")[0] + "[sweep]\n" + table + "\n"
    with pytest.raises(LandmarkRLError, match=message) as error:
        parse_spec(text)
    assert "\n" not in str(error.value)


def test_entry_runs_must_name_an_entry():
    from landmark_rl.experiments.spec import parse_spec

    with pytest.raises(LandmarkRLError, match="not an entry of the spec"):
        parse_spec(SWEEP_SPEC.replace("qmdp = 2", "sarsa_state = 2"))


def test_new_learning_fields_at_their_defaults_keep_old_hashes():
    from landmark_rl.experiments.spec import parse_spec

    base = SWEEP_SPEC.split("[sweep]")[0]
    explicit = base.replace("[episodes]", "[learning]\nwindow = 2\n\n[episodes]")
    changed = base.replace("[episodes]", "[learning]\nwindow = 3\n\n[episodes]")
    assert parse_spec(explicit).spec_hash == parse_spec(base).spec_hash
    assert parse_spec(changed).spec_hash != parse_spec(base).spec_hash


def test_every_run_stores_its_greedy_evaluation_and_its_entry_parameters():
    from landmark_rl.experiments.spec import parse_spec
    from landmark_rl.experiments.store import RunAddress
    from landmark_rl.experiments.worker import GREEDY_EPISODES, execute_run

    spec = parse_spec(SWEEP_SPEC)
    records = {
        name: execute_run(spec, RunAddress(spec.spec_hash, "four_rooms", name, 0))
        for name in ("sarsa_lambda", "sarsa_lambda+lam+0.0", "qmdp")
    }
    for record in records.values():
        assert record.data["greedy_steps"].shape == (GREEDY_EPISODES,)
        assert record.data["greedy_success"].dtype == bool
        assert record.timing["greedy_cpu_seconds"] >= 0.0
    assert records["sarsa_lambda+lam+0.0"].meta["learning"]["lam"] == 0.0
    assert records["sarsa_lambda"].meta["learning"]["lam"] == 0.9
    # Common seeding: λ changes the learning, so the two runs differ from the first update on.
    assert not np.array_equal(
        records["sarsa_lambda"].data["q"], records["sarsa_lambda+lam+0.0"].data["q"]
    )
    assert records["qmdp"].data["greedy_success"].mean() >= 0.95
