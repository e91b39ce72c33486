"""The mypy configuration carries no per-module overrides (issue #16 paid them all down)."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_mypy_has_no_per_module_overrides():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    mypy = config["tool"]["mypy"]
    # Type debt is fixed in the code or kept as a narrow `# type: ignore[code]` on its line,
    # never switched off for a whole module.
    assert mypy.get("overrides", []) == []
    assert mypy["files"] == ["src/landmark_rl"]
