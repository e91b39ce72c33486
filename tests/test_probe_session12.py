"""Regressions for session 11's probe leftovers: an item listed twice is pointed at where it is
written the second time, and a discovery preset without sweep entries (``history``) is refused
saying why and where it does run."""

from __future__ import annotations

from pathlib import Path

import pytest

from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments import spec_text
from landmark_rl.experiments.spec import parse_spec

SPEC = """\
name = "t"
root_seed = 3
runs = 1
domains = ["zigzag", "four_rooms"]
algorithms = ["sarsa_landmark_ddcf"]

[episodes]
zigzag = 5
four_rooms = 5
"""


def _error(text: str) -> str:
    with pytest.raises(LandmarkRLError) as info:
        parse_spec(text, "t.toml")
    message = str(info.value)
    assert "\n" not in message
    return message


@pytest.mark.parametrize(
    ("domains", "line", "column"),
    [
        ('["zigzag", "four_rooms", "zigzag"]', 4, 36),
        ("['zigzag', \"four_rooms\", 'zigzag']", 4, 36),
        ('[\n  "zigzag",\n  "four_rooms",\n  "zigzag",\n]', 7, 3),
        ('["four_rooms",\n "zigzag", "zigzag"]', 5, 12),
    ],
)
def test_an_item_listed_twice_is_pointed_at_its_second_writing(domains, line, column):
    text = SPEC.replace('["zigzag", "four_rooms"]', domains)
    message = _error(text)
    assert message.startswith(f"t.toml:{line}:{column}: 'domains' lists 'zigzag' twice"), message


def test_locate_finds_the_first_writing_when_asked_past_the_last():
    text = 'domains = ["a", "b"]\n'
    assert spec_text.locate(text, ("domains",), "b") == (1, 17)
    assert spec_text.locate(text, ("domains",), "b", occurrence=2) == (1, 17)
    assert spec_text.locate(text, ("domains",), "c") == (1, 1)


def test_a_preset_without_sweep_entries_is_refused_saying_where_it_runs():
    text = SPEC.replace("runs = 1", 'runs = 1\ndiscovery_presets = ["paper", "history"]')
    message = _error(text)
    assert message.startswith("t.toml:4:31: "), message
    assert "'history', a preset without sweep entries" in message
    assert "--discovery-preset history" in message
    # A name that is no preset at all keeps the plain refusal.
    text = SPEC.replace("runs = 1", 'runs = 1\ndiscovery_presets = ["paper", "histroy"]')
    assert "unknown name 'histroy'; allowed: paper, improved" in _error(text)


@pytest.mark.parametrize("check", ["check_output_writable", "check_output_directory"])
def test_an_output_folder_that_cannot_be_looked_at_is_named_by_both_checks(
    tmp_path, monkeypatch, check
):
    """Both output checks walk the parents alike: a folder the system will not stat is one line
    with its reason (the file check used to skip it and fail later on the probe file)."""
    from landmark_rl import files

    hidden = tmp_path / "hidden"
    real_stat = files.os.stat

    def stat(path, *args, **kwargs):
        if Path(path) == hidden:
            raise PermissionError(13, "Permission denied", str(path))
        return real_stat(path, *args, **kwargs)

    monkeypatch.setattr(files.os, "stat", stat)
    target = hidden / "out" / "x.json"
    with pytest.raises(LandmarkRLError) as info:
        getattr(files, check)(target, "--out")
    assert str(info.value) == f"--out {target}: Permission denied"
    (tmp_path / "plain").write_text("")
    with pytest.raises(LandmarkRLError, match="is a regular file; expected a directory"):
        getattr(files, check)(tmp_path / "plain" / "x.json", "--out")


@pytest.mark.parametrize(
    ("name", "column", "code"), [("a\x1b[31mred", 8, "001B"), ("x\ty", 8, "0009")]
)
def test_a_map_name_with_a_control_character_is_refused_where_written(name, column, code):
    """A map's name reaches tables, figure titles and terminals: an ESC in it would start a
    terminal sequence there. Printable names, any script, still read."""
    from landmark_rl.domains.mapfile import parse_map

    grid = "map:\n#####\n#S.G#\n#####\n"
    with pytest.raises(LandmarkRLError) as info:
        parse_map(f"name: {name}\n{grid}", "m.map")
    assert str(info.value) == (
        f"m.map:1:{column}: 'name:' holds the control character U+{code}; expected printable text"
    )
    assert parse_map(f"name: Café 東京 ‍ok\n{grid}", "m.map").name == "Café 東京 ‍ok"
