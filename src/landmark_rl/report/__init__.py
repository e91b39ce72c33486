"""The reproduction report: statistics, Tables 1–3, Figures 4–5, learning curves, claims.

>>> from landmark_rl.report import write_report
>>> write_report("results/080a5b84b45b")          # doctest: +SKIP

The paper's numbers are in :mod:`landmark_rl.report.paper`.
"""

from landmark_rl.report.build import build_report, claims, collect, write_report
from landmark_rl.report.stats import Estimate, mean_ci, welch_less

__all__ = ["Estimate", "build_report", "claims", "collect", "mean_ci", "welch_less", "write_report"]
