"""Hostile files on disk: planted links, devices and FIFOs as inputs and outputs, the lock.

Every planted link must lead to no byte written (or removed) outside ``--out``; no read may block
or exceed its cap; the sweep lock must survive the deletion of its file.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from landmark_rl import files
from landmark_rl.cli import main
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import parse_spec

TINY = """
name = "tiny"
root_seed = 3
runs = 1
domains = ["four_rooms"]
algorithms = ["sarsa_lambda"]
[episodes]
four_rooms = 5
"""
H = parse_spec(TINY, source="tiny.toml").spec_hash


def _snapshot(directory: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(directory)): p.read_bytes() if p.is_file() else b"<dir>"
        for p in sorted(directory.rglob("*"))
    }


def _error_line(capsys, argv: list[str]) -> str:
    status = main(argv)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert status != 0, err
    assert "Traceback" not in err and lines and lines[-1].startswith("error: "), err
    return lines[-1]


@pytest.fixture
def world(tmp_path):
    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY)
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "victim").write_text("keep\n")
    (tmp_path / "out" / H).mkdir(parents=True)
    return tmp_path, spec, outside


@pytest.mark.parametrize("name", ["four_rooms", "figures"])
def test_a_planted_directory_link_writes_nothing_outside(world, capsys, name):
    root, spec, outside = world
    before = _snapshot(outside)
    (root / "out" / H / name).symlink_to(outside)
    line = _error_line(
        capsys, ["reproduce", "--spec", str(spec), "--out", str(root / "out"), "--workers", "1"]
    )
    assert name in line and "link" in line
    assert _snapshot(outside) == before


@pytest.mark.parametrize("name", [".lock", ".writers"])
def test_a_planted_lock_file_link_writes_nothing_outside(world, capsys, name):
    root, spec, outside = world
    before = _snapshot(outside)
    target = outside / ("victim" if name == ".lock" else "created")
    (root / "out" / H / name).symlink_to(target)
    line = _error_line(
        capsys, ["reproduce", "--spec", str(spec), "--out", str(root / "out"), "--workers", "1"]
    )
    assert name in line
    assert _snapshot(outside) == before


def test_a_planted_spec_directory_link_is_refused(world, capsys):
    root, spec, outside = world
    (root / "out" / H).rmdir()
    (root / "out" / H).symlink_to(outside)
    _error_line(capsys, ["reproduce", "--spec", str(spec), "--out", str(root / "out")])
    assert _snapshot(outside) == {"victim": b"keep\n"}


def test_temporaries_are_not_removed_through_a_link(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / ".precious.tmp").write_text("x")
    out = tmp_path / "out"
    out.mkdir()
    (out / "figures").symlink_to(outside)
    assert files.remove_temporaries(out / "figures") == 0
    (out / "a").mkdir()
    (out / "a" / "b").symlink_to(outside)
    assert files.remove_temporaries(out, "*/*/.*.tmp") == 0
    assert (outside / ".precious.tmp").exists()


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def test_generate_and_export_refuse_devices_and_fifos(tmp_path, capsys):
    fifo = _fifo(tmp_path / "pipe.map")
    null_link = tmp_path / "null.POMDP"
    null_link.symlink_to(os.devnull)
    for argv in (
        ["generate", "--kind", "rooms_row", "--out", "/dev/full"],
        ["generate", "--kind", "rooms_row", "--out", str(fifo)],
        ["export", "zigzag", str(null_link)],
        ["export", "zigzag", "/dev/null"],
    ):
        line = _error_line(capsys, argv)
        assert "not written" in line, line
    assert fifo.is_fifo() and null_link.is_symlink()
    assert Path("/dev/full").is_char_device() and Path("/dev/null").is_char_device()


def test_a_regular_file_link_is_replaced_not_followed(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    link = tmp_path / "out.txt"
    link.symlink_to(victim)
    files.write_text_atomically(link, "new")
    assert victim.read_text() == "keep" and not link.is_symlink() and link.read_text() == "new"


def _timed_error(capsys, argv: list[str], seconds: float = 5.0) -> str:
    start = time.monotonic()
    line = _error_line(capsys, argv)
    assert time.monotonic() - start < seconds, argv
    return line


@pytest.mark.parametrize(
    "device, suffix", [("/dev/zero", ".POMDP"), ("/dev/zero", ".map"), ("/dev/urandom", ".map")]
)
def test_a_device_as_input_is_one_quick_error(tmp_path, capsys, device, suffix):
    link = tmp_path / f"z{suffix}"
    link.symlink_to(device)
    line = _timed_error(capsys, ["run", str(link), "--episodes", "1"])
    assert "character device" in line and "regular file" in line


@pytest.mark.parametrize("suffix", [".POMDP", ".map"])
def test_a_fifo_as_input_never_blocks(tmp_path, capsys, suffix):
    fifo = _fifo(tmp_path / f"p{suffix}")
    assert "FIFO" in _timed_error(capsys, ["run", str(fifo), "--episodes", "1"])


def test_a_fifo_or_device_as_spec_never_blocks(tmp_path, capsys):
    fifo = _fifo(tmp_path / "spec.toml")
    assert "FIFO" in _timed_error(capsys, ["reproduce", "--spec", str(fifo), "--out", "x"])
    zero = tmp_path / "zero.toml"
    zero.symlink_to("/dev/zero")
    assert "device" in _timed_error(
        capsys, ["reproduce", "--spec", str(zero), "--out", str(tmp_path / "o")]
    )
    assert not (tmp_path / "o").exists()


def test_the_input_cap_counts_bytes_read(tmp_path):
    big = tmp_path / "big"
    big.write_bytes(b"x" * 101)
    with pytest.raises(LandmarkRLError, match="more than 100 bytes"):
        files.read_input_bytes(big, 100)
    assert files.read_input_bytes(big, 101) == b"x" * 101


# ----------------------------------------------------------------------------- the lock

_HOLD = (
    "import sys, time; from landmark_rl.files import directory_lock\n"
    "with directory_lock(sys.argv[1]):\n    print('held', flush=True); time.sleep(30)\n"
)


def test_deleting_the_lock_file_admits_no_second_holder(tmp_path):
    holder = subprocess.Popen(
        [sys.executable, "-c", _HOLD, str(tmp_path)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        (tmp_path / files.LOCK_FILE).unlink()
        with pytest.raises(files.DirectoryBusyError):
            with files.directory_lock(tmp_path):
                pass
        assert files.lock_is_held(tmp_path)
    finally:
        holder.kill()
        holder.wait()
    assert not files.lock_is_held(tmp_path)


def test_a_writer_stops_when_no_sweep_holds_the_lock(tmp_path):
    with files.writer_lock(tmp_path):
        with pytest.raises(LandmarkRLError, match="no sweep holds"):
            files.check_writing_allowed(tmp_path)
        with files.directory_lock(tmp_path):
            files.check_writing_allowed(tmp_path)  # held (by this process): allowed
    files.check_writing_allowed(tmp_path)  # outside writer_lock nothing is checked


def test_a_second_sweep_after_the_lock_file_is_deleted_is_refused(tmp_path, capsys):
    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY)
    holder = subprocess.Popen(
        [sys.executable, "-c", _HOLD, str(tmp_path / "out" / H)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        (tmp_path / "out" / H / files.LOCK_FILE).unlink()
        line = _error_line(
            capsys, ["reproduce", "--spec", str(spec), "--out", str(tmp_path / "out")]
        )
        assert "another landmark-rl process" in line
    finally:
        holder.kill()
        holder.wait()
    assert not list((tmp_path / "out" / H).glob("four_rooms/*/run_*.npz"))


# ----------------------------------------------------------------------------- workers

SLOW = """
name = "slow"
root_seed = 5
runs = 4
domains = ["zigzag"]
algorithms = ["sarsa_lambda"]
[episodes]
zigzag = 20000
"""


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_exit_with_a_killed_driver_without_leak_warnings(tmp_path):
    spec = tmp_path / "slow.toml"
    spec.write_text(SLOW)
    log = (tmp_path / "err.log").open("w")
    driver = subprocess.Popen(
        [sys.executable, "-m", "landmark_rl", "reproduce", "--spec", str(spec), "--out",
         str(tmp_path / "out"), "--workers", "2", "--no-progress", "--no-report"],
        stdout=subprocess.DEVNULL, stderr=log, start_new_session=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 90
        while len(_children(driver.pid)) < 3 and time.monotonic() < deadline:
            time.sleep(0.1)  # the resource tracker and two workers
        children = _children(driver.pid)
        assert len(children) >= 3
        time.sleep(4.0)  # the workers are inside their first run (or still starting)
        driver.kill()
        driver.wait()
        killed = time.monotonic()
        while any(_running(p) for p in children) and time.monotonic() - killed < 5:
            time.sleep(0.02)
        survivors = [Path(f"/proc/{p}/cmdline").read_bytes() for p in children if _running(p)]
        assert not survivors, survivors
        assert time.monotonic() - killed < 0.9
    finally:
        for pid in _children(driver.pid):
            os.kill(pid, 9)
        log.close()
    time.sleep(0.5)
    assert "leaked" not in (tmp_path / "err.log").read_text()
