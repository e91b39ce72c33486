"""The numbers README.md, docs/semantics.md and docs/decisions.md#fifth-evaluation-set quote from
the fifth evaluation set's single run are those its committed per-map output gives
(docs/holdout/evaluation5.json), summarised by the benchmark that wrote it; likewise the history
preset's fourth-set numbers (docs/holdout/evaluation4.json)."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

import discovery_presets  # noqa: E402

ROWS = json.loads((ROOT / "docs" / "holdout" / "evaluation5.json").read_text(encoding="utf-8"))


def _text(path: str) -> str:
    """The file's text (``path`` may name an anchor) with line breaks and emphasis taken out."""
    text = (ROOT / path.split("#")[0]).read_text(encoding="utf-8")
    return " ".join(text.split()).replace("*", "")


def _true_set_significance() -> tuple[int, int]:
    """Maps where the true set is significantly slower / faster than none (paired t, α 0.05)."""
    slower = faster = 0
    for row in ROWS:
        true = np.asarray(row["steps"]["sarsa_landmark"])
        none = np.asarray(row["steps"]["sarsa_landmark_none"])
        t, p = stats.ttest_rel(true, none)
        slower += bool(p < 0.05 and t > 0)
        faster += bool(p < 0.05 and t < 0)
    return slower, faster


def test_the_run_is_the_whole_fifth_set_with_ten_seeds():
    from landmark_rl.domains import generator

    assert [tuple(r["map"].split("/")) for r in ROWS] == [
        (kind, str(seed)) for kind, seed in generator.EVALUATION_SET_5
    ]
    assert all(len(v) == 10 for r in ROWS for v in r["steps"].values())


@pytest.mark.parametrize(
    "path", ["README.md", "docs/semantics.md", "docs/decisions.md#fifth-evaluation-set"]
)
def test_quoted_fifth_set_numbers_are_the_committed_run(path):
    true = discovery_presets.summarise(ROWS, "sarsa_landmark")
    improved = discovery_presets.summarise(ROWS, "ddcf/improved")
    history = discovery_presets.summarise(ROWS, "ddcf/history")
    text = _text(path)
    true_share = f"{100 * true['no_slower']:.0f} %"
    assert re.search(rf"no slower than none on (only )?{true_share[:-2]} ?%", text), true_share
    if path == "README.md":
        slower, faster = _true_set_significance()
        assert f"significantly slower on {slower}, faster on {faster}" in text
        quoted = (
            f"precision {improved['precision']:.2f} and recall {improved['recall']:.2f} and is no "
            f"slower on {100 * improved['no_slower']:.0f} %; history has recall "
            f"{history['recall']:.2f} at precision {history['precision']:.2f} and is no slower on "
            f"{100 * history['no_slower']:.0f} %"
        )
    elif path == "docs/semantics.md":
        quoted = (
            f"precision {improved['precision']:.2f}, recall {improved['recall']:.2f}, steps "
            f"{improved['true_ratio']:.2f} × those with the true landmarks and is no slower than "
            f"none on {100 * improved['no_slower']:.0f}%; history has recall "
            f"{history['recall']:.2f} at precision {history['precision']:.2f} and is no slower on "
            f"{100 * history['no_slower']:.0f}%"
        )
    else:
        quoted = (
            f"improved DDCF precision {improved['precision']:.3f}, recall "
            f"{improved['recall']:.3f}, steps {improved['true_ratio']:.3f} × true, no slower "
            f"{100 * improved['no_slower']:.0f} %; history {history['precision']:.3f} / "
            f"{history['recall']:.3f} / {history['true_ratio']:.3f} / "
            f"{100 * history['no_slower']:.0f} %"
        )
    assert quoted in text


def test_the_history_preset_numbers_quoted_are_the_fourth_sets_run():
    rows = json.loads((ROOT / "docs" / "holdout" / "evaluation4.json").read_text(encoding="utf-8"))
    history = discovery_presets.summarise(rows, "ddcf/history")
    true = discovery_presets.summarise(rows, "sarsa_landmark")
    readme = _text("README.md")
    assert (
        f"recall {history['recall']:.2f}, precision {history['precision']:.2f}) but costs steps "
        f"({history['true_ratio']:.3f} × the true landmarks', no slower than none on "
        f"{100 * history['no_slower']:.0f} % of the maps)"
    ) in readme
    decisions = _text("docs/decisions.md#history-preset")
    assert (
        f"DDCF precision {history['precision']:.2f}, recall {history['recall']:.2f}, steps "
        f"{history['true_ratio']:.3f} × true, no slower {100 * history['no_slower']:.0f} % "
        f"(true set {100 * true['no_slower']:.0f} %)"
    ) in decisions
