"""What drives the gain: Sarsa(λ) → λ = 1 → landmarks given → landmarks identified.

SarsaLandmark differs from Sarsa(λ) in two ways at once: λ = 1 between landmarks (eq. (5)) and the
landmarks that cut the traces. The ablation ``sarsa_landmark_none`` (SarsaLandmark with an empty
landmark set) has the first without the second, so the ladder of mean steps per episode

    Sarsa(λ)  →  no landmarks (λ = 1)  →  landmarks given  →  landmarks identified (MDD, DDCF)

separates the two effects. For each domain the report gives the rungs with their intervals, the
share of SarsaLandmark's gain over Sarsa(λ) already reached with λ = 1 alone, and a paired
comparison of each landmark variant with no landmarks (runs paired by index; difference and
ratio with paired bootstrap intervals, paired t p Holm-adjusted over the domain's three
comparisons, TOST equivalence): faster / slower / equivalent / inconclusive.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from landmark_rl.report.canvas import COLOURS, save, subplots
from landmark_rl.report.claim_rules import ALPHA
from landmark_rl.report.formats import algorithm_label, domain_label, interval, p_value
from landmark_rl.report.paper import PAPER_TABLE2
from landmark_rl.report.stats import EQUIVALENCE_MARGIN, holm, paired_comparison

if TYPE_CHECKING:
    from landmark_rl.report.results import Results

SARSA, NONE, LANDMARK, MDD, DDCF = (
    "sarsa_lambda",
    "sarsa_landmark_none",
    "sarsa_landmark",
    "sarsa_landmark_mdd",
    "sarsa_landmark_ddcf",
)
#: The rungs of the ladder, in order.
LADDER = (SARSA, NONE, LANDMARK, MDD, DDCF)
RUNG_LABELS = {
    SARSA: "Sarsa(λ)",
    NONE: "λ = 1, no landmarks",
    LANDMARK: "landmarks given",
    MDD: "identified (MDD)",
    DDCF: "identified (DDCF)",
}


def _versus_none(
    results: Results, domain: str, algorithm: str, margin: float = EQUIVALENCE_MARGIN
) -> dict[str, Any] | None:
    if not results.runs(domain, algorithm) or not results.runs(domain, NONE):
        return None
    x, y = results.paired(domain, algorithm, NONE)
    if not len(x):
        return None
    comparison = paired_comparison(x, y, margin=margin)
    return {
        "algorithm": algorithm,
        "mean": comparison.treatment_mean,
        "mean_no_landmarks": comparison.reference_mean,
        "difference": comparison.difference.mean,
        "comparison": comparison.to_json(),
        "p_value_two_sided": None if math.isnan(comparison.p_value) else comparison.p_value,
        "p_equivalence": comparison.tost.p_equivalence,
        "n": comparison.n,
    }


def _outcomes(tests: list[dict[str, Any]]) -> None:
    """Holm-adjust a domain's comparisons with no landmarks and name each outcome, in place."""
    adjusted = holm([math.nan if t["p_value_two_sided"] is None else t["p_value_two_sided"]
                     for t in tests])  # fmt: skip
    adjusted_eq = holm([t["p_equivalence"] for t in tests])
    for test, p, p_eq in zip(tests, adjusted, adjusted_eq, strict=True):
        test["p_value_adjusted"] = None if math.isnan(p) else p
        test["p_equivalence_adjusted"] = None if math.isnan(p_eq) else p_eq
        if math.isfinite(p_eq) and p_eq < ALPHA:
            test["outcome"] = "equivalent"
        elif math.isfinite(p) and p < ALPHA:
            test["outcome"] = "faster" if test["difference"] < 0 else "slower"
        elif not math.isfinite(p):
            test["outcome"] = "not measured"
        else:
            test["outcome"] = "inconclusive"


def _mean(steps: dict[str, dict[str, Any]], algorithm: str) -> float | None:
    """The mean of one rung's interval (``None`` when the rung or its mean is missing)."""
    mean = steps.get(algorithm, {}).get("mean")
    return None if mean is None else float(mean)


def gain_table(results: Results) -> list[dict[str, Any]]:
    """One row per domain that has the ablation's runs: the ladder, the λ = 1 share, the tests.

    ``lambda_one_share`` = (Sarsa(λ) − no landmarks) / (Sarsa(λ) − SarsaLandmark) in mean steps:
    the part of the gain of given landmarks that λ = 1 alone already brings (above 1: λ = 1 alone
    does better than the landmarks; None when SarsaLandmark does not beat Sarsa(λ)).
    """
    rows = []
    for domain in results.domains:
        if not results.runs(domain, NONE):
            continue
        steps = {
            algorithm: results.interval(domain, algorithm, "mean_steps").to_dict()
            for algorithm in LADDER
            if results.runs(domain, algorithm)
        }
        tests = [
            c
            for c in (_versus_none(results, domain, a) for a in (LANDMARK, MDD, DDCF))
            if c is not None
        ]
        _outcomes(tests)
        share = None
        sarsa, none, landmark = (_mean(steps, a) for a in (SARSA, NONE, LANDMARK))
        if sarsa is not None and none is not None and landmark is not None and sarsa - landmark > 0:
            share = (sarsa - none) / (sarsa - landmark)
        rows.append(
            {
                "domain": domain,
                "steps": steps,
                "lambda_one_share": share,
                "versus_no_landmarks": tests,
            }
        )
    return rows


def render_markdown(rows: list[dict[str, Any]], interval_note: str) -> list[str]:
    """The section "What drives the gain" (empty when no domain has the ablation's runs)."""
    if not rows:
        return []
    lines = [
        "",
        "## What drives the gain",
        "",
        "SarsaLandmark differs from Sarsa(λ) twice: λ = 1 between landmarks, and the landmarks "
        "that cut the traces. The ablation *SarsaLandmark with no landmarks* (not in the paper) "
        "has the first without the second. Mean steps per episode along the ladder Sarsa(λ) → "
        "λ = 1 → landmarks given → landmarks identified; "
        f"intervals: {interval_note}. *Share from λ = 1* = (Sarsa(λ) − no landmarks) / "
        "(Sarsa(λ) − SarsaLandmark). The last three columns compare each landmark variant with "
        "no landmarks, runs paired by index: difference in mean steps [paired bootstrap "
        "interval], ratio of means [interval], two-sided paired t p and its Holm-adjusted value "
        "(over the row's three comparisons); *equivalent* when TOST at ±5% of the no-landmarks "
        f"mean holds, faster/slower when the adjusted p < {ALPHA}, else inconclusive.",
        "",
        "| domain | "
        + " | ".join(RUNG_LABELS[a] for a in LADDER)
        + " | share from λ = 1 | given vs none | MDD vs none | DDCF vs none |",
        "|---|" + "---:|" * len(LADDER) + "---:|---|---|---|",
    ]
    for row in rows:
        versus = {c["algorithm"]: c for c in row["versus_no_landmarks"]}
        share = row["lambda_one_share"]
        cells = [interval(row["steps"].get(a), 1) for a in LADDER]
        tests = []
        for algorithm in (LANDMARK, MDD, DDCF):
            c = versus.get(algorithm)
            if c is None:
                tests.append("–")
                continue
            # A report.json written before paired comparisons has no "comparison".
            comparison = c.get("comparison") or {"difference": {}, "ratio": {}}
            diff = comparison["difference"]
            ratio = comparison["ratio"]
            bounds = (
                f" [{diff['ci_low']:+.1f}, {diff['ci_high']:+.1f}]"
                if diff.get("ci_low") is not None
                else ""
            )
            ratio_text = interval(ratio, 2)
            p_raw = p_value(c["p_value_two_sided"], equals=False)
            p_holm = p_value(c.get("p_value_adjusted"), equals=False)
            tests.append(
                f"{c['difference']:+.1f}{bounds}, ×{ratio_text} (p {p_raw}, Holm {p_holm}): "
                f"{c['outcome']}"
            )
        lines.append(
            f"| {domain_label(row['domain'])} | "
            + " | ".join(cells)
            + f" | {'–' if share is None else f'{share:.2f}'} | "
            + " | ".join(tests)
            + " |"
        )
    return lines


def figure(rows: list[dict[str, Any]], directory: Path) -> list[str]:
    """One panel per domain: the ladder's mean steps with their intervals, the paper's beside."""

    n = len(rows)
    fig, axes = subplots(1, n, figsize=(3.0 * n + 1, 4.2), squeeze=False)
    for ax, row in zip(axes[0], rows, strict=True):
        x = np.arange(len(LADDER))
        for i, algorithm in enumerate(LADDER):
            d = row["steps"].get(algorithm)
            if not d or d.get("mean") is None:
                continue
            mean = d["mean"]
            low = mean if d.get("ci_low") is None else d["ci_low"]
            high = mean if d.get("ci_high") is None else d["ci_high"]
            ax.bar(
                i,
                mean,
                0.7,
                yerr=[[mean - low], [high - mean]],
                capsize=3,
                color=COLOURS.get(algorithm),
                label=algorithm_label(algorithm),
            )
            paper = PAPER_TABLE2.get(row["domain"], {}).get(algorithm)
            if paper is not None:
                ax.plot(i, paper[0], marker="_", markersize=18, color="black", mew=2)
        ax.set_xticks(x, [RUNG_LABELS[a] for a in LADDER], rotation=35, ha="right", fontsize=8)
        ax.set_ylim(bottom=0)
        ax.set_title(domain_label(row["domain"]), fontsize=10)
    axes[0][0].set_ylabel("mean steps per episode")
    fig.suptitle(
        "What drives the gain: mean steps per episode (bars: ours with 95% bootstrap intervals; "
        "black ticks: the paper's Table 2)",
        fontsize=10,
    )
    fig.tight_layout()
    return save(fig, directory, "what_drives_the_gain")
