"""Robustness over layouts: each effect's distribution over a sample of Table-1-exact layouts.

A spec's ``[layouts]`` section runs every algorithm on layouts drawn from each domain's pool
(:mod:`landmark_rl.domains.layout_pools`), fewer runs per layout than on the committed map. For
each domain this module gives, over those layouts:

* the paired effects (per layout: the mean of the per-run differences treatment − reference
  with its paired bootstrap interval, and the ratio of the means with its interval; runs of one
  layout share their seeds across algorithms, so the pairs are common random numbers):
  SarsaLandmark − Sarsa(λ), SarsaLandmark − no landmarks, every automatic entry (MDD, DDCF, both
  presets) − no landmarks and − SarsaLandmark;
* the fraction of layouts on which each of the paper's claims on steps holds (and on which it
  does not hold, or is inconclusive), by the headline's own rules
  (:data:`landmark_rl.report.claim_rules.STEP_CLAIMS`: paired tests, Holm within the claim, TOST
  for equivalence; judged with the layout in its domain's place);
* the committed map's value and verdict on its first ``runs`` runs (as many as each layout has,
  so both are judged on the same n), and where that value falls among the layouts' (the fraction
  of layouts with a smaller effect): is the committed map's verdict typical (the verdict most
  layouts give)? Fewer runs per layout mean fewer significant verdicts: read the fractions
  together with the distribution of the effects, which does not depend on n.

The figure per domain shows the ratio (one dot per layout, its interval as a bar, the committed
map marked): the layouts' step counts differ by several times, and a ratio compares them.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl import paper
from landmark_rl.domains.layout_pools import base_domain, parse_layout_name
from landmark_rl.report import claim_rules
from landmark_rl.report.canvas import legend_below, save, style, subplots
from landmark_rl.report.data import SweepData
from landmark_rl.report.formats import number, percent
from landmark_rl.report.results import DDCF, LANDMARK, MDD, NO_LANDMARKS, SARSA, Results
from landmark_rl.report.stats import EQUIVALENCE_MARGIN, TIE_TOLERANCE, paired_comparison

#: Automatic entries, both presets, in the order the tables list them.
AUTOMATIC_ENTRIES = (MDD, DDCF, f"{MDD}_improved", f"{DDCF}_improved")
#: Bootstrap resamples per layout comparison (n is a handful of runs; 2000 keep a 95% interval's
#: ends stable to about 1% of its width while the whole section stays a few seconds).
RESAMPLES = 2000


def comparisons(algorithms: list[str]) -> list[tuple[str, str, str]]:
    """(id, treatment, reference) of every paired effect the algorithms present allow."""
    out = [
        ("landmark_minus_sarsa", LANDMARK, SARSA),
        ("landmark_minus_none", LANDMARK, NO_LANDMARKS),
    ]
    for auto in AUTOMATIC_ENTRIES:
        out.append((f"{auto}_minus_none", auto, NO_LANDMARKS))
    for auto in AUTOMATIC_ENTRIES:
        out.append((f"{auto}_minus_landmark", auto, LANDMARK))
    return [c for c in out if c[1] in algorithms and c[2] in algorithms]


def build(
    sweep: SweepData,
    *,
    margin: float = EQUIVALENCE_MARGIN,
    tie_tolerance: float = TIE_TOLERANCE,
) -> dict[str, Any] | None:
    """The section's content for report.json; ``None`` when the spec has no [layouts] runs.

    Args:
        sweep: the spec directory's data: its [layouts] runs against its committed maps' runs
            (the spec's ``layouts`` gives the runs per layout).
        margin, tie_tolerance: as for the headline's claims (``build_report``), with the
            sweep's seeding.
    """
    rules = {"seeding": sweep.seeding, "margin": margin, "tie_tolerance": tie_tolerance}
    layouts, headline = sweep.layouts, sweep.results
    if not layouts.n_runs:
        return None
    sections = sweep.spec.get("layouts") or {}
    by_domain: dict[str, list[str]] = {}
    for name in layouts.domains:
        by_domain.setdefault(base_domain(name), []).append(name)
    domains = [d for d in paper.DOMAIN_NAMES if d in by_domain]
    out = []
    for domain in domains:
        names = sorted(by_domain[domain], key=lambda n: (parse_layout_name(n) or ("", 0))[1])
        found = max(
            s.run for name in names for a in layouts.algorithms for s in layouts.runs(name, a)
        )
        runs = int(sections[domain][1]) if domain in sections else found + 1
        out.append(_domain_section(domain, names, layouts, headline, runs, rules))
    return {
        "rule": (
            "per layout, paired comparison over run indices (mean of treatment − reference "
            "with its BCa bootstrap interval, ratio of the means with its paired bootstrap "
            "interval, paired t-test); claims by the headline's rules with the layout in its "
            "domain's place; the committed map judged on its first runs_per_layout runs (as "
            "many as "
            "a layout has)"
        ),
        "domains": out,
    }


def _compare(
    results: Results, domain: str, treatment: str, reference: str, runs: int | None
) -> dict[str, Any] | None:
    t, r = results.paired(domain, treatment, reference, runs=runs)
    if len(t) < 2:
        return None
    c = paired_comparison(t, r, n_resamples=RESAMPLES)
    return {
        "n": c.n,
        "difference": c.difference.mean,
        "difference_low": c.difference.low,
        "difference_high": c.difference.high,
        "ratio": c.ratio.mean,
        "ratio_low": c.ratio.low,
        "ratio_high": c.ratio.high,
        "p_value": c.p_value,
        "sign": _sign(c.difference.low, c.difference.high),
    }


def _sign(low: float, high: float) -> str:
    """Where the interval of the difference lies: ``below 0``, ``above 0`` or ``contains 0``."""
    if high < 0:
        return "below 0"
    if low > 0:
        return "above 0"
    return "contains 0"


def _claims(
    results: Results, domain: str, name: str, runs: int | None, rules: Mapping[str, Any]
) -> dict[str, str]:
    """Verdict of every step claim that applies to ``domain``, judged on the runs of ``name``
    (a layout, or the committed map itself) as if they were the domain's."""
    source = claim_rules.PairedRuns(
        {(domain, a): results.by_run(name, a, runs=runs) for a in results.algorithms},
        **rules,
    )
    out = {}
    for claim in claim_rules.STEP_CLAIMS:
        if not claim.domains([domain]):
            continue
        verdict, _ = claim.judge(source, [domain])
        out[claim.id] = verdict
    return out


def _domain_section(
    domain: str,
    names: list[str],
    layouts: Results,
    headline: Results,
    runs: int,
    rules: Mapping[str, Any],
) -> dict[str, Any]:
    algorithms = list(layouts.algorithms)
    effects = []
    for cid, treatment, reference in comparisons(algorithms):
        per_layout = {n: _compare(layouts, n, treatment, reference, None) for n in names}
        measured = {n: v for n, v in per_layout.items() if v is not None}
        committed = _compare(headline, domain, treatment, reference, runs)
        diffs = np.asarray([v["difference"] for v in measured.values()], dtype=np.float64)
        ratios = np.asarray([v["ratio"] for v in measured.values()], dtype=np.float64)
        effects.append(
            {
                "id": cid,
                "treatment": treatment,
                "reference": reference,
                "layouts": len(measured),
                "layout_values": [{"layout": n, **v} for n, v in measured.items()],
                "difference_quartiles": _quartiles(diffs),
                "ratio_quartiles": _quartiles(ratios),
                "fraction_below_0": _fraction(measured, "below 0"),
                "fraction_above_0": _fraction(measured, "above 0"),
                "fraction_contains_0": _fraction(measured, "contains 0"),
                "committed": committed,
                # Where the committed map falls: the share of layouts with a smaller effect.
                "committed_rank": (
                    float(np.mean(diffs < committed["difference"]))
                    if committed is not None and len(diffs)
                    else None
                ),
            }
        )
    verdicts = {n: _claims(layouts, domain, n, None, rules) for n in names}
    committed_verdicts = _claims(headline, domain, domain, runs, rules)
    claims = []
    for cid in dict.fromkeys(k for v in verdicts.values() for k in v):
        judged = [v[cid] for v in verdicts.values() if v.get(cid) in _JUDGED]
        committed_verdict = committed_verdicts.get(cid)
        if not judged and committed_verdict not in _JUDGED:
            continue  # the spec lacks an entry the claim needs
        counts = {verdict: judged.count(verdict) for verdict in _JUDGED}
        holds = counts[claim_rules.HOLDS]
        claims.append(
            {
                "id": cid,
                "layouts_judged": len(judged),
                "layouts_holding": holds,
                "layouts_failing": counts[claim_rules.FAILS],
                "layouts_inconclusive": counts[claim_rules.INCONCLUSIVE],
                "fraction_holding": holds / len(judged) if judged else None,
                "committed_verdict": committed_verdict,
                "committed_typical": _typical(committed_verdict, counts),
                "verdicts": {n: v.get(cid) for n, v in verdicts.items()},
            }
        )
    return {
        "domain": domain,
        "layouts": names,
        "runs_per_layout": runs,
        "effects": effects,
        "claims": claims,
    }


#: The verdicts a layout can get on a claim it can be judged on.
_JUDGED = (claim_rules.HOLDS, claim_rules.FAILS, claim_rules.INCONCLUSIVE)


def _typical(committed: str | None, counts: Mapping[str, int]) -> bool | None:
    """Whether the committed map's verdict is the one most layouts give (``None``: the committed
    map is not judged, or two verdicts tie for the most layouts)."""
    if committed not in _JUDGED or not any(counts.values()):
        return None
    most = max(counts.values())
    modes = [v for v, n in counts.items() if n == most]
    if len(modes) > 1:
        return None
    return committed == modes[0]


def _quartiles(values: np.ndarray) -> dict[str, float] | None:
    values = values[np.isfinite(values)]
    if not len(values):
        return None
    q = np.quantile(values, [0.0, 0.25, 0.5, 0.75, 1.0])
    return dict(zip(("min", "q1", "median", "q3", "max"), (float(x) for x in q), strict=True))


def _fraction(measured: Mapping[str, Mapping[str, Any]], sign: str) -> float | None:
    if not measured:
        return None
    return sum(v["sign"] == sign for v in measured.values()) / len(measured)


# ----------------------------------------------------------------------------- markdown


def render(section: Mapping[str, Any] | None) -> list[str]:
    """The report.md lines of the section (none when the spec has no [layouts] runs)."""
    if not section:
        return []
    lines = [
        "## Robustness over layouts",
        "",
        "The paper's entries, the ablation and both presets also ran on a sample of other "
        "layouts that match the domain's Table 1 row exactly (the committed map excluded; "
        "`landmark_rl.domains.layout_pools`). Per layout: the paired mean difference of steps "
        "per episode (treatment − reference) with its 95% interval. *below 0* = the interval "
        "lies below 0 (the treatment is faster). The committed map is judged like a layout, on "
        "its first runs (as many as each layout has); *rank* = share of layouts with a smaller "
        "difference.",
        "",
    ]
    for dom in section["domains"]:
        domain = dom["domain"]
        lines += [
            f"### {domain}: {len(dom['layouts'])} layouts × {dom['runs_per_layout']} runs",
            "",
        ]
        lines += [
            "| effect | layouts | median diff [q1, q3] | median ratio | below 0 | contains 0 | "
            "above 0 | committed map diff [95%] | rank |",
            "|---|---:|---|---:|---:|---:|---:|---|---:|",
        ]
        for e in dom["effects"]:
            q, qr, c = e["difference_quartiles"], e["ratio_quartiles"], e["committed"]
            committed = (
                f"{number(c['difference'], 1)} [{number(c['difference_low'], 1)}, "
                f"{number(c['difference_high'], 1)}]"
                if c
                else "–"
            )
            lines.append(
                f"| {e['treatment']} − {e['reference']} | {e['layouts']} | "
                + (
                    f"{number(q['median'], 1)} [{number(q['q1'], 1)}, {number(q['q3'], 1)}]"
                    if q
                    else "–"
                )
                + f" | {number(qr['median'] if qr else None, 2)} | "
                f"{percent(e['fraction_below_0'])} | "
                f"{percent(e['fraction_contains_0'])} | {percent(e['fraction_above_0'])} | "
                f"{committed} | {percent(e['committed_rank'])} |"
            )
        if dom["claims"]:
            lines += [
                "",
                "| claim | holds on layouts | does not hold | inconclusive | committed map "
                "| typical? |",
                "|---|---:|---:|---:|---|---|",
            ]
        statements = {claim.id: claim.claim for claim in claim_rules.STEP_CLAIMS}
        for c in dom["claims"]:
            typical = {True: "yes", False: "**no**", None: "–"}[c["committed_typical"]]
            name = statements.get(c["id"], c["id"])
            lines.append(
                f"| {name} | {c['layouts_holding']}/{c['layouts_judged']} "
                f"({percent(c['fraction_holding'])}) | {c['layouts_failing']} | "
                f"{c['layouts_inconclusive']} | {c['committed_verdict'] or '–'} | {typical} |"
            )
        lines.append("")
    return lines


# ----------------------------------------------------------------------------- figures


#: Panels per row of a robustness figure.
PANELS_PER_ROW = 5


def write_figures(section: Mapping[str, Any] | None, directory: Path) -> dict[str, list[str]]:
    """One figure per domain: per effect, the ratio of each layout (sorted) with its interval
    bar and the committed map as a star, on one shared log axis; returns figure name → files."""
    if not section:
        return {}
    from matplotlib.ticker import FuncFormatter, NullFormatter

    files = {}
    for dom in section["domains"]:
        effects = [e for e in dom["effects"] if e["layouts"]]
        if not effects:
            continue
        ncols = min(PANELS_PER_ROW, len(effects))
        nrows = -(-len(effects) // ncols)
        figure, axes = subplots(
            nrows, ncols, figsize=(2.6 * ncols + 0.8, 2.9 * nrows), squeeze=False, sharey=True
        )
        panels = list(axes.ravel())
        for ax, e in zip(panels, effects, strict=False):
            values = sorted(e["layout_values"], key=lambda v: v["ratio"])
            x = np.arange(len(values))
            mid = np.asarray([v["ratio"] for v in values], dtype=float)
            low = np.asarray([v["ratio_low"] for v in values], dtype=float)
            high = np.asarray([v["ratio_high"] for v in values], dtype=float)
            colour = style(e["treatment"]).color
            ax.errorbar(x, mid, yerr=[mid - low, high - mid], fmt="o", ms=3, lw=0.8,
                        color=colour, label="layouts")  # fmt: skip
            c = e["committed"]
            if c is not None:
                ax.errorbar([len(values) + 1], [c["ratio"]],
                            yerr=[[c["ratio"] - c["ratio_low"]], [c["ratio_high"] - c["ratio"]]],
                            fmt="*", ms=9, color="black", label="committed map")  # fmt: skip
            ax.axhline(1.0, color="#999999", lw=0.8, ls="--")
            ax.set_yscale("log")
            ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y:g}"))
            ax.yaxis.set_minor_formatter(NullFormatter())
            ax.set_xticks([])
            ax.set_title(f"{e['treatment']}\n÷ {e['reference']}", fontsize=7)
        for ax in panels[len(effects) :]:
            ax.set_visible(False)
        for row in axes:
            row[0].set_ylabel("ratio of mean steps")
        figure.suptitle(
            f"{dom['domain']}: {len(dom['layouts'])} layouts × {dom['runs_per_layout']} runs "
            "(one dot per layout, sorted; 95% intervals)",
            fontsize=9,
        )
        figure.tight_layout()
        legend_below(figure, panels[0])
        stem = f"robustness_{dom['domain']}"
        files[f"Robustness over layouts: {dom['domain']}"] = save(figure, directory, stem)
    return files
