"""The result store: atomic writes, digests, damage detection, spec separation."""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.experiments.store import (
    CorruptRunError,
    RunAddress,
    RunRecord,
    RunStore,
    data_digest,
    find_spec_dirs,
    iter_records,
    read_run,
    write_run,
)

SPEC = """
root_seed = 1
runs = 2
domains = ["four_rooms"]
algorithms = ["sarsa_lambda", "sarsa_landmark"]
[episodes]
four_rooms = 10
"""


def _record(seed: int = 0, n: int = 10) -> RunRecord:
    rng = np.random.default_rng(seed)
    return RunRecord(
        data={
            "steps": rng.integers(1, 100, n).astype(np.int64),
            "returns": rng.random(n),
            "landmarks": np.array([3, 5], dtype=np.int64),
        },
        timing={"wall_seconds": 1.5, "learning_cpu_seconds": 1.0},
        meta={"note": "x"},
    )


@pytest.fixture
def store(tmp_path):
    s = RunStore(tmp_path / "results", parse_spec(SPEC, source="spec.toml"))
    s.prepare()
    return s


def test_prepare_writes_spec_copy_and_manifest(store):
    assert (store.root / "spec.toml").read_text() == SPEC
    manifest = json.loads((store.root / "manifest.json").read_text())
    assert manifest["spec_hash"] == store.spec_hash == store.root.name
    assert manifest["spec"]["runs"] == 2
    store.prepare()  # idempotent


def test_round_trip_keeps_data_timing_and_address(store):
    address = RunAddress(store.spec_hash, "four_rooms", "sarsa_lambda", 1)
    record = _record()
    path = store.write(address, record)
    assert path == store.root / "four_rooms" / "sarsa_lambda" / "run_0001.npz"
    back = store.read(address)
    for key, value in record.data.items():
        assert back.data[key].dtype == value.dtype
        np.testing.assert_array_equal(back.data[key], value)
    assert back.timing == {"wall_seconds": 1.5, "learning_cpu_seconds": 1.0}
    assert back.meta["run"] == 1 and back.meta["spec_hash"] == store.spec_hash
    assert back.digest == record.digest
    assert [p.name for p in path.parent.iterdir()] == ["run_0001.npz"]  # no temp file left


def test_digest_ignores_timing_but_not_data():
    a, b = _record(), _record()
    b.timing["wall_seconds"] = 99.0
    assert a.digest == b.digest
    b.data["steps"] = b.data["steps"].copy()
    b.data["steps"][0] += 1
    assert a.digest != b.digest
    c = _record()
    c.data["steps"] = c.data["steps"].astype(np.int32)  # same values, other dtype
    assert a.digest != c.digest


@settings(max_examples=25, deadline=None)
@given(arrays(np.float64, st.integers(0, 30)), arrays(np.int64, st.integers(0, 30)))
def test_any_arrays_round_trip_with_their_digest(tmp_path_factory, returns, steps):
    path = tmp_path_factory.mktemp("rt") / "run.npz"
    record = RunRecord(data={"steps": steps, "returns": returns})
    write_run(path, record)
    back = read_run(path)
    assert back.digest == data_digest(record.data)
    np.testing.assert_array_equal(back.data["returns"], returns)


def test_a_failed_write_leaves_no_file(tmp_path, monkeypatch):
    path = tmp_path / "d" / "run_0000.npz"

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", boom)
    with pytest.raises(OSError):
        write_run(path, _record())
    assert not path.exists() and list(path.parent.iterdir()) == []


def _damage_truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _damage_flip(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF
    path.write_bytes(bytes(data))


def _damage_swap_data(path: Path) -> None:
    # A well-formed file whose arrays no longer match the stored digest.
    with np.load(path) as npz:
        contents = {k: npz[k] for k in npz.files}
    contents["steps"] = contents["steps"] + 1
    with open(path, "wb") as handle:
        np.savez(handle, **contents)


def _damage_empty(path: Path) -> None:
    path.write_bytes(b"")


def _damage_drop_key(path: Path) -> None:
    with zipfile.ZipFile(path) as zf:
        members = {n: zf.read(n) for n in zf.namelist() if n != "steps.npy"}
    with zipfile.ZipFile(path, "w") as zf:
        for name, blob in members.items():
            zf.writestr(name, blob)


@pytest.mark.parametrize(
    "damage", [_damage_truncate, _damage_flip, _damage_swap_data, _damage_empty, _damage_drop_key]
)
def test_damaged_files_are_detected_and_set_aside(store, damage):
    address = RunAddress(store.spec_hash, "four_rooms", "sarsa_landmark", 0)
    store.write(address, _record())
    assert store.missing() == [a for a in store.addresses() if a != address]
    damage(store.path(address))
    with pytest.raises(CorruptRunError):
        store.read(address)
    assert address in store.missing()
    assert not store.path(address).exists()
    assert store.path(address).with_suffix(".npz.corrupt").exists()


def test_a_file_at_the_wrong_address_is_not_trusted(store):
    a = RunAddress(store.spec_hash, "four_rooms", "sarsa_lambda", 0)
    b = RunAddress(store.spec_hash, "four_rooms", "sarsa_lambda", 1)
    store.write(a, _record())
    store.path(b).write_bytes(store.path(a).read_bytes())
    assert store.is_complete(a) and not store.is_complete(b)


def test_another_specs_directory_is_refused(store, tmp_path):
    manifest = store.root / "manifest.json"
    data = json.loads(manifest.read_text())
    data["spec_hash"] = "0123456789ab"
    manifest.write_text(json.dumps(data))
    with pytest.raises(LandmarkRLError, match="holds results of spec 0123456789ab"):
        store.prepare()


def test_other_specs_live_in_other_directories(store):
    other = RunStore(store.results_dir, parse_spec(SPEC.replace("root_seed = 1", "root_seed = 2")))
    other.prepare()
    assert other.root != store.root
    assert find_spec_dirs(store.results_dir) == sorted([store.root, other.root])
    assert find_spec_dirs(store.root) == [store.root]


def test_iter_records_skips_foreign_and_damaged_files(store, capsys):
    good = RunAddress(store.spec_hash, "four_rooms", "sarsa_lambda", 0)
    store.write(good, _record())
    foreign = RunRecord(data=_record(1).data, meta={"spec_hash": "ffffffffffff", "domain": "x"})
    write_run(store.root / "four_rooms" / "sarsa_lambda" / "run_0001.npz", foreign)
    (store.root / "four_rooms" / "sarsa_landmark").mkdir(parents=True)
    (store.root / "four_rooms" / "sarsa_landmark" / "run_0000.npz").write_bytes(b"junk")
    found = [address for address, _ in iter_records(store.root)]
    assert found == [good]
    err = capsys.readouterr().err
    assert "belongs to spec ffffffffffff" in err and "unreadable" in err


def test_stale_temporaries_are_removed(store):
    cell = store.root / "four_rooms" / "sarsa_lambda"
    cell.mkdir(parents=True)
    (cell / ".run_0000.npz.abc.tmp").write_bytes(b"partial")
    assert store.remove_stale_temporaries() == 1
    assert list(cell.iterdir()) == []


def test_find_spec_dirs_reports_empty_roots(tmp_path):
    with pytest.raises(LandmarkRLError, match="no results found"):
        find_spec_dirs(tmp_path)
    with pytest.raises(LandmarkRLError, match="no such results directory"):
        find_spec_dirs(tmp_path / "missing")


def test_write_is_atomic_via_replace(store, monkeypatch):
    calls = []
    real = os.replace
    monkeypatch.setattr(
        os, "replace", lambda a, b, **kw: (calls.append((a, b, kw)), real(a, b, **kw))
    )
    address = RunAddress(store.spec_hash, "four_rooms", "sarsa_lambda", 0)
    store.write(address, _record())
    src, dst, kw = calls[-1]  # names inside the one directory descriptor, which is checked
    assert dst == store.path(address).name and kw["src_dir_fd"] == kw["dst_dir_fd"]
    assert src.startswith(".run_0000.npz.") and src.endswith(".tmp")
