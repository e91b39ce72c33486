"""Online landmark identifiers: MDD (McGovern & Barto's DD) and DDCF (Algorithm 1).

Both follow Algorithm 1 after every one of the first ``params.episodes`` episodes: make a bag,
update the concept set, search the DD peaks in the search set, add 1 to the running average ρ_c of
each peak, mark a peak as a landmark when ρ_c > θ and it passes the static filter, then decay every
ρ by λ. They differ in the distances and the search set:

* MDD: distances from the model's true observation transition graph, computed once per run
  before learning; search set = every observation seen so far.
* DDCF: distances from the interaction graph G built from the agent's own transitions, kept up to
  date edge by edge (:mod:`~landmark_rl.discovery.interaction_graph`); search set = C_f, the
  concepts with a peak congestion ratio among their neighbours in G (Algorithm 2).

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

from landmark_rl.discovery.dd_search import index_range, new_round_state, search_round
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
from landmark_rl.discovery.history_test import HistoryTest, history_round
from landmark_rl.discovery.interaction_graph import (
    adjacency_lists,
    ddcf_episode,
    insert_directed_edges,
    new_graph_state,
)
from landmark_rl.discovery.params import (  # noqa: F401 (re-exported)
    DD_UPDATE_MODES,
    DISTANCE_MODES,
    IDENTIFIER_KINDS,
    LANDMARK_RULES,
    NEGATIVE_BAGS,
    PEAK_NEIGHBOURHOODS,
    PRESET_NAMES,
    PRESETS,
    DiscoveryParams,
)
from landmark_rl.discovery.purity_test import PurityTest
from landmark_rl.discovery.purity_test import PurityTest as _CompiledPurity
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import MAX_DENSE_ENTRIES, FinitePOMDP, Presentation

#: DDCF redoes its distances by a search from every vertex instead of edge by edge when an
#: episode adds more than this many edges (measured on elevator_escape: 32 and 64 cost the same,
#: 16 and 128 more; results are identical either way).
REBUILD_EDGES = 32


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
            search (:data:`landmark_rl.discovery.dd_search.WORK_COUNTS`): concepts whose log DD
            was computed or brought up to date, bag terms (eq. (9)) computed, and instance terms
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
    found = {int(o) for o in identified}
    true = {int(o) for o in truth}
    hits = len(found & true)
    precision = hits / len(found) if found else math.nan
    recall = hits / len(true) if true else math.nan
    return precision, recall


_KERNELS_LOADED = False


def _warm_up_model(n: int) -> FinitePOMDP:
    """A fully observable corridor of ``n`` states (east/west, the last one the goal): the
    smallest problem that takes both identifiers through every compiled path."""
    states = np.arange(n)
    east, west = np.minimum(states + 1, n - 1), np.maximum(states - 1, 0)
    ones = np.ones(2 * n)
    start = np.zeros(n)
    start[0] = 1.0
    terminal = np.zeros(n, dtype=bool)
    terminal[-1] = True
    both = np.repeat([0, 1], n)
    return FinitePOMDP.from_triples(
        n, 2, n,
        transitions=(both, np.tile(states, 2), np.concatenate([east, west]), ones),
        observations=(both, np.tile(states, 2), np.tile(states, 2), ones),
        start=start, terminal=terminal, presentation=Presentation(name="warm-up"),
    )  # fmt: skip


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
    model = _warm_up_model(n)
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
        self._records: dict[int, tuple[np.ndarray, np.ndarray, int, tuple[float, float]]] = {}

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
        return self.shares(c)[0]

    def shares(self, c: int) -> tuple[float, float]:
        """(purity over sequences of 1..depth actions, the same over single actions only)."""
        pairs, counts, done, value = self._records.get(
            c, (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), 0, (0.0, 0.0))
        )
        if done == len(self._episodes):
            return value
        new = self._pairs(c, done)
        if not len(new) and done:
            # Nothing new followed c: the same counts, the same shares.
            self._records[c] = (pairs, counts, len(self._episodes), value)
            return value
        if len(new):
            pairs, inverse = np.unique(np.concatenate((pairs, new)), return_inverse=True)
            weights = np.concatenate((counts, np.ones(len(new), dtype=np.int64)))
            counts = np.bincount(inverse, weights=weights).astype(np.int64)
        value = (0.0, 0.0)
        if len(pairs):
            keys = pairs // self.n_observations  # sorted, since pairs are
            starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
            totals = np.add.reduceat(counts, starts)
            sampled = totals >= self.samples
            if sampled.any():
                shares = np.maximum.reduceat(counts, starts) / totals
                single = sampled & (keys[starts] < self.stride)  # sequences of one action
                first = float(shares[single].min()) if single.any() else 0.0
                value = (float(shares[sampled].min()), first)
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
            PurityTest.for_params(model.n_actions, n, params) if params.min_purity > 0 else None
        )
        # The compiled verdicts where the counts have them (not the reference AliasingTest);
        # _CompiledPurity is its own name so that a test can swap the compiled arm out.
        self._batched_purity = isinstance(self._aliasing, _CompiledPurity)
        self._aliased = np.zeros(n, dtype=bool)  # settled by the aliasing filter (q = 1)
        self._noisy_pass = np.zeros(n, dtype=bool)  # settled: varying next observations
        self._history = (
            HistoryTest(
                n,
                model.n_actions,
                params.history_alpha,
                params.history_min_visits,
                params.history_context,
            )
            if params.history_alpha > 0
            else None
        )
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
        # What every compiled round reads, as one argument (the arrays shared, updated in place).
        self._round = new_round_state(
            self.seen, self.rho, self.known_goals, self._new, full=self._full,
            min_support=params.min_support, theta=params.theta,
            static_distance=params.static_filter_distance,
        )  # fmt: skip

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
        if actions is not None:
            # A bool or scalar here (observe_episode(obs, True) meant success=True) would be
            # read as actions and silently feed the aliasing filter nothing useful.
            acts_in = np.asarray(actions)
            if acts_in.ndim != 1 or (acts_in.size and acts_in.dtype.kind not in "iu"):
                raise LandmarkRLError(
                    "actions: expected a 1-D int array a_0..a_{T-1}, got "
                    f"{type(actions).__name__} of shape {acts_in.shape} dtype {acts_in.dtype} "
                    "(pass success= by keyword)"
                )
        start = time.process_time()
        obs = self._check_observations(observations)
        steps = len(obs) - 1 if steps is None else int(steps)
        if steps < 0:
            raise LandmarkRLError(f"steps must be ≥ 0, got {steps}")
        self.seen[obs] = True
        self.started[obs[0]] = True
        if self._aliasing is not None and actions is not None:
            self._aliasing.add(obs, np.asarray(actions, dtype=np.int64)[: len(obs) - 1])
        if self._history is not None and actions is not None:
            acts = np.ascontiguousarray(np.asarray(actions, dtype=np.int64)[: len(obs) - 1])
            self._history.add(obs, acts)
        if success:
            self.known_goals[obs[-1]] = True
        structure_start = time.process_time()
        if self._update_structure(obs):
            self.dd.set_distances(self._distances())
        self.structure_cpu_seconds += time.process_time() - structure_start
        self.dd.add_bag(obs, steps, success)
        self._lengths.append(steps)
        if self.params.harm_window is not None:
            self._remove_harmful(self.params.harm_window)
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
        if params.landmark_rule == "history_independent":
            new = self._search_history()
        elif self.dd.n_positive > 0:
            search = self._search_set()
            if params.peak_neighbourhood == "graph":
                new = self._search_graph_peaks(search)
            else:
                new = self._search_set_peaks(search)
            self.last_search = search
        self.rho *= params.rho_decay
        if params.min_purity > 0:
            impure, failing = self._impure(self._landmarks)
            for concept in np.flatnonzero(impure).tolist() if failing else ():
                self._landmarks[concept] = False
                del self._landmark_episodes[concept]
                self.removals += 1
        if self._history is not None:
            for c in np.flatnonzero(self._landmarks & self._history.dependent):
                self._landmarks[c] = False
                del self._landmark_episodes[int(c)]
                self.removals += 1
        if params.remove_below is not None:
            for c in np.flatnonzero(self._landmarks & (self.rho <= params.remove_below)):
                self._landmarks[c] = False
                del self._landmark_episodes[int(c)]
                self.removals += 1
        return new.copy()

    def _search_history(self) -> np.ndarray:
        """``landmark_rule="history_independent"``: the test's candidates take the place of the
        DD peaks in Algorithm 1 (ρ_c += 1, landmark when ρ_c > θ and the static filter passes)."""
        params = self.params
        n = self.n_observations
        # Without the test (history_alpha = 0) no concept has evidence.
        verdicts = self._history.candidate if self._history is not None else np.zeros(n, bool)
        candidate, ready = np.empty(n, dtype=bool), np.empty(n, dtype=bool)
        n_seen, n_candidates = history_round(
            verdicts, self.seen, self.rho, self._landmarks, params.theta, candidate, ready
        )
        # What ``_blocked`` blocks, asked of the ready concepts only (a candidate passed the
        # history test already): the aliasing filter then counts only concepts that could
        # become landmarks now. Its answer does not depend on when a concept is first asked
        # (its counts are rebuilt from the stored episodes), so the landmarks are the same.
        static = self._static_blocked()
        if static is not None:
            ready &= ~static
        if params.min_purity > 0:
            ready &= ~self._impure(ready)[0]
        goals = np.flatnonzero(self.known_goals)
        new = np.flatnonzero(ready)
        if goals.size and new.size:
            # Static filter: far enough from every goal observation the agent knows.
            near = (self._distances()[np.ix_(new, goals)] <= params.static_filter_distance).any(1)
            new = new[~near]
        self._landmarks[new] = True
        for c in new.tolist():
            self._landmark_episodes[c] = self.episodes_observed
        self._concept_counts.append(n_seen)
        self._searched_counts.append(n_candidates)
        self.last_search = candidate
        return new.astype(np.int64)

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
            search, hood, hood_size, landmarks, self._distances(), log_dd, peaks, dd.state,
            self._round,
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

    def _remove_harmful(self, w: int) -> None:
        """``harm_window`` = w: judge the landmarks identified w episodes before this one."""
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

    def _static_blocked(self) -> np.ndarray | None:
        """(O,) bool: concepts the harm and start filters keep from becoming landmarks (or None:
        neither is on)."""
        blocked = self._banned.copy() if self.params.harm_window is not None else None
        if self.params.start_filter:
            blocked = self.started.copy() if blocked is None else blocked | self.started
        return blocked

    def _blocked(self) -> np.ndarray | None:
        """(O,) bool: concepts the improved filters keep from becoming landmarks (or None)."""
        blocked = self._static_blocked()
        if self._history is not None:
            failed = ~self._history.candidate
            blocked = failed if blocked is None else blocked | failed
        if self.params.min_purity > 0:
            # Only the concepts that could pass the threshold test this round are tested, and
            # of those none blocked already: its verdict would block nothing more, and a later
            # one is the same whenever it is first asked (see _search_history).
            kept = self._landmarks if blocked is None else self._landmarks | blocked
            impure = self._impure(kept, outside=True, rho=self.rho)[0]
            # (a copy: the compiled judge reuses its array)
            blocked = impure.copy() if blocked is None else blocked | impure
        return blocked

    def _impure(
        self, mask: np.ndarray, outside: bool = False, rho: np.ndarray | None = None
    ) -> tuple[np.ndarray, int]:
        """(O,) bool of the concepts of ``mask`` (``outside``: not in it; given ``rho``: with
        ρ + 1 > θ only) that fail the aliasing filter, and their number: :meth:`_pure` of each in
        turn, in one compiled call when the counts are :class:`PurityTest` (the concepts asked
        for the first time counted together in one pass over the stored episodes)."""
        if self._aliasing is None:
            return np.zeros(self.n_observations, dtype=bool), 0
        if self._batched_purity:
            return self._aliasing.impure(
                mask, self.params, self._aliased, self._noisy_pass, rho, outside
            )
        judged = mask != outside
        if rho is not None:
            judged &= rho + 1.0 > self.params.theta
        impure = np.zeros(self.n_observations, dtype=bool)
        for c in np.flatnonzero(judged).tolist():
            impure[c] = not self._pure(c)
        return impure, int(impure.sum())

    def _pure(self, c: int) -> bool:
        """Whether concept c passes the aliasing filter (``DiscoveryParams.min_purity``): the
        plain-Python decision that :meth:`PurityTest.impure` compiles."""
        if self._aliasing is None:
            return True
        if self._aliased[c]:
            return False
        if self._noisy_pass[c]:
            return True
        value, first = self._aliasing.shares(int(c))
        threshold = self.params.min_purity
        noisy = self.params.noisy_purity
        if noisy is not None and 0.0 < first < 1.0:
            # Its next observations already vary: noise or aliasing; the history test judges
            # the aliasing, purity only what noise cannot explain. A share below 1 never
            # returns to 1, so with a threshold of 0 the concept passes for good.
            threshold = noisy
            if noisy == 0.0:
                self._noisy_pass[c] = True
            elif self.params.purity_margin > 0:
                value = self._aliasing.noisy_purity(int(c))
        elif noisy is not None and first < 1.0:
            threshold = noisy  # no single action sampled yet
        # With q = 1 one sequence with two different outcomes settles it for good (a share
        # below 1 never returns to 1), so such a concept is not looked at again; not so when
        # varying next observations may lower the threshold.
        if noisy is None and threshold == 1.0 and 0.0 < value < 1.0:
            self._aliased[c] = True
        return value >= threshold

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
        """Lists of the concepts 1..peak_radius hops apart (``adjacency_lists`` layout)."""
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
        self._within_k = np.zeros((n, n), dtype=bool)  # pairs 1..k hops apart (eq. (11))
        # The undirected G also as adjacency lists (interaction_graph.py), grown in place.
        self._neighbour_lists = np.zeros((n, n), dtype=np.int32)
        self._degree = np.zeros(n, dtype=np.int64)
        # Integer counts of eq. (11) and the exact fraction of BC (eq. (10)) of every vertex:
        # C_f then depends on G alone (docs/decisions.md#congestion-ratio).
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
        # The structural state as one argument of the compiled upkeep (in GRAPH_ARRAYS order).
        structure = (
            self.graph.adjacency, self.graph.seen, self._undirected_dist, self._undirected,
            self._neighbour_lists, self._degree, self._within_k, self._changed, self._affected,
            self._pair_bits, self._twice_edges, self._hood_size, self._bc_degree, self._bc,
            self._bc_num, self._bc_den, self._cc, self._cr, self._filtered,
        )  # fmt: skip
        self._structure = new_graph_state(structure, params.k, REBUILD_EDGES)

    @property
    def last_filter(self) -> FilterResult | None:
        """C_f, BC, CC and CR of the current G (copies); ``None`` before the first episode."""
        if self._filter_version < 0:
            return None
        return FilterResult(
            self._filtered.copy(), self._bc.copy(), self._cc.copy(), self._cr.copy()
        )

    def _update_structure(self, observations: np.ndarray) -> bool:
        # Everything is kept up to date in one compiled call
        # (discovery.interaction_graph.ddcf_episode, exact): distances edge by edge in O(O) per
        # changed row, or by one bit-set search from every vertex when an episode brings many
        # edges; CC^(k) counts only for the vertices whose k-neighbourhood or the edges inside
        # it changed; BC where a degree changed.
        if len(self._pairs) < len(observations):
            self._pairs = np.empty((2 * len(observations), 2), dtype=np.int64)
        directed = self.params.distances == "directed"
        unseen = ~self.graph.seen if directed else None
        first = self._filter_version < 0
        count, updated = ddcf_episode(observations, self._structure, self._pairs, first)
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


#: What DDCF reads of a model that is not a FinitePOMDP.
_DDCF_MODEL_FIELDS = ("n_observations", "n_actions", "goal_observations", "landmark_observations")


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
    # DDCF reads only sizes and the known goals and landmarks, so a duck-typed model serves
    # (a discretised continuous env's ObservationSpace); a name or a path is the usual slip.
    if not isinstance(model, FinitePOMDP) and (
        kind == "mdd" or not all(hasattr(model, f) for f in _DDCF_MODEL_FIELDS)
    ):
        raise LandmarkRLError(
            f"model: expected a FinitePOMDP (landmark_rl.domains.load_domain(name), "
            f"load_map(path) or read_pomdp(path)), got {type(model).__name__}"
        )
    n_obs = model.n_observations
    if n_obs * n_obs > MAX_DENSE_ENTRIES:
        # The identifiers keep (O, O) distance and graph tables; refuse before allocating them.
        raise LandmarkRLError(
            f"discovery: {n_obs} observations need (O, O) tables of {n_obs * n_obs} entries, more "
            f"than the cap MAX_DENSE_ENTRIES={MAX_DENSE_ENTRIES}"
        )
    if kind == "mdd":
        return MDDIdentifier(model, params)
    if kind == "ddcf":
        return DDCFIdentifier(model, params)
    raise LandmarkRLError(
        f"discovery kind: expected one of {', '.join(IDENTIFIER_KINDS)}, got {kind!r}"
    )
