"""The sweep runner: seeding, grouping, resuming, and byte-identical results on every backend.

The reference for every determinism check is the same spec run in this process, one run after the
other, straight through ``execute_run``: any backend, worker count, order or interruption must
store exactly the same deterministic arrays (compared through their digests and byte for byte).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.runner import plan_tasks, run_sweep
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.experiments.store import RunAddress, RunStore, find_spec_dirs
from landmark_rl.experiments.worker import execute_run, record_from_result, run_seed

TINY = """
name = "tiny"
root_seed = 11
runs = 2
domains = ["four_rooms", "zigzag"]
algorithms = ["sarsa_lambda", "sarsa_landmark", "sarsa_landmark_mdd", "sarsa_landmark_ddcf"]
[episodes]
four_rooms = 30
zigzag = 25
[discovery]
episodes = 12
"""

#: Long enough runs (≈0.3 s each) that a kill lands in the middle of the sweep.
SLOW = """
name = "slow"
root_seed = 5
runs = 8
domains = ["zigzag"]
algorithms = ["sarsa_lambda"]
[episodes]
zigzag = 2500
"""


@pytest.fixture(scope="module")
def tiny():
    return parse_spec(TINY, source="tiny.toml")


def _reference(spec) -> dict[RunAddress, dict[str, np.ndarray]]:
    store = RunStore("unused", spec)
    return {a: execute_run(spec, a).data for a in store.addresses()}


@pytest.fixture(scope="module")
def tiny_reference(tiny):
    return _reference(tiny)


def _stored(results_dir: Path, spec) -> dict[RunAddress, dict[str, np.ndarray]]:
    store = RunStore(results_dir, spec)
    return {a: store.read(a).data for a in store.addresses() if store.path(a).exists()}


def _assert_identical(got, expected) -> None:
    assert set(got) == set(expected)
    for address, data in expected.items():
        assert set(got[address]) == set(data), address
        for key, array in data.items():
            other = got[address][key]
            assert other.dtype == array.dtype and other.shape == array.shape, (address, key)
            assert other.tobytes() == array.tobytes(), (address, key)


# ----------------------------------------------------------------------------- seeding, tasks


def test_run_seed_uses_the_fixed_tables(tiny):
    address = RunAddress(tiny.spec_hash, "zigzag", "sarsa_landmark_ddcf", 1)
    seed = run_seed(tiny, address)
    # Common random numbers (the default): (domain index, run index), the algorithm left out.
    assert tiny.seeding == "common"
    assert seed.entropy == 11 and seed.spawn_key == (1, 1)
    # A spec listing the same cell in another order gives the same seed.
    reordered = parse_spec(
        TINY.replace('["four_rooms", "zigzag"]', '["zigzag", "four_rooms"]'), source="r.toml"
    )
    assert run_seed(reordered, address._replace(spec_hash=reordered.spec_hash)).spawn_key == (1, 1)
    # The former design keeps the algorithm's place in the table.
    legacy = parse_spec('seeding = "per_algorithm"\n' + TINY, source="legacy.toml")
    assert run_seed(legacy, address).spawn_key == (1, 3, 1)


def test_run_results_do_not_depend_on_the_spec_order(tiny, tiny_reference):
    only_zigzag = TINY.replace('["four_rooms", "zigzag"]', '["zigzag"]')
    reordered = parse_spec(only_zigzag.replace("four_rooms = 30\n", ""), source="r.toml")
    address = RunAddress(reordered.spec_hash, "zigzag", "sarsa_landmark_mdd", 1)
    data = execute_run(reordered, address).data
    expected = tiny_reference[RunAddress(tiny.spec_hash, "zigzag", "sarsa_landmark_mdd", 1)]
    assert all(data[k].tobytes() == expected[k].tobytes() for k in expected)


def test_runs_differ_between_addresses(tiny, tiny_reference):
    # Under common random numbers runs differ between (domain, run) cells; entries of one cell
    # may coincide (two identifiers that never identify anything take the same decisions).
    for algorithm in tiny.algorithms:
        cells = [d for a, d in tiny_reference.items() if a.algorithm == algorithm]
        digests = {tuple(d["steps"].tolist()) + tuple(d["returns"].tolist()) for d in cells}
        assert len(digests) == len(cells), algorithm
    # Under the former design every address has its own stream.
    legacy = parse_spec('seeding = "per_algorithm"\n' + TINY, source="legacy.toml")
    runs = _reference(legacy)
    digests = {tuple(d["steps"].tolist()) + tuple(d["returns"].tolist()) for d in runs.values()}
    assert len(digests) == len(runs)


@pytest.mark.parametrize("workers", [1, 2, 7])
@pytest.mark.parametrize("runs_per_task", [None, 1, 3])
def test_plan_covers_every_run_once(tiny, workers, runs_per_task):
    addresses = RunStore("x", tiny).addresses()
    tasks = plan_tasks(tiny, "x", addresses, workers, runs_per_task)
    flat = [a for t in tasks for a in t.addresses]
    assert sorted(flat) == sorted(addresses)
    for task in tasks:
        assert len({(a.domain, a.algorithm) for a in task.addresses}) == 1
        if runs_per_task:
            assert len(task.addresses) <= runs_per_task
    costs = [t.cost for t in tasks]
    assert costs == sorted(costs, reverse=True)


def test_plan_rejects_a_bad_group_size(tiny):
    with pytest.raises(LandmarkRLError, match="runs_per_task"):
        plan_tasks(tiny, "x", RunStore("x", tiny).addresses(), 1, 0)


# ----------------------------------------------------------------------------- local backend


def test_local_one_and_two_workers_and_rerun_are_identical(tmp_path, tiny, tiny_reference):
    one, two = tmp_path / "one", tmp_path / "two"
    outcome = run_sweep(tiny, one, workers=1, progress=False)
    assert outcome.complete and outcome.done_now == 16 and not outcome.interrupted
    run_sweep(tiny, two, workers=2, runs_per_task=1, progress=False)
    _assert_identical(_stored(one, tiny), tiny_reference)
    _assert_identical(_stored(two, tiny), tiny_reference)
    # A rerun finds everything stored and touches nothing.
    before = {p: p.stat().st_mtime_ns for p in (one / tiny.spec_hash).rglob("run_*.npz")}
    again = run_sweep(tiny, one, workers=2, progress=False)
    assert again.done_now == 0 and again.already_done == 16
    assert {p: p.stat().st_mtime_ns for p in (one / tiny.spec_hash).rglob("run_*.npz")} == before


def test_a_corrupted_run_is_recomputed(tmp_path, tiny, tiny_reference):
    run_sweep(tiny, tmp_path, workers=1, progress=False)
    store = RunStore(tmp_path, tiny)
    victim = RunAddress(tiny.spec_hash, "zigzag", "sarsa_landmark_ddcf", 0)
    path = store.path(victim)
    blob = bytearray(path.read_bytes())
    path.write_bytes(bytes(blob[: len(blob) // 2]))
    outcome = run_sweep(tiny, tmp_path, workers=1, progress=False)
    assert outcome.done_now == 1
    assert path.with_suffix(".npz.corrupt").exists()
    _assert_identical(_stored(tmp_path, tiny), tiny_reference)


def test_a_missing_run_is_filled_in(tmp_path, tiny, tiny_reference):
    run_sweep(tiny, tmp_path, workers=1, progress=False)
    store = RunStore(tmp_path, tiny)
    store.path(RunAddress(tiny.spec_hash, "four_rooms", "sarsa_lambda", 1)).unlink()
    assert run_sweep(tiny, tmp_path, workers=1, progress=False).done_now == 1
    _assert_identical(_stored(tmp_path, tiny), tiny_reference)


def test_unknown_backend_is_rejected(tmp_path, tiny):
    with pytest.raises(LandmarkRLError, match="unknown backend 'dask'; expected one of local"):
        run_sweep(tiny, tmp_path, backend="dask", progress=False)


# ----------------------------------------------------------------------------- interruptions


def _cli(spec_path: Path, out: Path, *extra: str) -> list[str]:
    return [
        sys.executable, "-m", "landmark_rl", "reproduce", "--spec", str(spec_path), "--out",
        str(out), "--no-report", "--no-progress", *extra,
    ]  # fmt: skip


def _start_and_wait_for_results(cmd: list[str], cell: Path, timeout: float = 90.0):
    # A shell's background job starts with SIGINT ignored, and Python then installs no Ctrl-C
    # handler: give the sweep the disposition a terminal's foreground job has.
    process = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cell.exists() and any(cell.glob("run_*.npz")):
            return process
        if process.poll() is not None:
            _, err = process.communicate()
            pytest.fail(f"sweep ended before the first result: {err.decode()[-2000:]}")
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGKILL)
    pytest.fail("no result file appeared")


@pytest.fixture(scope="module")
def slow():
    return parse_spec(SLOW, source="slow.toml")


@pytest.fixture(scope="module")
def slow_reference(slow):
    return _reference(slow)


def test_sigkill_in_the_middle_then_resume_is_identical(tmp_path, slow, slow_reference):
    spec_path = tmp_path / "slow.toml"
    spec_path.write_text(SLOW)
    out = tmp_path / "results"
    cell = out / slow.spec_hash / "zigzag" / "sarsa_lambda"
    cmd = _cli(spec_path, out, "--workers", "1", "--runs-per-task", "1")
    process = _start_and_wait_for_results(cmd, cell)
    os.killpg(process.pid, signal.SIGKILL)  # the CLI and its workers, with no chance to clean up
    process.communicate()
    done_before = len(list(cell.glob("run_*.npz")))
    assert 1 <= done_before < slow.runs, "the kill did not land in the middle of the sweep"
    resume = [arg for arg in cmd if arg != "--no-report"]  # and write the report this time
    resumed = subprocess.run(resume, capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert (
        f"{slow.runs - done_before} runs done now, {done_before} already stored" in resumed.stderr
    )
    _assert_identical(_stored(out, slow), slow_reference)
    assert not list(cell.glob(".*.tmp"))
    report = out / slow.spec_hash / "report.md"
    assert f"report: {report}" in resumed.stderr and "| zigzag | Sarsa(λ) |" in report.read_text()
    # results/<spec name> points at the hash directory, and the report command lists it once
    assert (out / "slow").is_symlink() and (out / "slow" / "report.md").read_text()
    assert find_spec_dirs(out) == [out / slow.spec_hash]


def test_ctrl_c_stops_cleanly_and_resume_finishes(tmp_path, slow, slow_reference):
    spec_path = tmp_path / "slow.toml"
    spec_path.write_text(SLOW)
    out = tmp_path / "results"
    cell = out / slow.spec_hash / "zigzag" / "sarsa_lambda"
    cmd = _cli(spec_path, out, "--workers", "2", "--runs-per-task", "1")
    process = _start_and_wait_for_results(cmd, cell)
    os.killpg(process.pid, signal.SIGINT)  # what Ctrl-C in a terminal sends: the whole group
    try:
        _, err = process.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        pytest.fail("the sweep did not stop on SIGINT")
    assert process.returncode == 130
    assert b"Traceback" not in err and b"rerun the same command to resume" in err
    resumed = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    _assert_identical(_stored(out, slow), slow_reference)


def test_cli_rejects_a_spec_with_a_typo(tmp_path):
    spec_path = tmp_path / "typo.toml"
    spec_path.write_text(TINY.replace("runs = 2", "rusn = 2"))
    result = subprocess.run(
        _cli(spec_path, tmp_path / "out"), capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        f"error: {spec_path}:4:1: unknown key 'rusn' in top level; allowed: name, description, "
        "root_seed, runs, domains, algorithms, episodes, learning, discovery, discovery_presets, "
        "layouts, seeding, oracles, sweep, entry_runs"
    ]
    assert not (tmp_path / "out").exists()


# ----------------------------------------------------------------------------- other backends


def test_ray_backend_is_identical(tmp_path, tiny, tiny_reference):
    pytest.importorskip("ray")
    outcome = run_sweep(tiny, tmp_path, backend="ray", workers=2, runs_per_task=4, progress=False)
    assert outcome.complete
    _assert_identical(_stored(tmp_path, tiny), tiny_reference)


def test_slurm_backend_with_the_local_executor_is_identical(tmp_path, tiny, tiny_reference):
    pytest.importorskip("submitit")
    outcome = run_sweep(
        tiny, tmp_path, backend="slurm", local=True, workers=2, runs_per_task=8, progress=False
    )
    assert outcome.complete
    _assert_identical(_stored(tmp_path, tiny), tiny_reference)


def _failing_run(spec, address):
    raise RuntimeError(f"no memory left for run {address.run}")


def test_a_failing_run_is_reported_with_its_address(tmp_path, tiny):
    with pytest.raises(
        LandmarkRLError,
        match=r"^task four_rooms/sarsa_lambda runs 0\.\.1 failed: "
        r"RuntimeError: no memory left for run 0$",
    ):
        run_sweep(tiny, tmp_path, workers=1, runs_per_task=2, progress=False, executor=_failing_run)


def test_records_keep_discovery_numbers_and_leave_timings_out(tiny, tiny_reference):
    ddcf = tiny_reference[RunAddress(tiny.spec_hash, "zigzag", "sarsa_landmark_ddcf", 0)]
    plain = tiny_reference[RunAddress(tiny.spec_hash, "zigzag", "sarsa_landmark", 0)]
    for key in (
        "discovery_mean_concepts",
        "discovery_mean_filtered_concepts",
        "discovery_precision",
    ):
        assert key in ddcf and key not in plain
    assert not any("seconds" in key or "cpu" in key for key in ddcf)
    assert len(ddcf["steps"]) == len(ddcf["returns"]) == len(ddcf["success"]) == 25
    assert ddcf["landmarks"].shape == ddcf["landmark_episodes"].shape
    assert ddcf["discovery_landmarks"].dtype == np.int64
    # SarsaLandmark is given the designer landmarks from the start.
    assert len(plain["landmarks"]) > 0 and (plain["landmark_episodes"] == 0).all()


def test_identification_cpu_is_the_identifiers_total(tiny):
    """The stored timing is DiscoveryStats.identification_cpu_seconds, not one of its parts
    (schema 1 stored structure_cpu_seconds, the field after it)."""
    from landmark_rl.agents import learn
    from landmark_rl.domains import load_domain

    address = RunAddress(tiny.spec_hash, "zigzag", "sarsa_landmark_ddcf", 0)
    result = learn(load_domain("zigzag"), "sarsa_landmark_ddcf", episodes=5, seed=0)
    stats = result.discovery
    assert stats.identification_cpu_seconds > stats.structure_cpu_seconds > 0
    record = record_from_result(
        tiny, address, result, run_seed(tiny, address), cpu_seconds=1.0, wall_seconds=1.0
    )
    assert record.timing["identification_cpu_seconds"] == stats.identification_cpu_seconds


def test_backend_options_are_checked(tmp_path, tiny):
    with pytest.raises(LandmarkRLError, match="--address is for the ray backend"):
        run_sweep(tiny, tmp_path, address="127.0.0.1:6379", progress=False)
    with pytest.raises(LandmarkRLError, match="--local is for the slurm backend"):
        run_sweep(tiny, tmp_path, local=True, progress=False)
    with pytest.raises(LandmarkRLError, match="--workers must be a positive integer"):
        run_sweep(tiny, tmp_path, workers=0, progress=False)
