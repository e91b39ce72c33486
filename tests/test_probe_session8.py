"""Regressions for the hostile-user probe of session 8: spec targets, plug-ins, saved results of
Gymnasium envs, and the report's reasons for a claim it cannot compute. Every bad input is one
clear line naming what is wrong and what was expected."""

from __future__ import annotations

import math
import os
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

import landmark_rl as lrl
from landmark_rl.agents.params import LearningParams
from landmark_rl.agents.plugins import run_plugin
from landmark_rl.domains import gym_tabular, load_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.report import claim_rules
from landmark_rl.targets import parse_generate, spec_domain
from small_models import plugin_on_path
from test_spec_targets import TINY_POMDP

_EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _one_line(error: pytest.ExceptionInfo) -> str:
    text = str(error.value)
    assert "\n" not in text
    return text


# ------------------------------------------------------------------- query strings of TARGETs
@pytest.mark.parametrize("seed", ["²", "٣", "1_0"])
def test_generate_seed_takes_ascii_digits_only(seed):
    # "²".isdigit() is True but int("²") raises: that was a traceback.
    with pytest.raises(LandmarkRLError) as error:
        parse_generate(f"generate:rooms_grid?seed={seed}")
    assert "expected seed=N (an integer >= 0)" in _one_line(error)


def test_generate_seed_given_twice_is_refused():
    # The last one silently won before, naming another map than the first seed says.
    with pytest.raises(LandmarkRLError, match="option seed given twice"):
        parse_generate("generate:rooms_grid?seed=3&seed=4")
    assert parse_generate("generate:rooms_grid?seed=3") == ("rooms_grid", 3)
    assert parse_generate("generate:rooms_grid") == ("rooms_grid", 0)


def test_gym_observe_given_twice_is_refused():
    with pytest.raises(LandmarkRLError, match="option observe given twice"):
        gym_tabular.parse_target("gym:FrozenLake-v1?observe=row&observe=col")
    assert gym_tabular.parse_target("gym:FrozenLake-v1?observe=col").name.endswith("observe_col")


# ------------------------------------------------------------------------- spec file targets
def test_spec_target_that_is_a_directory_says_so(tmp_path):
    (tmp_path / "rooms.map").mkdir()
    with pytest.raises(LandmarkRLError) as error:
        spec_domain("rooms.map", tmp_path)
    text = _one_line(error)
    assert "is a directory; expected a regular file" in text
    assert "no such file" not in text


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
def test_spec_target_that_is_a_fifo_says_so(tmp_path):
    os.mkfifo(tmp_path / "rooms.map")
    with pytest.raises(LandmarkRLError) as error:
        spec_domain("rooms.map", tmp_path)
    assert "not a regular file" in _one_line(error)


def test_spec_target_dangling_link_says_so(tmp_path):
    (tmp_path / "rooms.map").symlink_to(tmp_path / "gone.map")
    with pytest.raises(LandmarkRLError, match="symbolic link to nothing"):
        spec_domain("rooms.map", tmp_path)


def test_spec_target_missing_file_still_says_no_such_file(tmp_path):
    with pytest.raises(LandmarkRLError, match="no such file"):
        spec_domain("absent.map", tmp_path)


# ----------------------------------------------------------------------- plug-in output checks
_PLUGIN = textwrap.dedent(
    """
    import numpy as np

    def negative_steps(model, *, params, episodes, rng, seed):
        return {"steps": -np.ones(episodes, dtype=int), "returns": np.zeros(episodes)}

    def nan_returns(model, *, params, episodes, rng, seed):
        return {"steps": np.ones(episodes, dtype=int), "returns": np.full(episodes, np.nan)}

    def nan_q(model, *, params, episodes, rng, seed):
        shape = (model.n_observations, model.n_actions)
        return {"steps": np.ones(episodes, dtype=int), "returns": np.zeros(episodes),
                "q": np.full(shape, np.nan)}

    def fine(model, *, params, episodes, rng, seed):
        return {"steps": np.ones(episodes, dtype=int), "returns": np.zeros(episodes)}
    """
)


@pytest.fixture
def plugin_module(tmp_path, monkeypatch):
    yield from plugin_on_path(tmp_path, monkeypatch, "probe_session8_plugin", _PLUGIN)


@pytest.mark.parametrize(
    ("function", "message"),
    [
        ("negative_steps", r"'steps' must be counts >= 0, got -1"),
        ("nan_returns", r"'returns' must be finite numbers"),
        ("nan_q", r"'q' must hold finite numbers"),
    ],
)
def test_plugin_output_out_of_range_is_refused(plugin_module, function, message):
    # These were stored and reported (Table 2 showed -1.00 mean steps).
    model = load_domain("four_rooms")
    with pytest.raises(LandmarkRLError, match=message):
        run_plugin(
            f"{plugin_module}:{function}",
            model,
            params=LearningParams(),
            episodes=3,
            seed=np.random.SeedSequence(0),
        )


def test_plugin_within_range_still_runs(plugin_module):
    result = run_plugin(
        f"{plugin_module}:fine",
        load_domain("four_rooms"),
        params=LearningParams(),
        episodes=3,
        seed=np.random.SeedSequence(0),
    )
    assert result.steps.tolist() == [1, 1, 1]


# ------------------------------------------------------------------------ saved results (npz)
def test_text_file_as_result_is_not_called_pickled(tmp_path):
    # numpy reads any bytes that are not a zip or .npy as a pickle and says "pickled data".
    path = tmp_path / "notes.npz"
    path.write_text("hello\n")
    with pytest.raises(LandmarkRLError) as error:
        lrl.load_result(path)
    text = _one_line(error)
    assert "not a .npz file" in text and "pickle" not in text


def test_tabular_gym_result_evaluates_after_run_and_after_load(tmp_path):
    # run gym:FrozenLake-v1 --evaluate N and evaluate of its --save file were refused
    # ("needs a FinitePOMDP target"), while ?observe=row of the same env evaluated.
    result = lrl.learn("gym:FrozenLake-v1", algorithm="sarsa_lambda", episodes=30, seed=0)
    greedy = result.evaluate(episodes=20, seed=1)
    path = tmp_path / "lake.npz"
    result.save(path, target="gym:FrozenLake-v1")
    again = lrl.load_result(path).evaluate(episodes=20, seed=1)
    assert again.mean_steps == greedy.mean_steps
    assert again.success_rate == greedy.success_rate
    assert 0 < greedy.mean_steps <= result.params.max_steps


# ---------------------------------------------------------------------------------- CLI help
@pytest.mark.parametrize("command", ["run", "show"])
def test_discovery_preset_help_names_every_preset(command, capsys):
    from landmark_rl.cli import main

    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "improved (designed on generated maps) or history" in text


# --------------------------------------------------------- report: why a check is not computable
def test_check_of_an_entry_that_ran_without_values_is_not_called_not_run():
    # DDCF identified nothing on FrozenLake, so its precision has no value; the report said
    # "not run: sarsa_landmark_ddcf" of an entry that ran.
    nan = math.nan
    source = claim_rules.PairedRuns(
        {
            ("lake", "sarsa_landmark_ddcf"): {0: nan, 1: nan},
            ("lake", "sarsa_landmark"): {0: 1.0, 1: 1.0},
        }
    )
    check = claim_rules.compare_check(
        source, "lake", "sarsa_landmark_ddcf", "sarsa_landmark_mdd", "higher"
    )
    assert check["missing"] == ["sarsa_landmark_ddcf", "sarsa_landmark_mdd"]
    assert check["no_value"] == ["sarsa_landmark_ddcf"]
    assert claim_rules.verdict([check]) == claim_rules.NOT_COMPUTABLE
    assert claim_rules.missing_entries([check]) == ["sarsa_landmark_mdd"]
    try:  # the report's text moves to report/render.py on the sweepdata branch
        from landmark_rl.report.render import _check_text
    except ImportError:
        from landmark_rl.report.build import _check_text
    text = _check_text(check)
    assert "not run: sarsa_landmark_mdd;" in text
    assert "no run gave a value: sarsa_landmark_ddcf" in text


# ------------------------------------------------------------------ spec [episodes] and compare
def test_episodes_key_error_names_the_episodes_table(tmp_path):
    # A bad [episodes] key was reported as "'domains': domain 'b.map': no such file", although
    # 'domains' did not list it.
    from landmark_rl.experiments import load_spec

    (tmp_path / "a.map").write_text((_EXAMPLES / "two_rooms.map").read_text())
    spec = tmp_path / "spec.toml"
    spec.write_text(
        'name = "x"\nroot_seed = 1\nruns = 1\ndomains = ["a.map"]\n'
        'algorithms = ["sarsa_lambda"]\n[episodes]\n"a.map" = 10\n"b.map" = 5\n'
    )
    with pytest.raises(LandmarkRLError) as error:
        load_spec(spec)
    text = _one_line(error)
    assert "[episodes] key 'b.map'" in text and "'domains'" not in text


def test_compare_the_same_directory_twice_says_so(tmp_path):
    from landmark_rl.report.compare import load_scores

    folder = tmp_path / "slow"
    folder.mkdir()
    (folder / "seed0.csv").write_text("episode,steps,return,success\n0,5,1.0,1\n")
    (tmp_path / "link").symlink_to(folder)
    with pytest.raises(LandmarkRLError) as error:
        load_scores([folder, tmp_path / "link"])
    assert "the same directory as" in _one_line(error)


# ------------------------------------------------------------------------- run --seeds and I/O
def test_seeds_caption_lists_the_seeds_that_ran():
    # "seeds 0..5" of --seeds 0,3,5 read as six seeds.
    from landmark_rl.cli.run import seeds_text

    assert seeds_text([0, 3, 5]) == "0,3,5"
    assert seeds_text([0, 1, 2, 3, 4, 7]) == "0-4,7"
    assert seeds_text([2, 3]) == "2-3"


def test_seeds_table_names_the_discovery_preset(capsys):
    from landmark_rl.cli import main

    status = main(
        ["run", "zigzag", "--algorithm", "sarsa_landmark_ddcf", "--discovery-preset", "history",
         "--episodes", "5", "--seeds", "0,2", "--no-progress"]
    )  # fmt: skip
    captured = capsys.readouterr()
    out = " ".join(captured.out.split())
    assert status == 0
    assert "discovery preset history" in out and "seeds 0,2" in out
    # The history rule has no DD peak and needs no bag: the warning says what it tests.
    assert "diverse-density peak" not in captured.err
    assert "history-independence test" in captured.err


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs a directory nobody can write")
def test_unwritable_output_names_the_file_asked_for(tmp_path):
    from landmark_rl.files import write_text_atomically

    with pytest.raises(OSError) as error:
        write_text_atomically("/proc/probe_session8.txt", "x")
    assert error.value.filename == "/proc/probe_session8.txt"


#: The three-state chain of the spec tests as a classic file: no terminal or goal header lines.
_CHAIN = "".join(
    line for line in TINY_POMDP.splitlines(keepends=True) if not line.startswith("# landmark-rl")
)


def test_saved_pomdp_result_is_evaluated_with_the_episode_ends_it_learned_with(
    tmp_path, monkeypatch, capsys
):
    # A classic file has no goals: --terminal-states 2 made state 2 end an episode, but the
    # saved result was evaluated on the file read with defaults (no terminal state): every
    # greedy episode ran to the cap, and the warning called it "another target".
    from landmark_rl.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "chain.POMDP").write_text(_CHAIN)
    args = ["run", "chain.POMDP", "--algorithm", "sarsa_lambda", "--terminal-states", "2",
            "--episodes", "50", "--no-progress"]  # fmt: skip
    assert main([*args, "--save", "chain.npz"]) == 0
    capsys.readouterr()
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # no "another target" warning either
        loaded = lrl.load_result("chain.npz")
    greedy = loaded.evaluate(episodes=5, max_steps=100)
    assert greedy.success_rate == 1.0 and greedy.mean_steps == 2.0


def test_report_on_a_file_says_it_is_not_a_directory(tmp_path):
    from landmark_rl.experiments.store import find_spec_dirs

    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(LandmarkRLError) as error:
        find_spec_dirs(tmp_path / "notes.txt")
    assert "is a regular file; expected a results directory" in _one_line(error)


def test_identification_figures_name_only_the_methods_that_ran():
    # Figure 4/5 drew an "MDD" legend entry (and no bars) for a spec that ran DDCF only.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from landmark_rl.report.plots import _bars

    cell = {"mean": 0.5, "ci_low": 0.4, "ci_high": 0.6}
    rows = [{"domain": "map_a", "algorithm": "sarsa_landmark_ddcf", "precision": cell}]
    fig, ax = plt.subplots()
    try:
        _bars(ax, rows, "precision", legend=False)
        assert ax.get_legend_handles_labels()[1] == ["DDCF"]
    finally:
        plt.close(fig)


def test_compare_help_says_which_entry_is_the_default_reference(capsys):
    # "the first found" read as the first DIR given; sarsa_lambda given second was the reference.
    from landmark_rl.cli import main

    with pytest.raises(SystemExit):
        main(["compare", "--help"])
    assert "Sarsa(λ) first" in " ".join(capsys.readouterr().out.split())


def test_in_context_says_common_random_numbers_only_when_the_store_shares_them():
    # Under seeding = "per_algorithm" the section said its pairs shared common random numbers.
    from landmark_rl.report.context import render_markdown

    rows = [{"domain": "map_a", "optimum_steps": 10.0, "entries": []}]
    assert "common random numbers" in " ".join(render_markdown(rows, "common"))
    text = " ".join(render_markdown(rows, "per_algorithm"))
    assert "common random numbers" not in text and "independent streams per entry" in text


def test_plugin_named_like_a_builtin_says_it_is_a_builtin_name(tmp_path, plugin_module):
    # "which another entry has" of a spec where no other entry had it.
    from landmark_rl.experiments import load_spec

    module = tmp_path / "probe_session8_masq.py"
    module.write_text(
        (tmp_path / f"{plugin_module}.py").read_text().replace("def fine", "def qmdp")
    )
    spec = tmp_path / "spec.toml"
    spec.write_text(
        'name = "x"\nroot_seed = 1\nruns = 1\ndomains = ["four_rooms"]\n'
        'algorithms = ["probe_session8_masq:qmdp"]\n'
    )
    try:
        with pytest.raises(LandmarkRLError) as error:
            load_spec(spec)
    finally:
        sys.modules.pop("probe_session8_masq", None)
    assert "the name of a built-in entry" in _one_line(error)


def test_saved_map_result_evaluates_from_another_working_directory(tmp_path, monkeypatch, capsys):
    # --save recorded "rooms.map" as given: from any other directory evaluate could not find it.
    from landmark_rl.cli import main

    work = tmp_path / "work"
    work.mkdir()
    (work / "rooms.map").write_text((_EXAMPLES / "two_rooms.map").read_text())
    monkeypatch.chdir(work)
    args = ["run", "rooms.map", "--algorithm", "sarsa_lambda", "--episodes", "20"]
    assert main([*args, "--no-progress", "--save", "rooms.npz"]) == 0
    capsys.readouterr()
    monkeypatch.chdir(tmp_path)
    assert lrl.load_result(work / "rooms.npz").evaluate(episodes=3).success_rate == 1.0
    # A file that did move: the refusal says how to go on.
    (work / "rooms.map").rename(tmp_path / "elsewhere.map")
    with pytest.raises(LandmarkRLError) as error:
        lrl.load_result(work / "rooms.npz").evaluate(episodes=3)
    assert "give the target to evaluate on (--target" in _one_line(error)


@pytest.mark.parametrize("seeds", ["²", "0-²", "٣"])
def test_seeds_take_ascii_digits_only(seeds):
    # "²".isdigit() is True and int("²") raised: a traceback.
    from landmark_rl.cli.run import parse_seeds

    with pytest.raises(LandmarkRLError) as error:
        parse_seeds(seeds)
    assert "expected non-negative integers or ranges" in _one_line(error)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "four_rooms", "--max-steps", "0"], "error: --max-steps must be a positive"),
        (["run", "four_rooms", "--episodes", "0"], "error: --episodes must be a positive"),
        (["run", "four_rooms", "--epsilon-schedule", "x"], "error: --epsilon-schedule: unknown"),
    ],
)
def test_bad_learning_option_names_its_flag(argv, message, capsys):
    # The errors named the field (max_steps), which the user never typed.
    from landmark_rl.cli import main

    assert main(argv) == 2
    assert capsys.readouterr().err.startswith(message)


def test_evaluate_bad_max_steps_names_its_flag(tmp_path, capsys):
    from landmark_rl.cli import main

    path = tmp_path / "r.npz"
    lrl.learn("four_rooms", "sarsa_lambda", episodes=3).save(path, target="four_rooms")
    assert main(["evaluate", str(path), "--max-steps", "0"]) == 2
    assert capsys.readouterr().err.startswith("error: --max-steps must be a positive integer")


def test_changed_domain_message_does_not_blame_the_code():
    from landmark_rl.experiments.store import domain_changed

    text = domain_changed(Path("truth.json"), "map_a", "aa", "bb")
    assert "its file, or the code that builds it" in text and "the code here" not in text


def test_landmarks_option_with_a_non_ascii_digit_is_one_line(capsys):
    from landmark_rl.cli import main

    argv = ["run", "four_rooms", "--algorithm", "sarsa_landmark", "--landmarks", "²"]
    assert main([*argv, "--episodes", "3", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: unknown observation '²';") and err.count("\n") == 1, err


def test_editing_a_plugin_gives_a_new_spec_hash(tmp_path, monkeypatch):
    # The hash covered the plug-in's name only: an edited plug-in silently reused the old code's
    # runs ("60 already stored"). Its seeds stay those of its name.
    from landmark_rl.agents import plugins
    from landmark_rl.experiments import load_spec

    module = tmp_path / "probe_session8_edit.py"
    module.write_text(_PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    spec = tmp_path / "spec.toml"
    spec.write_text(
        'name = "x"\nroot_seed = 1\nruns = 1\ndomains = ["four_rooms"]\n'
        'algorithms = ["sarsa_lambda", "probe_session8_edit:fine"]\n'
    )
    try:
        before = load_spec(spec).spec_hash
        assert load_spec(spec).spec_hash == before
        module.write_text(_PLUGIN + "\n# an edit\n")
        plugins.resolve_plugin.cache_clear()
        sys.modules.pop("probe_session8_edit", None)
        assert load_spec(spec).spec_hash != before
    finally:
        sys.modules.pop("probe_session8_edit", None)
        plugins.resolve_plugin.cache_clear()


def test_compare_on_a_log_folder_and_on_two_log_dirs_of_one_name(tmp_path):
    # "no manifest.json here or above" of logs/ inside a sweep (there is one above), and
    # "run run_0000 of sarsa_lambda … given twice" of logs/a/sarsa_lambda logs/b/sarsa_lambda.
    from landmark_rl.report.compare import load_scores

    (tmp_path / "manifest.json").write_text("{}")
    for domain in ("map_a", "map_b"):
        folder = tmp_path / "logs" / domain / "sarsa_lambda"
        folder.mkdir(parents=True)
        (folder / "run_0000.csv").write_text("episode,steps,return,success\n0,5,1.0,1\n")
    with pytest.raises(LandmarkRLError) as error:
        load_scores([tmp_path / "logs"])
    assert "expected logs/<domain>/<algorithm>" in _one_line(error)
    with pytest.raises(LandmarkRLError) as error:
        load_scores([tmp_path / "logs/map_a/sarsa_lambda", tmp_path / "logs/map_b/sarsa_lambda"])
    assert "also named 'sarsa_lambda'" in _one_line(error)


def test_compare_names_what_curve_csvs_are_paired_by(tmp_path):
    # "Paired by run index" of CSVs, which pair by file name.
    from landmark_rl.report.compare import compare_scores, load_scores, markdown

    for entry, steps in (("slow", (9, 8)), ("fast", (5, 4))):
        (tmp_path / entry).mkdir()
        for seed, value in enumerate(steps):
            (tmp_path / entry / f"seed{seed}.csv").write_text(
                f"episode,steps,return,success\n0,{value},1.0,1\n"
            )
    scores = load_scores([tmp_path / "slow", tmp_path / "fast"])
    text = markdown(compare_scores(scores))
    assert "a CSV's file name" in text and "Paired by run index" not in text


def test_cpu_claim_without_rows_names_only_the_method_not_run():
    # A spec with MDD but not DDCF: the Figure 4 claim said "not run: sarsa_landmark_mdd,
    # sarsa_landmark_ddcf".
    from landmark_rl.report.diagnostics import cpu_claim

    claim = cpu_claim([], None, ["sarsa_lambda", "sarsa_landmark_mdd"])
    assert claim["verdict"] == claim_rules.NOT_COMPUTABLE
    assert claim["missing_entries"] == ["sarsa_landmark_ddcf"]


def test_learn_refuses_discovery_parameters_for_a_learner_that_identifies_none():
    """As the command line's --discovery-preset: a preset given to Sarsa(λ) would be ignored."""
    import landmark_rl as lrl

    with pytest.raises(LandmarkRLError, match="sarsa_lambda identifies no landmarks"):
        lrl.learn(
            "zigzag",
            "sarsa_lambda",
            episodes=3,
            discovery=lrl.discovery.DiscoveryParams.preset("history"),
        )
    # a learner that identifies online takes them
    run = lrl.learn(
        "zigzag",
        "sarsa_landmark_ddcf",
        episodes=3,
        discovery=lrl.discovery.DiscoveryParams.preset("history"),
    )
    assert run.discovery is not None
