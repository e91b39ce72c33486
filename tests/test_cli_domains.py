"""The ``domains`` and ``show`` subcommands."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.image
import pytest

from landmark_rl import domains, figures
from landmark_rl.cli import main

KEYS = ("states", "actions", "observations", "landmarks")


def test_domains_json_lists_ours_beside_the_papers(capsys):
    assert main(["domains", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [row["name"] for row in rows] == list(domains.DOMAIN_NAMES)
    for row in rows:
        model = domains.load_domain(row["name"])
        assert row["states"] == model.n_states
        assert row["actions"] == model.n_actions
        assert row["observations"] == model.n_observations
        assert row["landmarks"] == len(model.landmark_states)
        assert row["paper"] == {key: domains.PAPER_TABLE1[row["name"]][key] for key in KEYS}
        assert row["matches"] == all(row[key] == row["paper"][key] for key in KEYS)
        assert isinstance(row["note"], str)
        if not row["matches"]:
            assert row["mismatched"]


def test_domains_table_names_every_domain_and_says_whether_it_matches(capsys):
    assert main(["domains"]) == 0
    out = capsys.readouterr().out
    json_rows = {row["name"]: row for row in _json_rows(capsys)}
    for name in domains.DOMAIN_NAMES:
        line = next(line for line in out.splitlines() if f" {name} " in line)
        assert ("yes" in line) == json_rows[name]["matches"]
        assert str(json_rows[name]["paper"]["states"]) in line
    for name, row in json_rows.items():
        if row["note"]:
            assert f"note, {name}" in out


def _json_rows(capsys):
    main(["domains", "--json"])
    return json.loads(capsys.readouterr().out)


def test_show_prints_the_marked_map(capsys):
    assert main(["show", "four_rooms"]) == 0
    out = capsys.readouterr().out
    model = domains.load_domain("four_rooms")
    assert figures.text_map(model) in out
    assert f"{model.n_states} states" in out
    assert "goal observations" in out and "landmark observations" in out


def test_show_writes_map_and_graph_figures(tmp_path, capsys):
    assert main(["show", "virtual_office", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for kind in ("map", "observation_graph"):
        # The names the report uses for the same figures (docs/results/figures/).
        path = tmp_path / f"domain_virtual_office_{kind}.png"
        assert matplotlib.image.imread(path).shape[2] in (3, 4)
        assert f"wrote {path}" in out
    assert not list(tmp_path.glob("*.svg"))


def test_show_svg_and_a_map_file(tmp_path, capsys):
    map_file = Path(domains.__file__).parent / "maps" / "zigzag.map"
    assert main(["show", str(map_file), "--out", str(tmp_path), "--svg"]) == 0
    out = capsys.readouterr().out
    assert figures.text_map(domains.load_domain("zigzag")) in out
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "domain_zigzag_map.png", "domain_zigzag_map.svg",
        "domain_zigzag_observation_graph.png", "domain_zigzag_observation_graph.svg",
    ]  # fmt: skip


def test_show_rejects_unknown_names_and_missing_files(capsys, tmp_path):
    assert main(["show", "no_such_domain"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: unknown domain 'no_such_domain'") and "four_rooms" in err
    assert main(["show", str(tmp_path / "missing.map")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "missing.map" in err and "Traceback" not in err


def test_show_draws_a_pomdp_file_without_layout(tmp_path, capsys):
    corpus = Path(__file__).resolve().parents[2] / "shared" / "pomdp-corpus"
    path = corpus / "4x3.95.POMDP"
    if not path.exists():
        pytest.skip("POMDP corpus not available")
    assert main(["show", str(path), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("4x3.95: 11 states, 4 actions, 6 observations")
    for kind in ("map", "observation_graph"):
        assert matplotlib.image.imread(tmp_path / f"domain_4x3.95_{kind}.png").ndim == 3
