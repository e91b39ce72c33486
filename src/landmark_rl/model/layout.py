"""Where the states of a grid world are: the layout figures and renderers draw."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GridLayout:
    """Where the states of a grid world are, for drawing it and for naming positions.

    Attributes:
        cells: the map, one string per row, with the characters of the map format
            (``#`` wall, ``.`` free, ``D`` doorway, ``G`` goal, ``L`` designer landmark, ...).
        positions: int array (S, 2) with the (row, column) of every state.
        phase: optional int array (S,) for domains with several layers over one grid
            (elevator_escape: 0 dark, 1 lit, 2 button pressed); zeros otherwise.
    """

    cells: tuple[str, ...]
    positions: np.ndarray
    phase: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.cells), max((len(row) for row in self.cells), default=0)
