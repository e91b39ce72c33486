"""Beyond trace cutting: each new learner against those it builds on, paired, Holm-adjusted.

Per domain, every new entry present (:data:`NEW_ENTRIES`) is compared run by run with each
reference present (:data:`REFERENCES`: Sarsa(λ), SarsaLandmark given / none / automatic, the
best memory baseline) on the mean steps per episode: the paired ratio of the means with its
bootstrap interval and a paired t-test (:func:`landmark_rl.report.stats.paired_comparison`).
The p-values of the whole section are Holm-adjusted together (:func:`~landmark_rl.report.stats.
holm`); a comparison is *faster* or *slower* when its adjusted p is below ``ALPHA``, else *no
difference shown*. The section says plainly, per new entry, where it helps and where it does not.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from landmark_rl.errors import LandmarkRLError
from landmark_rl.report.claim_rules import ALPHA
from landmark_rl.report.formats import algorithm_label, domain_label, interval
from landmark_rl.report.stats import holm, paired_comparison

if TYPE_CHECKING:
    from landmark_rl.report.results import Results

#: The learners beyond trace cutting, in the order the section lists them.
NEW_ENTRIES = (
    "q_lambda",
    "q_landmark",
    "q_landmark_mdd",
    "q_landmark_ddcf",
    "q_landmark_mdd_improved",
    "q_landmark_ddcf_improved",
    "sarsa_landmark_memory",
    "sarsa_landmark_memory_mdd",
    "sarsa_landmark_memory_ddcf",
    "sarsa_landmark_memory_mdd_improved",
    "sarsa_landmark_memory_ddcf_improved",
    "sarsa_landmark_shaped",
    "sarsa_landmark_memory_shaped",
)
#: The column of the best memory baseline: per domain (per map on generated maps) the one of
#: :data:`MEMORY_BASELINES` present with the fewest mean steps — the strongest of them, so a
#: new entry "faster" than it is faster than each (a "slower" is against the best only).
BEST_MEMORY_BASELINE = "best_memory_baseline"
#: The memory baselines: Sarsa(λ) keyed by windows of the last 2 and 3 observations.
MEMORY_BASELINES = ("sarsa_window", "sarsa_window_3")
#: What each is compared with (those present): Sarsa(λ), SarsaLandmark given / none / DDCF
#: (improved), and the best memory baseline.
REFERENCES = (
    "sarsa_lambda",
    "sarsa_landmark",
    "sarsa_landmark_none",
    "sarsa_landmark_ddcf_improved",
    BEST_MEMORY_BASELINE,
)


def _best_baseline(means: dict[str, dict[int, float]]) -> str | None:
    """The memory baseline with the fewest mean steps among those with runs in ``means``."""
    present = [b for b in MEMORY_BASELINES if means.get(b)]
    if not present:
        return None
    return min(present, key=lambda b: sum(means[b].values()) / len(means[b]))


def beyond_table(results: Results) -> list[dict[str, Any]]:
    """One row per (domain, new entry, reference) with both present; Holm over all rows.

    ``reference`` names the column (:data:`REFERENCES`), ``baseline`` the entry compared with
    (the chosen window for :data:`BEST_MEMORY_BASELINE`).
    """
    rows: list[dict[str, Any]] = []
    for domain in results.domains:
        windows = {b: results.by_run(domain, b) for b in MEMORY_BASELINES}
        best = _best_baseline(windows)
        for entry in NEW_ENTRIES:
            if not results.runs(domain, entry):
                continue
            for ref in REFERENCES:
                baseline = best if ref == BEST_MEMORY_BASELINE else ref
                if baseline is None:
                    continue
                mine, theirs = results.paired(domain, entry, baseline)
                if len(mine) < 2:
                    continue
                c = paired_comparison(mine, theirs)
                rows.append(
                    {
                        "domain": domain,
                        "entry": entry,
                        "reference": ref,
                        "baseline": baseline,
                        "n": c.n,
                        "entry_mean": c.treatment_mean,
                        "reference_mean": c.reference_mean,
                        "ratio": c.ratio.to_dict(),
                        "p_value": c.p_value,
                    }
                )
    adjusted = holm([r["p_value"] for r in rows])
    for row, p in zip(rows, adjusted, strict=True):
        row["p_holm"] = None if math.isnan(p) else p
        row["p_value"] = None if math.isnan(row["p_value"]) else row["p_value"]
        if row["p_holm"] is None or row["p_holm"] >= ALPHA:
            row["verdict"] = "no difference shown"
        else:
            row["verdict"] = "faster" if row["entry_mean"] < row["reference_mean"] else "slower"
    return rows


def _label(entry: str) -> str:
    if entry == BEST_MEMORY_BASELINE:
        return "best memory baseline"
    return algorithm_label(entry)


def _window_k(baseline: str) -> str:
    return {"sarsa_window": "k = 2", "sarsa_window_3": "k = 3"}.get(baseline, baseline)


def _ratio_text(row: dict[str, Any]) -> str:
    mark = {"faster": " ✓", "slower": " ✗"}.get(row["verdict"], "")
    return interval(row["ratio"], 2, bracket=True) + mark


def render_markdown(rows: list[dict[str, Any]]) -> list[str]:
    """The section "Beyond trace cutting" (empty when no new entry ran)."""
    if not rows:
        return []
    refs = [r for r in REFERENCES if any(row["reference"] == r for row in rows)]
    lines = [
        "",
        "## Beyond trace cutting",
        "",
        "The paper's future work, built (docs/semantics.md#beyond-trace-cutting): Watkins's Q(λ) "
        "with and without the landmark rule, the landmark memory (table key: observation and "
        "last landmark of the episode) and landmark-order shaping. Each cell: mean steps per "
        "episode of the row's entry / the column's, ratio of the means paired run by run (common "
        "random numbers) with its 95% paired bootstrap interval; ✓ faster, ✗ slower (paired t, "
        f"Holm-adjusted over the whole section, α = {ALPHA}); no mark: no difference shown. "
        "The best memory baseline is, per domain, the observation window (k = 2 or 3) with the "
        "fewer mean steps. "
        "The generated map families are reported apart (experiments/beyond_generated.toml, run "
        "by `make reproduce`; committed as docs/results/beyond_generated/report.md).",
    ]
    for domain in dict.fromkeys(row["domain"] for row in rows):
        cells, entries = _section_cells(rows, "domain", domain)
        lines += _section_head(domain_label(domain), refs, n_column=True)
        for e in entries:
            n = max(cells[(e, r)]["n"] for r in refs if (e, r) in cells)
            row_cells = [_ratio_text(cells[(e, r)]) if (e, r) in cells else "–" for r in refs]
            if BEST_MEMORY_BASELINE in refs and (e, BEST_MEMORY_BASELINE) in cells:
                i = refs.index(BEST_MEMORY_BASELINE)
                row_cells[i] += f" ({_window_k(cells[(e, BEST_MEMORY_BASELINE)]['baseline'])})"
            lines.append(f"| {_label(e)} | {n} | " + " | ".join(row_cells) + " |")
    lines += ["", "Where each new entry helps and where it does not:", ""]
    for e in NEW_ENTRIES:
        mine = [r for r in rows if r["entry"] == e]
        if not mine:
            continue
        parts = []
        for verdict in ("faster", "slower"):
            by_ref: dict[str, list[str]] = {}
            for r in mine:
                if r["verdict"] == verdict:
                    by_ref.setdefault(r["reference"], []).append(domain_label(r["domain"]))
            for ref, domains in by_ref.items():
                parts.append(f"{verdict} than {_label(ref)} on {', '.join(domains)}")
        rest = sum(r["verdict"] == "no difference shown" for r in mine)
        if not parts:
            parts.append(f"no difference shown in any of its {len(mine)} comparisons")
        elif rest:
            parts.append(f"no difference shown in the other {rest} of {len(mine)}")
        lines.append(f"- **{_label(e)}**: " + "; ".join(parts) + ".")
    return lines


# ------------------------------------------------------------------- generated map families
#
# The generated families enter through a spec of their own (experiments/beyond_generated.toml):
# the generator's fixed map sets × a few run indices, every listed entry on every map, learned
# straight through ``learn()`` by benchmarks/beyond_generated.py (the maps are small: a few CPU
# minutes for the lot; the report never builds a domain itself), stored as one JSON of per-run
# mean steps, and reported here with the same paired comparison. A map is paired
# run by run: run ``r`` of every entry on map ``m`` has the seed
# ``SeedSequence(root_seed, spawn_key=(domain_index(m), r))`` (common random numbers).

#: Map sets a generated-maps spec may name (``landmark_rl.domains.generator``). The design sets
#: are for design experiments only; the report's claims are made on the evaluation sets.
GENERATED_SETS: dict[str, str] = {
    "evaluation": "EVALUATION_SET",
    "evaluation_2": "EVALUATION_SET_2",
    "design": "DESIGN_SET",
    "design_2": "DESIGN_SET_2",
}
#: The acceptance line of the landmark memory on generated maps: significantly faster than
#: SarsaLandmark without landmarks (given the true landmarks; paired, Holm over the set's maps)
#: on at least this share of the maps where landmarks other than the goal exist.
MEMORY_ACCEPTANCE_SHARE = 0.70
_GENERATED_KEYS = (
    "name", "description", "root_seed", "runs", "sets", "episodes", "entries", "learning",
    "discovery",
)  # fmt: skip


@dataclass(frozen=True)
class GeneratedSpec:
    """A generated-maps spec: every entry on every map of the sets, ``runs`` runs each.

    Attributes:
        sets: names of :data:`GENERATED_SETS`.
        learning: [learning] values (``LearningParams`` fields); an entry's own on top.
        discovery: [discovery] values (``DiscoveryParams`` fields); a preset entry's on top.
    """

    name: str
    description: str
    root_seed: int
    runs: int
    sets: tuple[str, ...]
    episodes: int
    entries: tuple[str, ...]
    learning: dict[str, Any] = field(default_factory=dict)
    discovery: dict[str, Any] = field(default_factory=dict)


def _spec_error(source: str, what: str) -> LandmarkRLError:
    return LandmarkRLError(f"{source}: {what}")


def parse_generated_spec(text: str, source: str = "<spec>") -> GeneratedSpec:
    """Check a generated-maps spec (TOML text); one ``LandmarkRLError`` line on bad input."""
    import tomllib

    from landmark_rl.agents import LearningParams
    from landmark_rl.discovery import DiscoveryParams
    from landmark_rl.experiments.spec import ALGORITHM_TABLE

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise _spec_error(source, f"not valid TOML ({error})") from None
    unknown = sorted(set(data) - set(_GENERATED_KEYS))
    if unknown:
        raise _spec_error(
            source, f"unknown key {unknown[0]!r}; expected {', '.join(_GENERATED_KEYS)}"
        )

    def positive(key: str, default: int | None = None) -> int:
        value = data.get(key, default)
        if value is None:
            raise _spec_error(source, f"missing key {key!r}")
        if (
            isinstance(value, bool)
            or not isinstance(value, int)
            or value < 0
            or (key != "root_seed" and value < 1)
        ):
            raise _spec_error(source, f"{key!r} must be a positive integer, got {value!r}")
        return value

    def names(key: str, allowed: tuple[str, ...]) -> tuple[str, ...]:
        value = data.get(key)
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            raise _spec_error(source, f"{key!r} must be a non-empty list of names")
        for v in value:
            if v not in allowed:
                raise _spec_error(
                    source, f"{key!r}: unknown {v!r}; expected one of {', '.join(allowed)}"
                )
        return tuple(dict.fromkeys(value))

    def params(key: str, cls: type) -> dict[str, Any]:
        table = data.get(key, {})
        if not isinstance(table, dict):
            raise _spec_error(source, f"[{key}] must be a table")
        try:
            return dataclasses.asdict(cls(**table))
        except (LandmarkRLError, TypeError, ValueError) as error:
            raise _spec_error(source, f"[{key}] {error}") from None

    learning = params("learning", LearningParams)
    learning.pop("episodes", None)
    return GeneratedSpec(
        name=str(data.get("name", "beyond_generated")),
        description=str(data.get("description", "")),
        root_seed=positive("root_seed"),
        runs=positive("runs"),
        sets=names("sets", tuple(GENERATED_SETS)),
        episodes=positive("episodes"),
        entries=names("entries", ALGORITHM_TABLE),
        learning=learning,
        discovery=params("discovery", DiscoveryParams),
    )


def generated_table(runs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (set, map, new entry, reference) with both present, paired by run index.

    Holm adjusts each (set, entry, reference) family over the set's maps: the question per
    family is "on which maps of this set is the entry faster than that reference".
    """
    by: dict[tuple[str, str, str], dict[int, float]] = {}
    landmarks: dict[tuple[str, str], int] = {}
    for r in runs:
        by.setdefault((r["set"], r["map"], r["entry"]), {})[int(r["run"])] = float(r["mean_steps"])
        landmarks[(r["set"], r["map"])] = int(r["landmarks"])
    rows: list[dict[str, Any]] = []
    for (set_name, map_name), n_landmarks in landmarks.items():
        windows = {b: by.get((set_name, map_name, b), {}) for b in MEMORY_BASELINES}
        best = _best_baseline(windows)
        for entry in NEW_ENTRIES:
            mine = by.get((set_name, map_name, entry))
            if not mine:
                continue
            for ref in REFERENCES:
                baseline = best if ref == BEST_MEMORY_BASELINE else ref
                if baseline is None:
                    continue
                theirs = by.get((set_name, map_name, baseline))
                common = sorted(set(mine) & set(theirs or {}))
                if theirs is None or len(common) < 2:
                    continue
                c = paired_comparison([mine[i] for i in common], [theirs[i] for i in common])
                rows.append(
                    {
                        "set": set_name,
                        "map": map_name,
                        "landmarks": n_landmarks,
                        "entry": entry,
                        "reference": ref,
                        "baseline": baseline,
                        "n": c.n,
                        "entry_mean": c.treatment_mean,
                        "reference_mean": c.reference_mean,
                        "ratio": c.ratio.to_dict(),
                        "p_value": c.p_value,
                    }
                )
    families: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for row in rows:
        families.setdefault((row["set"], row["entry"], row["reference"]), []).append(row)
    for family in families.values():
        for row, p in zip(family, holm([r["p_value"] for r in family]), strict=True):
            _set_verdict(row, p)
    return rows


def _set_verdict(row: dict[str, Any], p_holm: float) -> None:
    row["p_holm"] = None if math.isnan(p_holm) else p_holm
    row["p_value"] = None if math.isnan(row["p_value"]) else row["p_value"]
    if row["p_holm"] is None or row["p_holm"] >= ALPHA:
        row["verdict"] = "no difference shown"
    else:
        row["verdict"] = "faster" if row["entry_mean"] < row["reference_mean"] else "slower"


def generated_summary(table: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (set, entry, reference): maps compared, significantly faster / slower, the mean and
    median of the per-map ratios, and the share faster among maps with landmarks."""
    import numpy as np

    families: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for row in table:
        families.setdefault((row["set"], row["entry"], row["reference"]), []).append(row)
    out = []
    for (set_name, entry, ref), rows in families.items():
        ratios = [r["ratio"]["mean"] for r in rows if r["ratio"]["mean"] is not None]
        with_landmarks = [r for r in rows if r["landmarks"] > 0]
        faster_lm = sum(r["verdict"] == "faster" for r in with_landmarks)
        out.append(
            {
                "set": set_name,
                "entry": entry,
                "reference": ref,
                "maps": len(rows),
                "faster": sum(r["verdict"] == "faster" for r in rows),
                "slower": sum(r["verdict"] == "slower" for r in rows),
                "faster_in_mean": sum(r["entry_mean"] < r["reference_mean"] for r in rows),
                "ratio_mean": float(np.mean(ratios)) if ratios else None,
                "ratio_median": float(np.median(ratios)) if ratios else None,
                "maps_with_landmarks": len(with_landmarks),
                "faster_with_landmarks": faster_lm,
                "share_faster_with_landmarks": (
                    faster_lm / len(with_landmarks) if with_landmarks else None
                ),
            }
        )
    return out


def memory_acceptance(summary: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per set: the landmark memory vs SarsaLandmark without landmarks, against
    :data:`MEMORY_ACCEPTANCE_SHARE` (``met`` is ``None`` when no map has landmarks)."""
    out = []
    for s in summary:
        if (s["entry"], s["reference"]) != ("sarsa_landmark_memory", "sarsa_landmark_none"):
            continue
        share = s["share_faster_with_landmarks"]
        out.append(
            {
                "set": s["set"],
                "maps_with_landmarks": s["maps_with_landmarks"],
                "faster": s["faster_with_landmarks"],
                "share": share,
                "required": MEMORY_ACCEPTANCE_SHARE,
                "met": None if share is None else share >= MEMORY_ACCEPTANCE_SHARE,
            }
        )
    return out


def _two_decimals(x: float | None) -> str:
    return "–" if x is None else f"{x:.2f}"


def render_generated_markdown(
    summary: list[dict[str, Any]], spec: GeneratedSpec | None = None
) -> list[str]:
    """The section "Beyond trace cutting on generated maps" (empty without comparisons)."""
    if not summary:
        return []
    refs = [r for r in REFERENCES if any(s["reference"] == r for s in summary)]
    protocol = (
        f" {spec.runs} runs per map and entry, {spec.episodes} episodes each,"
        if spec is not None
        else ""
    )
    lines = [
        "",
        "## Beyond trace cutting on generated maps",
        "",
        "The learners beyond trace cutting (docs/semantics.md#beyond-trace-cutting) on the "
        f"generator's fixed map sets (landmark_rl.domains.generator),{protocol} each run paired "
        "with the same run index of the reference on the same map (common random numbers). Each "
        "cell: maps where the row's entry is significantly faster (✓) / slower (✗) than the "
        "column's (paired t over the runs, Holm-adjusted over the set's maps per cell, "
        f"α = {ALPHA}) out of the maps compared, then the mean and median over the maps of the "
        "per-map ratio of mean steps (row / column). The best memory baseline is, per map, the "
        "observation window (k = 2 or 3) with the fewer mean steps. Few runs per map give each "
        "map's test little "
        "power: read the counts with the ratios.",
    ]
    for set_name in dict.fromkeys(s["set"] for s in summary):
        cells, entries = _section_cells(summary, "set", set_name)
        title = f"{set_name} ({GENERATED_SETS.get(set_name, set_name)})"
        lines += _section_head(title, refs, n_column=False)
        for e in entries:
            row_cells = []
            for r in refs:
                s = cells.get((e, r))
                row_cells.append(
                    "–"
                    if s is None
                    else f"✓{s['faster']} ✗{s['slower']} / {s['maps']}; "
                    f"{_two_decimals(s['ratio_mean'])} ({_two_decimals(s['ratio_median'])})"
                )
            lines.append(f"| {_label(e)} | " + " | ".join(row_cells) + " |")
    lines += ["", "Where each new entry helps and where it does not, per set:", ""]
    for e in NEW_ENTRIES:
        mine = [s for s in summary if s["entry"] == e]
        if not mine:
            continue
        per_set = []
        for set_name in dict.fromkeys(s["set"] for s in mine):
            parts, quiet = [], []
            for s in (s for s in mine if s["set"] == set_name):
                label = _label(s["reference"])
                if s["faster"] or s["slower"]:
                    parts.append(
                        f"vs {label} faster on {s['faster']} and slower on {s['slower']} of "
                        f"{s['maps']} maps (median ratio {_two_decimals(s['ratio_median'])})"
                    )
                else:
                    quiet.append(label)
            if quiet:
                parts.append(f"no map differs from {', '.join(quiet)}")
            per_set.append(f"{set_name}: " + "; ".join(parts))
        lines.append(f"- **{_label(e)}** — " + ". ".join(per_set) + ".")
    accept = memory_acceptance(summary)
    if accept:
        lines += [
            "",
            "Acceptance: given the true landmarks, the landmark memory significantly faster than "
            f"SarsaLandmark without landmarks on ≥ {MEMORY_ACCEPTANCE_SHARE:.0%} of the maps where "
            "landmarks (other than the goal) exist:",
            "",
        ]
        for a in accept:
            if a["met"] is None:
                lines.append(f"- {a['set']}: no map with landmarks.")
                continue
            verdict = "**met**" if a["met"] else "**not met**"
            lines.append(
                f"- {a['set']}: faster on {a['faster']} of {a['maps_with_landmarks']} maps "
                f"({a['share']:.0%}): {verdict}."
            )
        if any(a["met"] is False for a in accept):
            lines += [
                "",
                "Where it is not met, the landmark memory does not deliver what was asked of it "
                "on these maps. Tried, on the design sets only: a split key starting from its "
                'observation\'s no-landmark key (`memory_start = "unsplit"`, '
                "docs/semantics.md#beyond-trace-cutting): no effect on the steps; 10 runs per "
                "design map instead of 3 make more maps differ, but both ways (faster on some, "
                "slower on others): the line fails on the effect, not only on the power of few "
                "runs per map (docs/semantics.md#beyond-trace-cutting).",
            ]
    return lines


def _section_cells(rows: list[dict[str, Any]], key: str, value: str) -> tuple[dict, list[str]]:
    """The (entry, reference) cells of one domain or map set, and the new entries among them."""
    cells = {(r["entry"], r["reference"]): r for r in rows if r[key] == value}
    return cells, [e for e in NEW_ENTRIES if any(k[0] == e for k in cells)]


def _section_head(title: str, refs: list[str], n_column: bool) -> list[str]:
    """A domain's or map set's heading and table header, one column per reference."""
    n_head, n_rule = ("n | ", "---:|") if n_column else ("", "")
    return [
        "",
        f"### {title}",
        "",
        "| entry | " + n_head + " | ".join(f"/ {_label(r)}" for r in refs) + " |",
        "|---|" + n_rule + "---:|" * len(refs),
    ]
