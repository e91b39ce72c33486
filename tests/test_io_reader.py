"""Tests of the .POMDP reader: the corpus, every construct by hand, errors with positions."""

from __future__ import annotations

import csv
import re
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from landmark_rl.io import PomdpFileError, parse_pomdp, read_pomdp
from landmark_rl.model import PROBABILITY_TOLERANCE

CORPUS = Path(__file__).resolve().parents[2] / "shared" / "pomdp-corpus"
LOCATED = re.compile(r":\d+:\d+: ")


def corpus_rows() -> list[dict[str, str]]:
    if not (CORPUS / "EXPECTED.tsv").is_file():
        return []
    with open(CORPUS / "EXPECTED.tsv", newline="") as handle:
        return list(csv.DictReader(handle, delimiter="\t"))


def require_corpus() -> None:
    if not (CORPUS / "EXPECTED.tsv").is_file():
        pytest.skip(f"{CORPUS} is absent")


@pytest.mark.parametrize("row", corpus_rows(), ids=lambda r: r["file"])
def test_corpus_file_parses_with_expected_sizes(row):
    model = read_pomdp(CORPUS / row["file"])
    assert model.n_states == int(row["states"])
    assert model.n_actions == int(row["actions"])
    assert model.n_observations == int(row["observations"])
    assert model.discount == float(row["discount"])
    np.testing.assert_allclose(
        model.transitions.sum(axis=2), 1.0, atol=PROBABILITY_TOLERANCE + 1e-12
    )
    np.testing.assert_allclose(
        model.observations.sum(axis=2), 1.0, atol=PROBABILITY_TOLERANCE + 1e-12
    )


def test_corpus_is_not_empty():
    require_corpus()
    assert len(corpus_rows()) >= 30


def test_largest_corpus_file_loads_fast():
    require_corpus()
    largest = max(CORPUS.glob("*.[Pp][Oo][Mm][Dd][Pp]"), key=lambda p: p.stat().st_size)
    began = time.perf_counter()
    model = read_pomdp(largest)
    elapsed = time.perf_counter() - began
    assert model.n_states > 0
    assert elapsed < 5.0, f"{largest.name} took {elapsed:.2f} s"


def test_tiger_arrays():
    require_corpus()
    tiger = read_pomdp(CORPUS / "tiger.95.POMDP")
    assert tiger.state_names == ("tiger-left", "tiger-right")
    assert tiger.action_names == ("listen", "open-left", "open-right")
    np.testing.assert_array_equal(tiger.transitions[0], np.eye(2))
    np.testing.assert_array_equal(tiger.transitions[1], np.full((2, 2), 0.5))
    np.testing.assert_array_equal(tiger.observations[0], [[0.85, 0.15], [0.15, 0.85]])
    assert tiger.rewards.ndim == 3
    assert (tiger.rewards[0] == -1).all()
    np.testing.assert_array_equal(tiger.rewards[1], [[-100, -100], [10, 10]])
    assert not tiger.terminal.any()
    assert tiger.name == "tiger.95"


def test_observation_dependent_rewards_give_4d_and_dead_end_is_absorbing():
    require_corpus()
    assert read_pomdp(CORPUS / "query.s2.POMDP").rewards.ndim == 4
    mini = read_pomdp(CORPUS / "mini-hall2.pomdp")  # T of state 12 is commented out there
    np.testing.assert_array_equal(mini.transitions[:, 12, 12], 1.0)


EVERYTHING = """\
# every construct of the format, values checked by hand below
values: cost
observations: dark bright
actions: 2
discount: 0.5
states: a b c
start exclude: c
T: 0
identity
T: 1 : * uniform
T: 1 : c : a 1.0
T: 1 : c : b 0
T: 1 : c : c 0.0   # the last specification wins
T : 0 : b
  0.25 0.25
  0.5
T: 1 : a reset
O: *
1 0
0 1
0.5 0.5
O: 1 : c uniform
O: 1 : a : * 0.5
R: * : * : * : * 1
R: 0 : a : b : bright -2.5
R: 1 : c
 1 2
 3 4
 5 6
R: 1 : b : a
 7 7
"""


def test_every_construct_by_hand():
    m = parse_pomdp(EVERYTHING)
    assert (m.n_states, m.n_actions, m.n_observations) == (3, 2, 2)
    assert m.state_names == ("a", "b", "c")
    assert m.action_names == ("a0", "a1")
    assert m.observation_names == ("dark", "bright")
    assert m.discount == 0.5
    np.testing.assert_array_equal(m.start, [0.5, 0.5, 0.0])
    T0 = np.eye(3)
    T0[1] = [0.25, 0.25, 0.5]
    T1 = np.full((3, 3), 1 / 3)
    T1[2] = [1.0, 0.0, 0.0]
    T1[0] = [0.5, 0.5, 0.0]  # reset: the start distribution
    np.testing.assert_array_equal(m.transitions[0], T0)
    np.testing.assert_array_equal(m.transitions[1], T1)
    O0 = np.array([[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]])
    O1 = O0.copy()
    O1[2] = [0.5, 0.5]
    O1[0] = [0.5, 0.5]
    np.testing.assert_array_equal(m.observations[0], O0)
    np.testing.assert_array_equal(m.observations[1], O1)
    cost = np.ones((2, 3, 3, 2))
    cost[0, 0, 1, 1] = -2.5
    cost[1, 2] = [[1, 2], [3, 4], [5, 6]]
    cost[1, 1, 0] = [7, 7]
    assert m.rewards.shape == (2, 3, 3, 2)
    np.testing.assert_array_equal(m.rewards, -cost)
    assert not np.signbit(m.rewards[m.rewards == 0]).any()


def test_rewards_stay_3d_when_no_entry_distinguishes_observations():
    text = EVERYTHING.replace("R: 0 : a : b : bright -2.5", "").replace(
        " 1 2\n 3 4\n 5 6", " 1 1\n 3 3\n 5 5"
    )
    m = parse_pomdp(text)
    assert m.rewards.shape == (2, 3, 3)
    assert m.rewards[1, 2, 1] == -3.0


BASE = """\
discount: 0.9
values: reward
states: s0 s1
actions: go
observations: x y
start: uniform
T: go : s0 : s1 1.0
T: go : s1 : s1 1.0
O: * : * : x 1.0
R: go : s0 : s1 : * 1.0
"""


@pytest.mark.parametrize(
    ("old", "new", "where", "message"),
    [
        ("T: go : s0 : s1 1.0", "T: go : s0 : s9 1.0", ":7:14:", "found 's9'"),
        ("T: go : s0 : s1 1.0", "T: go : s0 : s1 abc", ":7:17:", "a probability"),
        ("T: go : s0 : s1 1.0", "T: go : s0 : s1 1.5", ":7:17:", "outside [0, 1]"),
        ("T: go : s1 : s1 1.0", "T: go : s1 : s1 0.9", ":8:1:", "T: a=go s=s1 sums to 0.9"),
        ("O: * : * : x 1.0", "O: * : * : x 1.0 2.0", ":9:18:", "a statement"),
        ("start: uniform", "start: 0.5", ":7:1:", "2 numbers for the start distribution"),
        ("discount: 0.9", "discount: 1.9", ":1:11:", "discount"),
        ("R: go : s0 : s1 : * 1.0", "R: go : s0 : s1 : * 1e999", ":10:21:", "out of range"),
        ("states: s0 s1", "states: s0 s0", ":3:1:", "declared twice"),
        ("O: * : * : x 1.0", "", ":10:", "O: a=go s'=s0 is never specified"),
        ("T: go : s0 : s1 1.0", "T: go : s0 : s1 1.0 0.5", ":7:21:", "a statement"),
        ("actions: go", "actions: go go2", ":10:", "T: a=go2 s=s0 is never specified"),
        ("start: uniform", "start include: s7", ":6:16:", "found 's7'"),
    ],
)
def test_errors_name_line_and_column(old, new, where, message):
    with pytest.raises(PomdpFileError) as caught:
        parse_pomdp(BASE.replace(old, new), source="f.POMDP")
    text = str(caught.value)
    assert text.startswith("f.POMDP" + where), text
    assert message in text
    assert "\n" not in text


def test_missing_preamble_items():
    with pytest.raises(PomdpFileError, match="no 'discount:'"):
        parse_pomdp(BASE.replace("discount: 0.9", ""))
    with pytest.raises(PomdpFileError, match="MDP files"):
        parse_pomdp("discount: 0.9 states: 2 actions: 1")
    with pytest.raises(PomdpFileError, match=r":7:1: 'T:' before 'observations:'"):
        parse_pomdp(BASE.replace("observations: x y", ""))


def test_state_without_any_transition_is_absorbing():
    model = parse_pomdp(BASE.replace("T: go : s1 : s1 1.0", ""))
    np.testing.assert_array_equal(model.transitions[0], [[0.0, 1.0], [0.0, 1.0]])


def test_tolerance_renormalises_within_and_rejects_beyond():
    text = BASE.replace("T: go : s1 : s1 1.0", "T: go : s1 : s1 0.999995")
    model = parse_pomdp(text)
    assert model.transitions[0, 1, 1] == 1.0
    with pytest.raises(PomdpFileError, match=r"sums to 0\.999995"):
        parse_pomdp(text, tolerance=1e-6)


def test_read_missing_file_is_a_pomdp_error(tmp_path):
    with pytest.raises(PomdpFileError, match="cannot read"):
        read_pomdp(tmp_path / "absent.POMDP")


# ---------------------------------------------------------------- mutations
MUTANTS = ["abc", "1.2.3", "-0.5", "7", "*", ":", "", "uniform", "T", "1e999", "0.5", "R:"]


def mutation_sources() -> list[str]:
    sources = [BASE, EVERYTHING]
    if CORPUS.is_dir():
        sources += [(CORPUS / f).read_text() for f in ("tiger.95.POMDP", "4x3.95.POMDP")]
    return sources


@st.composite
def mutated(draw):
    text = draw(st.sampled_from(mutation_sources()))
    lines = text.split("\n")
    k = draw(st.integers(0, len(lines) - 1))
    words = lines[k].split(" ")
    kind = draw(st.sampled_from(["truncate", "replace", "delete", "insert", "drop_line"]))
    if kind == "truncate":
        lines[k] = lines[k][: draw(st.integers(0, max(0, len(lines[k]) - 1)))]
    elif kind == "drop_line":
        del lines[k]
    else:
        j = draw(st.integers(0, max(0, len(words) - 1)))
        if kind == "replace":
            words[j] = draw(st.sampled_from(MUTANTS))
        elif kind == "delete":
            del words[j : j + 1]
        else:
            words.insert(j, draw(st.sampled_from(MUTANTS)))
        lines[k] = " ".join(words)
    return "\n".join(lines)


@settings(max_examples=300, deadline=2000, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_files_parse_or_fail_with_a_position(text):
    try:
        parse_pomdp(text, source="m.POMDP")
    except PomdpFileError as error:
        message = str(error)
        assert message.startswith("m.POMDP:") and LOCATED.search(message), message
        assert "\n" not in message


@settings(max_examples=100, deadline=2000)
@given(st.text(alphabet=" \n\t:*#-+.0123456789abTORstuvwxyz", max_size=200))
def test_random_text_never_raises_anything_else(text):
    try:
        parse_pomdp(text)
    except PomdpFileError:
        pass
