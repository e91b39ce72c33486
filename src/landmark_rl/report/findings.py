"""The findings that open report.md: 5–8 sentences in plain words, each built from report numbers.

:func:`findings` reads only the report's content (what report.json holds), so the sentences can
be regenerated from a report.json and compared; every number a sentence quotes is listed with the
path of the value it was formatted from (``values``), so a test can check the quoted text against
report.json. A sentence whose numbers a spec did not produce is left out (a spec without the
ablation gets no ablation sentence).
"""

from __future__ import annotations

import math
from typing import Any

from landmark_rl.report.formats import domain_label

LANDMARK, MDD, DDCF = "sarsa_landmark", "sarsa_landmark_mdd", "sarsa_landmark_ddcf"
METHOD = {MDD: "MDD", DDCF: "DDCF"}


def resolve(content: Any, path: str) -> Any:
    """The value at a slash-separated path of the report content (list items by index)."""
    value = content
    for part in path.split("/"):
        value = value[int(part)] if isinstance(value, list) else value[part]
    return value


class _Sentence:
    """A sentence being built: its text and the values it quotes (path, value, shown text)."""

    def __init__(self, content: dict[str, Any], fid: str):
        self.content = content
        self.id = fid
        self.values: list[dict[str, Any]] = []

    def number(self, path: str, digits: int = 2, percent: bool = False) -> str:
        value = resolve(self.content, path)
        shown = f"{100 * value:.0f}%" if percent else f"{value:.{digits}f}"
        self.values.append({"path": path, "value": value, "shown": shown})
        return shown

    def done(self, text: str) -> dict[str, Any]:
        return {"id": self.id, "text": text, "values": self.values}


def _versus_none(content: dict[str, Any], algorithm: str) -> list[tuple[int, int, dict]]:
    """(row index, test index, test) of every domain's comparison of ``algorithm`` with none."""
    out = []
    for i, row in enumerate(content.get("what_drives_the_gain") or []):
        for j, test in enumerate(row.get("versus_no_landmarks") or []):
            if test.get("algorithm") == algorithm:
                out.append((i, j, test))
    return out


def _landmarks_vs_none(content: dict[str, Any]) -> dict[str, Any] | None:
    tests = _versus_none(content, LANDMARK)
    if not tests:
        return None
    s = _Sentence(content, "landmarks_versus_lambda_one")
    rows = content["what_drives_the_gain"]
    not_faster = [(i, j, t) for i, j, t in tests if t.get("outcome") != "faster"]
    ratios = []
    for i, j, test in tests:
        if test["comparison"]["ratio"].get("mean") is not None:
            path = f"what_drives_the_gain/{i}/versus_no_landmarks/{j}/comparison/ratio/mean"
            ratios.append(f"{domain_label(rows[i]['domain'])} ×{s.number(path)}")
    text = (
        f"On {len(not_faster)} of {len(tests)} domains SarsaLandmark with the true landmarks is "
        "not significantly faster than the same agent without landmarks (λ = 1); its mean steps "
        "relative to no landmarks: " + ", ".join(ratios) + "."
    )
    return s.done(text)


def _lambda_share(content: dict[str, Any]) -> dict[str, Any] | None:
    rows = content.get("what_drives_the_gain") or []
    shares = [(i, r["lambda_one_share"]) for i, r in enumerate(rows) if r.get("lambda_one_share")]
    if not shares:
        return None
    s = _Sentence(content, "lambda_one_share")
    low = min(shares, key=lambda x: x[1])[0]
    high = max(shares, key=lambda x: x[1])[0]
    if low == high:  # one domain has a gain to share (or all shares are equal)
        share = s.number(f"what_drives_the_gain/{low}/lambda_one_share", percent=True)
        where = (
            domain_label(rows[low]["domain"])
            if len(shares) == 1
            else f"each of {len(shares)} domains"
        )
        return s.done(
            f"λ = 1 alone (SarsaLandmark with no landmarks) already brings {share} of "
            f"SarsaLandmark's gain over Sarsa(λ) ({where})."
        )
    text = (
        "λ = 1 alone (SarsaLandmark with no landmarks) already brings "
        f"{s.number(f'what_drives_the_gain/{low}/lambda_one_share', percent=True)} "
        f"({domain_label(rows[low]['domain'])}) to "
        f"{s.number(f'what_drives_the_gain/{high}/lambda_one_share', percent=True)} "
        f"({domain_label(rows[high]['domain'])}) of SarsaLandmark's gain over Sarsa(λ)."
    )
    return s.done(text)


def _automatic_vs_none(content: dict[str, Any]) -> dict[str, Any] | None:
    tests = _versus_none(content, MDD) + _versus_none(content, DDCF)
    if not tests:
        return None
    s = _Sentence(content, "automatic_versus_lambda_one")
    slower = sum(t.get("outcome") == "slower" for _, _, t in tests)
    faster = sum(t.get("outcome") == "faster" for _, _, t in tests)
    rest = len(tests) - slower - faster
    text = (
        f"With the paper's identification, MDD and DDCF are slower than no landmarks in {slower} "
        f"and faster in {faster} of {len(tests)} domain–method pairs ({rest} equivalent or "
        "inconclusive)."
    )
    return s.done(text)


def _claims(content: dict[str, Any]) -> dict[str, Any] | None:
    claims = content.get("claims") or []
    if not claims:
        return None
    s = _Sentence(content, "claim_verdicts")
    counts: dict[str, int] = {}
    for claim in claims:
        counts[claim["verdict"]] = counts.get(claim["verdict"], 0) + 1
    order = ("holds", "does not hold", "inconclusive", "not stable between runs",
             "not distinguishable", "not computable", "not measured")  # fmt: skip
    parts = [f"{counts[v]} {v}" for v in order if counts.get(v)]
    parts += [f"{n} {v}" for v, n in counts.items() if v not in order]
    text = f"Of the paper's {len(claims)} claims judged on our runs: " + ", ".join(parts) + "."
    return s.done(text)


def _equivalence(content: dict[str, Any]) -> dict[str, Any] | None:
    claims = content.get("claims") or []
    index = next(
        (i for i, c in enumerate(claims) if c["id"] == "automatic_no_significant_difference"),
        None,
    )
    if index is None or not claims[index]["checks"]:
        return None
    checks = [c for c in claims[index]["checks"] if "missing" not in c]
    if not checks:
        return None
    s = _Sentence(content, "automatic_equivalent_to_landmark")
    outcomes: dict[str, int] = {}
    for check in checks:
        outcomes[check["outcome"]] = outcomes.get(check["outcome"], 0) + 1
    margin = s.number("statistics/equivalence_margin", percent=True)
    text = (
        f"Against SarsaLandmark with the true landmarks (equivalence margin ±{margin}), the "
        f"automatic variants are equivalent in {outcomes.get('equivalent', 0)}, different in "
        f"{outcomes.get('different', 0)} and inconclusive in "
        f"{outcomes.get('inconclusive', 0)} of {len(checks)} domain–method pairs."
    )
    return s.done(text)


def _cpu(content: dict[str, Any]) -> dict[str, Any] | None:
    rows = content.get("identification_cpu") or []
    claims = content.get("claims") or []
    claim = next((c for c in claims if c["id"] == "ddcf_less_cpu"), None)
    measured = [(i, r) for i, r in enumerate(rows) if r["ratio"].get("mean") is not None]
    if claim is None or not measured:
        return None
    s = _Sentence(content, "identification_cpu")
    low = min(measured, key=lambda x: x[1]["ratio"]["mean"])[0]
    high = max(measured, key=lambda x: x[1]["ratio"]["mean"])[0]
    text = (
        f"DDCF needs less identification CPU than MDD: {claim['verdict']} (DDCF / MDD "
        f"{s.number(f'identification_cpu/{low}/ratio/mean')} on "
        f"{domain_label(rows[low]['domain'])} "
        f"to {s.number(f'identification_cpu/{high}/ratio/mean')} on "
        f"{domain_label(rows[high]['domain'])}, {rows[0]['source']})."
    )
    return s.done(text)


def _improved_cpu(content: dict[str, Any]) -> dict[str, Any] | None:
    rows = content.get("discovery_presets") or []
    measured = [
        (i, r)
        for i, r in enumerate(rows)
        if (r.get("identification_cpu_ratio_to_paper") or {}).get("mean") is not None
    ]
    if not measured:
        return None
    s = _Sentence(content, "improved_identification_cpu")
    key = "identification_cpu_ratio_to_paper"
    low = min(measured, key=lambda x: x[1][key]["mean"])
    high = max(measured, key=lambda x: x[1][key]["mean"])
    text = (
        "The improved preset's identification costs "
        f"{s.number(f'discovery_presets/{low[0]}/{key}/mean', digits=1)}× "
        f"({METHOD.get(low[1]['algorithm'].removesuffix('_improved'), '')} on "
        f"{domain_label(low[1]['domain'])}) to "
        f"{s.number(f'discovery_presets/{high[0]}/{key}/mean', digits=1)}× "
        f"({METHOD.get(high[1]['algorithm'].removesuffix('_improved'), '')} on "
        f"{domain_label(high[1]['domain'])}) the paper preset's CPU ("
        f"{'CPU pass' if high[1].get('identification_cpu_source') == 'cpu pass' else 'in-sweep'}"
        " seconds, same runs)."
    )
    return s.done(text)


def _oracle_share(content: dict[str, Any]) -> dict[str, Any] | None:
    split = content.get("cpu_split") or {}
    fraction = (split.get("fractions") or {}).get("oracles")
    if fraction is None or not math.isfinite(fraction):
        return None
    s = _Sentence(content, "cpu_split")
    text = (
        "Of the sweep's CPU, learning took "
        f"{s.number('cpu_split/fractions/learning', percent=True)}, identification "
        f"{s.number('cpu_split/fractions/identification', percent=True)} and the oracle "
        f"diagnostics {s.number('cpu_split/fractions/oracles', percent=True)}."
    )
    return s.done(text)


#: The findings in the order report.md gives them.
BUILDERS = (
    _landmarks_vs_none,
    _lambda_share,
    _automatic_vs_none,
    _equivalence,
    _claims,
    _cpu,
    _improved_cpu,
    _oracle_share,
)


def findings(content: dict[str, Any]) -> list[dict[str, Any]]:
    """The findings of a report's content: ``{"id", "text", "values"}`` per sentence, at most 8.

    ``values`` lists each number the text quotes: the path of its value in the content, the
    value and the text it was shown as.
    """
    out = []
    for build in BUILDERS:
        sentence = build(content)
        if sentence is not None:
            out.append(sentence)
    return out
