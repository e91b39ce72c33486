"""The discovery presets side by side: ``paper`` and ``improved`` MDD and DDCF.

The paper's claims are judged on the ``paper`` preset only (``claim_rules``, ``build.claims``
look at the plain algorithm names). This section shows, per domain, each preset's mean steps,
precision, recall and concept counts, and the ``improved`` variants against
``sarsa_landmark_none`` and SarsaLandmark: the paired comparison in mean steps per episode
(runs paired by index: difference and ratio with paired bootstrap intervals, paired t p, TOST
equivalence), whatever the outcome; and per domain and method the ratio of the ``improved``
preset's identification CPU seconds to the ``paper`` preset's, same runs: the CPU pass's medians
(``experiments.cpu_pass``) when it is current for the runs, else the in-sweep seconds.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from landmark_rl.experiments.spec import PRESET_ALGORITHMS, algorithm_preset
from landmark_rl.report.formats import domain_label, interval, interval_mean
from landmark_rl.report.stats import (
    EQUIVALENCE_MARGIN,
    paired_comparison,
)

if TYPE_CHECKING:
    from landmark_rl.report.results import Results

NONE, LANDMARK = "sarsa_landmark_none", "sarsa_landmark"
BASES = ("sarsa_landmark_mdd", "sarsa_landmark_ddcf")


def paired_difference_row(
    results: Results,
    domain: str,
    treatment: str,
    reference: str,
    attr: str = "mean_steps",
    margin: float = EQUIVALENCE_MARGIN,
) -> dict[str, Any]:
    """treatment − reference on their common run indices: the paired comparison as JSON, with
    the difference of the means and its interval (``difference``, ``ci_low``, ``ci_high``,
    ``ci_method``) on top."""
    a, b = results.paired(domain, treatment, reference, attr)
    comparison = paired_comparison(a, b, margin=margin)
    out = comparison.to_json()
    diff = comparison.difference
    out.update(
        difference=None if not len(a) else diff.mean,
        ci_low=None if not math.isfinite(diff.low) else diff.low,
        ci_high=None if not math.isfinite(diff.high) else diff.high,
        ci_method=diff.method,
    )
    return out


def _cpu_ratio(
    results: Results, domain: str, algorithm: str, base: str, cpu_pass: dict[str, Any] | None
) -> tuple[dict[str, Any], str]:
    """The preset entry's identification CPU over the paper preset's, runs paired by index, and
    where the seconds come from (``"cpu pass"`` when it measured both entries, else
    ``"in sweep"``)."""
    measured = {
        (r["domain"], r["algorithm"], r["run"]): r["median_seconds"]
        for r in (cpu_pass or {}).get("runs", ())
        if "median_seconds" in r
    }
    common = sorted(
        run
        for (d, a, run) in measured
        if d == domain and a == algorithm and (domain, base, run) in measured
    )
    if common:
        ratio = paired_comparison(
            [measured[(domain, algorithm, i)] for i in common],
            [measured[(domain, base, i)] for i in common],
        ).ratio
        return ratio.to_dict(), "cpu pass"
    pairs = results.paired(domain, algorithm, base, "identification_cpu_seconds")
    return paired_comparison(*pairs).ratio.to_dict(), "in sweep"


def preset_table(results: Results, cpu_pass: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """One row per (domain, discovery algorithm of any preset) present in the results.

    Args:
        results: the sweep's runs.
        cpu_pass: the CPU pass (``cpu_pass.json``) when it is current for the runs; its median
            seconds give the CPU ratio to the paper preset, else the in-sweep seconds do.
    """
    rows: list[dict[str, Any]] = []
    algorithms = [a for a in (*BASES, *PRESET_ALGORITHMS) if a in results.algorithms]
    if not any(a in PRESET_ALGORITHMS for a in algorithms):
        return rows
    for domain in results.domains:
        for algorithm in algorithms:
            if not results.runs(domain, algorithm):
                continue
            base, preset = algorithm_preset(algorithm)
            row = {
                "domain": domain,
                "algorithm": algorithm,
                "method": base.removeprefix("sarsa_landmark_"),
                "discovery_preset": preset,
                "mean_steps": results.interval(domain, algorithm, "mean_steps").to_dict(),
                "precision": results.interval(domain, algorithm, "precision").to_dict(),
                "recall": results.interval(domain, algorithm, "recall").to_dict(),
                "concepts": results.interval(domain, algorithm, "concepts").to_dict(),
                "searched_concepts": results.interval(
                    domain, algorithm, "filtered_concepts"
                ).to_dict(),
                "landmarks": results.interval(domain, algorithm, "landmarks").to_dict(),
            }
            for other, key in ((NONE, "versus_no_landmarks"), (LANDMARK, "versus_landmark")):
                if results.runs(domain, other):
                    row[key] = paired_difference_row(results, domain, algorithm, other)
            if preset != "paper" and results.runs(domain, base):
                # The improved preset's identification against the paper preset's, same runs.
                ratio, source = _cpu_ratio(results, domain, algorithm, base, cpu_pass)
                row["identification_cpu_ratio_to_paper"] = ratio
                row["identification_cpu_source"] = source
            rows.append(row)
    return rows


def _diff(d: dict[str, Any] | None) -> str:
    if not d or d.get("difference") is None:
        return "–"
    verdict = f" {d['equivalence']}" if d.get("equivalence") else ""
    ratio = d.get("ratio") or {}
    if ratio.get("mean") is not None:
        verdict = f", ×{interval(ratio, 2)}" + verdict
    if d.get("ci_low") is None:
        return f"{d['difference']:+.1f}{verdict}"
    return f"{d['difference']:+.1f} [{d['ci_low']:+.1f}, {d['ci_high']:+.1f}]{verdict}"


def _cpu_source(rows: list[dict[str, Any]]) -> str:
    """Where the CPU × paper column's seconds come from, in words."""
    sources = {r["identification_cpu_source"] for r in rows if r.get("identification_cpu_source")}
    if sources == {"cpu pass"}:
        return "the CPU pass: one thread, median of its replays"
    if sources <= {"in sweep"}:
        return "in-sweep"
    return "the CPU pass where it measured both presets, else in-sweep"


def render_markdown(rows: list[dict[str, Any]]) -> list[str]:
    """The section "Discovery presets" (empty without runs of a non-paper preset)."""
    if not rows:
        return []
    lines = [
        "",
        "## Discovery presets: paper and improved",
        "",
        "The `improved` preset (docs/semantics.md#improved-preset) was designed on generated "
        "maps only (`landmark_rl.domains.generator`), never on these domains; the paper's claims "
        "above are judged on the `paper` preset. Mean steps per episode, precision, recall, |C| "
        "and the searched set; the last two columns give the difference in mean steps against "
        "SarsaLandmark without landmarks and against SarsaLandmark (negative: faster), runs "
        "paired by index, with its 95% paired bootstrap interval, the ratio of means (×) with "
        "its interval and the TOST outcome (±5% of the reference); *CPU × paper*: the improved "
        f"preset's mean identification CPU seconds ({_cpu_source(rows)}) over the paper "
        "preset's, same runs, with its paired bootstrap interval.",
        "",
        "| domain | method | preset | mean steps | precision | recall | concepts | searched | "
        "vs no landmarks | vs SarsaLandmark | CPU × paper |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for row in rows:
        lines.append(
            f"| {domain_label(row['domain'])} | {row['method'].upper()} | "
            f"{row['discovery_preset']} | {interval_mean(row['mean_steps'], 1)} | "
            f"{interval_mean(row['precision'], 2)} | {interval_mean(row['recall'], 2)} | "
            f"{interval_mean(row['concepts'], 1)} | {interval_mean(row['searched_concepts'], 1)} | "
            f"{_diff(row.get('versus_no_landmarks'))} | {_diff(row.get('versus_landmark'))} | "
            f"{interval(row.get('identification_cpu_ratio_to_paper'), 1)} |"
        )
    return lines
