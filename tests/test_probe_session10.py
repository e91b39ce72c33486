"""Regressions for the hostile-user probe of session 10: output to a full standard output, a
``.POMDP`` file cut short inside its header, and what a new user met on the CLI. Every bad input
is one clear line naming what is wrong and what was expected."""

from __future__ import annotations

import errno
import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from landmark_rl.cli import main
from landmark_rl.errors import PomdpFileError
from landmark_rl.io.reader import parse_pomdp, read_pomdp

CORPUS = Path(__file__).resolve().parents[1].parent / "shared" / "pomdp-corpus"


# ------------------------------------------------------------------- a full standard output
class _FullStream(io.StringIO):
    """A text stream whose every write fails as a full disk does."""

    def write(self, text: str) -> int:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@pytest.mark.parametrize(
    "argv",
    [
        ["domains", "--json"],
        ["domains"],
        ["landmarks", "zigzag", "--json"],
        ["generate", "--kind", "rooms_row", "--seed", "1"],
        ["--version"],
        ["run", "--help"],
    ],
)
def test_a_full_stdout_is_named_in_one_error_line(monkeypatch, capsys, argv):
    capsys.readouterr()
    stderr = io.StringIO()
    monkeypatch.setattr(sys, "stdout", _FullStream())
    monkeypatch.setattr(sys, "stderr", stderr)
    status = main(argv)
    lines = stderr.getvalue().splitlines()
    assert status == 1, lines
    assert lines == ["error: cannot write to standard output: No space left on device"]


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
@pytest.mark.parametrize("argv", [["domains", "--json"], ["--version"]])
def test_a_full_stdout_in_a_real_process_is_one_line(argv):
    with open("/dev/full", "w") as full:
        done = subprocess.run(
            [sys.executable, "-m", "landmark_rl", *argv],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
            check=False,
        )
    assert done.returncode == 1, done.stderr
    assert done.stderr.splitlines()[-1:] == [
        "error: cannot write to standard output: No space left on device"
    ], done.stderr
    assert "Traceback" not in done.stderr


def test_a_closed_pipe_on_stdout_is_still_quiet(monkeypatch, capsys):
    class _Gone(io.StringIO):
        def write(self, text: str) -> int:
            raise BrokenPipeError(errno.EPIPE, "Broken pipe")

    stderr = io.StringIO()
    monkeypatch.setattr(sys, "stdout", _Gone())
    monkeypatch.setattr(sys, "stderr", stderr)
    monkeypatch.setattr("landmark_rl.cli._silence_stdout", lambda: None)
    assert main(["domains", "--json"]) == 0
    assert stderr.getvalue() == ""


# -------------------------------------------------------- a .POMDP file cut short in its header
HEADER = "discount: 0.95\nvalues: reward\nstates: 3\nactions: 2\nobservations: 2\n"


@pytest.mark.parametrize(
    ("text", "where", "expected"),
    [
        (
            "discount: 0.95\nvalues: reward\nstates: 3\n",
            "f.POMDP:3:10:",
            "the file ends inside its header: expected 'actions:' next "
            "(also missing: 'observations:')",
        ),
        (
            "discount: 0.95\n",
            "f.POMDP:1:15:",
            "expected 'states:' next (also missing: 'actions:', 'observations:')",
        ),
        (HEADER.replace("discount: 0.95\n", ""), "f.POMDP:4:16:", "expected 'discount:' next"),
        (HEADER, "f.POMDP:5:16:", "ends after its header: expected 'T:' and 'O:' specifications"),
        ("", "f.POMDP:1:1:", "no statements: expected a .POMDP header"),
        ("# only a comment\n", "f.POMDP:1:17:", "no statements: expected a .POMDP header"),
    ],
)
def test_a_file_cut_short_in_its_header_says_where_and_what_comes_next(text, where, expected):
    with pytest.raises(PomdpFileError) as caught:
        parse_pomdp(text, source="f.POMDP")
    message = str(caught.value)
    assert message.startswith(where) and expected in message, message
    assert "the file has no 'discount:'" not in message and "\n" not in message


def test_a_count_followed_by_a_cut_keyword_points_at_the_keyword():
    # "states: 11\na" is a download cut inside "actions:": the fault is the "a", not the count.
    with pytest.raises(PomdpFileError) as caught:
        parse_pomdp("discount: 0.95\nstates: 11\na", source="f.POMDP")
    assert str(caught.value).startswith("f.POMDP:3:1: expected a statement"), caught.value
    assert "found 'a'" in str(caught.value)


@pytest.mark.skipif(not CORPUS.is_dir(), reason="needs ../shared/pomdp-corpus")
def test_a_corpus_file_truncated_in_its_header_never_blames_discount(tmp_path):
    text = (CORPUS / "4x3.95.POMDP").read_text()
    body = text.index("\nT:")
    for cut in range(text.index("discount:") + len("discount: 0.95"), body):
        try:
            parse_pomdp(text[:cut], source="cut.POMDP")
        except PomdpFileError as error:
            assert "expected" in str(error) and "no 'discount:'" not in str(error), (cut, error)
        else:
            pytest.fail(f"a file cut at byte {cut} was accepted")


def test_the_cli_names_the_truncated_file_and_line(tmp_path, capsys):
    path = tmp_path / "cut.POMDP"
    path.write_text("discount: 0.95\nvalues: reward\nstates: 3\n")
    assert main(["run", str(path), "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith(f"error: {path}:3:10: the file ends inside its header"), err
    assert "expected 'actions:' next" in err[-1]
    with pytest.raises(PomdpFileError, match="ends inside its header"):
        read_pomdp(path)
