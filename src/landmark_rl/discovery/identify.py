"""Online landmark identifiers: MDD (McGovern & Barto's DD) and DDCF (Algorithm 1).

Both follow Algorithm 1 after every one of the first ``params.episodes`` episodes: make a bag,
update the concept set, search the DD peaks in the search set, add 1 to the running average ρ_c of
each peak, mark a peak as a landmark when ρ_c > θ and it passes the static filter, then decay every
ρ by λ. They differ in the distances and the search set:

* MDD: distances from the model's true observation transition graph, computed once per run
  before learning; search set = every observation seen so far.
* DDCF: distances from the interaction graph G built from the agent's own transitions, kept up to
  date edge by edge (:mod:`~landmark_rl.discovery.upkeep`); search set = C_f, the concepts with a
  peak congestion ratio among their neighbours in G (Algorithm 2).

A searched concept is a DD peak (default ``peak_neighbourhood="graph"``) when no concept of C
within ``peak_radius`` hops has a higher DD; see :class:`DiscoveryParams`.

Typical use (``landmark_rl.agents.learn`` does this)::

    identifier = make_identifier("ddcf", model, DiscoveryParams())
    for each episode of the first params.episodes:
        identifier.observe_episode(observations, actions, steps, success)
        landmarks = identifier.landmark_mask
    stats = identifier.stats()
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from landmark_rl.discovery.diverse_density import DiverseDensity
from landmark_rl.discovery.filtering import FilterResult
from landmark_rl.discovery.graph import (
    InteractionGraph,
    contracted_adjacency,
    hop_distances,
    local_peaks,
    observation_transition_graph,
    undirected_simple,
)
from landmark_rl.discovery.rounds import index_range, search_round
from landmark_rl.discovery.upkeep import adjacency_lists, ddcf_episode, insert_directed_edges
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP, corridor

#: Identifier kinds accepted by :func:`make_identifier`.
IDENTIFIER_KINDS = ("mdd", "ddcf")

#: Ways to measure d(B_ij, c); see :class:`DiscoveryParams`.
DISTANCE_MODES = ("undirected", "directed")

#: Which concepts a DD peak is compared with; see :class:`DiscoveryParams`.
PEAK_NEIGHBOURHOODS = ("graph", "adjacent", "contracted")

#: What a negative bag holds; see :class:`DiscoveryParams`.
NEGATIVE_BAGS = ("whole", "truncated")

#: How log DD is brought up to date each round; see :class:`DiscoveryParams`.
DD_UPDATE_MODES = ("incremental", "full")

#: DDCF redoes its distances by a search from every vertex instead of edge by edge when an
#: episode adds more than this many edges (measured on elevator_escape: 32 and 64 cost the same,
#: 16 and 128 more; results are identical either way).
REBUILD_EDGES = 32


#: Discovery presets (SPEC §6): ``paper`` is the paper's identification, every default of
#: :class:`DiscoveryParams`; ``improved`` was designed on generated maps only
#: (``landmark_rl.domains.generator.DESIGN_SET``; docs/decisions.md, "Discovery", issue 13),
#: never on the paper's five domains.
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {},
    # The aliasing filter over action sequences of up to 8 steps: on the first design set
    # (depth 4) it raised precision from 0.28 / 0.34 (MDD / DDCF) to 0.94 / 0.94 at the same
    # recall; on the second (equal_rooms_row, where true landmarks pay) depth 8 raised it
    # further, 0.75 / 0.80 -> 0.89 / 0.88, with steps 0.83 / 0.81 -> 0.77 / 0.77 x none. The
    # start filter on top: precision +0.04 / +0.05 there, same steps. min_support = 0.5: neutral
    # in precision and steps on the design sets, more maps no slower than none on the first set
    # (0.42 / 0.50 -> 0.54), recall -0.12 / -0.10 there (unique cells off the routes); the general
    # remedy for a DD peak seen in few positive bags (the two-room check). Measurements:
    # docs/decisions.md (issue 13).
    "improved": {"min_purity": 1.0, "purity_depth": 8, "start_filter": True, "min_support": 0.5},
}

#: Preset names, ``paper`` first (the default everywhere).
PRESET_NAMES = tuple(PRESETS)


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool):
        raise LandmarkRLError(f"discovery.{name}: expected a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise LandmarkRLError(f"discovery.{name}: expected a number, got {value!r}") from None
    if math.isnan(x):
        raise LandmarkRLError(f"discovery.{name}: expected a number, got {value!r}")
    return x


def _integer(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise LandmarkRLError(f"discovery.{name} must be an integer ≥ {minimum}, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class DiscoveryParams:
    """Parameters of automatic landmark identification (paper §3.3–3.6, §4.2).

    Attributes:
        episodes: identification runs after each of the first this many episodes (paper: 200).
        theta: a peak concept becomes a landmark when its running average ρ_c exceeds θ (8.8).
        decay: λ, every ρ_c is multiplied by it after each episode (0.9). With λ = 0.9 and
            θ = 8.8, a concept must be a peak in about 21 consecutive episodes.
        sigma: σ of Pr(B_ij ∈ c) = exp(−(d/σ)²) (1.0).
        p_max: cap of Pr(B_ij ∈ c), in (0, 1) (0.99): without it one negative bag containing a
            concept would zero its DD (SPEC §4, "a trap").
        static_filter_distance: a landmark's distance to every known goal observation must exceed
            this (2, i.e. at least 3 hops away).
        k: depth of the k-clustering coefficient CC^(k) used by DDCF (2).
        step_threshold: a fixed step threshold for positive bags, or ``None`` (default) for the
            adaptive rule: positive = goal reached within the ``threshold_quantile`` quantile of
            the lengths of all episodes so far, this one included.
        threshold_quantile: quantile of the adaptive rule (0.5, the running median).
        distances: ``"undirected"`` (default): d is the hop distance in the graph taken as
            undirected, a symmetric similarity; ``"directed"``: d(B_ij, c) follows edges from the
            instance to the concept (MDD then uses ``model.observation_distances`` as is).
        peak_neighbourhood: the concepts a searched concept must match or beat to be a DD peak
            (ties are peaks). ``"graph"`` (default): every concept of C within ``peak_radius``
            hops, searched or not; their DD is evaluated for the comparison, so a peak is a local
            maximum of the DD distribution itself and C_f only limits where peaks are looked
            for. ``"adjacent"`` (the first reading, as SPEC's prototype): its immediate
            neighbours that are in the searched set, others ignored (``peak_radius`` unused);
            for a sparse C_f, whose members are rarely adjacent, nearly every member is then a
            "peak" whatever its DD. ``"contracted"``: the searched concepts joined to it by an
            edge or by a path through unsearched concepts only. See docs/decisions.md,
            "Discovery".
        threshold_window: the adaptive rule takes the quantile over the last this many episodes
            only (``None``, default: all episodes so far).
        peak_radius: for ``peak_neighbourhood="graph"``, the hop radius r of the comparison
            (3: the conventional 3σ extent of the Gaussian kernel at σ = 1, beyond which an
            instance's Pr is below e⁻⁹; concepts closer than that share evidence, so a peak must
            dominate them all). 1 gives the immediate graph neighbours.
        min_support: a DD peak counts only when at least this fraction of the positive bags
            contains the concept itself (0.5). McGovern & Barto's premise, quoted in the paper:
            a bottleneck "must be observed in positive bags but not in negative ones". DD alone
            rewards a rarely visited concept next to a busy one (its own rare visits keep it out
            of negative bags while its neighbours explain the positive bags). 0 disables it.
        dd_update: ``"incremental"`` (default): each concept's log DD sum is extended by the
            bags it has not seen and recomputed from all bags only when its distances changed;
            ``"full"``: the DD of every evaluated concept is recomputed over all bags every
            round, as Algorithm 1 is written (cost grows with rounds × bags × searched set,
            which is what makes a smaller search set pay). Identical results; only the cost
            differs.
        negative_bags: what the bag of an episode labelled negative holds. ``"whole"``
            (default, the issue's reading): its distinct observations, like a positive bag.
            ``"truncated"``: only those of o_0 … o_⌊threshold⌋, what the agent saw within the
            step budget it failed (Algorithm 1 keeps the full trajectory for G but makes the
            bag "from filtered trajectory"); a slow episode that crossed the bottleneck only
            after its budget then no longer counts against it. Positive bags are whole either
            way. See docs/decisions.md, "Discovery", sixth pass.
        start_filter: McGovern & Barto's static filter around the start region, which the
            paper replaced by the distance-to-goal filter (``False``, the paper). ``True``: a
            concept that was the first observation o_0 of any episode so far never becomes a
            landmark (concepts near the start are in many bags only because episodes begin
            there). Where episodes start on landmarks (large_landmark_grid starts at its ``L``
            cells) this removes exactly those landmarks; that is the filter's documented
            cost, not special-cased. Needs ``peak_neighbourhood="graph"``.
        remove_below: landmark upkeep (``None``, the paper: once a landmark, always). A number:
            during the identification episodes a landmark whose running average ρ_c, after the
            round's decay, has fallen to this value or below (it stopped being a peak) is
            removed; it may come back later by the usual test. Needs
            ``peak_neighbourhood="graph"``.
        min_purity: an aliasing filter (0.0, the paper: off). A landmark observation is emitted
            by one place, so in a deterministic world what follows it is a function of the
            actions taken from it; after an aliased observation (several places) the same
            actions usually lead to different observations, sooner or later. With
            ``min_purity`` = q > 0 a concept may become a landmark only when, in the agent's own
            trajectories of the identification episodes, for every sequence of 1 ..
            ``purity_depth`` actions taken from it at least ``purity_samples`` times, the most
            frequent observation at the end has a share ≥ q, and at least one sequence has
            that many samples; a landmark that later fails the test is removed (during the
            identification episodes). Perceptual aliasing detected by inconsistent
            transitions, as in Whitehead & Ballard's and Chrisman's work; q < 1 tolerates
            noisy observations. Needs ``peak_neighbourhood="graph"``.
        harm_window: landmark upkeep by its effect (``None``, the paper: off). A number W:
            W episodes after a concept became a landmark, it is removed for good when the mean
            length of those W episodes exceeds that of the W episodes up to its identification
            (its use lengthened the episodes, although ε and learning make them shorter).
            Needs ``peak_neighbourhood="graph"``.
        purity_depth: longest action sequence of the aliasing filter (1: next observation only;
            at most 12).
        purity_samples: samples of an action sequence needed before it counts in the filter (2).

    ``DiscoveryParams.preset("paper")`` is the paper's identification (the defaults above);
    ``DiscoveryParams.preset("improved")`` the ``improved`` preset of SPEC §6 (its values and the
    measurements behind them: :data:`PRESETS`, docs/decisions.md, "Discovery").
    """

    episodes: int = 200
    theta: float = 8.8
    decay: float = 0.9
    sigma: float = 1.0
    p_max: float = 0.99
    static_filter_distance: float = 2.0
    k: int = 2
    step_threshold: int | None = None
    threshold_quantile: float = 0.5
    distances: str = "undirected"
    peak_neighbourhood: str = "graph"
    threshold_window: int | None = None
    peak_radius: int = 1
    min_support: float = 0.0
    dd_update: str = "incremental"
    negative_bags: str = "whole"
    start_filter: bool = False
    remove_below: float | None = None
    harm_window: int | None = None
    min_purity: float = 0.0
    purity_depth: int = 1
    purity_samples: int = 2

    @classmethod
    def preset(cls, name: str, **changes: Any) -> DiscoveryParams:
        """The parameters of preset ``name`` (:data:`PRESETS`), with ``changes`` on top.

        Raises:
            LandmarkRLError: unknown preset or bad parameter.
        """
        if name not in PRESETS:
            raise LandmarkRLError(
                f"discovery preset: expected one of {', '.join(PRESETS)}, got {name!r}"
            )
        return cls(**{**PRESETS[name], **changes})

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "episodes", _integer("episodes", self.episodes, 0))
        set_(self, "k", _integer("k", self.k, 1))
        theta = _number("theta", self.theta)
        if not math.isfinite(theta):
            raise LandmarkRLError(f"discovery.theta must be finite, got {self.theta!r}")
        set_(self, "theta", theta)
        decay = _number("decay", self.decay)
        if not 0.0 <= decay <= 1.0:
            raise LandmarkRLError(f"discovery.decay must lie in [0, 1], got {self.decay!r}")
        set_(self, "decay", decay)
        sigma = _number("sigma", self.sigma)
        if not (sigma > 0 and math.isfinite(sigma)):
            raise LandmarkRLError(f"discovery.sigma must be positive, got {self.sigma!r}")
        set_(self, "sigma", sigma)
        p_max = _number("p_max", self.p_max)
        if not 0.0 < p_max < 1.0:
            raise LandmarkRLError(f"discovery.p_max must lie in (0, 1), got {self.p_max!r}")
        set_(self, "p_max", p_max)
        sfd = _number("static_filter_distance", self.static_filter_distance)
        if sfd < 0:
            raise LandmarkRLError(
                f"discovery.static_filter_distance must be ≥ 0, got {self.static_filter_distance!r}"
            )
        set_(self, "static_filter_distance", sfd)
        if self.step_threshold is not None:
            set_(self, "step_threshold", _integer("step_threshold", self.step_threshold, 1))
        q = _number("threshold_quantile", self.threshold_quantile)
        if not 0.0 <= q <= 1.0:
            raise LandmarkRLError(
                f"discovery.threshold_quantile must lie in [0, 1], got {self.threshold_quantile!r}"
            )
        set_(self, "threshold_quantile", q)
        if self.threshold_window is not None:
            set_(self, "threshold_window", _integer("threshold_window", self.threshold_window, 1))
        set_(self, "peak_radius", _integer("peak_radius", self.peak_radius, 1))
        support = _number("min_support", self.min_support)
        if not 0.0 <= support <= 1.0:
            raise LandmarkRLError(
                f"discovery.min_support must lie in [0, 1], got {self.min_support!r}"
            )
        set_(self, "min_support", support)
        if self.peak_neighbourhood not in PEAK_NEIGHBOURHOODS:
            raise LandmarkRLError(
                f"discovery.peak_neighbourhood: expected one of {', '.join(PEAK_NEIGHBOURHOODS)}, "
                f"got {self.peak_neighbourhood!r}"
            )
        if self.negative_bags not in NEGATIVE_BAGS:
            raise LandmarkRLError(
                f"discovery.negative_bags: expected one of {', '.join(NEGATIVE_BAGS)}, "
                f"got {self.negative_bags!r}"
            )
        if self.dd_update not in DD_UPDATE_MODES:
            raise LandmarkRLError(
                f"discovery.dd_update: expected one of {', '.join(DD_UPDATE_MODES)}, "
                f"got {self.dd_update!r}"
            )
        if not isinstance(self.start_filter, (bool, np.bool_)):
            raise LandmarkRLError(
                f"discovery.start_filter: expected true or false, got {self.start_filter!r}"
            )
        set_(self, "start_filter", bool(self.start_filter))
        if self.remove_below is not None:
            below = _number("remove_below", self.remove_below)
            if not (0.0 <= below < self.theta):
                raise LandmarkRLError(
                    f"discovery.remove_below must lie in [0, theta), got {self.remove_below!r}"
                )
            set_(self, "remove_below", below)
        purity = _number("min_purity", self.min_purity)
        if not 0.0 <= purity <= 1.0:
            raise LandmarkRLError(
                f"discovery.min_purity must lie in [0, 1], got {self.min_purity!r}"
            )
        set_(self, "min_purity", purity)
        set_(self, "purity_samples", _integer("purity_samples", self.purity_samples, 1))
        set_(self, "purity_depth", _integer("purity_depth", self.purity_depth, 1))
        if self.purity_depth > 12:
            raise LandmarkRLError(
                f"discovery.purity_depth must be at most 12, got {self.purity_depth!r}"
            )
        if self.harm_window is not None:
            set_(self, "harm_window", _integer("harm_window", self.harm_window, 1))
        improved = self.start_filter or purity > 0
        improved |= self.remove_below is not None or self.harm_window is not None
        if improved and (self.peak_neighbourhood != "graph"):
            raise LandmarkRLError(
                "discovery.start_filter, remove_below, harm_window and min_purity need "
                "peak_neighbourhood='graph'"
            )
        if self.distances not in DISTANCE_MODES:
            raise LandmarkRLError(
                f"discovery.distances: expected one of {', '.join(DISTANCE_MODES)}, "
                f"got {self.distances!r}"
            )

    def to_dict(self) -> dict[str, Any]:
        """The parameters as plain data (for stores and reports)."""
        return asdict(self)


@dataclass(frozen=True)
class DiscoveryStats:
    """What one run's identification did (Table 3, Figures 4–5).

    Attributes:
        kind: ``"mdd"`` or ``"ddcf"``.
        landmarks: identified landmark observations, sorted.
        landmark_episodes: observation → index (0-based) of the episode after which it was
            identified.
        mean_concepts: mean |C| over the DD searches (NaN if none ran).
        mean_filtered_concepts: mean size of the searched set (|C_f| for DDCF, |C| for MDD).
        identification_cpu_seconds: process CPU time spent inside the identifier, graph upkeep
            included.
        precision, recall: against the model's landmark observations, goal observations excluded
            from both sides. Precision of an empty identified set is NaN (undefined, not 0 or 1),
            so averages over runs skip it; recall with an empty truth is NaN too.
        precision_with_goals, recall_with_goals: the same with goal observations kept.
        dd_searches: number of DD searches run.
        episodes_observed: episodes given to the identifier.
        positive_bags, negative_bags: bag counts.
        structure_cpu_seconds: the part of ``identification_cpu_seconds`` spent on distances
            and structure: MDD's precomputation from the model, DDCF's upkeep of G, D_G,
            BC/CC/CR and C_f (the rest is bags, DD, peaks and running averages).
        dd_evaluations, dd_bag_terms, dd_instance_terms: machine-independent work of the DD
            search (:data:`landmark_rl.discovery.rounds.WORK_COUNTS`): concepts whose log DD
            was computed or brought up to date, bag terms (eq. 9) computed, and instance terms
            log(1 − Pr) added into them. The same numbers on any machine.
        graph_edges_added: directed edges added to DDCF's interaction graph G (MDD: the edges
            of the model's observation transition graph, read once).
        distance_entries_changed: entries of the distance matrix that were computed or changed:
            MDD's precomputation (every reachable pair, once), DDCF's D_G upkeep summed over
            episodes.
    """

    kind: str
    landmarks: tuple[int, ...]
    landmark_episodes: dict[int, int] = field(hash=False)
    mean_concepts: float
    mean_filtered_concepts: float
    identification_cpu_seconds: float
    precision: float
    recall: float
    precision_with_goals: float
    recall_with_goals: float
    dd_searches: int
    episodes_observed: int
    positive_bags: int
    negative_bags: int
    structure_cpu_seconds: float = 0.0
    dd_evaluations: int = 0
    dd_bag_terms: int = 0
    dd_instance_terms: int = 0
    graph_edges_added: int = 0
    distance_entries_changed: int = 0

    def to_dict(self) -> dict[str, Any]:
        """The statistics as plain data (JSON-friendly keys)."""
        data = asdict(self)
        data["landmarks"] = list(self.landmarks)
        data["landmark_episodes"] = {str(o): e for o, e in self.landmark_episodes.items()}
        return data


def precision_recall(identified: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(precision, recall) of an identified index set against a true one; NaN when undefined."""
    identified = set(int(o) for o in identified)
    truth = set(int(o) for o in truth)
    hits = len(identified & truth)
    precision = hits / len(identified) if identified else math.nan
    recall = hits / len(truth) if truth else math.nan
    return precision, recall


_KERNELS_LOADED = False


def _load_kernels() -> None:
    """Run both identifiers once on a small made-up problem, once per process.

    A compiled kernel's first call loads it from numba's cache (or compiles it): about 25 ms on
    zigzag, five times what a whole identification phase costs there, which would otherwise be
    billed to the first run's identification CPU time. The episodes take the search from every
    vertex (more than ``REBUILD_EDGES`` new edges), the edge-by-edge path and an episode with
    no new edge.
    """
    global _KERNELS_LOADED
    if _KERNELS_LOADED:
        return
    _KERNELS_LOADED = True  # first: the identifiers made below must not come back here
    n = REBUILD_EDGES + 8
    model = corridor(n, name="warm-up")
    episodes = (
        (np.arange(REBUILD_EDGES + 4), False),  # more new edges than REBUILD_EDGES
        (np.arange(REBUILD_EDGES + 2, n), True),  # a few new edges; short: a positive bag
        (np.array([0, 1, 0, 1]), False),  # none
    )
    for kind in IDENTIFIER_KINDS:
        identifier = make_identifier(kind, model, DiscoveryParams())
        for path, success in episodes:
            identifier.observe_episode(path, None, len(path) - 1, success)


class AliasingTest:
    """What follows each observation in the agent's trajectories (``DiscoveryParams.min_purity``).

    Trajectories are stored as they come. A concept's record is built the first time the
    concept is asked about and extended by later episodes only (so the cost is paid for the few
    concepts that come near the threshold): the distinct (action sequence of length 1..depth,
    observation at its end) pairs that followed a visit, as sorted integer codes with counts.
    """

    def __init__(self, n_actions: int, n_observations: int, depth: int, samples: int) -> None:
        self.n_actions = n_actions
        self.n_observations = n_observations
        self.depth = depth
        self.samples = samples
        self.stride = n_actions**depth  # codes of sequences of up to `depth` actions
        self._episodes: list[tuple[np.ndarray, np.ndarray]] = []
        self._records: dict[int, tuple[np.ndarray, np.ndarray, int, float]] = {}

    def add(self, observations: np.ndarray, actions: np.ndarray) -> None:
        """Store one episode: o_0..o_T and a_0..a_{T-1}."""
        self._episodes.append((observations, actions))

    def _pairs(self, c: int, start: int) -> np.ndarray:
        parts = []
        for obs, acts in self._episodes[start:]:
            horizon = len(acts)
            t = np.flatnonzero(obs[:horizon] == c)
            code = np.zeros(len(t), dtype=np.int64)
            for j in range(self.depth):
                keep = t + j < horizon
                t, code = t[keep], code[keep]
                if not len(t):
                    break
                code = code * self.n_actions + acts[t + j]
                parts.append((j * self.stride + code) * self.n_observations + obs[t + j + 1])
        return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)

    def purity(self, c: int) -> float:
        """The smallest share of the most frequent end observation over the action sequences
        from c with enough samples; 0.0 when none has enough samples yet (no evidence)."""
        pairs, counts, done, value = self._records.get(
            c, (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), 0, 0.0)
        )
        if done == len(self._episodes):
            return value
        new = self._pairs(c, done)
        if len(new):
            pairs, inverse = np.unique(np.concatenate((pairs, new)), return_inverse=True)
            weights = np.concatenate((counts, np.ones(len(new), dtype=np.int64)))
            counts = np.bincount(inverse, weights=weights).astype(np.int64)
        value = 0.0
        if len(pairs):
            keys = pairs // self.n_observations  # sorted, since pairs are
            starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
            totals = np.add.reduceat(counts, starts)
            sampled = totals >= self.samples
            if sampled.any():
                shares = np.maximum.reduceat(counts, starts) / totals
                value = float(shares[sampled].min())
        self._records[c] = (pairs, counts, len(self._episodes), value)
        return value


class Identifier:
    """Shared part of Algorithm 1; subclasses supply distances and the search set."""

    kind = ""

    def __init__(self, model: FinitePOMDP, params: DiscoveryParams) -> None:
        _load_kernels()  # before anything is timed
        self.model = model
        self.params = params
        n = model.n_observations
        self.n_observations = n
        self.seen = np.zeros(n, dtype=bool)
        self.rho = np.zeros(n)
        self._landmarks = np.zeros(n, dtype=bool)
        self._landmark_episodes: dict[int, int] = {}
        self.known_goals = np.zeros(n, dtype=bool)
        self.started = np.zeros(n, dtype=bool)  # first observations o_0 of episodes so far
        self.removals = 0  # landmarks removed by ``remove_below`` or ``min_purity``
        self._aliasing = (
            AliasingTest(model.n_actions, n, params.purity_depth, params.purity_samples)
            if params.min_purity > 0
            else None
        )
        self._aliased = np.zeros(n, dtype=bool)  # settled by the aliasing filter (q = 1)
        self._banned = np.zeros(n, dtype=bool)  # removed by ``harm_window``, for good
        self._lengths: list[int] = []
        self.dd = DiverseDensity(
            n,
            params.sigma,
            params.p_max,
            params.step_threshold,
            params.threshold_quantile,
            params.threshold_window,
            params.negative_bags == "truncated",
        )
        self.episodes_observed = 0
        self.cpu_seconds = 0.0
        self.structure_cpu_seconds = 0.0
        self.graph_edges_added = 0
        self.distance_entries_changed = 0
        self._concept_counts: list[int] = []
        self._searched_counts: list[int] = []
        self.last_search: np.ndarray = np.zeros(n, dtype=bool)
        self.last_log_dd: np.ndarray = np.full(n, np.nan)
        self.last_peaks: np.ndarray = np.zeros(n, dtype=bool)
        self._full = params.dd_update == "full"
        self._new = np.zeros(n, dtype=np.int64)

    # ------------------------------------------------------------- interface
    @property
    def landmark_mask(self) -> np.ndarray:
        """(O,) bool: the landmarks identified so far (a copy)."""
        return self._landmarks.copy()

    @property
    def landmark_episodes(self) -> dict[int, int]:
        """Observation → episode index after which it became a landmark."""
        return dict(self._landmark_episodes)

    @property
    def active(self) -> bool:
        """True while the identifier still takes episodes (the first ``params.episodes``)."""
        return self.episodes_observed < self.params.episodes

    def observe_episode(
        self,
        observations: np.ndarray,
        actions: np.ndarray | None = None,
        steps: int | None = None,
        success: bool = False,
    ) -> np.ndarray:
        """Take one finished episode and run one round of Algorithm 1.

        Args:
            observations: int array o_0 … o_T of the episode.
            actions: the actions a_0 … a_{T-1} (not used by DD; the aliasing filter
                ``min_purity`` needs them: without them it has no evidence and blocks every
                concept).
            steps: number of steps the episode took (default ``len(observations) - 1``).
            success: whether it ended in a goal state; its last observation is then a goal
                observation known to the agent (used by the static filter).

        Returns:
            Indices of the observations that became landmarks in this round. After the first
            ``params.episodes`` episodes the call does nothing and returns an empty array.
        """
        if not self.active:
            return np.zeros(0, dtype=np.int64)
        start = time.process_time()
        obs = self._check_observations(observations)
        steps = len(obs) - 1 if steps is None else int(steps)
        if steps < 0:
            raise LandmarkRLError(f"steps must be ≥ 0, got {steps}")
        self.seen[obs] = True
        self.started[obs[0]] = True
        if self._aliasing is not None and actions is not None:
            self._aliasing.add(obs, np.asarray(actions, dtype=np.int64)[: len(obs) - 1])
        if success:
            self.known_goals[obs[-1]] = True
        structure_start = time.process_time()
        if self._update_structure(obs):
            self.dd.set_distances(self._distances())
        self.structure_cpu_seconds += time.process_time() - structure_start
        self.dd.add_bag(obs, steps, success)
        self._lengths.append(steps)
        if self.params.harm_window is not None:
            self._remove_harmful()
        new = self._search()
        self.episodes_observed += 1
        self.cpu_seconds += time.process_time() - start
        return new

    def stats(self) -> DiscoveryStats:
        """Summary of the run so far (see :class:`DiscoveryStats`)."""
        goals = self.model.goal_observations
        truth_all = self.model.landmark_observations
        truth = np.setdiff1d(truth_all, goals)
        found_all = np.flatnonzero(self._landmarks)
        found = np.setdiff1d(found_all, goals)
        precision, recall = precision_recall(found, truth)
        precision_g, recall_g = precision_recall(found_all, truth_all)

        def mean(values: list[int]) -> float:
            return float(np.mean(values)) if values else math.nan

        return DiscoveryStats(
            kind=self.kind,
            landmarks=tuple(int(o) for o in found_all),
            landmark_episodes=self.landmark_episodes,
            mean_concepts=mean(self._concept_counts),
            mean_filtered_concepts=mean(self._searched_counts),
            identification_cpu_seconds=self.cpu_seconds,
            precision=precision,
            recall=recall,
            precision_with_goals=precision_g,
            recall_with_goals=recall_g,
            dd_searches=len(self._concept_counts),
            episodes_observed=self.episodes_observed,
            positive_bags=self.dd.n_positive,
            negative_bags=self.dd.n_bags - self.dd.n_positive,
            structure_cpu_seconds=self.structure_cpu_seconds,
            dd_evaluations=int(self.dd.work[0]),
            dd_bag_terms=int(self.dd.work[1]),
            dd_instance_terms=int(self.dd.work[2]),
            graph_edges_added=self.graph_edges_added,
            distance_entries_changed=self.distance_entries_changed,
        )

    # ------------------------------------------------------------- internals
    def _check_observations(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations)
        if obs.ndim != 1 or len(obs) == 0 or obs.dtype.kind not in "iu":
            raise LandmarkRLError(
                "observations: expected a non-empty 1-D int array o_0..o_T, "
                f"got shape {obs.shape} dtype {obs.dtype}"
            )
        obs = np.ascontiguousarray(obs, dtype=np.int64)  # (a huge unsigned one turns negative)
        low, high = index_range(obs)  # one compiled pass: numpy's min and max cost 10 µs
        if low < 0 or high >= self.n_observations:
            raise LandmarkRLError(
                f"observations: indices must lie in 0..{self.n_observations - 1}, got {low}..{high}"
            )
        return obs

    def _search(self) -> np.ndarray:
        """Search DD peaks, update ρ, mark landmarks, decay ρ (the loop body of Algorithm 1)."""
        params = self.params
        new = self._new[:0]
        # DD explains the positive bags; with none yet there is nothing to explain.
        if self.dd.n_positive > 0:
            search = self._search_set()
            if params.peak_neighbourhood == "graph":
                new = self._search_graph_peaks(search)
            else:
                new = self._search_set_peaks(search)
            self.last_search = search
        self.rho *= params.decay
        if params.min_purity > 0:
            impure = [c for c in np.flatnonzero(self._landmarks) if not self._pure(c)]
            for c in impure:
                self._landmarks[c] = False
                del self._landmark_episodes[int(c)]
                self.removals += 1
        if params.remove_below is not None:
            for c in np.flatnonzero(self._landmarks & (self.rho <= params.remove_below)):
                self._landmarks[c] = False
                del self._landmark_episodes[int(c)]
                self.removals += 1
        return new.copy()

    def _search_graph_peaks(self, search: np.ndarray) -> np.ndarray:
        """The default rule, one compiled call: peaks of DD among all concepts within the radius."""
        dd = self.dd
        log_dd = np.empty(self.n_observations)
        peaks = np.empty(self.n_observations, dtype=bool)
        hood, hood_size = self._radius_lists()
        # With the start filter, start observations are passed as if already landmarks: they
        # accumulate ρ like any peak but can never pass the threshold test.
        blocked = self._blocked()
        landmarks = self._landmarks if blocked is None else self._landmarks | blocked
        n_new, n_seen, n_search = search_round(
            search, hood, hood_size, self.seen, self._full, dd._log1m_t, dd._instances,
            dd._offsets, dd._labels, dd._counts, dd._sums, dd._valid_upto, dd._terms,
            dd._bag_bits, dd._pending, dd._positive_counts, self.params.min_support, self.rho,
            landmarks, self.known_goals, self._distances(), self.params.theta,
            self.params.static_filter_distance, log_dd, peaks, self._new, dd.work,
        )  # fmt: skip
        if landmarks is not self._landmarks:
            self._landmarks[self._new[:n_new]] = True
        self._concept_counts.append(n_seen)
        self._searched_counts.append(n_search)
        self.last_log_dd, self.last_peaks = log_dd, peaks
        new = self._new[:n_new]
        for c in new.tolist():
            self._landmark_episodes[c] = self.episodes_observed
        return new

    def _remove_harmful(self) -> None:
        """``harm_window``: judge the landmarks identified W episodes before this one."""
        w = self.params.harm_window
        k = self.episodes_observed  # index of the episode just added
        for c, e in list(self._landmark_episodes.items()):
            if e != k - w or e + 1 < w:
                continue
            before = np.mean(self._lengths[e + 1 - w : e + 1])
            after = np.mean(self._lengths[e + 1 : e + 1 + w])
            if after > before:
                self._landmarks[c] = False
                del self._landmark_episodes[c]
                self._banned[c] = True
                self.removals += 1

    def _blocked(self) -> np.ndarray | None:
        """(O,) bool: concepts the improved filters keep from becoming landmarks (or None)."""
        blocked = self._banned.copy() if self.params.harm_window is not None else None
        if self.params.start_filter:
            blocked = self.started.copy() if blocked is None else blocked | self.started
        if self.params.min_purity > 0:
            # Only the concepts that could pass the threshold test this round are tested.
            impure = np.zeros(self.n_observations, dtype=bool)
            candidates = ~self._landmarks & (self.rho + 1.0 > self.params.theta)
            for c in np.flatnonzero(candidates):
                impure[c] = not self._pure(c)
            blocked = impure if blocked is None else blocked | impure
        return blocked

    def _pure(self, c: int) -> bool:
        """Whether concept c passes the aliasing filter (``DiscoveryParams.min_purity``)."""
        if self._aliasing is None:
            return True
        if self._aliased[c]:
            return False
        value = self._aliasing.purity(int(c))
        # With q = 1 one sequence with two different outcomes settles it for good (a share
        # below 1 never returns to 1), so such a concept is not looked at again.
        if self.params.min_purity == 1.0 and 0.0 < value < 1.0:
            self._aliased[c] = True
        return value >= self.params.min_purity

    def _search_set_peaks(self, search: np.ndarray) -> np.ndarray:
        """The "adjacent" and "contracted" rules: peaks among neighbours in the searched set."""
        params = self.params
        index = np.flatnonzero(search)
        log_dd = np.full(self.n_observations, np.nan)
        log_dd[index] = self.dd.log_dd(index, full=self._full)
        neighbours = self._neighbours()
        if params.peak_neighbourhood == "contracted":
            neighbours = contracted_adjacency(neighbours, search)
        # DD = 0 (log DD = -inf) means the concept contradicts a positive bag: never a peak.
        peaks = local_peaks(log_dd, neighbours, search) & np.isfinite(log_dd)
        if params.min_support > 0:
            peaks &= self.dd.positive_support() >= params.min_support
        distances = self._distances()
        goals = np.flatnonzero(self.known_goals)
        new: list[int] = []
        for c in np.flatnonzero(peaks):
            self.rho[c] += 1.0
            if self._landmarks[c] or self.rho[c] <= params.theta:
                continue
            # Static filter: far enough from every goal observation the agent knows.
            if goals.size and not (distances[c, goals] > params.static_filter_distance).all():
                continue
            self._landmarks[c] = True
            self._landmark_episodes[int(c)] = self.episodes_observed
            new.append(int(c))
        self._concept_counts.append(int(self.seen.sum()))
        self._searched_counts.append(int(search.sum()))
        self.last_log_dd, self.last_peaks = log_dd, peaks
        return np.array(new, dtype=np.int64)

    def _update_structure(self, observations: np.ndarray) -> bool:
        """Update what the distances depend on; True when the DD must take them again.

        A subclass that brings the DD distances up to date itself returns False.
        """
        raise NotImplementedError

    def _distances(self) -> np.ndarray:
        """(O, O) instance → concept distances in force."""
        raise NotImplementedError

    def _neighbours(self) -> np.ndarray:
        """(O, O) bool symmetric adjacency without self-loops that defines DD peaks."""
        raise NotImplementedError

    def _search_set(self) -> np.ndarray:
        """(O,) bool: the concepts the DD search looks at."""
        raise NotImplementedError

    def _radius_lists(self) -> tuple[np.ndarray, np.ndarray]:
        """Lists of the concepts 1..peak_radius hops apart (``upkeep.adjacency_lists`` layout)."""
        raise NotImplementedError


class MDDIdentifier(Identifier):
    """McGovern & Barto's DD on all seen observations, with the model's true distances."""

    kind = "mdd"

    def __init__(self, model: FinitePOMDP, params: DiscoveryParams) -> None:
        super().__init__(model, params)
        start = time.process_time()
        # Computed here, not read from the model's cache, so that every run pays MDD's
        # distance precomputation the same way DDCF pays for its graph upkeep.
        graph = observation_transition_graph(model)
        self._dist = hop_distances(graph, directed=params.distances == "directed")
        self._adjacency = undirected_simple(graph)
        hops = hop_distances(self._adjacency, directed=False)
        self._hood = adjacency_lists((hops <= params.peak_radius) & (hops > 0))
        self.dd.set_distances(self._dist)
        self.graph_edges_added = int(np.count_nonzero(graph))
        self.distance_entries_changed = int(np.count_nonzero(np.isfinite(self._dist)))
        self.cpu_seconds += time.process_time() - start
        self.structure_cpu_seconds += time.process_time() - start

    def _update_structure(self, observations: np.ndarray) -> bool:
        return False

    def _distances(self) -> np.ndarray:
        return self._dist

    def _neighbours(self) -> np.ndarray:
        return self._adjacency

    def _search_set(self) -> np.ndarray:
        return self.seen.copy()

    def _radius_lists(self) -> tuple[np.ndarray, np.ndarray]:
        return self._hood


class DDCFIdentifier(Identifier):
    """DD with concept filtering (Algorithm 1): the agent's interaction graph, search over C_f."""

    kind = "ddcf"

    def __init__(self, model: FinitePOMDP, params: DiscoveryParams) -> None:
        super().__init__(model, params)
        self.graph = InteractionGraph(self.n_observations)
        n = self.n_observations
        self._undirected = np.zeros((n, n), dtype=bool)
        self._undirected_dist = np.full((n, n), np.inf)
        # With undirected d the DD distances are the structural ones (one matrix, shared).
        if params.distances == "directed":
            self._dist = np.full((n, n), np.inf)
        else:
            self._dist = self._undirected_dist
        self._filtered = np.zeros(self.n_observations, dtype=bool)
        self._filter_version = -1
        self._hood = adjacency_lists(np.zeros((n, n), dtype=bool))
        self._hood_version = -1
        self._within_k = np.zeros((n, n), dtype=bool)  # pairs 1..k hops apart (eq. 11)
        # The undirected G also as adjacency lists (upkeep.py), grown in place.
        self._neighbour_lists = np.zeros((n, n), dtype=np.int32)
        self._degree = np.zeros(n, dtype=np.int64)
        # Integer counts of eq. 11 and the exact fraction of BC (eq. 10) of every vertex:
        # C_f then depends on G alone (docs/decisions.md, "Discovery", fifth pass).
        self._twice_edges = np.zeros(n, dtype=np.int64)
        self._hood_size = np.zeros(n, dtype=np.int64)
        self._bc_degree = np.zeros(n, dtype=np.int64)
        self._bc = np.zeros(n)
        self._bc_num = np.zeros(n, dtype=np.int64)
        self._bc_den = np.ones(n, dtype=np.int64)
        self._cc = np.zeros(n)
        self._cr = np.zeros(n)
        self._changed = np.zeros(n, dtype=bool)
        self._affected = np.zeros(n, dtype=bool)
        self._pair_bits = np.zeros((n, (n + 63) // 64), dtype=np.uint64)  # changed (x, y)
        self._pairs = np.empty((0, 2), dtype=np.int64)

    @property
    def last_filter(self) -> FilterResult | None:
        """C_f, BC, CC and CR of the current G (copies); ``None`` before the first episode."""
        if self._filter_version < 0:
            return None
        return FilterResult(
            self._filtered.copy(), self._bc.copy(), self._cc.copy(), self._cr.copy()
        )

    def _update_structure(self, observations: np.ndarray) -> bool:
        # Everything is kept up to date in one compiled call (discovery.upkeep.ddcf_episode,
        # exact): distances edge by edge in O(O) per changed row, or by one bit-set search from
        # every vertex when an episode brings many edges; CC^(k) counts only for the vertices
        # whose k-neighbourhood or the edges inside it changed; BC where a degree changed.
        if len(self._pairs) < len(observations):
            self._pairs = np.empty((2 * len(observations), 2), dtype=np.int64)
        directed = self.params.distances == "directed"
        unseen = ~self.graph.seen if directed else None
        first = self._filter_version < 0
        count, updated = ddcf_episode(
            observations, self.graph.adjacency, self.graph.seen, self._pairs,
            self._undirected_dist, self._undirected, self._neighbour_lists, self._degree,
            self._within_k, float(self.params.k), REBUILD_EDGES, first, self._changed,
            self._affected, self._pair_bits, self._twice_edges, self._hood_size,
            self._bc_degree, self._bc, self._bc_num, self._bc_den, self._cc, self._cr,
            self._filtered,
        )  # fmt: skip
        if not updated:
            return False
        self.graph_edges_added += int(count)
        self.distance_entries_changed += int(np.bitwise_count(self._pair_bits).sum())
        if count:
            self.graph.version += 1
        changed = self._changed
        if directed:
            appeared = np.flatnonzero(unseen & self.graph.seen)
            self._dist[appeared, appeared] = 0.0
            insert_directed_edges(self._dist, self._pairs[:count], changed)
        self._filter_version = self.graph.version
        if first:
            self.dd.set_distances(self._dist)
        else:
            # With undirected d the upkeep marked exactly the changed entries (d is symmetric);
            # a changed concept recomputes the terms of the bags they touch when next needed.
            self.dd.update_distance_columns(
                self._dist, np.flatnonzero(changed), None if directed else self._pair_bits
            )
        return False  # the DD distances are already brought up to date

    def _distances(self) -> np.ndarray:
        return self._dist

    def _neighbours(self) -> np.ndarray:
        return self._undirected

    def _search_set(self) -> np.ndarray:
        # The concept set only grows with G, so C_f changes only when G does.
        return self._filtered & self.seen

    def _radius_lists(self) -> tuple[np.ndarray, np.ndarray]:
        if self.params.peak_radius == 1:
            return self._neighbour_lists, self._degree  # G's own lists, kept by the upkeep
        if self._hood_version != self._filter_version:
            d = self._undirected_dist
            self._hood = adjacency_lists((d <= self.params.peak_radius) & (d > 0))
            self._hood_version = self._filter_version
        return self._hood


def make_identifier(kind: str, model: FinitePOMDP, params: DiscoveryParams | None = None):
    """An online landmark identifier for ``model``.

    Args:
        kind: ``"mdd"`` (true distances, all concepts) or ``"ddcf"`` (interaction graph,
            filtered concepts).
        model: the POMDP; MDD reads its observation transition graph, both read its size and,
            for :meth:`Identifier.stats`, its ground-truth landmarks.
        params: :class:`DiscoveryParams` (defaults if ``None``).

    Returns:
        An :class:`Identifier`; call ``observe_episode`` after each episode.
    """
    params = DiscoveryParams() if params is None else params
    if not isinstance(params, DiscoveryParams):
        raise LandmarkRLError(f"discovery: expected DiscoveryParams, got {type(params).__name__}")
    if kind == "mdd":
        return MDDIdentifier(model, params)
    if kind == "ddcf":
        return DDCFIdentifier(model, params)
    raise LandmarkRLError(
        f"discovery kind: expected one of {', '.join(IDENTIFIER_KINDS)}, got {kind!r}"
    )
