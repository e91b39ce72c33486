"""Reader details: line numbers by newline only, and malformed forms that were read silently."""

from __future__ import annotations

import warnings

import pytest

from landmark_rl.domains.mapfile import MapError, parse_map
from landmark_rl.errors import PomdpFileError
from landmark_rl.io import parse_pomdp

GRID = "#####\n#S.G#\n#####\n"


@pytest.mark.parametrize("separator", ["\u2028", "\f", "\x1c", "\x85"])
def test_only_newlines_end_map_lines(separator):
    # Inside a comment the character is just text: it must not start a line reading 'map:'.
    text = f"; comment {separator}map:\nname: x\nmap:\n#####\n#S?G#\n#####\n"
    with pytest.raises(MapError) as caught:
        parse_map(text, source="m.map")
    assert str(caught.value).startswith("m.map:5:3:"), caught.value


def test_crlf_map_lines_keep_their_numbers():
    text = "name: x\r\nmap:\r\n#####\r\n#S?G#\r\n#####\r\n"
    with pytest.raises(MapError, match=r"^m\.map:4:3:"):
        parse_map(text, source="m.map")


@pytest.mark.parametrize(
    "rewards, words",
    [
        ("goal=1 goal=5", "twice"),
        ("step=-1 step=-2", "twice"),
        ("goal=1_000", "goal=1_000"),
        ("goal=0x10", "goal=0x10"),
        ("goal=nan", "goal=nan"),
    ],
)
def test_malformed_rewards_are_refused_with_file_and_line(rewards, words):
    with pytest.raises(MapError) as caught:
        parse_map(f"name: x\nrewards: {rewards}\nmap:\n{GRID}", source="m.map")
    message = str(caught.value)
    assert message.startswith("m.map:2:") and words in message, message


def test_plain_rewards_still_read():
    grid = parse_map(f"rewards: goal=2.5e0 step=-.5\nmap:\n{GRID}", source="m.map")
    assert (grid.goal_reward, grid.step_reward) == (2.5, -0.5)


def test_a_start_region_without_a_goal_is_warned_with_a_cell():
    text = "start: free\nmap:\n#######\n#.G#..#\n#######\n"
    with pytest.warns(UserWarning, match=r"^m\.map:4:5: no goal can be reached"):
        parse_map(text, source="m.map")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parse_map("start: free\nmap:\n#######\n#.G...#\n#######\n", source="m.map")


POMDP = (
    "discount: 0.9\nvalues: reward\nstates: 2\nactions: 1\nobservations: 1\n"
    "T: 0\nidentity\nO: 0\nuniform\n"
)


def test_a_goal_pragma_without_terminal_is_refused_with_its_line():
    text = "# landmark-rl goal: 1\n" + POMDP
    with pytest.raises(PomdpFileError, match=r"^h\.POMDP:1:1: 'landmark-rl goal:' without"):
        parse_pomdp(text, source="h.POMDP")
    model = parse_pomdp("# landmark-rl terminal: 1\n# landmark-rl goal: 1\n" + POMDP, source="h")
    assert model.goal.tolist() == [False, True]
