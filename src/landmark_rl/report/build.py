"""Build the reproduction report from whatever runs a results directory holds.

``write_report(spec_dir)`` writes ``report.md``, ``report.json`` and ``figures/*.png|svg`` into the
spec directory (or ``out_dir``): Table 1 (our models against the paper), Table 2 (mean steps per
episode with a 95% bootstrap interval and the Student-t half-width, n, the paper's value and
whether it lies in our interval; the ablation ``sarsa_landmark_none`` beside the paper's four),
"What drives the gain" (:mod:`landmark_rl.report.ablation`), Table 3 (concept counts), Figure 4
(identification CPU time), Figure 5 (precision and recall), learning curves with 95% bands, the
domain figures, and the paper's claims, each with a verdict on our runs and one by the same rule
on the paper's own numbers (:mod:`landmark_rl.report.claim_rules`). Every interval of a table is
a bootstrap interval clipped to its quantity's range (:data:`RANGES`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl.experiments.spec import (
    ALGORITHM_TABLE,
    algorithm_preset,
    register_targets,
)
from landmark_rl.experiments.spec import DISCOVERY_ALGORITHMS as DISCOVERY
from landmark_rl.experiments.store import stored_domain
from landmark_rl.files import directory_lock, remove_temporaries, write_text_atomically
from landmark_rl.model import DomainTruth
from landmark_rl.report import claim_rules, robustness
from landmark_rl.report.ablation import gain_table
from landmark_rl.report.beyond import beyond_table
from landmark_rl.report.claim_rules import ALPHA, CLOSE_GAP_FRACTION  # noqa: F401 (re-exported)
from landmark_rl.report.context import SWEEP_MARK, context_table
from landmark_rl.report.continuous import is_continuous_spec, write_continuous_report
from landmark_rl.report.data import SweepData
from landmark_rl.report.diagnostics import build_diagnostics, cpu_claim, replace_claim
from landmark_rl.report.findings import findings
from landmark_rl.report.paper import (
    PAPER_EPISODES,
    PAPER_FIGURE_CLAIMS,
    PAPER_TABLE1,
    PAPER_TABLE2,
    PAPER_TABLE3,
)
from landmark_rl.report.plots import write_figures
from landmark_rl.report.presets import preset_table
from landmark_rl.report.render import (
    COMPARISON_NOTES,
    INTERVAL_NOTE,
    episodes_note,
    render_markdown,
)
from landmark_rl.report.results import (  # noqa: F401 (re-exported)
    AUTOMATIC,
    DDCF,
    LANDMARK,
    MDD,
    NO_LANDMARKS,
    RANGES,
    SARSA,
    Results,
    RunSummary,
    collect,
)
from landmark_rl.report.stats import (
    CONFIDENCE,
    EQUIVALENCE_MARGIN,
    TIE_TOLERANCE,
    paired_comparison,
)

# ----------------------------------------------------------------------------- tables


def table1(truth: Mapping[str, DomainTruth], domains: Iterable[str]) -> list[dict[str, Any]]:
    """Our models' |S|, |A|, |Ω|, landmark states (as stored with the sweep: ``truth``) beside the
    paper's Table 1."""
    rows = []
    for domain in domains:
        row: dict[str, Any] = {"domain": domain}
        model = truth.get(domain)
        ours = (
            {}
            if model is None
            else {
                "states": model.n_states,
                "actions": model.n_actions,
                "observations": model.n_observations,
                "landmarks": len(model.landmark_states),
            }
        )
        paper = PAPER_TABLE1.get(domain, {})
        for key in ("states", "actions", "observations", "landmarks"):
            row[key] = ours.get(key)
            row[f"paper_{key}"] = paper.get(key)
        # A domain the paper does not have (a generated map, a MiniGrid layout) has nothing to
        # match: None, shown as "–", not "no".
        row["matches_paper"] = (
            (bool(ours) and all(ours[k] == paper.get(k) for k in ours)) if paper else None
        )
        rows.append(row)
    return rows


def table2(results: Results) -> list[dict[str, Any]]:
    """Mean steps per episode over all episodes of a run, mean and 95% interval over runs.

    ``ci_low``/``ci_high`` are the bootstrap interval (:data:`INTERVAL_NOTE`), which decides
    ``paper_in_our_ci``; ``t_ci_half_width`` is the Student-t half-width, the form of the paper's
    ± (for comparison). ``success_rate`` is the fraction of episodes that reached a goal.
    """
    rows = []
    for domain in results.domains:
        for algorithm in results.algorithms:
            if SWEEP_MARK in algorithm:
                continue  # the [sweep] entries are in the section "In context"
            est = results.interval(domain, algorithm, "mean_steps")
            if est.n == 0:
                continue
            t_est = results.estimate(domain, algorithm, "mean_steps")
            paper = PAPER_TABLE2.get(domain, {}).get(algorithm)
            rows.append(
                {
                    "domain": domain,
                    "algorithm": algorithm,
                    # "paper" / "improved" for the discovery algorithms, None for the others
                    "discovery_preset": (
                        algorithm_preset(algorithm)[1] if algorithm in DISCOVERY else None
                    ),
                    **est.to_dict(),
                    "t_ci_half_width": _finite_or_none(t_est.half_width),
                    "success_rate": results.interval(domain, algorithm, "success_rate").to_dict(),
                    "paper_mean": paper[0] if paper else None,
                    "paper_ci_half_width": paper[1] if paper else None,
                    "paper_in_our_ci": est.contains(paper[0]) if paper else None,
                }
            )
    return rows


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def table3(results: Results) -> list[dict[str, Any]]:
    """Concepts of the DD search: |C| (all concepts) and |C_f| (searched set) for MDD and DDCF.

    The paper's Table 3 reports MDD's |C| and DDCF's |C_f| (for MDD the two are the same).
    """
    rows = []
    for domain in results.domains:
        row: dict[str, Any] = {"domain": domain}
        found = False
        for algorithm, kind in ((MDD, "mdd"), (DDCF, "ddcf")):
            c = results.interval(domain, algorithm, "concepts")
            cf = results.interval(domain, algorithm, "filtered_concepts")
            found |= cf.n > 0
            row[f"{kind}_concepts"] = c.to_dict()
            row[f"{kind}_searched_concepts"] = cf.to_dict()
            row[f"paper_{kind}"] = PAPER_TABLE3.get(domain, {}).get(kind)
        # DDCF searches a filtered subset C_f of its concepts C (Algorithm 2), so |C_f| ≤ |C| by
        # construction: the report measures the size of the reduction, it does not test it.
        searched = results.values(domain, DDCF, "filtered_concepts")
        seen = results.values(domain, DDCF, "concepts")
        if len(searched) and len(searched) == len(seen):
            row["ddcf_searched_fraction"] = paired_comparison(searched, seen).ratio.to_dict()
        paper = PAPER_TABLE3.get(domain)
        row["paper_ddcf_over_mdd"] = paper["ddcf"] / paper["mdd"] if paper else None
        if found:
            rows.append(row)
    return rows


def discovery_table(results: Results) -> list[dict[str, Any]]:
    """Identification CPU time, precision, recall and landmark counts (Figures 4 and 5)."""
    rows = []
    # Plug-in entries (not in the seeding table) that return identified landmarks are scored too.
    scored = [
        a
        for a in results.algorithms
        if a not in ALGORITHM_TABLE
        and SWEEP_MARK not in a
        and any(
            math.isfinite(r.precision) or math.isfinite(r.recall)
            for d in results.domains
            for r in results.runs(d, a)
        )
    ]
    for domain in results.domains:
        for algorithm in (*AUTOMATIC, *scored):
            if not results.runs(domain, algorithm):
                continue
            rows.append(
                {
                    "domain": domain,
                    "algorithm": algorithm,
                    "identification_cpu_seconds": results.interval(
                        domain, algorithm, "identification_cpu_seconds"
                    ).to_dict(),
                    "precision": results.interval(domain, algorithm, "precision").to_dict(),
                    "recall": results.interval(domain, algorithm, "recall").to_dict(),
                    "landmarks": results.interval(domain, algorithm, "landmarks").to_dict(),
                }
            )
    return rows


# ----------------------------------------------------------------------------- claims


def paired_runs(
    results: Results,
    attr: str,
    seeding: str = "common",
    margin: float = EQUIVALENCE_MARGIN,
    tie_tolerance: float = TIE_TOLERANCE,
) -> claim_rules.PairedRuns:
    """One quantity of every (domain, entry) of the results, by run index, for paired checks."""
    return claim_rules.PairedRuns(
        {(d, a): results.by_run(d, a, attr) for d in results.domains for a in results.algorithms},
        margin=margin,
        tie_tolerance=tie_tolerance,
        seeding=seeding,
    )


def _attribute_claim(
    source: claim_rules.PairedRuns,
    domains: list[str],
    cid: str,
    text: str,
    rule: str,
    attr: str,
    relation: str,
    majority: bool = False,
) -> dict[str, Any]:
    checks = [
        claim_rules.compare_check(source, d, DDCF, MDD, relation, attribute=attr) for d in domains
    ]
    claim_rules.judge_family(checks, source.tie_tolerance)
    judge = claim_rules.majority_verdict if majority else claim_rules.verdict
    return {
        "id": cid,
        "claim": text,
        "rule": rule,
        "scope": f"{len(domains)} domain(s) with results",
        "verdict": judge(checks),
        "missing_entries": claim_rules.missing_entries(checks),
        "test": source.test,
        "checks": checks,
    }


def claims(
    results: Results,
    seeding: str = "common",
    margin: float = EQUIVALENCE_MARGIN,
    tie_tolerance: float = TIE_TOLERANCE,
) -> list[dict[str, Any]]:
    """The paper's qualitative claims (docs/semantics.md#claims), each with verdict and evidence.

    Every check is paired by run index, Holm-adjusted within its claim and tie-safe
    (:mod:`landmark_rl.report.claim_rules`). Concept counts are not a claim: DDCF's searched set
    is a subset of its concept set by construction (Algorithm 2), so "fewer" could not fail;
    Table 3 measures the reduction instead (:func:`table3`).
    """
    domains = list(results.domains)

    def source(attr: str) -> claim_rules.PairedRuns:
        return paired_runs(results, attr, seeding, margin, tie_tolerance)

    out = claim_rules.step_claims(source("mean_steps"), domains)
    higher = (
        f"higher for DDCF and the one-sided paired test rejects 'not higher' (p < {ALPHA}, "
        "Holm-adjusted); fails when equal (tie-safe), equivalent (TOST ±margin) or significantly "
        "lower; otherwise inconclusive"
    )
    out.append(
        _attribute_claim(
            source("identification_cpu_seconds"),
            domains,
            "ddcf_less_cpu",
            "DDCF needs less identification CPU time than MDD on every domain (Figure 4).",
            "mean identification CPU seconds (in-sweep) lower for DDCF, one-sided paired test "
            f"p < {ALPHA} (Holm-adjusted)",
            "identification_cpu_seconds",
            "lower",
        )
    )
    out.append(
        _attribute_claim(
            source("precision"),
            domains,
            "ddcf_more_precise",
            "DDCF is more precise than MDD on every domain (Figure 5a).",
            "mean precision (runs that identified nothing left out, pairs with one left out "
            "dropped) " + higher,
            "precision",
            "higher",
        )
    )
    out.append(
        _attribute_claim(
            source("recall"),
            domains,
            "ddcf_recall_generally_higher",
            "DDCF's recall is generally higher than MDD's (Figure 5b).",
            "mean recall " + higher + "; the claim holds on more than half of the domains and "
            "fails when at least half fail",
            "recall",
            "higher",
            majority=True,
        )
    )
    return claim_rules.add_paper_verdicts(out, domains)


# ----------------------------------------------------------------------------- writing


def episode_differences(spec: dict[str, Any]) -> dict[str, dict[str, int]]:
    """Domains whose episode count per run differs from the paper's: domain → ours and paper's."""
    out = {}
    for domain in spec.get("domains", []):
        ours, paper = spec.get("episodes", {}).get(domain), PAPER_EPISODES.get(domain)
        if paper is not None and ours is not None and int(ours) != int(paper):
            out[domain] = {"episodes": int(ours), "paper_episodes": int(paper)}
    return out


#: One row of a table or one entry of a section, as report.json holds it.
Row = dict[str, Any]


@dataclass
class ReportContent:
    """The content of a report: what report.json holds, one field per top-level key, in the
    order written. Rows are plain data (numbers, strings, lists, dicts; non-finite numbers
    become ``null`` when written).

    Attributes:
        spec_hash, name, spec: the spec directory's manifest.
        seeding: the seeding design, and ``comparisons`` what it means for the comparisons.
        statistics: the tests' settings (alpha, equivalence margin, tie tolerance, tests).
        episodes_differ_from_paper: domain → our and the paper's episodes per run, where they
            differ.
        runs_found, runs_expected: runs stored and runs the spec asks for (its own domains).
        confidence: the intervals' confidence level; ``intervals`` says how they are made.
        table1, table2, table3, identification: Table 1, Table 2, Table 3, Figures 4-5's rows.
        what_drives_the_gain, discovery_presets, in_context, beyond_trace_cutting: those
            sections' rows.
        claims: the paper's claims with verdicts and evidence.
        cpu_split, oracle, identification_timeline, identification_cpu, cpu_pass: the
            diagnostics (:func:`~landmark_rl.report.diagnostics.build_diagnostics`).
        paper_figures: what the paper says of Figures 4 and 5.
        robustness: the section over layouts (``None`` without [layouts] runs).
        findings: the sentences report.md opens with (built from the rest).
        figures: figure name → files, once written.
    """

    spec_hash: str | None
    name: str | None
    spec: dict[str, Any]
    seeding: str
    comparisons: str
    statistics: dict[str, Any]
    episodes_differ_from_paper: dict[str, dict[str, int]]
    runs_found: int
    runs_expected: int
    confidence: float
    table1: list[Row]
    table2: list[Row]
    table3: list[Row]
    identification: list[Row]
    what_drives_the_gain: list[Row]
    discovery_presets: list[Row]
    in_context: list[Row]
    beyond_trace_cutting: list[Row]
    intervals: str
    claims: list[Row]
    cpu_split: dict[str, Any]
    oracle: list[Row]
    identification_timeline: list[Row]
    identification_cpu: list[Row]
    cpu_pass: dict[str, Any] | None
    paper_figures: dict[str, str]
    robustness: dict[str, Any] | None
    findings: list[Row] = field(default_factory=list)
    figures: dict[str, list[str]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The content as one dict in report.json's key order (shallow: the rows are shared)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def build_report(
    spec_dir: str | Path | SweepData,
    *,
    margin: float = EQUIVALENCE_MARGIN,
    tie_tolerance: float = TIE_TOLERANCE,
) -> ReportContent:
    """The report's content (what ``report.json`` holds).

    Args:
        spec_dir: a spec directory of a results root, or its data already read
            (:meth:`SweepData.load <landmark_rl.report.data.SweepData.load>`).
        margin: equivalence margin of every TOST, relative to the reference mean.
        tie_tolerance: relative tolerance under which two means count as equal.
    """
    sweep = spec_dir if isinstance(spec_dir, SweepData) else SweepData.load(spec_dir)
    manifest, spec, seeding, results = sweep.manifest, sweep.spec, sweep.seeding, sweep.results
    targets = manifest.get("targets", {})
    if isinstance(targets, dict):  # a spec's file targets: their domains are built from them
        register_targets({str(k): str(v) for k, v in targets.items()})
    entry_runs = spec.get("entry_runs", {})
    expected = len(spec.get("domains", ())) * sum(
        entry_runs.get(a, spec.get("runs", 0)) for a in spec.get("algorithms", ())
    )
    diagnostics = build_diagnostics(sweep)
    repeats = (diagnostics.get("cpu_pass") or {}).get("repeats")
    ran = [a for a in results.algorithms if any(results.runs(d, a) for d in results.domains)]
    cpu = cpu_claim(diagnostics["identification_cpu"], repeats, ran)
    differences = episode_differences(spec)
    note = episodes_note(differences)
    judged = replace_claim(claims(results, seeding, margin, tie_tolerance), cpu)
    for claim in judged:
        if note and claim.get("paper_verdict") != claim_rules.NOT_COMPUTABLE:
            claim["paper_episodes_note"] = note
    content = ReportContent(
        spec_hash=manifest.get("spec_hash"),
        name=manifest.get("name"),
        spec=spec,
        seeding=seeding,
        comparisons=COMPARISON_NOTES.get(seeding, COMPARISON_NOTES["per_algorithm"]),
        statistics={
            "alpha": ALPHA,
            "equivalence_margin": margin,
            "tie_tolerance": tie_tolerance,
            "test": "paired t (two-sided for differences, one-sided for 'lower'/'higher'), TOST "
            "for equivalence, Holm–Bonferroni within each claim",
            "paper_test": "Welch t on the paper's Table 2 summaries (unpaired)",
        },
        episodes_differ_from_paper=differences,
        runs_found=results.n_runs,
        runs_expected=expected,
        confidence=CONFIDENCE,
        table1=table1(sweep.truth, spec.get("domains") or results.domains),
        table2=table2(results),
        table3=table3(results),
        identification=discovery_table(results),
        what_drives_the_gain=gain_table(results),
        discovery_presets=preset_table(results, sweep.cpu_pass),
        in_context=context_table(results, lambda d: stored_domain(sweep.spec_dir, d)),
        beyond_trace_cutting=beyond_table(results),
        intervals=INTERVAL_NOTE,
        claims=judged,
        cpu_split=diagnostics["cpu_split"],
        oracle=diagnostics["oracle"],
        identification_timeline=diagnostics["identification_timeline"],
        identification_cpu=diagnostics["identification_cpu"],
        cpu_pass=diagnostics["cpu_pass"],
        paper_figures=PAPER_FIGURE_CLAIMS,
        robustness=robustness.build(sweep, margin=margin, tie_tolerance=tie_tolerance),
    )
    content.findings = findings(content.to_dict())
    return content


def write_report(
    spec_dir: str | Path, out_dir: str | Path | None = None, figures: bool = True
) -> Path:
    """Write report.md, report.json and figures/ of one spec directory; returns report.md.

    A spec of continuous ``gym_`` domains gets its own report
    (:func:`~landmark_rl.report.continuous.write_continuous_report`): there is no ground truth,
    no paper number and no MDD to compare there.
    """
    spec_dir = Path(spec_dir)
    if is_continuous_spec(spec_dir):
        return write_continuous_report(spec_dir, out_dir, figures=figures)
    out = Path(out_dir) if out_dir is not None else spec_dir
    out.mkdir(parents=True, exist_ok=True)
    # One writer per directory: a sweep or another report there is refused, not raced; then the
    # temporary files a killed report left behind are removed (no live writer can own them).
    with directory_lock(spec_dir), directory_lock(out):
        remove_temporaries(out, ".*.tmp")
        remove_temporaries(out / "figures", ".*.tmp")
        return _write_report_locked(spec_dir, out, figures)


def _write_report_locked(spec_dir: Path, out: Path, figures: bool) -> Path:
    sweep = SweepData.load(spec_dir)
    content = build_report(sweep)
    if figures:
        content.figures = write_figures(sweep.results, content.to_dict(), out / "figures", spec_dir)
        content.figures.update(robustness.write_figures(content.robustness, out / "figures"))
    data = content.to_dict()
    write_text_atomically(out / "report.json", json.dumps(_json_safe(data), indent=2) + "\n")
    md_path = out / "report.md"
    write_text_atomically(md_path, render_markdown(data))
    return md_path


def _json_safe(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def out_of_range(content: dict[str, Any]) -> list[str]:
    """Every interval of the report content that leaves its quantity's range (:data:`RANGES`).

    Returns one line per offending interval (empty when all are in range): Table 2 (mean steps,
    success rate), Table 3 (concept counts), identification (seconds, precision, recall,
    landmarks) and the gain ladder (mean steps).
    """
    found: list[tuple[str, str, dict[str, Any]]] = []
    for row in content.get("table2", []):
        where = f"table2 {row['domain']} {row['algorithm']}"
        found += [(where, "mean_steps", row), (where, "success_rate", row.get("success_rate"))]
    for row in content.get("table3", []):
        for kind in ("mdd", "ddcf"):
            for key in ("concepts", "searched_concepts"):
                found.append((f"table3 {row['domain']}", "concepts", row.get(f"{kind}_{key}")))
    for row in content.get("identification", []):
        where = f"identification {row['domain']} {row['algorithm']}"
        for key in ("identification_cpu_seconds", "precision", "recall", "landmarks"):
            found.append((where, key, row.get(key)))
    for row in content.get("what_drives_the_gain", []):
        for algorithm, cell in row.get("steps", {}).items():
            found.append((f"gain {row['domain']} {algorithm}", "mean_steps", cell))
    problems = []
    for where, key, cell in found:
        if not cell:
            continue
        lo, hi = RANGES[key]
        for end in ("ci_low", "mean", "ci_high"):
            value = cell.get(end)
            if value is not None and not lo <= value <= hi:
                problems.append(f"{where}: {key} {end} = {value} outside [{lo}, {hi}]")
    return problems
