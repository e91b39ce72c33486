"""large_landmark_grid — a large grid of rooms and corridors with many landmarks.

## Description

A 55×29 grid (outer wall included) of rooms and 1–3-cell-wide corridors joined by doorways, after
James & Singh (2009). The goal is at (42, 6) in a south-western room; the four
designer landmarks ``L`` are doorways at (2, 26), (13, 13), (18, 27) and (33, 9). Map:
``domains/maps/large_landmark_grid.map``. A reconstruction found by a search over "brick" grids
(the paper's figure is not in its text) that matches Table 1 and, among the exact matches
evaluated, comes closest to the paper's two baselines; see ``docs/decisions.md#grid-maps``.

## Action Space

``Discrete(4)``: 0 N, 1 E, 2 S, 3 W, deterministic; a move into a wall leaves the agent in place.

## Observation Space

``Discrete(107)``: per direction the distance to the nearest wall as ``1``, ``2``, or closer /
further / equal than the opposite direction (rays pass through doorways), e.g. ``"N1 E2 Sc Wf"``;
the goal emits ``"goal@(42,6)"``.

## Rewards

+20 for the move into the goal, 0 for every other transition.

## Starting State

Uniform over the four ``L`` cells.

## Episode End

Entering the goal (terminal, absorbing). The learners cap an episode at 5000 steps.

## Landmarks

1148 states, 4 actions, 107 observations, 50 landmark states (Table 1): the goal, the 4 designer
landmarks ``L`` and 45 further landmarks ``L*`` that arise from the observation semantics (cells
whose observation occurs nowhere else, e.g. at equal distances to opposite walls). SarsaLandmark is
given only the observations of the ``L`` cells.

## Version History

* v0: first release (landmark_rl 0.1.0). Until the Table 1 layout search the map was the
  reference layout (``reference-maps/large_landmark_grid.txt``: goal (2, 1), ``L`` (34, 9)).
"""

from __future__ import annotations

from pathlib import Path

from landmark_rl.model import FinitePOMDP

from .mapfile import load_map

MAP_PATH = Path(__file__).with_name("maps") / "large_landmark_grid.map"


def build() -> FinitePOMDP:
    """Build large_landmark_grid from its map file."""
    return load_map(MAP_PATH, card=__doc__ or "")
