"""zigzag — four rooms in a row that must be crossed in order.

## Description

A 12×45 grid (outer wall included): four 10×10 rooms side by side, separated by walls at columns
11, 22 and 33. Doorways: (1, 11) and (1, 22) in the top row of the first two inner walls, (2, 33)
in the second row of the third; the goal is at (9, 39) in the easternmost room. Every room looks
almost the same to the agent, so it needs a different policy per room from the same observations.
Map: ``domains/maps/zigzag.map``. A reconstruction (the paper's figure is not in its text); the
doorways do not alternate top/bottom (no layout of this kind that does fits Table 1); the goal
cell is the one, among those searched, whose baselines come closest to the paper's, see
``docs/decisions.md#grid-maps``.

## Action Space

``Discrete(4)``: 0 N, 1 E, 2 S, 3 W, deterministic; a move into a wall leaves the agent in place.

## Observation Space

``Discrete(40)``: per direction the distance to the nearest wall as ``1``, ``2``, or closer /
further / equal than the opposite direction (rays pass through doorways), e.g. ``"N1 E2 Sc Wf"``;
the goal emits ``"goal@(9,39)"``.

## Rewards

+1.0 for the move into the goal, −0.01 for every other transition.

## Starting State

Uniform over the 100 cells of the westernmost room.

## Episode End

Entering the goal (terminal, absorbing). The learners cap an episode at 5000 steps.

## Landmarks

403 states, 4 actions, 40 observations, 4 landmark states (Table 1): the three doorways and the
goal. SarsaLandmark is given every landmark.

## Version History

* v0: first release (landmark_rl 0.1.0). Until the Table 1 layout search the goal was at (5, 40)
  (``reference-maps/zigzag.txt``).
"""

from __future__ import annotations

from pathlib import Path

from landmark_rl.model import FinitePOMDP

from .mapfile import load_map

MAP_PATH = Path(__file__).with_name("maps") / "zigzag.map"


def build() -> FinitePOMDP:
    """Build zigzag from its map file."""
    return load_map(MAP_PATH, card=__doc__ or "")
