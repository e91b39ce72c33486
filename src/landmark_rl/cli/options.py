"""Command-line options shared by every subcommand that accepts a TARGET (``.POMDP`` files)."""

from __future__ import annotations

import argparse
from typing import Any

from landmark_rl import domains, targets
from landmark_rl.errors import LandmarkRLError
from landmark_rl.io.reader import DEFAULT_TOLERANCE
from landmark_rl.model import FinitePOMDP
from landmark_rl.targets import is_pomdp_path

__all__ = [
    "add_pomdp_arguments",
    "bounded_int",
    "check_pomdp_options_apply",
    "is_pomdp_path",
    "load_target",
    "nonempty",
    "plural",
    "pomdp_options",
]

#: The ``.POMDP`` options and their flags (see :func:`check_pomdp_options_apply`).
POMDP_FLAGS = {
    "terminal_states": "--terminal-states",
    "goal_states": "--goal-states",
    "success_reward": "--success-reward",
    "tolerance": "--tolerance",
}


def nonempty(text: str) -> str:
    """An argparse type: the text unchanged, but never empty or blank (it would mean 'here')."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a value, got an empty string")
    return text


def bounded_int(low: int, high: int):
    """An argparse type: an integer in ``[low, high]`` (checked when the options are parsed,
    before any work)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if not low <= value <= high:
            shown = text if len(text) < 30 else text[:30] + "…"
            raise argparse.ArgumentTypeError(f"expected an integer in {low}..{high}, got {shown}")
        return value

    parse.__name__ = "integer"  # argparse names the type in its messages
    return parse


def plural(count: int, word: str) -> str:
    """``1 run``, ``2 runs`` (regular English plurals only: every word the CLI counts)."""
    return f"{count} {word}" if count == 1 else f"{count} {word}s"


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
        default=None,
        help=f"rows of T and O may sum to 1 ± EPS (default {DEFAULT_TOLERANCE:g}, pomdp-solve's)",
    )


def pomdp_options(args: argparse.Namespace) -> dict[str, Any]:
    """The keyword arguments of :func:`read_pomdp` from arguments parsed by the options above."""
    return {
        "terminal_states": getattr(args, "terminal_states", None),
        "goal_states": getattr(args, "goal_states", None),
        "success_reward": getattr(args, "success_reward", None),
        "tolerance": DEFAULT_TOLERANCE
        if getattr(args, "tolerance", None) is None
        else args.tolerance,
    }


def target_kind(target: str) -> str:
    """What a TARGET string names, in words, for messages."""
    if target.startswith("gym:"):
        return "a Gymnasium environment"
    if target.startswith(targets.GENERATE_PREFIX):
        return "a generated map"
    if domains.minigrid.is_minigrid_name(target):
        return "a MiniGrid layout"
    if target in domains.DOMAIN_NAMES:
        return "a domain"
    if target.lower().endswith(targets.MAP_SUFFIX):
        return "a map file"
    return "a .POMDP file" if is_pomdp_path(target) else "not a known target"


def check_pomdp_options_apply(target: str, args: argparse.Namespace | None) -> None:
    """LandmarkRLError when a ``.POMDP`` option is given for a target that is no ``.POMDP`` file
    (it would be silently ignored: a domain, map or environment says its own episode ends)."""
    if args is None or target_kind(target) == "a .POMDP file":
        return
    for key, flag in POMDP_FLAGS.items():
        if getattr(args, key, None) is not None:
            raise LandmarkRLError(
                f"{flag} applies to .POMDP files only; {target} is {target_kind(target)}, "
                "which defines its own episode ends and rows"
            )


def load_target(target: str, args: argparse.Namespace | None = None) -> FinitePOMDP:
    """:func:`landmark_rl.targets.load_target` with the ``.POMDP`` options of parsed ``args``."""
    check_pomdp_options_apply(target, args)
    return targets.load_target(target, pomdp_options(args) if args is not None else None)
