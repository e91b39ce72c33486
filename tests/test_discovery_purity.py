"""The compiled aliasing-filter counts (discovery/purity_test.py) against the numpy reference."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.agents import learn
from landmark_rl.discovery import DiscoveryParams
from landmark_rl.discovery.identify import AliasingTest
from landmark_rl.discovery.purity_test import PurityTest, purity_reference
from landmark_rl.domains import generator, load_domain


def _episode(rng, n_observations, n_actions, aliased):
    """A random walk whose observations are sometimes aliased (two places read alike)."""
    length = int(rng.integers(1, 40))
    actions = rng.integers(0, n_actions, size=length)
    place = int(rng.integers(0, n_observations))
    obs = [place]
    for a in actions.tolist():
        place = (place + a + 1) % n_observations
        reading = aliased.get(place, place) if rng.random() < 0.7 else place
        obs.append(reading)
    return np.array(obs, dtype=np.int64), actions.astype(np.int64)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize(("depth", "samples"), [(1, 1), (3, 2), (8, 8)])
def test_compiled_shares_equal_the_reference_bit_for_bit(seed, depth, samples):
    rng = np.random.default_rng(seed)
    n_obs, n_actions = 9, 3
    aliased = {1: 2, 5: 6}
    reference = AliasingTest(n_actions, n_obs, depth, samples)
    compiled = PurityTest(n_actions, n_obs, depth, samples)
    asked = 0
    for _ in range(120):  # enough steps to regrow the tables several times
        obs, acts = _episode(rng, n_obs, n_actions, aliased)
        reference.add(obs, acts)
        compiled.add(obs, acts)
        for c in rng.choice(n_obs, size=3, replace=False).tolist():
            assert compiled.shares(c) == reference.shares(c), c
            asked += 1
    assert all(compiled.shares(c) == reference.shares(c) for c in range(n_obs))
    values = {reference.shares(c) for c in range(n_obs)}
    assert len(values) > 2  # the walk is varied enough to test something
    assert asked == 360


@pytest.mark.parametrize("seed", [0, 1])
def test_compiled_margin_scores_equal_the_plain_reference(seed):
    rng = np.random.default_rng(seed)
    n_obs, n_actions, depth, samples, margin = 7, 2, 4, 3, 1.5
    compiled = PurityTest(n_actions, n_obs, depth, samples, margin=margin)
    episodes = []
    for k in range(80):
        episodes.append(_episode(rng, n_obs, n_actions, {2: 3}))
        compiled.add(*episodes[-1])
        if k % 7 == 0:
            for c in range(n_obs):
                value, first = compiled.shares(c)
                expected = purity_reference(episodes, n_actions, depth, samples, margin, c)
                assert (value, first, compiled.noisy_purity(c)) == expected
    scores = [compiled.noisy_purity(c) for c in range(n_obs)]
    assert min(scores) > min(compiled.shares(c)[0] for c in range(n_obs))  # the margin counts


def test_compiled_shares_see_aliasing_at_depth_two():
    test = PurityTest(n_actions=2, n_observations=4, depth=2, samples=2)
    assert test.purity(0) == 0.0  # no evidence yet
    test.add(np.array([0, 1, 2]), np.array([0, 0]))
    assert test.purity(0) == 0.0  # one sample is not enough
    test.add(np.array([0, 1, 3]), np.array([0, 0]))
    assert test.shares(0) == (0.5, 1.0)  # action 0 always gives 1, (0, 0) gives 2 or 3
    assert test.purity(1) == 0.5


class _Reference(AliasingTest):
    """The numpy counts in the identifier's place: every concept counted, none settled."""

    @classmethod
    def for_params(cls, n_actions, n_observations, params):
        return cls(n_actions, n_observations, params.purity_depth, params.purity_samples)


# The history preset's third design (noisy concepts settled as passing, no margin) and the
# improved preset (impure concepts settled as failing): what the reference can compute.
SETTLING = {
    "improved": {},
    "history": {"noisy_purity": 0.0, "purity_margin": 0.0, "history_context": "observation_action"},
}


@pytest.mark.parametrize("preset", ["improved", "history"])
def test_identifiers_find_the_same_landmarks_with_either_counts(monkeypatch, preset):
    """Whole runs on design maps: the compiled counts change nothing the identifier decides."""
    from landmark_rl.discovery import identify

    params = DiscoveryParams.preset(preset, **SETTLING[preset])
    for kind, seed in (generator.DESIGN_SET_3[0], generator.DESIGN_SET_3[1], ("rooms_grid", 0)):
        model = generator.generate(kind, seed)
        runs = {}

        for name, cls in (("compiled", PurityTest), ("reference", _Reference)):
            monkeypatch.setattr(identify, "PurityTest", cls)
            run = learn(model, "sarsa_landmark_ddcf", episodes=250, seed=5, discovery=params)
            runs[name] = (run.discovery.landmarks, run.steps.tolist())
        assert runs["compiled"] == runs["reference"]


def _episodes(seed, count, n_obs=9, n_actions=3):
    rng = np.random.default_rng(seed)
    return [_episode(rng, n_obs, n_actions, {1: 2, 5: 6}) for _ in range(count)]


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**16),
    settle=st.sampled_from([None, "noisy", "aliased"]),
    order=st.permutations(range(9)),
    split=st.integers(0, 9),
)
def test_concepts_asked_together_get_the_answers_of_one_at_a_time(seed, settle, order, split):
    """A first query counts a concept from the stored episodes; many counted in one pass (in
    any order, some asked before) answer exactly what one pass per concept answers, as the
    reference does, and keep doing so as episodes come."""
    n_obs, n_actions, depth, samples = 9, 3, 4, 2
    episodes = _episodes(seed, 30)
    single = PurityTest(n_actions, n_obs, depth, samples, settle, margin=0.5)
    together = PurityTest(n_actions, n_obs, depth, samples, settle, margin=0.5)
    reference = AliasingTest(n_actions, n_obs, depth, samples)
    for item in episodes[:20]:
        for test in (single, together, reference):
            test.add(*item)
    first, rest = list(order[:split]), list(order[split:])
    together.ask(np.array(first, dtype=np.int64))  # one pass for these, then one for the rest
    answers = together.answers(np.array(first + rest, dtype=np.int64)).copy()
    for k, c in enumerate(first + rest):
        value, first_share = single.shares(c)
        assert (value, first_share, single.noisy_purity(c)) == tuple(answers[k]), c
        assert (value, first_share) == reference.shares(c), c  # first answers: exact
    for item in episodes[20:]:
        for test in (single, together, reference):
            test.add(*item)
        assert [single.shares(c) for c in order] == [together.shares(c) for c in order]
    if settle is None:  # nothing settled: every later answer is the reference's too
        assert all(together.shares(c) == reference.shares(c) for c in order)


@pytest.mark.parametrize("samples", [2, 3])
def test_counting_stopped_at_a_share_below_one_recounts_exactly(samples):
    """Under the ``aliased`` settling a concept is no longer counted from its first share
    below 1 (its verdict is known); its shares are still the reference's, counted again (with
    ``samples`` = 2 by a test of their own: the settling's counts are the verdicts only)."""
    reference = AliasingTest(2, 4, 2, samples)
    test = PurityTest(2, 4, 2, samples, settle="aliased")
    for obs, acts in (([0, 1, 2], [0, 0]), ([0, 1, 3], [0, 0]), ([0, 1, 3], [0, 0])):
        for counts in (test, reference):
            counts.add(np.array(obs), np.array(acts))
    assert test.ask(np.array([0])) is None and test._settled[0]  # stopped at a second end
    assert test.shares(0) == reference.shares(0) == (2 / 3, 1.0)
    assert not test._tracked[0]  # settled: no longer counted


def _judge_rounds(seed, judged, depth):
    """Judge random concepts after each episode (:meth:`PurityTest.impure`, the ``aliased``
    settling, ``samples`` = 2) and check every round's verdicts against ``Identifier._pure``
    from the reference's exact shares; the outcomes judged (0, 1 or 0.5: below 1)."""
    params = DiscoveryParams(min_purity=1.0, purity_depth=depth)
    n_obs, n_actions = 9, 3
    test = PurityTest.for_params(n_actions, n_obs, params)
    assert test.settle == "aliased" and test.samples == 2
    reference = AliasingTest(n_actions, n_obs, params.purity_depth, params.purity_samples)
    rng = np.random.default_rng(seed)
    aliased, noisy_pass = np.zeros(n_obs, dtype=bool), np.zeros(n_obs, dtype=bool)
    expected_aliased = np.zeros(n_obs, dtype=bool)
    outcomes = set()
    for item in _episodes(seed, 40):
        test.add(*item)
        reference.add(*item)
        mask = rng.random(n_obs) < judged
        impure, failing = test.impure(mask, params, aliased, noisy_pass)
        expected = np.zeros(n_obs, dtype=bool)
        for c in np.flatnonzero(mask).tolist():
            if expected_aliased[c]:
                expected[c] = True
                continue
            value = reference.shares(c)[0]
            expected_aliased[c] = 0.0 < value < 1.0
            expected[c] = not value >= 1.0
            outcomes.add(value if value in (0.0, 1.0) else 0.5)
        assert impure.tolist() == expected.tolist()
        assert failing == expected.sum()
        assert aliased.tolist() == expected_aliased.tolist()
    assert not noisy_pass.any()
    return outcomes


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**16), judged=st.floats(0.1, 1.0), depth=st.sampled_from([1, 2, 4]))
def test_verdicts_without_counts_decide_what_the_exact_shares_decide(seed, judged, depth):
    """The ``aliased`` settling with ``samples`` = 2 keeps no counts, only what the verdict
    needs: a round's verdicts (random concepts judged, some first asked late) are those of
    ``Identifier._pure`` from the reference's exact shares, settling the same concepts."""
    _judge_rounds(seed, judged, depth)


def test_verdicts_without_counts_see_passing_and_settled_concepts():
    """(The rounds above judge concepts that pass, fail for want of samples and settle.)"""
    assert _judge_rounds(0, 1.0, 1) == {0.0, 0.5, 1.0}


class _OneAtATime(PurityTest):
    """The compiled counts, asked one concept at a time through ``Identifier._pure``."""


@pytest.mark.parametrize(
    ("preset", "overrides"),
    [("improved", {}), ("history", {}), ("history", {"noisy_purity": 0.0, "purity_margin": 0.0})],
    ids=["improved", "history", "history-settling"],
)
def test_compiled_verdicts_equal_the_plain_decisions(monkeypatch, preset, overrides):
    """Whole runs: the identifier's verdicts of a round in one compiled call (first queries
    counted together) decide exactly what ``Identifier._pure`` decides concept by concept:
    the same landmarks, statistics, episodes and settled concepts."""
    from landmark_rl.discovery import identify

    models = [load_domain("four_rooms")] + [generator.generate(*m) for m in (
        generator.DESIGN_SET_3[0], ("rooms_grid", 0))]  # fmt: skip
    arms = (identify._CompiledPurity, _OneAtATime)
    settled = found = 0
    for model in models:
        runs = []
        for compiled in arms:
            monkeypatch.setattr(identify, "_CompiledPurity", compiled)
            made = []
            original = identify.Identifier.__init__

            def init(self, *args, original=original, made=made, **kwargs):
                original(self, *args, **kwargs)
                made.append(self)

            monkeypatch.setattr(identify.Identifier, "__init__", init)
            params = DiscoveryParams.preset(preset, **overrides)
            run = learn(model, "sarsa_landmark_ddcf", episodes=250, seed=5, discovery=params)
            monkeypatch.setattr(identify.Identifier, "__init__", original)
            identifier = made[-1]
            assert identifier._batched_purity == (compiled is not _OneAtATime)
            stats = {k: v for k, v in vars(run.discovery).items() if "cpu" not in k}
            runs.append((stats, run.steps.tolist(), identifier._aliased.tolist(),
                         identifier._noisy_pass.tolist()))  # fmt: skip
        assert runs[0] == runs[1]
        settled += sum(runs[0][2]) + sum(runs[0][3])
        found += len(runs[0][0]["landmarks"])
    assert found > 0  # something to agree on
    # Some concept was settled (the same way); the history preset's noisy threshold settles none.
    assert settled > 0 or (preset == "history" and not overrides)


def _groups_seen(episodes, depth, times):
    """(concept, action sequence) groups seen at least ``times`` times (plain Python)."""
    seen: dict[tuple[int, ...], int] = {}
    for observations, actions in episodes:
        for t in range(len(actions)):
            for j in range(min(depth, len(actions) - t)):
                group = (int(observations[t]), *actions[t : t + j + 1].tolist())
                seen[group] = seen.get(group, 0) + 1
    return sum(1 for count in seen.values() if count >= times)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**16),
    samples=st.integers(1, 4),
    margin=st.sampled_from([0.0, 0.7]),
)
def test_groups_seen_once_have_no_row_and_change_no_answer(seed, samples, margin):
    """A group seen once is its visit's position until a second visit (samples >= 2): the
    answers stay the plain reference's at every depth (long shared prefixes that part late),
    and only the groups seen twice have rows."""
    rng = np.random.default_rng(seed)
    n_obs, n_actions, depth = 6, 2, 8
    test = PurityTest(n_actions, n_obs, depth, samples, margin=margin)  # none settled
    episodes = []
    for k in range(40):
        # Few actions, mostly repeated: many visits share deep prefixes and part late.
        length = int(rng.integers(1, 25))
        actions = (rng.random(length) < 0.2).astype(np.int64)
        observations = np.empty(length + 1, dtype=np.int64)
        observations[0] = rng.integers(0, 2)
        for t, a in enumerate(actions.tolist()):
            step = 1 + a if rng.random() < 0.9 else 3
            observations[t + 1] = (observations[t] + step) % n_obs
        episodes.append((observations, actions))
        test.add(observations, actions)
        if k % 5 == 4:
            concepts = np.arange(n_obs)
            answers = test.answers(concepts)
            for c in range(n_obs):
                expected = purity_reference(episodes, n_actions, depth, samples, margin, c)
                assert tuple(answers[c]) == expected, (k, c)
    assert test.n_groups == _groups_seen(episodes, depth, 2 if samples >= 2 else 1)


@pytest.mark.parametrize("settle", [None, "aliased"])
def test_an_episode_with_fewer_actions_counts_the_actions_given(settle):
    """Actions missing at an episode's end stop its sequences there (the steps after them
    are not counted), as in the reference; extra ones are not read."""
    reference = AliasingTest(2, 4, 3, 2)
    test = PurityTest(2, 4, 3, 2, settle=settle)
    for obs, acts in (([0, 1, 2, 3], [0, 0]), ([0, 1, 2, 0], [0, 0, 1, 1, 1]), ([0, 1, 3], [0])):
        test.add(np.array(obs), np.array(acts))
        reference.add(np.array(obs), np.array(acts)[: len(obs) - 1])
    assert [test.shares(c) for c in range(4)] == [reference.shares(c) for c in range(4)]
    assert test.shares(0) == (1.0, 1.0)  # (0, 0) twice, ending in 2 both times
