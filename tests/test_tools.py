"""The experiment tools: ``run --seeds``, ``compare``, per-run logs, save/load and ``evaluate``."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as scipy_stats

import landmark_rl as lrl
from landmark_rl.cli import main
from landmark_rl.cli.run import parse_seeds
from landmark_rl.errors import LandmarkRLError
from landmark_rl.report import compare as cmp
from landmark_rl.report.stats import bootstrap_ci, paired_comparison


def _json(capsys, *argv) -> dict:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _error(capsys, *argv) -> str:
    assert main(list(argv)) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


# ----------------------------------------------------------------------------- run --seeds
@pytest.mark.parametrize(
    "text, seeds",
    [("0-9", list(range(10))), ("0,3,5", [0, 3, 5]), ("0-2,7", [0, 1, 2, 7]), ("4", [4])],
)
def test_seed_lists(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize(
    "text, words", [("1,1", "named twice"), ("3-1", "backwards"), ("a", "expected"), ("0,", "")]
)
def test_bad_seed_lists_are_one_line(capsys, text, words):
    line = _error(capsys, "run", "four_rooms", "--seeds", text, "--episodes", "5")
    assert words in line


def test_run_seeds_is_each_single_run_and_pairs_by_seed(capsys):
    common = ("--episodes", "40", "--max-steps", "400")
    out = _json(
        capsys, "run", "four_rooms", "--algorithm", "sarsa_lambda,sarsa_landmark",
        "--seeds", "0,2,5", *common,
    )  # fmt: skip
    assert out["seeds"] == [0, 2, 5]
    per_seed = {}
    for algorithm in ("sarsa_lambda", "sarsa_landmark"):
        runs = out["algorithms"][algorithm]["runs"]
        assert [r["seed"] for r in runs] == [0, 2, 5]
        # seed i of --seeds is run --seed i, bit for bit.
        single = _json(
            capsys, "run", "four_rooms", "--algorithm", algorithm, "--seed", "2", *common
        )
        assert runs[1]["mean_steps"] == single["mean_steps"]
        values = [r["mean_steps"] for r in runs]
        per_seed[algorithm] = values
        interval = bootstrap_ci(values, bounds=(0.0, math.inf))
        assert out["algorithms"][algorithm]["aggregate"]["mean_steps"] == interval.to_dict()
    first = out["comparisons"][0]
    assert (first["treatment"], first["reference"], first["metric"]) == (
        "sarsa_landmark",
        "sarsa_lambda",
        "mean_steps",
    )
    expected = paired_comparison(per_seed["sarsa_landmark"], per_seed["sarsa_lambda"]).to_json()
    assert {k: first[k] for k in expected} == json.loads(json.dumps(expected))


def test_run_seeds_prints_tables(capsys):
    code = main(["run", "four_rooms", "--algorithm", "sarsa_lambda,sarsa_landmark_none",
                 "--seeds", "0-1", "--episodes", "20", "--max-steps", "300"])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0 and "mean over 2 seeds" in out and "paired by seed" in out


@pytest.mark.parametrize(
    "extra, words",
    [
        (("--curve-out", "x"), "--curve-out writes one run"),
        (("--save", "x.npz"), "--save writes one run"),
        (("--algorithm", "sarsa_lambda,sarsa_lambda"), "distinct"),
        (("--algorithm", "sarsa_lambda,nope"), "nope"),
    ],
)
def test_run_seeds_refusals(capsys, tmp_path, extra, words):
    line = _error(capsys, "run", "four_rooms", "--seeds", "0-1", "--episodes", "5", *extra)
    assert words in line


def test_several_algorithms_need_seeds(capsys):
    assert "--seeds" in _error(capsys, "run", "four_rooms", "--algorithm", "sarsa_lambda,qmdp")


# ----------------------------------------------------------------------------- save / load
def _same_result(a, b) -> None:
    for name in ("steps", "returns", "success", "q", "greedy_policy", "landmarks"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), name
    for name in ("windows", "landmark_slots"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None and y is None) or np.array_equal(x, y), name
    for name in (
        "domain", "algorithm", "episodes", "seed", "params", "landmark_episodes", "rows",
        "success_rule", "wall_seconds", "learning_cpu_seconds",
    ):  # fmt: skip
        assert getattr(a, name) == getattr(b, name), name


def test_round_trip_of_every_field_with_discovery(tmp_path):
    address = np.random.SeedSequence(20190101, spawn_key=(0, 3))
    result = lrl.learn("four_rooms", "sarsa_landmark_mdd", episodes=80, seed=address)
    assert len(result.landmarks) and result.discovery is not None
    path = result.save(tmp_path / "r.npz", target="four_rooms")
    loaded = lrl.load_result(path)
    _same_result(result, loaded)
    assert loaded.seed == {"entropy": 20190101, "spawn_key": [0, 3]}
    assert loaded.target == "four_rooms"
    assert json.dumps(loaded.discovery.to_dict(), sort_keys=True) == json.dumps(
        result.discovery.to_dict(), sort_keys=True
    )
    a, b = result.evaluate(15, seed=4), loaded.evaluate(15, seed=4)
    assert np.array_equal(a.steps, b.steps) and np.array_equal(a.success, b.success)
    with np.load(path, allow_pickle=False) as npz:  # readable without pickle
        assert "q" in npz.files


@pytest.mark.parametrize("algorithm", ["sarsa_state", "qmdp", "sarsa_lambda"])
def test_loaded_baselines_evaluate_as_before(tmp_path, algorithm):
    model = lrl.domains.load_domain("zigzag")
    result = lrl.learn(model, algorithm, episodes=30, seed=1)
    path = result.save(tmp_path / "r.npz")
    loaded = lrl.load_result(path, target=model)
    _same_result(result, loaded)
    a, b = result.evaluate(5, seed=2), loaded.evaluate(5, seed=2)
    assert np.array_equal(a.steps, b.steps)


def test_a_window_result_round_trips_and_refuses_evaluation(tmp_path):
    result = lrl.learn("four_rooms", "sarsa_window", episodes=20, seed=0)
    path = result.save(tmp_path / "w.npz", target="four_rooms")
    loaded = lrl.load_result(path)  # the fields load; the evaluation says why it cannot run
    _same_result(result, loaded)
    assert loaded.rows == "windows" and loaded.windows is not None
    with pytest.raises(LandmarkRLError, match="cannot be evaluated"):
        loaded.evaluate(3)
    with pytest.raises(LandmarkRLError, match="cannot be evaluated"):
        lrl.load_result(path, target="four_rooms")


def test_a_result_whose_target_does_not_resolve_still_loads(tmp_path, capsys):
    model = lrl.domains.load_domain("zigzag")
    result = lrl.learn(model, "sarsa_lambda", episodes=10, seed=0)
    path = result.save(tmp_path / "r.npz", target="no_such_domain")
    loaded = lrl.load_result(path)
    _same_result(result, loaded)
    with pytest.raises(LandmarkRLError, match="no_such_domain"):
        loaded.evaluate(2)
    assert "no_such_domain" in _error(capsys, "evaluate", str(path))
    assert main(["evaluate", str(path), "--target", "zigzag", "--episodes", "2"]) == 0


def _corrupt_files(tmp_path: Path, good: Path) -> dict[str, Path]:
    raw = good.read_bytes()
    files = {
        "truncated": raw[: len(raw) // 2],
        "text": b"hello\n",
        "empty": b"",
    }
    out = {name: tmp_path / f"{name}.npz" for name in files}
    for name, content in files.items():
        out[name].write_bytes(content)
    other = tmp_path / "other.npz"
    np.savez(other, q=np.zeros((2, 2)))
    out["no format"] = other
    return out


def test_bad_result_files_are_one_line(tmp_path, capsys):
    result = lrl.learn("four_rooms", "sarsa_lambda", episodes=10, seed=0)
    good = result.save(tmp_path / "good.npz", target="four_rooms")
    for name, path in _corrupt_files(tmp_path, good).items():
        with pytest.raises(LandmarkRLError, match=str(path.name)):
            lrl.load_result(path)
        assert str(path) in _error(capsys, "evaluate", str(path)), name
    assert "cannot read" in _error(capsys, "evaluate", str(tmp_path / "missing.npz"))
    # A target whose model does not fit the table.
    assert "Q table" in _error(capsys, "evaluate", str(good), "--target", "elevator_escape")


def test_evaluating_on_another_model_warns(tmp_path, capsys):
    model = lrl.domains.load_domain("four_rooms")
    result = lrl.learn(model, "sarsa_lambda", episodes=10, seed=0)
    path = result.save(tmp_path / "r.npz", target="four_rooms", model=model)
    assert main(["evaluate", str(path), "--episodes", "2"]) == 0
    assert "warning" not in capsys.readouterr().err
    other = lrl.domains.load_domain("zigzag")
    assert other.n_observations == model.n_observations  # the same size: only a warning
    assert main(["evaluate", str(path), "--episodes", "2", "--target", "zigzag"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("warning: ") and "fingerprint" in err[0]


def test_run_save_then_evaluate(tmp_path, capsys):
    path = tmp_path / "run.npz"
    summary = _json(
        capsys, "run", "four_rooms", "--algorithm", "sarsa_landmark", "--episodes", "60",
        "--seed", "4", "--save", str(path),
    )  # fmt: skip
    assert summary["result_file"] == str(path)
    out = _json(capsys, "evaluate", str(path), "--episodes", "12", "--seed", "9")
    direct = lrl.learn("four_rooms", "sarsa_landmark", episodes=60, seed=4).evaluate(12, seed=9)
    assert out["mean_steps"] == direct.mean_steps and out["success_rate"] == direct.success_rate
    assert out["episodes"] == 12 and out["target"] == "four_rooms"
    assert "--episodes" in _error(capsys, "evaluate", str(path), "--episodes", "0")


# ----------------------------------------------------------------------------- compare
def _write_curve(path: Path, steps: list[int]) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["episode", "steps", "return", "success", "epsilon"])
        for i, s in enumerate(steps):
            writer.writerow([i, s, -1.0, 1, 0.1])


@pytest.fixture
def curve_dirs(tmp_path):
    a, b = tmp_path / "slow", tmp_path / "fast"
    a.mkdir()
    b.mkdir()
    for seed, (x, y) in enumerate([(100, 50), (120, 60), (90, 95), (130, 40)]):
        _write_curve(a / f"seed{seed}.csv", [x, x])
        _write_curve(b / f"seed{seed}.csv", [y, y])
    return a, b


def test_compare_aggregates_by_hand(curve_dirs):
    scores = cmp.load_scores(list(curve_dirs))
    out = cmp.compare_scores(scores, normalise="none")
    slow, fast = np.array([100, 120, 90, 130.0]), np.array([50, 60, 95, 40.0])
    assert out["aggregates"]["slow"]["IQM"]["value"] == pytest.approx(
        scipy_stats.trim_mean(slow, 0.25)
    )
    assert out["aggregates"]["fast"]["median"]["value"] == pytest.approx(np.median(fast))
    # P(fast < slow): 15 of 16 pairs (95 > 90 is the one loss).
    poi = out["probability_of_improvement"]["entries"]["fast"]
    assert poi["value"] == pytest.approx(15 / 16)
    assert poi["ci_low"] <= poi["value"] <= poi["ci_high"]
    profile = out["profile"]["entries"]["fast"]["fraction"]
    assert profile[-1] == 1.0 and profile[0] == pytest.approx(0.25)  # 40 is the lowest score
    paired = out["paired"][0]
    assert paired["n"] == 4
    assert paired["difference"]["mean"] == pytest.approx(float(np.mean(fast - slow)))
    median = cmp.compare_scores(scores)["aggregates"]["slow"]["IQM"]["value"]
    pooled = np.median(np.concatenate([slow, fast]))
    assert median == pytest.approx(scipy_stats.trim_mean(slow / pooled, 0.25))


def test_the_bootstrap_is_stratified_by_task():
    # Two tasks of constant scores: resampling runs within each task leaves the pooled mean
    # unchanged (a degenerate interval); an unstratified bootstrap would move it.
    scores = cmp.Scores()
    for run in range(4):
        scores.add("a", "task1", str(run), 1.0, "test")
        scores.add("a", "task2", str(run), 3.0, "test")
    out = cmp.compare_scores(scores, normalise="none")
    mean = out["aggregates"]["a"]["mean"]
    assert mean["value"] == mean["ci_low"] == mean["ci_high"] == 2.0


def test_compare_cli_writes_tables_and_one_figure(curve_dirs, tmp_path, capsys):
    out_dir = tmp_path / "out"
    code = main(["compare", *map(str, curve_dirs), "--out", str(out_dir), "--reference", "fast"])
    text = capsys.readouterr().out
    assert code == 0 and "IQM" in text and "lower is better" in text
    assert {p.name for p in out_dir.iterdir()} == {
        "compare.md", "compare.json", "compare.png", "compare.svg",
    }  # fmt: skip
    data = json.loads((out_dir / "compare.json").read_text())
    assert data["reference"] == "fast" and "slow" in data["probability_of_improvement"]["entries"]


def test_compare_errors_are_one_line(tmp_path, curve_dirs, capsys):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "x.csv").write_text("episode,steps\n0,3\n1,oops\n")
    assert f"{bad / 'x.csv'}:3" in _error(capsys, "compare", str(bad))
    assert "no such" in _error(capsys, "compare", str(tmp_path / "nothing"))
    empty = tmp_path / "empty"
    empty.mkdir()
    assert "neither a sweep store" in _error(capsys, "compare", str(empty))
    assert "--reference" in _error(capsys, "compare", str(curve_dirs[0]), "--reference", "zzz")


# ----------------------------------------------------------------------------- sweeps and logs
LOGGED = """
name = "logged"
root_seed = 3
runs = 2
domains = ["four_rooms"]
algorithms = ["sarsa_lambda", "sarsa_landmark"]
oracles = false
[episodes]
four_rooms = 25
"""


@pytest.fixture(scope="module")
def logged_sweeps(tmp_path_factory):
    from landmark_rl.experiments.runner import run_sweep
    from landmark_rl.experiments.spec import parse_spec

    spec = parse_spec(LOGGED, source="logged.toml")
    plain = tmp_path_factory.mktemp("plain")
    logged = tmp_path_factory.mktemp("logged")
    a = run_sweep(spec, plain, workers=1, progress=False)
    b = run_sweep(spec, logged, workers=1, progress=False, log_runs=True)
    return spec, a.spec_dir, b.spec_dir


def test_logs_change_no_result_and_no_hash(logged_sweeps):
    from landmark_rl.experiments.store import RunStore, read_run

    spec, plain, logged = logged_sweeps
    assert plain.name == logged.name == spec.spec_hash
    store = RunStore(plain.parent, spec)
    for address in store.addresses():
        x = read_run(plain / address.relative_path())
        y = read_run(logged / address.relative_path())
        assert x.data.keys() == y.data.keys()
        assert all(np.array_equal(x.data[k], y.data[k]) for k in x.data)
    assert not (plain / "logs").exists()


def test_a_csv_per_run_with_its_episodes(logged_sweeps):
    from landmark_rl.experiments.store import RunStore, read_run
    from landmark_rl.experiments.worker import log_paths

    spec, _, logged = logged_sweeps
    addresses = RunStore(logged.parent, spec).addresses()
    assert len(addresses) == 4
    for address in addresses:
        csv_path, _ = log_paths(logged, address)
        rows = list(csv.DictReader(csv_path.open()))
        record = read_run(logged / address.relative_path())
        assert [int(r["steps"]) for r in rows] == record.data["steps"].tolist()
        assert [float(r["return"]) for r in rows] == record.data["returns"].tolist()
        assert [int(r["episode"]) for r in rows] == list(range(25))
    assert not list(logged.glob("logs/**/.*.tmp"))


def test_tensorboard_scalars(logged_sweeps):
    pytest.importorskip("tensorboard", reason="the optional extra 'tensorboard' is not installed")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from landmark_rl.experiments.store import RunStore, read_run
    from landmark_rl.experiments.worker import log_paths

    spec, _, logged = logged_sweeps
    address = RunStore(logged.parent, spec).addresses()[1]
    _, board = log_paths(logged, address)
    events = EventAccumulator(str(board))
    events.Reload()
    assert set(events.Tags()["scalars"]) == {"steps", "return", "success"}
    steps = [e.value for e in events.Scalars("steps")]
    assert steps == read_run(logged / address.relative_path()).data["steps"].tolist()


def test_compare_reads_a_store_and_a_subset(logged_sweeps, capsys):
    _, _, logged = logged_sweeps
    out = _json(capsys, "compare", str(logged))
    assert out["entries"] == ["sarsa_lambda", "sarsa_landmark"] and out["tasks"] == ["four_rooms"]
    assert out["paired"][0]["n"] == 2
    subset = _json(capsys, "compare", str(logged / "four_rooms" / "sarsa_landmark"))
    assert subset["entries"] == ["sarsa_landmark"]


def test_logs_without_tensorboard_are_the_csv_only(tmp_path, monkeypatch, logged_sweeps):
    from landmark_rl.experiments import worker
    from landmark_rl.experiments.store import RunStore, read_run

    spec, _, logged = logged_sweeps
    address = RunStore(logged.parent, spec).addresses()[0]
    monkeypatch.setattr(worker, "tensorboard_available", lambda: False)
    written = worker.log_run(tmp_path, address, read_run(logged / address.relative_path()))
    assert written == [worker.log_paths(tmp_path, address)[0]]
    assert not (tmp_path / worker.LOG_DIR / worker.TENSORBOARD_DIR).exists()


def test_compare_reads_the_logs_as_curves(logged_sweeps, capsys):
    _, _, logged = logged_sweeps
    out = _json(
        capsys, "compare", str(logged / "logs" / "four_rooms" / "sarsa_lambda"),
        str(logged / "logs" / "four_rooms" / "sarsa_landmark"), "--normalise", "none",
    )  # fmt: skip
    store = _json(capsys, "compare", str(logged), "--normalise", "none")
    assert out["entries"] == store["entries"]
    for entry in out["entries"]:  # the same runs: the same aggregates
        assert out["aggregates"][entry]["mean"]["value"] == pytest.approx(
            store["aggregates"][entry]["mean"]["value"]
        )
    assert out["paired"][0]["n"] == 2


@pytest.mark.parametrize(
    "command, words",
    [
        ("run", "--seeds"),
        ("compare", "95% stratified bootstrap"),
        ("evaluate", "RESULT.npz"),
        ("reproduce", "--log-runs"),
    ],
)
def test_help_of_the_tools(capsys, command, words):
    with pytest.raises(SystemExit) as stop:
        main([command, "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert stop.value.code == 0 and words in out and "%%" not in out


def test_entries_in_the_paper_order_and_a_note_on_unequal_tasks():
    scores = cmp.Scores()
    for run in range(3):
        scores.add("sarsa_landmark", "a", str(run), 10.0 + run, "test")
        scores.add("sarsa_lambda", "a", str(run), 20.0 + run, "test")
        scores.add("sarsa_lambda", "b", str(run), 30.0 + run, "test")
    out = cmp.compare_scores(scores)
    assert out["entries"] == ["sarsa_lambda", "sarsa_landmark"]
    assert out["reference"] == "sarsa_lambda"
    assert out["probability_of_improvement"]["entries"]["sarsa_landmark"]["tasks"] == ["a"]
    assert "Entries cover different tasks" in cmp.markdown(out)
    scores.add("sarsa_landmark", "b", "0", 5.0, "test")
    assert "Entries cover different tasks" not in cmp.markdown(cmp.compare_scores(scores))


def test_compare_reads_a_results_root_with_one_entry_per_spec(logged_sweeps, capsys):
    _, plain, logged = logged_sweeps
    one = _json(capsys, "compare", str(plain.parent))
    assert one["entries"] == ["sarsa_lambda", "sarsa_landmark"]  # one spec: no prefix
    both = _json(capsys, "compare", str(plain.parent), str(logged.parent))
    assert len(both["entries"]) == 4 and all("/" in e for e in both["entries"])


def test_run_seeds_warnings_name_the_run(capsys):
    assert main(["run", "four_rooms", "--algorithm", "sarsa_landmark_mdd", "--seeds", "0-1",
                 "--episodes", "3", "--json"]) == 0  # fmt: skip
    warnings = [line for line in capsys.readouterr().err.splitlines() if "no landmarks" in line]
    assert warnings and all(
        line.startswith("warning: sarsa_landmark_mdd seed ") for line in warnings
    )
