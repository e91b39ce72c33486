"""four_rooms — Sutton's four rooms, goal in the northern doorway.

## Description

A 23×23 grid (outer wall included): a vertical wall at column 11 splits it into a west and an east
half; a horizontal wall at row 13 splits the west half and one at row 11 the east half, so the four
rooms differ in size. Doorways: (13, 10) between the two western rooms, (13, 11) between the
south-west and south-east rooms, (11, 18) between the two eastern rooms; the goal is the doorway
(5, 11) between the two northern rooms. Map: ``domains/maps/four_rooms.map``. A reconstruction:
the paper's Figure 2(a) is not in its text; this layout matches Table 1 and, among the matches
searched, comes closest to the paper's two baselines (see ``docs/decisions.md#grid-maps``).

## Action Space

``Discrete(4)``: 0 N, 1 E, 2 S, 3 W, deterministic; a move into a wall leaves the agent in place.

## Observation Space

``Discrete(40)``: per direction the distance to the nearest wall as ``1``, ``2``, or closer /
further / equal than the opposite direction (rays pass through doorways), e.g. ``"N1 E2 Sc Wf"``;
the goal emits ``"goal@(5,11)"``.

## Rewards

+1.0 for the move into the goal, −0.01 for every other transition.

## Starting State

Uniform over the cells of the two western rooms (120 + 80 = 200 cells, doorways excluded).

## Episode End

Entering the goal (terminal, absorbing). The learners cap an episode at 5000 steps.

## Landmarks

404 states, 4 actions, 40 observations, 4 landmark states (Table 1): the goal (5, 11), the
doorways (11, 18) and (13, 11), and the room cell (11, 10): wall to the east, 10 steps west, and
11 steps both north and south (through the doorway (13, 10)), a combination found nowhere else.
The doorway (13, 10) shares its observation with other cells. SarsaLandmark is given every
landmark.

## Version History

* v0: first release (landmark_rl 0.1.0). Until the Table 1 layout search the map was the
  reference layout (``reference-maps/four_rooms.txt``: west wall at row 11, east wall at row 13,
  goal (1, 11), doorways (11, 2), (13, 11), (13, 12)).
"""

from __future__ import annotations

from pathlib import Path

from landmark_rl.model import FinitePOMDP

from .mapfile import load_map

MAP_PATH = Path(__file__).with_name("maps") / "four_rooms.map"


def build() -> FinitePOMDP:
    """Build four_rooms from its map file."""
    return load_map(MAP_PATH, card=__doc__ or "")
