"""The discovery presets side by side: ``paper`` and ``improved`` MDD and DDCF.

The paper's claims are judged on the ``paper`` preset only (``claim_rules``, ``build.claims``
look at the plain algorithm names). This section shows, per domain, each preset's mean steps,
precision, recall and concept counts, and the ``improved`` variants against
``sarsa_landmark_none`` and SarsaLandmark: the paired comparison in mean steps per episode
(runs paired by index: difference and ratio with paired bootstrap intervals, paired t p, TOST
equivalence), whatever the outcome; and per domain and method the ratio of the ``improved``
preset's identification CPU seconds (in-sweep) to the ``paper`` preset's.
"""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy import stats

from landmark_rl.experiments.spec import PRESET_ALGORITHMS, algorithm_preset
from landmark_rl.report.paper import DOMAIN_LABELS
from landmark_rl.report.stats import (
    BOOTSTRAP_RESAMPLES,
    BOOTSTRAP_SEED,
    CONFIDENCE,
    EQUIVALENCE_MARGIN,
    paired_comparison,
)

if TYPE_CHECKING:
    from landmark_rl.report.results import Results

NONE, LANDMARK = "sarsa_landmark_none", "sarsa_landmark"
BASES = ("sarsa_landmark_mdd", "sarsa_landmark_ddcf")


def difference_ci(
    a: np.ndarray, b: np.ndarray, confidence: float = CONFIDENCE
) -> dict[str, float | int | str | None]:
    """mean(a) − mean(b) with a bootstrap interval (two independent samples, BCa, else
    percentile); NaN values are left out; no interval with fewer than two values on a side."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    out: dict[str, float | int | str | None] = {
        "difference": None, "ci_low": None, "ci_high": None, "n": len(a), "n_other": len(b),
        "ci_method": "none",
    }  # fmt: skip
    if not len(a) or not len(b):
        return out
    out["difference"] = float(a.mean() - b.mean())
    if len(a) < 2 or len(b) < 2:
        return out

    def statistic(x, y, axis=-1):
        return np.mean(x, axis=axis) - np.mean(y, axis=axis)

    for method in ("BCa", "percentile"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = stats.bootstrap(
                (a, b), statistic, confidence_level=confidence, n_resamples=BOOTSTRAP_RESAMPLES,
                method=method, rng=np.random.default_rng(BOOTSTRAP_SEED),
            )  # fmt: skip
        low, high = float(result.confidence_interval.low), float(result.confidence_interval.high)
        if math.isfinite(low) and math.isfinite(high):
            out.update(ci_low=low, ci_high=high, ci_method=f"{method} bootstrap")
            break
    return out


def _by_run(results: Results, domain: str, algorithm: str, attr: str) -> dict[int, float]:
    return {r.run: float(getattr(r, attr)) for r in results.runs(domain, algorithm)}


def paired_difference_row(
    results: Results,
    domain: str,
    treatment: str,
    reference: str,
    attr: str = "mean_steps",
    margin: float = EQUIVALENCE_MARGIN,
) -> dict[str, Any]:
    """treatment − reference on their common run indices: the paired comparison as JSON, with
    the keys of :func:`difference_ci` (``difference``, ``ci_low``, ``ci_high``) on top."""
    a = _by_run(results, domain, treatment, attr)
    b = _by_run(results, domain, reference, attr)
    common = sorted(set(a) & set(b))
    comparison = paired_comparison([a[i] for i in common], [b[i] for i in common], margin=margin)
    out = comparison.to_json()
    diff = comparison.difference
    out.update(
        difference=None if not common else diff.mean,
        ci_low=None if not math.isfinite(diff.low) else diff.low,
        ci_high=None if not math.isfinite(diff.high) else diff.high,
        ci_method=diff.method,
    )
    return out


def preset_table(results: Results) -> list[dict[str, Any]]:
    """One row per (domain, discovery algorithm of any preset) present in the results."""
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
                ratio = paired_comparison(
                    *_common(results, domain, algorithm, base, "identification_cpu_seconds")
                ).ratio
                row["identification_cpu_ratio_to_paper"] = ratio.to_dict()
            rows.append(row)
    return rows


def _common(
    results: Results, domain: str, a: str, b: str, attr: str
) -> tuple[list[float], list[float]]:
    x, y = _by_run(results, domain, a, attr), _by_run(results, domain, b, attr)
    common = sorted(set(x) & set(y))
    return [x[i] for i in common], [y[i] for i in common]


def _num(d: dict[str, Any] | None, digits: int) -> str:
    if not d or d.get("mean") is None:
        return "–"
    return f"{d['mean']:.{digits}f}"


def _diff(d: dict[str, Any] | None) -> str:
    if not d or d.get("difference") is None:
        return "–"
    verdict = f" {d['equivalence']}" if d.get("equivalence") else ""
    ratio = d.get("ratio") or {}
    if ratio.get("mean") is not None:
        verdict = f", ×{_ratio(ratio, 2)}" + verdict
    if d.get("ci_low") is None:
        return f"{d['difference']:+.1f}{verdict}"
    return f"{d['difference']:+.1f} [{d['ci_low']:+.1f}, {d['ci_high']:+.1f}]{verdict}"


def _ratio(d: dict[str, Any] | None, digits: int = 1) -> str:
    if not d or d.get("mean") is None:
        return "–"
    if d.get("ci_low") is None:
        return f"{d['mean']:.{digits}f}"
    return f"{d['mean']:.{digits}f} [{d['ci_low']:.{digits}f}, {d['ci_high']:.{digits}f}]"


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
        "preset's mean identification CPU seconds (in-sweep) over the paper preset's, same "
        "runs, with its paired bootstrap interval.",
        "",
        "| domain | method | preset | mean steps | precision | recall | concepts | searched | "
        "vs no landmarks | vs SarsaLandmark | CPU × paper |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for row in rows:
        lines.append(
            f"| {DOMAIN_LABELS.get(row['domain'], row['domain'])} | {row['method'].upper()} | "
            f"{row['discovery_preset']} | {_num(row['mean_steps'], 1)} | "
            f"{_num(row['precision'], 2)} | {_num(row['recall'], 2)} | "
            f"{_num(row['concepts'], 1)} | {_num(row['searched_concepts'], 1)} | "
            f"{_diff(row.get('versus_no_landmarks'))} | {_diff(row.get('versus_landmark'))} | "
            f"{_ratio(row.get('identification_cpu_ratio_to_paper'))} |"
        )
    return lines
