"""The report section "Beyond trace cutting" on hand-made paired runs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from landmark_rl.agents import LearningParams, learn
from landmark_rl.domains import generator
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import domain_index
from landmark_rl.report.beyond import (
    BEST_MEMORY_BASELINE,
    MEMORY_ACCEPTANCE_SHARE,
    beyond_table,
    generated_summary,
    generated_table,
    memory_acceptance,
    parse_generated_spec,
    render_generated_markdown,
    render_markdown,
)
from landmark_rl.report.results import Results, RunSummary


def _runs(domain, algorithm, values):
    return [
        RunSummary(domain, algorithm, run, float(v), 0.0, np.zeros(1))
        for run, v in enumerate(values)
    ]


def test_verdicts_follow_the_holm_adjusted_paired_test():
    rs = np.random.default_rng(0)
    base = 100 + rs.normal(0, 5, size=12)
    summaries = (
        _runs("four_rooms", "sarsa_landmark_none", base)
        + _runs("four_rooms", "sarsa_landmark", base + rs.normal(0, 0.5, size=12))
        + _runs("four_rooms", "sarsa_landmark_memory", base * 0.5 + rs.normal(0, 0.5, size=12))
        + _runs("four_rooms", "q_lambda", base * 2.0)
    )
    rows = beyond_table(Results(summaries))
    verdict = {(r["entry"], r["reference"]): r["verdict"] for r in rows}
    assert verdict[("sarsa_landmark_memory", "sarsa_landmark_none")] == "faster"
    assert verdict[("q_lambda", "sarsa_landmark")] == "slower"
    assert all(r["p_holm"] >= r["p_value"] for r in rows)
    assert ("sarsa_landmark", "sarsa_landmark_none") not in verdict  # not a new entry
    text = "\n".join(render_markdown(rows))
    assert "## Beyond trace cutting" in text and "faster than" in text and "slower than" in text


def test_no_new_entry_no_section():
    summaries = _runs("four_rooms", "sarsa_landmark_none", [1.0, 2.0, 3.0])
    assert render_markdown(beyond_table(Results(summaries))) == []


# ------------------------------------------------------------------- generated map families

REPO = Path(__file__).resolve().parents[1]
SHIPPED = REPO / "experiments" / "beyond_generated.toml"


def _script():
    """benchmarks/beyond_generated.py as a module (the runner of the generated-maps spec)."""
    import importlib.util

    module_spec = importlib.util.spec_from_file_location(
        "beyond_generated_script", REPO / "benchmarks" / "beyond_generated.py"
    )
    assert module_spec is not None and module_spec.loader is not None
    script = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(script)
    return script


def _gen_runs(set_name, map_name, landmarks, entry, values):
    return [
        {"set": set_name, "map": map_name, "landmarks": landmarks, "entry": entry, "run": r,
         "mean_steps": float(v)}
        for r, v in enumerate(values)
    ]  # fmt: skip


def test_the_shipped_generated_spec_runs_the_evaluation_sets():
    spec = parse_generated_spec(SHIPPED.read_text(encoding="utf-8"), str(SHIPPED))
    assert spec.sets == ("evaluation", "evaluation_2")
    assert spec.runs == len(generator.EVALUATION_RUN_SEEDS)
    assert set(spec.entries) >= {"sarsa_landmark_memory", "sarsa_landmark_none", "sarsa_window"}
    assert _script().generated_maps("evaluation") == generator.EVALUATION_SET


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ("runs = 0", "'runs' must be a positive integer"),
        ('sets = ["evaluation_3"]', "unknown 'evaluation_3'"),
        ('entries = ["no_such"]', "unknown 'no_such'"),
        ("colour = 1", "unknown key 'colour'"),
        ("[learning]\nalpha = 'x'", "[learning]"),
    ],
)
def test_bad_generated_specs_give_one_line(change, message):
    text = 'root_seed = 1\nruns = 2\nsets = ["design"]\nepisodes = 5\nentries = ["q_lambda"]\n'
    key = change.split(" ")[0]
    text = "\n".join(line for line in text.splitlines() if not line.startswith(key + " "))
    with pytest.raises(LandmarkRLError) as error:
        parse_generated_spec(text + "\n" + change + "\n", "g.toml")
    assert str(error.value).startswith("g.toml: ") and message in str(error.value)
    assert "\n" not in str(error.value)


def test_generated_runs_are_paired_by_run_index(monkeypatch):
    script = _script()
    monkeypatch.setattr(script, "generated_maps", lambda name: (("rooms_row", 3),))
    text = (
        'root_seed = 5\nruns = 2\nsets = ["design"]\nepisodes = 20\n'
        'entries = ["sarsa_landmark_none", "sarsa_landmark_memory_shaped"]\n'
    )
    spec = parse_generated_spec(text, "g.toml")
    rows = script.generated_runs(spec)
    assert [(r["entry"], r["run"]) for r in rows] == [
        ("sarsa_landmark_none", 0), ("sarsa_landmark_none", 1),
        ("sarsa_landmark_memory_shaped", 0), ("sarsa_landmark_memory_shaped", 1),
    ]  # fmt: skip
    model = generator.generate("rooms_row", 3)
    seed = np.random.SeedSequence(5, spawn_key=(domain_index("generated_rooms_row_3"), 1))
    shaped = learn(model, "sarsa_landmark_memory", episodes=20, seed=seed,
                   params=LearningParams(shaping=True), progress=False)  # fmt: skip
    assert rows[3]["mean_steps"] == float(np.mean(shaped.steps))
    assert rows[0]["landmarks"] > 0 and rows[0]["map"] == "rooms_row/3"


def test_generated_verdicts_counts_and_the_acceptance_line():
    rs = np.random.default_rng(1)
    runs = []
    for i in range(4):  # memory clearly faster on 3 maps with landmarks, tied on the fourth
        base = 100 + rs.normal(0, 3, size=6)
        factor = 0.5 if i < 3 else 1.0
        runs += _gen_runs("evaluation", f"m{i}", 2, "sarsa_landmark_none", base)
        runs += _gen_runs("evaluation", f"m{i}", 2, "sarsa_landmark_memory",
                          base * factor + rs.normal(0, 0.3, size=6))  # fmt: skip
    base = 100 + rs.normal(0, 3, size=6)  # no landmarks: left out of the acceptance share
    runs += _gen_runs("evaluation", "m4", 0, "sarsa_landmark_none", base)
    runs += _gen_runs("evaluation", "m4", 0, "sarsa_landmark_memory", base * 2.0)
    table = generated_table(runs)
    verdict = {r["map"]: r["verdict"] for r in table}
    assert [verdict[f"m{i}"] for i in range(5)] == ["faster"] * 3 + [
        "no difference shown",
        "slower",
    ]
    assert all(r["p_holm"] >= r["p_value"] for r in table if r["p_value"] is not None)
    (summary,) = generated_summary(table)
    assert (summary["faster"], summary["slower"], summary["maps"]) == (3, 1, 5)
    (accept,) = memory_acceptance([summary])
    assert accept["maps_with_landmarks"] == 4 and accept["faster"] == 3
    assert accept["met"] is (3 / 4 >= MEMORY_ACCEPTANCE_SHARE)
    text = "\n".join(render_generated_markdown([summary]))
    assert "✓3 ✗1 / 5" in text and "faster on 3 of 4 maps (75%): **met**" in text


def test_the_runner_script_refuses_a_bad_spec_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("root_seed = 1\n", encoding="utf-8")
    assert _script().main([str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and not (tmp_path / "out").exists()


def test_the_best_memory_baseline_is_the_window_with_fewer_steps():
    rs = np.random.default_rng(2)
    base = 100 + rs.normal(0, 5, size=10)
    summaries = (
        _runs("zigzag", "sarsa_window", base * 1.5)
        + _runs("zigzag", "sarsa_window_3", base)
        + _runs("zigzag", "sarsa_landmark_memory", base * 0.5 + rs.normal(0, 0.5, size=10))
        + _runs("four_rooms", "sarsa_window", base)
        + _runs("four_rooms", "sarsa_landmark_memory", base * 2.0)
    )
    rows = {(r["domain"], r["reference"]): r for r in beyond_table(Results(summaries))}
    zig, four = rows[("zigzag", BEST_MEMORY_BASELINE)], rows[("four_rooms", BEST_MEMORY_BASELINE)]
    assert (zig["baseline"], four["baseline"]) == ("sarsa_window_3", "sarsa_window")
    assert zig["reference_mean"] == pytest.approx(base.mean())
    assert (zig["verdict"], four["verdict"]) == ("faster", "slower")
    text = "\n".join(render_markdown(list(rows.values())))
    assert "(k = 3)" in text and "(k = 2)" in text and "/ best memory baseline" in text
    runs = []
    for i, (w2, w3) in enumerate([(1.0, 2.0), (2.0, 1.0)]):
        b = 100 + rs.normal(0, 3, size=4)
        runs += _gen_runs("evaluation", f"m{i}", 1, "sarsa_window", b * w2)
        runs += _gen_runs("evaluation", f"m{i}", 1, "sarsa_window_3", b * w3)
        runs += _gen_runs("evaluation", f"m{i}", 1, "q_lambda", b)
    chosen = {r["map"]: r["baseline"] for r in generated_table(runs)}
    assert chosen == {"m0": "sarsa_window", "m1": "sarsa_window_3"}
