"""Plain numpy versions of the identification arithmetic, which the tests compare the compiled
production code against (docs/paper-map.md): instance probabilities and log DD (eq. (8)–(9)),
BC (eq. (10)) and the float congestion ratio (eq. (12)). Nothing in the package calls them.
"""

from __future__ import annotations

import numpy as np

from landmark_rl.discovery.graph import bridging_fractions


def instance_probabilities(distances: np.ndarray, sigma: float, p_max: float) -> np.ndarray:
    """Pr(B_ij ∈ c) = min(exp(−(d(B_ij, c)/σ)²), p_max), and 0 where c is unreachable.

    The cap p_max < 1 is the remedy for the trap of docs/semantics.md#trap: uncapped, a concept's
    own instance has probability exactly 1 and a single negative bag containing the concept (failed
    episodes pass through doorways too) would set its DD to 0 for good.

    Args:
        distances: hop distances, ``distances[j, c]`` from instance j to concept c (``inf`` when
            unreachable).
        sigma: the Gaussian width σ > 0.
        p_max: the cap, in (0, 1).
    """
    d = np.asarray(distances, dtype=np.float64)
    with np.errstate(invalid="ignore", over="ignore"):
        p = np.exp(-np.square(d / sigma))
    p[~np.isfinite(d)] = 0.0
    return np.minimum(p, p_max)


def log_diverse_density(
    bags: np.ndarray, positive: np.ndarray, log1m_probabilities: np.ndarray
) -> np.ndarray:
    """log DD(c) of every concept column (eq. (8)–(9)), ``-inf`` where DD = 0.

    Args:
        bags: (n_bags, O) 0/1 matrix, row i the distinct observations of bag i.
        positive: (n_bags,) bool labels.
        log1m_probabilities: (O, C) matrix log(1 − Pr(instance j ∈ concept c)).

    Returns:
        (C,) float64 log DD.
    """
    bags = np.asarray(bags, dtype=np.float64)
    positive = np.asarray(positive, dtype=bool)
    log_none = bags @ log1m_probabilities  # log Π_j (1 − p_jc), one row per bag
    with np.errstate(divide="ignore"):
        log_pos = np.log(-np.expm1(log_none[positive]))  # log(1 − Π_j (1 − p_jc))
    return log_pos.sum(axis=0) + log_none[~positive].sum(axis=0)


def bridging_coefficient(undirected: np.ndarray) -> np.ndarray:
    """Bridging coefficient BC(v) of every vertex (eq. (10), Hwang et al. 2008).

    BC(v) = d(v)^-1 / Σ_{v' ∈ N(v)} d(v')^-1 on the undirected simple graph. An isolated vertex
    (degree 0) bridges nothing: its BC is 0. Computed exactly as a fraction of integers and
    rounded once (:func:`~landmark_rl.discovery.interaction_graph.refresh_bridging`), so the
    result depends on the graph alone, not on the BLAS build, the summation order or the memory
    layout.
    """
    return bridging_fractions(undirected)[0]


def congestion_ratio(bc: np.ndarray, cc: np.ndarray) -> np.ndarray:
    """Congestion ratio CR^(k) = BC / CC^(k) (eq. (12)).

    A vertex with CC^(k) = 0 and BC > 0 bridges without any clustering around it, the limit of
    the ratio: its CR is ``inf``. An isolated vertex (BC = 0, CC = 0) has CR 0. This is the
    plain float quotient; C_f itself uses the correctly rounded exact ratio
    (:func:`landmark_rl.discovery.interaction_graph.congestion_filter`), which can differ in the
    last bit.
    Peak comparisons between ``inf`` values fall back to BC (see :func:`local_peaks` and
    :func:`landmark_rl.discovery.filtering.filter_concepts`).
    """
    bc = np.asarray(bc, dtype=np.float64)
    cc = np.asarray(cc, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        cr = bc / cc
    cr[(cc == 0) & (bc > 0)] = np.inf
    cr[(cc == 0) & (bc <= 0)] = 0.0
    return cr
