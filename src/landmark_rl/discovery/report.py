"""A text listing of the landmarks a run identified (``landmark-rl run --show-landmarks``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from landmark_rl.discovery.identify import DiscoveryStats
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP

#: At most this many emitting states are listed per landmark before "…".
MAX_PLACES_LISTED = 6


def _stats_of(result: Any) -> DiscoveryStats:
    if isinstance(result, DiscoveryStats):
        return result
    stats = getattr(result, "discovery", None)
    if isinstance(stats, DiscoveryStats):
        return stats
    if hasattr(result, "stats") and callable(result.stats):
        return result.stats()
    raise LandmarkRLError(
        "show landmarks: the run has no discovery statistics "
        "(only sarsa_landmark_mdd and sarsa_landmark_ddcf identify landmarks)"
    )


def _where(model: FinitePOMDP, observation: int) -> str:
    states = model.states_emitting(observation)
    if model.layout is not None:
        positions = np.asarray(model.layout.positions)
        # Several states may share a cell (hidden variables, phases): list each cell once.
        cells = list(dict.fromkeys((int(r), int(c)) for r, c in positions[states]))
        labels = [f"({r},{c})" for r, c in cells]
    else:
        labels = [model.state_names[s] for s in states]
    if len(labels) > MAX_PLACES_LISTED:
        labels = [*labels[:MAX_PLACES_LISTED], f"… {len(labels) - MAX_PLACES_LISTED} more"]
    return " ".join(labels) if labels else "-"


def _format_given(model: FinitePOMDP, landmarks: Any) -> str:
    """Listing for a run without identification (its landmarks were given)."""
    truth = set(int(o) for o in model.landmark_observations)
    given = [int(o) for o in landmarks]
    names = model.observation_names
    lines = [f"landmarks given (no identification in this run): {len(given)}"]
    for o in given:
        kind = "true landmark" if o in truth else "not unique"
        name = names[o]
        lines.append(f"  {o:>5}  {name:<24} {kind:<14} {_where(model, o)}")
    return "\n".join(lines)


def _two_decimals(x: float) -> str:
    return "n/a" if math.isnan(x) else f"{x:.2f}"


#: Missed true landmarks :func:`format_landmarks` names before it gives a count of the rest (a
#: MiniGrid layout can have hundreds).
MAX_LISTED_MISSED = 12


def format_landmarks(model: FinitePOMDP, result: Any) -> str:
    """The identified landmarks of a run as a text table, with precision and recall.

    One line per landmark: observation index and name, where it is emitted (map cells
    ``(row,col)`` from ``model.layout`` when present, else state names), the episode it was
    identified at, and whether it is a true landmark, a goal observation or a false one.

    Args:
        model: the POMDP the run learned on.
        result: a ``LearningResult`` (its ``discovery`` field), a :class:`DiscoveryStats`, or an
            identifier.
    """
    if getattr(result, "discovery", 1) is None and hasattr(result, "landmarks"):
        return _format_given(model, result.landmarks)
    stats = _stats_of(result)
    truth = set(int(o) for o in model.landmark_observations)
    goals = set(int(o) for o in model.goal_observations)
    names = model.observation_names
    lines = [f"landmarks identified by {stats.kind.upper()}: {len(stats.landmarks)}"]
    if stats.landmarks:
        lines.append(f"  {'obs':>5}  {'name':<24} {'episode':>7}  {'kind':<14} where")
    for o in sorted(stats.landmarks, key=lambda o: (stats.landmark_episodes.get(o, -1), o)):
        if o in goals:
            kind = "goal"
        elif o in truth:
            kind = "true landmark"
        else:
            kind = "false"
        episode = stats.landmark_episodes.get(o, -1)
        name = names[o]
        lines.append(f"  {o:>5}  {name:<24} {episode:>7}  {kind:<14} {_where(model, o)}")
    missed = sorted(truth - goals - set(stats.landmarks))
    if missed:
        listed = ", ".join(f"{o} {names[o]}" for o in missed[:MAX_LISTED_MISSED])
        if len(missed) > MAX_LISTED_MISSED:
            listed += f", … ({len(missed) - MAX_LISTED_MISSED} more)"
        lines.append(f"  missed true landmarks ({len(missed)}): {listed}")
    lines.append(
        f"precision {_two_decimals(stats.precision)}  "
        f"recall {_two_decimals(stats.recall)}  (goals excluded); "
        f"with goals: precision {_two_decimals(stats.precision_with_goals)}  "
        f"recall {_two_decimals(stats.recall_with_goals)}"
    )
    lines.append(
        f"mean |C| {_two_decimals(stats.mean_concepts)}  "
        f"mean searched {_two_decimals(stats.mean_filtered_concepts)}"
        f"  identification CPU {stats.identification_cpu_seconds:.3f} s"
        f"  bags +{stats.positive_bags}/-{stats.negative_bags}"
    )
    return "\n".join(lines)
