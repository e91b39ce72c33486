"""The documentation site's configuration: every nav page exists, every API page's module imports.

The strict build itself (``mkdocs build --strict``) runs in ``make test`` and ``make docs``.
"""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "mkdocs.yml"


def _nav_files() -> list[str]:
    return re.findall(r"^\s*-\s+[^:\n]+:\s+(\S+\.md)\s*$", CONFIG.read_text(encoding="utf-8"), re.M)


def test_every_nav_page_exists():
    files = _nav_files()
    assert "index.md" in files and "api/index.md" in files
    missing = [name for name in files if not (ROOT / "docs" / name).is_file()]
    assert not missing, f"mkdocs.yml lists pages that do not exist: {missing}"


@pytest.mark.parametrize("page", sorted((ROOT / "docs" / "api").glob("*.md")), ids=lambda p: p.name)
def test_api_pages_name_importable_modules(page):
    modules = re.findall(r"^::: (\S+)", page.read_text(encoding="utf-8"), re.M)
    assert modules, f"{page.name} documents nothing"
    for name in modules:
        importlib.import_module(name)
    assert f"api/{page.name}" in _nav_files()
