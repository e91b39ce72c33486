"""One name per figure (show = report), and figure legends that count as Table 1 counts."""

from __future__ import annotations

from pathlib import Path

import pytest

from landmark_rl import domains, figures
from landmark_rl.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_show_writes_the_file_names_of_the_committed_report(tmp_path, capsys):
    assert main(["show", "zigzag", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    written = sorted(p.name for p in tmp_path.iterdir())
    committed = ROOT / "docs" / "results" / "figures"
    assert written == ["domain_zigzag_map.png", "domain_zigzag_observation_graph.png"]
    if committed.is_dir():
        for name in written:
            assert (committed / name).exists(), name


@pytest.mark.parametrize("name", domains.DOMAIN_NAMES)
def test_landmark_counts_add_up_to_table_1(name):
    model = domains.load_domain(name)
    counts = figures.landmark_counts(model)
    paper_landmarks = domains.PAPER_TABLE1[name]["landmarks"]
    assert counts["total"] == len(model.landmark_states) == paper_landmarks
    assert counts["L"] + counts["L*"] + counts["G"] == counts["total"]
    note = figures.landmark_count_note(model)
    assert note.startswith(f"{paper_landmarks} landmark states (Table 1, goals included)")


def test_zigzag_note_says_three_landmarks_and_the_goal_make_four():
    note = figures.landmark_count_note(domains.load_domain("zigzag"))
    assert note == "4 landmark states (Table 1, goals included) = 3 L + 1 G"


def test_figures_carry_the_table_1_count():
    model = domains.load_domain("zigzag")
    note = figures.landmark_count_note(model)
    for figure in (figures.domain_figure(model), figures.observation_graph_figure(model)):
        assert note in figure._suptitle.get_text()
    labels = [
        text.get_text()
        for legend in figures.domain_figure(model).legends
        for text in legend.get_texts()
    ]
    assert "goal (G): 1 state" in labels and "landmark (L): 3 states" in labels
    assert note in figures.describe(model)
