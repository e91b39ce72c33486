"""The report section "Beyond trace cutting" on hand-made paired runs."""

from __future__ import annotations

import numpy as np

from landmark_rl.report.beyond import beyond_table, render_markdown
from landmark_rl.report.results import Results, RunSummary


def _runs(domain, algorithm, values):
    return [
        RunSummary(domain, algorithm, run, float(v), 0.0, np.zeros(1))
        for run, v in enumerate(values)
    ]


def test_verdicts_follow_the_holm_adjusted_paired_test():
    rs = np.random.default_rng(0)
    base = 100 + rs.normal(0, 5, size=12)
    summaries = (
        _runs("four_rooms", "sarsa_landmark_none", base)
        + _runs("four_rooms", "sarsa_landmark", base + rs.normal(0, 0.5, size=12))
        + _runs("four_rooms", "sarsa_landmark_memory", base * 0.5 + rs.normal(0, 0.5, size=12))
        + _runs("four_rooms", "q_lambda", base * 2.0)
    )
    rows = beyond_table(Results(summaries))
    verdict = {(r["entry"], r["reference"]): r["verdict"] for r in rows}
    assert verdict[("sarsa_landmark_memory", "sarsa_landmark_none")] == "faster"
    assert verdict[("q_lambda", "sarsa_landmark")] == "slower"
    assert all(r["p_holm"] >= r["p_value"] for r in rows)
    assert ("sarsa_landmark", "sarsa_landmark_none") not in verdict  # not a new entry
    text = "\n".join(render_markdown(rows))
    assert "## Beyond trace cutting" in text and "faster than" in text and "slower than" in text


def test_no_new_entry_no_section():
    summaries = _runs("four_rooms", "sarsa_landmark_none", [1.0, 2.0, 3.0])
    assert render_markdown(beyond_table(Results(summaries))) == []
