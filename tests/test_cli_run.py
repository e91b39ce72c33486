"""``landmark-rl run``: summaries, JSON, curves, targets and bad arguments."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from landmark_rl.cli import main


def run_json(capsys, *argv):
    assert main(["run", *argv, "--json"]) == 0
    out = capsys.readouterr().out
    return json.loads(out)


def test_run_json_has_the_contract_fields(capsys):
    data = run_json(capsys, "four_rooms", "--episodes", "50", "--seed", "3", "--max-steps", "300")
    for key in (
        "domain", "algorithm", "episodes", "seed", "mean_steps", "last100_mean_steps",
        "wall_seconds", "steps_per_second", "mean_return", "last100_mean_return", "landmarks",
    ):  # fmt: skip
        assert key in data
    assert data["domain"] == "four_rooms" and data["algorithm"] == "sarsa_landmark"
    assert data["episodes"] == 50 and data["seed"] == 3
    from landmark_rl.domains import load_domain

    model = load_domain("four_rooms")
    assert data["landmarks"] == [
        model.observation_names[o] for o in np.flatnonzero(model.designer_landmark_mask)
    ]


def test_run_is_reproducible_and_matches_learn(capsys):
    from landmark_rl import LearningParams, learn

    args = ("four_rooms", "--algorithm", "sarsa_lambda", "--episodes", "40", "--seed", "5")
    a = run_json(capsys, *args)
    b = run_json(capsys, *args)
    direct = learn("four_rooms", "sarsa_lambda", episodes=40, seed=5, params=LearningParams())
    assert a["mean_steps"] == b["mean_steps"] == pytest.approx(direct.steps.mean())
    assert a["landmarks"] == []


def test_run_the_ablation_without_landmarks(capsys):
    from landmark_rl import LearningParams, learn

    args = ("four_rooms", "--algorithm", "sarsa_landmark_none", "--episodes", "40", "--seed", "2")
    data = run_json(capsys, *args)
    assert data["algorithm"] == "sarsa_landmark_none" and data["landmarks"] == []
    lam1 = learn("four_rooms", "sarsa_lambda", episodes=40, seed=2, params=LearningParams(lam=1))
    assert data["mean_steps"] == pytest.approx(lam1.steps.mean(), rel=0, abs=0)


def test_run_summary_table_and_curve(tmp_path, capsys):
    prefix = tmp_path / "curve"
    code = main(["run", "four_rooms", "--episodes", "30", "--curve-out", str(prefix)])
    assert code == 0
    out = capsys.readouterr().out
    assert "mean steps / episode" in out and "steps / s" in out
    with open(f"{prefix}.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 30 and float(rows[0]["epsilon"]) == 0.5 and float(rows[-1]["epsilon"]) == 0
    assert (tmp_path / "curve.png").stat().st_size > 1000


def test_run_gym_target(capsys):
    data = run_json(
        capsys, "gym:CliffWalking-v1", "--algorithm", "sarsa_lambda", "--episodes", "20",
        "--alpha", "0.5", "--lam", "0", "--epsilon-schedule", "constant", "--epsilon-start", "0.1",
    )  # fmt: skip
    assert data["domain"] == "CliffWalking-v1" and data["episodes"] == 20


def test_run_given_landmarks(capsys):
    data = run_json(capsys, "four_rooms", "--episodes", "5", "--landmarks", "0,1")
    from landmark_rl.domains import load_domain

    names = load_domain("four_rooms").observation_names
    assert data["landmarks"] == [names[0], names[1]]


def test_run_pomdp_file(tmp_path, capsys):
    from landmark_rl import io
    from test_agents_kernels import random_pomdp

    path = tmp_path / "tiny.POMDP"
    io.write_pomdp(random_pomdp(2, obs_reward=False), path)
    data = run_json(capsys, str(path), "--episodes", "10", "--max-steps", "50")
    assert data["episodes"] == 10


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["four_rooms", "--algorithm", "q_learning"], "unknown algorithm 'q_learning'"),
        (["four_rooms", "--alpha", "1.5"], "alpha must lie in (0, 1]"),
        (["four_rooms", "--alpha", "0"], "alpha must lie in (0, 1]"),
        (["four_rooms", "--episodes", "0"], "episodes must be a positive integer"),
        (["four_rooms", "--episodes", "-4"], "episodes must be a positive integer"),
        (["four_rooms", "--landmarks", "999"], "out of range"),
        (["gym:Pendulum-v1", "--algorithm", "sarsa_lambda"], "add actions=N"),
        (["gym:NoSuchEnv-v0"], "gym:NoSuchEnv-v0"),
        (["no_such_domain"], "no_such_domain"),
        (["four_rooms", "--epsilon-schedule", "cosine"], "unknown schedule 'cosine'"),
    ],
)
def test_run_bad_arguments_give_one_error_line(argv, message, capsys):
    code = main(["run", *argv])
    captured = capsys.readouterr()
    assert code != 0
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("error:") and message in lines[0]
    assert "Traceback" not in captured.err
