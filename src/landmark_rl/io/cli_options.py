"""Command-line options shared by every subcommand that accepts a ``.POMDP`` file."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from landmark_rl.errors import LandmarkRLError
from landmark_rl.io.reader import DEFAULT_TOLERANCE, read_pomdp
from landmark_rl.model import FinitePOMDP

#: Suffix of the grid-map files of :func:`landmark_rl.domains.load_map` (docs/map-format.md).
MAP_SUFFIX = ".map"


def _tolerance(text: str) -> float:
    """``--tolerance``: a number in [0, 1) (NaN would switch the row-sum check off)."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1), got {text!r}")
    return value


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def add_pomdp_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--terminal-states``, ``--goal-states``, ``--success-reward``, ``--tolerance``."""
    group = parser.add_argument_group(".POMDP files (episode ends the format lacks)")
    group.add_argument(
        "--terminal-states",
        metavar="STATES",
        help="comma-separated state names or indices whose entry ends an episode "
        "(default: from the file's landmark-rl comments, else none: episodes end at the step cap)",
    )
    group.add_argument(
        "--goal-states",
        metavar="STATES",
        help="comma-separated states whose entry ends an episode as a success "
        "(default: the terminal states)",
    )
    group.add_argument(
        "--success-reward",
        metavar="R",
        type=_finite,
        help="a transition rewarded with at least R ends the episode as a success "
        "(it is redirected to an absorbing goal copy of its target state)",
    )
    group.add_argument(
        "--tolerance",
        metavar="EPS",
        type=_tolerance,
        default=DEFAULT_TOLERANCE,
        help=f"rows of T and O may sum to 1 ± EPS (default {DEFAULT_TOLERANCE:g}, pomdp-solve's)",
    )


def pomdp_options(args: argparse.Namespace) -> dict[str, Any]:
    """The keyword arguments of :func:`read_pomdp` from arguments parsed by the options above."""
    return {
        "terminal_states": getattr(args, "terminal_states", None),
        "goal_states": getattr(args, "goal_states", None),
        "success_reward": getattr(args, "success_reward", None),
        "tolerance": getattr(args, "tolerance", DEFAULT_TOLERANCE),
    }


def is_pomdp_path(target: str) -> bool:
    """True when ``target`` names a ``.POMDP`` file: by suffix (any case), or an existing file
    that is not a map file (``.map``)."""
    path = Path(target)
    if path.suffix.lower() == MAP_SUFFIX:
        return False
    return path.suffix.lower() == ".pomdp" or path.is_file()


def load_target(target: str, args: argparse.Namespace | None = None) -> FinitePOMDP:
    """The model a command-line TARGET names: a domain name, a map file or a ``.POMDP`` file.

    A name of :data:`landmark_rl.domains.DOMAIN_NAMES` wins over a file of that name; a path
    ending in ``.map`` is read by :func:`landmark_rl.domains.load_map`; a path ending in
    ``.POMDP`` (any case), or any other existing file, by :func:`read_pomdp` with the options
    of :func:`add_pomdp_arguments`. Anything else is looked up as a domain name, so a typo gives
    the list of known domains.
    """
    from landmark_rl import domains

    if target in domains.DOMAIN_NAMES:
        return domains.load_domain(target)
    if Path(target).suffix.lower() == MAP_SUFFIX:
        return domains.load_map(target)
    if is_pomdp_path(target):
        options = pomdp_options(args) if args is not None else {}
        return read_pomdp(target, **options)
    raise LandmarkRLError(
        f"unknown domain {target!r}; expected one of {', '.join(domains.DOMAIN_NAMES)}, "
        "a .map file or a .POMDP file"
    )
