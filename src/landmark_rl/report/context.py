"""In context: every entry's steps beside the fully observable optimum and the baselines.

Per domain, one table and one figure. The optimum is the expected steps of the min-steps policy
of the fully observable MDP from the start distribution (:func:`landmark_rl.baselines.
optimal_steps`). Each entry gives two numbers per run: the mean steps per episode *during
learning* (``steps``) and the mean steps of its final policy run greedily afterwards (the
``greedy_steps`` stored with each run, :meth:`landmark_rl.agents.LearningResult.evaluate`; an
episode that never reaches the goal counts the step cap). Both are given with their bootstrap
intervals, as multiples of the optimum, and paired with Sarsa(λ) run by run (the ratio of the
means over the run indices both have, with its paired bootstrap interval,
:func:`landmark_rl.report.stats.paired_comparison`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from landmark_rl.baselines import optimal_steps
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import SWEEP_MARK, parse_sweep_entry
from landmark_rl.report.canvas import COLOURS, legend_outside, save, style, subplots
from landmark_rl.report.formats import algorithm_label, domain_label, interval, number
from landmark_rl.report.stats import paired_comparison

if TYPE_CHECKING:
    from landmark_rl.model import FinitePOMDP
    from landmark_rl.report.results import Results

REFERENCE = "sarsa_lambda"
#: The order of the table: what knowing more buys first, then the learners on observations.
ORDER = (
    "qmdp",
    "sarsa_state",
    "sarsa_window",
    "sarsa_window_3",
    "sarsa_lambda",
    "sarsa_landmark_none",
    "sarsa_landmark",
    "sarsa_landmark_mdd",
    "sarsa_landmark_ddcf",
    "sarsa_landmark_mdd_improved",
    "sarsa_landmark_ddcf_improved",
)
#: Entries drawn as horizontal lines (they have no λ) and as marks at the right edge.
LINES = ("qmdp", "sarsa_state", "sarsa_window", "sarsa_window_3")
MARKS = ORDER[5:]
QUANTITIES = {"steps": "mean_steps", "greedy": "greedy_steps"}


def label(entry: str) -> str:
    """A table label: the registry's, or ``Sarsa(λ), lam = 0.5`` for a sweep entry."""
    sweep = parse_sweep_entry(entry)
    if sweep is not None:
        algorithm, setting = sweep
        ((key, value),) = setting.items()
        return f"{algorithm_label(algorithm)}, {key} = {value}"
    return algorithm_label(entry)


def _entries(results: Results, domain: str) -> list[str]:
    present = [a for a in results.algorithms if results.runs(domain, a)]
    sweeps = [a for a in present if SWEEP_MARK in a]
    return (
        [a for a in ORDER if a in present]
        + sweeps
        + [a for a in present if a not in ORDER and a not in sweeps]
    )


def _paired(results: Results, domain: str, entry: str, attr: str) -> dict[str, Any] | None:
    """The paired ratio entry / Sarsa(λ) over the run indices both have."""
    if entry == REFERENCE or not results.runs(domain, REFERENCE):
        return None
    mine, ref = results.paired(domain, entry, REFERENCE, attr)
    if not len(mine):
        return None
    comparison = paired_comparison(mine, ref)
    return {
        "n": comparison.n,
        "ratio": comparison.ratio.to_dict(),
        "difference": comparison.difference.to_dict(),
        "p_value": None if math.isnan(comparison.p_value) else comparison.p_value,
    }


def _optimum(model: FinitePOMDP) -> float | None:
    try:
        steps = optimal_steps(model).steps
    except LandmarkRLError:
        return None
    return steps if math.isfinite(steps) else None


def _scaled(cell: dict[str, Any], optimum: float | None) -> dict[str, Any]:
    if optimum is None:
        return {}
    return {
        k: (None if cell.get(k) is None else float(cell[k]) / optimum)
        for k in ("mean", "ci_low", "ci_high")
    }


def context_table(results: Results, model_of: Callable[[str], FinitePOMDP]) -> list[dict[str, Any]]:
    """One row per domain that has any baseline or sweep run: the optimum and every entry's
    learning and greedy steps (intervals, multiples of the optimum, paired ratio to Sarsa(λ)).

    ``model_of(domain)`` is the model the runs used (the report passes
    :func:`~landmark_rl.experiments.store.stored_domain`, which refuses a changed domain).
    """
    rows = []
    for domain in results.domains:
        entries = _entries(results, domain)
        if not any(a in LINES or SWEEP_MARK in a for a in entries):
            continue
        optimum = _optimum(model_of(domain))
        table = []
        for entry in entries:
            row: dict[str, Any] = {"entry": entry, "label": label(entry)}
            sweep = parse_sweep_entry(entry)
            if sweep is not None:
                row["sweep"] = {"algorithm": sweep[0], **sweep[1]}
            for key, attr in QUANTITIES.items():
                cell = results.interval(domain, entry, attr).to_dict()
                row[key] = cell
                row[f"{key}_x_optimum"] = _scaled(cell, optimum)
                row[f"{key}_vs_sarsa_lambda"] = _paired(results, domain, entry, attr)
            row["greedy_success_rate"] = results.interval(
                domain, entry, "greedy_success_rate"
            ).to_dict()
            table.append(row)
        rows.append({"domain": domain, "optimum_steps": optimum, "entries": table})
    return rows


def _ratio(d: dict[str, Any] | None) -> str:
    return "–" if not d else interval(d.get("ratio"), 2)


def render_markdown(rows: list[dict[str, Any]], seeding: str = "common") -> list[str]:
    """The section "In context" (empty when no domain has baseline or sweep runs); ``seeding``:
    the store's design, which says whether paired runs share their random numbers."""
    if not rows:
        return []
    streams = "common random numbers" if seeding == "common" else "independent streams per entry"
    lines = [
        "",
        "## In context",
        "",
        "*Optimum*: expected steps of the min-steps policy of the fully observable MDP from the "
        "start distribution (value iteration). *Learning*: mean steps per episode over all "
        "episodes of a run; *greedy*: the run's final policy run with ε = 0 for the stored "
        "evaluation episodes (an episode that never reaches the goal counts the step cap). "
        "Means over runs with 95% bootstrap intervals; *× opt.*: the same as a multiple of the "
        "optimum; */ Sarsa(λ)*: ratio of the means paired run by run with Sarsa(λ) (same run "
        f"indices, {streams}), paired bootstrap interval. QMDP tracks the exact "
        "belief with the known model and acts on the MDP's Q*; Sarsa(λ) on the true state is "
        "the fully observable learner; the window entries key Sarsa(λ) on the last k "
        "observations and actions; the λ sweep varies Sarsa(λ)'s λ (fewer runs, see n).",
    ]
    for row in rows:
        domain = domain_label(row["domain"])
        lines += [
            "",
            f"### {domain}: optimum {number(row['optimum_steps'], 2)} steps",
            "",
            "| entry | n | learning | × opt. | / Sarsa(λ) | greedy | × opt. | / Sarsa(λ) | "
            "greedy success |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for e in row["entries"]:
            lines.append(
                f"| {e['label']} | {e['steps'].get('n', '–')} | {interval(e['steps'], 1)} | "
                f"{interval(e['steps_x_optimum'], 2)} | {_ratio(e['steps_vs_sarsa_lambda'])} | "
                f"{interval(e['greedy'], 1)} | {interval(e['greedy_x_optimum'], 2)} | "
                f"{_ratio(e['greedy_vs_sarsa_lambda'])} | {interval(e['greedy_success_rate'], 2)} |"
            )
    return lines


def figures(rows: list[dict[str, Any]], directory: Path) -> dict[str, list[str]]:
    """One figure per domain: steps (× optimum, log axis) against λ for the sweep, with the
    baselines as horizontal lines and the SarsaLandmark entries as marks at the right."""
    out: dict[str, list[str]] = {}
    for row in rows:
        optimum = row["optimum_steps"]
        if optimum is None:
            continue
        fig, axes = subplots(1, 2, figsize=(10.0, 4.2), squeeze=False)
        for ax, key, title in zip(
            axes[0], ("steps", "greedy"), ("during learning", "greedy, after learning"), strict=True
        ):
            _panel(ax, row, key, optimum)
            ax.set_title(title, fontsize=10)
        axes[0][0].set_ylabel("mean steps per episode ÷ optimum")
        legend_outside(axes[0][1], fontsize=7)
        name = domain_label(row["domain"])
        fig.suptitle(f"In context: {name} (optimum {optimum:.2f} steps)", fontsize=10)
        fig.tight_layout()
        out[f"In context: {name}"] = save(fig, directory, f"in_context_{row['domain']}")
    return out


def _panel(ax: Any, row: dict[str, Any], key: str, optimum: float) -> None:
    sweep = sorted(
        (e for e in row["entries"] if e.get("sweep", {}).get("lam") is not None),
        key=lambda e: e["sweep"]["lam"],
    )
    scaled = f"{key}_x_optimum"
    if sweep:
        lam = np.array([e["sweep"]["lam"] for e in sweep])
        mean = np.array([e[scaled].get("mean") or np.nan for e in sweep], dtype=float)
        low = np.array([e[scaled].get("ci_low") or np.nan for e in sweep], dtype=float)
        high = np.array([e[scaled].get("ci_high") or np.nan for e in sweep], dtype=float)
        ax.plot(lam, mean, "o-", color=COLOURS["sarsa_lambda"], label="Sarsa(λ), λ sweep")
        ax.fill_between(lam, low, high, color=COLOURS["sarsa_lambda"], alpha=0.2)
    for e in row["entries"]:
        value = e[scaled].get("mean")
        if value is None:
            continue
        if e["entry"] in LINES:
            ax.axhline(value, lw=1.2, label=e["label"], **style(e["entry"]).kwargs())
        elif e["entry"] in MARKS or e["entry"] == REFERENCE:
            x = 0.9 if e["entry"] == REFERENCE else 1.02 + 0.015 * MARKS.index(e["entry"])
            ax.plot(x, value, "D", color=COLOURS.get(e["entry"], "#444444"), label=e["label"])
    ax.axhline(1.0, color="green", lw=1, label="optimum")
    ax.set_yscale("log")
    ax.set_xlabel("λ")
