"""The rules behind the paper's claims on mean steps, applied to our runs and to the paper's table.

Every rule reads a *step table*: (domain, algorithm) → :class:`Sample` (mean, sample standard
deviation, number of runs), all a Welch test needs. Our runs give it through :func:`run_table`;
the paper's Table 2 gives it through :func:`paper_table`, which recovers each cell's standard
deviation from its 95% CI half-width and n = 50 runs: ``sd = half · √n / t_{0.975, n−1}``.
So each claim gets two verdicts by one rule: ``verdict`` (our runs) and ``paper_verdict`` (the
paper's own numbers); ``not computable`` where the paper prints no numbers (Figures 4 and 5).

Claims and rules (docs/decisions.md#claims):

- ``landmark_beats_sarsa``, ``automatic_beat_sarsa``: "A beats B" = mean steps lower and a
  one-sided Welch t-test p < 0.05, on each domain.
- ``automatic_close_to_landmark``: gap closed = (Sarsa(λ) − variant) / (Sarsa(λ) −
  SarsaLandmark) ≥ 0.5, or the variant at least as good as SarsaLandmark. Our reading of "a
  similar learning performance"; looser than the paper's own words in §4.3, which the next claim
  judges.
- ``automatic_no_significant_difference``: "no significant difference between SarsaLandmark,
  SarsaLandmark with MDD and SarsaLandmark with DDCF" = for each domain and variant, a two-sided
  Welch t-test of the variant against SarsaLandmark gives p ≥ 0.05.
- ``automatic_beat_landmark_large``: on large_landmark_grid and elevator_escape, MDD and DDCF
  each beat SarsaLandmark (the "beats" rule).
- ``ddcf_steps_le_mdd``: mean steps of DDCF ≤ MDD's on zigzag and virtual_office (p beside).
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
    PAPER_TABLE3,
)

#: Significance level of every test behind a claim.
ALPHA = 0.05
#: An automatic variant "comes close" to SarsaLandmark when it closes at least this fraction of
#: the gap between Sarsa(λ) and SarsaLandmark. The paper's own Table 2 closes at least 0.64 of it
#: (MDD on virtual_office); fixed before any of our results existed.
CLOSE_GAP_FRACTION = 0.5

HOLDS, FAILS, NOT_MEASURED, NOT_COMPUTABLE = (
    "holds",
    "does not hold",
    "not measured",
    "not computable",
)
#: Every verdict a claim can get.
VERDICTS = (HOLDS, FAILS, NOT_MEASURED, NOT_COMPUTABLE)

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


StepTable = Mapping[tuple[str, str], Sample]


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


def _p(p: float) -> float | None:
    return None if math.isnan(p) else p


def beats(table: StepTable, domain: str, better: str, worse: str) -> dict[str, Any] | None:
    """``better`` beats ``worse`` on ``domain``: mean lower and one-sided Welch p < ALPHA."""
    a, b = table.get((domain, better)), table.get((domain, worse))
    if a is None or b is None:
        return None
    p = welch_p(a, b, "less")
    holds = None if math.isnan(p) else bool(a.mean < b.mean and p < ALPHA)
    return {
        "domain": domain,
        "better": better,
        "worse": worse,
        "mean_better": a.mean,
        "mean_worse": b.mean,
        "p_value": _p(p),
        "holds": holds,
    }


def close_to_landmark(table: StepTable, domain: str, automatic: str) -> dict[str, Any] | None:
    """The variant closes ≥ CLOSE_GAP_FRACTION of the Sarsa(λ)–SarsaLandmark gap (or beats it)."""
    sarsa, landmark = table.get((domain, SARSA)), table.get((domain, LANDMARK))
    auto = table.get((domain, automatic))
    if sarsa is None or landmark is None or auto is None:
        return None
    gap = sarsa.mean - landmark.mean
    closed = (sarsa.mean - auto.mean) / gap if gap > 0 else math.nan
    holds = bool(auto.mean <= landmark.mean or (gap > 0 and closed >= CLOSE_GAP_FRACTION))
    return {
        "domain": domain,
        "algorithm": automatic,
        "mean_sarsa_lambda": sarsa.mean,
        "mean_sarsa_landmark": landmark.mean,
        "mean_automatic": auto.mean,
        "gap_closed": None if math.isnan(closed) else closed,
        "holds": holds,
    }


def no_significant_difference(
    table: StepTable, domain: str, automatic: str
) -> dict[str, Any] | None:
    """Two-sided Welch test of the variant against SarsaLandmark: p ≥ ALPHA."""
    auto, landmark = table.get((domain, automatic)), table.get((domain, LANDMARK))
    if auto is None or landmark is None:
        return None
    p = welch_p(auto, landmark, "two-sided")
    return {
        "domain": domain,
        "algorithm": automatic,
        "versus": LANDMARK,
        "mean_automatic": auto.mean,
        "mean_sarsa_landmark": landmark.mean,
        "p_value_two_sided": _p(p),
        "holds": None if math.isnan(p) else bool(p >= ALPHA),
    }


def mean_at_most(table: StepTable, domain: str, first: str, second: str) -> dict[str, Any] | None:
    """Mean steps of ``first`` ≤ those of ``second`` (one-sided Welch p reported beside)."""
    a, b = table.get((domain, first)), table.get((domain, second))
    if a is None or b is None:
        return None
    p = welch_p(a, b, "less")
    return {
        "domain": domain,
        "first": first,
        "second": second,
        "attribute": "mean_steps",
        "relation": "<=",
        f"mean_{first}": a.mean,
        f"mean_{second}": b.mean,
        "n": [a.n, b.n],
        "p_value": _p(p),
        "holds": bool(a.mean <= b.mean),
    }


def verdict(checks: list[dict[str, Any]]) -> str:
    """holds when every check holds; not measured when there is none or one cannot be decided."""
    if not checks or any(c["holds"] is None for c in checks):
        return NOT_MEASURED
    return HOLDS if all(c["holds"] for c in checks) else FAILS


# ----------------------------------------------------------------------------- claims

CheckFunction = Callable[[StepTable, list[str]], list[dict[str, Any] | None]]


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

    def judge(self, table: StepTable, domains: list[str]) -> tuple[str, list[dict[str, Any]]]:
        present = [c for c in self.checks(table, self.domains(domains)) if c is not None]
        return verdict(present), present


STEP_CLAIMS: tuple[StepClaim, ...] = (
    StepClaim(
        "landmark_beats_sarsa",
        "SarsaLandmark beats Sarsa(λ) on every domain.",
        f"mean steps lower and one-sided Welch t-test p < {ALPHA}, on each domain",
        "every",
        lambda t, ds: [beats(t, d, LANDMARK, SARSA) for d in ds],
    ),
    StepClaim(
        "automatic_beat_sarsa",
        "SarsaLandmark+MDD and SarsaLandmark+DDCF beat Sarsa(λ) on every domain.",
        f"mean steps lower and one-sided Welch t-test p < {ALPHA}, each variant on each domain",
        "every",
        lambda t, ds: [beats(t, d, auto, SARSA) for d in ds for auto in AUTOMATIC],
    ),
    StepClaim(
        "automatic_close_to_landmark",
        "Both automatic variants come close to SarsaLandmark (our reading of 'a similar learning "
        "performance').",
        "gap closed = (Sarsa(λ) − variant) / (Sarsa(λ) − SarsaLandmark) in mean steps is at least "
        f"{CLOSE_GAP_FRACTION} (or the variant is at least as good as SarsaLandmark), on each "
        "domain. Looser than what §4.3 states ('no significant difference'), which "
        "automatic_no_significant_difference judges",
        "every",
        lambda t, ds: [close_to_landmark(t, d, auto) for d in ds for auto in AUTOMATIC],
    ),
    StepClaim(
        "automatic_no_significant_difference",
        "There is no significant difference between SarsaLandmark, SarsaLandmark+MDD and "
        "SarsaLandmark+DDCF (§4.3).",
        f"two-sided Welch t-test of each variant against SarsaLandmark gives p ≥ {ALPHA}, "
        "on each domain",
        "every",
        lambda t, ds: [no_significant_difference(t, d, auto) for d in ds for auto in AUTOMATIC],
    ),
    StepClaim(
        "automatic_beat_landmark_large",
        "In the large problems the automatic variants reach the goal faster than SarsaLandmark "
        "with provided landmarks (§4.3).",
        f"each variant's mean steps lower than SarsaLandmark's and one-sided Welch p < {ALPHA}, "
        "on large_landmark_grid and elevator_escape",
        ", ".join(PAPER_LARGE_DOMAINS),
        lambda t, ds: [beats(t, d, auto, LANDMARK) for d in ds for auto in AUTOMATIC],
    ),
    StepClaim(
        "ddcf_steps_le_mdd",
        "DDCF ≤ MDD in steps on zigzag and virtual_office.",
        "mean steps of SarsaLandmark+DDCF ≤ those of SarsaLandmark+MDD",
        "zigzag, virtual_office",
        lambda t, ds: [mean_at_most(t, d, DDCF, MDD) for d in ds],
    ),
)


def _paper_domains(domains: list[str]) -> list[str]:
    """The domains a paper verdict covers: ours where the paper has them, else all of its own."""
    covered = [d for d in domains if d in PAPER_TABLE2]
    return covered or list(PAPER_TABLE2)


def step_claims(table: StepTable, domains: list[str]) -> list[dict[str, Any]]:
    """Every claim on mean steps, judged on ``table`` (ours) and on the paper's Table 2.

    The paper verdict covers the same domains as ours (those of them the paper has), so both
    columns judge the same statement.
    """
    paper = paper_table()
    paper_domains = _paper_domains(list(domains))
    out = []
    for claim in STEP_CLAIMS:
        ours, checks = claim.judge(table, list(domains))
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
                "checks": checks,
                "paper_verdict": theirs,
                "paper_checks": paper_checks,
            }
        )
    return out


def paper_concept_checks(domains: list[str]) -> list[dict[str, Any]]:
    """Table 3 judged by the concept claim's rule: DDCF's |C_f| < MDD's |C| on each domain."""
    checks = []
    for domain in _paper_domains(list(domains)):
        counts = PAPER_TABLE3.get(domain)
        if counts is None:
            continue
        checks.append(
            {
                "domain": domain,
                "first": DDCF,
                "second": MDD,
                "attribute": "filtered_concepts",
                "relation": "<",
                f"mean_{DDCF}": float(counts["ddcf"]),
                f"mean_{MDD}": float(counts["mdd"]),
                "n": [PAPER_RUNS, PAPER_RUNS],
                "p_value": None,
                "holds": bool(counts["ddcf"] < counts["mdd"]),
            }
        )
    return checks


def add_paper_verdicts(claims: list[dict[str, Any]], domains: list[str]) -> list[dict[str, Any]]:
    """Give every claim without one a ``paper_verdict`` (and ``paper_checks``), in place.

    The concept claim is judged on Table 3's counts (no spread is printed, so no p-value);
    claims on Figures 4 and 5, and any claim this module does not know, are ``not computable``
    from the paper's numbers, with the reason in ``paper_note``.
    """
    for claim in claims:
        if "paper_verdict" in claim:
            continue
        if claim["id"] == "ddcf_fewer_concepts":
            checks = paper_concept_checks(domains)
            claim["paper_verdict"] = verdict(checks)
            claim["paper_checks"] = checks
            claim["paper_note"] = "Table 3 counts; no spread is printed, so the counts are compared"
            continue
        claim["paper_verdict"] = NOT_COMPUTABLE
        claim["paper_checks"] = []
        claim["paper_note"] = NOT_COMPUTABLE_REASONS.get(
            claim["id"], "the paper prints no numbers for it"
        )
    return claims
