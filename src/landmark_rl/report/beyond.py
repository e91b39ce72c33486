"""Beyond trace cutting: each new learner against those it builds on, paired, Holm-adjusted.

Per domain, every new entry present (:data:`NEW_ENTRIES`) is compared run by run with each
reference present (:data:`REFERENCES`: Sarsa(λ), SarsaLandmark given / none / automatic, the
best memory baseline) on the mean steps per episode: the paired ratio of the means with its
bootstrap interval and a paired t-test (:func:`landmark_rl.report.stats.paired_comparison`).
The p-values of the whole section are Holm-adjusted together (:func:`~landmark_rl.report.stats.
holm`); a comparison is *faster* or *slower* when its adjusted p is below ``ALPHA``, else *no
difference shown*. The section says plainly, per new entry, where it helps and where it does not.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from landmark_rl.report.claim_rules import ALPHA
from landmark_rl.report.formats import algorithm_label, domain_label, interval
from landmark_rl.report.stats import holm, paired_comparison

if TYPE_CHECKING:
    from landmark_rl.report.results import Results

#: The learners beyond trace cutting, in the order the section lists them.
NEW_ENTRIES = (
    "q_lambda",
    "q_landmark",
    "q_landmark_mdd",
    "q_landmark_ddcf",
    "q_landmark_mdd_improved",
    "q_landmark_ddcf_improved",
    "sarsa_landmark_memory",
    "sarsa_landmark_memory_mdd",
    "sarsa_landmark_memory_ddcf",
    "sarsa_landmark_memory_mdd_improved",
    "sarsa_landmark_memory_ddcf_improved",
    "sarsa_landmark_shaped",
    "sarsa_landmark_memory_shaped",
)
#: What each is compared with (those present); the automatic SarsaLandmark is DDCF (improved)
#: where it ran, else DDCF (paper); the memory baseline the window k = 2 of observations.
REFERENCES = (
    "sarsa_lambda",
    "sarsa_landmark",
    "sarsa_landmark_none",
    "sarsa_landmark_ddcf_improved",
    "sarsa_window",
)


def beyond_table(results: Results) -> list[dict[str, Any]]:
    """One row per (domain, new entry, reference) with both present; Holm over all rows."""
    rows: list[dict[str, Any]] = []
    for domain in results.domains:
        for entry in NEW_ENTRIES:
            if not results.runs(domain, entry):
                continue
            for ref in REFERENCES:
                mine, theirs = results.paired(domain, entry, ref)
                if len(mine) < 2:
                    continue
                c = paired_comparison(mine, theirs)
                rows.append(
                    {
                        "domain": domain,
                        "entry": entry,
                        "reference": ref,
                        "n": c.n,
                        "entry_mean": c.treatment_mean,
                        "reference_mean": c.reference_mean,
                        "ratio": c.ratio.to_dict(),
                        "p_value": c.p_value,
                    }
                )
    adjusted = holm([r["p_value"] for r in rows])
    for row, p in zip(rows, adjusted, strict=True):
        row["p_holm"] = None if math.isnan(p) else p
        row["p_value"] = None if math.isnan(row["p_value"]) else row["p_value"]
        if row["p_holm"] is None or row["p_holm"] >= ALPHA:
            row["verdict"] = "no difference shown"
        else:
            row["verdict"] = "faster" if row["entry_mean"] < row["reference_mean"] else "slower"
    return rows


def _ratio_text(row: dict[str, Any]) -> str:
    mark = {"faster": " ✓", "slower": " ✗"}.get(row["verdict"], "")
    return interval(row["ratio"], 2, bracket=True) + mark


def render_markdown(rows: list[dict[str, Any]]) -> list[str]:
    """The section "Beyond trace cutting" (empty when no new entry ran)."""
    if not rows:
        return []
    refs = [r for r in REFERENCES if any(row["reference"] == r for row in rows)]
    lines = [
        "",
        "## Beyond trace cutting",
        "",
        "The paper's future work, built (docs/semantics.md#beyond-trace-cutting): Watkins's Q(λ) "
        "with and without the landmark rule, the landmark memory (table key: observation and "
        "last landmark of the episode) and landmark-order shaping. Each cell: mean steps per "
        "episode of the row's entry / the column's, ratio of the means paired run by run (common "
        "random numbers) with its 95% paired bootstrap interval; ✓ faster, ✗ slower (paired t, "
        f"Holm-adjusted over the whole section, α = {ALPHA}); no mark: no difference shown.",
    ]
    for domain in dict.fromkeys(row["domain"] for row in rows):
        cells = {(r["entry"], r["reference"]): r for r in rows if r["domain"] == domain}
        entries = [e for e in NEW_ENTRIES if any(k[0] == e for k in cells)]
        lines += [
            "",
            f"### {domain_label(domain)}",
            "",
            "| entry | n | " + " | ".join(f"/ {algorithm_label(r)}" for r in refs) + " |",
            "|---|---:|" + "---:|" * len(refs),
        ]
        for e in entries:
            n = max(cells[(e, r)]["n"] for r in refs if (e, r) in cells)
            row_cells = [_ratio_text(cells[(e, r)]) if (e, r) in cells else "–" for r in refs]
            lines.append(f"| {algorithm_label(e)} | {n} | " + " | ".join(row_cells) + " |")
    lines += ["", "Where each new entry helps and where it does not:", ""]
    for e in NEW_ENTRIES:
        mine = [r for r in rows if r["entry"] == e]
        if not mine:
            continue
        parts = []
        for verdict in ("faster", "slower"):
            by_ref: dict[str, list[str]] = {}
            for r in mine:
                if r["verdict"] == verdict:
                    by_ref.setdefault(r["reference"], []).append(domain_label(r["domain"]))
            for ref, domains in by_ref.items():
                parts.append(f"{verdict} than {algorithm_label(ref)} on {', '.join(domains)}")
        rest = sum(r["verdict"] == "no difference shown" for r in mine)
        if not parts:
            parts.append(f"no difference shown in any of its {len(mine)} comparisons")
        elif rest:
            parts.append(f"no difference shown in the other {rest} of {len(mine)}")
        lines.append(f"- **{algorithm_label(e)}**: " + "; ".join(parts) + ".")
    return lines
