"""examples/: the sample map loads, and the .POMDP beside it is what `export` writes from it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from landmark_rl.domains import load_map
from landmark_rl.io import format_pomdp, read_pomdp

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_the_example_pomdp_is_the_export_of_the_example_map():
    model = load_map(EXAMPLES / "two_rooms.map")
    text = (EXAMPLES / "two_rooms.POMDP").read_text(encoding="utf-8")
    # Regenerate with: landmark-rl export examples/two_rooms.map examples/two_rooms.POMDP
    assert text == format_pomdp(model)
    back = read_pomdp(EXAMPLES / "two_rooms.POMDP")
    np.testing.assert_array_equal(back.transitions, model.transitions)
    np.testing.assert_array_equal(back.goal, model.goal)
    assert back.terminal.any() and model.landmark_states.size > 0
