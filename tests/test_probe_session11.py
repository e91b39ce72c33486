"""Regressions for the leftovers of session 10's hostile-user probe and session 11's probe: spec
errors name ``file:line:col``, ``show --card`` prints plain text, and every output flag creates its
missing folders. Every bad input is one ``error:`` line naming where and what was expected."""

from __future__ import annotations

import re

import pytest

from landmark_rl.cli import main
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments import spec_text
from landmark_rl.experiments.spec import load_spec, parse_spec, spec_from_mapping

SPEC = """\
name = "t"
root_seed = 3
runs = 1
domains = ["zigzag", "four_rooms"]
algorithms = ["sarsa_lambda"]

[episodes]
zigzag = 5
four_rooms = 5

[learning]
alpha = 0.1
"""


def _line_of(text: str, fragment: str) -> int:
    """1-based line of the first occurrence of ``fragment`` in ``text``."""
    return text[: text.index(fragment)].count("\n") + 1


def _error(text: str) -> str:
    with pytest.raises(LandmarkRLError) as info:
        parse_spec(text, "t.toml")
    message = str(info.value)
    assert "\n" not in message
    return message


# ------------------------------------------------------------------ spec errors name the line
@pytest.mark.parametrize(
    ("old", "new", "fragment", "expected"),
    [
        ("runs = 1", "runs = 1\nrunz = 1", "runz", "unknown key 'runz' in top level; allowed:"),
        ("alpha = 0.1", "alpah = 0.1", "alpah", "unknown key 'alpah' in [learning]; allowed:"),
        ("alpha = 0.1", "alpha = 2.0", "alpha = 2.0", "[learning] alpha must lie in (0, 1]"),
        ("alpha = 0.1", 'alpha = "x"', "alpha = ", "[learning] 'alpha' must be a number"),
        ("zigzag = 5", "zigzag = 0", "zigzag = 0", "[episodes] 'zigzag' must be an integer >= 1"),
        ("four_rooms = 5", "four_rooms = 5\nelevator = 5", "elevator =", "unknown key"),
        ('"four_rooms"]', '"four_rooms", "nosuch"]', '"nosuch"', "'domains' has unknown name"),
        ('["sarsa_lambda"]', '["sarsa"]', '"sarsa"', "'algorithms' has unknown name 'sarsa'"),
        ("runs = 1", 'runs = 1\nseeding = "crn"', "seeding", "'seeding' must be one of"),
        ("runs = 1", "runs = 0", "runs = 0", "'runs' must be an integer >= 1, got 0"),
        ("[learning]", "[learning]\nepisodes = 4", "episodes = 4", "is not allowed here"),
        ("runs = 1", "runs = 1\nentry_runs = { qmdp = 2 }", "qmdp", "'entry_runs' names 'qmdp'"),
        ("[learning]", "[sweep]\nlam = 3\n[learning]", "lam = 3", "[sweep] lam must be a non"),
    ],
)
def test_a_bad_value_or_unknown_key_names_its_line_and_column(old, new, fragment, expected):
    text = SPEC.replace(old, new, 1)
    message = _error(text)
    line = _line_of(text, fragment)
    column = text.splitlines()[line - 1].index(fragment) + 1
    assert message.startswith(f"t.toml:{line}:{column}: "), message
    assert expected in message


def test_an_item_of_a_multi_line_list_gets_its_own_line():
    multi_line = 'domains = [\n  "zigzag",\n  "zigzog",\n]'
    text = SPEC.replace('domains = ["zigzag", "four_rooms"]', multi_line)
    assert _error(text).startswith(f"t.toml:{_line_of(text, 'zigzog')}:3: 'domains' has unknown")


def test_keys_written_dotted_quoted_or_in_an_inline_table_are_found():
    without = SPEC.replace("[learning]\nalpha = 0.1\n", "")
    dotted = without.replace("\n\n", "\nlearning.alpha = 3\n\n", 1)
    assert _error(dotted).startswith(f"t.toml:{_line_of(dotted, 'learning.alpha')}:1: [learning]")
    quoted = SPEC.replace("alpha = 0.1", '"alpha" = 3')
    line = _line_of(quoted, '"alpha"')
    assert _error(quoted).startswith(f"t.toml:{line}:1: [learning]")
    inline = SPEC.replace("[learning]\nalpha = 0.1\n", "").replace(
        "\n\n", "\nlearning = { gamma = 0.9, alpha = 3 }\n\n", 1
    )
    line = _line_of(inline, "learning = {")
    column = inline.splitlines()[line - 1].index("alpha") + 1
    assert _error(inline).startswith(f"t.toml:{line}:{column}: [learning] alpha must lie")


def test_a_key_inside_a_multi_line_string_is_not_taken_for_the_key():
    text = 'description = """\nrunz = 1\n"""\n' + SPEC + "runz = 1\n"
    assert _error(text).startswith(f"t.toml:{text.count(chr(10))}:1: unknown key 'runz'")


@pytest.mark.parametrize(
    ("old", "new", "where", "expected"),
    [
        ("alpha = 0.1", "alpha = tru", (12, 9), "invalid TOML: Invalid value; expected a value:"),
        ("alpha = 0.1", 'alpha = "x', (12, 11), "expected the string's closing quote"),
        ("runs = 1", "runs = 1\nruns = 2", (4, 9), "Cannot overwrite a value; a key is given"),
        ("[learning]", "[learning", (11, 10), "Expected ']' at the end of a table declaration"),
        ("alpha = 0.1", "alpha = [0.1", (12, 13), "Unclosed array at the end of the file;"),
    ],
)
def test_a_toml_syntax_error_names_line_column_and_what_was_expected(old, new, where, expected):
    message = _error(SPEC.replace(old, new, 1))
    assert message.startswith(f"t.toml:{where[0]}:{where[1]}: invalid TOML: "), message
    assert expected in message
    assert "(at line" not in message and "(at end of document)" not in message


def test_the_cli_prints_the_spec_line_in_one_error_line(tmp_path, capsys):
    path = tmp_path / "t.toml"
    path.write_text(SPEC.replace("runs = 1", "runs = 1\nrunz = 1", 1), encoding="utf-8")
    assert main(["reproduce", "--spec", str(path), "--out", str(tmp_path / "out")]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {path}:4:1: unknown key 'runz'")
    assert not (tmp_path / "out").exists()


def test_a_mapping_without_text_and_an_unlocated_key_keep_the_file_prefix(tmp_path):
    with pytest.raises(LandmarkRLError, match=r"^m\.toml: unknown key 'runz' in top level"):
        spec_from_mapping({"runz": 1}, "m.toml")
    path = tmp_path / "t.toml"
    path.write_text(SPEC.replace('algorithms = ["sarsa_lambda"]\n', ""), encoding="utf-8")
    with pytest.raises(LandmarkRLError, match=rf"^{re.escape(str(path))}: missing key 'algo"):
        load_spec(path)


def test_locate_returns_none_for_a_key_the_text_never_wrote():
    assert spec_text.locate(SPEC, ("discovery", "theta")) is None
    assert spec_text.locate(SPEC, ("learning", "gamma")) == (_line_of(SPEC, "[learning]"), 1)
    # A dotted key under [episodes] writes the path (episodes, learning), not the header.
    text = SPEC.replace("zigzag = 5", "zigzag = 5\nlearning.alpha = 3")
    assert spec_text.locate(text, ("episodes", "learning")) == (_line_of(text, "learning."), 1)


# ------------------------------------------------------------------ show --card is plain text
@pytest.mark.parametrize("domain", ["zigzag", "elevator_escape", "four_rooms"])
def test_show_card_prints_headings_and_literals_without_markup(capsys, domain):
    from landmark_rl.domains import load_domain

    card = load_domain(domain).card
    assert "## Description" in card and "``" in card  # the docstring keeps its markup
    assert main(["show", domain, "--card"]) == 0
    out = capsys.readouterr().out
    shown = out[out.index(card.splitlines()[0]) :]  # the card, after the map
    for heading in ("DESCRIPTION", "ACTION SPACE", "OBSERVATION SPACE", "REWARDS"):
        assert f"\n{heading}\n" in shown
    assert "## " not in shown and "``" not in shown and "::\n" not in shown
    assert not re.search(r":[a-z]+:`", shown)
    assert "Discrete(4)" in shown or "Discrete(5)" in shown


def test_show_card_keeps_a_literal_block_as_written(capsys):
    from landmark_rl.domains import load_domain

    card = load_domain("elevator_escape").card
    block = [line for line in card.splitlines() if line.startswith("    #")]
    assert len(block) == 13  # the room drawn in the docstring, outer wall included
    assert main(["show", "elevator_escape", "--card"]) == 0
    out = capsys.readouterr().out
    assert "\n".join(block) in out
    assert "the light switch L at (5, 9):\n" in out


def test_card_text_renders_rest_headings_roles_and_emphasis():
    from landmark_rl.cli.show import card_text

    card = (
        "name — summary.\n\nObservation Space\n-----------------\n\n"
        "See :func:`~landmark_rl.domains.load_map`, :class:`FinitePOMDP`, "
        ":ref:`the rules <grid-maps>` and `cells`; **bold**, *emph*, 2*3*4.\n\n"
        "* a bullet stays\n\nA block::\n\n    keep ``this`` as *is*\n\nafter it\n"
    )
    assert card_text(card).splitlines() == [
        "name — summary.",
        "",
        "OBSERVATION SPACE",
        "",
        "See load_map, FinitePOMDP, the rules and cells; bold, emph, 2*3*4.",
        "",
        "* a bullet stays",
        "",
        "A block:",
        "",
        "    keep ``this`` as *is*",
        "",
        "after it",
    ]


# ------------------------------------------------------------ every output creates its folders
def _wrote(capsys, argv: list[str]) -> str:
    assert main(argv) == 0, capsys.readouterr().err
    return capsys.readouterr().out


def test_every_output_flag_creates_its_missing_folders(tmp_path, capsys):
    new = tmp_path / "new"
    _wrote(capsys, ["run", "zigzag", "--episodes", "2", "--curve-out", f"{new}/a/c"])
    assert all((new / "a" / f"c{suffix}").is_file() for suffix in (".csv", ".png", ".svg"))
    _wrote(capsys, ["run", "zigzag", "--episodes", "2", "--curve-out", f"{new}/b/"])
    assert (new / "b" / "curve.csv").is_file()
    _wrote(capsys, ["run", "zigzag", "--episodes", "2", "--save", f"{new}/c/r.npz"])
    assert (new / "c" / "r.npz").is_file()
    _wrote(capsys, ["generate", "--kind", "rooms_row", "--seed", "1", "--out", f"{new}/d/m.map"])
    assert (new / "d" / "m.map").is_file()
    _wrote(capsys, ["export", "zigzag", f"{new}/e/z.POMDP"])
    assert (new / "e" / "z.POMDP").is_file()
    _wrote(capsys, ["show", "zigzag", "--out", f"{new}/f/g"])
    assert (new / "f" / "g" / "domain_zigzag_map.png").is_file()
    _wrote(capsys, ["compare", str(new / "a" / "c.csv"), "--out", f"{new}/h/i", "--no-figures"])
    assert (new / "h" / "i" / "compare.md").is_file()
    assert not list(tmp_path.rglob(".landmark-rl-probe-*"))  # no probe file left behind


def _unwritable() -> str:
    """A folder no file can be created in, even by root (sysfs), or skip."""
    from pathlib import Path

    if not Path("/sys/kernel").is_dir():
        pytest.skip("needs /sys")
    try:
        (Path("/sys") / ".probe").touch()
    except OSError:
        return "/sys"
    pytest.skip("/sys is writable here")


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "zigzag", "--episodes", "100000", "--curve-out", "{bad}/new/c"],
        ["run", "zigzag", "--episodes", "100000", "--save", "{bad}/new/r.npz"],
        ["show", "zigzag", "--out", "{bad}/new"],
        ["generate", "--kind", "rooms_row", "--seed", "1", "--out", "{bad}/m.map"],
        ["export", "zigzag", "{bad}/z.POMDP"],
        ["compare", "{curve}", "--out", "{bad}/c"],
    ],
)
def test_an_output_where_nothing_can_be_written_is_one_line_before_any_work(tmp_path, capsys, argv):
    curve = tmp_path / "c.csv"
    curve.write_text("episode,steps,return,success,epsilon\n0,5,0.5,1,0.1\n", encoding="utf-8")
    bad = _unwritable()
    argv = [a.replace("{bad}", bad).replace("{curve}", str(curve)) for a in argv]
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "cannot write in /sys" in lines[0]
    assert "wrote" not in captured.out and "#####" not in captured.out  # nothing ran or printed


# ------------------------------------------------------------------ session 11's probe findings
def _one_error(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), captured.err
    assert "Traceback" not in captured.err and "#####" not in captured.out
    return lines[0]


@pytest.mark.parametrize(
    "argv",
    [["run", ""], ["run", "  "], ["show", ""], ["landmarks", ""], ["export", "", "x.POMDP"]],
)
def test_an_empty_target_is_named_empty_not_a_directory(capsys, argv):
    line = _one_error(capsys, argv)
    assert line.startswith(f"error: TARGET {argv[1]!r}: empty; expected a domain name (four_rooms")
    assert "is a directory" not in line


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "zigzag", "--episodes", "2", "--seed", "-1"],
        ["run", "zigzag", "--episodes", "2", "--seeds", "0-1", "--seed", "-1"],
        ["generate", "--kind", "rooms_row", "--seed", "-1"],
        ["generate", "--kind", "room_lattice", "--seed", "-1"],
    ],
)
def test_a_negative_seed_names_the_flag(capsys, argv):
    assert "--seed must be " in _one_error(capsys, argv)


@pytest.mark.parametrize(
    ("flags", "expected"),
    [
        (["--rooms", "0"], "generate: --rooms must lie in 1..204, got 0"),
        (["--room-size", "2"], "generate: --room-size must lie in 3..15, got 2"),
        (["--room-size", "16"], "generate: --room-size must lie in 3..15, got 16"),
    ],
)
def test_a_room_lattice_size_out_of_range_names_its_flag(capsys, flags, expected):
    line = _one_error(capsys, ["generate", "--kind", "room_lattice", *flags])
    assert line == f"error: {expected}"


@pytest.mark.parametrize("value", [",", "sarsa_lambda,", ",sarsa_landmark"])
def test_an_algorithm_list_with_an_empty_name_is_not_called_several(capsys, value):
    line = _one_error(capsys, ["run", "zigzag", "--episodes", "2", "--algorithm", value])
    assert f"--algorithm {value!r}: expected an algorithm name" in line
    assert "several" not in line


def test_compare_no_figures_without_out_is_refused(tmp_path, capsys):
    curve = tmp_path / "c.csv"
    curve.write_text("episode,steps,return,success,epsilon\n0,5,0.5,1,0.1\n", encoding="utf-8")
    line = _one_error(capsys, ["compare", str(curve), "--no-figures"])
    assert line == "error: --no-figures has no effect without --out DIR (no figure is written)"


def test_reproduce_counts_one_run_in_the_singular(tmp_path, capsys):
    spec = tmp_path / "one.toml"
    spec.write_text(
        SPEC.replace('"zigzag", "four_rooms"', '"zigzag"').replace("four_rooms = 5\n", "")
    )
    argv = ["reproduce", "--spec", str(spec), "--out", str(tmp_path / "o"), "--no-report"]
    assert main([*argv, "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "1 run done now, 0 already stored" in err and "1 runs" not in err


def test_a_spec_with_a_byte_order_mark_reads_and_one_with_cr_line_ends_is_named(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + SPEC.encode())
    assert load_spec(path).runs == 1
    message = _error(SPEC.replace("\n", "\r"))
    assert message == (
        "t.toml:1:1: the lines end in '\\r' only (classic Mac OS); expected '\\n' or '\\r\\n' line "
        "ends"
    )


def test_line_numbers_count_line_feeds_only_as_toml_does():
    # U+2028 (allowed in a comment) is a line break to str.splitlines, not to TOML.
    text = "# a\u2028b\n" + SPEC + "runz = 1\n"
    assert _error(text).startswith(f"t.toml:{text.count(chr(10))}:1: unknown key 'runz'")
    broken = "# a\u2028b\n" + SPEC + "runs = \n"
    assert _error(broken).startswith(f"t.toml:{broken.count(chr(10))}:8: invalid TOML")


@pytest.mark.parametrize("target", ["generate:rooms_grid?seed=3", "{map}"])
def test_show_card_says_when_a_target_has_no_card(tmp_path, capsys, target):
    path = tmp_path / "m.map"
    path.write_text("map:\n#####\n#..G#\n#####\n", encoding="utf-8")
    assert main(["show", target.replace("{map}", str(path)), "--card"]) == 0
    assert capsys.readouterr().out.rstrip().endswith("(no model card for this target)")


def test_report_of_a_folder_inside_a_spec_directory_names_the_spec_directory(tmp_path, capsys):
    spec = tmp_path / "one.toml"
    spec.write_text(
        SPEC.replace('"zigzag", "four_rooms"', '"zigzag"').replace("four_rooms = 5\n", "")
    )
    out = tmp_path / "o"
    argv = ["reproduce", "--spec", str(spec), "--out", str(out), "--no-report", "--no-progress"]
    assert main(argv) == 0
    capsys.readouterr()
    spec_dir = next(p for p in out.iterdir() if not p.is_symlink())
    line = _one_error(capsys, ["report", str(spec_dir / "zigzag")])
    assert line.endswith(f"; it lies inside the spec directory {spec_dir}: give that")


def test_no_cpu_pass_with_no_report_is_refused_before_the_sweep(tmp_path, capsys):
    spec = tmp_path / "one.toml"
    spec.write_text(SPEC)
    out = tmp_path / "o"
    argv = ["reproduce", "--spec", str(spec), "--out", str(out), "--no-report", "--no-cpu-pass"]
    line = _one_error(capsys, argv)
    assert line == "error: --no-cpu-pass has no effect with --no-report (no CPU pass runs)"
    assert not out.exists()


def test_reproduce_and_report_out_create_their_missing_folders(tmp_path, capsys):
    spec = tmp_path / "one.toml"
    spec.write_text(
        SPEC.replace('"zigzag", "four_rooms"', '"zigzag"').replace("four_rooms = 5\n", "")
    )
    out = tmp_path / "new" / "results"
    argv = ["reproduce", "--spec", str(spec), "--out", str(out), "--no-report", "--no-progress"]
    assert main(argv) == 0
    spec_dir = next(p for p in out.iterdir() if not p.is_symlink())
    report_out = tmp_path / "new" / "report" / "here"
    assert main(["report", str(spec_dir), "--out", str(report_out), "--no-figures"]) == 0
    assert (report_out / "report.md").is_file()
    capsys.readouterr()
