"""What a TARGET names — a paper domain, a grid-map file, a ``.POMDP`` file or a MiniGrid layout
(``minigrid:<env-id>?seed=N``) — read in one place.

The command line's TARGET and a string given to :func:`landmark_rl.agents.learn` mean the same
(docs/decisions.md#load-target). This module sits above :mod:`landmark_rl.domains` and
:mod:`landmark_rl.io`, the two readers it chooses between; the argparse options of ``.POMDP``
files are in :mod:`landmark_rl.cli.options`.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

from landmark_rl import domains
from landmark_rl.errors import LandmarkRLError
from landmark_rl.io.reader import read_pomdp
from landmark_rl.model import FinitePOMDP

#: Suffix of the grid-map files of :func:`landmark_rl.domains.load_map` (docs/map-format.md).
MAP_SUFFIX = ".map"


#: Gymnasium's environment id: ``[namespace/]name[-vN]`` (gymnasium.envs.registration).
_GYM_ID_RE = re.compile(r"(?:[\w:.-]+/)?[\w.-]+?(?:-v\d+)?")
_MODULE_RE = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*")


@lru_cache(maxsize=1)
def _distribution_packages() -> frozenset[str]:
    from importlib.metadata import packages_distributions

    return frozenset(packages_distributions())


def check_gym_id(env_id: str) -> str:
    """``env_id`` unchanged when ``gymnasium.make`` may be given it, else LandmarkRLError.

    ``module:EnvId`` makes gymnasium import ``module`` first (to register its environments):
    that import runs the module's code, so it is allowed only for a module of an installed
    distribution (not the standard library, not a file of the current folder) and only when the
    rest is a well-formed id; nothing is imported before the id has been checked.
    """
    module, sep, name = env_id.partition(":")
    if not sep:
        module, name = "", env_id
    if not name or ":" in name or not _GYM_ID_RE.fullmatch(name):
        raise LandmarkRLError(
            f"TARGET gym:{env_id}: expected gym:[module:][namespace/]Name[-vN], e.g. "
            "gym:CliffWalking-v1"
        )
    if sep:
        top = module.split(".")[0]
        if not _MODULE_RE.fullmatch(module) or top not in _distribution_packages():
            raise LandmarkRLError(
                f"TARGET gym:{env_id}: {module!r} is not a module of an installed distribution; "
                "gym:module:Id imports only such modules (to register their environments)"
            )
    return env_id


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
        try:
            return domains.load_domain(target)
        except LandmarkRLError:
            raise
        except Exception as error:  # an optional dependency of one MiniGrid env
            if isinstance(error, ImportError) or type(error).__name__ == "DependencyNotInstalled":
                message = (str(error).splitlines() or [type(error).__name__])[0]
                raise LandmarkRLError(f"TARGET {target}: {message}") from None
            raise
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
