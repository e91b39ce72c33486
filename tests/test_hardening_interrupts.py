"""Issue 14, interruption and concurrency: SIGTERM like Ctrl-C, SIGKILL of the driver alone,
two sweeps on one directory, and temporary files of a killed report.

The sweeps are real CLI processes; every stored run is compared byte for byte with runs made
in this process (an uninterrupted sweep gives exactly these, see test_experiments_runner.py).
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

from landmark_rl.experiments.spec import parse_spec
from landmark_rl.experiments.store import RunAddress, RunStore
from landmark_rl.experiments.worker import execute_run

SLOW = """
name = "slow"
root_seed = 5
runs = 6
domains = ["zigzag"]
algorithms = ["sarsa_lambda"]
[episodes]
zigzag = 2500
"""


@pytest.fixture(scope="module")
def slow():
    return parse_spec(SLOW, source="slow.toml")


@pytest.fixture(scope="module")
def slow_reference(slow):
    store = RunStore("unused", slow)
    return {a: execute_run(slow, a).data for a in store.addresses()}


def _stored(results_dir: Path, spec) -> dict[RunAddress, dict[str, np.ndarray]]:
    store = RunStore(results_dir, spec)
    return {a: store.read(a).data for a in store.addresses() if store.path(a).exists()}


def _assert_identical(got, expected) -> None:
    assert set(got) == set(expected)
    for address, data in expected.items():
        assert set(got[address]) == set(data), address
        for key, array in data.items():
            assert got[address][key].tobytes() == array.tobytes(), (address, key)


def _cli(spec_path: Path, out: Path, *extra: str) -> list[str]:
    return [
        sys.executable, "-m", "landmark_rl", "reproduce", "--spec", str(spec_path), "--out",
        str(out), "--no-report", "--no-progress", "--workers", "2", "--runs-per-task", "1", *extra,
    ]  # fmt: skip


def _default_signals() -> None:
    # A background shell job inherits SIGINT ignored; give the sweep a terminal job's dispositions.
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _start(cmd: list[str], cell: Path, timeout: float = 90.0) -> subprocess.Popen:
    process = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
        preexec_fn=_default_signals,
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


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (from /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if int(fields[1]) == pid:
            found.append(int(entry.name))
    return found


def _alive(pids: list[int]) -> list[int]:
    alive = []
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text()
        except OSError:
            continue
        if state[state.rindex(")") + 2] != "Z":
            alive.append(pid)
    return alive


def _wait_gone(pids: list[int], seconds: float) -> list[int]:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and _alive(pids):
        time.sleep(0.1)
    return _alive(pids)


@pytest.fixture
def sweep(tmp_path, slow):
    spec_path = tmp_path / "slow.toml"
    spec_path.write_text(SLOW)
    out = tmp_path / "results"
    return spec_path, out, out / slow.spec_hash / "zigzag" / "sarsa_lambda"


def test_sigterm_stops_workers_and_resume_is_identical(sweep, slow, slow_reference):
    spec_path, out, cell = sweep
    process = _start(_cli(spec_path, out), cell)
    workers = _children(process.pid)
    assert workers, "the sweep has no worker processes"
    os.kill(process.pid, signal.SIGTERM)  # kill, timeout, a batch scheduler: the driver only
    try:
        _, err = process.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        pytest.fail("the sweep did not stop on SIGTERM")
    assert process.returncode == 128 + signal.SIGTERM
    assert b"Traceback" not in err and b"rerun the same command to resume" in err
    assert _wait_gone(workers, 10) == [], "pool workers outlived the SIGTERM"
    assert not list(cell.glob(".*.tmp"))
    done_before = len(list(cell.glob("run_*.npz")))
    assert 1 <= done_before < slow.runs
    resumed = subprocess.run(_cli(spec_path, out), capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{slow.runs - done_before} runs done now, {done_before} already stored" in (
        resumed.stderr
    )
    _assert_identical(_stored(out, slow), slow_reference)


def test_sigkill_of_the_driver_alone_leaves_no_workers_and_resumes(sweep, slow, slow_reference):
    spec_path, out, cell = sweep
    process = _start(_cli(spec_path, out), cell)
    workers = _children(process.pid)
    assert workers
    os.kill(process.pid, signal.SIGKILL)  # no handler runs; the workers become orphans
    process.communicate()
    assert _wait_gone(workers, 15) == [], "orphaned workers kept running"
    resumed = subprocess.run(_cli(spec_path, out), capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    _assert_identical(_stored(out, slow), slow_reference)
    assert not list(cell.glob(".*.tmp"))


def test_a_second_sweep_on_the_same_directory_is_refused(sweep, slow, slow_reference):
    spec_path, out, cell = sweep
    first = _start(_cli(spec_path, out), cell)
    # Stop the first sweep (driver and workers) while it holds the directory: otherwise it may
    # finish its six short runs before the second process has even started, on a quick machine.
    os.killpg(first.pid, signal.SIGSTOP)
    try:
        try:
            second = subprocess.run(
                _cli(spec_path, out), capture_output=True, text=True, timeout=60
            )
        finally:
            os.killpg(first.pid, signal.SIGCONT)
        assert second.returncode == 2, second.stderr
        errors = [line for line in second.stderr.splitlines() if line.startswith("error:")]
        assert len(errors) == 1 and "another landmark-rl process (pid" in errors[0]
        assert f"pid {first.pid})" in errors[0] and "Traceback" not in second.stderr
        _, err = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
    assert first.returncode == 0, err.decode()[-2000:]
    _assert_identical(_stored(out, slow), slow_reference)
    # once the first is done, the directory is free again: nothing left to run
    again = subprocess.run(_cli(spec_path, out), capture_output=True, text=True, timeout=60)
    assert again.returncode == 0 and "0 runs done now, 6 already stored" in again.stderr


def test_directory_lock_is_reentrant_and_exclusive_between_processes(tmp_path):
    from landmark_rl.files import DirectoryBusyError, directory_lock

    with directory_lock(tmp_path), directory_lock(tmp_path):
        code = (
            "import sys; from landmark_rl.files import directory_lock\n"
            "try:\n    with directory_lock(sys.argv[1]): pass\n"
            "except Exception as e: print(type(e).__name__, e); sys.exit(3)\n"
        )
        other = subprocess.run(
            [sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True
        )
        assert other.returncode == 3 and "DirectoryBusyError" in other.stdout
        assert f"pid {os.getpid()}" in other.stdout
    with directory_lock(tmp_path):  # released after the block
        pass
    assert issubclass(DirectoryBusyError, Exception)


def test_a_report_removes_temporaries_of_a_killed_report(tmp_path):
    from landmark_rl.experiments.runner import run_sweep
    from landmark_rl.report import write_report

    tiny = parse_spec(SLOW.replace("runs = 6", "runs = 1").replace("2500", "20"), source="t.toml")
    outcome = run_sweep(tiny, tmp_path, workers=1, progress=False)
    figures = Path(outcome.spec_dir) / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    stale = [figures / ".learning_zigzag.png.k2j3.tmp", Path(outcome.spec_dir) / ".report.md.x.tmp"]
    for path in stale:
        path.write_bytes(b"half a file")
    write_report(outcome.spec_dir, figures=False)
    assert not any(path.exists() for path in stale)
    assert (Path(outcome.spec_dir) / "report.md").exists()
