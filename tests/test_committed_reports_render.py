"""The committed reports' markdown is what the report code renders from their JSON.

So a change to the renderer that would alter a committed report.md fails here until the report is
regenerated; and a spec without any of the paper's domains (the MiniGrid report) shows no
"matches: no" against a paper row that does not exist and no evidence lines of the paper's domains.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from landmark_rl.paper import PAPER_TABLE1
from landmark_rl.report.render import render_markdown

ROOT = Path(__file__).resolve().parents[1]
REPORTS = [ROOT / "docs" / "results", ROOT / "docs" / "results" / "minigrid"]


@pytest.mark.parametrize("folder", REPORTS, ids=lambda p: p.name)
def test_committed_markdown_is_rendered_from_its_json(folder: Path) -> None:
    content = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    if "seeding" not in content:
        pytest.fail(
            f"{folder}/report.json predates the paired statistics (no 'seeding'): rerun the "
            "reproduction (and the MiniGrid sweep) and commit the reports"
        )
    assert render_markdown(content) == (folder / "report.md").read_text(encoding="utf-8")


def test_report_of_other_domains_claims_no_paper_match() -> None:
    folder = ROOT / "docs" / "results" / "minigrid"
    content = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    assert content["table1"] and all(row["domain"] not in PAPER_TABLE1 for row in content["table1"])
    assert all(row["matches_paper"] is None for row in content["table1"])
    text = render_markdown(content)
    assert "\n  - paper: " not in text
    assert "judged on these domains" in text
    assert "the paper's mean in parentheses" not in text  # there are no paper means to show
    assert "The paper, on its five domains: " in text


def test_paper_report_keeps_the_papers_evidence() -> None:
    content = json.loads((ROOT / "docs" / "results" / "report.json").read_text(encoding="utf-8"))
    assert all(row["matches_paper"] is True for row in content["table1"])
    assert "\n  - paper: " in render_markdown(content)
