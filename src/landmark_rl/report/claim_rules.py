"""The rules behind the paper's claims, applied to our runs (paired) and to the paper's tables.

Every rule reads an *evidence source*: :class:`PairedRuns` holds our runs, one value per
(domain, entry, run index), and compares two entries run by run (runs with the same index share
their random stream under common random numbers: docs/semantics.md#seeding);
:class:`SummaryTable` holds the paper's Table 2 as (mean, sd, n = 50) per cell, the sd recovered
from the 95% CI half-width (``sd = half · √n / t_{0.975, n−1}``), and compares two cells by the
unpaired Welch t (the paper's runs cannot be paired). So each claim gets two verdicts by one
rule: ``verdict`` (our runs) and ``paper_verdict`` (the paper's own numbers); ``not computable``
where the paper prints no numbers (Figures 4 and 5).

Each claim is a family of tests (one per domain and variant); the p-values of a family are
Holm-adjusted together (:func:`landmark_rl.report.stats.holm`) and every check is judged on its
adjusted p, printed beside the raw one. Every check has three outcomes (``holds`` True / False /
None for inconclusive) and the claim holds when every check holds, does not hold when one fails,
and is ``inconclusive`` otherwise; a claim whose entries the spec did not run is ``not
computable``. The rules (docs/semantics.md#claims, docs/semantics.md#statistics):

- **lower** ("A beats B", "A needs less"): holds when A's mean is lower and the one-sided test
  rejects "A ≥ B" (adjusted p < 0.05); fails when A is equivalent to B (TOST, ±margin) or
  significantly higher; inconclusive otherwise.
- **higher** ("A is more precise"): the mirror image, tie-safe (equal means are never higher).
- **at most** ("DDCF ≤ MDD"): holds when A is significantly lower or equivalent to B; fails when A
  is significantly higher and not equivalent; inconclusive otherwise.
- **equivalent** ("no significant difference", §4.3): TOST of A − B against ±margin × |mean B|:
  equivalent / different / inconclusive.
- **close** ("come close to SarsaLandmark", our reading of "a similar learning performance"):
  non-inferiority of the variant against SarsaLandmark with margin CLOSE_GAP_FRACTION × (mean
  Sarsa(λ) − mean SarsaLandmark): holds when "variant − SarsaLandmark ≥ margin" is rejected,
  fails when "variant − SarsaLandmark ≤ margin" is rejected, inconclusive otherwise.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from landmark_rl.report.paper import (
    PAPER_LARGE_DOMAINS,
    PAPER_RUNS,
    PAPER_TABLE2,
)
from landmark_rl.report.stats import (
    EQUIVALENCE_MARGIN,
    TIE_TOLERANCE,
    MeanDifference,
    holm,
    paired_comparison,
    paired_difference,
    tied,
    welch_difference,
)

#: Significance level of every test behind a claim.
ALPHA = 0.05
#: An automatic variant "comes close" to SarsaLandmark when its mean steps exceed SarsaLandmark's
#: by less than this fraction of the gap between Sarsa(λ) and SarsaLandmark (non-inferiority
#: margin). The paper's own Table 2 closes at least 0.64 of the gap (MDD on virtual_office);
#: fixed before any of our results existed.
CLOSE_GAP_FRACTION = 0.5

HOLDS, FAILS, INCONCLUSIVE, NOT_MEASURED, NOT_COMPUTABLE = (
    "holds",
    "does not hold",
    "inconclusive",
    "not measured",
    "not computable",
)
#: Every verdict a claim can get.
VERDICTS = (HOLDS, FAILS, INCONCLUSIVE, NOT_MEASURED, NOT_COMPUTABLE)
#: Verdicts that decide a claim: two runs of a spec disagree only when one says HOLDS and the
#: other FAILS (``inconclusive``: the runs are too few or too noisy to decide, no disagreement).
DECIDED = (HOLDS, FAILS)

SARSA, LANDMARK, MDD, DDCF = (
    "sarsa_lambda",
    "sarsa_landmark",
    "sarsa_landmark_mdd",
    "sarsa_landmark_ddcf",
)
AUTOMATIC = (MDD, DDCF)

#: Why the paper's numbers cannot judge a claim (claims on Figures 4 and 5: bar charts only).
NOT_COMPUTABLE_REASONS = {
    "ddcf_less_cpu": "Figure 4 is a bar chart without printed values",
    "ddcf_more_precise": "Figure 5 is a bar chart without printed values",
    "ddcf_recall_generally_higher": "Figure 5 is a bar chart without printed values",
}


@dataclass(frozen=True)
class Sample:
    """Summary of one (domain, algorithm) cell: mean, sample standard deviation (ddof 1), runs."""

    mean: float
    sd: float
    n: int

    @classmethod
    def of(cls, values: Iterable[float]) -> Sample | None:
        """The summary of run values (NaN left out); ``None`` when there is none."""
        x = np.asarray(list(values), dtype=np.float64)
        x = x[np.isfinite(x)]
        if len(x) == 0:
            return None
        sd = float(x.std(ddof=1)) if len(x) > 1 else math.nan
        return cls(float(x.mean()), sd, len(x))

    @classmethod
    def from_ci(cls, mean: float, half_width: float, n: int, confidence: float = 0.95) -> Sample:
        """Recover the standard deviation from a Student-t CI: sd = half · √n / t_{(1+c)/2, n−1}."""
        if n < 2:
            raise ValueError(f"a confidence interval needs n >= 2 runs, got {n}")
        t = float(stats.t.ppf(0.5 + confidence / 2, n - 1))
        return cls(float(mean), float(half_width) * math.sqrt(n) / t, int(n))


def welch_p(a: Sample, b: Sample, alternative: str) -> float:
    """Welch t-test p-value of ``a`` against ``b`` from summary statistics.

    ``alternative``: ``"less"`` (mean a < mean b), ``"greater"`` or ``"two-sided"``. NaN when
    either side has fewer than two runs. Two samples without spread are compared exactly (p is 0
    or 1), as :func:`landmark_rl.report.stats.welch_less` does.
    """
    if a.n < 2 or b.n < 2 or not (math.isfinite(a.sd) and math.isfinite(b.sd)):
        return math.nan
    if a.sd == 0 and b.sd == 0:
        differ = {
            "less": a.mean < b.mean,
            "greater": a.mean > b.mean,
            "two-sided": a.mean != b.mean,
        }[alternative]
        return 0.0 if differ else 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = stats.ttest_ind_from_stats(
            a.mean, a.sd, a.n, b.mean, b.sd, b.n, equal_var=False, alternative=alternative
        )
    return float(result.pvalue)


# ----------------------------------------------------------------------------- evidence sources


class PairedRuns:
    """Our runs of one quantity: (domain, entry) → {run index: value}; compared run by run.

    ``seeding`` is the store's design (docs/semantics.md#seeding): under ``per_algorithm`` the
    runs of two entries are independent, and pairing them by run index stays valid (it merely
    gains nothing from shared streams).
    """

    paired = True
    test = "paired t"

    def __init__(
        self,
        cells: Mapping[tuple[str, str], Mapping[int, float]],
        *,
        margin: float = EQUIVALENCE_MARGIN,
        tie_tolerance: float = TIE_TOLERANCE,
        seeding: str = "common",
    ):
        self.cells = {
            key: {int(r): float(v) for r, v in runs.items() if math.isfinite(float(v))}
            for key, runs in cells.items()
        }
        #: Cells that were run but hold no finite value (a precision where nothing was
        #: identified): a check of them is not computable, but not because they were not run.
        self.without_values = {key for key, runs in self.cells.items() if not runs}
        self.cells = {key: runs for key, runs in self.cells.items() if runs}
        self.margin = margin
        self.tie_tolerance = tie_tolerance
        self.seeding = seeding

    def has(self, domain: str, entry: str) -> bool:
        return (domain, entry) in self.cells

    def mean(self, domain: str, entry: str) -> float:
        return float(np.mean(list(self.cells[(domain, entry)].values())))

    def pairs(self, domain: str, a: str, b: str) -> tuple[np.ndarray, np.ndarray]:
        """The two entries' values on their common run indices, in run order."""
        ra, rb = self.cells[(domain, a)], self.cells[(domain, b)]
        common = sorted(set(ra) & set(rb))
        return (
            np.asarray([ra[i] for i in common], dtype=np.float64),
            np.asarray([rb[i] for i in common], dtype=np.float64),
        )

    def difference(self, domain: str, a: str, b: str) -> MeanDifference:
        return paired_difference(*self.pairs(domain, a, b))

    def effect(self, domain: str, a: str, b: str) -> dict[str, Any]:
        """The paired comparison (difference and ratio with their paired bootstrap intervals)."""
        x, y = self.pairs(domain, a, b)
        return paired_comparison(
            x, y, margin=self.margin, tie_tolerance=self.tie_tolerance
        ).to_json()


class SummaryTable:
    """Cells known only by summaries (the paper's Table 2), compared by the unpaired Welch t."""

    paired = False
    test = "Welch t (unpaired summaries)"

    def __init__(
        self,
        samples: Mapping[tuple[str, str], Sample],
        *,
        margin: float = EQUIVALENCE_MARGIN,
        tie_tolerance: float = TIE_TOLERANCE,
    ):
        self.samples = dict(samples)
        self.margin = margin
        self.tie_tolerance = tie_tolerance

    def has(self, domain: str, entry: str) -> bool:
        return (domain, entry) in self.samples

    def mean(self, domain: str, entry: str) -> float:
        return self.samples[(domain, entry)].mean

    def difference(self, domain: str, a: str, b: str) -> MeanDifference:
        x, y = self.samples[(domain, a)], self.samples[(domain, b)]
        return welch_difference(x.mean, x.sd, x.n, y.mean, y.sd, y.n)

    def effect(self, domain: str, a: str, b: str) -> dict[str, Any]:
        """The difference with its Welch t interval and the ratio of means (no interval)."""
        d = self.difference(domain, a, b)
        half = math.nan
        if d.testable:
            half = float(stats.t.ppf(1 - ALPHA / 2, d.df)) * d.se
        ratio = self.mean(domain, a) / self.mean(domain, b) if self.mean(domain, b) else math.nan
        return {
            "difference": {
                "mean": _finite_or_none(d.mean),
                "ci_low": _finite_or_none(d.mean - half),
                "ci_high": _finite_or_none(d.mean + half),
                "ci_method": "Welch t",
            },
            "ratio": {
                "mean": _finite_or_none(ratio),
                "ci_low": None,
                "ci_high": None,
                "ci_method": "none",
            },
            "test": self.test,
        }


Source = PairedRuns | SummaryTable
StepTable = Mapping[tuple[str, str], Sample]


def run_table(cells: Mapping[tuple[str, str], Iterable[float]]) -> dict[tuple[str, str], Sample]:
    """A step table from run values: (domain, algorithm) → the runs' mean steps per episode."""
    out = {}
    for key, values in cells.items():
        sample = Sample.of(values)
        if sample is not None:
            out[key] = sample
    return out


def paper_table(
    table2: Mapping[str, Mapping[str, tuple[float, float]]] = PAPER_TABLE2,
    n: int = PAPER_RUNS,
) -> dict[tuple[str, str], Sample]:
    """The paper's Table 2 as a step table (means, SDs from the 95% CIs, n runs each)."""
    return {
        (domain, algorithm): Sample.from_ci(mean, half, n)
        for domain, row in table2.items()
        for algorithm, (mean, half) in row.items()
    }


# ----------------------------------------------------------------------------- checks


def _finite_or_none(p: float) -> float | None:
    return None if not math.isfinite(p) else float(p)


def _missing(source: Source, domain: str, entries: Iterable[str]) -> list[str]:
    return [e for e in entries if not source.has(domain, e)]


def _missing_check(source: Source, domain: str, missing: list[str], **fields: Any) -> dict:
    """The check of entries the source does not hold: ``missing`` lists them all, and
    ``no_value`` those among them that were run but gave no finite value."""
    ran: set[tuple[str, str]] = getattr(source, "without_values", set())
    no_value = [e for e in missing if (domain, e) in ran]
    check = {"domain": domain, **fields, "missing": missing}
    if no_value:
        check["no_value"] = no_value
    return check


def _base(source: Source, domain: str, a: str, b: str, **extra: Any) -> dict[str, Any]:
    d = source.difference(domain, a, b)
    return {
        "domain": domain,
        "first": a,
        "second": b,
        f"mean_{a}": source.mean(domain, a),
        f"mean_{b}": source.mean(domain, b),
        "mean_first": source.mean(domain, a),
        "mean_second": source.mean(domain, b),
        "effect": source.effect(domain, a, b),
        "test": source.test,
        **extra,
        "_difference": d,
    }


def compare_check(
    source: Source, domain: str, a: str, b: str, relation: str, **extra: Any
) -> dict[str, Any]:
    """One check of ``a`` against ``b`` on ``domain`` (relation ``lower``, ``higher``, ``at_most``,
    ``equivalent``), its raw p-values filled in, its outcome left to :func:`judge_family`.

    A check of an entry the source does not hold is ``{"domain", "missing": [...]}``.
    """
    missing = _missing(source, domain, (a, b))
    if missing:
        return _missing_check(source, domain, missing, first=a, second=b, relation=relation)
    check = _base(source, domain, a, b, relation=relation, **extra)
    d: MeanDifference = check["_difference"]
    margin = source.margin * abs(check["mean_second"])
    tost = d.tost(margin, source.margin, ALPHA)
    check["margin"] = margin
    check["p_equivalence"] = _finite_or_none(tost.p_equivalence)
    if relation == "lower":
        check["p_value"] = _finite_or_none(d.p_below(0.0))
        check["p_other"] = _finite_or_none(d.p_above(0.0))
    elif relation == "higher":
        check["p_value"] = _finite_or_none(d.p_above(0.0))
        check["p_other"] = _finite_or_none(d.p_below(0.0))
    elif relation == "at_most":
        check["p_value"] = _finite_or_none(d.p_below(0.0))
        check["p_other"] = _finite_or_none(d.p_above(0.0))
    elif relation == "equivalent":
        check["p_value"] = _finite_or_none(tost.p_difference)
        check["p_other"] = None
    else:
        raise ValueError(f"unknown relation {relation!r}")
    return check


def close_check(source: Source, domain: str, automatic: str) -> dict[str, Any]:
    """Non-inferiority of ``automatic`` against SarsaLandmark, margin a fraction of the
    Sarsa(λ)–SarsaLandmark gap (0 when SarsaLandmark does not beat Sarsa(λ))."""
    missing = _missing(source, domain, (automatic, LANDMARK, SARSA))
    if missing:
        return _missing_check(source, domain, missing, first=automatic, second=LANDMARK)
    check = _base(source, domain, automatic, LANDMARK, relation="close", algorithm=automatic)
    gap = source.mean(domain, SARSA) - source.mean(domain, LANDMARK)
    margin = CLOSE_GAP_FRACTION * max(gap, 0.0)
    d: MeanDifference = check["_difference"]
    check.update(
        mean_sarsa_lambda=source.mean(domain, SARSA),
        gap=gap,
        margin=margin,
        gap_closed=(
            (source.mean(domain, SARSA) - source.mean(domain, automatic)) / gap if gap > 0 else None
        ),
        p_value=_finite_or_none(d.p_below(margin)),  # H0: variant − SarsaLandmark ≥ margin
        p_other=_finite_or_none(d.p_above(margin)),  # H0: variant − SarsaLandmark ≤ margin
    )
    return check


def _adjusted(checks: list[dict[str, Any]], key: str) -> list[float | None]:
    raw = [c.get(key) for c in checks]
    return [_finite_or_none(p) for p in holm([math.nan if p is None else p for p in raw])]


def judge_family(checks: list[dict[str, Any]], tie_tolerance: float = TIE_TOLERANCE) -> None:
    """Holm-adjust the family's p-values and set each check's ``holds`` and ``outcome``, in place.

    ``holds``: True / False / None (inconclusive); ``outcome`` says it in words.
    """
    present = [c for c in checks if "missing" not in c]
    for key in ("p_value", "p_other", "p_equivalence"):
        for check, adjusted in zip(present, _adjusted(present, key), strict=True):
            check[f"{key}_adjusted"] = adjusted
    for c in present:
        c.pop("_difference", None)
        relation = c["relation"]

        def significant(key: str, check: dict[str, Any] = c) -> bool:
            p = check.get(f"{key}_adjusted")
            return p is not None and p < ALPHA

        same = tied(c["mean_first"], c["mean_second"], tie_tolerance)
        equivalent = significant("p_equivalence")
        if c.get("p_value") is None:  # too few runs for a test
            c["holds"], c["outcome"] = None, NOT_MEASURED
        elif relation in ("lower", "higher"):
            if significant("p_value") and not same:
                c["holds"], c["outcome"] = True, "yes"
            elif same or equivalent or significant("p_other"):
                c["holds"], c["outcome"] = False, "no"
            else:
                c["holds"], c["outcome"] = None, INCONCLUSIVE
        elif relation == "at_most":
            if significant("p_value") or equivalent or same:
                c["holds"], c["outcome"] = True, "yes"
            elif significant("p_other"):
                c["holds"], c["outcome"] = False, "no"
            else:
                c["holds"], c["outcome"] = None, INCONCLUSIVE
        elif relation == "equivalent":
            if equivalent:
                c["holds"], c["outcome"] = True, "equivalent"
            elif significant("p_value"):
                c["holds"], c["outcome"] = False, "different"
            else:
                c["holds"], c["outcome"] = None, INCONCLUSIVE
        elif relation == "close":
            if significant("p_value"):
                c["holds"], c["outcome"] = True, "close"
            elif significant("p_other"):
                c["holds"], c["outcome"] = False, "not close"
            else:
                c["holds"], c["outcome"] = None, INCONCLUSIVE


def verdict(checks: list[dict[str, Any]]) -> str:
    """The claim's verdict from its judged checks.

    ``not computable`` when an entry it needs was not run; ``not measured`` when there is no
    check or a check has too few runs for a test; ``does not hold`` when a check fails;
    ``holds`` when every check holds; otherwise ``inconclusive``.
    """
    if any("missing" in c for c in checks):
        return NOT_COMPUTABLE
    if not checks or any(c.get("outcome") == NOT_MEASURED for c in checks):
        return NOT_MEASURED
    if any(c.get("holds") is False for c in checks):
        return FAILS
    if all(c.get("holds") is True for c in checks):
        return HOLDS
    return INCONCLUSIVE


def majority_verdict(checks: list[dict[str, Any]]) -> str:
    """Holds ("generally") on more than half of the checks; fails when at least half fail."""
    if any("missing" in c for c in checks):
        return NOT_COMPUTABLE
    if not checks or any(c.get("outcome") == NOT_MEASURED for c in checks):
        return NOT_MEASURED
    yes = sum(c.get("holds") is True for c in checks)
    no = sum(c.get("holds") is False for c in checks)
    if yes > len(checks) / 2:
        return HOLDS
    if no >= len(checks) / 2:
        return FAILS
    return INCONCLUSIVE


def missing_entries(checks: list[dict[str, Any]]) -> list[str]:
    """The entries a claim needs that were not run (sorted, each once); entries that ran but
    gave no finite value are the checks' ``no_value``."""
    return sorted(
        {e for c in checks for e in c.get("missing", ()) if e not in c.get("no_value", ())}
    )


# ----------------------------------------------------------------------------- claims

CheckFunction = Callable[[Source, list[str]], list[dict[str, Any]]]


@dataclass(frozen=True)
class StepClaim:
    """A claim on mean steps: its id, the paper's statement, the rule, where it applies."""

    id: str
    claim: str
    rule: str
    scope: str  # "every" or a comma-separated list of domains
    checks: CheckFunction

    def domains(self, domains: list[str]) -> list[str]:
        if self.scope == "every":
            return list(domains)
        wanted = [d.strip() for d in self.scope.split(",")]
        return [d for d in wanted if d in domains]

    def judge(self, source: Source, domains: list[str]) -> tuple[str, list[dict[str, Any]]]:
        checks = self.checks(source, self.domains(domains))
        judge_family(checks, source.tie_tolerance)
        return verdict(checks), checks


_HOLM = "Holm-adjusted over the claim's tests"
_LOWER = (
    f"mean steps lower and the one-sided test of 'not lower' rejected (p < {ALPHA}, {_HOLM}); "
    "fails when equivalent (TOST ±margin) or significantly higher; otherwise inconclusive"
)

STEP_CLAIMS: tuple[StepClaim, ...] = (
    StepClaim(
        "landmark_beats_sarsa",
        "SarsaLandmark beats Sarsa(λ) on every domain.",
        _LOWER + ", on each domain",
        "every",
        lambda s, ds: [compare_check(s, d, LANDMARK, SARSA, "lower") for d in ds],
    ),
    StepClaim(
        "automatic_beat_sarsa",
        "SarsaLandmark+MDD and SarsaLandmark+DDCF beat Sarsa(λ) on every domain.",
        _LOWER + ", each variant on each domain",
        "every",
        lambda s, ds: [
            compare_check(s, d, auto, SARSA, "lower", algorithm=auto)
            for d in ds
            for auto in AUTOMATIC
        ],
    ),
    StepClaim(
        "automatic_close_to_landmark",
        "Both automatic variants come close to SarsaLandmark (our reading of 'a similar learning "
        "performance').",
        "non-inferiority: the variant's mean steps exceed SarsaLandmark's by less than "
        f"{CLOSE_GAP_FRACTION} × (Sarsa(λ) − SarsaLandmark), one-sided test p < {ALPHA} "
        f"({_HOLM}); not close when the excess is significantly above that margin; otherwise "
        "inconclusive. Looser than what §4.3 states ('no significant difference'), which "
        "automatic_no_significant_difference judges",
        "every",
        lambda s, ds: [close_check(s, d, auto) for d in ds for auto in AUTOMATIC],
    ),
    StepClaim(
        "automatic_no_significant_difference",
        "There is no significant difference between SarsaLandmark, SarsaLandmark+MDD and "
        "SarsaLandmark+DDCF (§4.3).",
        "equivalence (TOST) of each variant with SarsaLandmark within ±margin × SarsaLandmark's "
        f"mean steps, p < {ALPHA} ({_HOLM}): equivalent / different (two-sided test rejects "
        "no difference) / inconclusive, on each domain",
        "every",
        lambda s, ds: [
            compare_check(s, d, auto, LANDMARK, "equivalent", algorithm=auto)
            for d in ds
            for auto in AUTOMATIC
        ],
    ),
    StepClaim(
        "automatic_beat_landmark_large",
        "In the large problems the automatic variants reach the goal faster than SarsaLandmark "
        "with provided landmarks (§4.3).",
        _LOWER + ", each variant against SarsaLandmark on large_landmark_grid and elevator_escape",
        ", ".join(PAPER_LARGE_DOMAINS),
        lambda s, ds: [
            compare_check(s, d, auto, LANDMARK, "lower", algorithm=auto)
            for d in ds
            for auto in AUTOMATIC
        ],
    ),
    StepClaim(
        "ddcf_steps_le_mdd",
        "DDCF ≤ MDD in steps on zigzag and virtual_office.",
        "SarsaLandmark+DDCF's mean steps significantly lower than or equivalent (TOST ±margin) to "
        f"SarsaLandmark+MDD's holds; significantly higher fails (p < {ALPHA}, {_HOLM}); otherwise "
        "inconclusive",
        "zigzag, virtual_office",
        lambda s, ds: [compare_check(s, d, DDCF, MDD, "at_most") for d in ds],
    ),
)


def _paper_domains(domains: list[str]) -> list[str]:
    """The domains a paper verdict covers: ours where the paper has them, else all of its own."""
    covered = [d for d in domains if d in PAPER_TABLE2]
    return covered or list(PAPER_TABLE2)


def step_claims(
    source: PairedRuns,
    domains: list[str],
    paper: SummaryTable | None = None,
) -> list[dict[str, Any]]:
    """Every claim on mean steps, judged on ``source`` (ours) and on the paper's Table 2.

    The paper verdict covers the same domains as ours (those of them the paper has), so both
    columns judge the same statement; it is unpaired (the paper's runs are summaries).
    """
    paper = paper or SummaryTable(paper_table(), margin=source.margin)
    paper_domains = _paper_domains(list(domains))
    out = []
    for claim in STEP_CLAIMS:
        ours, checks = claim.judge(source, list(domains))
        theirs, paper_checks = claim.judge(paper, paper_domains)
        out.append(
            {
                "id": claim.id,
                "claim": claim.claim,
                "rule": claim.rule,
                "scope": f"{len(domains)} domain(s) with results"
                if claim.scope == "every"
                else claim.scope,
                "verdict": ours,
                "missing_entries": missing_entries(checks),
                "test": source.test,
                "checks": checks,
                "paper_verdict": theirs,
                "paper_test": paper.test,
                "paper_checks": paper_checks,
            }
        )
    return out


def add_paper_verdicts(claims: list[dict[str, Any]], domains: list[str]) -> list[dict[str, Any]]:
    """Give every claim without one a ``paper_verdict`` (and ``paper_checks``), in place.

    Claims on Figures 4 and 5, and any claim this module does not know, are ``not computable``
    from the paper's numbers, with the reason in ``paper_note``.
    """
    for claim in claims:
        if "paper_verdict" in claim:
            continue
        claim["paper_verdict"] = NOT_COMPUTABLE
        claim["paper_checks"] = []
        claim["paper_note"] = NOT_COMPUTABLE_REASONS.get(
            claim["id"], "the paper prints no numbers for it"
        )
    return claims


def disagreements(ours: list[dict[str, Any]], other: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Claims two reports decide differently: one says ``holds`` and the other ``does not hold``.

    ``inconclusive`` (and ``not measured`` / ``not computable``) is never a disagreement: a run
    with fewer runs per cell may be unable to decide what a larger one decides.
    """
    theirs = {c["id"]: c["verdict"] for c in other}
    out = []
    for claim in ours:
        a, b = claim["verdict"], theirs.get(claim["id"])
        if a in DECIDED and b in DECIDED and a != b:
            out.append({"id": claim["id"], "verdict": a, "other_verdict": b})
    return out
