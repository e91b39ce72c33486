"""The reproduction report: statistics, Tables 1–3, Figures 4–5, learning curves, claims.

>>> from landmark_rl.report import write_report
>>> write_report("results/080a5b84b45b")          # doctest: +SKIP

A report reads its spec directory once (:class:`SweepData`); :func:`build_report` gives its
content (:class:`ReportContent`). The paper's numbers are in :mod:`landmark_rl.report.paper`.
"""

from landmark_rl.report.build import ReportContent, build_report, claims, collect, write_report
from landmark_rl.report.data import SweepData
from landmark_rl.report.stats import Estimate, mean_ci, welch_less

__all__ = [
    "Estimate",
    "ReportContent",
    "SweepData",
    "build_report",
    "claims",
    "collect",
    "mean_ci",
    "welch_less",
    "write_report",
]
