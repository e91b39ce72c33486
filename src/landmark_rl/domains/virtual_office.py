"""virtual_office — three rooms, two goals in the north-east room.

## Description

A 23×23 grid (outer wall included), after Dung et al. (2007) as modified by the paper so that the
landmarks lie on the doorways: room A (rows 1–10, columns 1–10), room B east of it (rows 1–6,
columns 12–21) and room C south of A (rows 12–21, columns 1–10); the rest is wall. Doorways:
(3, 11) between A and B and (11, 10) between A and C. Two goals in B, at (1, 16) and (6, 17).
Map: ``domains/maps/virtual_office.map``. A reconstruction (the paper's figure is not in its text),
see ``docs/decisions.md#grid-maps``.

## Action Space

``Discrete(4)``: 0 N, 1 E, 2 S, 3 W, deterministic; a move into a wall leaves the agent in place.

## Observation Space

``Discrete(40)``: per direction the distance to the nearest wall as ``1``, ``2``, or closer /
further / equal than the opposite direction (rays pass through doorways), e.g. ``"N1 E2 Sc Wf"``;
each goal emits its own observation, ``"goal@(1,16)"`` and ``"goal@(6,17)"``.

## Rewards

+1.0 for the move into either goal, −0.01 for every other transition.

## Starting State

Uniform over the 200 cells of rooms A and C, the westernmost rooms.

## Episode End

Entering a goal (terminal, absorbing). The learners cap an episode at 5000 steps.

## Landmarks

262 states, 4 actions, 40 observations, 4 landmark states (Table 1): the two doorways and the two
goals. SarsaLandmark is given every landmark.

## Version History

* v0: first release (landmark_rl 0.1.0).
"""

from __future__ import annotations

from pathlib import Path

from landmark_rl.model import FinitePOMDP

from .mapfile import load_map

MAP_PATH = Path(__file__).with_name("maps") / "virtual_office.map"


def build() -> FinitePOMDP:
    """Build virtual_office from its map file."""
    return load_map(MAP_PATH, card=__doc__ or "")
