"""Continuous ``gym:`` targets in specs, their domain names, and the continuous report."""

from __future__ import annotations

import json

import numpy as np
import pytest

from landmark_rl.agents import learn
from landmark_rl.continuous.target import domain_name, target_of_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.report.continuous import NOT_COMPUTABLE, main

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
        ("gym:FrozenLake-v1", "Box observation space"),
    ],
)
def test_bad_gym_domain_in_a_spec_is_one_line_naming_the_file(entry, message):
    text = SPEC.replace('"gym:MountainCar-v0?observe=0&bins=8"]', f'"{entry}"]')
    with pytest.raises(LandmarkRLError, match=message) as info:
        parse_spec(text, "cont.toml")
    assert str(info.value).startswith("cont.toml: 'domains'") and "\n" not in str(info.value)


def test_sweep_and_report(tmp_path, capsys):
    spec_path = tmp_path / "cont.toml"
    spec_path.write_text(SPEC, encoding="utf-8")
    out = tmp_path / "report"
    args = [str(spec_path), "--results", str(tmp_path / "results"), "--out", str(out)]
    assert main([*args, "--workers", "1"]) == 0
    report = json.loads((out / "report.json").read_text(encoding="utf-8"))
    cart = report["domains"]["gym_CartPole-v1+observe_0_2+bins_6"]
    assert cart["hidden_dimensions"] == ["x_dot", "theta_dot"] and cart["observations"] == 36
    ddcf = cart["algorithms"]["sarsa_landmark_ddcf"]
    assert ddcf["runs"] == 2 and ddcf["precision"] == NOT_COMPUTABLE
    assert sum(b["runs"] for b in ddcf["identified_bins"]) == pytest.approx(
        ddcf["landmarks_per_run"]["mean"] * 2
    )
    assert (out / "figures" / "identified_bins.png").exists()
    assert "| `gym:CartPole-v1?observe=0,2&bins=6` | 36 |" in (out / "report.md").read_text()
    # Rerunning runs nothing new and rewrites the same numbers.
    assert main(args) == 0
    assert json.loads((out / "report.json").read_text(encoding="utf-8")) == report
