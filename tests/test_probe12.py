"""Regressions for probe 12 (a new user walking the README, then a hostile one): names the user
writes (a map's ``name:``, a path) print as written and never as rich markup, an error naming a
path with a line feed is still one line, and a few inputs that were taken silently (an export
onto a result file, a curve CSV naming ``steps`` twice, a result whose Q table holds NaN, an
empty ``rewards:``, a landmark named twice, ``--lam`` for the landmark rule, which never reads
it) get one ``error:`` line; ``show --out`` and ``compare --out`` check every file before any."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import landmark_rl as lrl
from landmark_rl import cli
from landmark_rl.cli import main
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.figures import landmark_count_note
from landmark_rl.io import parse_pomdp

ROOT = Path(__file__).resolve().parents[1]
TWO_ROOMS = (ROOT / "examples" / "two_rooms.map").read_text(encoding="utf-8")

POMDP = """\
discount: 0.9
values: reward
states: a b c
actions: left right
observations: o1 o2
start: uniform
T: left
1 0 0
1 0 0
0 1 0
T: right
0 1 0
0 0 1
0 0 1
O: *
1 0
1 0
0 1
R: * : * : c : * 1.0
"""


def _map(tmp_path: Path, name: str, file: str = "m.map", text: str = TWO_ROOMS) -> Path:
    path = tmp_path / file
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text.replace("name: two_rooms", f"name: {name}"), encoding="utf-8")
    return path


def _error_line(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


@pytest.mark.parametrize("name", ["[/red]", "[bold]x", "a [b] c"])
def test_a_map_name_with_brackets_prints_as_written_in_the_run_summary(tmp_path, capsys, name):
    path = _map(tmp_path, name)
    argv = ["run", str(path), "--episodes", "2", "--algorithm", "sarsa_landmark_ddcf"]
    assert main([*argv, "--show-landmarks"]) == 0
    out = capsys.readouterr().out
    assert f"sarsa_landmark_ddcf on {name}" in out


def test_a_target_path_with_brackets_prints_as_written_in_the_seeds_table(
    tmp_path, capsys, monkeypatch
):
    monkeypatch.chdir(tmp_path)  # a short path: the title fits on one line
    _map(tmp_path, "two_rooms", file="[/red]x.map")  # a folder named "["
    argv = ["run", "[/red]x.map", "--episodes", "2", "--seeds", "0-1"]
    assert main([*argv, "--algorithm", "sarsa_lambda,sarsa_landmark"]) == 0
    assert "[/red]x.map: mean over 2 seeds [95% BCa bootstrap interval]" in capsys.readouterr().out


def test_the_learning_progress_bar_shows_a_bracketed_name(tmp_path, capsys):
    result = lrl.learn(_map(tmp_path, "[/red]"), episodes=3, progress=True)
    assert result.domain == "[/red]" and len(result.steps) == 3


def test_the_sweep_progress_bar_names_a_hash_that_begins_with_a_letter(tmp_path, capsys):
    text = (
        'name = "t"\nroot_seed = {}\nruns = 1\noracles = 0\ndomains = ["four_rooms"]\n'
        'algorithms = ["sarsa_lambda"]\n[episodes]\nfour_rooms = 2\n'
    )
    # A hash such as "[a1b2c3…]" reads as a rich style tag; find a root seed that gives one.
    spec = next(
        s
        for s in (parse_spec(text.format(i), "t.toml") for i in range(200))
        if s.spec_hash[0] in "abcdef"
    )
    path = tmp_path / "t.toml"
    path.write_text(text.format(spec.root_seed), encoding="utf-8")
    argv = ["reproduce", "--spec", str(path), "--out", str(tmp_path / "out")]
    assert main([*argv, "--no-report"]) == 0
    err = capsys.readouterr().err
    # The announcement line says "t [hash]: 1 run"; the bar's line has the name, then the bar.
    assert f"t [{spec.spec_hash}]: 1 run" in err and f"t [{spec.spec_hash}] ━" in err, err


def test_an_error_naming_a_path_with_a_line_feed_is_one_line(tmp_path, capsys):
    path = _map(tmp_path, "two_rooms", file="new\nline.map", text=TWO_ROOMS.replace("G", "x"))
    line = _error_line(capsys, ["run", str(path)])
    assert "new\\nline.map:" in line and "unknown character 'x'" in line


def test_one_line_escapes_controls_and_separators_but_keeps_tabs_and_unicode():
    assert cli.one_line("a\nb\rc\x1b[31md\u2028e\tf é") == "a\\nb\\rc\\x1b[31md\\u2028e\tf é"


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        ("T: left", "T: up", "expected an action name, index or '*', found 'up'"),
        (": c : * 1.0", ": c : o3 1.0", "expected an observation name, index or '*'"),
        (": c : * 1.0", ": d : * 1.0", "expected a state name, index or '*', found 'd'"),
        ("R: * :", "R: :", "expected an action name, index or '*'"),
    ],
)
def test_a_bad_reference_in_a_pomdp_file_reads_as_english(old, new, expected):
    with pytest.raises(LandmarkRLError) as info:
        parse_pomdp(POMDP.replace(old, new), source="p.POMDP")
    assert expected in str(info.value)


@pytest.mark.parametrize("file", ["saved.npz", "SAVED.NPZ"])
def test_export_refuses_a_path_ending_in_npz_and_keeps_the_result(tmp_path, capsys, file):
    result = tmp_path / file
    assert main(["run", "four_rooms", "--episodes", "2", "--save", str(result)]) == 0
    before = result.read_bytes()
    capsys.readouterr()
    line = _error_line(capsys, ["export", "four_rooms", str(result)])
    assert "a result file (run --save, evaluate)" in line
    assert "expected a path ending in .POMDP; not written" in line
    assert result.read_bytes() == before


def test_compare_refuses_a_curve_csv_naming_steps_twice(tmp_path, capsys):
    (tmp_path / "a_0.csv").write_text("episode,steps,steps\n0,1,2\n", encoding="utf-8")
    line = _error_line(capsys, ["compare", str(tmp_path)])
    assert "a_0.csv:1: the header names 'steps' 2 times; expected one 'steps' column" in line


def test_a_result_whose_q_table_holds_nan_is_called_damaged(tmp_path, capsys):
    good = tmp_path / "good.npz"
    assert main(["run", "four_rooms", "--episodes", "2", "--save", str(good)]) == 0
    contents = dict(np.load(good, allow_pickle=False))
    contents["q"] = contents["q"].copy()
    contents["q"][3, 1] = np.nan
    bad = tmp_path / "bad.npz"
    np.savez(bad, **contents)
    capsys.readouterr()
    line = _error_line(capsys, ["evaluate", str(bad), "--episodes", "2"])
    assert "bad.npz: damaged result file (the Q table holds NaN, first at (3, 1))" in line
    assert lrl.load_result(good).evaluate(episodes=1).episodes == 1


@pytest.mark.parametrize("value", ["", " ", " , "])
def test_an_empty_rewards_value_in_a_map_is_named(tmp_path, capsys, value):
    path = tmp_path / "m.map"
    path.write_text(TWO_ROOMS.replace("goal=1.0 step=-0.01", value), encoding="utf-8")
    line = _error_line(capsys, ["run", str(path), "--episodes", "1"])
    assert f"{path}:8:" in line and "'rewards:' needs a value" in line


def test_one_landmark_state_is_counted_in_the_singular():
    model = parse_pomdp(POMDP, source="p.POMDP")
    assert landmark_count_note(model) == "1 landmark state (Table 1, goals included) = 1 L"
    four = lrl.domains.load_domain("four_rooms")
    assert landmark_count_note(four).startswith("4 landmark states ")


def test_a_landmark_named_twice_is_refused_before_learning(capsys):
    line = _error_line(capsys, ["run", "four_rooms", "--landmarks", "3,5,3", "--episodes", "1"])
    assert "--landmarks '3,5,3': '3' is named twice; expected each observation once" in line


def test_a_result_file_as_target_says_what_it_is(tmp_path, capsys):
    result = tmp_path / "saved.npz"
    assert main(["run", "four_rooms", "--episodes", "2", "--save", str(result)]) == 0
    capsys.readouterr()
    for command in ("run", "show", "landmarks"):
        line = _error_line(capsys, [command, str(result)])
        assert f"TARGET {result}: a result file (run --save), not a model" in line, line
        assert f"landmark-rl evaluate {result}" in line and "PK" not in line
    with pytest.raises(LandmarkRLError, match="a result file"):
        lrl.learn(result, episodes=1)


@pytest.mark.parametrize("device", ["/dev/null", "/dev/zero"])
def test_a_device_as_target_is_named_not_called_an_unknown_domain(capsys, device):
    line = _error_line(capsys, ["run", device])
    assert f"TARGET {device}: is not a regular file (a FIFO, socket or device)" in line, line


@pytest.mark.parametrize(
    ("extra", "blocked"),
    [
        ([], "domain_four_rooms_observation_graph.png"),
        (["--svg"], "domain_four_rooms_observation_graph.svg"),
        (["--identify", "ddcf", "--episodes", "3"], "domain_four_rooms_map_identified_ddcf.png"),
    ],
)
def test_show_checks_every_figure_path_before_it_writes_one(tmp_path, capsys, extra, blocked):
    (tmp_path / blocked).mkdir()
    line = _error_line(capsys, ["show", "four_rooms", "--out", str(tmp_path), *extra])
    assert f"--out {tmp_path / blocked}: is a directory" in line and "not written" in line
    assert [p.name for p in tmp_path.iterdir()] == [blocked]


def test_compare_checks_every_output_file_before_it_writes_one(tmp_path, capsys):
    curves = tmp_path / "curves"
    curves.mkdir()
    (curves / "a_0.csv").write_text("episode,steps\n0,5\n1,4\n", encoding="utf-8")
    out = tmp_path / "out"
    (out / "compare.svg").mkdir(parents=True)
    line = _error_line(capsys, ["compare", str(curves), "--out", str(out)])
    assert f"--out {out / 'compare.svg'}: is a directory" in line
    assert [p.name for p in out.iterdir()] == ["compare.svg"]
    assert main(["compare", str(curves), "--out", str(out), "--no-figures"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["compare.json", "compare.md", "compare.svg"]


def test_a_gym_target_without_discrete_spaces_is_named_by_its_id(capsys):
    line = _error_line(capsys, ["run", "gym:Blackjack-v1", "--episodes", "1"])
    assert line.startswith("error: TARGET gym:Blackjack-v1: the observation space must be Discrete")


@pytest.mark.parametrize(
    "algorithm", ["sarsa_landmark", "sarsa_landmark_none", "sarsa_landmark_ddcf", "q_landmark"]
)
def test_lam_with_the_landmark_rule_is_refused_as_ignored(capsys, algorithm):
    argv = ["run", "four_rooms", "--algorithm", algorithm, "--lam", "0.5", "--episodes", "1"]
    line = _error_line(capsys, argv)
    assert "--lam applies to sarsa_lambda, sarsa_state, sarsa_window, q_lambda only, not " in line
    assert "the landmark rule keeps λ = 1 between landmarks" in line


def test_lam_still_reaches_the_learners_that_read_it(capsys):
    steps = {}
    for algorithm in ("sarsa_lambda", "sarsa_window", "q_lambda"):
        for lam in ("0.0", "0.9"):
            result = ["run", "four_rooms", "--algorithm", algorithm, "--lam", lam]
            assert main([*result, "--episodes", "30", "--json"]) == 0
            steps[algorithm, lam] = json.loads(capsys.readouterr().out)["mean_steps"]
        assert steps[algorithm, "0.0"] != steps[algorithm, "0.9"], algorithm
    line = _error_line(capsys, ["run", "four_rooms", "--algorithm", "qmdp", "--lam", "0.5"])
    assert "--lam does not apply to qmdp" in line


@pytest.mark.parametrize("seed", ["0", "5"])
def test_seed_beside_seeds_is_refused_not_ignored(capsys, seed):
    argv = ["run", "four_rooms", "--episodes", "1", "--seed", seed, "--seeds", "0-1"]
    line = _error_line(capsys, argv)
    assert f"--seed {seed} and --seeds 0-1: --seeds runs every seed it lists" in line
    assert main(["run", "four_rooms", "--episodes", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["seed"] == 0  # the default is still seed 0


def test_evaluate_counts_one_episode_in_the_singular(tmp_path, capsys):
    saved = tmp_path / "r.npz"
    assert main(["run", "four_rooms", "--episodes", "2", "--save", str(saved)]) == 0
    capsys.readouterr()
    for episodes, words in (("1", "over 1 episode (cap"), ("2", "over 2 episodes (cap")):
        assert main(["evaluate", str(saved), "--episodes", episodes]) == 0
        assert words in capsys.readouterr().out


def test_generate_counts_landmark_observations_without_a_bracketed_plural(tmp_path, capsys):
    assert (
        main(
            ["generate", "--kind", "room_lattice", "--rooms", "2", "--out", str(tmp_path / "a.map")]
        )
        == 0
    )
    err = capsys.readouterr().err
    assert "0 landmark observations besides the goals" in err and "(s)" not in err, err


def test_a_lam_sweep_over_the_landmark_rule_is_refused():
    text = (
        'name = "s"\nroot_seed = 1\nruns = 1\ndomains = ["four_rooms"]\n'
        'algorithms = ["sarsa_lambda"]\n[episodes]\nfour_rooms = 2\n'
        '[sweep]\nalgorithm = "{}"\nlam = [0.0, 0.5]\n'
    )
    with pytest.raises(LandmarkRLError, match=r"\[sweep\] lam applies to .* not sarsa_landmark"):
        parse_spec(text.format("sarsa_landmark"), "s.toml")
    assert len(parse_spec(text.format("sarsa_lambda"), "s.toml").algorithms) == 3


def test_landmarks_counts_one_landmark_in_the_singular(tmp_path, capsys):
    path = tmp_path / "p.POMDP"
    path.write_text(POMDP, encoding="utf-8")
    assert main(["landmarks", str(path)]) == 0
    assert "\n1 landmark observation, 1 landmark state:\n" in capsys.readouterr().out
    assert main(["landmarks", "four_rooms"]) == 0
    assert "\n4 landmark observations, 4 landmark states:\n" in capsys.readouterr().out


MATHTEXT = r"a$\frac{$"  # unbalanced mathtext: matplotlib's parser raises on it


def test_a_name_with_dollars_draws_literally_in_the_curve_and_domain_figures(tmp_path, capsys):
    path = _map(tmp_path, MATHTEXT)
    prefix = tmp_path / "curve"
    assert main(["run", str(path), "--episodes", "3", "--curve-out", str(prefix)]) == 0
    assert all((tmp_path / f"curve.{s}").stat().st_size > 0 for s in ("csv", "png", "svg"))
    out = tmp_path / "figures"
    argv = ["show", str(path), "--out", str(out), "--svg", "--identify", "ddcf", "--episodes", "3"]
    assert main(argv) == 0
    assert len(list(out.iterdir())) == 6  # map, graph, identified map; PNG and SVG each


def test_figures_literal_text_escapes_every_dollar():
    from landmark_rl.figures import literal_text

    assert literal_text(MATHTEXT) == r"a\$\frac{\$" and literal_text("plain") == "plain"


def test_compare_draws_an_entry_named_with_dollars(tmp_path, capsys):
    entries = [tmp_path / MATHTEXT, tmp_path / "b"]
    for entry in entries:
        entry.mkdir()
        for run, steps in enumerate((5, 3)):
            (entry / f"x_{run}.csv").write_text(f"episode,steps\n0,{steps}\n", encoding="utf-8")
    out = tmp_path / "out"
    assert main(["compare", *map(str, entries), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "compare.json", "compare.md", "compare.png", "compare.svg"
    ]  # fmt: skip


@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["run", "four_rooms", "--episodes", "1", "--save", "{long}.npz"], "--save"),
        (["run", "four_rooms", "--episodes", "1", "--curve-out", "{long}"], "--curve-out"),
        (["export", "four_rooms", "{long}.POMDP"], "PATH"),
        (["generate", "--kind", "rooms_row", "--out", "{long}.map"], "--out"),
    ],
)
def test_an_output_name_too_long_is_bad_input_before_any_work(tmp_path, capsys, argv, flag):
    long = str(tmp_path / ("a" * 300))
    assert main([a.format(long=long) for a in argv]) == 2
    out, err = capsys.readouterr()
    assert err.startswith(f"error: {flag} {long}") and err.count("\n") == 1, err
    assert "name too long; not written" in err
    assert out == "" and list(tmp_path.iterdir()) == []  # refused before learning or writing


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["compare", "{long}"], ": no such file or directory"),
        (["report", "{long}"], ": no such results directory"),
        (["show", "{long}"], "error: unknown domain"),
        (["run", "{long}.npz"], "error: unknown domain"),
    ],
)
def test_an_input_name_too_long_is_bad_input_not_an_os_error(tmp_path, capsys, argv, expected):
    long = str(tmp_path / ("a" * 300))
    line = _error_line(capsys, [a.format(long=long) for a in argv])
    assert expected in line


def test_a_spec_domain_name_too_long_is_named_at_its_line(tmp_path, capsys):
    long = "a" * 300 + ".map"
    spec = tmp_path / "t.toml"
    spec.write_text(
        f'name = "t"\nroot_seed = 1\nruns = 1\ndomains = ["{long}"]\n'
        f'algorithms = ["sarsa_lambda"]\n[episodes]\n"{long}" = 2\n',
        encoding="utf-8",
    )
    line = _error_line(capsys, ["reproduce", "--spec", str(spec), "--out", str(tmp_path / "r")])
    assert f"t.toml:4:12: 'domains': domain '{long}'" in line and "File name too long" in line


def test_run_help_says_which_learners_read_lam(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert (
        "sarsa_lambda, sarsa_state, sarsa_window and q_lambda (the landmark rule keeps λ = 1"
        in text
    )


@pytest.mark.parametrize("name", ["m.map", "m.POMDP", "M.MAP"])
def test_save_refuses_a_model_path_and_keeps_the_input_map(tmp_path, capsys, name):
    path = _map(tmp_path, "two_rooms", file=name)
    before = path.read_bytes()
    line = _error_line(capsys, ["run", str(path), "--episodes", "1", "--save", str(path)])
    assert f"--save {path}: a path ending in {path.suffix} is read as a model" in line
    assert "not written" in line and path.read_bytes() == before
