"""Issue 14, hostile input: every malformed .POMDP or map file gets one clean package error.

Each case is one "Why" bullet of the issue (a crash, a silent accept, a hang or a huge
allocation on the code before the fix) and must now raise a LandmarkRLError quickly.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from landmark_rl import model as model_module
from landmark_rl.domains import mapfile
from landmark_rl.domains.mapfile import MapError, parse_map
from landmark_rl.errors import LandmarkRLError
from landmark_rl.io import PomdpFileError, format_pomdp, parse_pomdp, reader
from small_models import corridor

# The caps are looked up where used, so that this file also runs (and fails) on the code
# before the fix, which lacks them.

PREAMBLE = "discount: 0.9\nvalues: reward\nstates: 2\nactions: 1\nobservations: 1\n"
BODY = "T: * identity\nO: * uniform\n"


def _small(extra: str = "", body: str = BODY) -> str:
    return extra + PREAMBLE + body


def _refused(text: str, *needles: str) -> str:
    began = time.perf_counter()
    with pytest.raises(PomdpFileError) as caught:
        parse_pomdp(text, source="x.POMDP")
    assert time.perf_counter() - began < 5.0
    message = str(caught.value)
    assert "\n" not in message and message.startswith("x.POMDP")
    for needle in needles:
        assert needle in message, message
    return message


def test_the_small_file_itself_parses():
    model = parse_pomdp(_small())
    assert model.n_states == 2


# --- RecursionError: a card of 100 000 '['
def test_deeply_nested_card_pragma_is_one_error():
    _refused(_small("# landmark-rl card: " + "[" * 100_000 + "\n"), "x.POMDP:1:1", "JSON")


# --- OverflowError: huge places / layout positions
def test_huge_integers_in_pragmas_are_refused():
    _refused(_small("# landmark-rl places: 99999999999999999999 0\n"), "places")
    _refused(
        _small(
            '# landmark-rl layout-cells: ["###"]\n# landmark-rl layout-positions: 9' * 1
            + "9" * 30
            + " 0 0 1\n"
        ),
        "layout-positions",
    )


# --- ValueError of Python's 4300-digit limit
def test_five_thousand_digit_index_and_count_are_refused():
    _refused(_small(body="T: * : " + "1" * 5001 + " identity\n" + BODY), "out of range")
    _refused(
        "discount: 0.9\nstates: " + "9" * 5001 + "\nactions: 1\nobservations: 1\n", "MAX_COUNT"
    )


# --- TypeError: layout-cells: 5 / state-names: 5
def test_pragmas_of_the_wrong_json_type_are_refused():
    cells = "# landmark-rl layout-cells: 5\n# landmark-rl layout-positions: 1 1 1 2\n"
    _refused(_small(cells), "layout-cells")
    _refused(_small("# landmark-rl state-names: 5\n"), "state-names")


# --- silently accepted: state-names "ab" (became a, b), a layout-phase of the wrong length
def test_state_names_string_and_wrong_phase_length_are_refused():
    _refused(_small('# landmark-rl state-names: "ab"\n'), "list of strings")
    layout = (
        '# landmark-rl layout-cells: ["####", "#..#", "####"]\n'
        "# landmark-rl layout-positions: 1 1 1 2\n"
        "# landmark-rl layout-phase: 0 0 0\n"
    )
    _refused(_small(layout), "layout-phase", "expected 2")
    ok = layout.replace("0 0 0", "0 1")
    assert parse_pomdp(_small(ok)).layout.phase.tolist() == [0, 1]


def test_unknown_or_repeated_pragmas_are_refused():
    _refused(_small("# landmark-rl placse: 0 1\n"), "key among")
    _refused(_small("# landmark-rl name: a\n# landmark-rl name: b\n"), "twice")


# --- hangs: '*' wildcards cost actions x states x states each
def test_wildcard_expansion_is_bounded():
    text = "discount: 0.9\nstates: 100\nactions: 1600\nobservations: 1\n" + "T: * uniform\n" * 40
    message = _refused(text, "MAX_EXPANSION")
    assert str(reader.MAX_EXPANSION) in message


# --- memory: states 16384 in 82 bytes; observation-dependent rewards of 7.45 GiB
def test_large_counts_are_refused_before_allocating():
    text = "discount: 0.9\nstates: 16384\nactions: 1\nobservations: 1\nT: * identity\n"
    assert len(text) < 100
    _refused(text, "MAX_DENSE_ENTRIES")


def test_observation_dependent_rewards_are_within_the_cap():
    text = "discount: 0.9\nstates: 1000\nactions: 1\nobservations: 1000\nR: * : * : * : 0 0\n"
    _refused(text, "observation-dependent rewards", "MAX_DENSE_ENTRIES")


def test_counts_beyond_max_count_are_refused():
    _refused("discount: 0.9\nstates: 65537\n", "MAX_COUNT")


def test_nan_tolerance_is_refused():
    with pytest.raises(PomdpFileError, match="tolerance"):
        parse_pomdp(_small(), tolerance=float("nan"))
    with pytest.raises(PomdpFileError, match="tolerance"):
        parse_pomdp(_small(), tolerance=-1.0)


def test_round_trip_of_an_export_still_reads():
    model = corridor(5)
    again = parse_pomdp(format_pomdp(model))
    np.testing.assert_array_equal(again.transitions, model.transitions)


# --- a 150 x 150 map asked for 14.3 GiB (dense T); the sparse model carries 2**21 free cells, and
# past the caps a map is refused before anything is built
def test_a_map_past_the_caps_is_refused_before_building():
    side = 1500  # 1498² free cells > MAX_MAP_STATES, 1500² cells <= MAX_MAP_CELLS
    assert (side - 2) ** 2 > mapfile.MAX_MAP_STATES and side * side <= mapfile.MAX_MAP_CELLS
    rows = ["#" * side] + ["#" + "." * (side - 2) + "#"] * (side - 2) + ["#" * side]
    rows[1] = "#G" + "." * (side - 3) + "#"
    with pytest.raises(MapError, match="MAX_MAP_STATES") as caught:
        parse_map("\n".join(rows))
    assert str(mapfile.MAX_MAP_STATES) in str(caught.value)
    wide = ["#" * 2100] * 2100
    assert 2100 * 2100 > mapfile.MAX_MAP_CELLS
    with pytest.raises(MapError, match="MAX_MAP_CELLS"):
        parse_map("\n".join(wide))


# --- rewards goal=1e308 step=-1e308 gave NaN in Q
def test_overflowing_rewards_are_refused_at_model_build():
    text = "rewards: goal=1e308 step=-1e308\nmap:\n####\n#.G#\n####\n"
    from landmark_rl.domains.mapfile import build_grid_pomdp

    with pytest.raises(LandmarkRLError, match="MAX_ABS_REWARD"):
        build_grid_pomdp(parse_map(text))
    assert model_module.MAX_ABS_REWARD < 1e308


# --- found by make fuzz (seed 1, case 2666): a 5000-digit number followed by a letter took 10 s
# (the number pattern backtracked quadratically); a pragma value with a long run of blanks.
def test_long_tokens_are_parsed_in_linear_time():
    bad = "9" * 5000 + "x"
    began = time.perf_counter()
    _refused(_small(body="T: * identity\nO: * uniform\nR: * : * : * : * " + bad + "\n"), "a reward")
    _refused(_small("# landmark-rl name: a" + " " * 100_000 + "b\n" + "# landmark-rl x\n"), "key")
    assert time.perf_counter() - began < 1.0
