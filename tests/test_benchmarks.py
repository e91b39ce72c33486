"""The benchmarks' own machinery: the roofline's counting twin, the floors, where they write.

The numbers of ``make bench`` rest on these: the counting twin must count exactly the
reference's Q additions (and those that change a value), the floors must simulate the kernels'
episodes, and no benchmark may write into the checkout unless told to.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
sys.path.insert(0, str(BENCHMARKS))

import kernel_floor  # noqa: E402
import reproduce  # noqa: E402
import roofline  # noqa: E402
import size_sweep  # noqa: E402

from landmark_rl.agents import LearningParams  # noqa: E402
from landmark_rl.agents.kernels import run_with_params  # noqa: E402
from landmark_rl.agents.params import RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK  # noqa: E402
from landmark_rl.agents.reference import reference_run  # noqa: E402
from landmark_rl.domains import load_domain  # noqa: E402
from landmark_rl.experiments import load_packaged_spec  # noqa: E402
from landmark_rl.model import FinitePOMDP, Presentation  # noqa: E402

RULES = (RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK)


def small_pomdp(seed: int) -> FinitePOMDP:
    """Stochastic transitions and observations, a rare goal: long episodes, revisited pairs."""
    rs = np.random.default_rng(seed)
    A, S, O = 3, 6, 4
    T = rs.random((A, S, S)) + 0.05
    T[:, :, S - 1] = 0.01
    T[:, S - 1, :] = 0.0
    T[:, S - 1, S - 1] = 1.0
    T /= T.sum(axis=2, keepdims=True)
    Ob = rs.random((A, S, O)) + 1e-3
    Ob /= Ob.sum(axis=2, keepdims=True)
    R = np.zeros((A, S, S))  # 0 off the goal: δ = 0 until Q moves, additions that change nothing
    R[:, :, S - 1] = 1.0
    terminal = np.zeros(S, dtype=bool)
    terminal[S - 1] = True
    start = np.r_[np.ones(S - 1), 0.0] / (S - 1)
    return FinitePOMDP(T, Ob, R, start, terminal, presentation=Presentation(f"small{seed}"))


@pytest.fixture(scope="module")
def four_rooms():
    return load_domain("four_rooms")


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("cutoff", [0.0, 1e-6])
def test_counting_twin_counts_exactly_the_references_additions(four_rooms, rule, cutoff):
    params = LearningParams(max_steps=400, trace_cutoff=cutoff)
    epsilons = params.epsilons(2000)[:3]
    mask = four_rooms.designer_landmark_mask
    counts: dict[str, int] = {}
    steps, _, _, q_ref = reference_run(
        four_rooms, rule, params, mask, epsilons, np.random.default_rng(5), counts=counts
    )
    twin_steps, additions, changed, q = roofline.counting_run(
        four_rooms, rule, params, mask, epsilons, 5
    )
    np.testing.assert_array_equal(twin_steps, steps)
    np.testing.assert_array_equal(q.view(np.int64), q_ref.view(np.int64))
    assert (additions, changed) == (counts["additions"], counts["changed_additions"])
    assert 0 < changed <= additions


@pytest.mark.parametrize("seed", range(4))
def test_counting_twin_on_random_pomdps_and_unchanged_additions_exist(seed):
    # Reward 0 off the goal: until the goal's value spreads, δ = 0 and the additions change
    # nothing, so the "changed" count is strictly below the additions performed.
    model = small_pomdp(seed)
    params = LearningParams(alpha=0.5, gamma=0.95, lam=0.9, max_steps=300)
    epsilons = params.epsilons(40)
    landmark = np.array([True, False, False, False])
    for rule in RULES:
        counts: dict[str, int] = {}
        _, _, _, q_ref = reference_run(
            model, rule, params, landmark, epsilons, np.random.default_rng(seed), counts=counts
        )
        _, additions, changed, q = roofline.counting_run(
            model, rule, params, landmark, epsilons, seed
        )
        np.testing.assert_array_equal(q.view(np.int64), q_ref.view(np.int64))
        assert (additions, changed) == (counts["additions"], counts["changed_additions"])
        assert changed < additions


def test_floor_runs_the_kernels_episodes_on_a_fixed_q(four_rooms):
    # On a Q that learning cannot move (|Q| ≥ 0.1 and α = 1e-300: every addition rounds to
    # nothing) a kernel's episodes are the floor's; the rounding makes ties.
    params = LearningParams(alpha=1e-300, max_steps=300)
    rs = np.random.default_rng(0)
    q = -0.1 - np.round(rs.random((four_rooms.n_observations, four_rooms.n_actions)), 1)
    epsilons = params.epsilons(200)[:20]
    mask = four_rooms.designer_landmark_mask
    empty = np.empty(0, dtype=np.int64)
    for rule in RULES:
        learned = q.copy()
        batch = run_with_params(
            four_rooms, rule, params, learned, mask, epsilons, np.random.default_rng(3)
        )
        floor_steps = kernel_floor.floor_kernel(
            np.random.default_rng(3), four_rooms.kernel_arrays, mask, q.reshape(-1), epsilons,
            rule, params.alpha, params.gamma, params.lam, params.max_steps, 0.0, empty, empty,
        )[0]  # fmt: skip
        np.testing.assert_array_equal(floor_steps, batch.steps)
        np.testing.assert_array_equal(learned, q)


def test_roofline_adds_the_additions_to_the_floor():
    # 100 M steps/s is 10 ns a step; 20 additions at 0.5 ns add 10 ns: 50 M steps/s.
    assert roofline.roofline_steps_per_second(100e6, 20.0, 0.5) == pytest.approx(50e6)
    assert roofline.addition_cost_ns(n=16, repeats=1000, trials=1) > 0.0


def test_size_sweep_writes_its_plot_only_into_a_temporary_directory(tmp_path, monkeypatch):
    lengths = []

    def fake_measure(rooms, episodes, max_steps=size_sweep.MAX_STEPS):
        lengths.append(max_steps)
        states = 404 if rooms == 0 else size_sweep.states_of(rooms)
        return {
            "name": "four_rooms" if rooms == 0 else f"{rooms}x{rooms} rooms", "rooms": rooms,
            "states": states, "observations": 40, "load_seconds": 0.1, "base_mib": 1.0,
            "load_peak_mib": 1.0, "peak_mib": 1.0, "episodes": episodes,
            "steps": episodes * max_steps, "mean_episode_steps": float(max_steps),
            "steps_per_second": 1e6, "identification_seconds_per_episode": 1e-3,
            "learn_wall_seconds": 1.0,
        }  # fmt: skip

    before = sorted(p for p in BENCHMARKS.rglob("*") if "__pycache__" not in p.parts)
    monkeypatch.setattr(size_sweep, "measure", fake_measure)
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    assert size_sweep.main(["--max-states", "20000", "--episodes", "2"]) == 0
    after = sorted(p for p in BENCHMARKS.rglob("*") if "__pycache__" not in p.parts)
    assert after == before, "the size sweep wrote into the checkout"
    (made,) = tmp_path.glob("size-sweep-*")
    assert sorted(p.name for p in made.iterdir()) == ["size_sweep.png", "size_sweep.svg"]
    # Every map, four_rooms included, at the same episode length.
    assert set(lengths) == {size_sweep.MAX_STEPS} and len(lengths) == 4


def test_size_sweep_learns_every_map_at_the_same_episode_length():
    row = size_sweep.measure(0, 2, max_steps=30)
    assert row["steps"] == 2 * 30  # ε = 1 on four_rooms: both episodes truncated at 30 steps
    assert row["mean_episode_steps"] == 30.0


def test_reproduce_estimate_counts_every_entrys_runs_and_its_oracle_runs():
    spec = load_packaged_spec("paper")
    rows = []
    for domain in spec.domains:
        for algorithm in spec.algorithms:
            with_oracles = algorithm in reproduce.oracle_entries(spec)
            rows.append(
                {
                    "domain": domain, "algorithm": algorithm, "cpu_seconds": 3.0 if
                    with_oracles else 1.0, "oracle_cpu_seconds": 2.0 if with_oracles else 0.0,
                    "has_oracles": with_oracles,
                }
            )  # fmt: skip
    n_oracle = sum(
        reproduce.has_oracles(spec, run)
        for a in reproduce.oracle_entries(spec)
        for run in range(spec.runs_of(a))
    ) * len(spec.domains)
    expected = sum(spec.runs_of(a) for a in spec.algorithms) * len(spec.domains) + 2 * n_oracle
    assert reproduce.estimate_cpu(rows, spec) == pytest.approx(expected)
    assert reproduce.sample_runs(50, 1) == [0]
    assert reproduce.sample_runs(50, 3) == [0, 24, 49]
    assert reproduce.sample_runs(20, 50) == list(range(20))


TINY_SPEC = """
name = "tiny"
root_seed = 7
seeding = "common"
oracles = 1
runs = 2
domains = ["four_rooms"]
algorithms = ["sarsa_lambda", "sarsa_landmark", "sarsa_landmark_mdd", "sarsa_landmark_none",
              "sarsa_state", "qmdp"]
entry_runs = { qmdp = 1 }
[episodes]
four_rooms = 40
[discovery]
episodes = 10
[sweep]
algorithm = "sarsa_lambda"
runs = 1
lam = [0.0]
[layouts]
four_rooms = [2, 1]
"""


@pytest.fixture(scope="module")
def tiny_store(tmp_path_factory):
    """A freshly swept tiny spec: every class of entry, oracles, the λ sweep, two layouts."""
    from landmark_rl.experiments.runner import run_sweep
    from landmark_rl.experiments.spec import parse_spec

    root = tmp_path_factory.mktemp("sweep")
    spec = parse_spec(TINY_SPEC, source="tiny.toml")
    (root / "tiny.toml").write_text(TINY_SPEC)
    run_sweep(spec, root / "results", workers=1, progress=False)
    return root / "results" / spec.spec_hash


def _files(directory: Path) -> list[tuple[str, int, int]]:
    return sorted(
        (str(p), p.stat().st_size, p.stat().st_mtime_ns)
        for p in directory.rglob("*")
        if p.is_file()
    )


def test_sweep_limit_sums_are_the_runs_steps_and_cpu_priced_by_their_groups(
    tiny_store, tmp_path, capsys
):
    import sweep_limit

    from landmark_rl.experiments.store import iter_records

    before = _files(tiny_store)
    out = tmp_path / "limit.json"
    assert sweep_limit.main(["--store", str(tiny_store), "--layouts-per-family", "1",
                             "--json", str(out)]) == 0  # fmt: skip
    assert _files(tiny_store) == before, "the benchmark wrote into the store"
    printed = capsys.readouterr().out
    assert "every entry at its limit" in printed and "/10 min" in printed
    result = json.loads(out.read_text())
    assert result["classes"] == {
        "sarsa_lambda": "sarsa_lambda", "sarsa_lambda+lam+0.0": "sarsa_lambda",
        "sarsa_landmark": "sarsa_landmark", "sarsa_landmark_mdd": "discovery",
        "sarsa_landmark_none": "sarsa_landmark_none", "sarsa_state": "sarsa_state",
        "qmdp": "other",
    }  # fmt: skip
    groups = {(g["model"], g["algorithm"]): g for g in result["groups"]}
    layouts = sorted({m for m, _ in groups if m != "four_rooms"})
    assert len(layouts) == 1  # one of the two layouts measured, the other extrapolated
    for g in groups.values():
        # Outside discovery, the measured workload is the stored run's, episode for episode.
        assert g["replayed"] is (None if g["klass"] == "discovery" else True)
        assert g["limit_ns"] > 0 and g["kernel_ns"] > 0
        if g["klass"] != "other":
            assert g["limit_ns"] == pytest.approx(
                g["floor_ns"] + g["changed_per_step"] * result["totals"]["addition_ns"]
            )
    # The hand computation: every stored run, priced by its own group or its layout family's.
    stored = limit = absolute = non_learning = 0.0
    runs = 0
    factors = []
    for address, record in iter_records(tiny_store, layouts=None):
        key = (address.domain, address.algorithm)
        peer = groups.get(key) or groups[(layouts[0], address.algorithm)]
        d, t = record.data, record.timing
        oracle = {tuple(d[k]) for k in d if k.startswith("oracle_") and k.endswith("_steps")}
        steps = int(d["steps"].sum()) + sum(sum(s) for s in oracle)
        cpu = t["learning_cpu_seconds"] + t.get("oracle_cpu_seconds", 0.0)
        stored += cpu
        limit += cpu * peer["limit_ns"] / peer["kernel_ns"]
        absolute += steps * peer["limit_ns"] * 1e-9
        non_learning += t["run_cpu_seconds"] - t["learning_cpu_seconds"] + t["greedy_cpu_seconds"]
        runs += 1
        if key in groups and groups[key]["replayed"] and address.run == 0:
            measured = groups[key]["kernel_ns"] * groups[key]["sample_steps"] * 1e-9
            factors.append(t["learning_cpu_seconds"] / measured)
    totals = result["totals"]
    assert totals["runs"] == runs == 20
    assert totals["learning_cpu_stored"] == pytest.approx(stored)
    assert totals["learning_cpu_limit_scaled"] == pytest.approx(limit)
    assert totals["learning_cpu_limit_abs"] == pytest.approx(absolute)
    assert totals["non_learning_cpu"] == pytest.approx(non_learning)
    assert totals["wall"]["sweep"]["limit"] == pytest.approx(
        (limit + non_learning) / 2 + totals["cpu_pass_seconds"]
    )
    assert totals["wall"]["sweep"]["current"] == pytest.approx(
        (stored + non_learning) / 2 + totals["cpu_pass_seconds"]
    )
    # At the speed measured here, the store's other seconds divided by its speed factor.
    factor = float(np.median(factors))
    assert len(factors) == 9 and totals["speed_factor"] == pytest.approx(factor)
    assert totals["wall"]["now"]["limit"] == pytest.approx(
        (absolute + non_learning / factor) / 2 + totals["cpu_pass_seconds"] / factor
    )
    assert totals["wall"]["sweep"]["limit"] > 0


def test_sweep_limit_samples_layouts_evenly():
    import sweep_limit

    assert sweep_limit.sample_layouts(list("edcba"), 3) == ["a", "c", "e"]
    assert sweep_limit.sample_layouts(list("ba"), 1) == ["a"]
    assert sweep_limit.sample_layouts(list("ba"), 5) == ["a", "b"]


def test_sweep_limit_sweeps_a_spec_into_a_temporary_directory_it_removes(
    tmp_path, monkeypatch, capsys
):
    import sweep_limit

    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY_SPEC)
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    monkeypatch.setattr("tempfile.tempdir", str(temporary))
    before = sorted(p for p in BENCHMARKS.rglob("*") if "__pycache__" not in p.parts)
    assert sweep_limit.main(["--spec", str(spec), "--layouts-per-family", "1"]) == 0
    printed = capsys.readouterr().out
    assert "20 runs" in printed and "measured sweep wall" in printed
    assert list(temporary.iterdir()) == []
    after = sorted(p for p in BENCHMARKS.rglob("*") if "__pycache__" not in p.parts)
    assert after == before, "the benchmark wrote into the checkout"


def test_sweep_limit_refuses_a_directory_that_is_no_store_in_one_line(tmp_path, capsys):
    import sweep_limit

    assert sweep_limit.main(["--store", str(tmp_path)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("error: ") and "manifest.json" in line


def test_discovery_presets_prints_a_table_per_family_with_cpu_against_paper(capsys, tmp_path):
    import discovery_presets

    out_json = tmp_path / "rows.json"
    maps = (("rooms_row", 0), ("equal_rooms_row", 0))
    discovery_presets.SETS["two_kinds"] = maps
    try:
        discovery_presets.main(
            ["--set", "two_kinds", "--seeds", "1", "--episodes", "60",
             "--presets", "paper,improved", "--json", str(out_json)]
        )  # fmt: skip
    finally:
        del discovery_presets.SETS["two_kinds"]
    text = capsys.readouterr().out
    assert "rooms_row (1 maps)" in text and "equal_rooms_row (1 maps)" in text
    rows = json.loads(out_json.read_text())
    assert [row["map"] for row in rows] == ["rooms_row/0", "equal_rooms_row/0"]
    for row in rows:
        assert set(row["cpu"]) == {"mdd/paper", "ddcf/paper", "mdd/improved", "ddcf/improved"}
        assert all(cpu > 0 for cpus in row["cpu"].values() for cpu in cpus)
    summary = discovery_presets.summarise(rows, "ddcf/improved")
    expected = np.mean(
        [row["cpu"]["ddcf/improved"][0] / row["cpu"]["ddcf/paper"][0] for row in rows]
    )
    assert summary["cpu_x_paper"] == pytest.approx(expected)
    assert discovery_presets.summarise(rows, "ddcf/paper")["cpu_x_paper"] == 1.0
    assert "cpu_x_paper" not in discovery_presets.summarise(rows, "sarsa_landmark")
