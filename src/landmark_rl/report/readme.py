"""The README's results blocks, generated from a committed report.json.

Every number the README quotes from a reproduction comes from a block between two markers that
this module writes; ``tests/test_readme_results.py`` regenerates each block from its report.json
and fails when the README differs. To refresh the README after a new reproduction::

    python -m landmark_rl.report.readme            # rewrite the blocks in place
    python -m landmark_rl.report.readme --check    # exit 1 when a block is stale

A block is named by its marker, ``<!-- results:NAME:begin ... -->`` … ``<!-- results:NAME:end -->``;
:data:`BLOCKS` says which report each block is made from and by which function.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from landmark_rl.files import write_text_atomically
from landmark_rl.report.formats import interval, number, percent

ROOT = Path(__file__).resolve().parents[3]

#: Table 2's columns in the README: header → (table entry, discovery preset in report.json).
TABLE2_COLUMNS: dict[str, tuple[str, str | None]] = {
    "Sarsa(λ)": ("sarsa_lambda", None),
    "SarsaLandmark": ("sarsa_landmark", None),
    "none (λ = 1)": ("sarsa_landmark_none", None),
    "+MDD": ("sarsa_landmark_mdd", "paper"),
    "+DDCF": ("sarsa_landmark_ddcf", "paper"),
    "+MDD improved": ("sarsa_landmark_mdd_improved", "improved"),
    "+DDCF improved": ("sarsa_landmark_ddcf_improved", "improved"),
}

#: In-context columns: header → table entry (the λ sweep's best value is a column of its own).
CONTEXT_COLUMNS: dict[str, str] = {
    "true state": "sarsa_state",
    "QMDP": "qmdp",
    "window k = 2": "sarsa_window",
    "window k = 3": "sarsa_window_3",
    "Sarsa(λ)": "sarsa_lambda",
    "SarsaLandmark": "sarsa_landmark",
    "none (λ = 1)": "sarsa_landmark_none",
    "+DDCF improved": "sarsa_landmark_ddcf_improved",
}

#: Robustness columns: header → effect id of report.json's robustness section.
ROBUSTNESS_COLUMNS: dict[str, str] = {
    "SarsaLandmark − Sarsa(λ)": "landmark_minus_sarsa",
    "SarsaLandmark − none": "landmark_minus_none",
    "MDD − none": "sarsa_landmark_mdd_minus_none",
    "DDCF − none": "sarsa_landmark_ddcf_minus_none",
    "MDD improved − none": "sarsa_landmark_mdd_improved_minus_none",
    "DDCF improved − none": "sarsa_landmark_ddcf_improved_minus_none",
}

#: Beyond-trace-cutting columns: header → (entry, reference).
BEYOND_COLUMNS: dict[str, tuple[str, str]] = {
    "memory / none": ("sarsa_landmark_memory", "sarsa_landmark_none"),
    "memory / SarsaLandmark": ("sarsa_landmark_memory", "sarsa_landmark"),
    "memory + DDCF improved / none": ("sarsa_landmark_memory_ddcf_improved", "sarsa_landmark_none"),
    "Q(λ) / Sarsa(λ)": ("q_lambda", "sarsa_lambda"),
    "Q(λ) + landmarks / SarsaLandmark": ("q_landmark", "sarsa_landmark"),
    "shaped / SarsaLandmark": ("sarsa_landmark_shaped", "sarsa_landmark"),
}


def _table(header: list[str], rows: Iterable[list[str]], align: str = "---") -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join(align for _ in header) + "|"]
    out += ["| " + " | ".join(row) + " |" for row in rows]
    return out


def _domains(rows: Iterable[dict[str, Any]]) -> list[str]:
    seen: list[str] = []
    for row in rows:
        if row["domain"] not in seen:
            seen.append(row["domain"])
    return seen


# ----------------------------------------------------------------------------- the blocks


def findings_block(content: dict[str, Any]) -> list[str]:
    """The report's findings, one bullet each (the sentences report.md opens with)."""
    return [f"- {sentence['text']}" for sentence in content.get("findings") or []]


def table2_block(content: dict[str, Any]) -> list[str]:
    """Table 2: mean steps with the 95% interval, the paper's mean in parentheses."""
    cells = {(r["domain"], r["algorithm"], r["discovery_preset"]): r for r in content["table2"]}
    rows = []
    for domain in _domains(content["table2"]):
        row = [domain]
        for algorithm, preset in TABLE2_COLUMNS.values():
            cell = cells.get((domain, algorithm, preset))
            text = interval(cell, 1, bracket=True)
            if cell and cell.get("paper_mean") is not None:
                text += f" ({cell['paper_mean']:.2f})"
            row.append(text)
        rows.append(row)
    return _table(["domain", *TABLE2_COLUMNS], rows)


def claims_block(content: dict[str, Any]) -> list[str]:
    """The paper's claims: our verdict and the paper's own numbers' verdict."""
    rows = []
    for claim in content.get("claims") or []:
        claim_text = claim["claim"].rstrip(".")
        rows.append([claim_text, claim["verdict"], claim.get("paper_verdict") or "–"])
    return _table(["claim", "our runs", "paper's numbers"], rows)


def _best_sweep(entries: list[dict[str, Any]]) -> dict[str, Any] | None:
    sweep = [
        e for e in entries if e.get("sweep") and (e.get("steps") or {}).get("mean") is not None
    ]
    return min(sweep, key=lambda e: e["steps"]["mean"]) if sweep else None


def _context_cell(entry: dict[str, Any] | None) -> str:
    if entry is None or (entry.get("steps") or {}).get("mean") is None:
        return "–"
    text = number(entry["steps"]["mean"], 1)
    greedy = (entry.get("greedy") or {}).get("mean")
    if greedy is not None:
        text += f" ({number(greedy, 1)})"
    return text


def context_block(content: dict[str, Any]) -> list[str]:
    """In context: optimum, baselines and the paper's learners, learning (greedy) mean steps."""
    rows = []
    for row in content.get("in_context") or []:
        entries = {e["entry"]: e for e in row["entries"]}
        best = _best_sweep(row["entries"])
        best_text = "–"
        if best is not None:
            values = ", ".join(f"{k} = {v:g}" for k, v in best["sweep"].items() if k != "algorithm")
            best_text = f"{_context_cell(best)}, {values}"
        cells = [_context_cell(entries.get(name)) for name in CONTEXT_COLUMNS.values()]
        rows.append(
            [row["domain"], number(row.get("optimum_steps"), 1), *cells[:4], best_text, *cells[4:]]
        )
    header = ["domain", "optimum", *list(CONTEXT_COLUMNS)[:4], "best λ of the sweep"]
    return [*_table(header + list(CONTEXT_COLUMNS)[4:], rows), "", *_context_summary(content)]


def _steps(entry: dict[str, Any] | None, key: str = "steps") -> float | None:
    return None if entry is None else (entry.get(key) or {}).get("mean")


def _listed(names: list[str]) -> str:
    return ", ".join(names) if names else "none"


def _context_summary(content: dict[str, Any]) -> list[str]:
    """Sentences computed from the in-context rows (each states its rule)."""
    near: list[str] = []
    far: list[str] = []
    faster: list[str] = []
    slower: list[str] = []
    loops: list[str] = []
    for row in content.get("in_context") or []:
        domain, optimum = row["domain"], row.get("optimum_steps")
        entries = {e["entry"]: e for e in row["entries"]}
        qmdp = _steps(entries.get("qmdp"))
        if qmdp is not None and optimum:
            (near if qmdp <= 1.05 * optimum else far).append(domain)
        best, landmark = _best_sweep(row["entries"]), _steps(entries.get("sarsa_landmark"))
        if best is not None and landmark is not None:
            (faster if best["steps"]["mean"] < landmark else slower).append(domain)
        sarsa = entries.get("sarsa_lambda")
        greedy, learning = _steps(sarsa, "greedy"), _steps(sarsa)
        if greedy is not None and learning is not None and greedy > learning:
            loops.append(domain)
    return [
        f"QMDP's mean steps are within 5% of the optimum on {_listed(near)}; not on "
        f"{_listed(far)}. The best λ of the sweep has fewer mean steps during learning than "
        f"SarsaLandmark with the true landmarks on {_listed(faster)}; more on {_listed(slower)}. "
        f"Sarsa(λ)'s greedy policy after learning takes more steps than its learning average on "
        f"{_listed(loops)}."
    ]


def robustness_block(content: dict[str, Any]) -> list[str]:
    """Robustness: per domain and effect, the median ratio over layouts and the shares of
    layouts whose paired interval lies below / above 0."""
    rows = []
    for domain in (content.get("robustness") or {}).get("domains") or []:
        effects = {e["id"]: e for e in domain["effects"]}
        row = [domain["domain"], f"{len(domain['layouts'])} × {domain['runs_per_layout']}"]
        for effect_id in ROBUSTNESS_COLUMNS.values():
            effect = effects.get(effect_id)
            if effect is None:
                row.append("–")
                continue
            median = (effect.get("ratio_quartiles") or {}).get("median")
            row.append(
                f"{number(median, 2)} ({percent(effect.get('fraction_below_0'))} / "
                f"{percent(effect.get('fraction_above_0'))})"
            )
        rows.append(row)
    table = _table(["domain", "layouts × runs", *ROBUSTNESS_COLUMNS], rows)
    return [*table, "", *_robustness_summary(content)]


def _robustness_summary(content: dict[str, Any]) -> list[str]:
    """Which effects are significant on a majority of a domain's layouts, and which way."""
    out = []
    for header, effect_id in ROBUSTNESS_COLUMNS.items():
        lower, higher = [], []
        for domain in (content.get("robustness") or {}).get("domains") or []:
            effect = next((e for e in domain["effects"] if e["id"] == effect_id), None)
            if effect is None:
                continue
            if (effect.get("fraction_below_0") or 0) > 0.5:
                lower.append(domain["domain"])
            elif (effect.get("fraction_above_0") or 0) > 0.5:
                higher.append(domain["domain"])
        out.append(
            f"{header}: significantly below 0 (fewer steps) on most layouts of "
            f"{_listed(lower)}; above 0 on most layouts of {_listed(higher)}."
        )
    return [" ".join(out)]


def beyond_block(content: dict[str, Any]) -> list[str]:
    """Beyond trace cutting: ratios of mean steps with their paired interval and verdict."""
    comparisons = {
        (r["domain"], r["entry"], r["reference"]): r
        for r in content.get("beyond_trace_cutting") or []
    }
    mark = {"faster": " ✓", "slower": " ✗"}
    rows = []
    for domain in _domains(content.get("beyond_trace_cutting") or []):
        row = [domain]
        for entry, reference in BEYOND_COLUMNS.values():
            r = comparisons.get((domain, entry, reference))
            row.append(
                "–"
                if r is None
                else interval(r["ratio"], 2, bracket=True) + mark.get(r["verdict"], "")
            )
        rows.append(row)
    return [*_table(["domain", *BEYOND_COLUMNS], rows), "", *_beyond_summary(comparisons)]


def _beyond_summary(comparisons: dict[tuple[str, str, str], dict[str, Any]]) -> list[str]:
    """The landmark memory (true landmarks) against no landmarks, by verdict."""
    verdicts: dict[str, list[str]] = {"faster": [], "slower": [], "no difference shown": []}
    for (domain, entry, reference), row in comparisons.items():
        if (entry, reference) == ("sarsa_landmark_memory", "sarsa_landmark_none"):
            verdicts.setdefault(row["verdict"], []).append(domain)
    if not any(verdicts.values()):
        return []
    return [
        "With the true landmarks the landmark memory is significantly faster than no landmarks "
        f"on {_listed(verdicts['faster'])}; slower on {_listed(verdicts['slower'])}; no "
        f"difference shown on {_listed(verdicts['no difference shown'])}."
    ]


def minigrid_block(content: dict[str, Any]) -> list[str]:
    """The MiniGrid layouts: mean steps of the paper's entries and the baselines."""
    columns = {**{k: v[0] for k, v in TABLE2_COLUMNS.items()}, "true state": "sarsa_state"}
    columns.update({"window k = 2": "sarsa_window", "QMDP": "qmdp"})
    cells = {(r["domain"], r["algorithm"]): r for r in content["table2"]}
    optimum = {r["domain"]: r.get("optimum_steps") for r in content.get("in_context") or []}
    rows = []
    for domain in _domains(content["table2"]):
        label = domain.removeprefix("minigrid_")
        means = [number((cells.get((domain, a)) or {}).get("mean"), 1) for a in columns.values()]
        rows.append([label, number(optimum.get(domain), 1), *means])
    return _table(["layout", "optimum", *columns], rows)


#: Block name → (report.json relative to the repository, the function that renders it).
BLOCKS: dict[str, tuple[str, Callable[[dict[str, Any]], list[str]]]] = {
    "findings": ("docs/results/report.json", findings_block),
    "table2": ("docs/results/report.json", table2_block),
    "claims": ("docs/results/report.json", claims_block),
    "context": ("docs/results/report.json", context_block),
    "robustness": ("docs/results/report.json", robustness_block),
    "beyond": ("docs/results/report.json", beyond_block),
    "minigrid": ("docs/results/minigrid/report.json", minigrid_block),
}


def _pattern(name: str) -> re.Pattern[str]:
    return re.compile(
        rf"(<!-- results:{name}:begin[^>]*-->\n)(.*?)(<!-- results:{name}:end -->)", re.S
    )


def render(text: str, root: Path = ROOT) -> str:
    """``text`` (a README) with every results block present in it regenerated."""
    reports: dict[str, dict[str, Any]] = {}
    for name, (report, build) in BLOCKS.items():
        pattern = _pattern(name)
        if not pattern.search(text):
            continue
        if report not in reports:
            reports[report] = json.loads((root / report).read_text(encoding="utf-8"))
        body = "\n".join(build(reports[report])) + "\n"
        text = pattern.sub(_replacement(body), text)
    return text


def _replacement(body: str) -> Callable[[re.Match[str]], str]:
    """A ``re.sub`` replacement that keeps a block's markers and puts ``body`` between them."""

    def replace(match: re.Match[str]) -> str:
        return match.group(1) + body + match.group(3)

    return replace


def block_names(text: str) -> list[str]:
    """Names of the results blocks a text has."""
    return [name for name in BLOCKS if _pattern(name).search(text)]


def main(argv: list[str] | None = None) -> int:
    """Rewrite README.md's results blocks (``--check``: only say whether they are current)."""
    parser = argparse.ArgumentParser(prog="python -m landmark_rl.report.readme")
    parser.add_argument("--readme", type=Path, default=ROOT / "README.md")
    parser.add_argument("--check", action="store_true", help="exit 1 when a block is stale")
    args = parser.parse_args(argv)
    text = args.readme.read_text(encoding="utf-8")
    new = render(text, args.readme.resolve().parent)
    if args.check:
        stale = new != text
        print(f"{args.readme}: {'stale' if stale else 'current'}")
        return int(stale)
    if new != text:
        write_text_atomically(args.readme, new)
    print(f"{args.readme}: {len(block_names(new))} blocks")
    return 0


if __name__ == "__main__":
    sys.exit(main())
