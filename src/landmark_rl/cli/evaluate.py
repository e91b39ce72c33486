"""``landmark-rl evaluate RESULT.npz``: run a saved policy greedily on its target.

RESULT.npz is a file written by ``run --save`` or ``LearningResult.save``. The final Q table is
run with ε = 0 and no learning (``LearningResult.evaluate``, docs/semantics.md#greedy-evaluation),
on the TARGET the file records or the one ``--target`` names.
"""

from __future__ import annotations

import argparse
import json

from landmark_rl.cli.options import nonempty, plural


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "evaluate",
        help="run a saved policy (run --save) greedily and report its steps and success",
        description="Greedy evaluation (ε = 0, no learning, ties broken at random) of the Q table "
        "saved in RESULT.npz, on the TARGET recorded in the file or --target.",
    )
    parser.add_argument(
        "result", metavar="RESULT.npz", type=nonempty, help="a file written by run --save"
    )
    parser.add_argument(
        "--episodes", type=int, default=100, help="greedy episodes (default: %(default)s)"
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    parser.add_argument(
        "--max-steps", type=int, help="step cap of an episode (default: the run's max_steps)"
    )
    parser.add_argument(
        "--target",
        metavar="TARGET",
        type=nonempty,
        help="evaluate on this TARGET instead of the one the file records (domain name, .map or "
        ".POMDP file)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from landmark_rl.agents.api import load_result
    from landmark_rl.agents.params import MAX_EPISODES, MAX_STEPS, check_positive_int
    from landmark_rl.errors import LandmarkRLError

    check_positive_int("--episodes", args.episodes, MAX_EPISODES)
    if args.seed < 0:
        raise LandmarkRLError(f"--seed must be a non-negative integer, got {args.seed}")
    if args.max_steps is not None:
        check_positive_int("--max-steps", args.max_steps, MAX_STEPS)
    recorded = _recorded_target(args.result)
    if recorded is not None and _is_continuous_target(recorded):
        # The table's rows are observation bins of a Gymnasium env's dynamics: there is no model
        # to play it on, and another TARGET's observations are not those bins.
        raise LandmarkRLError(
            f"{args.result}: learned on {recorded}, a continuous env discretised into bins: "
            "greedy evaluation plays a policy on a model (a domain, .map, .POMDP or tabular "
            "gym: TARGET) and a continuous env has none; use the run's last episodes instead "
            "(the epsilon schedule ends at epsilon_end, 0 by default: run's last-100 steps and "
            "success, or run --curve-out), docs/evaluate.md#continuous-targets"
        )
    if args.target is not None and _is_continuous_target(args.target):
        raise LandmarkRLError(
            f"--target {args.target}: a continuous env discretised into bins has no model to "
            "play a policy on; expected a domain, .map, .POMDP or tabular gym: TARGET"
        )
    result = load_result(args.result, target=args.target)
    if result.evaluator is None:
        raise LandmarkRLError(
            f"{args.result}: the file records no TARGET to evaluate on; give --target"
        )
    greedy = result.evaluate(episodes=args.episodes, seed=args.seed, max_steps=args.max_steps)
    summary = {
        "result": str(args.result),
        "target": args.target or result.target,
        "algorithm": result.algorithm,
        "seed": args.seed,
        **greedy.to_dict(),
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"{result.algorithm} on {summary['target']}: greedy mean steps "
            f"{greedy.mean_steps:.2f}, success rate {greedy.success_rate:.3f} over "
            f"{plural(greedy.episodes, 'episode')} (cap {greedy.max_steps}, seed {args.seed})"
        )
    return 0


def _recorded_target(path: str) -> str | None:
    """The TARGET a result file records, or ``None`` (an unreadable file is left to
    ``load_result``, which names what is wrong with it)."""
    import numpy as np

    try:
        with np.load(path, allow_pickle=False) as npz:
            meta = json.loads(str(npz["__meta__"]))
    except Exception:
        return None
    target = meta.get("target") if isinstance(meta, dict) else None
    return target if isinstance(target, str) else None


def _is_continuous_target(target: str) -> bool:
    """Whether a recorded TARGET is a discretised continuous Gymnasium env (docs/continuous.md)."""
    from landmark_rl.continuous.target import is_domain_name

    if is_domain_name(target):  # a spec's stored name of one (gym_<id>+...)
        return True
    if not target.startswith("gym:"):
        return False
    import gymnasium

    from landmark_rl.continuous.target import is_continuous
    from landmark_rl.errors import LandmarkRLError
    from landmark_rl.targets import is_tabular_gym

    try:
        if is_tabular_gym(target):
            return False
        env = gymnasium.make(target[len("gym:") :].partition("?")[0])
    except (LandmarkRLError, gymnasium.error.Error):
        return False  # load_result says why the TARGET does not resolve
    try:
        return is_continuous(target, env)
    finally:
        env.close()
