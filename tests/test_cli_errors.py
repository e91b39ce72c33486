"""Every command fails with one ``error:`` line and no traceback; targets load the same way."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from landmark_rl.cli import main

SMALL_MAP = """\
name: tiny
map:
#########
#...#..G#
#...D...#
#########
"""


def _one_error_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("error:"), err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "four_rooms", "--episodes", "x"],
        ["run", "four_rooms", "--alpha", "fast"],
        ["domains", "unexpected"],
        ["no-such-command"],
        [],
    ],
)
def test_bad_flags_give_one_error_line(argv, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    _one_error_line(capsys.readouterr().err)


def test_output_path_that_is_a_file_is_one_error_line(tmp_path, capsys):
    blocker = tmp_path / "not_a_dir"
    blocker.write_text("x")
    assert main(["show", "four_rooms", "--out", str(blocker)]) == 2  # refused before any work
    line = _one_error_line(capsys.readouterr().err)
    assert str(blocker) in line


def test_run_accepts_a_map_file(tmp_path, capsys):
    path = tmp_path / "tiny.map"
    path.write_text(SMALL_MAP)
    status = main(["run", str(path), "--episodes", "3", "--no-progress", "--json"])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    assert '"tiny"' in captured.out or "tiny" in captured.out


def test_landmarks_accepts_a_map_file(tmp_path, capsys):
    path = tmp_path / "tiny.map"
    path.write_text(SMALL_MAP)
    assert main(["landmarks", str(path), "--json"]) == 0
    assert '"name": "tiny"' in capsys.readouterr().out


def test_malformed_map_file_is_one_error_line(tmp_path, capsys):
    path = tmp_path / "broken.map"
    path.write_text("map:\n####\n#.G\n")
    for command in ("run", "show", "landmarks"):
        assert main([command, str(path)]) == 2
        line = _one_error_line(capsys.readouterr().err)
        assert "broken.map" in line


def test_unknown_target_lists_the_domains(capsys):
    assert main(["landmarks", "no_such_domain"]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "four_rooms" in line and ".POMDP" in line


def test_closed_stdout_is_not_a_traceback():
    # The read end is closed before the command writes, so every write hits EPIPE — what
    # `landmark-rl domains --json | head -1` does when head exits early.
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
    process = subprocess.Popen(
        [sys.executable, "-m", "landmark_rl", "domains", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    )
    process.stdout.close()
    err = process.stderr.read().decode()
    process.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    assert process.returncode == 0


def test_show_landmarks_on_a_gym_env_fails_before_learning(capsys, monkeypatch):
    import landmark_rl.cli.run as run_command

    def must_not_run(*args, **kwargs):
        raise AssertionError("learn() ran although the listing cannot be printed")

    monkeypatch.setattr(run_command, "learn", must_not_run)  # where the command looks it up
    assert main(["run", "gym:FrozenLake-v1", "--show-landmarks", "--episodes", "3"]) == 2
    assert "--show-landmarks" in _one_error_line(capsys.readouterr().err)


def test_learn_reads_a_map_file_like_the_command_line(tmp_path):
    import landmark_rl as lrl

    path = tmp_path / "tiny.map"
    path.write_text(SMALL_MAP)
    result = lrl.learn(str(path), algorithm="sarsa_lambda", episodes=3, seed=0)
    assert result.domain == "tiny" and len(result.steps) == 3
