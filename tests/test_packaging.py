"""Packaging basics: version flag, lazily reachable subpackages, shipped metadata files."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
from pathlib import Path

import pytest

import landmark_rl as lrl
from landmark_rl.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_version_flag_prints_the_installed_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out.strip()
    assert out == f"landmark-rl {importlib.metadata.version('landmark-rl')}"


@pytest.mark.parametrize(
    ("subpackage", "attribute"),
    [
        ("io", "read_pomdp"),
        ("discovery", "make_identifier"),
        ("domains", "load_domain"),
        ("env", "FinitePOMDPEnv"),
    ],
)
def test_subpackages_are_reachable_after_a_plain_import(subpackage, attribute):
    # A fresh interpreter, so that no earlier test has imported the subpackage already.
    code = f"import landmark_rl as lrl; print(callable(lrl.{subpackage}.{attribute}))"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "True"


def test_unknown_attribute_is_still_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'nosuchthing'"):
        _ = lrl.nosuchthing


def test_license_citation_and_type_marker_ship():
    assert "MIT License" in (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert "preferred-citation" in (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    assert (ROOT / "src" / "landmark_rl" / "py.typed").exists()
    assert "py.typed" in (ROOT / "pyproject.toml").read_text(encoding="utf-8")
