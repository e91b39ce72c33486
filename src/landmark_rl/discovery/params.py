"""The parameters of landmark identification: :class:`DiscoveryParams` and its presets.

Every choice of the decision record's Discovery section (docs/decisions.md#bags onwards) is a
field here, with the paper's value as its default; :data:`PRESETS` names the ``paper`` and
``improved`` sets of values.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import sys
import warnings
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from landmark_rl.errors import LandmarkRLError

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

#: What makes a concept a landmark candidate each round; see :class:`DiscoveryParams`.
LANDMARK_RULES = ("dd_peak", "history_independent")

#: What the history-independence test conditions on; see :class:`DiscoveryParams`.
HISTORY_CONTEXTS = ("observation_action", "action", "both")

#: The one-line warning for the former name of ``DiscoveryParams.rho_decay``.
DECAY_RENAMED = (
    "DiscoveryParams: 'decay' is deprecated, use 'rho_decay' (the same ρ decay of Algorithm 1)"
)


#: Discovery presets (docs/semantics.md#improved-preset): ``paper`` is the paper's identification,
#: every default of :class:`DiscoveryParams`; ``improved`` was designed on generated maps only
#: (``landmark_rl.domains.generator.DESIGN_SET`` and ``DESIGN_SET_2``; docs/decisions.md#generator),
#: ``history`` on ``DESIGN_SET_3`` and the spent ``EVALUATION_SET`` / ``EVALUATION_SET_2``, never
#: on the paper's five domains. Specs run ``paper`` and ``improved``; ``history`` is for ``run``,
#: ``show`` and the Python API.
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
    # docs/decisions.md#improved-preset.
    "improved": {"min_purity": 1.0, "purity_depth": 8, "start_filter": True, "min_support": 0.5},
    # Third design (DESIGN_SET_3, with EVALUATION_SET and EVALUATION_SET_2 as design sets;
    # docs/decisions.md#history-preset): ρ counts rounds in which a concept passes the
    # history-independence G-test (α = 0.05, 20 steps out of it), not DD peaks: the place rule's
    # landmarks are the Markov observations, DD peaks only the bottlenecks among them. The
    # purity filter over 8-step action sequences stays where next observations are
    # single-valued (deterministic readings: it catches aliasing the one-step history cannot)
    # and is off where they vary (noise). No static filter (on noisy maps the agent's graph puts
    # every landmark within 2 hops of a goal: recall 0.33 -> 0.90 without it), no start filter
    # (it guarded DD against start observations in every bag; with spread starts it erases
    # every landmark). DDCF on DESIGN_SET_3 / DESIGN_SET_2 (2 seeds): precision 0.71 noisy,
    # 0.86 spread, 0.79 design2; recall 0.92 / 0.98 / 0.96. Evaluated once on EVALUATION_SET_3,
    # where it missed precision, steps and CPU: it is offered beside ``improved``, not in its
    # place (docs/decisions.md#history-preset).
    # Fourth design (EVALUATION_SET_3, DESIGN_SET_3, DESIGN_SET_2 as design sets; evaluated
    # once on EVALUATION_SET_4): where next observations vary, the aliasing filter keeps a
    # concept only if every sampled action sequence's share of its most frequent end reading
    # plus 1.5/√(its samples) reaches 0.8 (a true landmark's shares are about 1 − noise, an
    # aliased observation's sequences end in different places; the one-step G-test alone
    # lacks the power there: its (observation, action) rows are mostly single counts). DDCF,
    # 2 seeds, noisy maps of EVALUATION_SET_3 / DESIGN_SET_3: precision 0.73 / 0.71 -> 0.91 /
    # 0.88, recall 0.95 / 0.92 -> 0.90 / 0.90; all of EVALUATION_SET_3: precision 0.85 ->
    # 0.93, recall 0.98 -> 0.96, steps 1.15 -> 1.05 x those with the true landmarks
    # (docs/decisions.md#history-preset-4).
    "history": {
        "landmark_rule": "history_independent",
        "history_alpha": 0.05,
        "history_min_visits": 20,
        "min_purity": 1.0,
        "purity_depth": 8,
        "noisy_purity": 0.8,
        "purity_margin": 1.5,
        "static_filter_distance": 0.0,
    },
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
        rho_decay: the paper's λ of Algorithm 1 (not Sarsa's λ, ``LearningParams.lam``): every
            ρ_c is multiplied by it after each episode (0.9). With 0.9 and θ = 8.8, a concept
            must be a peak in about 21 consecutive episodes. Formerly ``decay``; that keyword
            (and TOML key) still works, with a ``FutureWarning``, and the spec hash still
            names it ``decay`` (``experiments.spec.HASHED_NAMES``).
        sigma: σ of Pr(B_ij ∈ c) = exp(−(d/σ)²) (1.0).
        p_max: cap of Pr(B_ij ∈ c), in (0, 1) (0.99): without it one negative bag containing a
            concept would zero its DD (docs/semantics.md#trap).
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
            for. ``"adjacent"`` (the first reading, as the calibration prototype's): its immediate
            neighbours that are in the searched set, others ignored (``peak_radius`` unused);
            for a sparse C_f, whose members are rarely adjacent, nearly every member is then a
            "peak" whatever its DD. ``"contracted"``: the searched concepts joined to it by an
            edge or by a path through unsearched concepts only. See docs/decisions.md#peaks.
        threshold_window: the adaptive rule takes the quantile over the last this many episodes
            only (``None``, default: all episodes so far).
        peak_radius: for ``peak_neighbourhood="graph"``, the hop radius r of the comparison
            (1, the default: the immediate graph neighbours). 3 would be the conventional 3σ
            extent of the Gaussian kernel at σ = 1, beyond which an instance's Pr is below e⁻⁹;
            measured and not adopted (docs/decisions.md#peak-radius-support).
        min_support: a DD peak counts only when at least this fraction of the positive bags
            contains the concept itself (0.0, the default: off; the second ``improved`` design
            set 0.5). McGovern & Barto's premise, quoted in the paper:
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
            way. See docs/decisions.md#negative-bags.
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
        noisy_purity: the aliasing filter's threshold for a concept whose next observations
            (sequences of one action with enough samples) already have more than one outcome
            (``None``, default: ``min_purity`` for every concept). In a world with
            deterministic readings one place gives one outcome per action sequence, and
            ``min_purity`` = 1 catches aliasing however deep; where readings are noisy that
            would reject every concept, so there the filter only removes what noise cannot
            explain and the history-independence test (``history_alpha``) judges aliasing.
        landmark_rule: what adds 1 to a concept's ρ_c each round. ``"dd_peak"`` (default,
            Algorithm 1): being a DD peak of the searched set. ``"history_independent"``: being a
            candidate of the history-independence test (``history_alpha``; needs it > 0), every
            seen concept tested, no DD search run; the threshold θ, the decay, the static filter
            and the upkeep options stay as they are. A landmark by the place rule is an
            observation of one place, which is Markov whatever the noise; DD peaks are
            bottlenecks of successful trajectories, a different (smaller) set. See
            docs/semantics.md#improved-preset.
        history_alpha: the history-independence test (0.0, the paper: off), α of a G-test per
            (observation, action) of the next observation's independence of the previous
            (observation, action) (:mod:`landmark_rl.discovery.history_test`; Bonferroni over
            the actions, χ² quantile by Wilson–Hilferty). With α > 0 a concept that is not a
            candidate (history-dependent, or left fewer than ``history_min_visits`` times) never
            becomes a landmark, and a landmark found dependent later is removed (during the
            identification episodes). Works under stochastic observations, unlike
            ``min_purity`` = 1. Needs ``peak_neighbourhood="graph"``.
        history_min_visits: steps out of a concept needed before the test can pass it (20).
        history_context: the history the test's rows are: ``"observation_action"`` (default)
            the previous (observation, action), ``"action"`` the previous action only (A + 1
            rows, so tables fill A·O times faster: the test has power after a few dozen
            visits, where the (observation, action) rows are mostly single counts), or
            ``"both"``: the two tests, dependent when either rejects (each at α).
        purity_margin: m of the noisy threshold (0.0): with it, a concept whose next
            observations vary passes ``noisy_purity`` when every sampled action sequence's
            share of its most frequent end observation plus m/√(its samples) reaches it, so a
            share below the threshold by its sampling error only does not fail it.

    ``DiscoveryParams.preset("paper")`` is the paper's identification (the defaults above);
    ``DiscoveryParams.preset("improved")`` the ``improved`` preset of
    docs/semantics.md#improved-preset (its values and the measurements behind them: :data:`PRESETS`,
    docs/decisions.md#improved-preset).
    """

    episodes: int = 200
    theta: float = 8.8
    rho_decay: float = 0.9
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
    noisy_purity: float | None = None
    landmark_rule: str = "dd_peak"
    history_alpha: float = 0.0
    history_min_visits: int = 20
    history_context: str = "observation_action"
    purity_margin: float = 0.0

    @classmethod
    def preset(cls, name: str, **changes: Any) -> DiscoveryParams:
        """The parameters of preset ``name`` (:data:`PRESETS`), with ``changes`` on top.

        Raises:
            LandmarkRLError: unknown preset or bad parameter.
        """
        if not isinstance(name, str) or name not in PRESETS:  # a list would be unhashable
            raise LandmarkRLError(
                f"discovery preset: expected one of {', '.join(PRESETS)}, got {name!r}"
            )
        return cls(**{**PRESETS[name], **changes})

    @property
    def decay(self) -> float:
        """Deprecated: the former name of :attr:`rho_decay` (read-only; warns)."""
        warnings.warn(DECAY_RENAMED, FutureWarning, stacklevel=2)
        return self.rho_decay

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "episodes", _integer("episodes", self.episodes, 0))
        set_(self, "k", _integer("k", self.k, 1))
        theta = _number("theta", self.theta)
        if not math.isfinite(theta):
            raise LandmarkRLError(f"discovery.theta must be finite, got {self.theta!r}")
        set_(self, "theta", theta)
        rho_decay = _number("rho_decay", self.rho_decay)
        if not 0.0 <= rho_decay <= 1.0:
            raise LandmarkRLError(f"discovery.rho_decay must lie in [0, 1], got {self.rho_decay!r}")
        set_(self, "rho_decay", rho_decay)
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
        if self.noisy_purity is not None:
            noisy = _number("noisy_purity", self.noisy_purity)
            if not 0.0 <= noisy <= 1.0:
                raise LandmarkRLError(
                    f"discovery.noisy_purity must lie in [0, 1], got {self.noisy_purity!r}"
                )
            set_(self, "noisy_purity", noisy)
        set_(self, "purity_samples", _integer("purity_samples", self.purity_samples, 1))
        set_(self, "purity_depth", _integer("purity_depth", self.purity_depth, 1))
        if self.purity_depth > 12:
            raise LandmarkRLError(
                f"discovery.purity_depth must be at most 12, got {self.purity_depth!r}"
            )
        if self.harm_window is not None:
            set_(self, "harm_window", _integer("harm_window", self.harm_window, 1))
        if self.landmark_rule not in LANDMARK_RULES:
            raise LandmarkRLError(
                f"discovery.landmark_rule: expected one of {', '.join(LANDMARK_RULES)}, "
                f"got {self.landmark_rule!r}"
            )
        alpha = _number("history_alpha", self.history_alpha)
        if not 0.0 <= alpha < 1.0:
            raise LandmarkRLError(
                f"discovery.history_alpha must lie in [0, 1), got {self.history_alpha!r}"
            )
        set_(self, "history_alpha", alpha)
        set_(
            self,
            "history_min_visits",
            _integer("history_min_visits", self.history_min_visits, 1),
        )
        margin = _number("purity_margin", self.purity_margin)
        if margin < 0.0:
            raise LandmarkRLError(f"discovery.purity_margin must be ≥ 0, got {margin!r}")
        set_(self, "purity_margin", margin)
        if self.history_context not in HISTORY_CONTEXTS:
            raise LandmarkRLError(
                f"discovery.history_context: expected one of {', '.join(HISTORY_CONTEXTS)}, "
                f"got {self.history_context!r}"
            )
        if self.landmark_rule == "history_independent" and alpha == 0.0:
            raise LandmarkRLError(
                "discovery.landmark_rule='history_independent' needs history_alpha > 0"
            )
        improved = self.start_filter or purity > 0 or alpha > 0
        improved |= self.remove_below is not None or self.harm_window is not None
        if improved and (self.peak_neighbourhood != "graph"):
            raise LandmarkRLError(
                "discovery.start_filter, remove_below, harm_window, min_purity and "
                "history_alpha need "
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


_dataclass_init = DiscoveryParams.__init__


@functools.wraps(_dataclass_init)
def _init_accepting_decay(self: DiscoveryParams, *args: Any, **kwargs: Any) -> None:
    # The former keyword ``decay`` is taken here, outside the dataclass's fields, so that
    # ``fields()``, ``asdict()``, ``replace()`` and the spec's [discovery] keys see ``rho_decay``
    # only; functools.wraps keeps the dataclass's signature for help() and the API pages.
    if "decay" in kwargs:
        replace_obj = _replacing(sys._getframe(1))
        # From replace(), rho_decay is the old object's very value, not one the caller gave.
        by_replace = replace_obj is not None and kwargs.get("rho_decay") is replace_obj.rho_decay
        warnings.warn(DECAY_RENAMED, FutureWarning, stacklevel=2 if replace_obj is None else 3)
        if "rho_decay" in kwargs and not by_replace:
            raise LandmarkRLError("discovery: give rho_decay only, not also decay (its old name)")
        kwargs["rho_decay"] = kwargs.pop("decay")
    _dataclass_init(self, *args, **kwargs)


#: The functions of :mod:`dataclasses` that build a changed copy through ``__init__`` (``_replace``
#: behind ``copy.replace`` from Python 3.13 on).
_REPLACE_CODES = tuple(
    getattr(dataclasses, name).__code__
    for name in ("replace", "_replace")
    if callable(getattr(dataclasses, name, None))
)


def _replacing(frame: Any) -> DiscoveryParams | None:
    """The object ``dataclasses.replace(obj, ...)`` copies when ``frame`` is that call, else
    ``None``. replace() passes every field to ``__init__``, so ``rho_decay`` arrives beside the
    ``decay`` the caller gave, and only its identity with the old value says the caller did not
    give it."""
    if frame is None or frame.f_code not in _REPLACE_CODES:
        return None
    obj = frame.f_locals.get("obj", frame.f_locals.get("self"))
    return obj if isinstance(obj, DiscoveryParams) else None


DiscoveryParams.__init__ = _init_accepting_decay  # type: ignore[method-assign]
