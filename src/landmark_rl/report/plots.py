"""Figures of the report (PNG and SVG): Figures 4 and 5, learning curves, the domains."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from landmark_rl import figures as domain_plots
from landmark_rl.experiments.store import stored_domain
from landmark_rl.files import check_inside
from landmark_rl.report.ablation import figure as gain_figure
from landmark_rl.report.canvas import (
    FORMATS,
    LOG_RATIO,
    STYLES,
    legend_outside,
    save,
    style,
    subplots,
)
from landmark_rl.report.context import SWEEP_MARK
from landmark_rl.report.context import figures as context_figures
from landmark_rl.report.diagnostics import figure4_cpu_pass, timeline_figures
from landmark_rl.report.formats import method_label
from landmark_rl.report.paper import ALGORITHM_LABELS, DOMAIN_LABELS
from landmark_rl.report.stats import positive_curve_band, smooth

if TYPE_CHECKING:
    from landmark_rl.report.results import Results

#: Learning curves are smoothed with a trailing window of this fraction of the episodes.
SMOOTHING_FRACTION = 0.02


def write_figures(
    results: Results, content: dict[str, Any], directory: Path, spec_dir: Path
) -> dict[str, list[str]]:
    """Write every figure of the runs of ``spec_dir``; returns name → files relative to the
    report directory."""
    figures: dict[str, list[str]] = {}
    rows = content.get("identification", [])
    if rows:
        figures["Figure 4: identification CPU time"] = figure4_cpu_pass(
            content, directory
        ) or figure4(rows, directory)
        figures["Figure 5: precision and recall"] = figure5(rows, directory)
    gain = content.get("what_drives_the_gain", [])
    if gain:
        figures["What drives the gain"] = gain_figure(gain, directory)

    figures.update(timeline_figures(content, directory))
    figures.update(context_figures(content.get("in_context", []), directory))
    for domain in results.domains:
        max_steps = content.get("spec", {}).get("learning", {}).get("max_steps")
        files = learning_curves(results, domain, directory, max_steps=max_steps)
        if files:
            figures[f"Learning curves: {DOMAIN_LABELS.get(domain, domain)}"] = files
    figures.update(
        domain_figures(
            spec_dir, results.domains or content.get("spec", {}).get("domains", []), directory
        )
    )
    return figures


def _bars(
    ax: Any, rows: list[dict[str, Any]], key: str, legend: bool = True
) -> tuple[list[str], list[float]]:
    """Bars of ``key`` per domain: MDD, DDCF, then every plug-in entry of ``rows`` (the
    identification table's), each entry that has a value of ``key``."""
    domains = list(dict.fromkeys(r["domain"] for r in rows))
    x = np.arange(len(domains))
    order = ("sarsa_landmark_mdd", "sarsa_landmark_ddcf", *(r["algorithm"] for r in rows))
    entries = [
        a
        for a in dict.fromkeys(order)
        # not run, or without a value (a plug-in's CPU time): no bars, no legend entry
        if any(r["algorithm"] == a and _finite_mean(r.get(key)) for r in rows)
    ]
    width = 0.76 / max(len(entries), 1)
    values = []
    for i, algorithm in enumerate(entries):
        offset = (i - (len(entries) - 1) / 2) * width
        by_domain = {r["domain"]: r[key] for r in rows if r["algorithm"] == algorithm}
        m, err = _means_and_errors([by_domain.get(d, {}) for d in domains])
        values += [v for v in m if math.isfinite(v)]
        # A plug-in's colour may be a built-in's (its style differs by line style, which bars
        # do not show): its bars are hatched, so no two entries look alike.
        hatch = None if algorithm in STYLES else "//"
        ax.bar(
            x + offset,
            m,
            width,
            yerr=err,
            capsize=3,
            label=method_label(algorithm),
            color=style(algorithm).color,
            hatch=hatch,
            edgecolor="white" if hatch else None,
        )
    ax.set_xticks(x, [DOMAIN_LABELS.get(d, d) for d in domains], rotation=20, ha="right")
    if legend:
        legend_outside(ax)
    return domains, values


def _finite_mean(cell: dict[str, Any] | None) -> bool:
    mean = (cell or {}).get("mean")
    return mean is not None and math.isfinite(mean)


def _means_and_errors(cells: list[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
    """Means and (2, n) asymmetric error bars from interval dicts (ci_low/ci_high; 0 if none)."""
    m = np.array([np.nan if c.get("mean") is None else c["mean"] for c in cells], dtype=float)
    low = np.array([c.get("ci_low") if c.get("ci_low") is not None else np.nan for c in cells])
    high = np.array([c.get("ci_high") if c.get("ci_high") is not None else np.nan for c in cells])
    below = np.where(np.isfinite(low), m - low.astype(float), 0.0)
    above = np.where(np.isfinite(high), high.astype(float) - m, 0.0)
    return m, np.nan_to_num(np.vstack([np.maximum(below, 0), np.maximum(above, 0)]))


def figure4(rows: list[dict[str, Any]], directory: Path) -> list[str]:
    """Mean identification CPU time per domain, MDD beside DDCF (log axis when spread is wide)."""
    fig, ax = subplots(figsize=(7, 4))
    _, values = _bars(ax, rows, "identification_cpu_seconds")
    positive = [v for v in values if v > 0]
    if positive and max(positive) / min(positive) > LOG_RATIO:
        ax.set_yscale("log")
    ax.set_ylabel("identification CPU time per run (s)")
    ax.set_title("Figure 4: CPU time of landmark identification (mean, 95% bootstrap CI)")
    return save(fig, directory, "figure4_cpu_time")


def figure5(rows: list[dict[str, Any]], directory: Path) -> list[str]:
    """Precision (a) and recall (b) per domain, MDD beside DDCF (and plug-ins that identify
    landmarks), with 95% CIs."""
    fig, axes = subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, key, title in (
        (axes[0], "precision", "(a) precision"),
        (axes[1], "recall", "(b) recall"),
    ):
        _bars(ax, rows, key, legend=ax is axes[1])
        ax.set_ylim(0, 1.05)
        ax.set_title(title)
    fig.suptitle("Figure 5: landmark identification quality (mean, 95% bootstrap CI)")
    return save(fig, directory, "figure5_precision_recall")


def learning_curves(
    results: Results, domain: str, directory: Path, max_steps: float | None = None
) -> list[str]:
    """Smoothed steps per episode with pointwise 95% bands over runs, every algorithm.

    Line: the geometric mean over runs of each run's moving average; band: the 95% t band of the
    mean log (:func:`~landmark_rl.report.stats.positive_curve_band`), positive by construction
    and clipped to [1, max_steps] steps, so it never leaves the log axis; the axis limits
    enclose every band.
    """
    fig, ax = subplots(figsize=(7, 4))
    drawn = False
    lowest, highest = math.inf, 0.0
    for algorithm in results.algorithms:
        runs = results.runs(domain, algorithm)
        if not runs or SWEEP_MARK in algorithm:  # the sweep is drawn in "In context"
            continue
        length = min(len(r.steps) for r in runs)
        if length == 0:
            continue
        window = max(1, round(length * SMOOTHING_FRACTION))
        curves = np.stack([smooth(r.steps[:length], window) for r in runs])
        ceiling = math.inf if max_steps is None else float(max_steps)
        mean, low, high = positive_curve_band(curves, floor=1.0, ceiling=ceiling)
        episodes = np.arange(1, length + 1)
        drawn_as = style(algorithm)
        label = f"{ALGORITHM_LABELS.get(algorithm, algorithm)} (n={len(runs)})"
        ax.plot(episodes, mean, label=label, linewidth=1.4, **drawn_as.kwargs())
        ax.fill_between(episodes, low, high, color=drawn_as.color, alpha=0.15, linewidth=0)
        lowest = min(lowest, float(low.min()))
        highest = max(highest, float(high.max()))
        drawn = True
    if not drawn:
        return []
    ax.set_yscale("log")
    ax.set_ylim(*curve_limits(lowest, highest))
    ax.set_xlabel("episode")
    ax.set_ylabel(f"steps per episode (moving average, {SMOOTHING_FRACTION:.0%} of the episodes)")
    ax.set_title(f"Learning curves: {DOMAIN_LABELS.get(domain, domain)} (geometric mean, 95% band)")
    legend_outside(ax)
    return save(fig, directory, f"learning_{domain}")


def curve_limits(lowest: float, highest: float) -> tuple[float, float]:
    """Log-axis limits that enclose every band (lowest ≥ 1 step: both limits positive)."""
    return 0.8 * max(lowest, 1.0), 1.25 * max(highest, lowest, 1.0)


def domain_figures(spec_dir: Path, domains: list[str], directory: Path) -> dict[str, list[str]]:
    """Maps with landmarks marked and observation transition graphs (landmark_rl.figures).

    Drawn from each domain as built now, after checking it is the model the runs used (its
    fingerprint in the store's truth.json): a changed domain is refused, not drawn in its new form.
    """
    out: dict[str, list[str]] = {}
    directory.mkdir(parents=True, exist_ok=True)
    for domain in domains:
        label = DOMAIN_LABELS.get(domain, domain)
        model = stored_domain(spec_dir, domain)
        for kind, function in (
            ("map", getattr(domain_plots, "plot_domain", None)),
            ("observation graph", getattr(domain_plots, "plot_observation_graph", None)),
        ):
            if function is None:
                continue
            stem = domain_plots.figure_stem(domain, kind)
            files = []
            try:
                for fmt in FORMATS:
                    target = check_inside(directory / f"{stem}.{fmt}", directory, "figure")
                    function(model, target, title=f"{label}: {kind}")
                    files.append(f"{directory.name}/{stem}.{fmt}")
            except Exception as error:
                print(f"warning: {kind} of {domain} not drawn: {error}", file=sys.stderr)
                continue
            out[f"{label}: {kind}"] = files
    return out
