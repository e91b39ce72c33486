"""The history-independence test of the history preset: compiled counts against the plain-Python
reference, its verdicts on known cases, and the parameters."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.agents import learn
from landmark_rl.discovery import DiscoveryParams
from landmark_rl.discovery.history_test import HistoryTest, history_reference
from landmark_rl.domains import load_domain
from landmark_rl.errors import LandmarkRLError

#: ``dense_entries`` of the two count layouts: dense arrays (the default), hashed keys.
LAYOUTS = {"dense": 2**22, "hashed": 0}


def _random_episodes(rng, n_obs, n_actions, count):
    episodes = []
    for _ in range(count):
        length = int(rng.integers(1, 40))
        episodes.append(
            (rng.integers(0, n_obs, size=length + 1), rng.integers(0, n_actions, size=length))
        )
    return episodes


def _assert_equals_reference(test, episodes, context):
    cells, statistic, candidate, dependent = history_reference(
        episodes, test.n_observations, test.n_actions, test.z, test.min_visits,
        action_context=context == "action",
    )  # fmt: skip
    assert test.cells() == cells
    np.testing.assert_array_equal(test.statistic, statistic)  # bit for bit
    np.testing.assert_array_equal(test.candidate, candidate)
    np.testing.assert_array_equal(test.dependent, dependent)


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("context", ["observation_action", "action"])
@pytest.mark.parametrize("seed", range(4))
def test_kernel_and_reference_agree_exactly(seed, context, layout):
    rng = np.random.default_rng(seed)
    n_obs, n_actions = int(rng.integers(2, 9)), int(rng.integers(1, 5))
    episodes = _random_episodes(rng, n_obs, n_actions, 120)  # grows the tables several times
    test = HistoryTest(n_obs, n_actions, 0.05, 5, context, dense_entries=LAYOUTS[layout])
    assert test.dense == (layout == "dense")
    for observations, actions in episodes:
        test.add(observations, actions)
    if context == "action":  # rows: the previous action, A for o_0
        assert {h for _, _, h, _ in test.cells()} <= set(range(n_actions + 1))
    _assert_equals_reference(test, episodes, context)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 6),
    st.integers(1, 4),
    st.lists(st.lists(st.integers(0, 10**6), min_size=1, max_size=30), min_size=1, max_size=12),
    st.sampled_from(["observation_action", "action"]),
    st.sampled_from(sorted(LAYOUTS)),
)
def test_counts_equal_the_reference_after_every_episode(n_obs, n_actions, raw, context, layout):
    """Any episodes (a single observation too), checked after each one: the candidates are kept
    up to date per episode, only for the observations whose counts changed."""
    episodes = [
        (np.array([v % n_obs for v in e], dtype=np.int64),
         np.array([v % n_actions for v in e[1:]], dtype=np.int64))
        for e in raw
    ]  # fmt: skip
    test = HistoryTest(n_obs, n_actions, 0.2, 2, context, dense_entries=LAYOUTS[layout])
    for k, (observations, actions) in enumerate(episodes):
        test.add(observations, actions)
        _assert_equals_reference(test, episodes[: k + 1], context)


def _recorded_episodes(domain, episodes):
    """The (observations, actions) a history-preset run on a paper domain gives its test."""
    recorded = []
    add = HistoryTest.add

    def recording(self, observations, actions):
        recorded.append((observations.copy(), actions.copy()))
        add(self, observations, actions)

    HistoryTest.add = recording
    try:
        learn(load_domain(domain), "sarsa_landmark_ddcf", episodes=episodes, seed=3,
              discovery=DiscoveryParams.preset("history"))  # fmt: skip
    finally:
        HistoryTest.add = add
    return recorded


@pytest.mark.parametrize(
    "domain, episodes",
    [("four_rooms", 40), ("zigzag", 25), ("virtual_office", 40), ("large_landmark_grid", 12),
     ("elevator_escape", 12)],
)  # fmt: skip
def test_both_layouts_equal_the_reference_on_the_paper_domains(domain, episodes):
    recorded = _recorded_episodes(domain, episodes)
    assert len(recorded) == episodes
    model = load_domain(domain)
    assert HistoryTest(model.n_observations, model.n_actions, 0.05, 20).dense  # by default
    for layout, entries in LAYOUTS.items():
        test = HistoryTest(model.n_observations, model.n_actions, 0.05, 20, dense_entries=entries)
        assert test.dense == (layout == "dense")
        for observations, actions in recorded:
            test.add(observations, actions)
        _assert_equals_reference(test, recorded, "observation_action")
    assert test.candidate.any() and len(test.cells()) > model.n_observations


def test_g_statistic_is_that_of_the_contingency_table():
    from scipy.stats import chi2_contingency

    rng = np.random.default_rng(5)
    episodes = _random_episodes(rng, 4, 2, 200)
    test = HistoryTest(4, 2, alpha=0.05, min_visits=1)
    for observations, actions in episodes:
        test.add(observations, actions)
    cells = test.cells()
    for o, a in ((0, 0), (3, 1)):
        rows = sorted({h for (o_, a_, h, _) in cells if (o_, a_) == (o, a)})
        table = np.zeros((len(rows), 4))
        for (o_, a_, h, x), n in cells.items():
            if (o_, a_) == (o, a):
                table[rows.index(h), x] += n
        table = table[:, table.sum(0) > 0]
        g = chi2_contingency(table, correction=False, lambda_="log-likelihood")[0]
        assert test.statistic[o * 2 + a] == pytest.approx(g, rel=1e-9, abs=1e-9)


def test_markov_observation_passes_and_aliased_one_fails():
    """Observation 2 follows 0 or 1; after 2 action 0 leads to 3 when 0 came before, to 4 when
    1 did (aliased: two places). Observation 5 is followed by 6 or 7 at random, whatever came
    before (noisy but Markov)."""
    rng = np.random.default_rng(0)
    test = HistoryTest(8, 1, alpha=0.01, min_visits=20)
    for _ in range(60):
        first = int(rng.integers(0, 2))
        test.add(np.array([first, 2, 3 + first]), np.array([0, 0]))
        test.add(np.array([first, 5, 6 + int(rng.integers(0, 2))]), np.array([0, 0]))
    assert test.dependent[2] and not test.candidate[2]
    assert not test.dependent[5] and test.candidate[5]
    assert not test.candidate[3]  # never left: no evidence


def test_false_rejections_of_a_markov_observation_are_rare():
    """Under independence the test rejects at about its level α (here over 200 repetitions)."""
    rng = np.random.default_rng(1)
    rejected = 0
    for _ in range(200):
        test = HistoryTest(6, 1, alpha=0.05, min_visits=1)
        for _ in range(100):
            test.add(
                np.array([int(rng.integers(0, 3)), 3, 4 + int(rng.integers(0, 2))]),
                np.array([0, 0]),
            )
        rejected += bool(test.dependent[3])
    assert rejected <= 25  # α = 0.05: 10 expected; 25 is beyond 4 standard deviations


def test_both_contexts_reject_when_either_rejects():
    rng = np.random.default_rng(7)
    episodes = _random_episodes(rng, 5, 3, 150)
    tests = {c: HistoryTest(5, 3, 0.2, 5, c) for c in ("observation_action", "action", "both")}
    for observations, actions in episodes:
        for test in tests.values():
            test.add(observations, actions)
    one, other, both = tests["observation_action"], tests["action"], tests["both"]
    np.testing.assert_array_equal(both.dependent, one.dependent | other.dependent)
    np.testing.assert_array_equal(both.candidate, one.candidate & other.candidate)
    assert (one.dependent != other.dependent).any()  # the two contexts see different things


def test_parameters_are_checked():
    with pytest.raises(LandmarkRLError, match="history_context"):
        DiscoveryParams(history_context="past")
    with pytest.raises(LandmarkRLError, match="needs history_alpha > 0"):
        DiscoveryParams(landmark_rule="history_independent")
    with pytest.raises(LandmarkRLError, match="landmark_rule"):
        DiscoveryParams(landmark_rule="best")
    with pytest.raises(LandmarkRLError, match="history_alpha"):
        DiscoveryParams(history_alpha=1.0)
    with pytest.raises(LandmarkRLError, match="history_min_visits"):
        DiscoveryParams(history_min_visits=0)
    with pytest.raises(LandmarkRLError, match="noisy_purity"):
        DiscoveryParams(noisy_purity=2.0)
    with pytest.raises(LandmarkRLError, match="peak_neighbourhood='graph'"):
        DiscoveryParams(history_alpha=0.1, peak_neighbourhood="adjacent")
    history = DiscoveryParams.preset("history")
    assert history.landmark_rule == "history_independent" and history.history_alpha > 0
    paper = DiscoveryParams()
    assert paper.landmark_rule == "dd_peak" and paper.history_alpha == 0.0
    assert paper.noisy_purity is None


def test_history_preset_finds_landmarks_under_noise():
    """On two noisy design maps the history preset's DDCF finds landmarks, the paper's finds fewer
    true ones (design measurements: docs/decisions.md#history-preset)."""
    from landmark_rl.agents import learn
    from landmark_rl.domains import generator

    found = {"paper": 0, "history": 0}
    for kind, seed in [m for m in generator.DESIGN_SET_3 if m[0] == "noisy_rooms_grid"][:2]:
        model = generator.generate(kind, seed)
        truth = set(np.setdiff1d(model.landmark_observations, model.goal_observations).tolist())
        for preset in found:
            run = learn(model, "sarsa_landmark_ddcf", episodes=300, seed=0,
                        discovery=DiscoveryParams.preset(preset))  # fmt: skip
            found[preset] += len(truth & set(run.discovery.landmarks))
    assert found["history"] > found["paper"]


@pytest.mark.parametrize(
    "overrides",
    [{}, {"noisy_purity": 0.0, "purity_margin": 0.0}, {"start_filter": True, "harm_window": 5}],
    ids=["history", "settling", "start-and-harm-filters"],
)
def test_purity_asked_of_ready_concepts_only_changes_no_landmark(monkeypatch, overrides):
    """The history rule asks the aliasing filter only about concepts that could become landmarks
    this round; asking it also about every concept ``Identifier._blocked`` looks at (ρ + 1 > θ)
    in every round changes no landmark of a whole run (episode lengths included), also when the
    filter settles a concept for good on its first answer."""
    from landmark_rl.discovery import identify
    from landmark_rl.domains import generator

    search = identify.Identifier._search_history
    extra = []

    def asking_more(self):
        new = search(self)
        before = int(self._aliasing._asked.sum())
        self._blocked()  # the queries the rule made before (their verdicts are dropped)
        extra.append(int(self._aliasing._asked.sum()) - before)
        return new

    params = DiscoveryParams.preset("history", **overrides)
    models = [load_domain("four_rooms")] + [
        generator.generate(*m) for m in generator.DESIGN_SET_3[:2]
    ]
    for model in models:
        runs = []
        for method in (search, asking_more):
            monkeypatch.setattr(identify.Identifier, "_search_history", method)
            run = learn(model, "sarsa_landmark_ddcf", episodes=220, seed=5, discovery=params)
            runs.append((run.discovery, run.steps.tolist()))
        stats = [{k: v for k, v in vars(d).items() if "cpu" not in k} for d, _ in runs]
        assert stats[0] == stats[1] and runs[0][1] == runs[1][1]
        assert stats[0]["landmarks"]  # something to agree on
    assert sum(extra) > 0, extra  # the extra queries took place
