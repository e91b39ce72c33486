"""Robustness over layouts: the layout pools, the [layouts] spec section, its runs and report."""

from __future__ import annotations

import json
import random
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from landmark_rl import paper
from landmark_rl.domains import layout_pools, load_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.runner import run_sweep
from landmark_rl.experiments.spec import DOMAIN_TABLE, domain_index, parse_spec
from landmark_rl.experiments.store import RunRecord, RunStore, iter_records
from landmark_rl.experiments.worker import run_seed
from landmark_rl.report.build import build_report, write_report

REPO = Path(__file__).resolve().parents[1]


def _table1(domain):
    row = paper.PAPER_TABLE1[domain]
    return row["states"], row["actions"], row["observations"], row["landmarks"]


def _counts(model):
    return model.n_states, model.n_actions, model.n_observations, len(model.landmark_states)


# ----------------------------------------------------------------------------- pools


@pytest.mark.parametrize("domain", ["four_rooms", "large_landmark_grid"])
def test_every_member_of_a_shipped_pool_matches_table1(domain):
    members = layout_pools.pool(domain)
    assert len(members) >= 30
    for member in members:
        assert _counts(member.build()) == _table1(domain), member.name


@pytest.mark.parametrize("domain", ["zigzag", "virtual_office", "elevator_escape"])
def test_members_of_a_large_pool_match_table1(domain):
    # Thousands of members: a seeded sample of them, built by the domain's builder.
    members = layout_pools.pool(domain)
    assert len(members) >= 30
    for member in random.Random(0).sample(members, 60):
        model = member.build()
        assert _counts(model) == _table1(domain), member.name
        if domain == "elevator_escape":  # the place rule finds exactly the designed landmarks
            assert set(model.landmark_observations) == set(model.designer_landmarks)
            continue
        # Every doorway is a landmark (with the goals they make up Table 1's count).
        doors = {
            (r, c) for r, row in enumerate(member.rows) for c, ch in enumerate(row) if ch == "D"
        }
        cells = {tuple(int(x) for x in model.layout.positions[s]) for s in model.landmark_states}
        assert doors <= cells, member.name


@pytest.mark.parametrize("domain", layout_pools.POOL_DOMAINS)
def test_the_committed_map_is_left_out_of_its_pool(domain):
    committed = layout_pools.committed_marks(domain)
    members = layout_pools.pool(domain)
    assert all(m.marks != committed for m in members)
    assert len({m.marks for m in members}) == len(members), "duplicates"
    if domain != "elevator_escape":
        for member in random.Random(1).sample(members, 20):  # the marks are those of the rows
            assert layout_pools._marks(member.rows) == member.marks


@pytest.mark.parametrize("domain", ["zigzag", "virtual_office", "elevator_escape"])
def test_the_search_finds_the_committed_map(domain):
    # The exclusion above is not vacuous: the search itself produces the committed map.
    committed = layout_pools.committed_marks(domain)
    generate = layout_pools._GENERATED[domain]
    assert any(marks == committed for marks, _ in generate())
    assert sum(1 for _ in generate()) == len(layout_pools.pool(domain)) + 1


def test_the_shipped_pools_are_what_their_searches_find():
    """The first part of each shipped search, rerun, gives the first part of the shipped data."""
    sys.path.insert(0, str(REPO / "tools"))
    try:
        import make_layout_pools
    finally:
        sys.path.pop(0)
    shipped = {
        d: json.loads((layout_pools.POOL_DATA / f"{d}.json").read_text())["layouts"]
        for d in ("four_rooms", "large_landmark_grid")
    }
    four = make_layout_pools.four_rooms(samples=20_000)["layouts"]
    assert four and shipped["four_rooms"][: len(four)] == four
    large = make_layout_pools.large_landmark_grid(iterations=3000)["layouts"]
    assert large and shipped["large_landmark_grid"][: len(large)] == large


def test_the_shipped_elevator_pool_is_what_its_search_finds():
    """The closure of the committed layout alone (no annealing): its family, placement by
    placement, as shipped (the committed layout first)."""
    sys.path.insert(0, str(REPO / "tools"))
    try:
        import make_layout_pools
    finally:
        sys.path.pop(0)
    shipped = json.loads((layout_pools.POOL_DATA / "elevator_escape.json").read_text())["layouts"]
    family = make_layout_pools.elevator_escape(anneal=False, closure_budget=120)["layouts"]
    assert family[0] == shipped[0]
    # Another layout of the family may be found in another of the square's 8 orientations.
    known = {_elevator_class(layout) for layout in shipped}
    assert all(_elevator_class(layout) in known for layout in family)


def _elevator_class(layout):
    """A layout with its placements, up to the symmetries of the 13×13 map."""
    m = 12
    maps = [
        lambda r, c: (r, c), lambda r, c: (r, m - c), lambda r, c: (m - r, c),
        lambda r, c: (m - r, m - c), lambda r, c: (c, r), lambda r, c: (c, m - r),
        lambda r, c: (m - c, r), lambda r, c: (m - c, m - r),
    ]  # fmt: skip
    images = []
    for f in maps:
        walls = tuple(sorted(f(*x) for x in layout["walls"]))
        elevators = tuple(sorted(f(*x) for x in layout["elevators"]))
        placements = tuple(sorted((*f(a, b), *f(c, d)) for a, b, c, d in layout["placements"]))
        images.append((walls, elevators, placements))
    return min(images)


def test_layout_names_load_as_domains():
    name = layout_pools.layout_name("four_rooms", 17)
    assert name == "four_rooms_layout_017"
    assert layout_pools.parse_layout_name(name) == ("four_rooms", 17)
    assert layout_pools.base_domain(name) == "four_rooms"
    model = load_domain(name)
    assert _counts(model) == _table1("four_rooms")
    assert model.fingerprint != load_domain("four_rooms").fingerprint
    assert layout_pools.parse_layout_name("elevator_escape_layout_001") == ("elevator_escape", 1)
    assert layout_pools.parse_layout_name("maze_layout_001") is None  # no pool
    assert layout_pools.parse_layout_name("four_rooms") is None
    assert layout_pools.parse_layout_name("four_rooms_layout_0017") is None  # one name each
    size = layout_pools.pool_size("four_rooms")
    with pytest.raises(LandmarkRLError, match=f"pool has {size} layouts"):
        load_domain(layout_pools.layout_name("four_rooms", size))


def test_samples_are_prefixes_of_one_fixed_permutation():
    small = layout_pools.sample_layouts("four_rooms", 5)
    large = layout_pools.sample_layouts("four_rooms", 40)
    assert large[:5] == small
    assert len(set(large)) == 40
    assert layout_pools.sample_layouts("four_rooms", 40) == large
    other = layout_pools.sample_layouts("four_rooms", 40, seed=1)
    assert other != large
    with pytest.raises(LandmarkRLError, match="the pool has"):
        layout_pools.sample_layouts("four_rooms", layout_pools.pool_size("four_rooms") + 1)
    with pytest.raises(LandmarkRLError, match="no layout pool"):
        layout_pools.sample_layouts("maze", 1)


# ----------------------------------------------------------------------------- the spec

BASE = """
name = "lay"
root_seed = 5
runs = 2
domains = ["four_rooms", "zigzag"]
algorithms = ["sarsa_lambda", "sarsa_landmark", "sarsa_landmark_none"]
[episodes]
four_rooms = 20
zigzag = 20
"""


def test_a_layouts_section_adds_its_runs_and_its_hash():
    plain = parse_spec(BASE)
    spec = parse_spec(BASE + "[layouts]\nruns = 3\nfour_rooms = 4\nzigzag = 2\n")
    assert "layouts" not in plain.normalised()
    assert spec.normalised()["layouts"] == {"four_rooms": [4, 3], "zigzag": [2, 3]}
    # A domain's own runs per layout; the same sweep written either way is one spec.
    own = parse_spec(BASE + "[layouts]\nruns = 3\nfour_rooms = 4\nzigzag = [2, 1]\n")
    assert own.total_runs == plain.total_runs + (4 * 3 + 2 * 1) * 3
    same = parse_spec(BASE + "[layouts]\nfour_rooms = [4, 3]\nzigzag = [2, 3]\n")
    assert spec.layout_domains == (
        layout_pools.sample_layouts("four_rooms", 4) + layout_pools.sample_layouts("zigzag", 2)
    )
    assert spec.total_runs == plain.total_runs + 6 * 3 * 3
    assert all(spec.episodes[n] == 20 for n in spec.layout_domains)
    assert spec.spec_hash != plain.spec_hash
    assert same.spec_hash == spec.spec_hash
    more = parse_spec(BASE + "[layouts]\nruns = 3\nfour_rooms = 5\nzigzag = 2\n")
    assert more.spec_hash != spec.spec_hash
    # The section round-trips through the TOML a spec writes when it has no text.
    again = parse_spec(type(spec)(**{**spec.__dict__, "text": ""}).to_toml())
    assert again.spec_hash == spec.spec_hash


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ("runs = 3\nmaze = 2", "unknown key 'maze' in [layouts]"),
        ("runs = 3\nvirtual_office = 2", "'virtual_office' is not one of the spec's domains"),
        ("runs = 3\nfour_rooms = 100000", "asks for 100000 layouts, its pool has"),
        ("runs = 3\nfour_rooms = 2.5", "[layouts] 'four_rooms' must be an integer >= 1"),
        ("runs = 3\nfour_rooms = 0", "[layouts] 'four_rooms' must be an integer >= 1"),
        ("runs = 0\nfour_rooms = 2", "[layouts] 'runs' must be an integer >= 1"),
        ("four_rooms = 2", "[layouts] needs 'runs'"),
        ("four_rooms = [2]", "must be a count or [layouts, runs]"),
        ("four_rooms = [2, 0]", "[layouts] [four_rooms] 'runs' must be an integer >= 1"),
        ("runs = 3", "[layouts] names no domain"),
    ],
)
def test_bad_layouts_sections_are_one_line_errors(section, message):
    with pytest.raises(LandmarkRLError) as error:
        parse_spec(BASE + "[layouts]\n" + section + "\n", source="s.toml")
    assert message in str(error.value)
    # The line named is one of the [layouts] table's (its header or a key of it).
    header = BASE.count("\n") + 1
    place = re.match(r"s\.toml:(\d+):\d+: ", str(error.value))
    assert place is not None and header <= int(place[1]) <= header + section.count("\n") + 1
    assert "\n" not in str(error.value)


def test_layout_seeds_depend_on_domain_layout_and_run_only():
    spec = parse_spec(BASE + "[layouts]\nruns = 2\nfour_rooms = 3\nzigzag = 3\n")
    store = RunStore("/nonexistent", spec)
    addresses = [a for a in store.addresses() if layout_pools.is_layout_name(a.domain)]
    keys = {}
    for a in addresses:
        keys.setdefault((a.domain, a.run), set()).add(run_seed(spec, a).spawn_key)
    # Common random numbers within a layout: every algorithm of (layout, run) shares its stream.
    assert all(len(v) == 1 for v in keys.values())
    assert len({next(iter(v)) for v in keys.values()}) == len(keys)
    indices = {domain_index(n) for n in spec.layout_domains}
    assert len(indices) == len(spec.layout_domains)
    assert not indices & {domain_index(d) for d in DOMAIN_TABLE}


# ----------------------------------------------------------------------------- runs and report

SWEEP = """
name = "lay_e2e"
root_seed = 11
runs = 3
domains = ["four_rooms"]
algorithms = ["sarsa_lambda", "sarsa_landmark", "sarsa_landmark_none"]
[episodes]
four_rooms = 30
[layouts]
runs = 3
four_rooms = 2
"""


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    root = tmp_path_factory.mktemp("results")
    spec = parse_spec(SWEEP)
    outcome = run_sweep(spec, root, workers=1, progress=False)
    assert outcome.complete and not outcome.errors
    return spec, root / spec.spec_hash


def test_layout_runs_are_stored_apart_from_the_committed_maps(swept):
    spec, spec_dir = swept
    headline = {a.domain for a, _ in iter_records(spec_dir)}
    layouts = {a.domain for a, _ in iter_records(spec_dir, layouts=True)}
    assert headline == {"four_rooms"}
    assert layouts == set(spec.layout_domains)
    assert all(p.parts[-4] == "layouts" for p in spec_dir.glob("layouts/*/*/run_*.npz"))


def test_a_layout_run_moved_out_of_its_area_is_refused(swept, tmp_path, capsys):
    import shutil

    spec, spec_dir = swept
    copy = tmp_path / spec.spec_hash
    shutil.copytree(spec_dir, copy)
    source = next(copy.glob("layouts/*/sarsa_lambda/run_0000.npz"))
    moved = copy / source.parts[-3] / "sarsa_lambda" / "run_0000.npz"
    moved.parent.mkdir(parents=True)
    shutil.move(source, moved)
    assert {a.domain for a, _ in iter_records(copy)} == {"four_rooms"}
    assert "lies under layouts/" in capsys.readouterr().err


def test_the_robustness_section_is_computed_from_the_layout_runs(swept):
    spec, spec_dir = swept
    content = build_report(spec_dir).to_dict()
    assert {r["domain"] for r in content["table2"]} == {"four_rooms"}  # headline untouched
    section = content["robustness"]
    (dom,) = section["domains"]
    assert dom["runs_per_layout"] == 3
    assert dom["domain"] == "four_rooms" and dom["layouts"] == sorted(spec.layout_domains)
    effect = next(e for e in dom["effects"] if e["id"] == "landmark_minus_sarsa")
    for value in effect["layout_values"]:
        means = {
            (a.algorithm, a.run): float(r.data["steps"].mean())
            for a, r in iter_records(spec_dir, layouts=True)
            if a.domain == value["layout"]
        }
        per_run = [means["sarsa_landmark", i] - means["sarsa_lambda", i] for i in range(3)]
        assert value["n"] == 3
        assert value["difference"] == pytest.approx(np.mean(per_run))
        assert value["difference_low"] <= value["difference"] <= value["difference_high"]
    claim = next(c for c in dom["claims"] if c["id"] == "landmark_beats_sarsa")
    verdicts = list(claim["verdicts"].values())
    assert claim["layouts_holding"] == verdicts.count("holds")
    assert claim["layouts_failing"] == verdicts.count("does not hold")
    assert claim["layouts_inconclusive"] == verdicts.count("inconclusive")
    assert claim["layouts_judged"] == 2
    assert claim["committed_verdict"] in ("holds", "does not hold", "inconclusive")


def test_the_report_renders_the_section_and_its_figure(swept, tmp_path):
    _, spec_dir = swept
    md = write_report(spec_dir, tmp_path / "out")
    text = md.read_text()
    assert "## Robustness over layouts" in text
    assert "### four_rooms: 2 layouts × 3 runs" in text
    assert (tmp_path / "out" / "figures" / "robustness_four_rooms.png").is_file()
    stored = json.loads((tmp_path / "out" / "report.json").read_text())
    assert stored["robustness"]["domains"][0]["domain"] == "four_rooms"


def constant_runs(spec, address):
    """A stand-in for the worker's run (module level: the workers import it)."""
    steps = np.full(spec.episodes[address.domain], 10, dtype=np.int64)
    return RunRecord(data={"steps": steps, "returns": -steps.astype(float)})


def test_a_spec_without_layouts_has_no_section(tmp_path):
    spec = parse_spec(SWEEP.split("[layouts]")[0])
    run_sweep(spec, tmp_path, workers=1, progress=False, executor=constant_runs)
    content = build_report(tmp_path / spec.spec_hash).to_dict()
    assert content["robustness"] is None


#: Synthetic steps per episode: on the first sampled layout SarsaLandmark is much faster than
#: Sarsa(λ), on the second much slower, on the third and on the committed map faster again.
SYNTHETIC = {"sarsa_lambda": 200.0, "sarsa_landmark_none": 150.0}
LANDMARK_LEVELS = {0: 100.0, 1: 300.0, 2: 100.0}


def synthetic_runs(spec, address):
    """Steps from the table above with a little noise seeded by the address."""
    layouts = layout_pools.sample_layouts("four_rooms", 3)
    if address.algorithm == "sarsa_landmark":
        level = (
            LANDMARK_LEVELS.get(layouts.index(address.domain), 0)
            if address.domain in layouts
            else 100.0
        )
    else:
        level = SYNTHETIC[address.algorithm]
    rng = np.random.default_rng([address.run, len(address.domain), len(address.algorithm)])
    steps = np.maximum(1, rng.normal(level, 2.0, spec.episodes[address.domain])).astype(np.int64)
    return RunRecord(data={"steps": steps, "returns": -steps.astype(float)})


def test_fractions_and_the_committed_map_follow_the_layouts(tmp_path):
    spec = parse_spec(SWEEP.replace("four_rooms = 2\n", "four_rooms = 3\n").replace(
        "runs = 3\ndomains", "runs = 5\ndomains"))  # fmt: skip
    run_sweep(spec, tmp_path, workers=1, progress=False, executor=synthetic_runs)
    (dom,) = build_report(tmp_path / spec.spec_hash).to_dict()["robustness"]["domains"]
    effect = next(e for e in dom["effects"] if e["id"] == "landmark_minus_sarsa")
    assert effect["fraction_below_0"] == pytest.approx(2 / 3)
    assert effect["fraction_above_0"] == pytest.approx(1 / 3)
    assert effect["difference_quartiles"]["max"] == pytest.approx(100.0, abs=3)
    assert effect["committed"]["difference"] == pytest.approx(-100.0, abs=3)
    assert effect["committed"]["n"] == 3  # the committed map judged on as many runs as a layout
    claim = next(c for c in dom["claims"] if c["id"] == "landmark_beats_sarsa")
    assert (claim["layouts_holding"], claim["layouts_failing"]) == (2, 1)
    assert claim["committed_verdict"] == "holds" and claim["committed_typical"] is True
