"""Options checked before any work: bounds, empty strings, options that would have no effect;
and the command lines that printed a traceback or ran code before their error."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from landmark_rl.cli import main

SPEC = """
name = "tiny"
root_seed = 3
runs = 1
domains = ["zigzag"]
algorithms = ["sarsa_lambda"]
[episodes]
zigzag = 5
"""


def _refused(capsys, argv: list[str]) -> str:
    try:
        status = main(argv)
    except SystemExit as stop:  # argparse's own refusal
        status = stop.code
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert status == 2, err
    assert "Traceback" not in err and len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


@pytest.mark.parametrize(
    "extra, flag",
    [
        (["--cpu-repeats", "0"], "--cpu-repeats"),
        (["--runs-per-task", "0"], "--runs-per-task"),
        (["--workers", "99999999999999999999"], "--workers"),
        (["--workers", "0"], "--workers"),
        (["--no-cpu-pass", "--cpu-repeats", "3"], "--cpu-repeats"),
        (["--no-report", "--cpu-repeats", "3"], "--cpu-repeats"),
    ],
)
def test_reproduce_options_are_checked_before_anything_is_written(tmp_path, capsys, extra, flag):
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    line = _refused(capsys, ["reproduce", "--spec", str(spec), "--out", str(out), *extra])
    assert flag in line
    assert not out.exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["reproduce", "--spec", ""],
        ["reproduce", "--out", ""],
        ["report", ""],
        ["report", ".", "--out", ""],
        ["show", "four_rooms", "--out", ""],
        ["run", "four_rooms", "--curve-out", ""],
        ["generate", "--kind", "rooms_row", "--out", ""],
        ["export", "zigzag", ""],
        ["run", "four_rooms", "--landmarks", ""],
        ["run", "four_rooms", "--landmarks", ",,,"],
        ["run", "four_rooms", "--landmarks", "1,,2"],
    ],
)
def test_empty_values_are_refused(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    line = _refused(capsys, argv)
    assert "empty" in line
    assert list(tmp_path.iterdir()) == []  # nothing written in the current folder either


@pytest.mark.parametrize(
    "argv, words",
    [
        (["run", "four_rooms", "--terminal-states", "1"], ("--terminal-states", "a domain")),
        (["run", "gym:CliffWalking-v1", "--goal-states", "1"], ("--goal-states", "Gymnasium")),
        (["landmarks", "four_rooms", "--success-reward", "1"], ("--success-reward", "a domain")),
        (["run", "{map}", "--tolerance", "0.1"], ("--tolerance", "a map file")),
        (
            ["run", "four_rooms", "--algorithm", "sarsa_lambda", "--landmarks", "1"],
            ("sarsa_lambda",),
        ),
        (["run", "four_rooms", "--algorithm", "sarsa_landmark_mdd", "--landmarks", "1"], ("own",)),
        (["run", "four_rooms", "--discovery-preset", "improved"], ("--discovery-preset",)),
        (["show", "four_rooms", "--svg"], ("--svg", "--out")),
        (["generate", "--kind", "rooms_row", "--rooms", "-5"], ("--rooms", "room_lattice")),
        (["generate", "--kind", "rooms_grid", "--room-size", "5"], ("--room-size", "room_lattice")),
    ],
)
def test_options_without_effect_are_refused(tmp_path, capsys, argv, words):
    grid = tmp_path / "g.map"
    grid.write_text("name: g\nmap:\n#####\n#S.G#\n#####\n")
    line = _refused(capsys, [str(grid) if a == "{map}" else a for a in argv])
    assert all(word in line for word in words), line


def test_curve_out_naming_a_directory_writes_inside_it(tmp_path, capsys):
    folder = tmp_path / "curves"
    folder.mkdir()
    assert main(["run", "zigzag", "--episodes", "3", "--curve-out", f"{folder}/"]) == 0
    assert sorted(p.name for p in folder.iterdir()) == ["curve.csv", "curve.png", "curve.svg"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["curves"]


def _cli(*argv: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "landmark_rl", *argv],
        capture_output=True,
        text=True,
        timeout=120,
        **kwargs,
    )


def test_a_closed_stdout_is_no_traceback():
    done = _cli("domains", stdout=None, close_fds=True, pass_fds=(), preexec_fn=_close_stdout)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr


def _close_stdout() -> None:
    import os

    os.close(1)


def test_a_gym_id_with_a_non_distribution_module_is_refused_before_importing_it(tmp_path):
    (tmp_path / "plantedmod.py").write_text("print('IMPORTED')\n")
    for target, module in (("gym:this:X-v0", "this"), ("gym:plantedmod:X-v0", "plantedmod")):
        done = _cli("run", target, "--episodes", "1", cwd=tmp_path)
        assert done.returncode == 2, done.stderr
        assert "IMPORTED" not in done.stdout and "Zen of Python" not in done.stdout
        assert "Beautiful is better" not in done.stdout, done.stdout
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and module in lines[0] and "installed distribution" in lines[0]


def test_a_malformed_gym_id_is_refused(capsys):
    assert "expected gym:" in _refused(capsys, ["run", "gym:a:b:c-v0"])


def test_a_minigrid_env_with_a_missing_dependency_is_one_line(capsys):
    pytest.importorskip("minigrid")
    try:
        import imageio  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.skip("imageio is installed: the WFC env builds")
    line = _refused(capsys, ["run", "minigrid:MiniGrid-WFC-MazeSimple-v0", "--episodes", "1"])
    assert "imageio" in line


@pytest.mark.parametrize(
    "argv",
    [
        ["reproduce", "--spec", "{spec}", "--out", "{fifo}"],
        ["show", "four_rooms", "--out", "{fifo}"],
        ["report", "{tmp}", "--out", "{fifo}"],
        ["run", "zigzag", "--episodes", "2", "--curve-out", "{fifo_prefix}"],
        ["run", "zigzag", "--episodes", "2", "--curve-out", "{fifo}/"],
        ["run", "zigzag", "--episodes", "2", "--curve-out", "{fifo}/under/x"],
        ["run", "zigzag", "--episodes", "2", "--save", "{fifo}/under/r.npz"],
        ["show", "four_rooms", "--out", "{fifo}/under"],
        ["export", "zigzag", "{fifo}"],
        ["generate", "--kind", "rooms_row", "--out", "{fifo}"],
    ],
)
def test_a_fifo_as_output_or_as_its_folder_is_refused_before_any_work(tmp_path, capsys, argv):
    import os

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    os.mkfifo(tmp_path / "curve.csv")
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    values = {"{spec}": str(spec), "{fifo}": str(fifo), "{tmp}": str(tmp_path),
              "{fifo_prefix}": str(tmp_path / "curve")}  # fmt: skip
    argv = [
        values.get(a, a.replace("{fifo}", str(fifo)).replace("{tmp}", str(tmp_path))) for a in argv
    ]
    start = time.monotonic()
    _refused(capsys, argv)
    assert time.monotonic() - start < 10  # refused before learning or sweeping
    assert fifo.is_fifo() and (tmp_path / "curve.csv").is_fifo()


@pytest.mark.parametrize(
    "argv, words",
    [
        (["reproduce", "--spec", "{spec}", "--out", "{out}", "--slurm-option", "a=b"], "slurm"),
        (["show", "four_rooms", "--identify", "mdd", "--seed", "-1"], "--seed"),
        (["show", "four_rooms", "--identify", "mdd", "--episodes", "0"], "--episodes"),
    ],
)
def test_more_options_refused_before_any_output(tmp_path, capsys, argv, words):
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    argv = [a.replace("{spec}", str(spec)).replace("{out}", str(tmp_path / "o")) for a in argv]
    status = main(argv)
    captured = capsys.readouterr()
    assert status == 2 and words in captured.err and captured.out == ""
    assert not (tmp_path / "o").exists()


def test_landmark_options_on_the_learners_beyond_trace_cutting(capsys) -> None:
    """The learners given landmarks take --landmarks; the identifying ones take their preset from
    their name, and the refusal says so (it once said they "identify no landmarks")."""
    message = _refused(
        capsys, ["run", "four_rooms", "--algorithm", "q_landmark_ddcf", "--discovery-preset",
                 "improved", "--episodes", "3"],
    )  # fmt: skip
    assert "preset is part of its name" in message and "identifies no landmarks" not in message
    message = _refused(
        capsys, ["run", "four_rooms", "--algorithm", "sarsa_landmark_memory_ddcf", "--landmarks",
                 "1", "--episodes", "3"],
    )  # fmt: skip
    assert "identifies its own landmarks" in message
    assert "uses no landmarks" in _refused(
        capsys, ["run", "four_rooms", "--algorithm", "q_lambda", "--landmarks", "1"]
    )
    argv = ["run", "four_rooms", "--algorithm", "q_landmark", "--landmarks", "1", "--episodes", "3"]
    assert main([*argv, "--no-progress"]) == 0
