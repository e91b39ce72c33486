"""The README's commands, run as a user would: every shell block and every Python snippet.

Each fenced ``sh`` block runs in bash (``set -euo pipefail``) in a fresh temporary directory
holding a copy of the clone's ``examples/`` and ``experiments/``, with ``landmark-rl`` on the PATH
running this tree's sources. Each ``python`` block runs verbatim in its own interpreter there.
A block may be preceded by one marker line:

* ``<!-- readme-test: skip (why) -->``: not run (the reason must be given);
* ``<!-- readme-test: ci -->``: run only when ``LANDMARK_RL_CI=1`` (``.ci/run`` sets it), for
  blocks too slow for ``make test`` on a laptop.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: The READMEs whose blocks run (paths relative to the clone's root, where their commands run).
READMES = ("README.md", "examples/README.md")
MARKER = re.compile(r"<!--\s*readme-test:\s*(\w+)\s*(.*?)\s*-->")
FENCE = re.compile(r"^\s*```(\w*)\s*$")  # also indented, inside a list item
#: Directories of the clone the README's commands read.
CLONE_DIRS = ("examples", "experiments")


@dataclass(frozen=True)
class Block:
    file: str
    language: str
    line: int  # 1-based line of the opening fence
    text: str
    marker: str  # "", "skip" or "ci"
    reason: str


def readme_blocks(text: str, file: str = "README.md") -> list[Block]:
    """The fenced blocks of ``text`` with the marker of the line before each."""
    blocks, lines = [], text.splitlines()
    i = 0
    while i < len(lines):
        match = FENCE.match(lines[i])
        if not match or not match.group(1):
            i += 1
            continue
        start = i
        body = []
        i += 1
        while i < len(lines) and not lines[i].lstrip().startswith("```"):
            body.append(lines[i])
            i += 1
        previous = next((ln for ln in reversed(lines[:start]) if ln.strip()), "")
        marker = MARKER.search(previous)
        blocks.append(
            Block(
                file=file,
                language=match.group(1),
                line=start + 1,
                text=textwrap.dedent("\n".join(body)) + "\n",
                marker=marker.group(1) if marker else "",
                reason=marker.group(2) if marker else "",
            )
        )
        i += 1
    return blocks


BLOCKS = [
    block
    for name in READMES
    for block in readme_blocks((ROOT / name).read_text(encoding="utf-8"), name)
    if block.language in ("sh", "python")
]


def _params():
    for block in BLOCKS:
        marks = []
        if block.marker == "skip":
            marks.append(pytest.mark.skip(reason=f"README marks it: {block.reason}"))
        elif block.marker == "ci":
            marks += [
                pytest.mark.slow,
                pytest.mark.skipif(
                    os.environ.get("LANDMARK_RL_CI") != "1",
                    reason="slow README block: runs in CI (LANDMARK_RL_CI=1)",
                ),
            ]
        yield pytest.param(block, id=f"{block.file}:{block.line}-{block.language}", marks=marks)


@pytest.fixture()
def user_dir(tmp_path):
    """A temporary working directory with the clone's example files and a landmark-rl command."""
    work = tmp_path / "work"
    work.mkdir()
    for name in CLONE_DIRS:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, work / name)
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    shim = bin_dir / "landmark-rl"
    shim.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m landmark_rl "$@"\n', encoding="utf-8")
    shim.chmod(0o755)
    env = {
        **os.environ,
        "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}",
        "PYTHONPATH": str(ROOT / "src"),
        "MPLBACKEND": "Agg",
    }
    return work, env


def test_the_readme_has_the_blocks_this_test_runs():
    languages = [b.language for b in BLOCKS if b.file == "README.md"]
    assert languages.count("sh") >= 3 and languages.count("python") >= 1
    for block in BLOCKS:
        assert block.marker in ("", "skip", "ci"), block
        assert block.marker != "skip" or block.reason, f"line {block.line}: skip needs a reason"
    assert sum(1 for b in BLOCKS if b.marker == "") >= 2  # most of the README runs in make test


def test_marker_parsing_sees_the_line_before_a_fence():
    text = "a\n<!-- readme-test: skip (a cluster) -->\n```sh\nfalse\n```\n\n```python\nx = 1\n```\n"
    first, second = readme_blocks(text)
    assert (first.marker, first.reason, first.text, first.line) == (
        "skip",
        "(a cluster)",
        "false\n",
        3,
    )
    assert (second.marker, second.language, second.text) == ("", "python", "x = 1\n")


@pytest.mark.parametrize("block", list(_params()))
def test_readme_block_runs(block, user_dir):
    work, env = user_dir
    if block.language == "sh":
        command = ["bash", "-c", "set -euo pipefail\n" + block.text]
    else:
        command = [sys.executable, "-c", block.text]
    done = subprocess.run(command, cwd=work, env=env, capture_output=True, text=True, timeout=3600)
    assert done.returncode == 0, (
        f"{block.file} line {block.line} ({block.language}) failed with {done.returncode}:\n"
        f"--- stdout\n{done.stdout[-3000:]}\n--- stderr\n{done.stderr[-3000:]}"
    )
    assert "Traceback" not in done.stderr
