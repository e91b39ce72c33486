"""Continuous ``gym:`` targets in specs, their domain names, and the continuous report."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from landmark_rl.agents import learn
from landmark_rl.cli import main
from landmark_rl.continuous.target import domain_name, target_of_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.report.continuous import NOT_COMPUTABLE

SPEC = """
name = "cont"
root_seed = 3
runs = 2
domains = ["gym:CartPole-v1?observe=0,2&bins=6", "gym:MountainCar-v0?observe=0&bins=8"]
algorithms = ["sarsa_lambda", "sarsa_landmark_ddcf"]

[episodes]
"gym:CartPole-v1?observe=0,2&bins=6" = 40
"gym:MountainCar-v0?observe=0&bins=8" = 20
"""


@pytest.mark.parametrize(
    "target",
    [
        "gym:CartPole-v1",
        "gym:CartPole-v1?observe=0,2&bins=10",
        "gym:MountainCar-v0?bins=4,5&low=-1.2,-0.07&high=0.6,0.07",
        "gym:Pendulum-v1?actions=5&bins=4",
        "gym:Foo-v0?low=1e+20,-2.5e-3",
    ],
)
def test_domain_name_round_trip(target):
    name = domain_name(target)
    assert name.startswith("gym_") and not set(name) & set(":?&=,")
    back = target_of_domain(name)
    assert domain_name(back) == name
    if "e+" not in target:
        assert back == target


def test_spec_takes_gym_targets_under_their_domain_names():
    spec = parse_spec(SPEC, "cont.toml")
    assert spec.domains == (
        "gym_CartPole-v1+observe_0_2+bins_6",
        "gym_MountainCar-v0+observe_0+bins_8",
    )
    assert spec.episodes[spec.domains[0]] == 40
    # The hash covers the discretisation: other bins, other hash.
    other = parse_spec(SPEC.replace("bins=6", "bins=7"), "cont.toml")
    assert other.spec_hash != spec.spec_hash


def test_learn_accepts_the_domain_name():
    by_name = learn("gym_CartPole-v1+observe_0_2+bins_6", "sarsa_lambda", episodes=20, seed=4)
    by_target = learn("gym:CartPole-v1?observe=0,2&bins=6", "sarsa_lambda", episodes=20, seed=4)
    assert np.array_equal(by_name.steps, by_target.steps)
    assert by_name.domain == "gym_CartPole-v1+observe_0_2+bins_6"


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ("gym:CartPole-v1?bins=0", "expected ≥ 1"),
        ("gym:Pendulum-v1", "add actions=N"),
        ("gym:Blackjack-v1", "Box observation space"),
    ],
)
def test_bad_gym_domain_in_a_spec_is_one_line_naming_the_file(entry, message):
    text = SPEC.replace('"gym:MountainCar-v0?observe=0&bins=8"]', f'"{entry}"]')
    with pytest.raises(LandmarkRLError, match=message) as info:
        parse_spec(text, "cont.toml")
    line = text[: text.index(f'"{entry}"')].count("\n") + 1
    assert re.match(rf"cont\.toml:{line}:\d+: 'domains'", str(info.value))
    assert "\n" not in str(info.value)


def test_reproduce_and_report_through_the_cli(tmp_path, capsys):
    spec_path = tmp_path / "cont.toml"
    spec_path.write_text(SPEC, encoding="utf-8")
    results = tmp_path / "results"
    spec_hash = parse_spec(SPEC, "cont.toml").spec_hash
    argv = ["reproduce", "--spec", str(spec_path), "--out", str(results), "--no-progress"]
    assert main([*argv, "--workers", "1"]) == 0
    spec_dir = results / spec_hash
    report = json.loads((spec_dir / "report.json").read_text(encoding="utf-8"))
    cart = report["domains"]["gym_CartPole-v1+observe_0_2+bins_6"]
    assert cart["hidden_dimensions"] == ["x_dot", "theta_dot"] and cart["observations"] == 36
    ddcf = cart["algorithms"]["sarsa_landmark_ddcf"]
    assert ddcf["runs"] == 2 and ddcf["precision"] == NOT_COMPUTABLE
    assert sum(b["runs"] for b in ddcf["identified_bins"]) == pytest.approx(
        ddcf["landmarks_per_run"]["mean"] * 2
    )
    assert (spec_dir / "figures" / "identified_bins.png").exists()
    assert "| `gym:CartPole-v1?observe=0,2&bins=6` | 36 |" in (spec_dir / "report.md").read_text()
    import gymnasium

    assert report["gymnasium_versions"] == [gymnasium.__version__]
    # No oracle runs (no ground truth), and no CPU pass (the continuous report has no Figure 4).
    run_file = (
        spec_dir / "gym_CartPole-v1+observe_0_2+bins_6" / "sarsa_landmark_ddcf" / "run_0000.npz"
    )
    with np.load(run_file) as run:
        assert run["steps"].shape == (40,)
        assert not [k for k in run.files if k.startswith("oracle")]
    assert not (spec_dir / "cpu_pass.json").exists()
    # Rerunning runs nothing new and rewrites the same numbers; `report` writes the same report.
    capsys.readouterr()
    assert main(argv) == 0
    assert "0 runs done now, 8 already stored" in capsys.readouterr().err
    assert json.loads((spec_dir / "report.json").read_text(encoding="utf-8")) == report
    out = tmp_path / "elsewhere"
    assert main(["report", str(results), "--out", str(out)]) == 0
    assert json.loads((out / "report.json").read_text(encoding="utf-8")) == report


def test_run_json_says_why_precision_is_null_on_a_continuous_target(capsys):
    target = "gym:CartPole-v1?observe=0,2&bins=6"
    argv = ["run", target, "--algorithm", "sarsa_landmark_ddcf", "--episodes", "30", "--json"]
    assert main([*argv, "--seed", "1", "--no-progress"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["precision"] is None and data["recall"] is None
    reason = "not computable: no ground truth on a continuous target"
    assert data["undefined"]["precision"] == reason and data["undefined"]["recall"] == reason


def test_run_json_keeps_the_model_reasons_on_a_model_target(capsys):
    argv = ["run", "four_rooms", "--algorithm", "sarsa_landmark_ddcf", "--episodes", "3", "--json"]
    assert main([*argv, "--max-steps", "5", "--no-progress"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert "no ground truth" not in json.dumps(data.get("undefined", {}))


def test_compiled_targets_hash_without_the_gymnasium_version(monkeypatch):
    import gymnasium

    from landmark_rl.agents.api import make_gym_env

    compiled = make_gym_env("gym:CartPole-v1?observe=0,2&bins=6")
    loop = make_gym_env("gym:Pendulum-v1?actions=3&bins=4")
    assert compiled.compiled and not loop.compiled
    before = compiled.fingerprint, loop.fingerprint
    monkeypatch.setattr(gymnasium, "__version__", "0.0.0-other")
    # The compiled dynamics are ours (replayed against the installed Gymnasium by the tests):
    # another release does not change their runs; the Python loop is Gymnasium's own step().
    assert compiled.fingerprint == before[0]
    assert loop.fingerprint != before[1]
