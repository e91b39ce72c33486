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
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl.experiments.spec import (
    ALGORITHM_TABLE,
    LEGACY_SEEDING,
    algorithm_preset,
    register_targets,
)
from landmark_rl.experiments.spec import DISCOVERY_ALGORITHMS as DISCOVERY
from landmark_rl.experiments.store import load_truth, read_manifest, stored_domain
from landmark_rl.files import directory_lock, remove_temporaries, write_text_atomically
from landmark_rl.model import DomainTruth
from landmark_rl.report import claim_rules, robustness
from landmark_rl.report.ablation import gain_table
from landmark_rl.report.ablation import render_markdown as render_gain
from landmark_rl.report.beyond import beyond_table
from landmark_rl.report.beyond import render_markdown as render_beyond
from landmark_rl.report.claim_rules import ALPHA, CLOSE_GAP_FRACTION  # noqa: F401 (re-exported)
from landmark_rl.report.context import SWEEP_MARK, context_table
from landmark_rl.report.context import render_markdown as render_context
from landmark_rl.report.continuous import is_continuous_spec, write_continuous_report
from landmark_rl.report.diagnostics import build_diagnostics, cpu_claim, replace_claim
from landmark_rl.report.diagnostics import render_markdown as render_diagnostics
from landmark_rl.report.findings import findings
from landmark_rl.report.paper import (
    ALGORITHM_LABELS,
    DOMAIN_LABELS,
    PAPER_EPISODES,
    PAPER_FIGURE_CLAIMS,
    PAPER_TABLE1,
    PAPER_TABLE2,
    PAPER_TABLE3,
)
from landmark_rl.report.plots import write_figures
from landmark_rl.report.presets import preset_table
from landmark_rl.report.presets import render_markdown as render_presets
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

#: What the report says about its intervals (every table's intervals are these).
INTERVAL_NOTE = (
    "95% BCa bootstrap intervals of the mean over runs (scipy.stats.bootstrap, 9999 resamples, "
    "fixed seed; percentile bootstrap where BCa is undefined), clipped to the quantity's range"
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
        {
            (d, a): {s.run: float(getattr(s, attr)) for s in results.runs(d, a)}
            for d in results.domains
            for a in results.algorithms
        },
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


#: What the report says about its comparisons, by the store's seeding design.
COMPARISON_NOTES = {
    "common": (
        "Seeding: common random numbers (runs of different entries with the same domain and run "
        "index share their random stream), so every comparison between two entries is paired "
        "run by run: paired bootstrap intervals of the difference and of the ratio of means, "
        "paired t-tests, Holm-adjusted within each claim (docs/semantics.md#statistics)."
    ),
    "per_algorithm": (
        "Seeding: per algorithm (results made under the former design: every entry has its own "
        "random stream, so runs of different entries are independent). Comparisons still pair "
        "runs by index, which is valid for independent runs but gains nothing from shared "
        "streams; two entries that take the same decisions still differ by seed noise here."
    ),
}


def episode_differences(spec: dict[str, Any]) -> dict[str, dict[str, int]]:
    """Domains whose episode count per run differs from the paper's: domain → ours and paper's."""
    out = {}
    for domain in spec.get("domains", []):
        ours, paper = spec.get("episodes", {}).get(domain), PAPER_EPISODES.get(domain)
        if paper is not None and ours is not None and int(ours) != int(paper):
            out[domain] = {"episodes": int(ours), "paper_episodes": int(paper)}
    return out


def episodes_note(differences: dict[str, dict[str, int]]) -> str | None:
    """The words put beside every comparison with the paper's numbers when episodes differ."""
    if not differences:
        return None
    parts = [
        f"{_dl(d)} {v['episodes']} (paper {v['paper_episodes']})" for d, v in differences.items()
    ]
    return "episodes per run differ from the paper's: " + ", ".join(parts)


def build_report(
    spec_dir: str | Path,
    *,
    margin: float = EQUIVALENCE_MARGIN,
    tie_tolerance: float = TIE_TOLERANCE,
) -> dict[str, Any]:
    """The report's content as plain data (what ``report.json`` holds).

    Args:
        spec_dir: a spec directory of a results root.
        margin: equivalence margin of every TOST, relative to the reference mean.
        tie_tolerance: relative tolerance under which two means count as equal.
    """
    spec_dir = Path(spec_dir)
    manifest = read_manifest(spec_dir)
    spec = manifest.get("spec", {})
    targets = manifest.get("targets", {})
    if isinstance(targets, dict):  # a spec's file targets: their domains are built from them
        register_targets({str(k): str(v) for k, v in targets.items()})
    # A store made before the seeding key existed used independent streams per entry.
    seeding = spec.get("seeding", LEGACY_SEEDING)
    results = Results(collect(spec_dir), spec.get("domains", ()), spec.get("algorithms", ()))
    entry_runs = spec.get("entry_runs", {})
    expected = len(spec.get("domains", ())) * sum(
        entry_runs.get(a, spec.get("runs", 0)) for a in spec.get("algorithms", ())
    )
    diagnostics = build_diagnostics(spec_dir, list(results.domains))
    repeats = (diagnostics.get("cpu_pass") or {}).get("repeats")
    ran = [a for a in results.algorithms if any(results.runs(d, a) for d in results.domains)]
    cpu = cpu_claim(diagnostics["identification_cpu"], repeats, ran)
    differences = episode_differences(spec)
    note = episodes_note(differences)
    judged = replace_claim(claims(results, seeding, margin, tie_tolerance), cpu)
    for claim in judged:
        if note and claim.get("paper_verdict") != claim_rules.NOT_COMPUTABLE:
            claim["paper_episodes_note"] = note
    content = {
        "spec_hash": manifest.get("spec_hash"),
        "name": manifest.get("name"),
        "spec": spec,
        "seeding": seeding,
        "comparisons": COMPARISON_NOTES.get(seeding, COMPARISON_NOTES["per_algorithm"]),
        "statistics": {
            "alpha": ALPHA,
            "equivalence_margin": margin,
            "tie_tolerance": tie_tolerance,
            "test": "paired t (two-sided for differences, one-sided for 'lower'/'higher'), TOST "
            "for equivalence, Holm–Bonferroni within each claim",
            "paper_test": "Welch t on the paper's Table 2 summaries (unpaired)",
        },
        "episodes_differ_from_paper": differences,
        "runs_found": results.n_runs,
        "runs_expected": expected,
        "confidence": CONFIDENCE,
        "table1": table1(load_truth(spec_dir), spec.get("domains") or results.domains),
        "table2": table2(results),
        "table3": table3(results),
        "identification": discovery_table(results),
        "what_drives_the_gain": gain_table(results),
        "discovery_presets": preset_table(results),
        "in_context": context_table(results, lambda d: stored_domain(spec_dir, d)),
        "beyond_trace_cutting": beyond_table(results),
        "intervals": INTERVAL_NOTE,
        "claims": judged,
        **diagnostics,
        "paper_figures": PAPER_FIGURE_CLAIMS,
        "robustness": robustness.build(
            spec_dir, results, spec, seeding=seeding, margin=margin, tie_tolerance=tie_tolerance
        ),
        "_results": results,
    }
    content["findings"] = findings(content)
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
    content = build_report(spec_dir)
    results: Results = content.pop("_results")
    figure_files: dict[str, list[str]] = {}
    if figures:
        figure_files = write_figures(results, content, out / "figures", spec_dir)
        figure_files.update(robustness.write_figures(content["robustness"], out / "figures"))
    content["figures"] = figure_files
    write_text_atomically(out / "report.json", json.dumps(_json_safe(content), indent=2) + "\n")
    md_path = out / "report.md"
    write_text_atomically(md_path, render_markdown(content))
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


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "–" if not math.isfinite(value) else f"{value:.{digits}f}"
    return str(value)


def _est(d: dict[str, Any], digits: int = 2) -> str:
    if not d or d.get("n", 0) == 0 or d.get("mean") is None:
        return "–"
    if "ci_method" in d:  # a bootstrap interval: asymmetric, shown as [low, high]
        if d.get("ci_low") is None:
            return f"{d['mean']:.{digits}f}"
        return f"{d['mean']:.{digits}f} [{d['ci_low']:.{digits}f}, {d['ci_high']:.{digits}f}]"
    if d.get("ci_half_width") is None:
        return f"{d['mean']:.{digits}f}"
    return f"{d['mean']:.{digits}f} ± {d['ci_half_width']:.{digits}f}"


def _dl(domain: str) -> str:
    return DOMAIN_LABELS.get(domain, domain)


def _al(algorithm: str) -> str:
    return ALGORITHM_LABELS.get(algorithm, algorithm)


def render_markdown(content: dict[str, Any]) -> str:
    """report.md from the report content."""
    spec = content.get("spec", {})
    # A spec without any of the paper's domains (MiniGrid layouts, generated maps) judges the
    # paper's claims on other domains: the paper's own evidence lines would only repeat its five.
    paper_domains = any(d in PAPER_TABLE1 for d in spec.get("domains", []))
    if paper_domains:
        about_domains = (
            "The paper's maps are not published, so our domains are reconstructions "
            "(docs/semantics.md#reconstruction): numbers are ours beside the paper's, not a match "
            "of them."
        )
        claims_heading = "## Claims of the paper"
        paper_column = (
            "*Paper's numbers*: the same rule applied to the paper's own Table 2 (means, SDs "
            "recovered from its 95% CIs, n = 50 runs) or Table 3; *not computable* where the paper "
            "prints no numbers (Figures 4 and 5)."
        )
    else:
        about_domains = "None of these domains is one of the paper's five."
        claims_heading = "## Claims of the paper, judged on these domains"
        paper_column = (
            "*Paper's numbers*: the same rule on the paper's own tables, that is on its five "
            "domains, for comparison only (the paper's own evidence lines are left out)."
        )
    statistics = content.get("statistics", {})
    margin = statistics.get("equivalence_margin", EQUIVALENCE_MARGIN)
    lines = [
        f"# Reproduction report: {content.get('name')} [{content.get('spec_hash')}]",
        "",
    ]
    if content.get("findings"):
        lines += ["## Findings", ""]
        lines += [" ".join(f["text"] for f in content["findings"]), ""]
    lines += [
        f"Runs found: {content['runs_found']} of {content['runs_expected']}. Intervals: "
        f"{content.get('intervals', INTERVAL_NOTE)} (n shown); Table 2 gives the Student-t "
        "half-width beside, the form of the paper's ±. " + about_domains,
        "",
        content.get("comparisons", COMPARISON_NOTES["per_algorithm"]),
        "",
        claims_heading,
        "",
        "*Our runs*: the rule applied to our runs, paired by run index. " + paper_column,
        "",
        f"Every test is at α = {ALPHA}; p-values are Holm-adjusted within each claim (raw p, "
        f"then the adjusted one); equivalence margin ±{margin:g} × the reference mean. A check "
        "is *inconclusive* when the runs can decide neither way (too few or too noisy): two "
        "reports of one protocol disagree only when one says *holds* and the other *does not "
        "hold*. A claim whose entries the spec did not run is *not computable*.",
        "",
        "| claim | our runs | paper's numbers | rule |",
        "|---|---|---|---|",
    ]
    for claim in content["claims"]:
        paper_text = claim.get("paper_verdict", claim_rules.NOT_COMPUTABLE)
        if claim.get("paper_episodes_note"):
            paper_text += f" ({claim['paper_episodes_note']})"
        ours_text = f"**{claim['verdict']}**"
        if claim.get("missing_entries"):
            ours_text += " (not run: " + ", ".join(claim["missing_entries"]) + ")"
        lines.append(f"| {claim['claim']} | {ours_text} | {paper_text} | {claim['rule']} |")
    lines += ["", "Evidence per domain:", ""]
    for claim in content["claims"]:
        lines.append(
            f"- **{claim['claim']}** — ours: {claim['verdict']}; paper's numbers: "
            f"{claim.get('paper_verdict', claim_rules.NOT_COMPUTABLE)}"
            + (f" ({claim['paper_note']})" if claim.get("paper_note") else "")
            + (f" ({claim['paper_test']})" if claim.get("paper_test") else "")
            + (f"; {claim['paper_episodes_note']}" if claim.get("paper_episodes_note") else "")
        )
        for check in claim["checks"]:
            lines.append("  - " + _check_text(check))
        for check in claim.get("paper_checks", []) if paper_domains else []:
            lines.append("  - paper: " + _check_text(check))
    lines += render_gain(content.get("what_drives_the_gain", []), INTERVAL_NOTE)
    lines += render_presets(content.get("discovery_presets", []))
    lines += render_context(content.get("in_context", []), content.get("seeding", "common"))
    lines += render_beyond(content.get("beyond_trace_cutting", []))
    lines += [
        "",
        "## Table 1: domains",
        "",
        "| domain | S | A | Ω | landmarks | paper S / A / Ω / landmarks | matches |",
        "|---|---:|---:|---:|---:|---|---|",
    ]
    for row in content["table1"]:
        paper = " / ".join(
            _fmt(row[f"paper_{k}"]) for k in ("states", "actions", "observations", "landmarks")
        )
        lines.append(
            f"| {_dl(row['domain'])} | {_fmt(row['states'])} | {_fmt(row['actions'])} | "
            f"{_fmt(row['observations'])} | {_fmt(row['landmarks'])} | {paper} | "
            f"{_fmt(row['matches_paper'])} |"
        )
    episodes = {d: spec.get("episodes", {})[d] for d in spec.get("domains", [])}
    lines += [
        "",
        "## Table 2: mean steps per episode",
        "",
        "Mean over all episodes of a run, then the mean over runs with its 95% BCa bootstrap "
        "interval [low, high] (clipped to ≥ 1 step), and the Student-t half-width (± t, the form "
        "of the paper's own ± 95% CI). *Paper value in our CI* uses the bootstrap interval. "
        "Success: fraction of episodes that reached a goal (bootstrap interval, clipped to "
        "[0, 1]). SarsaLandmark with no landmarks is the ablation (not in the paper). "
        f"Episodes per run: {', '.join(f'{_dl(d)} {n}' for d, n in episodes.items())}."
        + (
            f" Beside the paper's values: {episodes_note(content['episodes_differ_from_paper'])}."
            if content.get("episodes_differ_from_paper")
            else ""
        ),
        "",
        "| domain | algorithm | ours [95% bootstrap] | ± t | success | n | paper | "
        "paper value in our CI |",
        "|---|---|---:|---:|---:|---:|---:|---|",
    ]
    for row in content["table2"]:
        paper = (
            f"{row['paper_mean']:.2f} ± {row['paper_ci_half_width']:.2f}"
            if row["paper_mean"] is not None
            else "–"
        )
        lines.append(
            f"| {_dl(row['domain'])} | {_al(row['algorithm'])} | {_est(row)} | "
            f"{_fmt(row.get('t_ci_half_width'))} | {_est(row.get('success_rate', {}), 3)} | "
            f"{row['n']} | {paper} | {_fmt(row['paper_in_our_ci'])} |"
        )
    lines += _table2_wide(content["table2"], paper_domains)
    lines += _table3_lines(content) if content["table3"] else ["", NO_DISCOVERY_NOTE % "Table 3"]
    if content["identification"]:
        lines += _identification_lines(content, paper_domains)
    else:
        lines += ["", NO_DISCOVERY_NOTE % "The identification section (Figures 4 and 5)"]
    lines += render_diagnostics(content)
    robustness_lines = robustness.render(content.get("robustness"))
    if robustness_lines:
        lines += ["", *robustness_lines]
    figures = content.get("figures", {})
    if figures:
        lines += ["", "## Figures", ""]
        for name, files in figures.items():
            png = next((f for f in files if f.endswith(".png")), None)
            if png:
                lines += [f"### {name}", "", f"![{name}]({png})", ""]
    return "\n".join(lines).rstrip() + "\n"


#: The line that stands for a section of the discovery methods in a report of a spec without
#: them (an empty table would say nothing).
NO_DISCOVERY_NOTE = (
    "*%s is left out: the spec has no MDD or DDCF runs (sarsa_landmark_mdd, sarsa_landmark_ddcf).*"
)


def _table3_lines(content: dict[str, Any]) -> list[str]:
    lines = [
        "",
        "## Table 3: concepts used by the DD search",
        "",
        "|C|: concepts seen (MDD searches all of them); |C_f|: the filtered set DDCF searches. "
        "Means over the DD searches of a run, then over runs, with 95% BCa bootstrap intervals.",
        "",
        "| domain | MDD \\|C\\| | paper MDD | DDCF \\|C_f\\| | paper DDCF | DDCF \\|C\\| | "
        "DDCF \\|C_f\\| / \\|C\\| [paired] | paper DDCF / MDD |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for row in content["table3"]:
        lines.append(
            f"| {_dl(row['domain'])} | {_est(row['mdd_searched_concepts'], 1)} | "
            f"{_fmt(row['paper_mdd'])} | {_est(row['ddcf_searched_concepts'], 1)} | "
            f"{_fmt(row['paper_ddcf'])} | {_est(row['ddcf_concepts'], 1)} | "
            f"{_interval_text(row.get('ddcf_searched_fraction'), 2)} | "
            f"{_fmt(row.get('paper_ddcf_over_mdd'))} |"
        )
    lines += [
        "",
        "DDCF searches a filtered subset C_f of the concepts C it has seen (Algorithm 2), so "
        '|C_f| ≤ |C| by construction: "DDCF uses fewer concepts" cannot fail and is not '
        "judged as a claim; the table measures the size of the reduction instead (the paper's "
        "own DDCF |C_f| / MDD |C| beside).",
    ]
    return lines


def _identification_lines(content: dict[str, Any], paper_domains: bool) -> list[str]:
    lines = [
        "",
        "## Identification: CPU time, precision, recall (Figures 4 and 5)",
        "",
        ("Paper: " if paper_domains else "The paper, on its five domains: ")
        + f"{content['paper_figures']['figure4']} {content['paper_figures']['figure5']}",
        "",
        "Means over runs with 95% BCa bootstrap intervals, clipped to the quantity's range "
        "(precision and recall in [0, 1], seconds and counts ≥ 0).",
        "",
        "| domain | method | CPU seconds | precision | recall | landmarks identified |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for row in content["identification"]:
        lines.append(
            f"| {_dl(row['domain'])} | {_al(row['algorithm'])} | "
            f"{_est(row['identification_cpu_seconds'], 3)} | {_est(row['precision'])} | "
            f"{_est(row['recall'])} | {_est(row['landmarks'], 1)} |"
        )
    return lines


def _table2_wide(rows: list[dict[str, Any]], paper_domains: bool = True) -> list[str]:
    """Table 2 in the paper's layout (one row per domain, one column per algorithm)."""
    algorithms = list(dict.fromkeys(r["algorithm"] for r in rows))
    domains = list(dict.fromkeys(r["domain"] for r in rows))
    if not rows:
        return []
    cells = {(r["domain"], r["algorithm"]): r for r in rows}
    lines = [
        "",
        "In the paper's layout (ours, with the paper's mean in parentheses):"
        if paper_domains
        else "In the paper's layout (one row per domain):",
        "",
        "| domain | " + " | ".join(_al(a) for a in algorithms) + " |",
        "|---|" + "---:|" * len(algorithms),
    ]
    for domain in domains:
        out = []
        for algorithm in algorithms:
            row = cells.get((domain, algorithm))
            if row is None:
                out.append("–")
                continue
            paper = f" ({row['paper_mean']:.2f})" if row["paper_mean"] is not None else ""
            out.append(_est(row, 1) + paper)
        lines.append(f"| {_dl(domain)} | " + " | ".join(out) + " |")
    return lines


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


def _p_text(p: float | None) -> str:
    if p is None:
        return "–"
    return "< 0.001" if p < 0.001 else f"= {p:.3f}"


def _interval_text(d: dict[str, Any] | None, digits: int = 2, signed: bool = False) -> str:
    if not d or d.get("mean") is None:
        return "–"
    f = f"{{:{'+' if signed else ''}.{digits}f}}"
    text = f.format(d["mean"])
    if d.get("ci_low") is not None and d.get("ci_high") is not None:
        text += f" [{f.format(d['ci_low'])}, {f.format(d['ci_high'])}]"
    return text


def _check_text(check: dict[str, Any]) -> str:
    """One line of evidence: the two means, the effect (difference and ratio with intervals),
    the raw and Holm-adjusted p, and the outcome."""
    domain = _dl(check["domain"])
    if "missing" in check:
        no_value = check.get("no_value", [])
        reasons = []
        if not_run := [e for e in check["missing"] if e not in no_value]:
            reasons.append(f"not run: {', '.join(not_run)}")
        if no_value:
            reasons.append(f"no run gave a value: {', '.join(no_value)}")
        return f"{domain}: not computable ({'; '.join(reasons)})"
    if "ratio_ci_low" in check:  # the CPU claim (diagnostics.cpu_claim)
        return _cpu_check_text(check)
    # A report.json written before paired checks names the sides differently.
    first = check.get("first") or check.get("better") or check.get("algorithm", "?")
    second = check.get("second") or check.get("worse") or check.get("versus", LANDMARK)
    mean_first = _first_present(check, "mean_first", "mean_better", "mean_automatic")
    mean_second = _first_present(check, "mean_second", "mean_worse", "mean_sarsa_landmark")
    what = check.get("attribute", "mean steps")
    effect = check.get("effect") or {}
    parts = [
        f"{domain}: {what} {_al(first)} {_g(mean_first)} vs {_al(second)} {_g(mean_second)}",
        f"difference {_interval_text(effect.get('difference'), 2, signed=True)}",
        f"ratio {_interval_text(effect.get('ratio'), 3)}",
    ]
    if check.get("relation") == "close":
        parts.append(
            f"margin {_fmt(check.get('margin'))} (gap closed {_fmt(check.get('gap_closed'))})"
        )
    elif check.get("relation") == "equivalent":
        parts.append(f"margin ±{_fmt(check.get('margin'))}")
    key = "p_equivalence" if check.get("relation") == "equivalent" else "p_value"
    label = "TOST p" if key == "p_equivalence" else "p"
    parts.append(
        f"{label} {_p_text(check.get(key))} (Holm {_p_text(check.get(f'{key}_adjusted'))})"
    )
    if check.get("relation") == "equivalent":
        parts.append(
            f"difference p {_p_text(check.get('p_value'))} "
            f"(Holm {_p_text(check.get('p_value_adjusted'))})"
        )
    return "; ".join(parts) + f": {check.get('outcome', 'n/a')}"


def _g(value: Any) -> str:
    return "–" if not isinstance(value, (int, float)) else f"{value:.4g}"


def _first_present(check: dict[str, Any], *keys: str) -> Any:
    return next((check[k] for k in keys if check.get(k) is not None), None)


def _cpu_check_text(check: dict[str, Any]) -> str:
    ratio = {
        "mean": check.get("ratio"),
        "ci_low": check.get("ratio_ci_low"),
        "ci_high": check.get("ratio_ci_high"),
    }
    text = (
        f"{_dl(check['domain'])}: identification CPU DDCF / MDD {_interval_text(ratio, 2)} "
        f"({check.get('source', '')})"
    )
    for i, outcome in enumerate(check.get("pass_outcomes") or [], start=1):
        text += f"; pass {i}: {outcome}"
    return text + f": {check.get('outcome')}"
