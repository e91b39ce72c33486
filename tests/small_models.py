"""Small hand-made models the tests share (not part of the package: production code never
needs them)."""

from __future__ import annotations

import numpy as np

from landmark_rl.model import FinitePOMDP, Presentation


def corridor(n: int, *, name: str = "corridor") -> FinitePOMDP:
    """A fully observable corridor: a small problem for tests.

    States 0 … n − 1 on a line; action 0 moves east, action 1 west (a wall at either end);
    observation = state; start in state 0; state n − 1 is the terminal goal; no rewards.
    """
    states = np.arange(n)
    east, west = np.minimum(states + 1, n - 1), np.maximum(states - 1, 0)
    ones = np.ones(n)
    start = np.zeros(n)
    start[0] = 1.0
    terminal = np.zeros(n, dtype=bool)
    terminal[-1] = True
    return FinitePOMDP.from_triples(
        n, 2, n,
        transitions=(np.repeat([0, 1], n), np.tile(states, 2), np.concatenate([east, west]),
                     np.tile(ones, 2)),
        observations=(np.repeat([0, 1], n), np.tile(states, 2), np.tile(states, 2),
                      np.tile(ones, 2)),
        start=start, terminal=terminal, presentation=Presentation(name=name),
    )  # fmt: skip


def plugin_on_path(tmp_path, monkeypatch, name: str, source: str):
    """Write a plug-in module ``name`` with ``source`` where imports find it; yields its name and
    forgets the module afterwards (use with ``yield from`` in a fixture)."""
    import sys

    (tmp_path / f"{name}.py").write_text(source)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield name
    sys.modules.pop(name, None)
