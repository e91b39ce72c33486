"""The documentation site's configuration: every nav page exists, every API page's module imports.

The strict build itself (``mkdocs build --strict``) runs in ``make test`` and ``make docs``.
"""

from __future__ import annotations

import importlib
import importlib.util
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


# ----------------------------------------------------------------------------- navigation


def test_every_report_and_the_getting_started_page_are_in_the_navigation():
    files = _nav_files()
    reports = sorted(
        str(p.relative_to(ROOT / "docs")) for p in (ROOT / "docs" / "results").rglob("report.md")
    )
    assert {"results/report.md", "results/minigrid/report.md"} <= set(reports)
    assert set(reports) <= set(files), (
        f"reports missing from mkdocs.yml: {set(reports) - set(files)}"
    )
    assert "getting-started.md" in files


# ----------------------------------------------------------------------------- Sphinx roles

ROLES_EXTENSION = ROOT / "tools" / "griffe_sphinx_roles.py"


def _roles_module():
    spec = importlib.util.spec_from_file_location("griffe_sphinx_roles", ROLES_EXTENSION)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_site_loads_the_roles_extension():
    text = CONFIG.read_text(encoding="utf-8")
    assert "tools/griffe_sphinx_roles.py:SphinxRoles" in text


def test_a_sphinx_role_becomes_an_optional_cross_reference():
    roles = _roles_module()
    out = roles.convert("See :class:`~landmark_rl.model.FinitePOMDP` and :func:`numpy.zeros`.")
    assert out == (
        'See <autoref identifier="landmark_rl.model.FinitePOMDP" optional><code>FinitePOMDP'
        '</code></autoref> and <autoref identifier="numpy.zeros" optional><code>numpy.zeros'
        "</code></autoref>."
    )
    titled = roles.convert(":meth:`the run <landmark_rl.LearningResult.evaluate>`")
    assert 'identifier="landmark_rl.LearningResult.evaluate"' in titled and ">the run<" in titled


def test_no_docstring_of_the_package_keeps_a_sphinx_role_and_relative_names_resolve():
    griffe = pytest.importorskip("griffe")
    roles = _roles_module()
    package = griffe.load(
        "landmark_rl",
        search_paths=[str(ROOT / "src")],
        extensions=griffe.load_extensions(roles.SphinxRoles),
    )
    left, seen, converted = [], set(), 0

    def walk(obj):
        nonlocal converted
        if id(obj) in seen or obj.is_alias:
            return
        seen.add(id(obj))
        if obj.docstring is not None:
            left.extend(f"{obj.path}: {m[0]}" for m in roles.ROLE.finditer(obj.docstring.value))
            converted += obj.docstring.value.count("<autoref ")
        for member in obj.members.values():
            walk(member)

    walk(package)
    assert not left, left[:5]
    assert converted > 300
    # A relative name resolves in the scope of its docstring's object, as Python would.
    assert ":func:`plot_domain`" in (ROOT / "src/landmark_rl/figures.py").read_text()
    domain_figure = package["figures.domain_figure"].docstring.value
    assert 'identifier="landmark_rl.figures.plot_domain"' in domain_figure
