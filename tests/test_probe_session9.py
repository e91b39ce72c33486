"""Regressions for the hostile-user probe of session 9: plug-in outputs checked against their
documented contract, plug-in landmarks in the identification figures and timeline, evaluation of
saved continuous results, readable ``compare`` labels across sweeps, and what a new user met on
the CLI. Every bad input is one clear line naming what is wrong and what was expected."""

from __future__ import annotations

import re
import sys
import textwrap

import numpy as np
import pytest

from landmark_rl.agents.params import LearningParams
from landmark_rl.agents.plugins import run_plugin
from landmark_rl.domains import load_domain
from landmark_rl.errors import LandmarkRLError
from small_models import plugin_on_path


def _one_line(error: pytest.ExceptionInfo) -> str:
    text = str(error.value)
    assert "\n" not in text
    return text


# ----------------------------------------------------------------------- plug-in output checks
_PLUGIN = textwrap.dedent(
    """
    import numpy as np

    def _base(model, episodes, **extra):
        out = {"steps": np.ones(episodes, dtype=int), "returns": np.zeros(episodes)}
        out.update(extra)
        return out

    def over_cap(model, *, params, episodes, rng, seed):
        steps = np.full(episodes, params.max_steps, dtype=int)
        steps[1] = params.max_steps + 7
        return {"steps": steps, "returns": np.zeros(episodes)}

    def at_cap(model, *, params, episodes, rng, seed):
        return {"steps": np.full(episodes, params.max_steps), "returns": np.zeros(episodes)}

    def float_steps(model, *, params, episodes, rng, seed):
        return _base(model, episodes, steps=np.full(episodes, 2.5))

    def ragged_returns(model, *, params, episodes, rng, seed):
        return _base(model, episodes, returns=[[0.0]] + [[0.0, 1.0]] * (episodes - 1))

    def text_returns(model, *, params, episodes, rng, seed):
        return _base(model, episodes, returns=["0"] * episodes)

    def text_success(model, *, params, episodes, rng, seed):
        return _base(model, episodes, success=["no"] * episodes)

    def half_success(model, *, params, episodes, rng, seed):
        return _base(model, episodes, success=np.full(episodes, 0.5))

    def text_q(model, *, params, episodes, rng, seed):
        return _base(model, episodes, q=[["a"] * model.n_actions] * model.n_observations)

    def fractional_landmarks(model, *, params, episodes, rng, seed):
        return _base(model, episodes, landmarks=[2.5])

    def nested_landmarks(model, *, params, episodes, rng, seed):
        return _base(model, episodes, landmarks=[[1, 2]])

    def late_episode(model, *, params, episodes, rng, seed):
        return _base(model, episodes, landmarks=[3], landmark_episodes={3: episodes})

    def unknown_landmark_episode(model, *, params, episodes, rng, seed):
        return _base(model, episodes, landmarks=[3], landmark_episodes={4: 0})

    def with_episodes(model, *, params, episodes, rng, seed):
        return _base(model, episodes, landmarks=[3, 1], landmark_episodes={3: 1})
    """
)


@pytest.fixture
def plugin_module(tmp_path, monkeypatch):
    yield from plugin_on_path(tmp_path, monkeypatch, "probe_session9_plugin", _PLUGIN)


def _run(module: str, function: str, max_steps: int = 50, episodes: int = 3):
    return run_plugin(
        f"{module}:{function}",
        load_domain("four_rooms"),
        params=LearningParams(max_steps=max_steps),
        episodes=episodes,
        seed=np.random.SeedSequence(0),
    )


@pytest.mark.parametrize(
    ("function", "message"),
    [
        # Was stored: Table 2 reported an episode longer than the cap every built-in obeys.
        ("over_cap", r"'steps' must be at most max_steps = 50 .* got 57 in episode 1"),
        ("float_steps", r"'steps' must be integers in \[0, max_steps = 50\].* got dtype float64"),
        ("ragged_returns", r"'returns' must be finite numbers.* got a ragged or mixed list"),
        ("text_returns", r"'returns' must be finite numbers.* got dtype <U1"),
        # Each of these was a traceback (ValueError) or silently cast (0.5 → True, 2.5 → 2).
        ("text_success", r"'success' must be booleans.* got dtype <U2"),
        ("half_success", r"'success' must be booleans.* got dtype float64"),
        ("text_q", r"'q' must be a \(\d+, 4\) float array, got dtype <U1"),
        ("fractional_landmarks", r"'landmarks' must be a sequence of observation indices"),
        ("nested_landmarks", r"'landmarks' must be a sequence of observation indices"),
        ("late_episode", r"'landmark_episodes' must be a mapping .* got 3: 3"),
        ("unknown_landmark_episode", r"'landmark_episodes' must be a mapping .* got 4: 0"),
    ],
)
def test_plugin_output_breaking_its_contract_is_refused(plugin_module, function, message):
    with pytest.raises(LandmarkRLError) as error:
        _run(plugin_module, function)
    text = _one_line(error)
    assert text.startswith(f"plug-in '{plugin_module}:{function}': ")
    assert re.search(message, text), text


def test_plugin_steps_at_the_cap_are_accepted_and_landmark_episodes_kept(plugin_module):
    assert _run(plugin_module, "at_cap").steps.tolist() == [50, 50, 50]
    result = _run(plugin_module, "with_episodes")
    assert result.landmarks.tolist() == [1, 3]
    assert result.landmark_episodes == {3: 1}


# ------------------------------------------------- plug-in landmarks in Figure 5 and the timeline
_IDENTIFYING_PLUGIN = textwrap.dedent(
    """
    import numpy as np

    def spotter(model, *, params, episodes, rng, seed):
        # One true landmark identified after episode 2, one false one without an episode.
        true = int(model.landmark_observations[0])
        false = int(next(o for o in range(model.n_observations)
                         if o not in set(model.landmark_observations.tolist())))
        return {"steps": np.full(episodes, 5), "returns": np.zeros(episodes),
                "landmarks": [true, false], "landmark_episodes": {true: 2}}
    """
)


def test_figure5_bars_include_a_plugin_that_identifies():
    # Figure 5 drew MDD and DDCF only: a plug-in's precision and recall were in the table alone.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from landmark_rl.report.plots import _bars

    cell = {"mean": 0.5, "ci_low": 0.4, "ci_high": 0.6}
    nan_cell = {"mean": float("nan")}
    rows = [
        {"domain": "map_a", "algorithm": "sarsa_landmark_ddcf", "precision": cell},
        {"domain": "map_a", "algorithm": "spotter", "precision": cell},
        {"domain": "map_a", "algorithm": "no_values", "precision": nan_cell},
    ]
    fig, ax = plt.subplots()
    try:
        _, values = _bars(ax, rows, "precision", legend=False)
        assert ax.get_legend_handles_labels()[1] == ["DDCF", "spotter"]
        assert values == [0.5, 0.5]
        # The plug-in's colour may be a built-in's: its bars are hatched, the built-ins' not.
        hatches = [patch.get_hatch() for patch in ax.patches]
        assert hatches == [None, "//"]
    finally:
        plt.close(fig)


def test_plugin_landmarks_are_in_the_timeline_and_figure5(tmp_path, monkeypatch):
    from landmark_rl.experiments import load_spec, run_sweep
    from landmark_rl.report.build import build_report, write_report

    module = "probe_session9_spotter"
    (tmp_path / f"{module}.py").write_text(_IDENTIFYING_PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    examples = __import__("pathlib").Path(__file__).resolve().parents[1] / "examples"
    (tmp_path / "two_rooms.map").write_text((examples / "two_rooms.map").read_text())
    (tmp_path / "spec.toml").write_text(
        textwrap.dedent(
            f"""
            name = "spotting"
            root_seed = 3
            runs = 2
            oracles = false
            domains = ["two_rooms.map"]
            algorithms = ["sarsa_landmark_ddcf", "{module}:spotter"]

            [episodes]
            "two_rooms.map" = 20

            [learning]
            max_steps = 100
            """
        )
    )
    try:
        spec = load_spec(tmp_path / "spec.toml")
        outcome = run_sweep(spec, tmp_path / "results", workers=1, progress=False)
        assert outcome.complete and not outcome.errors
        spec_dir = tmp_path / "results" / spec.spec_hash
        content = build_report(spec_dir).to_dict()
        timeline = {r["algorithm"]: r for r in content["identification_timeline"]}
        assert set(timeline) == {"sarsa_landmark_ddcf", "spotter"}
        row = timeline["spotter"]
        assert [e[1] for e in row["true"]] == [2, 2]  # both runs, after episode 2
        assert row["false"] == [] and row["undated"] == {"true": 0, "false": 2}
        assert row["median_episode_true"] == 2.0
        md = write_report(spec_dir, tmp_path / "report").read_text()
        section = md.split("## When landmarks are identified", 1)[1].split("\n## ", 1)[0]
        assert "| spotter | 2 | 2.00 | 2 (2 without episode) | – |" in section
        assert "counted but has none" in section
        svg = (tmp_path / "report" / "figures" / "figure5_precision_recall.svg").read_text()
        assert "spotter" in svg
        timeline = (tmp_path / "report" / "figures" / "timeline_map_two_rooms.svg").read_text()
        assert "without an episode: 0 true, 2 false" in timeline
    finally:
        sys.modules.pop(module, None)


# ------------------------------------------------------------- evaluate: continuous results
@pytest.mark.parametrize("extra", [[], ["--target", "four_rooms"]])
def test_evaluate_of_a_continuous_result_says_why_and_what_instead(tmp_path, capsys, extra):
    # It said "greedy evaluation needs a FinitePOMDP target (not a gymnasium.Env)" of a
    # CartPole result, naming neither the continuous env nor what to do instead; with --target
    # it played the table of observation bins on another model's observations.
    import dataclasses

    import landmark_rl as lrl
    from landmark_rl.cli import main

    learned = lrl.learn("four_rooms", "sarsa_lambda", episodes=3, seed=0, progress=False)
    continuous = dataclasses.replace(learned, domain="gym:CartPole-v1", target="gym:CartPole-v1")
    path = continuous.save(tmp_path / "cartpole.npz")
    assert main(["evaluate", str(path), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith(f"error: {path}: learned on gym:CartPole-v1")
    assert "a continuous env discretised into bins" in err
    assert "use the run's last episodes instead" in err


def test_evaluate_of_a_tabular_gym_result_still_runs(tmp_path, capsys):
    import landmark_rl as lrl
    from landmark_rl.cli import main

    learned = lrl.learn("gym:FrozenLake-v1", "sarsa_lambda", episodes=3, seed=0, progress=False)
    path = learned.save(tmp_path / "lake.npz", target="gym:FrozenLake-v1")
    assert main(["evaluate", str(path), "--episodes", "3"]) == 0
    assert "greedy mean steps" in capsys.readouterr().out


# ------------------------------------------------------- compare: readable labels across sweeps
def _tiny_spec(name: str, episodes: int) -> str:
    return textwrap.dedent(
        f"""
        name = "{name}"
        root_seed = 1
        runs = 2
        oracles = false
        domains = ["four_rooms"]
        algorithms = ["sarsa_lambda"]

        [episodes]
        four_rooms = {episodes}
        """
    )


def test_compare_labels_sweeps_by_spec_name_and_hash_only_when_names_clash(tmp_path, capsys):
    # Every entry was "<12 hex digits>/sarsa_lambda": which sweep is which was not readable.
    import json

    from landmark_rl.cli import main
    from landmark_rl.experiments import parse_spec, run_sweep

    root = tmp_path / "results"
    hashes = {}
    for name, episodes in (("alpha", 4), ("alpha", 5), ("beta", 6)):
        spec = parse_spec(_tiny_spec(name, episodes), source=f"{name}.toml")
        assert run_sweep(spec, root, workers=1, progress=False).complete
        hashes[(name, episodes)] = spec.spec_hash
    capsys.readouterr()
    assert main(["compare", str(root), "--json"]) == 0
    entries = json.loads(capsys.readouterr().out)["entries"]
    assert sorted(entries) == sorted(
        [
            f"alpha@{hashes[('alpha', 4)]}/sarsa_lambda",
            f"alpha@{hashes[('alpha', 5)]}/sarsa_lambda",
            "beta/sarsa_lambda",
        ]
    )
    beta, other = root / hashes[("beta", 6)], root / hashes[("alpha", 4)]
    assert main(["compare", str(beta), str(other), "--json"]) == 0
    entries = json.loads(capsys.readouterr().out)["entries"]
    assert sorted(entries) == ["alpha/sarsa_lambda", "beta/sarsa_lambda"]


# ------------------------------------------------------------------------------ spec values
@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('domains = "maps/mine.map"', r"'domains' must be a non-empty list of strings, got "
         r"'maps/mine.map'; each one of: four_rooms, .*a \.map file, a \.POMDP file, generate:"),
        ("domains = []", r"'domains' must be a non-empty list of strings, got \[\]"),
        ("domains = [1]", r"'domains' must be a non-empty list of strings, got \[1\]"),
    ],
)  # fmt: skip
def test_spec_domains_not_a_list_names_every_target_form(line, message):
    # It said "a non-empty list of names from: four_rooms, …" (the five domains only), as if a
    # .map file or a generate: TARGET were not allowed.
    from landmark_rl.experiments import parse_spec

    text = f'name = "a"\nroot_seed = 1\nruns = 2\n{line}\nalgorithms = ["sarsa_lambda"]\n'
    with pytest.raises(LandmarkRLError) as error:
        parse_spec(text, source="s.toml")
    assert re.search(message, _one_line(error))


@pytest.mark.parametrize("line", ['algorithms = "sarsa_lambda"', "algorithms = []"])
def test_spec_algorithms_not_a_list_names_the_plugin_form(line):
    from landmark_rl.experiments import parse_spec

    text = f'name = "a"\nroot_seed = 1\nruns = 2\ndomains = ["four_rooms"]\n{line}\n'
    with pytest.raises(LandmarkRLError) as error:
        parse_spec(text, source="s.toml")
    text = _one_line(error)
    assert "'algorithms' must be a non-empty list of strings" in text
    assert text.endswith("a plug-in module:function")


# ------------------------------------------------------------------------------ interruptions
def test_ctrl_c_while_the_cli_starts_is_one_line(monkeypatch, capsys):
    # A Ctrl-C while the commands' modules import (numba, scipy: the first second) printed a
    # KeyboardInterrupt traceback.
    import landmark_rl.cli as cli

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "build_parser", interrupted)
    assert cli.main(["domains"]) == 130
    assert capsys.readouterr().err == "interrupted\n"


def test_interrupted_cpu_pass_child_is_stopped_quietly(tmp_path, monkeypatch):
    # The CPU pass's child process shared the command's process group: Ctrl-C reached it too and
    # it printed its own KeyboardInterrupt traceback below the command's "interrupted".
    from landmark_rl.experiments import cpu_pass

    calls: list[str] = []

    class Child:
        def __init__(self, command, **kwargs):
            calls.append(f"session={kwargs.get('start_new_session')}")
            self.waits = 0

        def wait(self):
            self.waits += 1
            if self.waits == 1:
                raise KeyboardInterrupt
            return -15

        def terminate(self):
            calls.append("terminate")

    monkeypatch.setattr(cpu_pass, "load", lambda *a, **k: None)
    monkeypatch.setattr(cpu_pass, "_discovery_records", lambda spec_dir: [object()])
    monkeypatch.setattr(cpu_pass.subprocess, "Popen", Child)
    with pytest.raises(KeyboardInterrupt):
        cpu_pass.run_cpu_pass(tmp_path)
    assert calls == ["session=True", "terminate"]


def test_cpu_pass_stopped_by_its_command_ends_without_a_traceback(tmp_path, monkeypatch, capsys):
    from landmark_rl.experiments import cpu_pass

    def stopped(*args, **kwargs):
        raise KeyboardInterrupt  # what the SIGTERM handler raises

    monkeypatch.setattr(cpu_pass, "measure", stopped)
    assert cpu_pass.main([str(tmp_path), "--quiet"]) == 143
    assert "Traceback" not in capsys.readouterr().err


def test_interrupted_sweep_is_reachable_by_its_name_for_report(tmp_path, monkeypatch, capsys):
    # results/<name> was linked only after the report of a finished sweep: after a Ctrl-C,
    # `report results/<name>` (getting-started's command) said "no such results directory".
    import landmark_rl.experiments as experiments
    from landmark_rl.cli import main

    real = experiments.run_sweep

    def interrupted_after_the_runs(*args, **kwargs):
        outcome = real(*args, **kwargs)
        outcome.interrupted = True
        return outcome

    monkeypatch.setattr(experiments, "run_sweep", interrupted_after_the_runs)
    (tmp_path / "cut.toml").write_text(_tiny_spec("cut", 4))
    out = tmp_path / "results"
    assert main(["reproduce", "--spec", str(tmp_path / "cut.toml"), "--out", str(out),
                 "--no-progress"]) == 130  # fmt: skip
    err = capsys.readouterr().err
    assert f"`landmark-rl report {out / 'cut'}` reports the runs stored so far" in err
    assert (out / "cut").is_symlink() and (out / "cut" / "manifest.json").exists()
    monkeypatch.setattr(experiments, "run_sweep", real)
    assert main(["report", str(out / "cut"), "--no-progress"]) == 0
    assert (out / "cut" / "report.md").exists()


def test_run_unknown_algorithm_lists_every_entry_it_takes(capsys):
    # The list came from the learners alone: sarsa_window_3, sarsa_landmark_mdd_improved and
    # sarsa_landmark_shaped, which --algorithm takes, were missing from it.
    from landmark_rl.cli import main
    from landmark_rl.paper import ALGORITHMS

    assert main(["run", "four_rooms", "--algorithm", "sarsa_lamda", "--episodes", "2"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --algorithm: unknown algorithm 'sarsa_lamda'; expected one of")
    listed = err.rpartition("expected one of ")[2].split(", ")
    assert listed == [a.name for a in ALGORITHMS]
    assert {"sarsa_window_3", "sarsa_landmark_mdd_improved", "sarsa_landmark_shaped"} <= set(listed)


# ------------------------------------------------------------------ plug-ins that fail to run
_FAILING_PLUGIN = textwrap.dedent(
    """
    def broken(model, *, params, episodes, rng, seed):
        return 1 / 0

    def old_signature(model, episodes):
        return {}
    """
)


@pytest.mark.parametrize(
    ("function", "message"),
    [
        # Was "task four_rooms/broken runs 0..0 failed: ZeroDivisionError: division by zero":
        # nothing said the plug-in's code had raised, nor where.
        ("broken", r"plug-in '{m}:broken' raised ZeroDivisionError: division by zero \(at "
         r"{m}\.py:3; call it directly for the traceback\)"),
        # Was "TypeError: old_signature() got an unexpected keyword argument 'params'".
        ("old_signature", r"plug-in '{m}:old_signature': cannot be called as f\(model, \*, "
         r"params, episodes, rng, seed\)"),
    ],
)  # fmt: skip
def test_plugin_that_fails_says_it_was_the_plugin(tmp_path, monkeypatch, capsys, function, message):
    from landmark_rl.cli import main

    module = "probe_session9_failing"
    (tmp_path / f"{module}.py").write_text(_FAILING_PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    spec = _tiny_spec("failing", 3).replace('["sarsa_lambda"]', f'["{module}:{function}"]')
    (tmp_path / "spec.toml").write_text(spec)
    try:
        args = ["reproduce", "--spec", str(tmp_path / "spec.toml"), "--out",
                str(tmp_path / "out"), "--no-progress"]  # fmt: skip
        assert main(args) == 2
    finally:
        sys.modules.pop(module, None)
    errors = [line for line in capsys.readouterr().err.splitlines() if line.startswith("error:")]
    assert len(errors) == 1
    assert re.search(message.format(m=module), errors[0]), errors[0]
    assert "LandmarkRLError" not in errors[0]


# ------------------------------------------------------------------------- store run files
@pytest.mark.parametrize("content", [b"garbage\n", b""])
def test_run_file_that_is_not_a_zip_is_not_called_pickled(tmp_path, content):
    # A text file among the runs was reported as "This file contains pickled (object) data. If
    # you trust the file you can load it unsafely ...": advice to unpickle a file of garbage.
    from landmark_rl.experiments.store import CorruptRunError, read_run

    path = tmp_path / "run_0000.npz"
    path.write_bytes(content)
    with pytest.raises(CorruptRunError) as error:
        read_run(path)
    text = _one_line(error)
    assert text == f"{path}: unreadable run file (not a zip archive)"
    assert "pickle" not in text


def test_evaluate_on_a_continuous_target_says_it_has_no_model(tmp_path, capsys):
    # It said "gym:CartPole-v1: greedy evaluation needs a FinitePOMDP target (not a
    # gymnasium.Env)", without naming --target or what it takes.
    import landmark_rl as lrl
    from landmark_rl.cli import main

    learned = lrl.learn("four_rooms", "sarsa_lambda", episodes=3, seed=0, progress=False)
    path = learned.save(tmp_path / "rooms.npz", target="four_rooms")
    assert main(["evaluate", str(path), "--target", "gym:CartPole-v1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "error: --target gym:CartPole-v1: a continuous env discretised into bins has no model "
        "to play a policy on; expected a domain, .map, .POMDP or tabular gym: TARGET"
    )


def test_timeline_axis_ends_at_the_run_when_it_is_shorter_than_identification(monkeypatch):
    # A 60-episode run drew its timeline on 0..200 (the identification horizon): episodes that
    # do not exist.
    import matplotlib

    matplotlib.use("Agg")
    from landmark_rl.report import diagnostics

    limits = []

    def keep(fig, directory, name):
        limits.extend(ax.get_xlim() for ax in fig.axes)
        return []

    monkeypatch.setattr(diagnostics, "save", keep)
    row = {"domain": "map_a", "algorithm": "sarsa_landmark_ddcf", "runs": [0], "true": [[0, 5, 1]],
           "false": [], "median_episode_true": 5.0, "median_episode_false": None}  # fmt: skip
    spec = {"discovery": {"episodes": 200}, "episodes": {"map_a": 60, "map_b": 500}}
    content = {"identification_timeline": [row, {**row, "domain": "map_b"}], "spec": spec}
    diagnostics.timeline_figures(content, None)
    assert limits == [(0.0, 60.0), (0.0, 200.0)]


def test_learn_with_a_seed_that_is_not_a_number_is_one_error():
    # learn(seed="a") raised int()'s bare ValueError before the seed was checked.
    import landmark_rl as lrl

    with pytest.raises(LandmarkRLError) as error:
        lrl.learn("four_rooms", "sarsa_lambda", episodes=2, seed="a", progress=False)
    assert _one_line(error) == (
        "seed: expected an int, a numpy SeedSequence or a Generator, got 'a'"
    )


def test_evaluate_in_python_on_a_live_gym_result_says_what_to_read_instead():
    # result.evaluate() on a result learned on a live env said only "needs a FinitePOMDP target
    # (not a gymnasium.Env)", without saying what to use.
    import landmark_rl as lrl

    learned = lrl.learn("gym:CartPole-v1", "sarsa_lambda", episodes=2, seed=0, progress=False)
    with pytest.raises(LandmarkRLError) as error:
        learned.evaluate(episodes=1)
    text = _one_line(error)
    assert "has no model to play the policy on" in text
    assert "result.steps" in text


def test_timeline_title_clears_the_panel_titles(monkeypatch):
    # The figure title ("Identification timeline: ...") touched the panels' titles.
    import matplotlib

    matplotlib.use("Agg")
    from landmark_rl.report import diagnostics

    gaps = []

    def keep(fig, directory, name):
        renderer = fig.canvas.get_renderer()
        top = fig._suptitle.get_window_extent(renderer)
        for ax in fig.axes:
            gaps.append(top.y0 - ax.title.get_window_extent(renderer).y1)
        return []

    monkeypatch.setattr(diagnostics, "save", keep)
    row = {"domain": "map_a", "algorithm": "sarsa_landmark_ddcf", "runs": [0], "true": [[0, 5, 1]],
           "false": [], "median_episode_true": 5.0, "median_episode_false": None}  # fmt: skip
    spec = {"discovery": {"episodes": 200}, "episodes": {"map_a": 60}}
    content = {"identification_timeline": [row, {**row, "algorithm": "sarsa_landmark_mdd"}],
               "spec": spec}  # fmt: skip
    diagnostics.timeline_figures(content, None)
    assert len(gaps) == 2
    assert min(gaps) >= 4  # pixels of clear space between the two titles
