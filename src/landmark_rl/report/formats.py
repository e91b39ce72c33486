"""How report.md writes numbers, intervals, percentages, p-values and names (one place).

Every formatter takes what report.json holds (plain numbers, ``None`` for a missing value,
interval dicts with ``mean``, ``ci_low``, ``ci_high``) and writes ``–`` for what is missing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from landmark_rl.report.paper import ALGORITHM_LABELS, DOMAIN_LABELS

MISSING = "–"
MDD, DDCF = "sarsa_landmark_mdd", "sarsa_landmark_ddcf"


def domain_label(domain: str) -> str:
    """The paper's name of a domain (``4 rooms``), else the domain's own."""
    return DOMAIN_LABELS.get(domain, domain)


def algorithm_label(algorithm: str) -> str:
    """The registry's label of an entry, else the entry's own name."""
    return ALGORITHM_LABELS.get(algorithm, algorithm)


def method_label(algorithm: str) -> str:
    """``MDD`` or ``DDCF`` for the paper preset's identifiers, else the entry's name."""
    return "MDD" if algorithm == MDD else "DDCF" if algorithm == DDCF else algorithm


def number(x: Any, digits: int = 1) -> str:
    """``x`` with ``digits`` decimals; ``–`` for ``None`` and non-finite values."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return MISSING
    return f"{x:.{digits}f}"


def value(x: Any, digits: int = 2) -> str:
    """A table cell: floats with ``digits`` decimals, booleans as yes/no, ``–`` for ``None``
    and non-finite values, anything else as it prints."""
    if x is None:
        return MISSING
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return MISSING if not math.isfinite(x) else f"{x:.{digits}f}"
    return str(x)


def interval(
    d: Mapping[str, Any] | None, digits: int = 2, signed: bool = False, bracket: bool = False
) -> str:
    """``mean [low, high]`` of an interval dict; the mean alone where it has no interval
    (``bracket``: ``mean [–, –]`` instead); ``–`` without a mean. ``signed`` writes ``+``."""
    if not d or d.get("mean") is None:
        return MISSING
    if bracket:
        return (
            f"{number(d['mean'], digits)} [{number(d.get('ci_low'), digits)}, "
            f"{number(d.get('ci_high'), digits)}]"
        )
    form = f"{{:{'+' if signed else ''}.{digits}f}}"
    text = form.format(d["mean"])
    if d.get("ci_low") is not None and d.get("ci_high") is not None:
        text += f" [{form.format(d['ci_low'])}, {form.format(d['ci_high'])}]"
    return text


def interval_mean(d: Mapping[str, Any] | None, digits: int = 2) -> str:
    """The mean of an interval dict alone; ``–`` without one."""
    return number((d or {}).get("mean"), digits)


def estimate(d: Mapping[str, Any] | None, digits: int = 2) -> str:
    """A mean with its interval: ``mean [low, high]`` for a bootstrap interval (it has a
    ``ci_method``), ``mean ± half-width`` for a Student-t one; ``–`` with no runs."""
    if not d or d.get("n", 0) == 0 or d.get("mean") is None:
        return MISSING
    if "ci_method" in d:  # a bootstrap interval: asymmetric, shown as [low, high]
        if d.get("ci_low") is None:
            return f"{d['mean']:.{digits}f}"
        return f"{d['mean']:.{digits}f} [{d['ci_low']:.{digits}f}, {d['ci_high']:.{digits}f}]"
    if d.get("ci_half_width") is None:
        return f"{d['mean']:.{digits}f}"
    return f"{d['mean']:.{digits}f} ± {d['ci_half_width']:.{digits}f}"


def percent(x: float | None) -> str:
    """A fraction as a whole percentage (``0.25`` → ``25%``)."""
    return MISSING if x is None else f"{100 * x:.0f}%"


def p_value(p: float | None, equals: bool = True) -> str:
    """A p-value: ``< 0.001`` below that, else three decimals (after ``= `` with ``equals``)."""
    if p is None:
        return MISSING
    if p < 0.001:
        return "< 0.001"
    return f"= {p:.3f}" if equals else f"{p:.3f}"
