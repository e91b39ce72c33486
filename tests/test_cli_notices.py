"""One-line notices of `run` on stderr: cold numba cache, no terminal state, no landmarks found."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from landmark_rl.agents import jit_cache
from landmark_rl.cli import main

#: Two states, two actions, two observations, no terminal state (like tiger or hallway).
NO_TERMINAL_POMDP = """\
discount: 0.95
values: reward
states: left right
actions: stay move
observations: see-left see-right
start: uniform
T: stay identity
T: move
0 1
1 0
O: *
1 0
0 1
R: move : left : right : * 1
"""

SRC = Path(__file__).resolve().parents[1] / "src"


@pytest.fixture()
def no_terminal_file(tmp_path):
    path = tmp_path / "loop.POMDP"
    path.write_text(NO_TERMINAL_POMDP, encoding="utf-8")
    return path


def test_a_file_without_terminal_states_warns_once(no_terminal_file, capsys):
    status = main(["run", str(no_terminal_file), "--episodes", "2", "--max-steps", "7", "--json"])
    assert status == 0
    captured = capsys.readouterr()
    warnings = [line for line in captured.err.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1
    assert "loop.POMDP has no terminal state" in warnings[0]
    assert "(7 steps)" in warnings[0] and "--terminal-states" in warnings[0]
    assert json.loads(captured.out)["mean_steps"] == 7.0


def test_terminal_states_given_silence_the_warning(no_terminal_file, capsys):
    args = ["run", str(no_terminal_file), "--episodes", "2", "--terminal-states", "right"]
    assert main([*args, "--json"]) == 0
    assert "warning" not in capsys.readouterr().err


def test_empty_identified_set_without_goals_names_the_missing_positive_bags(
    no_terminal_file, capsys
):
    args = ["run", str(no_terminal_file), "--algorithm", "sarsa_landmark_ddcf"]
    assert main([*args, "--episodes", "3", "--max-steps", "5", "--json"]) == 0
    err = capsys.readouterr().err
    assert "warning: no landmarks identified: no episode of the 3 identification episodes" in err
    assert "no positive bag" in err


def test_empty_identified_set_with_goals_names_the_threshold(capsys):
    args = ["run", "four_rooms", "--algorithm", "sarsa_landmark_ddcf", "--episodes", "20"]
    assert main([*args, "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["n_landmarks"] == 0
    assert "warning: no landmarks identified: no concept stayed a diverse-density peak" in (
        captured.err
    )


def test_a_run_that_finds_landmarks_does_not_warn(capsys):
    args = ["run", "zigzag", "--algorithm", "sarsa_landmark_ddcf", "--episodes", "300"]
    assert main([*args, "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["n_landmarks"] > 0
    assert "warning" not in captured.err


def test_no_compile_notice_once_the_kernels_are_compiled(capsys):
    assert main(["run", "four_rooms", "--episodes", "3", "--json"]) == 0
    capsys.readouterr()
    assert jit_cache.cold_kernels() == []
    assert main(["run", "four_rooms", "--episodes", "3", "--json"]) == 0
    assert jit_cache.NOTICE not in capsys.readouterr().err


@pytest.mark.slow
def test_compile_notice_on_a_cold_cache_only(tmp_path):
    # A fresh NUMBA_CACHE_DIR is a cold cache: the first run compiles and says so, the second
    # loads the kernels from that directory and is silent.
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": str(SRC)}
    command = [sys.executable, "-m", "landmark_rl", "run", "four_rooms", "--episodes", "5"]
    first = subprocess.run([*command, "--json"], env=env, capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    assert first.stderr.count(jit_cache.NOTICE) == 1
    second = subprocess.run([*command, "--json"], env=env, capture_output=True, text=True)
    assert second.returncode == 0, second.stderr
    assert jit_cache.NOTICE not in second.stderr
