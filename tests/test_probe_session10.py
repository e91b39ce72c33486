"""Regressions for the hostile-user probe of session 10: output to a full standard output, a
``.POMDP`` file cut short inside its header, and what a new user met on the CLI. Every bad input
is one clear line naming what is wrong and what was expected."""

from __future__ import annotations

import errno
import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from landmark_rl.cli import main
from landmark_rl.errors import PomdpFileError
from landmark_rl.io.reader import parse_pomdp, read_pomdp

CORPUS = Path(__file__).resolve().parents[1].parent / "shared" / "pomdp-corpus"


# ------------------------------------------------------------------- a full standard output
class _FullStream(io.StringIO):
    """A text stream whose every write fails as a full disk does."""

    def write(self, text: str) -> int:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@pytest.mark.parametrize(
    "argv",
    [
        ["domains", "--json"],
        ["domains"],
        ["landmarks", "zigzag", "--json"],
        ["generate", "--kind", "rooms_row", "--seed", "1"],
        ["--version"],
        ["run", "--help"],
    ],
)
def test_a_full_stdout_is_named_in_one_error_line(monkeypatch, capsys, argv):
    capsys.readouterr()
    stderr = io.StringIO()
    monkeypatch.setattr(sys, "stdout", _FullStream())
    monkeypatch.setattr(sys, "stderr", stderr)
    status = main(argv)
    lines = stderr.getvalue().splitlines()
    assert status == 1, lines
    assert lines == ["error: cannot write to standard output: No space left on device"]


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
@pytest.mark.parametrize("argv", [["domains", "--json"], ["--version"]])
def test_a_full_stdout_in_a_real_process_is_one_line(argv):
    with open("/dev/full", "w") as full:
        done = subprocess.run(
            [sys.executable, "-m", "landmark_rl", *argv],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
            check=False,
        )
    assert done.returncode == 1, done.stderr
    assert done.stderr.splitlines()[-1:] == [
        "error: cannot write to standard output: No space left on device"
    ], done.stderr
    assert "Traceback" not in done.stderr


def test_a_closed_pipe_on_stdout_is_still_quiet(monkeypatch, capsys):
    class _Gone(io.StringIO):
        def write(self, text: str) -> int:
            raise BrokenPipeError(errno.EPIPE, "Broken pipe")

    stderr = io.StringIO()
    monkeypatch.setattr(sys, "stdout", _Gone())
    monkeypatch.setattr(sys, "stderr", stderr)
    monkeypatch.setattr("landmark_rl.cli._silence_stdout", lambda: None)
    assert main(["domains", "--json"]) == 0
    assert stderr.getvalue() == ""


# -------------------------------------------------------- a .POMDP file cut short in its header
HEADER = "discount: 0.95\nvalues: reward\nstates: 3\nactions: 2\nobservations: 2\n"


@pytest.mark.parametrize(
    ("text", "where", "expected"),
    [
        (
            "discount: 0.95\nvalues: reward\nstates: 3\n",
            "f.POMDP:3:10:",
            "the file ends inside its header: expected 'actions:' next "
            "(also missing: 'observations:')",
        ),
        (
            "discount: 0.95\n",
            "f.POMDP:1:15:",
            "expected 'states:' next (also missing: 'actions:', 'observations:')",
        ),
        (HEADER.replace("discount: 0.95\n", ""), "f.POMDP:4:16:", "expected 'discount:' next"),
        (HEADER, "f.POMDP:5:16:", "ends after its header: expected 'T:' and 'O:' specifications"),
        ("", "f.POMDP:1:1:", "no statements: expected a .POMDP header"),
        ("# only a comment\n", "f.POMDP:1:17:", "no statements: expected a .POMDP header"),
    ],
)
def test_a_file_cut_short_in_its_header_says_where_and_what_comes_next(text, where, expected):
    with pytest.raises(PomdpFileError) as caught:
        parse_pomdp(text, source="f.POMDP")
    message = str(caught.value)
    assert message.startswith(where) and expected in message, message
    assert "the file has no 'discount:'" not in message and "\n" not in message


def test_a_count_followed_by_a_cut_keyword_points_at_the_keyword():
    # "states: 11\na" is a download cut inside "actions:": the fault is the "a", not the count.
    with pytest.raises(PomdpFileError) as caught:
        parse_pomdp("discount: 0.95\nstates: 11\na", source="f.POMDP")
    assert str(caught.value).startswith("f.POMDP:3:1: expected a statement"), caught.value
    assert "found 'a'" in str(caught.value)


@pytest.mark.skipif(not CORPUS.is_dir(), reason="needs ../shared/pomdp-corpus")
def test_a_corpus_file_truncated_in_its_header_never_blames_discount(tmp_path):
    text = (CORPUS / "4x3.95.POMDP").read_text()
    body = text.index("\nT:")
    for cut in range(text.index("discount:") + len("discount: 0.95"), body):
        try:
            parse_pomdp(text[:cut], source="cut.POMDP")
        except PomdpFileError as error:
            assert "expected" in str(error) and "no 'discount:'" not in str(error), (cut, error)
        else:
            pytest.fail(f"a file cut at byte {cut} was accepted")


def test_the_cli_names_the_truncated_file_and_line(tmp_path, capsys):
    path = tmp_path / "cut.POMDP"
    path.write_text("discount: 0.95\nvalues: reward\nstates: 3\n")
    assert main(["run", str(path), "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith(f"error: {path}:3:10: the file ends inside its header"), err
    assert "expected 'actions:' next" in err[-1]
    with pytest.raises(PomdpFileError, match="ends inside its header"):
        read_pomdp(path)


# ------------------------------------------------------------------------------- CLI papercuts
def _error(capsys, argv: list[str], status: int = 2) -> str:
    assert main(argv) == status
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert err and err[-1].startswith("error: ") and "Traceback" not in "\n".join(err), err
    return err[-1]


def test_run_refuses_an_evaluate_count_over_the_cap_before_learning(capsys, monkeypatch):
    import landmark_rl.cli.run as run_module

    def never(*args, **kwargs):
        raise AssertionError("learned before refusing --evaluate")

    monkeypatch.setattr(run_module, "learn", never)
    line = _error(capsys, ["run", "zigzag", "--episodes", "2", "--evaluate", "99999999999"])
    assert "--evaluate is 99999999999, more than the cap" in line


@pytest.mark.parametrize(
    ("flag", "value"), [("--episodes", "99999999999"), ("--max-steps", "99999999999")]
)
def test_evaluate_names_the_flag_over_its_cap(tmp_path, capsys, flag, value):
    saved = tmp_path / "r.npz"
    assert main(["run", "zigzag", "--episodes", "2", "--save", str(saved)]) == 0
    capsys.readouterr()
    assert f"{flag} is {value}, more than the cap" in _error(
        capsys, ["evaluate", str(saved), flag, value]
    )


def test_an_unknown_flag_after_a_command_points_at_that_commands_help(capsys):
    with pytest.raises(SystemExit) as caught:
        main(["domains", "--bogus"])
    assert caught.value.code == 2
    line = capsys.readouterr().err.strip()
    assert line == (
        "error: landmark-rl domains: unrecognized arguments: --bogus "
        "(see landmark-rl domains --help)"
    )


def test_generate_lists_every_kind_for_an_unknown_one(capsys):
    line = _error(capsys, ["generate", "--kind", "nosuch"])
    assert "room_lattice" in line and "rooms_row" in line


def test_generate_out_must_end_in_map(tmp_path, capsys):
    out = tmp_path / "layout.txt"
    line = _error(capsys, ["generate", "--kind", "rooms_row", "--out", str(out)])
    assert "expected a path ending in .map" in line and not out.exists()
    upper = tmp_path / "layout.MAP"
    assert main(["generate", "--kind", "rooms_row", "--out", str(upper)]) == 0
    assert main(["run", str(upper), "--episodes", "1"]) == 0


def test_export_refuses_a_map_path(tmp_path, capsys):
    out = tmp_path / "zigzag.map"
    line = _error(capsys, ["export", "zigzag", str(out)])
    assert "expected a path ending in .POMDP" in line and not out.exists()


def test_a_directory_as_target_says_so(tmp_path, capsys):
    line = _error(capsys, ["landmarks", str(tmp_path)])
    assert f"TARGET {tmp_path}: is a directory" in line


def test_a_map_under_another_suffix_says_how_it_was_read(tmp_path, capsys):
    notes = tmp_path / "layout.txt"
    assert main(["generate", "--kind", "rooms_row"]) == 0
    notes.write_text(capsys.readouterr().out)
    line = _error(capsys, ["run", str(notes), "--episodes", "1"])
    assert line.startswith(f"error: {notes}:1:1:") and "a map file must end in .map" in line


# ------------------------------------------------------------------------- map and file text
GRID = "#######\n#S..#G#\n#...D.#\n#######\n"


def test_a_byte_order_mark_is_ignored_in_maps_and_pomdp_files(tmp_path):
    from landmark_rl.domains import load_map

    plain = tmp_path / "plain.map"
    plain.write_text("map:\n" + GRID)
    marked = tmp_path / "marked.map"
    marked.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    assert load_map(marked).n_states == load_map(plain).n_states
    text = (Path(__file__).resolve().parents[1] / "examples" / "two_rooms.POMDP").read_text()
    assert parse_pomdp("\ufeff" + text).n_states == parse_pomdp(text).n_states


def test_empty_lines_after_map_are_skipped():
    from landmark_rl.domains.mapfile import parse_map

    assert parse_map("map:\n\n\n" + GRID + "\n\n").shape == parse_map("map:\n" + GRID).shape


@pytest.mark.parametrize(
    ("inserted", "message"),
    [
        ("", ":3:1: an empty line inside the grid"),
        ("; note", ":3:1: a ';' comment inside the grid"),
    ],
)
def test_a_blank_or_comment_line_inside_the_grid_is_named(inserted, message):
    from landmark_rl.domains.mapfile import MapError, parse_map

    rows = GRID.splitlines()
    text = "map:\n" + "\n".join([*rows[:1], inserted, *rows[1:]]) + "\n"
    with pytest.raises(MapError) as caught:
        parse_map(text, source="m.map")
    assert str(caught.value).startswith("m.map" + message), caught.value


def test_trailing_spaces_on_the_border_are_named():
    from landmark_rl.domains.mapfile import MapError, parse_map

    text = "map:\n" + "".join(row + " \n" for row in GRID.splitlines())
    with pytest.raises(MapError, match="a trailing space is a free cell"):
        parse_map(text, source="m.map")


# --------------------------------------------------------------------------------- Python API
EXAMPLE_MAP = Path(__file__).resolve().parents[1] / "examples" / "two_rooms.map"


def test_learn_takes_a_pathlib_path():
    import landmark_rl as lrl

    by_path = lrl.learn(EXAMPLE_MAP, algorithm="sarsa_lambda", episodes=3, seed=0)
    by_text = lrl.learn(str(EXAMPLE_MAP), algorithm="sarsa_lambda", episodes=3, seed=0)
    assert by_path.domain == by_text.domain == "two_rooms"
    assert by_path.steps.tolist() == by_text.steps.tolist()


def test_a_result_learned_on_a_file_evaluates_after_save_and_load(tmp_path, monkeypatch):
    import landmark_rl as lrl

    result = lrl.learn(str(EXAMPLE_MAP), algorithm="sarsa_lambda", episodes=20, seed=0)
    assert result.target == str(EXAMPLE_MAP.resolve())
    saved = result.save(tmp_path / "r.npz")
    monkeypatch.chdir(tmp_path)  # found from any working directory
    greedy = lrl.load_result(saved).evaluate(episodes=2, seed=0)
    assert greedy.mean_steps == result.evaluate(episodes=2, seed=0).mean_steps


def test_a_result_of_a_model_object_says_to_give_the_target(tmp_path):
    import landmark_rl as lrl
    from landmark_rl.errors import LandmarkRLError

    model = lrl.domains.load_map(EXAMPLE_MAP)
    saved = lrl.learn(model, algorithm="sarsa_lambda", episodes=3).save(tmp_path / "m.npz")
    with pytest.raises(LandmarkRLError, match=r"give the target to evaluate on"):
        lrl.load_result(saved).evaluate(episodes=1)
    assert lrl.load_result(saved, target=model).evaluate(episodes=1).episodes == 1


def test_an_empty_curve_csv_says_it_is_empty(tmp_path, capsys):
    empty = tmp_path / "curve.csv"
    empty.write_text("")
    line = _error(capsys, ["compare", str(empty)])
    assert line.endswith("got an empty file") and "None" not in line


def test_a_bad_slurm_option_is_refused_before_the_sweep_is_announced(tmp_path, capsys):
    spec = tmp_path / "tiny.toml"
    spec.write_text(
        'name = "tiny"\nroot_seed = 3\nruns = 1\ndomains = ["zigzag"]\n'
        'algorithms = ["sarsa_lambda"]\n[episodes]\nzigzag = 3\n'
    )
    argv = ["reproduce", "--spec", str(spec), "--out", str(tmp_path / "out")]
    assert main([*argv, "--backend", "slurm", "--slurm-option", "nokey"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: --slurm-option: expected KEY=VALUE, got 'nokey'"], err
    assert not (tmp_path / "out").exists()


def test_show_refuses_identify_episodes_over_the_cap_before_printing_the_map(capsys):
    argv = ["show", "zigzag", "--identify", "mdd", "--episodes", "99999999999"]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.strip() == "error: --episodes is 99999999999, more than the cap 10000000"


def test_compare_json_is_standard_json_for_a_single_run(tmp_path, capsys):
    import json

    curve = tmp_path / "curve.csv"
    curve.write_text("episode,steps,return,success,epsilon\n0,5,0.0,1,0.5\n1,4,0.0,1,0.0\n")

    def refuse(constant: str) -> None:
        raise AssertionError(f"non-standard JSON constant {constant}")

    assert main(["compare", str(curve), "--json", "--out", str(tmp_path / "c")]) == 0
    printed = json.loads(capsys.readouterr().out, parse_constant=refuse)
    written = json.loads((tmp_path / "c" / "compare.json").read_text(), parse_constant=refuse)
    assert printed == written and printed["entries"]


def test_the_package_has_a_version_and_a_clean_namespace():
    import importlib.metadata

    import landmark_rl as lrl

    assert lrl.__version__ == importlib.metadata.version("landmark-rl")
    assert "importlib" not in dir(lrl) and "__version__" in dir(lrl)


def test_classic_mac_line_ends_are_named_in_maps_and_pomdp_files():
    from landmark_rl.domains.mapfile import MapError, parse_map

    with pytest.raises(MapError, match=r"^m\.map:1:1: the lines end in '\\r' only"):
        parse_map(("map:\n" + GRID).replace("\n", "\r"), source="m.map")
    text = (Path(__file__).resolve().parents[1] / "examples" / "two_rooms.POMDP").read_text()
    with pytest.raises(PomdpFileError, match=r"^p\.POMDP:1:1: the lines end in '\\r' only"):
        parse_pomdp(text.replace("\n", "\r"), source="p.POMDP")
    assert parse_pomdp(text.replace("\n", "\r\n")).n_states == parse_pomdp(text).n_states


def test_episode_end_flags_take_state_names_holding_commas(capsys):
    pomdp = str(Path(__file__).resolve().parents[1] / "examples" / "two_rooms.POMDP")
    import json

    assert main(["landmarks", pomdp, "--terminal-states", "(1,1),3 (4,11)", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    assert listing["terminal_states"] == ["(1,1)", "(1,4)", "(4,11)"]
    assert "unknown state '(4'" in _error(capsys, ["landmarks", pomdp, "--terminal-states", "(4"])


def test_an_unknown_observation_name_suggests_the_close_one(capsys):
    argv = ["run", "zigzag", "--episodes", "1", "--landmarks", "n1 ef s1 wc"]
    line = _error(capsys, argv)
    assert "index 0..39" in line and "did you mean 'N1 Ef S1 Wc'?" in line


def test_run_with_a_plugin_name_says_plugins_run_from_specs(capsys):
    line = _error(capsys, ["run", "zigzag", "--episodes", "1", "--algorithm", "json:loads"])
    assert "a plug-in (module:function) runs from a spec's 'algorithms'" in line
    assert "expected one of sarsa_lambda" in line


def test_a_landmark_mask_of_the_wrong_length_says_so():
    import numpy as np

    import landmark_rl as lrl
    from landmark_rl.errors import LandmarkRLError

    with pytest.raises(LandmarkRLError, match=r"bool mask needs one entry per observation"):
        lrl.learn("zigzag", episodes=1, landmarks=np.zeros(3, dtype=bool))


def test_read_pomdp_with_a_tolerance_that_is_no_number_is_one_error():
    text = (Path(__file__).resolve().parents[1] / "examples" / "two_rooms.POMDP").read_text()
    with pytest.raises(PomdpFileError, match=r"tolerance 'x' must be a number in \[0, 1\)"):
        parse_pomdp(text, source="p.POMDP", tolerance="x")


@pytest.mark.parametrize(
    ("keywords", "message"),
    [
        ({"target": 5}, "target must be a TARGET string"),
        ({"target": "MODEL"}, "a model goes in model="),
        ({"model": "zigzag"}, "model must be a FinitePOMDP, got str"),
        ({"target_options": {"foo": 1}}, "unknown target_options key 'foo'"),
    ],
)
def test_save_refuses_arguments_it_cannot_record(tmp_path, keywords, message):
    import landmark_rl as lrl
    from landmark_rl.errors import LandmarkRLError

    result = lrl.learn("zigzag", algorithm="sarsa_lambda", episodes=1)
    if keywords.get("target") == "MODEL":
        keywords = {"target": lrl.domains.load_domain("zigzag")}
    with pytest.raises(LandmarkRLError, match=message):
        result.save(tmp_path / "r.npz", **keywords)
    assert not (tmp_path / "r.npz").exists()


def test_the_discovery_api_refuses_a_model_name_and_a_positional_success():
    import numpy as np

    from landmark_rl.discovery import make_identifier
    from landmark_rl.domains import load_domain
    from landmark_rl.errors import LandmarkRLError

    with pytest.raises(LandmarkRLError, match=r"model: expected a FinitePOMDP .*got str"):
        make_identifier("mdd", "zigzag")
    identifier = make_identifier("ddcf", load_domain("zigzag"))
    with pytest.raises(LandmarkRLError, match=r"actions: expected a 1-D int array.*by keyword"):
        identifier.observe_episode(np.array([1, 2, 3]), True)
    assert identifier.observe_episode(np.array([1, 2, 3]), np.array([0, 1]), success=True).size == 0


def test_a_body_cut_without_its_final_newline_is_called_cut_short():
    text = HEADER + "T: * identity\nO: 0 uniform\nO: 1 uniform"
    assert parse_pomdp(text + "\n").n_states == 3  # complete: no question asked
    cut = HEADER + "T: * identity\nO: 0 uniform\nO: 1 : 0 : 0 1.0"
    with pytest.raises(
        PomdpFileError, match=r"never specified .*; the file ends without a newline"
    ):
        parse_pomdp(cut, source="f.POMDP")
    with pytest.raises(PomdpFileError, match="never specified") as caught:
        parse_pomdp(cut + "\n", source="f.POMDP")
    assert "without a newline" not in str(caught.value)


def test_a_map_cut_inside_its_last_row_is_called_cut_short():
    from landmark_rl.domains.mapfile import MapError, parse_map

    text = "map:\n" + GRID
    with pytest.raises(MapError, match=r":5:4: row has 3 characters.*without a newline: cut short"):
        parse_map(text[: len(text) - 5], source="m.map")
    ragged = text.replace("#...D.#", "#...D#")
    with pytest.raises(MapError, match="row has 6 characters") as caught:
        parse_map(ragged, source="m.map")
    assert "cut short" not in str(caught.value)


@pytest.mark.parametrize("given", ["mycurve.csv", "mycurve.PNG", "mycurve"])
def test_curve_out_with_a_file_suffix_is_the_prefix(tmp_path, capsys, given):
    assert main(["run", "zigzag", "--episodes", "2", "--curve-out", str(tmp_path / given)]) == 0
    capsys.readouterr()
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "mycurve.csv",
        "mycurve.png",
        "mycurve.svg",
    ]


def test_a_folder_in_the_way_of_the_name_link_is_warned_about(tmp_path, capsys):
    spec = tmp_path / "tiny.toml"
    spec.write_text(
        'name = "tiny"\nroot_seed = 3\nruns = 1\ndomains = ["zigzag"]\n'
        'algorithms = ["sarsa_lambda"]\n[episodes]\nzigzag = 3\n'
    )
    out = tmp_path / "out"
    (out / "tiny").mkdir(parents=True)
    argv = ["reproduce", "--spec", str(spec), "--out", str(out), "--workers", "1"]
    assert main([*argv, "--no-report", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert f"warning: {out / 'tiny'} is not a link" in err, err
    assert (out / "tiny").is_dir() and not (out / "tiny").is_symlink()


def test_target_help_names_every_target_form_run_takes(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for form in ("minigrid:<env-id>", "gym:<id>", "generate:<kind>", ".map", ".POMDP"):
        assert form in text, form
    assert main(["landmarks", "generate:rooms_row?seed=2", "--json"]) == 0


@pytest.mark.parametrize("flag", ["--terminal-states", "--goal-states"])
@pytest.mark.parametrize("value", ["", ",", " , "])
def test_an_empty_state_list_is_refused_not_read_as_no_states(capsys, flag, value):
    # An empty list would silently override the file's own terminal states; the Python API's
    # terminal_states=[] keeps that meaning on purpose, the command line refuses it.
    with pytest.raises(SystemExit) as exit_info:
        main(["run", "examples/two_rooms.POMDP", flag, value, "--episodes", "1"])
    assert exit_info.value.code == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert flag in err[-1] and "no state" in err[-1] and "Traceback" not in "\n".join(err), err


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_save_to_a_place_no_file_can_be_created_is_refused_before_learning(
    capsys, monkeypatch, tmp_path
):
    import landmark_rl.cli.run as run_module

    def never(*args, **kwargs):
        raise AssertionError("learned before the --save path was checked")

    monkeypatch.setattr(run_module, "learn_once", never)
    # /proc refuses new files even to root, where a read-only folder would not.
    line = _error(capsys, ["run", "zigzag", "--save", "/proc/r.npz", "--episodes", "1"])
    assert line.startswith("error: --save /proc/r.npz: cannot write in /proc"), line
    # A writable place passes the check and leaves nothing behind.
    monkeypatch.undo()
    argv = ["run", "zigzag", "--episodes", "1", "--max-steps", "50"]
    assert main([*argv, "--save", str(tmp_path / "a/b/r.npz")]) == 0
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a", "b", "r.npz"]


def test_a_claim_on_every_domain_says_which_of_the_papers_domains_ran():
    import json

    from landmark_rl.report.render import render_markdown

    root = Path(__file__).resolve().parents[1] / "docs" / "results"
    content = json.loads((root / "report.json").read_text())
    # All five ran: the committed report renders as it is, with no scope note.
    assert render_markdown(content) == (root / "report.md").read_text()
    content["spec"]["domains"] = ["zigzag"]
    rows = [line for line in render_markdown(content).splitlines() if line.startswith("| ")]
    every = [r for r in rows if r.startswith("| SarsaLandmark beats Sarsa(λ) on every domain.")]
    assert every and "(on zigzag only: 4 of the paper's 5 domains not run)" in every[0], every
    # A claim with its own list of domains (zigzag, virtual_office) gets no such note.
    own = [r for r in rows if r.startswith("| DDCF ≤ MDD in steps on zigzag and virtual_office.")]
    assert own and "only:" not in own[0], own
