"""Regressions for the hostile-user probe of session 6 (docs/history.md#hostile-user-probe, F2 F3
F5 F6 F9 F12): every bad input gives one clear line, and no command does work it is going to
refuse."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from landmark_rl.domains import load_domain
from landmark_rl.model import FinitePOMDP, ModelError

# A 4-state chain with 2 actions: both move one state right, state 3 is the goal.
_A = np.array([0, 0, 0, 0, 1, 1, 1, 1])
_S = np.array([0, 1, 2, 3, 0, 1, 2, 3])
_S2 = np.array([1, 2, 3, 3, 1, 2, 3, 3])
_P = np.ones(8)
_OBS = (_A, _S, np.zeros(8, dtype=np.int64), _P)
_FIELDS = dict(start=[1.0, 0.0, 0.0, 0.0], terminal=[False, False, False, True])


def _build(n=(4, 2, 3), transitions=(_A, _S, _S2, _P), **changes):
    fields = {**_FIELDS, "observations": _OBS, **changes}
    return FinitePOMDP.from_triples(*n, transitions=transitions, **fields)


def _one_line(error: pytest.ExceptionInfo) -> str:
    text = str(error.value)
    assert "\n" not in text
    return text


# --------------------------------------------------------------------------------------- F3
@pytest.mark.parametrize(
    ("n", "match"),
    [
        ((4.5, 2, 3), r"n_states must be an integer >= 1, got 4\.5"),
        (("4", 2, 3), r"n_states must be an integer >= 1, got '4'"),
        ((-1, 2, 3), r"n_states must be an integer >= 1, got -1"),
        ((0, 2, 3), r"n_states must be an integer >= 1, got 0"),
        ((True, 2, 3), r"n_states must be an integer >= 1, got True"),
        ((4, 2.5, 3), r"n_actions must be an integer >= 1, got 2\.5"),
        ((4, 2, None), r"n_observations must be an integer >= 1, got None"),
    ],
)
def test_from_triples_refuses_sizes_that_are_not_integers(n, match):
    with pytest.raises(ModelError, match=match) as caught:
        _build(n)
    _one_line(caught)


def test_from_triples_takes_integral_floats_and_gives_the_same_model():
    floats = _build((4.0, np.float64(2), 3), transitions=(_A * 1.0, _S * 1.0, _S2 * 1.0, _P))
    assert floats.fingerprint == _build().fingerprint


@pytest.mark.parametrize(
    ("transitions", "match"),
    [
        ((_A, _S, _S2 + 0.9, _P), r"transitions: s2 index 1\.9 is not an integer"),
        ((_A, _S, _S2 + np.nan, _P), r"transitions: s2 index nan is not an integer"),
        ((_A, _S, _S2 * 1e30, _P), r"transitions: index 1e\+30 on axis 2 is outside 0\.\.3"),
        ((_A, _S.astype(str), _S2, _P), r"transitions: s must hold integer indices, got dtype <U"),
        ((_A, ["x"] * 8, _S2, _P), r"transitions: s must hold integer indices"),
        ((_A, _S.astype(object), _S2, _P), r"s must hold integer indices, got dtype object"),
        ((_A, _S, _S2, _P + 0j), r"transitions: p must hold real numbers, got dtype complex128"),
        ((_A, _S, _S2, _P.astype(str)), r"transitions: p must hold real numbers"),
        (tuple(x.reshape(2, 4) for x in (_A, _S, _S2, _P)), r"a must be a 1-D array, got shape"),
        ((_A, [[0], [1, 2]] * 4, _S2, _P), r"transitions: s is not a 1-D array of numbers"),
        (None, r"transitions: expected a tuple of 4 1-D arrays \(a, s, s2, p\), got NoneType"),
        ((_A, _S, _S2), r"transitions: expected 4 arrays \(a, s, s2, p\), got 3"),
    ],
)  # fmt: skip
def test_from_triples_refuses_malformed_coordinate_arrays_with_one_line(transitions, match):
    with pytest.raises(ModelError, match=match) as caught:
        _build(transitions=transitions)
    _one_line(caught)


def test_from_triples_refuses_malformed_observation_and_reward_arrays():
    with pytest.raises(ModelError, match=r"observations: o index 0\.5 is not an integer"):
        _build(observations=(_A, _S, np.full(8, 0.5), _P))
    with pytest.raises(ModelError, match=r"rewards: r must hold real numbers, got dtype complex"):
        _build(rewards=(_A, _S, _S2, _P * 1j))


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("terminal", [0, 0, 0, 5], r"terminal must hold booleans \(or 0/1\), got 5 at index 3"),
        ("terminal", ["", "", "", "x"], r"terminal must hold booleans \(or 0/1\), got dtype <U1"),
        ("goal", [0, 0, 0, 0.5], r"goal must hold booleans \(or 0/1\), got 0\.5 at index 3"),
        ("start", ["1", "0", "0", "0"], r"start must hold real numbers, got dtype <U1"),
        ("start", [1 + 0j, 0, 0, 0], r"start must hold real numbers, got dtype complex128"),
    ],
)
def test_model_refuses_flags_and_start_of_the_wrong_kind(field, value, match):
    with pytest.raises(ModelError, match=match) as caught:
        _build(**{field: value})
    _one_line(caught)


def test_terminal_as_zeros_and_ones_is_the_bool_model():
    assert _build(terminal=[0, 0, 0, 1]).fingerprint == _build().fingerprint


# --------------------------------------------------------------------------------------- F2
def _corridor_map(cells: int) -> str:
    return f"name: long\nmap:\n{'#' * (cells + 2)}\n#{'.' * (cells - 1)}G#\n{'#' * (cells + 2)}\n"


def _one_error_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("error:"), err
    return lines[0]


def test_export_refuses_a_model_the_reader_cannot_read_back_before_writing(tmp_path, capsys):
    from landmark_rl.cli import main
    from landmark_rl.io import reader

    # 2100 states × 4 actions: T needs 4 · 2100² > 2²⁴ entries, the reader's dense cap.
    source = tmp_path / "long.map"
    source.write_text(_corridor_map(2100))
    out = tmp_path / "long.POMDP"
    assert main(["export", str(source), str(out)]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert f"MAX_DENSE_ENTRIES={reader.MAX_DENSE_ENTRIES}" in line
    assert "not written" in line
    assert not out.exists() and list(tmp_path.iterdir()) == [source]


def test_write_pomdp_checks_every_reader_cap_and_can_write_for_other_tools(tmp_path, monkeypatch):
    from landmark_rl.domains import load_domain
    from landmark_rl.errors import LandmarkRLError
    from landmark_rl.io import read_pomdp, reader, write_pomdp

    model = load_domain("four_rooms")
    path = tmp_path / "m.POMDP"
    monkeypatch.setattr(reader, "MAX_FILE_BYTES", 1000)
    with pytest.raises(LandmarkRLError, match=r"more than the reader's cap MAX_FILE_BYTES=1000"):
        write_pomdp(model, path)
    assert not path.exists()
    monkeypatch.setattr(reader, "MAX_COUNT", 100)
    with pytest.raises(LandmarkRLError, match=r"404 states, more than the reader's cap MAX_COUNT"):
        write_pomdp(model, path)
    assert not path.exists()
    write_pomdp(model, path, readable=False)  # for other tools: written all the same
    monkeypatch.undo()
    assert read_pomdp(path).fingerprint == model.fingerprint


# --------------------------------------------------------------------------------------- F5
@pytest.mark.parametrize("extra", [[], ["--identify", "ddcf", "--episodes", "3"]])
def test_show_refuses_a_model_past_the_figure_cap_before_any_output(
    extra, tmp_path, capsys, monkeypatch
):
    from landmark_rl import agents, figures
    from landmark_rl.cli import main

    def no_run(*args, **kwargs):
        raise AssertionError("--identify ran although the figures were going to be refused")

    monkeypatch.setattr(figures, "MAX_FIGURE_STATES", 50)
    monkeypatch.setattr(agents, "learn", no_run)
    out = tmp_path / "figs"
    assert main(["show", "four_rooms", "--out", str(out), *extra]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # not the map first
    line = _one_error_line(captured.err)
    assert "more than the figures draw (MAX_FIGURE_STATES=50)" in line
    assert not out.exists()


def test_show_without_out_does_not_print_the_map_of_a_model_past_the_cap(capsys, monkeypatch):
    from landmark_rl import figures
    from landmark_rl.cli import main

    monkeypatch.setattr(figures, "MAX_FIGURE_STATES", 50)
    assert main(["show", "four_rooms"]) == 0
    out = capsys.readouterr().out
    assert "map not printed" in out and "MAX_FIGURE_STATES=50" in out
    assert figures.text_map(load_domain("four_rooms")) not in out


# --------------------------------------------------------------------------------------- F6
@pytest.mark.parametrize(
    ("rooms", "size", "match"),
    [
        (204, 9, r"--rooms 204 with --room-size 9 gives 3453720 states, more than the cap "
         r"MAX_MAP_STATES=2097152; at most 158 rooms fit with --room-size 9"),
        (159, 9, r"gives 2098005 states, .* at most 158 rooms fit"),
        (204, 15, r"gives 3265x3265 cells, more than the cap MAX_MAP_CELLS=4194304; at most 96"),
    ],
)  # fmt: skip
def test_generate_bounds_rooms_by_the_state_cap_in_its_own_terms(rooms, size, match, capsys):
    from landmark_rl.cli import main

    argv = ["generate", "--kind", "room_lattice", "--rooms", str(rooms), "--room-size", str(size)]
    assert main(argv) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert re.search(match, line), line
    assert "<room_lattice>" not in line


def test_the_largest_room_lattice_allowed_is_at_the_caps_and_one_more_is_not():
    from landmark_rl.domains.generator import (
        max_room_lattice_rooms,
        room_lattice_excess,
        room_lattice_states,
    )
    from landmark_rl.domains.mapfile import MAX_MAP_STATES

    for size in (3, 9, 15):
        most = max_room_lattice_rooms(size)
        assert room_lattice_excess(most, size) is None
        assert most == 204 or room_lattice_excess(most + 1, size) is not None
    assert room_lattice_states(100, 9) == 829_800  # the documented size of --rooms 100
    assert room_lattice_states(158, 9) <= MAX_MAP_STATES < room_lattice_states(159, 9)


def test_generate_help_shows_the_defaults(capsys):
    from landmark_rl.cli import main

    with pytest.raises(SystemExit):
        main(["generate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "default: 10, 8280 states" in text and "(default: 9)" in text


# --------------------------------------------------------------------------------------- F12
@pytest.mark.parametrize(
    "argv",
    [
        ["generate", "--kind", "room_lattice", "--rooms", "2", "--out", "{dir}/x.map"],
        ["export", "zigzag", "{dir}/x.POMDP"],
    ],
)
def test_outputs_create_missing_directories_and_a_file_in_the_way_is_one_line(
    argv, tmp_path, capsys
):
    from landmark_rl.cli import main

    made = tmp_path / "new" / "deeper"
    assert main([a.format(dir=made) for a in argv]) == 0
    assert len(list(made.iterdir())) == 1
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    capsys.readouterr()
    # Checked with the options, before any work: bad input (exit 2), naming the flag.
    argv = [a.format(dir=blocker / "sub") for a in argv]
    assert main(argv) == 2
    line = _one_error_line(capsys.readouterr().err)
    flag = "--out" if argv[0] == "generate" else "PATH"
    assert line == f"error: {flag} {argv[-1]}: {blocker} is a regular file; expected a directory"


# --------------------------------------------------------------------------------------- F9
def test_a_deprecated_spec_key_is_one_warning_line_on_stderr(tmp_path, capsys, monkeypatch):
    from landmark_rl.cli import main

    spec = tmp_path / "old_decay.toml"
    spec.write_text(
        'name = "old_decay"\nroot_seed = 1\nruns = 1\ndomains = ["zigzag"]\n'
        'algorithms = ["sarsa_lambda"]\n[episodes]\nzigzag = 2\n[discovery]\ndecay = 0.8\n'
    )
    monkeypatch.chdir(tmp_path)
    argv = ["reproduce", "--spec", str(spec), "--out", str(tmp_path / "out"), "--no-progress"]
    assert main([*argv, "--no-cpu-pass"]) == 0
    err = capsys.readouterr().err
    warned = [line for line in err.splitlines() if line.startswith("warning:")]
    assert warned == [
        f"warning: {spec}: [discovery] 'decay' is deprecated, use 'rho_decay' (same meaning)"
    ], err
    assert "spec.py" not in err and "_renamed_keys" not in err


def test_replace_with_the_old_decay_name_changes_rho_decay():
    from landmark_rl.discovery.params import DiscoveryParams
    from landmark_rl.errors import LandmarkRLError

    params = DiscoveryParams.preset("improved")
    with pytest.warns(FutureWarning, match="'decay' is deprecated") as caught:
        changed = dataclasses.replace(params, decay=0.3)
    assert changed.rho_decay == 0.3 and params.rho_decay != 0.3
    assert caught[0].filename == __file__  # pointed at the caller, not at dataclasses.py
    assert changed == dataclasses.replace(params, rho_decay=0.3)
    with pytest.warns(FutureWarning), pytest.raises(LandmarkRLError, match="not also decay"):
        dataclasses.replace(params, decay=0.3, rho_decay=0.5)
    with pytest.warns(FutureWarning), pytest.raises(LandmarkRLError, match="not also decay"):
        DiscoveryParams(decay=0.3, rho_decay=0.5)
