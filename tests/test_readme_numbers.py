"""The README's tables say what the committed report says, and no table repeats a row.

A bad edit once replaced the speed table's rows with copies of Table 2's; these tests read the
README as a user does and compare it with docs/results/report.json.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from landmark_rl.report import readme

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
REPORT_JSON = ROOT / "docs" / "results" / "report.json"

# README column header -> (algorithm, discovery preset) of report.json's table2 rows.
TABLE2_COLUMNS = readme.TABLE2_COLUMNS


def _tables(text: str) -> list[list[list[str]]]:
    """Every markdown table of `text` as rows of stripped cells (separator rows dropped)."""
    tables: list[list[list[str]]] = []
    current: list[list[str]] = []
    for line in text.splitlines():
        if line.startswith("|"):
            cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
            if not all(re.fullmatch(r":?-+:?", cell) for cell in cells):
                current.append(cells)
        elif current:
            tables.append(current)
            current = []
    if current:
        tables.append(current)
    return tables


def test_no_readme_table_repeats_a_row_or_breaks_its_width() -> None:
    for table in _tables(README.read_text(encoding="utf-8")):
        header, body = table[0], table[1:]
        for row in body:
            assert len(row) == len(header), f"row {row[:2]}: {len(row)} cells, header {len(header)}"
        bodies = ["|".join(row) for row in body]
        repeated = {row for row in bodies if bodies.count(row) > 1}
        assert not repeated, f"README table {header[:3]} repeats rows: {sorted(repeated)[:2]}"


def test_readme_table2_is_the_committed_reports() -> None:
    if not REPORT_JSON.exists():
        pytest.skip("no committed report")
    report = json.loads(REPORT_JSON.read_text(encoding="utf-8"))
    means = {
        (row["domain"], row["algorithm"], row["discovery_preset"]): row for row in report["table2"]
    }
    tables = [t for t in _tables(README.read_text(encoding="utf-8")) if t[0][0] == "domain"]
    table2 = [t for t in tables if t[0][1:] == list(TABLE2_COLUMNS)]
    assert len(table2) == 1, "README has no Table 2 with the expected columns"
    header, body = table2[0][0], table2[0][1:]
    assert sorted(row[0] for row in body) == sorted({key[0] for key in means})
    for row in body:
        for column, cell in zip(header[1:], row[1:], strict=True):
            algorithm, preset = TABLE2_COLUMNS[column]
            entry = means[(row[0], algorithm, preset)]
            shown = re.match(r"([\d.]+) \[([\d.]+), ([\d.]+)\]", cell)
            assert shown, f"{row[0]} {column}: cannot read {cell!r}"
            mean, low, high = (float(value) for value in shown.groups())
            assert mean == round(entry["mean"], 1), f"{row[0]} {column}"
            assert (low, high) == (round(entry["ci_low"], 1), round(entry["ci_high"], 1))
