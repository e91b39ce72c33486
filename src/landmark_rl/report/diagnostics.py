"""Diagnostics of the automatic variants: oracle landmark sets, the identification timeline, and
the Figure 4 claim measured by the CPU pass.

* **Oracles** (stored with every MDD/DDCF run by ``experiments.worker.oracle_runs``): mean steps
  of SarsaLandmark given, from episode 0 and on the run's own seed, (c) the run's final
  identified set, (a) that set minus its false landmarks, (b) every ground-truth landmark. The
  cost of false landmarks is the identified run's mean steps minus (a), paired run by run; it
  splits into (c) − (a), what the false landmarks cost when the set is given from the start,
  and run − (c), what identifying the set online (late, growing) costs against having it from
  the start.
* **Timeline**: the episode after which each landmark was identified, run by run, true and false.
* **CPU** (``experiments.cpu_pass``): per domain the ratio of mean identification CPU seconds
  DDCF / MDD, each run's seconds the median of the pass's repeats, with a 95% bootstrap interval;
  the claim ``ddcf_less_cpu`` holds on a domain when the whole interval lies below 1, does not
  hold when it lies above 1, and is "not distinguishable" when it contains 1. The in-sweep
  seconds and the machine-independent work counts are shown beside.

Intervals here are 95% percentile bootstrap intervals of the mean over runs
(``scipy.stats.bootstrap``, :data:`BOOTSTRAP_RESAMPLES` resamples, fixed seed, so the report is
deterministic); paired differences are resampled run by run.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import bootstrap

from landmark_rl.model import DomainTruth
from landmark_rl.report.canvas import (
    COLOURS,
    LOG_RATIO,
    legend_outside,
    legend_under,
    save,
    subplots,
)
from landmark_rl.report.claim_rules import NOT_COMPUTABLE
from landmark_rl.report.data import (
    AUTOMATIC,
    CPU_PARTS,
    DDCF,
    MDD,
    ORACLE_KEYS,
    WORK_SHOWN,
    DiscoveryRun,
    SweepData,
)
from landmark_rl.report.formats import (
    algorithm_label,
    domain_label,
    interval,
    method_label,
    percent,
    value,
)
from landmark_rl.report.stats import paired_comparison

CONFIDENCE = 0.95
BOOTSTRAP_RESAMPLES = 9999
BOOTSTRAP_SEED = 20190101
NOT_DISTINGUISHABLE = "not distinguishable"
#: A domain's CPU outcome when the CPU pass's two independent passes give different outcomes.
NOT_STABLE = "not stable between runs"


# ----------------------------------------------------------------------------- statistics


def bootstrap_mean(values: Any) -> dict[str, Any]:
    """Mean with a 95% percentile bootstrap interval (NaN values left out); no interval if n < 2."""
    x = np.asarray(values, dtype=np.float64).ravel()
    x = x[np.isfinite(x)]
    return _bootstrap((x,), lambda a: float(np.mean(a)), len(x))


def bootstrap_ratio(numerator: Any, denominator: Any) -> dict[str, Any]:
    """mean(numerator) / mean(denominator) of two independent samples, with a bootstrap interval."""
    a = np.asarray(numerator, dtype=np.float64)
    b = np.asarray(denominator, dtype=np.float64)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if len(a) == 0 or len(b) == 0 or b.mean() <= 0:
        return {"mean": None, "ci_low": None, "ci_high": None, "n": [len(a), len(b)]}
    out = _bootstrap((a, b), lambda x, y: float(np.mean(x) / np.mean(y)), min(len(a), len(b)))
    out["n"] = [len(a), len(b)]
    return out


def _bootstrap(samples: tuple[np.ndarray, ...], statistic: Callable, n: int) -> dict[str, Any]:
    if n == 0:
        return {"mean": None, "ci_low": None, "ci_high": None, "n": 0}
    point = statistic(*samples)
    low = high = None
    if n >= 2:
        if all(np.ptp(s) == 0 for s in samples):
            low = high = point  # no spread: the bootstrap distribution is a point
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                result = bootstrap(
                    samples,
                    statistic,
                    n_resamples=BOOTSTRAP_RESAMPLES,
                    confidence_level=CONFIDENCE,
                    method="percentile",
                    vectorized=False,
                    paired=False,
                    rng=np.random.default_rng(BOOTSTRAP_SEED),
                )
            low = float(result.confidence_interval.low)
            high = float(result.confidence_interval.high)
    return {"mean": float(point), "ci_low": low, "ci_high": high, "n": n}


def _truth(truth: Mapping[str, DomainTruth], domain: str) -> np.ndarray | None:
    """The stored ground-truth landmark observations of a domain (None when it has none)."""
    entry = truth.get(domain)
    return None if entry is None else np.asarray(entry.landmark_observations, dtype=np.int64)


def _domains(runs: list[DiscoveryRun], order: list[str]) -> list[str]:
    present = {r.domain for r in runs}
    return [d for d in order if d in present] + sorted(present - set(order))


# ----------------------------------------------------------------------------- oracles


def oracle_table(
    runs: list[DiscoveryRun], domains: list[str], stored: Mapping[str, DomainTruth]
) -> list[dict[str, Any]]:
    """Per domain and method: the run, the three oracles and the costs, mean with intervals
    (true and false landmarks against the ground truth ``stored`` with the sweep)."""
    rows = []
    for domain in _domains(runs, domains):
        truth = _truth(stored, domain)
        for algorithm in AUTOMATIC:
            cell = [r for r in runs if r.domain == domain and r.algorithm == algorithm]
            cell = [r for r in cell if len(r.oracle) == len(ORACLE_KEYS)]
            if not cell:
                continue
            run = np.array([r.mean_steps for r in cell])
            given = {k: np.array([r.oracle[k] for r in cell]) for k in ORACLE_KEYS}
            row: dict[str, Any] = {
                "domain": domain,
                "algorithm": algorithm,
                "n": len(cell),
                "identified_run": bootstrap_mean(run),
                **{k: bootstrap_mean(v) for k, v in given.items()},
                "false_landmark_cost": bootstrap_mean(run - given["clean_from_start"]),
                "false_landmark_cost_from_start": bootstrap_mean(
                    given["identified_from_start"] - given["clean_from_start"]
                ),
                "online_cost": bootstrap_mean(run - given["identified_from_start"]),
            }
            if truth is not None:
                true_found = [len(np.intersect1d(r.landmarks, truth)) for r in cell]
                false_found = [len(np.setdiff1d(r.landmarks, truth)) for r in cell]
                row["true_landmarks"] = bootstrap_mean(true_found)
                row["false_landmarks"] = bootstrap_mean(false_found)
                row["ground_truth_landmarks"] = len(truth)
            rows.append(row)
    return rows


# ----------------------------------------------------------------------------- timeline


def identification_timeline(
    runs: list[DiscoveryRun], domains: list[str], stored: Mapping[str, DomainTruth]
) -> list[dict[str, Any]]:
    """Per domain and method: (run, episode, observation) of every identification, true/false
    against the ground truth ``stored`` with the sweep."""
    rows = []
    for domain in _domains(runs, domains):
        truth = _truth(stored, domain)
        truth_set = set() if truth is None else {int(o) for o in truth}
        # MDD and DDCF first, then the plug-ins that returned landmarks, by name.
        plugins = sorted({r.algorithm for r in runs} - set(AUTOMATIC))
        for algorithm in (*AUTOMATIC, *plugins):
            cell = [r for r in runs if r.domain == domain and r.algorithm == algorithm]
            if not cell:
                continue
            true_events: list[list[int]] = []
            false_events: list[list[int]] = []
            undated = {"true": 0, "false": 0}
            for r in cell:
                for o, e in zip(r.landmarks.tolist(), r.landmark_episodes.tolist(), strict=False):
                    kind = "true" if o in truth_set else "false"
                    if e < 0:  # a plug-in that gave no landmark_episodes for it
                        undated[kind] += 1
                        continue
                    (true_events if kind == "true" else false_events).append([r.run, e, o])
            row: dict[str, Any] = {
                "domain": domain,
                "algorithm": algorithm,
                "runs": [r.run for r in cell],
                "true": true_events,
                "false": false_events,
                "median_episode_true": _median([e[1] for e in true_events]),
                "median_episode_false": _median([e[1] for e in false_events]),
            }
            if any(undated.values()):
                row["undated"] = undated
            rows.append(row)
    return rows


def _identified_count(row: dict[str, Any], kind: str) -> str:
    """A timeline row's count of ``kind`` ("true"/"false") landmarks identified, with those a
    plug-in gave no episode for."""
    undated = (row.get("undated") or {}).get(kind, 0)
    dated = len(row[kind])
    return f"{dated + undated} ({undated} without episode)" if undated else str(dated)


def _median(values: list[int]) -> float | None:
    return float(np.median(values)) if values else None


# ----------------------------------------------------------------------------- CPU


def cpu_table(
    runs: list[DiscoveryRun], domains: list[str], cpu_pass: dict | None
) -> list[dict[str, Any]]:
    """Per domain: identification CPU of MDD and DDCF, their ratio with an interval, the outcome.

    ``cpu_pass`` is the content of ``cpu_pass.json`` (:mod:`landmark_rl.experiments.cpu_pass`);
    without it the in-sweep seconds stand in (``source`` says which).
    """
    measured: dict[tuple[str, str, int], dict] = {}
    if cpu_pass:
        measured = {(r["domain"], r["algorithm"], r["run"]): r for r in cpu_pass.get("runs", [])}
    rows = []
    for domain in _domains(runs, domains):
        row: dict[str, Any] = {"domain": domain, "source": "cpu pass" if measured else "in sweep"}
        seconds = {}
        cells = {a: [r for r in runs if r.domain == domain and r.algorithm == a] for a in AUTOMATIC}
        if not all(cells.values()):
            continue  # a domain without both methods is not compared
        common = sorted({r.run for r in cells[MDD]} & {r.run for r in cells[DDCF]})
        if measured:
            common = [i for i in common if all((domain, a, i) in measured for a in (MDD, DDCF))]
        by_pass: dict[str, list[np.ndarray]] = {}
        for algorithm, kind in ((MDD, "mdd"), (DDCF, "ddcf")):
            cell = {r.run: r for r in cells[algorithm]}
            if measured:
                values = [measured[(domain, algorithm, i)]["median_seconds"] for i in common]
                spread = [
                    (m["max_seconds"] - m["min_seconds"]) / m["median_seconds"]
                    for i in common
                    if (m := measured[(domain, algorithm, i)])["median_seconds"] > 0
                ]
                row[f"{kind}_repeat_spread"] = _median(spread)
                passes = (
                    min(
                        len(measured[(domain, algorithm, i)].get("pass_medians", []))
                        for i in common
                    )
                    if common
                    else 0
                )
                by_pass[kind] = [
                    np.asarray(
                        [measured[(domain, algorithm, i)]["pass_medians"][k] for i in common]
                    )
                    for k in range(passes)
                ]
            else:
                values = [cell[i].in_sweep_seconds for i in common]
            seconds[kind] = np.asarray(values, dtype=np.float64)
            row[f"{kind}_seconds"] = bootstrap_mean(values)
            row[f"{kind}_in_sweep_seconds"] = bootstrap_mean(
                [cell[i].in_sweep_seconds for i in common]
            )
            row[f"{kind}_work"] = {
                name: bootstrap_mean([cell[i].work.get(name, math.nan) for i in common])
                for name in WORK_SHOWN
            }
        row["ratio"] = paired_ratio(seconds["ddcf"], seconds["mdd"])
        row["work_ratio"] = {
            name: _ratio_of_means(row["ddcf_work"][name], row["mdd_work"][name])
            for name in WORK_SHOWN
        }
        row["outcome"] = cpu_outcome(row["ratio"])
        n_passes = min(len(by_pass.get("mdd", [])), len(by_pass.get("ddcf", [])))
        if n_passes >= 2:
            row["pass_ratios"] = [
                paired_ratio(by_pass["ddcf"][k], by_pass["mdd"][k]) for k in range(n_passes)
            ]
            row["pass_outcomes"] = [cpu_outcome(r) for r in row["pass_ratios"]]
            if len(set(row["pass_outcomes"])) > 1:
                row["outcome"] = NOT_STABLE
        rows.append(row)
    return rows


def paired_ratio(numerator: np.ndarray, denominator: np.ndarray) -> dict[str, Any]:
    """mean(numerator) / mean(denominator) over paired runs, with its paired bootstrap interval."""
    a = np.asarray(numerator, dtype=np.float64)
    b = np.asarray(denominator, dtype=np.float64)
    if len(a) == 0 or len(b) == 0 or not np.nansum(b) > 0:
        return {"mean": None, "ci_low": None, "ci_high": None, "n": min(len(a), len(b))}
    ratio = paired_comparison(a, b).ratio
    return {
        "mean": _finite(ratio.mean),
        "ci_low": _finite(ratio.low),
        "ci_high": _finite(ratio.high),
        "ci_method": ratio.method,
        "n": ratio.n,
    }


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _ratio_of_means(a: dict, b: dict) -> float | None:
    if a.get("mean") is None or not b.get("mean"):
        return None
    return float(a["mean"] / b["mean"])


def cpu_outcome(ratio: dict[str, Any]) -> str:
    """One domain's outcome from the DDCF / MDD ratio interval.

    "holds" when the interval lies below 1, "does not hold" above 1, "not distinguishable" when
    it contains 1, "not measured" without an interval (fewer than 2 runs of a method).
    """
    low, high = ratio.get("ci_low"), ratio.get("ci_high")
    if low is None or high is None:
        return "not measured"
    if high < 1.0:
        return "holds"
    if low > 1.0:
        return "does not hold"
    return NOT_DISTINGUISHABLE


def combine_outcomes(outcomes: list[str]) -> str:
    """The claim's verdict over domains: any failure → "does not hold"; all hold → "holds";
    otherwise "not stable between runs" when a domain's two passes disagree, else "not
    distinguishable"."""
    if not outcomes or "not measured" in outcomes:
        return "not measured"
    if "does not hold" in outcomes:
        return "does not hold"
    if all(o == "holds" for o in outcomes):
        return "holds"
    if NOT_STABLE in outcomes:
        return NOT_STABLE
    return NOT_DISTINGUISHABLE


def cpu_claim(
    rows: list[dict[str, Any]], repeats: int | None, run_entries: Any = None
) -> dict[str, Any]:
    """The claim ``ddcf_less_cpu`` (Figure 4) judged on the CPU pass (see the module docstring).

    ``run_entries``: the entries the store holds runs of, so that a claim without rows names
    only the method that was not run (default: neither is taken as run)."""
    checks = []
    for row in rows:
        outcome = row["outcome"]
        checks.append(
            {
                "domain": row["domain"],
                "first": DDCF,
                "second": MDD,
                "attribute": "identification CPU seconds",
                "relation": "<",
                f"mean_{DDCF}": row["ddcf_seconds"]["mean"],
                f"mean_{MDD}": row["mdd_seconds"]["mean"],
                "ratio": row["ratio"]["mean"],
                "ratio_ci_low": row["ratio"]["ci_low"],
                "ratio_ci_high": row["ratio"]["ci_high"],
                "source": row["source"],
                "pass_outcomes": row.get("pass_outcomes"),
                "pass_ratios": row.get("pass_ratios"),
                "outcome": outcome,
                "holds": {"holds": True, "does not hold": False}.get(outcome),
            }
        )
    source = (
        f"the CPU pass (one process, one BLAS thread, median of {repeats} replays per run)"
        if rows and rows[0]["source"] == "cpu pass"
        else "the in-sweep timings (no CPU pass was run)"
    )
    return {
        "id": "ddcf_less_cpu",
        "claim": "DDCF needs less identification CPU time than MDD on every domain (Figure 4).",
        "rule": (
            "per domain, the 95% bootstrap interval of mean DDCF / mean MDD identification CPU "
            f"seconds (paired by run), from {source}: below 1 → holds, above 1 → does not hold, "
            "containing 1 → not distinguishable; when the CPU pass's two independent passes "
            "give different outcomes on a domain, it is not stable between runs; the claim "
            "holds when every domain holds"
        ),
        "scope": f"{len(rows)} domain(s) with results",
        # No row at all: the spec ran neither method, which every other claim calls "not
        # computable" (its entries were not run); "not measured" stays for too few runs.
        "verdict": combine_outcomes([c["outcome"] for c in checks]) if rows else NOT_COMPUTABLE,
        "missing_entries": (
            [] if rows else [e for e in (MDD, DDCF) if e not in set(run_entries or ())]
        ),
        "paper_verdict": NOT_COMPUTABLE,
        "checks": checks,
    }


def replace_claim(claims: list[dict[str, Any]], claim: dict[str, Any]) -> list[dict[str, Any]]:
    """``claims`` with the entry of the same id replaced (appended when absent)."""
    out = [claim if c.get("id") == claim["id"] else c for c in claims]
    if not any(c.get("id") == claim["id"] for c in claims):
        out.append(claim)
    return out


# ----------------------------------------------------------------------------- assembly


def build_diagnostics(sweep: SweepData) -> dict[str, Any]:
    """The report's diagnostics content: oracle table, timeline, CPU table (JSON-able)."""
    runs, measured, domains = sweep.discovery_runs, sweep.cpu_pass, list(sweep.results.domains)
    return {
        "cpu_split": sweep.cpu_split,
        "oracle": oracle_table(runs, domains, sweep.truth),
        "identification_timeline": identification_timeline(runs, domains, sweep.truth),
        "identification_cpu": cpu_table(runs, domains, measured),
        "cpu_pass": None
        if measured is None
        else {
            "repeats": measured.get("repeats"),
            "passes": measured.get("passes"),
            "threads": measured.get("threads"),
            "seconds": measured.get("seconds"),
            "versions": measured.get("versions"),
        },
    }


# ----------------------------------------------------------------------------- markdown


def render_markdown(content: dict[str, Any]) -> list[str]:
    """The diagnostics sections of report.md (lines)."""
    lines: list[str] = []
    oracle = content.get("oracle") or []
    if oracle:
        lines += [
            "",
            "## Oracle diagnostics of the automatic variants",
            "",
            "Mean steps per episode of SarsaLandmark given a fixed landmark set from episode 0, "
            "with each MDD/DDCF run's own seed and episodes: **(c)** the run's final identified "
            "set, **(a)** that set minus its false landmarks, **(b)** every ground-truth "
            "landmark. *Cost of false landmarks* = identified run − (a), paired run by run; it "
            "splits into (c) − (a) (false landmarks, set given from the start) and run − (c) "
            "(identifying online instead of having the set from the start). Mean over runs "
            "[95% percentile bootstrap interval].",
            "",
            "| domain | method | n | identified run | (c) identified set | (a) false removed | "
            "(b) all true | cost of false landmarks | (c) − (a) | run − (c) | true / false "
            "identified (of all true) |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|",
        ]
        for row in oracle:
            counts = "–"
            if "true_landmarks" in row:
                counts = (
                    f"{row['true_landmarks']['mean']:.1f} / {row['false_landmarks']['mean']:.1f} "
                    f"(of {row['ground_truth_landmarks']})"
                )
            lines.append(
                f"| {domain_label(row['domain'])} | {method_label(row['algorithm'])} | "
                f"{row['n']} | {interval(row['identified_run'], 1)} | "
                f"{interval(row['identified_from_start'], 1)} | "
                f"{interval(row['clean_from_start'], 1)} | "
                f"{interval(row['truth_from_start'], 1)} | "
                f"{interval(row['false_landmark_cost'], 1)} | "
                f"{interval(row['false_landmark_cost_from_start'], 1)} | "
                f"{interval(row['online_cost'], 1)} | {counts} |"
            )
    timeline = content.get("identification_timeline") or []
    if timeline:
        lines += [
            "",
            "## When landmarks are identified",
            "",
            "Episode (0-based) after which each landmark was identified, over all runs; the "
            "figures *Identification timeline* show every run."
            + (
                " A plug-in's landmark without an episode (it returned no `landmark_episodes` "
                "for it) is counted but has none."
                if any("undated" in row for row in timeline)
                else ""
            ),
            "",
            "| domain | method | true identified | median episode (true) | false identified | "
            "median episode (false) |",
            "|---|---|---:|---:|---:|---:|",
        ]
        for row in timeline:
            lines.append(
                f"| {domain_label(row['domain'])} | {method_label(row['algorithm'])} | "
                f"{_identified_count(row, 'true')} | "
                f"{value(row['median_episode_true'])} | {_identified_count(row, 'false')} | "
                f"{value(row['median_episode_false'])} |"
            )
    cpu = content.get("identification_cpu") or []
    if cpu:
        meta = content.get("cpu_pass")
        if meta:
            how = (
                f"measured by the CPU pass after the sweep: one process, BLAS and numba on one "
                f"thread, each run's discovery episodes replayed {meta.get('repeats')} times "
                f"in each of {meta.get('passes') or 1} independent passes through a fresh "
                "identifier, the median per run"
            )
        else:
            how = "the in-sweep timings (the CPU pass has not run on these results)"
        lines += [
            "",
            "## Identification CPU time, measured apart (Figure 4)",
            "",
            f"Seconds per run, {how}; mean over runs [95% bootstrap interval]. DDCF / MDD: "
            "ratio of the means with its paired bootstrap interval; below 1 on the whole interval "
            "→ DDCF is faster, containing 1 → not distinguishable; *passes*: the outcome of each "
            "independent pass on its own — where they differ the domain is **not stable between "
            "runs**. In-sweep: the seconds recorded "
            "during the sweep (other workers running). Work: machine-independent counts of "
            "the identifiers, DDCF / MDD — instance terms added into DD (`dd_instance_terms`), "
            "DD bag terms, distance entries computed or changed.",
            "",
            "| domain | MDD s | DDCF s | DDCF / MDD | outcome | passes | in-sweep MDD / DDCF s | "
            "repeat spread MDD / DDCF | work DDCF / MDD: DD instances, bag terms, distances |",
            "|---|---:|---:|---:|---|---|---:|---:|---|",
        ]
        for row in cpu:
            work = ", ".join(value(row["work_ratio"][name]) for name in WORK_SHOWN)
            spread = (
                f"{percent(row.get('mdd_repeat_spread'))} / "
                f"{percent(row.get('ddcf_repeat_spread'))}"
            )
            lines.append(
                f"| {domain_label(row['domain'])} | {interval(row['mdd_seconds'], 4)} | "
                f"{interval(row['ddcf_seconds'], 4)} | {interval(row['ratio'], 2)} | "
                f"**{row['outcome']}** | "
                + (
                    "; ".join(
                        f"{interval(r, 2)}: {o}"
                        for r, o in zip(row["pass_ratios"], row["pass_outcomes"], strict=True)
                    )
                    if row.get("pass_outcomes")
                    else "–"
                )
                + f" | {value(row['mdd_in_sweep_seconds']['mean'], 4)} / "
                f"{value(row['ddcf_in_sweep_seconds']['mean'], 4)} | {spread} | {work} |"
            )
    lines += render_cpu_split(content.get("cpu_split"))
    return lines


def render_cpu_split(split: dict[str, Any] | None) -> list[str]:
    """The section "Where the sweep's CPU went" (learning, identification, oracles, other)."""
    if not split or not split.get("seconds", {}).get("total"):
        return []
    seconds, fractions = split["seconds"], split["fractions"]
    lines = [
        "",
        "## Where the sweep's CPU went",
        "",
        f"{split['note'][0].upper()}{split['note'][1:]}.",
        "",
        "| part | CPU seconds | share |",
        "|---|---:|---:|",
    ]
    for part in (*CPU_PARTS, "other", "total"):
        lines.append(f"| {part} | {seconds[part]:.1f} | {percent(fractions[part])} |")
    return lines


# ----------------------------------------------------------------------------- figures


def timeline_figures(content: dict[str, Any], directory: Path) -> dict[str, list[str]]:
    """One figure per domain: identification episode of each landmark per run, true vs false."""

    rows = content.get("identification_timeline") or []
    by_domain: dict[str, list[dict]] = {}
    for row in rows:
        by_domain.setdefault(row["domain"], []).append(row)
    horizon = (content.get("spec", {}).get("discovery") or {}).get("episodes")
    episodes = content.get("spec", {}).get("episodes") or {}
    out: dict[str, list[str]] = {}
    for domain, cells in by_domain.items():
        # A run shorter than the identification horizon identifies nothing after its end.
        length = episodes.get(domain) if isinstance(episodes, dict) else None
        shown = min(horizon, length) if horizon and isinstance(length, int) else horizon
        # matplotlib only where a figure is drawn (as canvas.py): see canvas.subplots.
        from matplotlib.ticker import MaxNLocator

        fig, axes = subplots(1, len(cells), figsize=(5.5 * len(cells), 3.8), squeeze=False)
        for ax, row in zip(axes[0], cells, strict=True):
            position = {run: i for i, run in enumerate(row["runs"])}
            # True landmarks drawn just above a run's line, false ones just below.
            for events, colour, marker, offset, label in (
                (row["true"], "#2ca02c", "o", 0.15, "true landmark"),
                (row["false"], "#d62728", "x", -0.15, "false landmark"),
            ):
                if events:
                    ax.scatter(
                        [e[1] for e in events],
                        [position[e[0]] + offset for e in events],
                        c=colour,
                        marker=marker,
                        s=18,
                        alpha=0.7,
                        label=f"{label} ({len(events)})",
                    )
            ax.set_xlabel("episode after which it was identified")
            ax.set_ylabel("run")
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))
            ax.set_ylim(-0.8, max(len(row["runs"]) - 0.2, 0.2))
            ax.set_xlim(0, shown if shown else None)
            ax.set_title(algorithm_label(row["algorithm"]))
            undated = row.get("undated")
            if undated:  # a plug-in's landmarks without an episode: said, not left a blank panel
                ax.text(
                    0.5,
                    0.5,
                    f"without an episode: {undated['true']} true, {undated['false']} false\n"
                    "(no landmark_episodes for them)",
                    transform=ax.transAxes,
                    ha="center",
                    va="center",
                    fontsize=8,
                    color="0.35",
                )
            if row["true"] or row["false"]:
                legend_under(ax)
        # Above the panels' own titles (a tight bounding box keeps it in the file).
        fig.suptitle(f"Identification timeline: {domain_label(domain)}", y=1.03)
        name = f"Identification timeline: {domain_label(domain)}"
        out[name] = save(fig, directory, f"timeline_{domain}")
    return out


def figure4_cpu_pass(content: dict[str, Any], directory: Path) -> list[str]:
    """Figure 4 from the CPU pass: mean identification seconds per domain, MDD beside DDCF, with
    their bootstrap intervals (asymmetric); ``[]`` when the report has no CPU pass."""

    rows = [r for r in content.get("identification_cpu") or [] if r["source"] == "cpu pass"]
    if not rows:
        return []
    fig, ax = subplots(figsize=(7, 4))
    x = np.arange(len(rows))
    width = 0.38
    values = []
    for offset, kind, algorithm in ((-width / 2, "mdd", MDD), (width / 2, "ddcf", DDCF)):
        est = [r[f"{kind}_seconds"] for r in rows]
        mean = np.array([np.nan if e["mean"] is None else e["mean"] for e in est])
        low = np.array(
            [m if e["ci_low"] is None else e["ci_low"] for m, e in zip(mean, est, strict=True)]
        )
        high = np.array(
            [m if e["ci_high"] is None else e["ci_high"] for m, e in zip(mean, est, strict=True)]
        )
        values += [v for v in mean if math.isfinite(v)]
        ax.bar(
            x + offset,
            mean,
            width,
            yerr=np.vstack([mean - low, high - mean]),
            capsize=3,
            label=method_label(algorithm),
            color=COLOURS[algorithm],
        )
    for i, row in enumerate(rows):
        ax.annotate(row["outcome"], (x[i], 0), xytext=(0, -2), textcoords="offset points",
                    ha="center", va="top", fontsize=7)  # fmt: skip
    ax.set_xticks(x, [domain_label(r["domain"]) for r in rows], rotation=20, ha="right")
    ax.tick_params(axis="x", pad=12)
    positive = [v for v in values if v > 0]
    if positive and max(positive) / min(positive) > LOG_RATIO:
        ax.set_yscale("log")
    repeats = (content.get("cpu_pass") or {}).get("repeats")
    ax.set_ylabel("identification CPU time per run (s)")
    ax.set_title(
        f"Figure 4: CPU time of landmark identification\n(CPU pass, median of {repeats} "
        "replays per run; mean, 95% bootstrap)",
        fontsize=10,
    )
    legend_outside(ax)
    return save(fig, directory, "figure4_cpu_time")
