"""Run files the report must not trust: copied to another run or algorithm, timings or metadata
edited; and run files written before the record digest, which are still read."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from landmark_rl.experiments import store as store_module
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.experiments.store import RunAddress, RunRecord, RunStore, iter_records

SPEC = """
name = "t"
root_seed = 1
runs = 3
domains = ["four_rooms"]
algorithms = ["sarsa_lambda", "sarsa_landmark"]
[episodes]
four_rooms = 5
"""


def _record(seed: int) -> RunRecord:
    rng = np.random.default_rng(seed)
    return RunRecord(
        data={"steps": rng.integers(1, 100, 5), "returns": rng.random(5)},
        timing={"wall_seconds": 1.0, "identification_cpu_seconds": 0.5},
        meta={"episodes": 5, "root_seed": 1},
    )


@pytest.fixture
def store(tmp_path):
    s = RunStore(tmp_path / "results", parse_spec(SPEC, source="t.toml"))
    s.prepare()
    for i, address in enumerate(s.addresses()):
        if address.run < 2:  # run 2 of each cell is missing
            s.write(address, _record(i))
    return s


def _found(store: RunStore) -> list[tuple[str, int]]:
    return [(a.algorithm, a.run) for a, _ in iter_records(store.root)]


def _rewrite(path, change) -> None:
    with np.load(path) as npz:
        contents = {key: npz[key] for key in npz.files}
    change(contents)
    with open(path, "wb") as handle:
        np.savez_compressed(handle, **contents)


def _address(store, algorithm: str, run: int) -> RunAddress:
    return RunAddress(store.spec_hash, "four_rooms", algorithm, run)


def test_a_run_file_copied_to_another_run_index_is_refused(store, capsys):
    source = store.path(_address(store, "sarsa_lambda", 0))
    copy = store.path(_address(store, "sarsa_lambda", 2))
    shutil.copy(source, copy)
    found = _found(store)
    assert ("sarsa_lambda", 2) not in found and len(found) == 4  # not counted twice either
    err = capsys.readouterr().err
    assert str(copy) in err and "copied or moved" in err
    assert _address(store, "sarsa_lambda", 2) in store.missing()  # the next sweep redoes it


def test_a_run_file_copied_to_another_algorithm_is_refused(store, capsys):
    source = store.path(_address(store, "sarsa_lambda", 0))
    copy = store.path(_address(store, "sarsa_landmark", 2))
    shutil.copy(source, copy)
    found = _found(store)
    assert ("sarsa_landmark", 2) not in found and len(found) == 4
    assert str(copy) in capsys.readouterr().err


@pytest.mark.parametrize(
    "edit",
    [
        lambda c: c.__setitem__("timing__identification_cpu_seconds", np.asarray(12345.0)),
        lambda c: c.__setitem__(
            "meta_json", np.asarray(json.dumps({**json.loads(str(c["meta_json"])), "episodes": 9}))
        ),
        lambda c: c.__setitem__(
            "meta_json", np.asarray(json.dumps({**json.loads(str(c["meta_json"])), "alpha": 0.5}))
        ),
    ],
    ids=["timing", "meta-episodes", "meta-alpha"],
)
def test_edited_timings_or_metadata_are_refused_and_redone(store, capsys, edit):
    path = store.path(_address(store, "sarsa_landmark", 1))
    _rewrite(path, edit)
    found = _found(store)
    assert ("sarsa_landmark", 1) not in found and len(found) == 3
    err = capsys.readouterr().err
    assert str(path) in err and "record digest" in err
    assert _address(store, "sarsa_landmark", 1) in store.missing()
    assert path.with_suffix(".npz.corrupt").exists()


def test_a_run_file_without_the_record_digest_is_read_with_one_warning(store, capsys):
    store_module._WARNED_LEGACY.clear()
    for address in store.addresses()[:2]:
        _rewrite(store.path(address), lambda c: c.pop("record_digest"))
    assert len(_found(store)) == 4
    assert len(_found(store)) == 4  # read twice (as a report does): still one warning
    err = capsys.readouterr().err
    assert err.count("before the record digest") == 1, err
    assert store.missing() == [a for a in store.addresses() if a.run == 2]
    assert not store.read(store.addresses()[0]).record_verified
    assert store.read(store.addresses()[3]).record_verified
