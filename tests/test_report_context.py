"""The report's section "In context": multiples of the optimum, pairing by run index, the
sweep's entries, the table and the figure."""

from __future__ import annotations

import numpy as np
import pytest

from landmark_rl.domains import load_domain
from landmark_rl.report.context import context_table, figures, label, render_markdown
from landmark_rl.report.results import Results, RunSummary


def summary(algorithm: str, run: int, steps: float, greedy: float) -> RunSummary:
    return RunSummary(
        domain="four_rooms",
        algorithm=algorithm,
        run=run,
        mean_steps=steps,
        mean_return=0.0,
        steps=np.array([steps]),
        greedy_steps=greedy,
        greedy_success_rate=1.0,
    )


def results() -> Results:
    runs = []
    for r in range(6):
        runs.append(summary("sarsa_lambda", r, 100.0 + r, 40.0 + r))
        runs.append(summary("sarsa_state", r, 50.0 + r, 20.0 + r))  # half of Sarsa(λ)'s
        if r < 3:  # fewer runs: paired with Sarsa(λ)'s runs 0-2 only
            runs.append(summary("sarsa_lambda+lam+0.5", r, 200.0, 80.0))
    return Results(runs)


def test_entries_are_multiples_of_the_optimum_and_paired_by_run():
    (row,) = context_table(results(), load_domain)
    assert row["optimum_steps"] == pytest.approx(12.4)
    entries = {e["entry"]: e for e in row["entries"]}
    assert list(entries) == ["sarsa_state", "sarsa_lambda", "sarsa_lambda+lam+0.5"]
    state = entries["sarsa_state"]
    assert state["steps_x_optimum"]["mean"] == pytest.approx(52.5 / 12.4)
    assert state["greedy_x_optimum"]["mean"] == pytest.approx(22.5 / 12.4)
    assert state["steps_vs_sarsa_lambda"]["ratio"]["mean"] == pytest.approx(52.5 / 102.5)
    assert entries["sarsa_lambda"]["steps_vs_sarsa_lambda"] is None
    sweep = entries["sarsa_lambda+lam+0.5"]
    assert sweep["sweep"] == {"algorithm": "sarsa_lambda", "lam": 0.5}
    paired = sweep["steps_vs_sarsa_lambda"]
    assert paired["n"] == 3  # the run indices both have
    assert paired["ratio"]["mean"] == pytest.approx(200.0 / 101.0)


def test_a_spec_without_baselines_or_sweep_has_no_section():
    only_sarsa = Results([summary("sarsa_lambda", r, 100.0, 40.0) for r in range(3)])
    assert context_table(only_sarsa, load_domain) == []
    assert render_markdown([]) == []


def test_table_and_figure_are_written(tmp_path):
    rows = context_table(results(), load_domain)
    text = "\n".join(render_markdown(rows))
    assert "## In context" in text and "optimum 12.40 steps" in text
    assert "| Sarsa(λ), lam = 0.5 | 3 |" in text
    files = figures(rows, tmp_path)
    assert files == {
        "In context: 4 rooms": [
            f"{tmp_path.name}/in_context_four_rooms.png",
            f"{tmp_path.name}/in_context_four_rooms.svg",
        ]
    }
    assert (tmp_path / "in_context_four_rooms.png").stat().st_size > 0


def test_labels():
    assert label("sarsa_lambda+lam+0.95") == "Sarsa(λ), lam = 0.95"
    assert label("sarsa_window_3") == "Sarsa(λ), window k = 3"
