"""Automatic landmark identification: diverse density (MDD) and DD with concept filtering (DDCF).

See :mod:`landmark_rl.discovery.identify` for the online identifiers (Algorithm 1),
:mod:`~landmark_rl.discovery.diverse_density` for bags and DD (eq. (7)–(9)),
:mod:`~landmark_rl.discovery.graph` and :mod:`~landmark_rl.discovery.filtering` for the
interaction graph and the congestion ratio (eq. (10)–(12), Algorithm 2). The compiled kernels:
:mod:`~landmark_rl.discovery.dd_search` (bags, DD and its peaks),
:mod:`~landmark_rl.discovery.bag_terms` (per-bag DD terms) and
:mod:`~landmark_rl.discovery.interaction_graph` (G and the concept filter, kept up to date).
"""

from landmark_rl.discovery.identify import (
    IDENTIFIER_KINDS,
    PRESET_NAMES,
    PRESETS,
    DDCFIdentifier,
    DiscoveryParams,
    DiscoveryStats,
    Identifier,
    MDDIdentifier,
    make_identifier,
    precision_recall,
)
from landmark_rl.discovery.report import format_landmarks

__all__ = [
    "IDENTIFIER_KINDS",
    "PRESETS",
    "PRESET_NAMES",
    "DDCFIdentifier",
    "DiscoveryParams",
    "DiscoveryStats",
    "Identifier",
    "MDDIdentifier",
    "format_landmarks",
    "make_identifier",
    "precision_recall",
]
