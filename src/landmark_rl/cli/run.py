"""``landmark-rl run``: learn on one target and print a summary (or JSON, or a learning curve).

TARGET is a domain name (``four_rooms``), ``gym:<id>`` for any installed Gymnasium environment
with Discrete spaces (``gym:CliffWalking-v1``), a grid-map file (``*.map``) or a Cassandra
``.POMDP`` file.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl.agents import jit_cache, learn
from landmark_rl.agents.api import GYM_PREFIX, make_gym_env, recorded_target
from landmark_rl.agents.beyond import BEYOND_ALGORITHMS, beyond_config
from landmark_rl.agents.params import (
    ALGORITHMS,
    BASELINE_ALGORITHMS,
    DISCOVERY_ALGORITHMS,
    EPSILON_SCHEDULES,
    MAX_EPISODES,
    MEMORY_SPLITS,
    PARAMETER_LEARNERS,
    LearningParams,
    check_algorithm,
)
from landmark_rl.cli.options import (
    TARGET_HELP,
    add_pomdp_arguments,
    check_learning_options_apply,
    check_pomdp_options_apply,
    is_pomdp_path,
    load_target,
    nonempty,
    pomdp_options,
    resolve_algorithm_entry,
)
from landmark_rl.continuous.target import ContinuousTarget
from landmark_rl.discovery import PRESET_NAMES, DiscoveryParams
from landmark_rl.discovery.report import format_landmarks
from landmark_rl.errors import LandmarkRLError
from landmark_rl.files import (
    atomic_open,
    check_output_writable,
    save_figure_atomically,
)
from landmark_rl.model import FinitePOMDP

#: The learners that read --lam (the others refuse it).
LAM_LEARNERS = PARAMETER_LEARNERS["lam"]


def register(subparsers: argparse._SubParsersAction) -> None:
    defaults = LearningParams()
    parser = subparsers.add_parser(
        "run",
        help="learn on a domain, a Gymnasium env, a map or a .POMDP file and summarise the run",
        description="Run Sarsa(λ), SarsaLandmark, SarsaLandmark with automatic landmark "
        "discovery (MDD, DDCF), SarsaLandmark without landmarks (sarsa_landmark_none, the "
        "λ = 1 ablation), a baseline (sarsa_state, sarsa_window, qmdp) or a learner beyond trace "
        "cutting (q_lambda, q_landmark*, sarsa_landmark_memory*) on one target. "
        f"TARGET: {TARGET_HELP}. The learning curve: --curve-out PREFIX.",
    )
    parser.add_argument("target", metavar="TARGET", help=TARGET_HELP)
    parser.add_argument(
        "--algorithm",
        default="sarsa_landmark",
        metavar="NAME",
        help=f"one of {', '.join(ALGORITHMS)}, or an entry of a spec that sets a learner's "
        "parameters (sarsa_landmark_shaped, sarsa_window_3, *_improved; default: "
        "sarsa_landmark)",
    )
    parser.add_argument("--episodes", type=int, help="episodes (default: the domain's, else 2000)")
    # default None: a --seed given beside --seeds, which it would not change, is refused.
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: 0)")
    parser.add_argument(
        "--alpha", type=float, default=defaults.alpha, help="step size α (default: %(default)s)"
    )
    parser.add_argument(
        "--gamma", type=float, default=defaults.gamma, help="discount γ (default: %(default)s)"
    )
    parser.add_argument(
        "--lam",
        type=float,
        default=defaults.lam,
        help=f"trace decay λ of {', '.join(LAM_LEARNERS[:-1])} and {LAM_LEARNERS[-1]} (the "
        "landmark rule keeps λ = 1; default: %(default)s)",
    )
    parser.add_argument(
        "--epsilon-start",
        type=float,
        default=defaults.epsilon_start,
        help="ε in episode 1 (default: %(default)s)",
    )
    parser.add_argument(
        "--epsilon-end",
        type=float,
        default=defaults.epsilon_end,
        help="ε in the last episode (default: %(default)s)",
    )
    parser.add_argument(
        "--epsilon-schedule",
        default=defaults.epsilon_schedule,
        metavar="NAME",
        help=f"{' or '.join(EPSILON_SCHEDULES)} (constant uses --epsilon-start; "
        "default: %(default)s)",
    )
    parser.add_argument(
        "--max-steps",
        type=int,
        default=defaults.max_steps,
        help="step cap per episode (default: %(default)s)",
    )
    parser.add_argument(
        "--trace-cutoff",
        type=float,
        default=defaults.trace_cutoff,
        help="traces below this are set to 0 (default 0: the exact algorithm; > 0 approximates)",
    )
    parser.add_argument(
        "--window",
        type=int,
        default=defaults.window,
        metavar="K",
        help="sarsa_window: observations in the table key (default: %(default)s)",
    )
    parser.add_argument(
        "--window-without-actions",
        action="store_true",
        help="sarsa_window: key on the observations only, not the actions between them",
    )
    parser.add_argument(
        "--qmdp-epsilon",
        type=float,
        default=defaults.qmdp_epsilon,
        help="qmdp: ε of every episode (default: %(default)s)",
    )
    parser.add_argument(
        "--shaping",
        action="store_true",
        help="sarsa_landmark*, sarsa_landmark_memory*: landmark-order shaping of the reward the "
        "learner sees (reported returns stay the environment's)",
    )
    parser.add_argument(
        "--shaping-scale",
        type=float,
        default=defaults.shaping_scale,
        help="with --shaping: Φ = scale · max|reward| · mean position (default: %(default)s)",
    )
    parser.add_argument(
        "--memory-split",
        default=defaults.memory_split,
        choices=MEMORY_SPLITS,
        help="sarsa_landmark_memory_*: rows of a landmark identified online start as a copy of "
        "the no-landmark rows or at 0 (default: %(default)s)",
    )
    parser.add_argument(
        "--memory-cap",
        type=int,
        default=defaults.memory_cap,
        help="sarsa_landmark_memory*: most table rows (default: %(default)s)",
    )
    parser.add_argument(
        "--evaluate",
        type=int,
        default=0,
        metavar="N",
        help="after learning, run the final policy greedily (ε = 0) for N episodes and report "
        "its mean steps and success (default: 0, none)",
    )
    parser.add_argument(
        "--landmarks",
        metavar="OBS",
        help="comma-separated observation names or indices for sarsa_landmark "
        "(default: the domain's designer landmarks)",
    )
    parser.add_argument(
        "--discovery-preset",
        default=None,
        choices=PRESET_NAMES,
        help="landmark identification preset of the discovery algorithms: paper (the paper's, "
        "default), improved (designed on generated maps) or history (landmarks by a "
        "history-independence test; docs/semantics.md#history-preset)",
    )
    parser.add_argument(
        "--curve-out",
        metavar="PREFIX",
        type=nonempty,
        help="write the learning curve to PREFIX.csv, PREFIX.png and PREFIX.svg (a directory: "
        "curve.csv, curve.png and curve.svg inside it; missing folders are created; a trailing "
        ".csv, .png or .svg is dropped)",
    )
    parser.add_argument(
        "--seeds",
        metavar="LIST",
        type=nonempty,
        help="run every seed of LIST (0-9, 0,3,5 or 0-4,7; seed i as --seed i) and print the mean "
        "over seeds with bootstrap intervals; with --algorithm A,B,... each later algorithm is "
        "compared with the first, paired by seed (docs/seeds.md)",
    )
    parser.add_argument(
        "--save",
        metavar="PATH",
        type=nonempty,
        help="write the learned result (Q table, curve, landmarks, parameters, seed) to PATH as "
        ".npz, for landmark-rl evaluate and landmark_rl.load_result",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--show-landmarks",
        action="store_true",
        help="list the identified landmarks (discovery algorithms)",
    )
    parser.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    add_pomdp_arguments(parser)
    parser.set_defaults(handler=run)


def load_run_target(target: str, args: argparse.Namespace | None = None) -> Any:
    """The object ``learn()`` takes for a TARGET string (model or Gymnasium env)."""
    if target.startswith(GYM_PREFIX):
        check_pomdp_options_apply(target, args)
        return make_gym_env(target)
    return load_target(target, args)


def check_evaluate(episodes: int) -> None:
    """Refuse a bad ``--evaluate`` before learning, not after a run it would then waste."""
    if episodes < 0:
        raise LandmarkRLError(f"--evaluate must be 0 or a positive integer, got {episodes}")
    if episodes > MAX_EPISODES:
        raise LandmarkRLError(f"--evaluate is {episodes}, more than the cap {MAX_EPISODES}")


def _landmark_list(text: str | None) -> list[int | str] | None:
    if text is None:
        return None
    items = [item.strip() for item in text.split(",")]
    if not all(items):
        raise LandmarkRLError(
            f"--landmarks {text!r}: expected comma-separated observation names or indices, "
            "none of them empty"
        )
    twice = next((item for i, item in enumerate(items) if item in items[:i]), None)
    if twice is not None:
        # As --seeds and --algorithm refuse a repeat: a slip in the list, not a wish.
        raise LandmarkRLError(
            f"--landmarks {text!r}: {twice!r} is named twice; expected each observation once"
        )
    return [int(item) if re.fullmatch(r"[0-9]+", item) else item for item in items]


def check_run_options(args: argparse.Namespace) -> None:
    """Refuse, before any work, options that would be ignored for the given algorithm."""
    beyond = BEYOND_ALGORITHMS.get(args.algorithm)
    given = args.algorithm == "sarsa_landmark" or (
        beyond is not None and beyond.landmarks == "given"
    )
    online = args.algorithm in DISCOVERY_ALGORITHMS or (
        beyond is not None and beyond.landmarks == "online"
    )
    if args.landmarks is not None and not given:
        raise LandmarkRLError(
            "--landmarks applies to the algorithms given landmarks (sarsa_landmark, q_landmark, "
            f"sarsa_landmark_memory); {args.algorithm} "
            + ("identifies its own landmarks" if online else "uses no landmarks")
        )
    if args.discovery_preset is not None and args.algorithm not in DISCOVERY_ALGORITHMS:
        reason = (
            "its preset is part of its name: the *_improved entries run the improved preset"
            if online
            else "it identifies no landmarks"
        )
        raise LandmarkRLError(
            f"--discovery-preset applies to {', '.join(DISCOVERY_ALGORITHMS)} only, "
            f"not {args.algorithm} ({reason})"
        )
    _landmark_list(args.landmarks)
    if args.curve_out:
        paths = curve_paths(args.curve_out)
        for path in paths:  # said before the run, not after it; missing folders are created
            check_output_writable(path, "--curve-out")


def _observation_name(target: Any, o: int) -> str:
    names = getattr(target, "observation_names", None)
    return names[o] if names is not None else str(o)


def learning_params(args: argparse.Namespace) -> LearningParams:
    """The learning parameters the options name; a bad value's error names its flag
    (``--max-steps``), not the field (``max_steps``) the user never typed."""
    try:
        return _learning_params(args)
    except LandmarkRLError as error:
        word, _, rest = str(error).partition(" ")
        field_name = word.rstrip(":")
        if field_name in LearningParams.__dataclass_fields__ and hasattr(args, field_name):
            flag = "--" + field_name.replace("_", "-") + word[len(field_name) :]
            raise LandmarkRLError(f"{flag} {rest}") from None
        raise


def _learning_params(args: argparse.Namespace) -> LearningParams:
    return LearningParams(
        alpha=args.alpha,
        gamma=args.gamma,
        lam=args.lam,
        epsilon_start=args.epsilon_start,
        epsilon_end=args.epsilon_end,
        epsilon_schedule=args.epsilon_schedule,
        episodes=args.episodes,
        max_steps=args.max_steps,
        trace_cutoff=args.trace_cutoff,
        window=args.window,
        window_actions=not args.window_without_actions,
        qmdp_epsilon=args.qmdp_epsilon,
        shaping=args.shaping,
        shaping_scale=args.shaping_scale,
        memory_split=args.memory_split,
        memory_cap=args.memory_cap,
    )


def _notify_cold(target: Any, algorithm: str, params: LearningParams) -> None:
    """Say, before a model target's first run, that compiling the kernels takes a while."""
    modules: tuple[str, ...] = jit_cache.LEARNING_MODULES
    if algorithm in DISCOVERY_ALGORITHMS:
        modules += jit_cache.DISCOVERY_MODULES
    if algorithm in BASELINE_ALGORITHMS:
        modules += jit_cache.BASELINE_MODULES
    if beyond_config(algorithm, params) is not None:
        modules += jit_cache.BEYOND_MODULES
    jit_cache.notify_if_cold(modules)


def learn_once(
    args: argparse.Namespace,
    target: Any,
    algorithm: str,
    params: LearningParams,
    seed: int,
    show_progress: bool,
    several: bool = False,
) -> tuple[Any, dict[str, Any]]:
    """One run of ``algorithm`` with ``seed``: the result and its summary (as ``run`` prints);
    ``several``: one of many runs, named in its warnings."""
    discovery = None
    if algorithm in DISCOVERY_ALGORITHMS:
        discovery = DiscoveryParams.preset(args.discovery_preset or "paper")
    result = learn(
        target,
        algorithm,
        seed=seed,
        params=params,
        landmarks=_landmark_list(args.landmarks),
        progress=show_progress,
        discovery=discovery,
    )
    model = target if isinstance(target, FinitePOMDP) else None
    if result.discovery is not None and len(result.landmarks) == 0:
        warn_no_landmarks(result, f"{algorithm} seed {seed}: " if several else "", discovery)
    names_from = model if model is not None else getattr(target.unwrapped, "model", None)
    summary = result.summary()
    summary["algorithm"] = args.entry  # a spec entry's name (sarsa_landmark_shaped) as given
    summary["landmarks"] = [_observation_name(names_from, int(o)) for o in result.landmarks]
    summary["params"] = result.params.to_dict()
    if args.evaluate:
        greedy = result.evaluate(episodes=args.evaluate, seed=seed)
        summary["greedy_mean_steps"] = greedy.mean_steps
        summary["greedy_success_rate"] = greedy.success_rate
    if result.discovery is not None:
        summary["discovery_preset"] = args.discovery_preset or "paper"
        summary["precision"] = result.discovery.precision
        summary["recall"] = result.discovery.recall
    reasons = UNDEFINED_REASONS
    if isinstance(target, ContinuousTarget):
        reasons = {**UNDEFINED_REASONS, **CONTINUOUS_UNDEFINED_REASONS}
    undefined = {
        key: reasons.get(key, "undefined")
        for key, value in summary.items()
        if isinstance(value, (float, np.floating)) and not np.isfinite(value)
    }
    if undefined:
        summary["undefined"] = undefined  # each null statistic with the reason it has no value
    return result, summary


def run(args: argparse.Namespace) -> int:
    if args.seed is not None and args.seed < 0:  # the API's message would name seed, not the flag
        raise LandmarkRLError(f"--seed must be a non-negative integer, got {args.seed}")
    if args.seeds is not None:
        if args.seed is not None:
            raise LandmarkRLError(
                f"--seed {args.seed} and --seeds {args.seeds}: --seeds runs every seed it lists "
                "(seed i as --seed i); expected one of the two"
            )
        return run_seeds(args)
    if args.seed is None:
        args.seed = 0
    if "," in args.algorithm:
        if len([name for name in args.algorithm.split(",") if name.strip()]) < 2:
            raise LandmarkRLError(
                f"--algorithm {args.algorithm!r}: expected an algorithm name, or distinct names "
                "separated by commas (with --seeds)"
            )
        raise LandmarkRLError(
            f"--algorithm {args.algorithm!r}: several algorithms are compared over seeds; give "
            "--seeds too (e.g. --seeds 0-9)"
        )
    resolve_algorithm_entry(args)
    check_algorithm(args.algorithm)
    check_run_options(args)
    check_learning_options_apply(args)
    params = learning_params(args)
    check_evaluate(args.evaluate)
    if args.save:
        check_output_writable(args.save, "--save")
        suffix = Path(args.save).suffix.lower()
        if suffix in MODEL_SUFFIXES:
            # A slip such as `run my.map --save my.map` would replace the map by a zip archive.
            raise LandmarkRLError(
                f"--save {args.save}: a path ending in {Path(args.save).suffix} is read as a model "
                f"({MODEL_SUFFIXES[suffix]}); expected a result path such as run.npz; not written"
            )
    target = load_run_target(args.target, args)
    if args.show_landmarks and not isinstance(target, FinitePOMDP):
        # Said before learning, not after a run whose listing cannot be printed.
        raise LandmarkRLError("--show-landmarks needs a model target, not a Gym env")
    show_progress = not args.no_progress and not args.json and sys.stderr.isatty()
    if isinstance(target, FinitePOMDP):
        warn_if_no_terminal_state(target, args.target, params.max_steps)
        _notify_cold(target, args.algorithm, params)
    result, summary = learn_once(args, target, args.algorithm, params, args.seed, show_progress)
    model = target if isinstance(target, FinitePOMDP) else None
    if args.curve_out:
        summary["curve_files"] = write_curve(args.curve_out, result)
    if args.save:
        # A .POMDP file's episode ends come from the flags: recorded, so evaluate reads the
        # file as it was learned on.
        options = pomdp_options(args) if is_pomdp_path(args.target) else None
        summary["result_file"] = str(
            result.save(
                args.save, target=recorded_target(args.target), model=model, target_options=options
            )
        )
    if args.json:
        print(json.dumps(_jsonable(summary)))
    else:
        print_summary(summary)
    if args.show_landmarks and model is not None:  # a Gym target was refused above
        print(format_landmarks(model, result), file=sys.stderr if args.json else sys.stdout)
    return 0


# ------------------------------------------------------------------------------ --seeds
#: Most seeds one ``--seeds`` list may name.
MAX_SEEDS = 10_000

#: Per-seed statistics aggregated over seeds, with the range their interval is clipped to.
SEED_METRICS = {
    "mean_steps": (0.0, math.inf),
    "last100_mean_steps": (0.0, math.inf),
    "mean_return": (-math.inf, math.inf),
    "success_rate": (0.0, 1.0),
    "greedy_mean_steps": (0.0, math.inf),
    "greedy_success_rate": (0.0, 1.0),
}
#: The statistics on which later algorithms are compared with the first, paired by seed.
PAIRED_METRICS = ("mean_steps", "last100_mean_steps")


def parse_seeds(text: str) -> list[int]:
    """The seeds of a ``--seeds`` list: ``0-9``, ``0,3,5`` or both (``0-4,7``), in order given.

    Raises:
        LandmarkRLError: an item that is not a non-negative integer or an ascending range, a seed
            named twice, or more than :data:`MAX_SEEDS` seeds.
    """
    seeds: list[int] = []
    for item in (part.strip() for part in text.split(",")):
        low, dash, high = item.partition("-")
        # ASCII digits only: str.isdigit() also takes "²", which int() refuses.
        if not re.fullmatch(r"[0-9]+", low) or (dash and not re.fullmatch(r"[0-9]+", high)):
            raise LandmarkRLError(
                f"--seeds {text!r}: expected non-negative integers or ranges like 0-9, separated "
                f"by commas; got {item!r}"
            )
        first, last = int(low), int(high) if dash else int(low)
        if last < first:
            raise LandmarkRLError(f"--seeds {text!r}: the range {item} runs backwards")
        if len(seeds) + last - first + 1 > MAX_SEEDS:
            raise LandmarkRLError(f"--seeds {text!r}: more than {MAX_SEEDS} seeds")
        seeds.extend(range(first, last + 1))
    seen: set[int] = set()
    for seed in seeds:
        if seed in seen:
            raise LandmarkRLError(f"--seeds {text!r}: seed {seed} is named twice")
        seen.add(seed)
    return seeds


def run_seeds(args: argparse.Namespace) -> int:
    """``run --seeds``: every (algorithm, seed), the mean over seeds, paired comparisons."""
    # scipy.stats loads here, when statistics are asked for, not when the CLI starts.
    from landmark_rl.report.stats import bootstrap_ci, paired_comparison

    seeds = parse_seeds(args.seeds)
    algorithms = [name.strip() for name in args.algorithm.split(",")]
    if len(set(algorithms)) != len(algorithms) or not all(algorithms):
        raise LandmarkRLError(
            f"--algorithm {args.algorithm!r}: expected distinct algorithm names separated by commas"
        )
    for option, flag in (
        ("curve_out", "--curve-out"),
        ("show_landmarks", "--show-landmarks"),
        ("save", "--save"),
    ):
        if getattr(args, option):
            raise LandmarkRLError(f"{flag} writes one run; it does not combine with --seeds")
    # Each algorithm's own options and checks, as a single run of it would have them.
    options: dict[str, tuple[argparse.Namespace, LearningParams]] = {}
    for algorithm in algorithms:
        one = argparse.Namespace(**{**vars(args), "algorithm": algorithm})
        resolve_algorithm_entry(one)
        check_algorithm(one.algorithm)
        check_run_options(one)
        check_learning_options_apply(one)
        options[algorithm] = (one, learning_params(one))
    check_evaluate(args.evaluate)
    target = load_run_target(args.target, args)
    show_progress = not args.no_progress and not args.json and sys.stderr.isatty()
    if isinstance(target, FinitePOMDP):
        warn_if_no_terminal_state(target, args.target, args.max_steps)
    runs: dict[str, list[dict[str, Any]]] = {}
    for algorithm, (one, params) in options.items():
        if isinstance(target, FinitePOMDP):
            _notify_cold(target, one.algorithm, params)
        runs[algorithm] = [
            learn_once(one, target, one.algorithm, params, seed, show_progress, several=True)[1]
            for seed in seeds
        ]
    aggregate = {
        algorithm: {
            metric: bootstrap_ci(
                [float(run.get(metric, math.nan)) for run in per_seed], bounds=bounds
            )
            for metric, bounds in SEED_METRICS.items()
            if metric in per_seed[0]
        }
        for algorithm, per_seed in runs.items()
    }
    reference = algorithms[0]
    comparisons = [
        {
            "treatment": algorithm,
            "reference": reference,
            "metric": metric,
            "comparison": paired_comparison(
                [float(run[metric]) for run in runs[algorithm]],
                [float(run[metric]) for run in runs[reference]],
            ),
        }
        for algorithm in algorithms[1:]
        for metric in PAIRED_METRICS
    ]
    if args.json:
        out = {
            "target": args.target,
            "seeds": seeds,
            "seed_rule": "seed i runs as run --seed i (numpy default_rng(i))",
            "algorithms": {
                algorithm: {
                    "aggregate": {m: iv.to_dict() for m, iv in aggregate[algorithm].items()},
                    "runs": runs[algorithm],
                }
                for algorithm in algorithms
            },
            "comparisons": [
                {**{k: v for k, v in c.items() if k != "comparison"}, **c["comparison"].to_json()}
                for c in comparisons
            ],
        }
        print(json.dumps(_jsonable(out)))
    else:
        print_seed_summary(args.target, seeds, aggregate, comparisons, preset=args.discovery_preset)
    return 0


def seeds_text(seeds: list[int]) -> str:
    """``seeds`` as the --seeds syntax writes them: ascending runs as ranges (``0-4,7``)."""
    parts: list[str] = []
    start = previous = seeds[0]
    for seed in [*seeds[1:], None]:
        if seed is not None and seed == previous + 1:
            previous = seed
            continue
        parts.append(str(start) if start == previous else f"{start}-{previous}")
        if seed is not None:
            start = previous = seed
    return ",".join(parts)


def _interval_text(interval: Any, digits: int) -> str:
    if interval.n == 0:
        return "–"
    if not math.isfinite(interval.low):
        return f"{interval.mean:.{digits}f}"
    return f"{interval.mean:.{digits}f} [{interval.low:.{digits}f}, {interval.high:.{digits}f}]"


def print_seed_summary(
    target: str,
    seeds: list[int],
    aggregate: dict[str, dict[str, Any]],
    comparisons: list[dict[str, Any]],
    preset: str | None = None,
) -> None:
    """The mean over seeds of each algorithm, then the paired comparisons, as rich tables
    (``preset``: the --discovery-preset the discovery algorithms ran with, named in the title)."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = Console()
    if not console.is_terminal:
        console.width = max(console.width, 132)  # a pipe or file: keep the names whole
    labels = {
        "mean_steps": ("mean steps", 1),
        "last100_mean_steps": ("last-100 steps", 1),
        "mean_return": ("mean return", 3),
        "success_rate": ("success", 3),
        "greedy_mean_steps": ("greedy steps", 1),
        "greedy_success_rate": ("greedy success", 3),
    }
    shown = [m for m in SEED_METRICS if any(m in a for a in aggregate.values())]
    with_preset = f", discovery preset {preset}" if preset is not None else ""
    table = Table(
        # A target is the user's text (a path may hold '[', read as rich markup otherwise).
        title=escape(
            f"{target}: mean over {len(seeds)} seeds [95% BCa bootstrap interval]{with_preset}"
        ),
        # "0..5" of --seeds 0,3,5 would read as six seeds.
        caption=f"seeds {seeds_text(seeds)}" if len(seeds) > 1 else f"seed {seeds[0]}",
    )
    table.add_column("algorithm")
    for metric in shown:
        table.add_column(labels[metric][0], justify="right")
    for algorithm, metrics in aggregate.items():
        table.add_row(
            algorithm,
            *(_interval_text(metrics[m], labels[m][1]) if m in metrics else "–" for m in shown),
        )
    console.print(table)
    if not comparisons:
        return
    paired = Table(title="paired by seed: treatment − reference (lower steps are better)")
    for column in ("treatment", "reference", "statistic", "difference", "ratio", "p", "verdict"):
        paired.add_column(
            column, justify="left" if column in ("treatment", "reference") else "right"
        )
    for c in comparisons:
        result = c["comparison"]
        paired.add_row(
            c["treatment"],
            c["reference"],
            labels[c["metric"]][0],
            _interval_text(result.difference, 1),
            _interval_text(result.ratio, 3),
            f"{result.p_value:.3g}" if math.isfinite(result.p_value) else "–",
            "identical" if result.identical else result.equivalence,
        )
    console.print(paired)


#: Why a statistic of ``run --json`` is ``null`` (it has no value, it is not a number).
UNDEFINED_REASONS = {
    "precision": "no landmark was identified (precision is 0/0)",
    "recall": "the model has no landmark observation besides goals (recall is 0/0)",
    "success_rate": "no episode ran",
    "steps_per_second": "no learning CPU time was measured",
}

#: Where a continuous (discretised) target differs: it has no ground-truth landmarks at all.
CONTINUOUS_UNDEFINED_REASONS = {
    "precision": "not computable: no ground truth on a continuous target",
    "recall": "not computable: no ground truth on a continuous target",
}


def warn_if_no_terminal_state(model: Any, target: str, max_steps: int) -> bool:
    """Warn on stderr when no state of ``model`` ends an episode (classic ``.POMDP`` files)."""
    if np.asarray(model.terminal).any():
        return False
    print(
        f"warning: {target} has no terminal state: every episode runs to the step cap "
        f"({max_steps} steps) and none succeeds; give --terminal-states, --goal-states or "
        "--success-reward",
        file=sys.stderr,
    )
    return True


def no_landmarks_reason(result: Any, discovery: Any = None) -> str:
    """The likely reason a discovery run identified no landmark, from its ``DiscoveryStats``
    and the ``DiscoveryParams`` it ran with (default: the paper's)."""
    stats = result.discovery
    observed = stats.episodes_observed
    if discovery is not None and discovery.landmark_rule == "history_independent":
        # This rule needs no bag and no DD peak: the test's candidates count towards θ.
        return (
            "no observation passed the history-independence test (at least "
            f"{discovery.history_min_visits} steps out of it, no action's next observation "
            f"depending on the step before) often enough for its ρ to pass θ = "
            f"{discovery.theta:g} over {observed} episodes (too few identification episodes?)"
        )
    if not result.success[:observed].any():
        return (
            f"no episode of the {observed} identification episodes reached a goal, so diverse "
            "density had no positive bag (a file without goal states? see --goal-states)"
        )
    if stats.positive_bags == 0 or stats.negative_bags == 0:
        kind = "positive" if stats.positive_bags == 0 else "negative"
        return f"no {kind} bag in {observed} identification episodes, so DD never ran"
    return (
        f"no concept stayed a diverse-density peak long enough to pass θ in {stats.dd_searches} "
        f"searches over {observed} episodes (too few identification episodes?)"
    )


def warn_no_landmarks(result: Any, which: str = "", discovery: Any = None) -> None:
    """Say on stderr why a discovery run identified nothing (``which``: the run, when several;
    ``discovery``: the DiscoveryParams it ran with)."""
    reason = no_landmarks_reason(result, discovery)
    print(f"warning: {which}no landmarks identified: {reason}", file=sys.stderr)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def print_summary(summary: dict[str, Any]) -> None:
    """A small rich table of the headline numbers."""
    # rich loads only when a summary is printed, not when the CLI starts.
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    # Names come from the user's files (a map's name:, a .POMDP file's observation names): a '['
    # in them must print as itself, not be read as rich markup (or fail as a closing tag).
    table = Table(title=escape(f"{summary['algorithm']} on {summary['domain']}"), show_header=False)
    table.add_column("what")
    table.add_column("value", justify="right")
    rows = [
        ("episodes", f"{summary['episodes']}"),
        ("seed", f"{summary['seed']}"),
        ("mean steps / episode", f"{summary['mean_steps']:.2f}"),
        ("last-100 mean steps", f"{summary['last100_mean_steps']:.2f}"),
        ("mean return", f"{summary['mean_return']:.3f}"),
        ("last-100 mean return", f"{summary['last100_mean_return']:.3f}"),
        ("success rate", f"{summary['success_rate']:.3f}"),
        ("success rule", summary["success_rule"]),
        ("wall time", f"{summary['wall_seconds']:.2f} s"),
        ("learning CPU time", f"{summary['learning_cpu_seconds']:.2f} s"),
        ("steps / s", f"{summary['steps_per_second']:,.0f}"),
        ("landmarks", ", ".join(summary["landmarks"]) or "none"),
    ]
    if "precision" in summary:
        rows += [
            ("discovery preset", summary["discovery_preset"]),
            ("precision", f"{summary['precision']:.3f}"),
            ("recall", f"{summary['recall']:.3f}"),
        ]
    for row in rows:
        table.add_row(*(escape(cell) for cell in row))
    Console().print(table)
    for path in summary.get("curve_files", []):
        print(f"wrote {path}")


#: File stem of the curve when ``--curve-out`` names a directory.
CURVE_STEM = "curve"


#: Suffixes of the model files a TARGET names, which --save must not write a result to.
MODEL_SUFFIXES = {".map": "a map file", ".pomdp": "a .POMDP file"}


def curve_paths(prefix: str) -> tuple[Path, Path, Path]:
    """PREFIX.csv, PREFIX.png and PREFIX.svg, or curve.csv, curve.png and curve.svg inside
    PREFIX when it names a directory (ends with a separator or is one)."""
    base = Path(prefix)
    # os.path.isdir, not Path.is_dir: it says False, not OSError, for a name too long to look up.
    if prefix.endswith(("/", "\\")) or os.path.isdir(base):
        base = base / CURVE_STEM  # a directory: the files go inside it, not beside it
    elif base.suffix.lower() in (".csv", ".png", ".svg"):
        base = base.with_suffix("")  # "curve.csv" means the prefix curve, not curve.csv.csv
    return tuple(base.with_name(base.name + suffix) for suffix in (".csv", ".png", ".svg"))  # type: ignore[return-value]


def write_curve(prefix: str, result: Any) -> list[str]:
    """Write PREFIX.csv (episode, steps, return, success, epsilon), PREFIX.png and PREFIX.svg
    (the report's figure style: :mod:`landmark_rl.report.canvas`)."""
    csv_path, png_path, svg_path = curve_paths(prefix)
    epsilons = result.params.epsilons(result.episodes)
    with atomic_open(csv_path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["episode", "steps", "return", "success", "epsilon"])
        for i in range(result.episodes):
            writer.writerow(
                [
                    i,
                    int(result.steps[i]),
                    repr(float(result.returns[i])),
                    int(result.success[i]) if len(result.success) else "",
                    repr(float(epsilons[i])),
                ]
            )
    # matplotlib (~0.3 s) and the report's figure helpers load only when a curve is drawn.
    from landmark_rl.report.canvas import FIGURE_DPI, legend_outside, style, subplots

    fig, ax = subplots(figsize=(7, 4))
    drawn_as = style(result.algorithm)
    episodes = np.arange(1, result.episodes + 1)
    ax.plot(episodes, result.steps, lw=0.5, alpha=0.35, color=drawn_as.color, label="steps")
    window = max(1, min(100, result.episodes // 10))
    if window > 1:
        smooth = np.convolve(result.steps, np.ones(window) / window, mode="valid")
        ax.plot(episodes[window - 1 :], smooth, lw=1.5, label=f"mean of {window}",
                **drawn_as.kwargs())  # fmt: skip
    ax.set_xlabel("episode")
    ax.set_ylabel("steps per episode")
    ax.set_yscale("log")
    from landmark_rl.figures import literal_text

    ax.set_title(literal_text(f"{result.algorithm} on {result.domain} (seed {result.seed})"))
    legend_outside(ax)
    for path in (png_path, svg_path):
        save_figure_atomically(fig, path, dpi=FIGURE_DPI, bbox_inches="tight")
    return [str(csv_path), str(png_path), str(svg_path)]
