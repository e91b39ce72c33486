"""The repository stands alone: cited anchors exist, no reference to an external specification,
and docs/paper-map.md names files and functions that exist."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PACKAGE = ROOT / "src" / "landmark_rl"

#: A citation of an anchor, as code writes it (``docs/decisions.md#bags``) or as a document links
#: it (``(decisions.md#bags)``).
CITATION = re.compile(r"(?:docs/)?\b(decisions|semantics|paper-map|history)\.md#([A-Za-z0-9_-]+)")
ANCHOR = re.compile(r'<a id="([A-Za-z0-9_-]+)"></a>')


def anchors(name: str) -> set[str]:
    return set(ANCHOR.findall((DOCS / f"{name}.md").read_text(encoding="utf-8")))


def cited_files() -> list[Path]:
    files = [p for p in (ROOT / "src").rglob("*") if p.suffix in {".py", ".toml", ".map"}]
    files += [p for p in (ROOT / "tests").glob("*.py") if p.name != Path(__file__).name]
    files += [p for p in DOCS.glob("*.md") if p.name != "history.md"]
    return sorted(files)


def citations() -> list[tuple[str, str, str]]:
    out = []
    for path in cited_files():
        text = path.read_text(encoding="utf-8")
        for match in CITATION.finditer(text):
            line = text.count("\n", 0, match.start()) + 1
            out.append((f"{path.relative_to(ROOT)}:{line}", match[1], match[2]))
    return out


def test_the_documents_have_anchors():
    for name in ("decisions", "semantics"):
        assert len(anchors(name)) >= 10, name


def test_every_cited_anchor_exists():
    known = {name: anchors(name) for name in ("decisions", "semantics", "paper-map", "history")}
    found = citations()
    assert len(found) > 30  # the scan sees the citations (it would pass vacuously otherwise)
    missing = [
        f"{where}: {doc}.md#{anchor}" for where, doc, anchor in found if anchor not in known[doc]
    ]
    assert not missing, "\n".join(missing)


def test_a_missing_anchor_is_caught():
    assert "no-such-decision" not in anchors("decisions")
    assert CITATION.search("see docs/decisions.md#no-such-decision.")[2] == "no-such-decision"


def test_code_cites_decisions_by_anchor():
    bare = re.compile(r"decisions\.md(?!#)")
    offenders = []
    for path in cited_files():
        if path.suffix == ".md":
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if bare.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


def test_no_reference_to_an_external_specification():
    spec = re.compile(r"SPEC(?: ?§|\.md|'s| definition)")
    offenders = []
    for path in [*cited_files(), DOCS / "history.md"]:
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if spec.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


def test_one_equation_citation_style():
    """Equations are cited as ``eq. (5)``, never ``eq. 5`` or ``eq 5``."""
    other = re.compile(r"\beq\.? ?\d")
    offenders = []
    for path in cited_files():
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if other.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


def _defined_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.ClassDef):
            names.add(node.name)
            if isinstance(node, ast.ClassDef):
                names.update(
                    f"{node.name}.{item.name}"
                    for item in node.body
                    if isinstance(item, ast.FunctionDef)
                )
    return names


@pytest.mark.parametrize(
    "line",
    [
        line
        for line in (DOCS / "paper-map.md").read_text(encoding="utf-8").splitlines()
        if line.startswith("| eq.") or line.startswith("| Algorithm") or line.startswith("| D_G")
    ],
)
def test_paper_map_names_existing_functions(line):
    """Each `file.py`: `name`, `name` group of a row names functions defined in that file."""
    checked = 0
    for group in re.findall(r"`([\w/]+\.py)`: ((?:`[\w.]+`(?:, )?)+)", line):
        path = PACKAGE / group[0]
        assert path.exists(), group[0]
        defined = _defined_names(path)
        for name in re.findall(r"`([\w.]+)`", group[1]):
            assert name in defined, f"{group[0]}: {name}"
            checked += 1
    assert checked or "same" in line, line


def test_decisions_stay_short_enough_to_read():
    # decisions.md holds the decisions in force, one entry each; the long forms and the
    # superseded entries live in history.md. Past 400 lines nobody reads it end to end.
    lines = (DOCS / "decisions.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 400, (
        f"docs/decisions.md has {len(lines)} lines; move long forms to history.md"
    )
    assert "history.md" in "\n".join(lines)  # where the rest went is said
