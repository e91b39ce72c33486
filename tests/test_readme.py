"""The README's commands, run as a user would: every shell block and every Python snippet.

Each fenced ``sh`` block runs in bash (``set -euo pipefail``) in a fresh temporary directory
holding a copy of the clone's ``examples/`` and ``experiments/``, with ``landmark-rl`` on the PATH
running this tree's sources. Each ``python`` block runs verbatim in its own interpreter there.
A block may be preceded by one marker line:

* ``<!-- readme-test: skip (why) -->``: not run (the reason must be given);
* ``<!-- readme-test: ci -->``: run only when ``LANDMARK_RL_CI=1`` (``.ci/run`` sets it), for
  blocks too slow for ``make test`` on a laptop.

A block that uses an optional extra (a ``minigrid:`` TARGET) is skipped, with the reason, when
the extra's module is not installed.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
import textwrap
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: The READMEs whose blocks run (paths relative to the clone's root, where their commands run).
READMES = ("README.md", "examples/README.md", "docs/getting-started.md")
MARKER = re.compile(r"<!--\s*readme-test:\s*(\w+)\s*(.*?)\s*-->")
FENCE = re.compile(r"^\s*```(\w*)\s*$")  # also indented, inside a list item
#: Directories of the clone the README's commands read.
CLONE_DIRS = ("examples", "experiments")
#: Optional extras a block can need: a string its text contains → the extra's module.
EXTRAS = {"minigrid:": "minigrid"}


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


def missing_extra(
    block: Block, find_spec: Callable[[str], Any] = importlib.util.find_spec
) -> str | None:
    """The optional extra ``block`` needs that is not installed, or None."""
    for needle, module in EXTRAS.items():
        if needle in block.text and find_spec(module) is None:
            return module
    return None


BLOCKS = [
    block
    for name in READMES
    for block in readme_blocks((ROOT / name).read_text(encoding="utf-8"), name)
    if block.language in ("sh", "python")
]


def _params(
    blocks: Iterable[Block] = BLOCKS,
    find_spec: Callable[[str], Any] = importlib.util.find_spec,
):
    for block in blocks:
        marks = []
        extra = missing_extra(block, find_spec)
        if extra:
            marks.append(
                pytest.mark.skip(
                    reason=f"needs the {extra} extra: pip install 'landmark-rl[{extra}]'"
                )
            )
        elif block.marker == "skip":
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


def test_a_minigrid_block_is_skipped_when_the_extra_is_absent():
    minigrid, plain = readme_blocks(
        "```sh\nlandmark-rl show minigrid:MiniGrid-Empty-5x5-v0\n```\n"
        "```sh\nlandmark-rl domains\n```\n"
    )
    absent, installed = (lambda name: None), (lambda name: object())
    assert missing_extra(minigrid, absent) == "minigrid"
    assert missing_extra(minigrid, installed) is None
    assert missing_extra(plain, absent) is None
    # The README's own MiniGrid block is seen, and its parameter carries the skip and its reason.
    needing = [b for b in BLOCKS if b.file == "README.md" and missing_extra(b, absent)]
    assert needing
    for param in _params(needing, absent):
        (mark,) = param.marks
        assert mark.name == "skip" and "minigrid extra" in mark.kwargs["reason"]
    assert all(not param.marks for param in _params(needing, installed))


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
