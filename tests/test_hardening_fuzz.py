"""Issue 14, the fuzz suite's fast slice: hypothesis strategies over the .POMDP grammar and the
map format, and a few hundred cases of the seeded mutation fuzzer (``make fuzz`` runs 10 000).

The only acceptable failure of a reader is the package's LandmarkRLError.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from landmark_rl.domains.mapfile import build_grid_pomdp, parse_map
from landmark_rl.errors import LandmarkRLError
from landmark_rl.io import parse_pomdp

ROOT = Path(__file__).resolve().parents[1]


def _fuzz_module():
    spec = importlib.util.spec_from_file_location("landmark_rl_fuzz", ROOT / "tools" / "fuzz.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


fuzz = _fuzz_module()

_WORDS = st.sampled_from(
    [
        "discount:", "values:", "reward", "cost", "states:", "actions:", "observations:",
        "start:", "start", "include:", "exclude:", "T:", "O:", "R:", ":", "*", "uniform",
        "identity", "reset", "0", "1", "2", "0.5", ".5", "-1", "1e308", "nan", "99999999999",
        "9" * 40, "a", "b", "s0", "\n", "#", "# landmark-rl card: [[", "# landmark-rl places: 9",
        "# landmark-rl state-names: 5", '# landmark-rl layout-cells: ["#"]',
        "# landmark-rl layout-positions: 0 0", "# landmark-rl reward-axes: a s s' o",
    ]
)  # fmt: skip
_PREAMBLES = st.sampled_from(
    [
        "discount: 0.9\nstates: 2\nactions: 2\nobservations: 2\n",
        "discount: 1\nvalues: cost\nstates: a b c\nactions: x\nobservations: o p\n",
        "discount: 0.5\nstates: 300\nactions: 200\nobservations: 100\n",
    ]
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_PREAMBLES, st.lists(_WORDS, max_size=60))
def test_pomdp_statements_raise_only_package_errors(preamble, words):
    text = preamble + " ".join(words)
    try:
        parse_pomdp(text, source="h.POMDP")
    except LandmarkRLError as error:
        assert "\n" not in str(error)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.text(alphabet="#. DGSL\n", max_size=400), st.sampled_from(["", "name: x\nmap:\n"]))
def test_map_grids_raise_only_package_errors(grid, header):
    try:
        build_grid_pomdp(parse_map(header + grid))
    except LandmarkRLError as error:
        assert "\n" not in str(error)


def test_mutation_fuzzer_slice(tmp_path):
    seeds = fuzz.seed_files()
    assert {kind for kind, _, _ in seeds} >= {"pomdp", "map", "spec", "manifest"}
    outcomes = []
    for i in range(100):
        kind, _, text = fuzz.make_case(7, i, seeds)
        outcomes.append(fuzz.run_case(kind, text, tmp_path))  # anything else raises here
    assert set(outcomes) <= {"ok", "package"} and "package" in outcomes


def test_mutation_cases_are_deterministic():
    seeds = fuzz.seed_files()
    assert fuzz.make_case(3, 41, seeds) == fuzz.make_case(3, 41, seeds)
    assert fuzz.make_case(3, 41, seeds) != fuzz.make_case(3, 42, seeds)


def test_the_fuzzer_counts_a_non_package_exception(monkeypatch, tmp_path):
    # The fuzzer can fail: a reader that raises something else is reported, not swallowed.
    import landmark_rl.io

    def broken(*args, **kwargs):
        raise TypeError("boom")

    monkeypatch.setattr(landmark_rl.io, "parse_pomdp", broken)
    with pytest.raises(TypeError):
        fuzz.run_case("pomdp", "discount: 0.9", tmp_path)
