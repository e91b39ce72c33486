"""report.md from the report's content (what report.json holds).

:func:`render_markdown` takes the plain data :meth:`~landmark_rl.report.build.ReportContent.
to_json` gives (or a committed report.json read back), so a report can be rendered again from
its JSON alone.
"""

from __future__ import annotations

from typing import Any

from landmark_rl.report import claim_rules, robustness
from landmark_rl.report.ablation import render_markdown as render_gain
from landmark_rl.report.beyond import render_markdown as render_beyond
from landmark_rl.report.claim_rules import ALPHA
from landmark_rl.report.context import render_markdown as render_context
from landmark_rl.report.diagnostics import render_markdown as render_diagnostics
from landmark_rl.report.formats import (
    algorithm_label,
    domain_label,
    estimate,
    interval,
    p_value,
    value,
)
from landmark_rl.report.paper import PAPER_TABLE1
from landmark_rl.report.presets import render_markdown as render_presets
from landmark_rl.report.results import LANDMARK
from landmark_rl.report.stats import EQUIVALENCE_MARGIN

#: What the report says about its intervals (every table's intervals are these).
INTERVAL_NOTE = (
    "95% BCa bootstrap intervals of the mean over runs (scipy.stats.bootstrap, 9999 resamples, "
    "fixed seed; percentile bootstrap where BCa is undefined), clipped to the quantity's range"
)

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


def episodes_note(differences: dict[str, dict[str, int]]) -> str | None:
    """The words put beside every comparison with the paper's numbers when episodes differ."""
    if not differences:
        return None
    parts = [
        f"{domain_label(d)} {v['episodes']} (paper {v['paper_episodes']})"
        for d, v in differences.items()
    ]
    return "episodes per run differ from the paper's: " + ", ".join(parts)


def _partial_scope(claim: dict[str, Any], domains: list[str]) -> str:
    """For a claim "on every domain" judged on some of the paper's domains only: which ones ran,
    so that "holds" is not read as the paper's five."""
    every = str(claim.get("scope", "")).endswith("domain(s) with results")
    if not every or not any(d in PAPER_TABLE1 for d in domains):
        return ""
    ran = [d for d in domains if d in PAPER_TABLE1]
    if len(ran) == len(PAPER_TABLE1):
        return ""
    missing = len(PAPER_TABLE1) - len(ran)
    return (
        f" (on {', '.join(ran)} only: {missing} of the paper's {len(PAPER_TABLE1)} domains not run)"
    )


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
        ours_text += _partial_scope(claim, spec.get("domains", []))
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
            value(row[f"paper_{k}"]) for k in ("states", "actions", "observations", "landmarks")
        )
        lines.append(
            f"| {domain_label(row['domain'])} | {value(row['states'])} | {value(row['actions'])} | "
            f"{value(row['observations'])} | {value(row['landmarks'])} | {paper} | "
            f"{value(row['matches_paper'])} |"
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
        f"Episodes per run: {', '.join(f'{domain_label(d)} {n}' for d, n in episodes.items())}."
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
            f"| {domain_label(row['domain'])} | {algorithm_label(row['algorithm'])} | "
            f"{estimate(row)} | "
            f"{value(row.get('t_ci_half_width'))} | {estimate(row.get('success_rate', {}), 3)} | "
            f"{row['n']} | {paper} | {value(row['paper_in_our_ci'])} |"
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
            f"| {domain_label(row['domain'])} | {estimate(row['mdd_searched_concepts'], 1)} | "
            f"{value(row['paper_mdd'])} | {estimate(row['ddcf_searched_concepts'], 1)} | "
            f"{value(row['paper_ddcf'])} | {estimate(row['ddcf_concepts'], 1)} | "
            f"{interval(row.get('ddcf_searched_fraction'), 2)} | "
            f"{value(row.get('paper_ddcf_over_mdd'))} |"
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
            f"| {domain_label(row['domain'])} | {algorithm_label(row['algorithm'])} | "
            f"{estimate(row['identification_cpu_seconds'], 3)} | {estimate(row['precision'])} | "
            f"{estimate(row['recall'])} | {estimate(row['landmarks'], 1)} |"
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
        "| domain | " + " | ".join(algorithm_label(a) for a in algorithms) + " |",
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
            out.append(estimate(row, 1) + paper)
        lines.append(f"| {domain_label(domain)} | " + " | ".join(out) + " |")
    return lines


def _check_text(check: dict[str, Any]) -> str:
    """One line of evidence: the two means, the effect (difference and ratio with intervals),
    the raw and Holm-adjusted p, and the outcome."""
    domain = domain_label(check["domain"])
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
        f"{domain}: {what} {algorithm_label(first)} {_four_digits(mean_first)} vs "
        f"{algorithm_label(second)} {_four_digits(mean_second)}",
        f"difference {interval(effect.get('difference'), 2, signed=True)}",
        f"ratio {interval(effect.get('ratio'), 3)}",
    ]
    if check.get("relation") == "close":
        parts.append(
            f"margin {value(check.get('margin'))} (gap closed {value(check.get('gap_closed'))})"
        )
    elif check.get("relation") == "equivalent":
        parts.append(f"margin ±{value(check.get('margin'))}")
    key = "p_equivalence" if check.get("relation") == "equivalent" else "p_value"
    label = "TOST p" if key == "p_equivalence" else "p"
    parts.append(
        f"{label} {p_value(check.get(key))} (Holm {p_value(check.get(f'{key}_adjusted'))})"
    )
    if check.get("relation") == "equivalent":
        parts.append(
            f"difference p {p_value(check.get('p_value'))} "
            f"(Holm {p_value(check.get('p_value_adjusted'))})"
        )
    return "; ".join(parts) + f": {check.get('outcome', 'n/a')}"


def _four_digits(value: Any) -> str:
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
        f"{domain_label(check['domain'])}: identification CPU DDCF / MDD {interval(ratio, 2)} "
        f"({check.get('source', '')})"
    )
    for i, outcome in enumerate(check.get("pass_outcomes") or [], start=1):
        text += f"; pass {i}: {outcome}"
    return text + f": {check.get('outcome')}"
