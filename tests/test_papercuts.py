"""Small things a new user met: help texts, one precision/recall, options accepted without effect,
spec entries in ``run``, long listings, unlabelled progress, ``report --no-progress``."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from landmark_rl import domains, learn
from landmark_rl.agents.params import LearningParams
from landmark_rl.cli import build_parser, main
from landmark_rl.discovery.report import MAX_LISTED_MISSED, format_landmarks
from landmark_rl.experiments.spec import parse_spec

ROOT = Path(__file__).resolve().parents[1]


def _help(command: str) -> str:
    parser = build_parser()
    sub = parser._subparsers._group_actions[0].choices[command]  # type: ignore[union-attr]
    return " ".join(sub.format_help().split())


@pytest.mark.parametrize("command", ["run", "show", "landmarks"])
def test_target_help_names_every_kind_of_target(command):
    text = _help(command)
    for kind in ("minigrid:", "gym:", ".map", ".POMDP"):
        assert kind in text, f"{command} --help omits {kind}"


def test_run_help_names_curve_out_in_its_description():
    assert "The learning curve: --curve-out PREFIX" in _help("run")


# ----------------------------------------------------------------------------- show --identify


def _show_identify(capsys, *extra: str) -> str:
    assert main(["show", "four_rooms", "--identify", "ddcf", "--episodes", "300", *extra]) == 0
    return capsys.readouterr().out


def test_show_identify_counts_recall_as_run_does(capsys):
    """Goal observations are left out of both (docs/decisions.md#precision-recall)."""
    out = _show_identify(capsys)
    shown = re.search(r"precision (\S+), recall (\S+) of (\d+)", out)
    assert shown is not None, out
    assert main(["run", "four_rooms", "--algorithm", "sarsa_landmark_ddcf", "--episodes", "300",
                 "--json"]) == 0  # fmt: skip
    summary = json.loads(capsys.readouterr().out)
    assert shown[1] == f"{summary['precision']:.2f}"
    assert shown[2] == f"{summary['recall']:.2f}"
    model = domains.load_domain("four_rooms")
    truth = set(model.landmark_observations.tolist()) - set(model.goal_observations.tolist())
    assert int(shown[3]) == len(truth)
    assert summary["recall"] > 0  # a recall the goals' count would change


def test_show_identify_takes_the_discovery_preset(capsys):
    out = _show_identify(capsys, "--discovery-preset", "improved")
    assert "improved preset" in out
    expected = learn(
        domains.load_domain("four_rooms"), "sarsa_landmark_ddcf", episodes=300, seed=0,
        discovery=__import__("landmark_rl").discovery.DiscoveryParams.preset("improved"),
    )  # fmt: skip
    assert f"{len(expected.landmarks)} landmark observation" in out or not len(expected.landmarks)


def test_show_discovery_preset_without_identify_is_refused(capsys):
    assert main(["show", "four_rooms", "--discovery-preset", "improved"]) == 2
    assert "--discovery-preset is an option of --identify" in capsys.readouterr().err


def test_missed_landmarks_are_listed_up_to_a_count():
    model = domains.load_domain("large_landmark_grid")
    result = learn(
        model, "sarsa_landmark_ddcf", seed=0, params=LearningParams(episodes=2, max_steps=50)
    )
    text = format_landmarks(model, result)
    line = next(x for x in text.splitlines() if "missed true landmarks" in x)
    missed = len(model.landmark_observations) - len(model.goal_observations) - len(result.landmarks)
    assert missed > MAX_LISTED_MISSED
    assert f"missed true landmarks ({missed})" in line
    assert f"… ({missed - MAX_LISTED_MISSED} more)" in line
    assert line.count(",") == MAX_LISTED_MISSED


# ----------------------------------------------------------------------------- options


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--algorithm", "sarsa_lambda", "--window", "3"], "--window applies to sarsa_window only"),
        (["--algorithm", "sarsa_lambda", "--window-without-actions"], "--window-without-actions"),
        (
            ["--algorithm", "sarsa_lambda", "--qmdp-epsilon", "0.1"],
            "--qmdp-epsilon applies to qmdp",
        ),
        (["--algorithm", "sarsa_lambda", "--shaping"], "--shaping applies to sarsa_landmark,"),
        (["--algorithm", "sarsa_landmark_none", "--shaping"], "not sarsa_landmark_none"),
        (["--algorithm", "sarsa_lambda", "--memory-split", "zero"], "--memory-split applies to"),
        (["--algorithm", "sarsa_lambda", "--memory-cap", "10"], "sarsa_landmark_memory*"),
        (["--algorithm", "qmdp", "--lam", "0.5"], "--lam does not apply to qmdp"),
        (["--algorithm", "qmdp", "--alpha", "0.5"], "--alpha does not apply to qmdp"),
        (["--algorithm", "sarsa_window_3", "--window", "4"], "sarsa_window_3 sets window = 3"),
    ],
)
def test_options_a_learner_would_ignore_are_refused_in_one_line(argv, message, capsys):
    assert main(["run", "four_rooms", "--episodes", "3", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and message in err, err


@pytest.mark.parametrize(
    ("argv"),
    [
        ["--algorithm", "sarsa_window", "--window", "3", "--window-without-actions"],
        ["--algorithm", "qmdp", "--qmdp-epsilon", "0.1"],
        ["--algorithm", "sarsa_landmark", "--shaping"],
        ["--algorithm", "sarsa_landmark_memory_mdd", "--memory-split", "zero"],
    ],
)
def test_options_of_their_learner_are_accepted(argv, capsys):
    assert main(["run", "four_rooms", "--episodes", "3", "--json", *argv]) == 0
    capsys.readouterr()


@pytest.mark.parametrize(
    ("entry", "learner", "fields"),
    [
        ("sarsa_landmark_shaped", "sarsa_landmark", {"shaping": True}),
        ("sarsa_window_3", "sarsa_window", {"window": 3}),
    ],
)
def test_run_takes_a_spec_entry_and_runs_it_as_the_spec_does(entry, learner, fields, capsys):
    assert main(["run", "four_rooms", "--algorithm", entry, "--episodes", "20", "--seed", "4",
                 "--json"]) == 0  # fmt: skip
    summary = json.loads(capsys.readouterr().out)
    assert summary["algorithm"] == entry
    for key, value in fields.items():
        assert summary["params"][key] == value
    expected = learn(
        domains.load_domain("four_rooms"), learner, seed=4,
        params=LearningParams(episodes=20, **fields),
    )  # fmt: skip
    assert summary["mean_steps"] == pytest.approx(float(np.mean(expected.steps)), abs=0)


def test_run_takes_an_improved_entry_with_its_preset(capsys):
    argv = ["run", "four_rooms", "--algorithm", "sarsa_landmark_mdd_improved", "--episodes", "5"]
    assert main([*argv, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["discovery_preset"] == "improved"
    assert main([*argv, "--discovery-preset", "paper"]) == 2
    assert "runs the improved preset" in capsys.readouterr().err


SWEEP = """
name = "s"
root_seed = 1
runs = 2
domains = ["four_rooms"]
algorithms = ["sarsa_lambda"]
[sweep]
algorithm = "{algorithm}"
{key} = {values}
"""


@pytest.mark.parametrize(
    ("algorithm", "key", "values"),
    [("sarsa_lambda", "window", "[2, 3]"), ("sarsa_lambda", "shaping", "[true, false]"),
     ("sarsa_landmark_none", "shaping_scale", "[1.0, 2.0]")],
)  # fmt: skip
def test_a_sweep_of_a_parameter_its_learner_ignores_is_refused(algorithm, key, values):
    text = SWEEP.format(algorithm=algorithm, key=key, values=values)
    with pytest.raises(Exception, match=rf"\[sweep\] {key} applies to .* not {algorithm}"):
        parse_spec(text, source="s.toml")
    parse_spec(SWEEP.format(algorithm="sarsa_window", key="window", values="[2, 3]"))


# ----------------------------------------------------------------------------- progress


def test_the_sweep_progress_line_labels_both_durations(tmp_path):
    spec = tmp_path / "tiny.toml"
    spec.write_text(
        'name = "tiny"\nroot_seed = 1\nruns = 1\ndomains = ["four_rooms"]\n'
        'algorithms = ["sarsa_lambda"]\n[episodes]\nfour_rooms = 3\n'
    )
    done = subprocess.run(
        [sys.executable, "-m", "landmark_rl", "reproduce", "--spec", str(spec), "--out",
         str(tmp_path / "results"), "--no-report", "--workers", "1"],
        capture_output=True, text=True, env={**os.environ, "COLUMNS": "200"}, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    line = next(x for x in done.stderr.splitlines() if " runs " in x and "left" in x)
    assert re.search(r"elapsed \d+:\d\d:\d\d left", line), line


def test_report_takes_no_progress_and_passes_it_to_the_cpu_pass(tmp_path, monkeypatch):
    from test_report import _fill

    seen = []
    monkeypatch.setattr(
        "landmark_rl.experiments.cpu_pass.run_cpu_pass",
        lambda spec_dir, repeats, progress=True: seen.append(progress),
    )
    store = _fill(tmp_path / "results")
    assert main(["report", str(store.root), "--no-progress", "--no-figures"]) == 0
    assert seen == [False]


# ----------------------------------------------------------------------------- generate, warnings


def test_the_room_lattice_has_a_name_apart_from_rooms_grid_and_its_old_name_warns(capsys):
    assert main(["generate", "--kind", "room_lattice", "--rooms", "2"]) == 0
    lattice = capsys.readouterr()
    assert "name: room_lattice_2x9" in lattice.out and lattice.err == ""
    assert main(["generate", "--kind", "room_grid", "--rooms", "2"]) == 0
    old = capsys.readouterr()
    assert old.out == lattice.out
    assert old.err.startswith("warning: ") and "--kind room_lattice" in old.err
    assert "room_lattice" in _help("generate") and "rooms_grid" in _help("generate")


def test_a_gymnasium_warning_prints_without_ansi_codes(capsys):
    pytest.importorskip("gymnasium")
    main(["run", "gym:CliffWalking-v0", "--episodes", "2"])
    err = capsys.readouterr().err
    assert "out of date" in err and "\x1b" not in err, repr(err)


def test_curve_out_is_in_the_tours_that_run():
    from test_readme import BLOCKS

    for page in ("README.md", "docs/getting-started.md"):
        running = [b for b in BLOCKS if b.file == page and b.marker == "" and b.language == "sh"]
        assert any("--curve-out" in b.text for b in running), page
