"""Atomic output: a file is complete or absent, never half-written, and keeps ordinary modes."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest

from landmark_rl.experiments.store import RunRecord, read_run, write_run
from landmark_rl.files import atomic_open, save_figure_atomically, write_text_atomically


class Boom(Exception):
    pass


def test_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "report.md"
    write_text_atomically(target, "old\n")
    with pytest.raises(Boom), atomic_open(target) as handle:
        handle.write("half of the new")
        raise Boom
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.md"]


def test_failed_first_write_leaves_nothing(tmp_path):
    target = tmp_path / "sub" / "curve.csv"
    with pytest.raises(Boom), atomic_open(target, "w", newline="") as handle:
        handle.write("episode,steps\n")
        raise Boom
    assert list((tmp_path / "sub").iterdir()) == []


def test_written_files_get_the_umask_mode(tmp_path):
    old = os.umask(0o022)
    try:
        target = write_text_atomically(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(target.stat().st_mode) == 0o644


def test_figure_failure_leaves_no_file(tmp_path):
    class FailingFigure:
        def savefig(self, path, **kwargs):
            with open(path, "wb") as handle:
                handle.write(b"\x89PNG half")
            raise Boom

    with pytest.raises(Boom):
        save_figure_atomically(FailingFigure(), tmp_path / "map.png")
    assert list(tmp_path.iterdir()) == []


def test_figure_format_follows_the_final_name(tmp_path):
    from matplotlib.figure import Figure

    figure = Figure()
    figure.add_subplot().plot([0, 1], [1, 0])
    png = save_figure_atomically(figure, tmp_path / "a.png")
    svg = save_figure_atomically(figure, tmp_path / "a.svg")
    assert png.read_bytes().startswith(b"\x89PNG")
    assert b"<svg" in svg.read_bytes()[:500]


def test_interrupted_run_write_keeps_the_previous_run(tmp_path, monkeypatch):
    path = tmp_path / "four_rooms" / "sarsa_lambda" / "run_0000.npz"
    first = RunRecord(data={"steps": np.arange(5), "returns": np.ones(5)})
    write_run(path, first)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez_compressed", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_run(path, RunRecord(data={"steps": np.zeros(5), "returns": np.zeros(5)}))
    assert read_run(path).digest == first.digest
    assert sorted(p.name for p in path.parent.iterdir()) == ["run_0000.npz"]
