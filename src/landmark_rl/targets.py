"""What a TARGET names — a paper domain, a grid-map file, a ``.POMDP`` file or a MiniGrid layout
(``minigrid:<env-id>?seed=N``) — read in one place.

The command line's TARGET and a string given to :func:`landmark_rl.agents.learn` mean the same
(docs/decisions.md#load-target). This module sits above :mod:`landmark_rl.domains` and
:mod:`landmark_rl.io`, the two readers it chooses between; the argparse options of ``.POMDP``
files are in :mod:`landmark_rl.cli.options`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from landmark_rl import domains
from landmark_rl.errors import LandmarkRLError
from landmark_rl.io.reader import read_pomdp
from landmark_rl.model import FinitePOMDP

#: Suffix of the grid-map files of :func:`landmark_rl.domains.load_map` (docs/map-format.md).
MAP_SUFFIX = ".map"


def is_pomdp_path(target: str) -> bool:
    """True when ``target`` names a ``.POMDP`` file: by suffix (any case), or an existing file
    that is not a map file (``.map``)."""
    path = Path(target)
    if path.suffix.lower() == MAP_SUFFIX:
        return False
    return path.suffix.lower() == ".pomdp" or path.is_file()


def load_target(target: str, pomdp_options: Mapping[str, Any] | None = None) -> FinitePOMDP:
    """The model a TARGET names: a domain name, a map file, a ``.POMDP`` file or a MiniGrid layout.

    A name of :data:`landmark_rl.domains.DOMAIN_NAMES` wins over a file of that name; a path
    ending in ``.map`` is read by :func:`landmark_rl.domains.load_map`; a path ending in
    ``.POMDP`` (any case), or any other existing file, by :func:`read_pomdp` with
    ``pomdp_options`` (its keyword arguments). Anything else is looked up as a domain name, so a
    typo gives the list of known domains. ``minigrid:<env-id>[?seed=N&...]`` (and its domain name
    ``minigrid_<env-id>_seed<N>``) is one MiniGrid layout compiled by
    :mod:`landmark_rl.domains.minigrid`. ``<domain>_layout_<index>`` is a member of a domain's
    pool of Table-1-exact layouts (:mod:`landmark_rl.domains.layout_pools`).
    """
    if domains.minigrid.is_minigrid_name(target):
        return domains.load_domain(target)
    if target.startswith("gym:"):
        # A live environment has no model to list landmarks of or to draw (probe F7).
        raise LandmarkRLError(
            f"TARGET {target}: this needs a model target (a domain name, a .map or .POMDP file, "
            "or minigrid:<env-id>); gym:<id> targets are for run and learn() only"
        )
    if target in domains.DOMAIN_NAMES or domains.layout_pools.is_layout_name(target):
        return domains.load_domain(target)
    if Path(target).suffix.lower() == MAP_SUFFIX:
        return domains.load_map(target)
    if is_pomdp_path(target):
        return read_pomdp(target, **dict(pomdp_options or {}))
    raise LandmarkRLError(
        f"unknown domain {target!r}; expected one of {', '.join(domains.DOMAIN_NAMES)}, "
        "a .map file, a .POMDP file or "
        "minigrid:<env-id>[?seed=N&direction=0|1&actions=auto|all&max_states=N]"
    )
