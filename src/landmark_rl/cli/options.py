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
    "TARGET_HELP",
    "add_pomdp_arguments",
    "bounded_int",
    "check_pomdp_options_apply",
    "is_pomdp_path",
    "load_target",
    "nonempty",
    "plural",
    "pomdp_options",
]

#: What a TARGET argument may be, for the help of every subcommand that takes one.
TARGET_HELP = (
    "a domain name (landmark-rl domains), minigrid:<env-id>[?seed=N], gym:<id>, "
    "generate:<kind>[?seed=N] (landmark-rl generate --help), a .map file or a .POMDP file"
)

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


def _state_list(text: str) -> str:
    """A non-empty --terminal-states / --goal-states value (names are resolved by the reader)."""
    if not text.replace(",", " ").split():
        raise argparse.ArgumentTypeError(
            f"expected comma-separated state names or indices, got {text!r} (no state)"
        )
    return text


def add_pomdp_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--terminal-states``, ``--goal-states``, ``--success-reward``, ``--tolerance``."""
    group = parser.add_argument_group(".POMDP files (episode ends the format lacks)")
    group.add_argument(
        "--terminal-states",
        metavar="STATES",
        type=_state_list,
        help="comma-separated state names or indices whose entry ends an episode "
        "(default: from the file's landmark-rl comments, else none: episodes end at the step cap)",
    )
    group.add_argument(
        "--goal-states",
        metavar="STATES",
        type=_state_list,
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


#: ``run``'s flag of each learning parameter that not every learner reads (its argparse dest is
#: the field's name, except where the flag negates it).
LEARNING_FLAGS = {
    "window": "--window",
    "window_actions": "--window-without-actions",
    "qmdp_epsilon": "--qmdp-epsilon",
    "shaping": "--shaping",
    "shaping_scale": "--shaping-scale",
    "memory_split": "--memory-split",
    "memory_cap": "--memory-cap",
    "alpha": "--alpha",
    "lam": "--lam",
    "epsilon_start": "--epsilon-start",
    "epsilon_end": "--epsilon-end",
    "epsilon_schedule": "--epsilon-schedule",
    "trace_cutoff": "--trace-cutoff",
}


def _learning_value(args: argparse.Namespace, field: str) -> Any:
    if field == "window_actions":
        return not args.window_without_actions
    return getattr(args, field)


def resolve_algorithm_entry(args: argparse.Namespace) -> None:
    """Let ``--algorithm`` name any entry of a spec's algorithm list: an entry that is not a
    learner of its own (``sarsa_landmark_shaped``, ``sarsa_window_3``,
    ``sarsa_landmark_mdd_improved``) becomes its learner with the parameters it sets, as in a
    spec; ``args.entry`` keeps the name given. A flag that contradicts the entry is refused."""
    from landmark_rl.agents.params import LearningParams
    from landmark_rl.paper import ALGORITHMS

    args.entry = args.algorithm
    entry = next((a for a in ALGORITHMS if a.name == args.algorithm), None)
    if entry is None:
        # Said here, with every entry --algorithm takes (the learners' list alone omits
        # sarsa_window_3, the *_improved and *_shaped entries).
        plugin = (
            "; a plug-in (module:function) runs from a spec's 'algorithms' "
            "(docs/experiments.md), not from run"
            if ":" in args.algorithm
            else ""
        )
        raise LandmarkRLError(
            f"--algorithm: unknown algorithm {args.algorithm!r}{plugin}; expected one of "
            f"{', '.join(a.name for a in ALGORITHMS)}"
        )
    if entry.learner == entry.name:
        return
    defaults = LearningParams()
    for field, value in entry.learning:
        given = _learning_value(args, field)
        if given != getattr(defaults, field) and given != value:
            raise LandmarkRLError(
                f"{LEARNING_FLAGS.get(field, field)}: {entry.name} sets {field} = {value!r}; "
                f"for another value run --algorithm {entry.learner} with the flag"
            )
        if field == "window_actions":
            args.window_without_actions = not value
        else:
            setattr(args, field, value)
    if entry.preset is not None and entry.preset != "paper":
        if args.discovery_preset not in (None, entry.preset):
            raise LandmarkRLError(
                f"--discovery-preset {args.discovery_preset}: {entry.name} runs the "
                f"{entry.preset} preset (its name says so); run --algorithm {entry.learner} "
                "for another"
            )
        args.discovery_preset = entry.preset
    args.algorithm = entry.learner


def check_learning_options_apply(args: argparse.Namespace) -> None:
    """LandmarkRLError, in one line, when a learning option of ``run`` has a value (other than
    its default) that ``args.algorithm`` does not read: naming the option and the learners it
    applies to (:data:`landmark_rl.agents.params.PARAMETER_LEARNERS`)."""
    from landmark_rl.agents.params import LearningParams, check_parameters_apply
    from landmark_rl.paper import ALGORITHMS

    defaults = LearningParams()
    entry = getattr(args, "entry", None)
    entry_sets = {field for a in ALGORITHMS if a.name == entry for field, _ in a.learning}
    given = [
        field
        for field in LEARNING_FLAGS
        if field not in entry_sets and _learning_value(args, field) != getattr(defaults, field)
    ]
    check_parameters_apply(args.algorithm, given, flag=lambda field: LEARNING_FLAGS[field])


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
