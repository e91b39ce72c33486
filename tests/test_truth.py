"""The ground truth a sweep stores (truth.json) and what reads it: the JSON form of DomainTruth,
the store writing and checking it, a resumed run and the report after a domain changed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from landmark_rl import domains
from landmark_rl.domains import load_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import domain_fingerprint, parse_spec
from landmark_rl.experiments.store import (
    TRUTH,
    RunRecord,
    RunStore,
    load_truth,
    stored_fingerprints,
)
from landmark_rl.experiments.worker import Task, run_task
from landmark_rl.files import directory_lock
from landmark_rl.model import DomainTruth, ModelError
from landmark_rl.report.build import build_report, write_report

SPEC = """
name = "truth"
root_seed = 5
runs = 2
domains = ["four_rooms", "zigzag"]
algorithms = ["sarsa_lambda", "sarsa_landmark"]
[episodes]
four_rooms = 20
zigzag = 20
"""


def _fake_run(spec, address) -> RunRecord:
    """A stored run without learning: the store and the report only need its arrays."""
    n = spec.episodes[address.domain]
    steps = np.full(n, 50 + address.run, dtype=np.int64)
    return RunRecord(
        data={"steps": steps, "returns": -0.01 * steps, "success": np.ones(n, dtype=bool)},
        timing={"wall_seconds": 1.0, "learning_cpu_seconds": 0.5},
    )


@pytest.fixture
def swept(tmp_path):
    """A prepared store with every run but the last written through the worker."""
    spec = parse_spec(SPEC, source="truth.toml")
    store = RunStore(tmp_path / "results", spec)
    store.prepare()
    addresses = store.addresses()
    with directory_lock(store.root, root=store.results_dir):  # as the sweep driver holds it
        assert run_task(Task(str(store.results_dir), spec, tuple(addresses[:-1])), _fake_run) == 7
    return spec, store, addresses[-1]


@pytest.fixture
def zigzag_changed(monkeypatch):
    """zigzag's builder now builds another model (as an edited map or builder would)."""
    domains._load_named.cache_clear()
    changed = load_domain("four_rooms").replace(name="zigzag")
    monkeypatch.setitem(domains._BUILDERS, "zigzag", lambda: changed)
    domains._load_named.cache_clear()
    yield changed
    monkeypatch.undo()
    domains._load_named.cache_clear()


# ----------------------------------------------------------------------------- DomainTruth


@pytest.mark.parametrize("name", ["four_rooms", "elevator_escape"])
def test_domain_truth_is_the_models_and_round_trips_through_json(name):
    model = load_domain(name)
    truth = model.truth
    assert (truth.n_states, truth.n_actions, truth.n_observations) == (
        model.n_states,
        model.n_actions,
        model.n_observations,
    )
    assert truth.fingerprint == model.fingerprint
    assert truth.landmark_states.tolist() == model.landmark_states.tolist()
    assert truth.designer_landmark_observations.tolist() == (
        np.flatnonzero(model.designer_landmark_mask).tolist()
    )
    again = DomainTruth.from_json(json.loads(json.dumps(truth.to_json())), "x.json")
    assert again == truth
    assert again != DomainTruth.from_json(load_domain("zigzag").truth.to_json(), "y.json")


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("fingerprint", "not-hex", "'fingerprint' as 16 hex digits"),
        ("landmark_states", [5, 3], "not sorted"),
        ("landmark_observations", [10**9], "indices below"),
        ("n_states", True, "integer >= 1"),
        ("schema", 99, "truth schema"),
    ],
)
def test_a_malformed_truth_is_refused_in_one_line(key, value, expected):
    data = load_domain("four_rooms").truth.to_json() | {key: value}
    with pytest.raises(ModelError) as error:
        DomainTruth.from_json(data, "x.json: four_rooms")
    message = str(error.value)
    assert message.startswith("x.json: four_rooms:") and expected in message
    assert "\n" not in message


# ----------------------------------------------------------------------------- the store


def test_prepare_stores_every_domains_truth(swept):
    spec, store, _ = swept
    assert (store.root / TRUTH).is_file()
    assert load_truth(store.root) == {d: load_domain(d).truth for d in spec.domains}
    assert stored_fingerprints(store.root) == {d: domain_fingerprint(d) for d in spec.domains}


def test_an_older_store_without_truth_gets_it_when_resumed(swept):
    spec, store, _ = swept
    (store.root / TRUTH).unlink()
    with pytest.raises(LandmarkRLError, match=r"missing .*resume the sweep once"):
        build_report(store.root)
    RunStore(store.results_dir, spec).prepare()  # what resuming the sweep does first
    assert load_truth(store.root)["zigzag"] == load_domain("zigzag").truth
    assert build_report(store.root).table1


def test_an_edited_truth_file_is_refused(swept):
    spec, store, _ = swept
    path = store.root / TRUTH
    content = json.loads(path.read_text(encoding="utf-8"))
    content["fingerprints"]["zigzag"] = "0" * 16
    path.write_text(json.dumps(content), encoding="utf-8")
    with pytest.raises(LandmarkRLError, match="zigzag: its fingerprint differs") as error:
        load_truth(store.root)
    assert "\n" not in str(error.value)
    with pytest.raises(LandmarkRLError, match=r"zigzag was fingerprint 0{16} when this sweep"):
        RunStore(store.results_dir, spec).prepare()


# ----------------------------------------------------------------------------- a changed domain


def test_a_resumed_run_of_a_changed_domain_is_refused(swept, zigzag_changed):
    spec, store, last = swept
    assert last.domain == "zigzag" and not store.is_complete(last)
    assert domain_fingerprint("zigzag") == zigzag_changed.fingerprint  # the change took hold
    with (
        directory_lock(store.root, root=store.results_dir),
        pytest.raises(LandmarkRLError) as error,
    ):
        run_task(Task(str(store.results_dir), spec, (last,)), _fake_run)
    message = str(error.value)
    assert "\n" not in message and str(store.root / TRUTH) in message
    assert (
        "zigzag was fingerprint" in message
        and "changed, and its runs would mix two models" in message
    )
    assert not store.is_complete(last)


def test_the_report_of_a_changed_domain_reads_the_stored_truth_and_refuses_to_redraw(
    swept, zigzag_changed, tmp_path
):
    _, store, _ = swept
    (stored,) = [r for r in build_report(store.root).table1 if r["domain"] == "zigzag"]
    zigzag = load_truth(store.root)["zigzag"]
    assert (stored["states"], stored["landmarks"]) == (
        zigzag.n_states,
        len(zigzag.landmark_states),
    )
    # Today's build of zigzag is another model: the table above is not made from it.
    assert (zigzag_changed.n_states, len(zigzag_changed.landmark_states)) != (
        stored["states"],
        stored["landmarks"],
    )
    with pytest.raises(
        LandmarkRLError,
        match=r"zigzag was fingerprint .* changed, and its runs would mix two models",
    ):
        write_report(store.root, tmp_path / "report")  # the domain figures need the model
    assert not (tmp_path / "report" / "report.md").exists()
    write_report(store.root, tmp_path / "tables", figures=False)
    assert (tmp_path / "tables" / "report.md").exists()
