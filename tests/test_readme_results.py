"""The README's results blocks are what the committed reports say, regenerated from their JSON.

Every number README.md quotes from a reproduction sits in a block written by
``python -m landmark_rl.report.readme``; a block edited by hand, or left behind by a new
reproduction, fails here.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from landmark_rl.report import readme

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def test_the_readme_has_every_results_block() -> None:
    assert readme.block_names(README.read_text(encoding="utf-8")) == list(readme.BLOCKS)


@pytest.mark.parametrize("name", list(readme.BLOCKS))
def test_each_readme_block_is_its_reports(name: str) -> None:
    report, build = readme.BLOCKS[name]
    content = json.loads((ROOT / report).read_text(encoding="utf-8"))
    text = README.read_text(encoding="utf-8")
    match = readme._pattern(name).search(text)
    assert match, f"README has no results:{name} block"
    expected = "\n".join(build(content)) + "\n"
    assert match.group(2) == expected, (
        f"README results:{name} is stale: run `python -m landmark_rl.report.readme`"
    )


def _fake_report(mean: float) -> dict:
    row = {
        "domain": "four_rooms",
        "algorithm": "sarsa_lambda",
        "discovery_preset": None,
        "mean": mean,
        "ci_low": mean - 1,
        "ci_high": mean + 1,
        "paper_mean": 84.54,
    }
    return {"table2": [row], "findings": [{"text": f"Sarsa(λ) takes {mean:.1f} steps."}]}


def test_render_rewrites_a_stale_block_and_keeps_the_rest(tmp_path: Path) -> None:
    (tmp_path / "docs" / "results").mkdir(parents=True)
    (tmp_path / "docs/results/report.json").write_text(json.dumps(_fake_report(91.04)))
    text = (
        "intro\n<!-- results:table2:begin (generated) -->\n| stale |\n<!-- results:table2:end -->\n"
        "between\n<!-- results:findings:begin -->\n- old\n<!-- results:findings:end -->\nend\n"
    )
    new = readme.render(text, tmp_path)
    assert new.startswith("intro\n<!-- results:table2:begin (generated) -->\n")
    assert "| four_rooms | 91.0 [90.0, 92.0] (84.54) |" in new
    assert "- Sarsa(λ) takes 91.0 steps.\n" in new and "- old" not in new
    assert "| stale |" not in new and new.endswith("between\n" + new.split("between\n")[1])
    assert readme.render(new, tmp_path) == new  # regenerating a current block changes nothing


def test_check_fails_on_a_stale_readme(tmp_path: Path, capsys) -> None:
    (tmp_path / "docs" / "results").mkdir(parents=True)
    (tmp_path / "docs/results/report.json").write_text(json.dumps(_fake_report(50.0)))
    path = tmp_path / "README.md"
    path.write_text("<!-- results:findings:begin -->\n- old\n<!-- results:findings:end -->\n")
    assert readme.main(["--readme", str(path), "--check"]) == 1
    assert readme.main(["--readme", str(path)]) == 0
    assert readme.main(["--readme", str(path), "--check"]) == 0
    assert "- Sarsa(λ) takes 50.0 steps." in path.read_text()
