"""Issue 14, the command line, paths and numbers: tracebacks and silent accepts of the issue.

Every command here must end with one ``error: ...`` line and exit status 2 (no traceback), and
nothing may be written outside ``--out``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from landmark_rl import files
from landmark_rl.agents import LearningParams, learn
from landmark_rl.cli import main
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments import spec as spec_module
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.model import FinitePOMDP, Presentation

CORPUS = Path(__file__).resolve().parents[2] / "shared" / "pomdp-corpus"

SPEC = """
name = "tiny"
root_seed = 3
runs = 1
domains = ["zigzag"]
algorithms = ["sarsa_lambda"]
[episodes]
zigzag = 20
"""


def _one_error(capsys, argv: list[str]) -> str:
    status = main(argv)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert status == 2, err
    assert "Traceback" not in err and lines[-1].startswith("error: "), err
    return lines[-1]


def test_gym_target_of_a_missing_module(capsys):
    line = _one_error(capsys, ["run", "gym:nosuchmodule:Foo-v0", "--episodes", "1"])
    assert "nosuchmodule" in line


def test_report_on_a_manifest_that_is_a_list_or_lacks_spec_hash(tmp_path, capsys):
    spec_dir = tmp_path / "abc123"
    spec_dir.mkdir()
    (spec_dir / "manifest.json").write_text("[]")
    assert "expected a JSON object" in _one_error(capsys, ["report", str(spec_dir)])
    (spec_dir / "manifest.json").write_text('{"name": "x"}')
    assert "spec_hash" in _one_error(capsys, ["report", str(spec_dir)])
    (spec_dir / "manifest.json").write_bytes(b"\xff\xfe\x00")
    assert "unreadable manifest" in _one_error(capsys, ["report", str(spec_dir)])


def test_binary_spec_file(tmp_path, capsys):
    spec = tmp_path / "binary.toml"
    spec.write_bytes(b"\x80\x81\xff\x00" * 10)
    line = _one_error(capsys, ["reproduce", "--spec", str(spec), "--out", str(tmp_path / "o")])
    assert "UTF-8" in line


def test_huge_runs_are_refused_at_once(tmp_path, capsys):
    spec = tmp_path / "huge.toml"
    spec.write_text(SPEC.replace("runs = 1", "runs = 1000000000000"))
    line = _one_error(capsys, ["reproduce", "--spec", str(spec), "--out", str(tmp_path / "o")])
    assert "cap" in line and str(spec_module.MAX_RUNS) in line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", ["nan", "-1", "inf", "1"])
def test_tolerance_outside_zero_one_is_refused(value, capsys):
    with pytest.raises(SystemExit) as caught:
        main(["run", "four_rooms", "--tolerance", value])
    assert caught.value.code == 2
    assert "--tolerance" in capsys.readouterr().err


def test_export_to_a_directory_names_the_directory(tmp_path, capsys):
    line = _one_error(capsys, ["export", "zigzag", str(tmp_path)])
    assert str(tmp_path) in line and ".tmp" not in line
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------- paths


@pytest.mark.parametrize("name", ["./../victim", "..", "a/b", "", ".hidden", "x" * 101, "a..b"])
def test_unsafe_names_are_refused(name):
    assert not files.is_safe_name(name)
    with pytest.raises(LandmarkRLError):
        files.check_safe_name(name, "name")


@pytest.mark.parametrize("name", ["paper", "quick", "four_rooms", "4x3.95", "mini-hall2", "a+b"])
def test_ordinary_names_are_safe(name):
    assert files.check_safe_name(name, "name") == name


def test_spec_name_with_a_path_is_refused_before_anything_is_written(tmp_path, capsys):
    victim = tmp_path / "victim"
    victim.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    (out / "link").symlink_to(victim)
    spec = out / "evil.toml"
    spec.write_text(SPEC.replace('name = "tiny"', 'name = "./../victim"'))
    assert "'name'" in _one_error(capsys, ["reproduce", "--spec", str(spec), "--out", str(out)])
    with pytest.raises(LandmarkRLError, match="'name'"):
        parse_spec(SPEC.replace('name = "tiny"', 'name = "../x"'), source="s.toml")
    assert victim.is_dir() and list(victim.iterdir()) == []


def test_check_inside_follows_links(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "up").symlink_to(tmp_path)
    assert files.check_inside(tmp_path / "out" / "a.png", tmp_path / "out")
    with pytest.raises(LandmarkRLError, match="outside"):
        files.check_inside(tmp_path / "out" / "up" / "a.png", tmp_path / "out")


def test_report_ignores_runs_whose_metadata_names_a_path(tmp_path, capsys):
    from landmark_rl.experiments.runner import run_sweep
    from landmark_rl.experiments.store import RunAddress, RunStore, read_run, write_run
    from landmark_rl.report import write_report

    spec = parse_spec(SPEC, source="tiny.toml")
    results = tmp_path / "deep" / "results"
    outcome = run_sweep(spec, results, workers=1, progress=False)
    store = RunStore(results, spec)
    path = store.path(RunAddress(spec.spec_hash, "zigzag", "sarsa_lambda", 0))
    record = read_run(path)
    record.meta["domain"] = "../../../../escaped"
    write_run(path, record)
    write_report(outcome.spec_dir)
    escaped = [p for p in tmp_path.rglob("*escaped*")]
    assert escaped == []  # before the fix: learning_..png / .svg next to tmp_path
    assert "is not a safe name" in capsys.readouterr().err


# ----------------------------------------------------------------------------- numbers


def _loop_model(gamma: float = 1.0) -> FinitePOMDP:
    """One state that loops forever with reward 1: no terminal state."""
    return FinitePOMDP(
        transitions=np.ones((1, 1, 1)),
        observations=np.ones((1, 1, 1)),
        rewards=np.ones((1, 1, 1)),
        start=np.ones(1),
        terminal=np.zeros(1, dtype=bool),
        discount=gamma,
        presentation=Presentation(name="loop"),
    )


def test_diverging_q_stops_the_run_with_a_clear_error():
    params = LearningParams(alpha=1.0, gamma=1.0, max_steps=10, episodes=300)
    with pytest.raises(LandmarkRLError, match="diverged") as caught:
        learn(_loop_model(), "sarsa_lambda", params=params, seed=0)
    assert "\n" not in str(caught.value)


def test_a_bounded_run_is_not_stopped():
    params = LearningParams(alpha=1.0, gamma=0.9, max_steps=10, episodes=300)
    result = learn(_loop_model(0.9), "sarsa_lambda", params=params, seed=0)
    assert np.isfinite(result.q).all() and np.abs(result.q).max() <= 10.0 + 1e-9


def test_undefined_statistics_are_null_with_a_reason(capsys):
    status = main(
        [
            "run", "zigzag", "--algorithm", "sarsa_landmark_mdd", "--episodes", "1",
            "--max-steps", "1", "--json",
        ]
    )  # fmt: skip
    assert status == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["precision"] is None
    assert "precision" in summary["undefined"] and "0/0" in summary["undefined"]["precision"]
    assert "NaN" not in json.dumps(summary)


# ----------------------------------------------------------------------------- found by make fuzz


def test_spec_with_a_5000_digit_integer_is_one_error():
    # tomllib raises ValueError (Python's 4300-digit limit), not TOMLDecodeError
    with pytest.raises(LandmarkRLError, match="invalid TOML") as caught:
        parse_spec(SPEC.replace("root_seed = 3", "root_seed = " + "9" * 5001), source="s.toml")
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize("option", ["--episodes", "--max-steps"])
def test_huge_episodes_or_max_steps_are_one_error(option, capsys):
    # before: a 7.28 TiB allocation and a traceback
    argv = ["run", "zigzag", "--algorithm", "sarsa_landmark_mdd", "--episodes", "2"]
    line = _one_error(capsys, [*argv, option, "1000000000000"])
    assert "more than the cap" in line
