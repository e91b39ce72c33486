"""Identifiers (Algorithm 1): running averages, static filter, unseen concepts, parameters,
statistics, the landmark report, and a functional check on a two-room grid."""

from __future__ import annotations

import collections
import math
import subprocess
import sys

import numpy as np
import pytest

from landmark_rl.discovery import (
    DiscoveryParams,
    DiscoveryStats,
    format_landmarks,
    make_identifier,
    precision_recall,
)
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP
from small_models import corridor

THETA, DECAY = 8.8, 0.9


def chain(n: int = 7) -> FinitePOMDP:
    """States 0..n-1 on a line, action 0 east, 1 west, observation = state, goal at n-1."""
    return corridor(n, name="chain")


SUCCESS = np.arange(7)  # a short successful episode 0 -> 6
FAILURE = np.array([0, 1, 0, 1, 0])


def feed(identifier, episodes: int) -> list[np.ndarray]:
    """Alternate successful and failed episodes; return the DD peaks of every round."""
    peaks = []
    for e in range(episodes):
        if e % 2 == 0:
            identifier.observe_episode(SUCCESS, None, 6, True)
        else:
            identifier.observe_episode(FAILURE, None, 4, False)
        peaks.append(identifier.last_peaks.copy())
    return peaks


@pytest.mark.parametrize("kind", ["mdd", "ddcf"])
@pytest.mark.parametrize("static", [0.0, 2.0])
def test_running_average_and_static_filter_follow_algorithm_1(kind, static):
    model = chain()
    # The bookkeeping needs concepts that peak persistently. With the default "graph" peaks the
    # chain's C_f (its CR peaks) are never DD maxima, so DDCF would have none: the first reading
    # of a peak ("adjacent", no support rule) provides them for both kinds.
    params = DiscoveryParams(
        static_filter_distance=static, peak_neighbourhood="adjacent", min_support=0.0
    )
    identifier = make_identifier(kind, model, params)
    peaks = feed(identifier, 40)
    # Replay Algorithm 1's bookkeeping on the recorded peaks, independently of the identifier.
    hop_to_goal = 6 - np.arange(7)  # the chain's distances to the goal observation 6
    rho = np.zeros(7)
    expected: dict[int, int] = {}
    unfiltered: set[int] = set()  # concepts that crossed θ, filter or not
    for episode, mask in enumerate(peaks):
        for c in np.flatnonzero(mask):
            rho[c] += 1
            if rho[c] > THETA:
                unfiltered.add(int(c))
                if c not in expected and hop_to_goal[c] > static:
                    expected[int(c)] = episode
        rho *= DECAY
    assert identifier.landmark_episodes == expected
    np.testing.assert_allclose(identifier.rho, rho)
    if static == 0.0:
        assert expected, "a concept that peaks every round must become a landmark"
    else:
        # The filter must have stopped a persistent peak near the goal in this scenario.
        assert any(hop_to_goal[c] <= 2 for c in unfiltered - set(expected))
        assert all(hop_to_goal[c] > 2 for c in identifier.landmark_episodes)


def test_consistent_peak_needs_21_rounds():
    model = chain()
    identifier = make_identifier("mdd", model, DiscoveryParams(static_filter_distance=0))
    peaks = []
    for _ in range(30):  # the same successful episode every time: the middle concept peaks
        identifier.observe_episode(SUCCESS, None, 6, True)
        peaks.append(identifier.last_peaks.copy())
    assert all(np.flatnonzero(m).tolist() == [3] for m in peaks)
    assert list(identifier.landmark_episodes) == [3]
    episode = identifier.landmark_episodes[3]
    # ρ after n consecutive peaks, before the decay: sum_{i<n} λ^i; first n with ρ > θ.
    n, rho = 0, 0.0
    while rho <= THETA:
        rho = rho * DECAY + 1.0
        n += 1
    assert n == 21
    assert episode == n - 1


def test_landmarks_are_permanent_and_only_first_episodes_count():
    model = chain()
    params = DiscoveryParams(static_filter_distance=0, episodes=30)
    identifier = make_identifier("mdd", model, params)
    feed(identifier, 30)
    found = identifier.landmark_mask
    assert found.any()
    assert not identifier.active
    # Later episodes change nothing (the identifier runs in the first `episodes` only).
    for _ in range(30):
        assert identifier.observe_episode(FAILURE, None, 4, False).size == 0
    np.testing.assert_array_equal(identifier.landmark_mask, found)
    assert identifier.stats().episodes_observed == 30


def test_unseen_concept_has_no_dd():
    model = chain(9)
    identifier = make_identifier("mdd", model, DiscoveryParams())
    identifier.observe_episode(np.array([0, 1, 2, 3, 4, 5, 6, 7, 8]), None, 8, True)
    identifier.observe_episode(np.array([0, 1, 2, 1]), None, 3, False)
    assert np.isfinite(identifier.last_log_dd[:9]).all()
    identifier = make_identifier("mdd", model, DiscoveryParams())
    identifier.observe_episode(np.array([0, 1, 2, 3]), None, 3, True)
    assert np.isnan(identifier.last_log_dd[4:]).all()
    assert not identifier.last_peaks[4:].any()
    assert identifier.stats().mean_concepts == 4


def test_no_search_without_a_positive_bag():
    identifier = make_identifier("ddcf", chain(), DiscoveryParams())
    for _ in range(25):
        identifier.observe_episode(FAILURE, None, 4, False)
    stats = identifier.stats()
    assert stats.dd_searches == 0 and math.isnan(stats.mean_concepts)
    assert not identifier.landmark_mask.any()
    assert np.all(identifier.rho == 0)


def test_ddcf_concepts_come_from_its_own_graph():
    identifier = make_identifier("ddcf", chain(), DiscoveryParams())
    identifier.observe_episode(np.array([0, 1, 2, 3, 4, 5, 6]), None, 6, True)
    version = identifier.graph.version
    identifier.observe_episode(np.array([0, 1, 2]), None, 2, False)
    assert identifier.graph.version == version  # no new edge: distances kept
    assert identifier.last_search.sum() < 7
    assert identifier.stats().mean_filtered_concepts < identifier.stats().mean_concepts


@pytest.mark.parametrize(
    "changes, word",
    [
        ({"p_max": 1.0}, "p_max"),
        ({"p_max": 0.0}, "p_max"),
        ({"theta": math.inf}, "theta"),
        ({"rho_decay": 1.5}, "rho_decay"),
        ({"sigma": -1}, "sigma"),
        ({"k": 0}, "k"),
        ({"k": 1.5}, "k"),
        ({"episodes": -1}, "episodes"),
        ({"step_threshold": 0}, "step_threshold"),
        ({"threshold_quantile": 2}, "threshold_quantile"),
        ({"threshold_window": 0}, "threshold_window"),
        ({"distances": "euclid"}, "distances"),
        ({"peak_neighbourhood": "all"}, "peak_neighbourhood"),
        ({"static_filter_distance": -1}, "static_filter_distance"),
        ({"theta": "x"}, "theta"),
        ({"negative_bags": "prefix"}, "negative_bags"),
    ],
)
def test_bad_parameters_raise_one_line(changes, word):
    with pytest.raises(LandmarkRLError, match=word) as info:
        DiscoveryParams(**changes)
    assert "\n" not in str(info.value)


def test_truncated_negative_bags_keep_the_full_trajectory_for_the_graph():
    """Algorithm 1: G from the full trajectory, the bag from the filtered one."""
    params = DiscoveryParams(step_threshold=2, negative_bags="truncated")
    ddcf = make_identifier("ddcf", chain(), params)
    ddcf.observe_episode(np.arange(5), None, 4, True)  # slower than 2 steps: negative
    assert np.flatnonzero(ddcf.dd.bags[0]).tolist() == [0, 1, 2]
    assert ddcf.graph.adjacency[3, 4] and ddcf.graph.seen[4]
    whole = make_identifier("ddcf", chain(), DiscoveryParams(step_threshold=2))
    whole.observe_episode(np.arange(5), None, 4, True)
    assert np.flatnonzero(whole.dd.bags[0]).tolist() == [0, 1, 2, 3, 4]


def test_bad_kind_and_input():
    with pytest.raises(LandmarkRLError, match="mdd, ddcf"):
        make_identifier("xx", chain(), DiscoveryParams())
    identifier = make_identifier("mdd", chain(), DiscoveryParams())
    with pytest.raises(LandmarkRLError, match=r"0\.\.6"):
        identifier.observe_episode(np.array([0, 9]), None, 1, False)
    with pytest.raises(LandmarkRLError, match="1-D int"):
        identifier.observe_episode(np.array([]), None, 0, False)
    with pytest.raises(LandmarkRLError, match="1-D int"):
        identifier.observe_episode(np.array([0.0, 1.0]), None, 1, False)
    # The range is checked in one compiled pass: the minimum and maximum anywhere in the array.
    for bad in ([3, 2, -1, 4], [7, 0, 1], np.array([1, 2**64 - 1], dtype=np.uint64)):
        with pytest.raises(LandmarkRLError, match=r"indices must lie in 0\.\.6"):
            identifier.observe_episode(np.array(bad), None, 2, False)
    identifier.observe_episode(np.array([0, 1, 2], dtype=np.int32), None, 2, False)
    assert identifier.episodes_observed == 1


def test_precision_recall_definitions():
    assert precision_recall([1, 2], [2, 3]) == (0.5, 0.5)
    p, r = precision_recall([], [2])
    assert math.isnan(p) and r == 0.0
    p, r = precision_recall([1], [])
    assert p == 0.0 and math.isnan(r)


def test_stats_exclude_goals_and_report_formats():
    model = chain()
    identifier = make_identifier("mdd", model, DiscoveryParams(static_filter_distance=0))
    feed(identifier, 40)
    stats = identifier.stats()
    assert isinstance(stats, DiscoveryStats)
    truth = set(model.landmark_observations.tolist()) - {6}
    found = set(stats.landmarks) - {6}
    assert stats.precision == len(found & truth) / len(found)
    assert stats.identification_cpu_seconds > 0
    text = format_landmarks(model, stats)
    for o in stats.landmarks:
        assert model.observation_names[o] in text
    assert "precision" in text and "recall" in text
    assert stats.to_dict()["landmarks"] == list(stats.landmarks)
    with pytest.raises(LandmarkRLError, match="no discovery"):
        format_landmarks(model, object())

    class GivenRun:  # a LearningResult of sarsa_landmark: landmarks given, no discovery
        discovery = None
        landmarks = np.array([2, 6])

    given = format_landmarks(model, GivenRun())
    assert "given" in given and model.observation_names[2] in given


# ------------------------------------------------------------------ functional: two rooms
def two_rooms() -> FinitePOMDP:
    """Two 10x10 rooms joined by one doorway; start in the west room, goal near the far corner.

    An exact corner for the goal would make the mirror corner of the west room a landmark too
    (its only twin would be the goal), so the goal sits on the bottom row two cells from the east
    wall; the doorway is on row 3.
    """
    from landmark_rl.domains import mapfile

    rows = ["#" * 23]
    for r in range(1, 11):
        row = ["#", *"." * 10, "#", *"." * 10, "#"]
        if r == 3:
            row[11] = "D"
        if r == 10:
            row[19] = "G"
        rows.append("".join(row))
    rows.append("#" * 23)
    text = "name: two_rooms\nstart: west\nmap:\n" + "\n".join(rows) + "\n"
    return mapfile.build_grid_pomdp(mapfile.parse_map(text))


def _two_room_runs(discovery=None):
    """The two-room model and, for MDD and DDCF, the DiscoveryStats of seeds 0-9."""
    from landmark_rl import agents

    model = two_rooms()
    runs = {
        kind: [
            agents.learn(
                model, f"sarsa_landmark_{kind}", episodes=1000, seed=seed, discovery=discovery
            ).discovery
            for seed in range(10)
        ]
        for kind in ("mdd", "ddcf")
    }
    return model, runs


def _found_and_clean(model, stats):
    """Seeds whose identified set holds the doorway, and seeds where it holds nothing else."""
    doorway = doorway_of(model)
    found = sum(doorway in s.landmarks for s in stats)
    clean = sum(set(s.landmarks) <= {doorway} for s in stats)
    return found, clean


@pytest.fixture(scope="module")
def two_room_runs():
    return _two_room_runs()


def doorway_of(model: FinitePOMDP) -> int:
    landmarks = set(model.landmark_observations.tolist())
    goals = set(model.goal_observations.tolist())
    (doorway,) = landmarks - goals
    assert len(landmarks & goals) == 1  # exactly the goal and the doorway
    return doorway


@pytest.mark.parametrize("kind", ["mdd", "ddcf"])
def test_two_rooms_doorway_found(two_room_runs, kind):
    model, runs = two_room_runs
    found, _ = _found_and_clean(model, runs[kind])
    assert found >= 9, f"{kind} found the doorway in {found}/10 seeds"


@pytest.mark.parametrize(
    "kind",
    [
        pytest.param(
            "mdd",
            marks=pytest.mark.xfail(
                reason="measured 0/10 clean seeds (5-12 false landmarks), and 0/10 under every "
                "bag rule, p_max and peak radius tried: DD over the aliased observation graph has "
                "5-9 stable local maxima; see docs/decisions.md#two-room-check",
                strict=True,
            ),
        ),
        pytest.param(
            "ddcf",
            marks=pytest.mark.xfail(
                reason="measured 2/10 clean seeds (0-3 false landmarks, wall cells next to the "
                "doorway's row and corners); see docs/decisions.md#two-room-check",
                strict=True,
            ),
        ),
    ],
)
def test_two_rooms_nothing_else(two_room_runs, kind):
    model, runs = two_room_runs
    _, clean = _found_and_clean(model, runs[kind])
    assert clean >= 8, f"{kind} identified only the doorway in {clean}/10 seeds"


@pytest.fixture(scope="module")
def two_room_improved_runs():
    return _two_room_runs(DiscoveryParams.preset("improved"))


@pytest.mark.parametrize("kind", ["mdd", "ddcf"])
def test_two_rooms_improved_preset_finds_the_doorway(two_room_improved_runs, kind):
    """Issue 13: the improved preset (designed on generated maps, not on this problem)."""
    model, runs = two_room_improved_runs
    found, _ = _found_and_clean(model, runs[kind])
    assert found >= 9, f"{kind} found the doorway in {found}/10 seeds"


# measured 9/10 clean for both (paper: 0/10 MDD, 2/10 DDCF); MDD was 6/10 before the preset's
# start filter and min_support (docs/decisions.md#improved-evaluation)
@pytest.mark.parametrize("kind", ["mdd", "ddcf"])
def test_two_rooms_improved_preset_finds_nothing_else(two_room_improved_runs, kind):
    model, runs = two_room_improved_runs
    _, clean = _found_and_clean(model, runs[kind])
    assert clean >= 8, f"{kind} identified only the doorway in {clean}/10 seeds"


@pytest.fixture(scope="module")
def two_room_history_runs():
    return _two_room_runs(DiscoveryParams.preset("history"))


# The history preset's two-room control: the doorway in every seed and no other observation
# in 9 or more of the 10 (measured: doorway 10/10 both, the most frequent other 8/10 both;
# docs/decisions.md#history-preset).
@pytest.mark.parametrize("kind", ["mdd", "ddcf"])
def test_two_rooms_history_preset_finds_the_doorway_and_nothing_else_every_time(
    two_room_history_runs, kind
):
    model, runs = two_room_history_runs
    doorway = doorway_of(model)
    found, _ = _found_and_clean(model, runs[kind])
    others = collections.Counter(o for s in runs[kind] for o in s.landmarks if o != doorway)
    assert found == 10, f"{kind} found the doorway in {found}/10 seeds"
    assert max(others.values(), default=0) < 9, f"{kind}: {others.most_common(3)}"


@pytest.mark.parametrize("kind", ["mdd", "ddcf"])
def test_two_rooms_wide_peaks_with_support_find_only_the_doorway(kind):
    """The documented stricter reading (peaks over 3 hops, observed in half the positive bags)
    meets the issue's two-room check (measured: doorway 9/10 both, clean 8/10 MDD, 9/10 DDCF)
    but is not the default: on the paper's domains it finds almost nothing."""
    from landmark_rl import agents

    model = two_rooms()
    doorway = doorway_of(model)
    params = DiscoveryParams(peak_radius=3, min_support=0.5)
    runs = [
        agents.learn(model, f"sarsa_landmark_{kind}", episodes=300, seed=seed, discovery=params)
        for seed in range(10)
    ]
    assert sum(doorway in r.discovery.landmarks for r in runs) >= 8
    assert sum(set(r.discovery.landmarks) <= {doorway} for r in runs) >= 7


def test_two_rooms_contracted_peaks_make_ddcf_more_selective():
    """A documented alternative: DD peaks among C_f compared through unsearched concepts."""
    from landmark_rl import agents

    model = two_rooms()
    doorway = doorway_of(model)
    params = DiscoveryParams(peak_neighbourhood="contracted")
    runs = [
        agents.learn(model, "sarsa_landmark_ddcf", episodes=1000, seed=seed, discovery=params)
        for seed in range(10)
    ]
    assert sum(doorway in r.discovery.landmarks for r in runs) >= 9
    # Measured 6/10 seeds with nothing else; the margin allows a few seeds' worth of change.
    assert sum(set(r.discovery.landmarks) <= {doorway} for r in runs) >= 4


def test_two_rooms_ddcf_searches_fewer_concepts(two_room_runs):
    _, runs = two_room_runs
    mdd = np.mean([s.mean_filtered_concepts for s in runs["mdd"]])
    ddcf = np.mean([s.mean_filtered_concepts for s in runs["ddcf"]])
    assert ddcf < mdd


@pytest.mark.parametrize("kind", ["mdd", "ddcf"])
def test_two_rooms_first_reading_of_peaks_adds_false_landmarks(kind):
    """The first reading (peaks against searched neighbours only, no support rule) is kept as
    an option; it finds the doorway but adds false landmarks (measured 4-12 per seed)."""
    from landmark_rl import agents

    model = two_rooms()
    doorway = doorway_of(model)
    params = DiscoveryParams(peak_neighbourhood="adjacent", min_support=0.0)
    runs = [
        agents.learn(model, f"sarsa_landmark_{kind}", episodes=300, seed=seed, discovery=params)
        for seed in range(4)
    ]
    assert sum(doorway in r.discovery.landmarks for r in runs) >= 3
    assert np.mean([len(set(r.discovery.landmarks) - {doorway}) for r in runs]) >= 2


# ---------------------------------------------------------------- the learning claim
def test_ddcf_beats_sarsa_lambda_on_zigzag():
    """Issue 4: SarsaLandmark+DDCF takes fewer mean steps per episode than Sarsa(λ) on zigzag,
    paired over 10 seeds at the paper's episode count, 95 % t interval on the difference."""
    from landmark_rl import agents, domains

    model = domains.load_domain("zigzag")
    episodes = domains.DEFAULT_EPISODES["zigzag"]

    def mean_steps(algorithm: str) -> np.ndarray:
        return np.array(
            [
                agents.learn(model, algorithm, episodes=episodes, seed=s).steps.mean()
                for s in range(10)
            ]
        )

    diff = mean_steps("sarsa_lambda") - mean_steps("sarsa_landmark_ddcf")
    from scipy import stats

    half = stats.t.ppf(0.975, len(diff) - 1) * diff.std(ddof=1) / np.sqrt(len(diff))
    assert diff.mean() - half > 0, (diff.mean(), half)


def test_kernels_are_loaded_before_anything_is_timed():
    """Making an identifier runs every kernel of a round once per process (numba loads or
    compiles a kernel at its first call: ≈ 25 ms, more than a zigzag run's whole identification),
    so no run's identification CPU time includes it. Checked in a fresh interpreter."""
    code = (
        "import numba\n"
        "from landmark_rl.discovery import DiscoveryParams, make_identifier\n"
        "from landmark_rl.discovery import bag_terms, dd_search, interaction_graph\n"
        "from landmark_rl.domains import load_domain\n"
        "make_identifier('ddcf', load_domain('four_rooms'), DiscoveryParams())\n"
        "kernels = [interaction_graph.ddcf_episode, dd_search.search_round, dd_search.add_bag,\n"
        "           dd_search.index_range, bag_terms.mark_changed_columns]\n"
        "print(sum(not k.signatures for k in kernels))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "0", out.stdout + out.stderr


def test_former_decay_keyword_and_attribute_still_work_with_a_warning():
    with pytest.warns(FutureWarning, match="use 'rho_decay'"):
        old = DiscoveryParams(decay=0.8)
    assert old == DiscoveryParams(rho_decay=0.8)
    with pytest.warns(FutureWarning, match="use 'rho_decay'"):
        assert old.decay == 0.8
    assert "decay" not in old.to_dict()
    with pytest.warns(FutureWarning), pytest.raises(LandmarkRLError, match="rho_decay only"):
        DiscoveryParams(decay=0.8, rho_decay=0.8)
