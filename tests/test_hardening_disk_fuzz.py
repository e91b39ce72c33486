"""The fuzzer's hostile-filesystem mode, a slice: every planted entry at every place once (run-file
edits and inputs cycled), plus seeded cases through ``make_case`` as ``make fuzz`` runs them.

A case passes when nothing outside the results folder changed, no device or FIFO was replaced,
no damaged run file was trusted and the only error was the package's (tools/fuzz.py).
"""

from __future__ import annotations

import importlib.util
import itertools
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _fuzz_module():
    spec = importlib.util.spec_from_file_location("landmark_rl_fuzz", ROOT / "tools" / "fuzz.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


fuzz = _fuzz_module()


def test_every_plant_at_every_place(tmp_path):
    edits = itertools.cycle(fuzz.DISK_EDITS)
    inputs = itertools.cycle(fuzz.DISK_INPUTS)
    outcomes = []
    for n, (place, plant) in enumerate(itertools.product(fuzz.DISK_PLACES, fuzz.DISK_PLANTS)):
        attack = {"place": place, "plant": plant, "edit": next(edits), "input": next(inputs),
                  "runs_written": n % 4}  # fmt: skip
        outcomes.append(fuzz.run_disk_case(attack, tmp_path))  # a broken promise raises here
    assert set(outcomes) == {"ok", "package"}


@pytest.mark.parametrize("edit", [e for e in fuzz.DISK_EDITS if e != "none"])
def test_damaged_run_files_are_never_trusted(tmp_path, edit):
    attack = {"place": "H/report.md", "plant": "none", "edit": edit, "input": "none",
              "runs_written": 2}  # fmt: skip
    assert fuzz.run_disk_case(attack, tmp_path) in ("ok", "package")


def test_seeded_disk_cases_through_make_case(tmp_path):
    seeds = fuzz.seed_files()
    cases = [fuzz.make_case(11, i, seeds) for i in range(400)]
    disk = [text for kind, _, text in cases if kind == "disk"]
    assert len(disk) >= 20
    for text in disk[:40]:
        assert fuzz.run_case("disk", text, tmp_path) in ("ok", "package")


def test_a_write_outside_is_caught_by_the_case(tmp_path, monkeypatch):
    # The check can fail: with links followed again (the old atomic write), the case must raise.
    from landmark_rl import files

    monkeypatch.setattr(files, "_NOFOLLOW", 0)
    attack = {"place": "H/figures", "plant": "link-outside-dir", "edit": "none", "input": "none",
              "runs_written": 0}  # fmt: skip
    with pytest.raises(fuzz.HostileDiskFailure, match="outside changed"):
        fuzz.run_disk_case(attack, tmp_path)
