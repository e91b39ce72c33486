"""The paper's five benchmark domains, the grid-map format, and a registry.

>>> from landmark_rl.domains import load_domain
>>> model = load_domain("four_rooms")
>>> model.n_states, model.n_observations, len(model.landmark_states)
(404, 40, 4)

A name ``<domain>_layout_<index>`` is a member of a pool of other layouts that match the
domain's Table 1 row (:mod:`landmark_rl.domains.layout_pools`).

A name ``minigrid_<env-id>_seed<N>`` (or a TARGET ``minigrid:<env-id>?seed=N``) is one MiniGrid
layout compiled by :mod:`landmark_rl.domains.minigrid` (the optional extra ``minigrid``).

Domains are built once per process (cached); :func:`load_map` builds a user's own map file (format:
:mod:`landmark_rl.domains.mapfile`, ``docs/map-format.md``).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from functools import cache
from typing import Any

from landmark_rl import paper as _paper
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP

from . import (
    elevator,
    four_rooms,
    generator,
    gym_tabular,
    large_landmark_grid,
    layout_pools,
    minigrid,
    virtual_office,
    zigzag,
)
from .mapfile import GridMap, MapError, build_grid_pomdp, load_map, parse_map, read_map

__all__ = [
    "DEFAULT_EPISODES",
    "DOMAIN_NAMES",
    "GYM_IDS",
    "PAPER_TABLE1",
    "TABLE1_NOTES",
    "GridMap",
    "MapError",
    "build_grid_pomdp",
    "load_domain",
    "load_map",
    "parse_map",
    "read_map",
    "register_domain",
]

# The registry lives in landmark_rl.paper; these names are its aliases.
DOMAIN_NAMES = _paper.DOMAIN_NAMES
#: Table 1 of the paper: sizes and landmark states (goal states included).
PAPER_TABLE1 = _paper.PAPER_TABLE1
#: Where a domain departs from its Table 1 row, and why; listings should show it.
TABLE1_NOTES: dict[str, str] = {}
#: Episodes per run in the paper's experiments.
DEFAULT_EPISODES = _paper.PAPER_EPISODES
GYM_IDS = _paper.GYM_IDS

_BUILDERS: dict[str, Callable[[], FinitePOMDP]] = {
    "four_rooms": four_rooms.build,
    "zigzag": zigzag.build,
    "virtual_office": virtual_office.build,
    "large_landmark_grid": large_landmark_grid.build,
    "elevator_escape": elevator.build_elevator_escape,
}


#: Domains named by an experiment spec's file targets (``map_<stem>``, ``pomdp_<stem>``): name →
#: builder, see :func:`register_domain`.
_REGISTERED: dict[str, Callable[[], FinitePOMDP]] = {}
_GENERATED_RE = re.compile(r"gen_([a-z_]+)_([0-9]+)")


def register_domain(name: str, builder: Callable[[], FinitePOMDP]) -> None:
    """Make :func:`load_domain` build ``name`` with ``builder`` (called on every load: a file
    target's builder caches by the file's content itself, so an edited file is read again).

    Raises:
        LandmarkRLError: ``name`` is not a non-empty string or names one of the paper's domains
            (which it would replace), or ``builder`` is not callable.
    """
    if not isinstance(name, str) or not name:
        raise LandmarkRLError(f"register_domain: name must be a non-empty string, got {name!r}")
    if name in DOMAIN_NAMES:
        raise LandmarkRLError(
            f"register_domain: {name!r} is one of the paper's domains; choose another name"
        )
    if not callable(builder):
        raise LandmarkRLError(
            f"register_domain: builder must be a function returning a FinitePOMDP, got "
            f"{type(builder).__name__}"
        )
    _REGISTERED[name] = builder


def load_domain(name: Any) -> FinitePOMDP:
    """The paper's domain ``name`` as a FinitePOMDP (built once, then cached; models are immutable).

    A MiniGrid name or TARGET (:func:`landmark_rl.domains.minigrid.is_minigrid_name`) is compiled
    from its layout instead; ``gen_<kind>_<seed>`` is a generated map
    (:func:`landmark_rl.domains.generator.generate`); ``tabular_<id>[+observe_<f>]`` a compiled
    tabular Gymnasium env (:mod:`landmark_rl.domains.gym_tabular`); a name given to
    :func:`register_domain` (a spec's file target) is built by its builder.

    Raises:
        LandmarkRLError: ``name`` is none of these.
    """
    if isinstance(name, str) and name in _REGISTERED:
        model = _REGISTERED[name]()
        if not isinstance(model, FinitePOMDP):
            raise LandmarkRLError(
                f"domain {name!r}: its registered builder returned {type(model).__name__}; "
                "expected a FinitePOMDP"
            )
        return model
    if not isinstance(name, str):
        # Before the cache, which would refuse an unhashable name with a TypeError.
        raise LandmarkRLError(f"unknown domain {name!r}; expected one of {', '.join(DOMAIN_NAMES)}")
    return _load_named(name)


@cache
def _load_named(name: str) -> FinitePOMDP:
    if isinstance(name, str) and name.startswith(gym_tabular.NAME_PREFIX):
        return gym_tabular.load(name)
    generated = _GENERATED_RE.fullmatch(name) if isinstance(name, str) else None
    if generated is not None and generated.group(1) in generator.KINDS:
        return generator.generate(generated.group(1), int(generated.group(2)))
    if minigrid.is_minigrid_name(name):
        return minigrid.load(name)
    if layout_pools.is_layout_name(name):
        return layout_pools.load_layout(name)
    try:
        builder = _BUILDERS[name]
    except (KeyError, TypeError):
        raise LandmarkRLError(
            f"unknown domain {name!r}; expected one of {', '.join(DOMAIN_NAMES)}"
        ) from None
    return builder()


if set(_BUILDERS) != set(DOMAIN_NAMES):  # pragma: no cover - a registry edit without a builder
    raise RuntimeError("landmark_rl.domains: a paper domain without a builder")
