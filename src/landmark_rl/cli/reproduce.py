"""``landmark-rl reproduce``: run the reproduction sweep (resumable), then write the report.

Without ``--spec`` it runs the packaged quick sweep (``--full``: the paper's protocol,
5 domains × (4 algorithms + the ablation sarsa_landmark_none) × 50 runs). Results go to
``--out``/<spec hash>/; rerunning the same command resumes, doing only the runs not stored yet.
Ctrl-C stops cleanly.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from landmark_rl.cli.options import bounded_int, nonempty, plural
from landmark_rl.cli.signals import interrupt_status
from landmark_rl.errors import LandmarkRLError
from landmark_rl.files import check_output_directory, is_safe_name

#: Bounds of the integer options (checked when the options are parsed, before any work).
MAX_WORKERS = 10_000
MAX_RUNS_PER_TASK = 10**9
MAX_CPU_REPEATS = 1000


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "reproduce",
        help="run the reproduction sweep (quick, or --full) and write the report",
        description="Run every (domain, algorithm, run) of a spec with reproducible seeds, store "
        "each run, and write report.md / report.json / figures. Rerun to resume.",
    )
    which = parser.add_mutually_exclusive_group()
    which.add_argument(
        "--full",
        action="store_true",
        help="the paper's protocol (packaged paper.toml: 5 domains, 4400 runs with the baselines "
        "and the learners beyond trace cutting, and 7042 runs on 142 pool layouts)",
    )
    which.add_argument(
        "--spec", metavar="FILE", type=nonempty, help="an experiment spec (TOML) of your own"
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        type=nonempty,
        default="results",
        help="results root (default: results/)",
    )
    parser.add_argument(
        "--backend",
        choices=("local", "ray", "slurm"),
        default="local",
        help="local process pool (default), Ray cluster, or Slurm job array (submitit)",
    )
    parser.add_argument("--address", metavar="ADDR", help="Ray cluster address (ray backend)")
    parser.add_argument(
        "--local",
        action="store_true",
        help="slurm backend: run the jobs with submitit's LocalExecutor (for testing)",
    )
    parser.add_argument(
        "--workers",
        type=bounded_int(1, MAX_WORKERS),
        metavar="N",
        help="parallel workers (default: all cores)",
    )
    parser.add_argument(
        "--runs-per-task",
        type=bounded_int(1, MAX_RUNS_PER_TASK),
        metavar="N",
        help="runs grouped per task (default: automatic)",
    )
    parser.add_argument(
        "--slurm-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="submitit parameter for the slurm backend, e.g. slurm_partition=cpu (repeatable)",
    )
    parser.add_argument("--no-report", action="store_true", help="run the sweep only")
    parser.add_argument(
        "--log-runs",
        action="store_true",
        help="write a per-run log as each run is stored: logs/<domain>/<algorithm>/run_N.csv "
        "(episode, steps, return, success) in the spec directory, and TensorBoard scalars under "
        "logs/tensorboard/ when tensorboard is installed; results and spec hash unchanged",
    )
    add_cpu_pass_options(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run)


def _slurm_options(pairs: list[str]) -> dict[str, object]:
    options: dict[str, object] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise LandmarkRLError(f"--slurm-option: expected KEY=VALUE, got {pair!r}")
        options[key] = int(value) if value.isascii() and value.isdigit() else value
    return options


def run(args: argparse.Namespace) -> int:
    # Every subcommand module is imported when the CLI starts (to register it): the sweep
    # machinery and the report load only when this command runs.
    from landmark_rl.experiments import load_packaged_spec, load_spec, run_sweep
    from landmark_rl.experiments.backends import check_options

    check_options(args.backend, args.address, args.local)
    check_cpu_pass_options(args)
    check_output_directory(args.out)
    if args.slurm_option and args.backend != "slurm":
        raise LandmarkRLError(
            f"--slurm-option is for the slurm backend; the {args.backend} backend takes none"
        )
    slurm_options = _slurm_options(args.slurm_option)  # said before the sweep is announced
    if args.no_report and not args.no_cpu_pass and args.cpu_repeats is not None:
        raise LandmarkRLError("--cpu-repeats has no effect with --no-report (no CPU pass runs)")
    if args.no_report and args.no_cpu_pass:  # the CPU pass is part of the report
        raise LandmarkRLError("--no-cpu-pass has no effect with --no-report (no CPU pass runs)")

    if args.spec:
        spec = load_spec(args.spec)
    else:
        spec = load_packaged_spec("paper" if args.full else "quick")
    print(
        f"{spec.name} [{spec.spec_hash}]: {plural(spec.total_runs, 'run')} "
        f"({plural(len(spec.domains), 'domain')} × {plural(len(spec.algorithms), 'algorithm')} "
        f"× {_runs_text(spec)}"
        + (
            f" + {plural(len(spec.layout_domains), 'pool layout')} × "
            f"{len(spec.layout_algorithms)} entries × "
            + "/".join(str(runs) for _, runs in spec.layouts.values())
            if spec.layout_domains
            else ""
        )
        + f") → {Path(args.out) / spec.spec_hash}",
        file=sys.stderr,
    )
    outcome = run_sweep(
        spec,
        args.out,
        backend=args.backend,
        workers=args.workers,
        address=args.address,
        local=args.local,
        runs_per_task=args.runs_per_task,
        progress=not args.no_progress,
        backend_options=slurm_options,
        log_runs=args.log_runs,
    )
    stored = outcome.already_done + outcome.done_now
    rate = outcome.steps / outcome.seconds if outcome.seconds > 0 else 0.0
    print(
        f"{plural(outcome.done_now, 'run')} done now, {outcome.already_done} already stored, "
        f"{stored}/{outcome.total} in {outcome.spec_dir} "
        f"({outcome.seconds:.1f} s, {rate / 1e6:.1f} M steps/s)",
        file=sys.stderr,
    )
    # The name link is made whether or not the sweep finished: `report results/<name>` then
    # reports the runs stored so far of an interrupted sweep (or one run with --no-report).
    alias = _link_by_name(Path(args.out), spec.name, Path(outcome.spec_dir))
    if outcome.interrupted:
        print(
            "interrupted: rerun the same command to resume; `landmark-rl report "
            f"{alias or outcome.spec_dir}` reports the runs stored so far",
            file=sys.stderr,
        )
        return interrupt_status()
    if not args.no_report:
        from landmark_rl.report import write_report

        cpu_pass(outcome.spec_dir, args)
        path = write_report(outcome.spec_dir)
        print(f"report: {path}", file=sys.stderr)
        if alias is not None:
            print(f"        {alias / path.name}", file=sys.stderr)
    return 0


def add_cpu_pass_options(parser: argparse.ArgumentParser) -> None:
    """Options of the CPU pass run before a report (shared by ``reproduce`` and ``report``)."""
    parser.add_argument(
        "--cpu-repeats",
        type=bounded_int(1, MAX_CPU_REPEATS),
        metavar="K",
        default=None,
        help="CPU pass: replays of each MDD/DDCF run's identification in each of its two passes, "
        "median kept (default 3)",
    )
    parser.add_argument(
        "--no-cpu-pass",
        action="store_true",
        help="skip the CPU pass (the Figure 4 claim then uses the in-sweep timings)",
    )


def check_cpu_pass_options(args: argparse.Namespace) -> None:
    """Refuse ``--cpu-repeats`` together with ``--no-cpu-pass`` (it would be ignored)."""
    if getattr(args, "no_cpu_pass", False) and getattr(args, "cpu_repeats", None) is not None:
        raise LandmarkRLError("--cpu-repeats has no effect with --no-cpu-pass")


def cpu_pass(spec_dir: Path, args: argparse.Namespace) -> None:
    """Run (or reuse) the CPU pass of a spec directory unless ``--no-cpu-pass``.

    A pass that cannot replay the runs is reported as a warning: the report is still written,
    its Figure 4 claim on the in-sweep timings. A spec of continuous ``gym_`` domains has none:
    its report (docs/continuous.md) has no Figure 4.
    """
    if getattr(args, "no_cpu_pass", False):
        return
    # Loaded when the pass runs, not when the CLI starts (as in run()).
    from landmark_rl.experiments.cpu_pass import DEFAULT_REPEATS, run_cpu_pass
    from landmark_rl.report.continuous import is_continuous_spec

    # --cpu-repeats is bounded when parsed (cli/options.bounded_int).
    repeats = DEFAULT_REPEATS if args.cpu_repeats is None else args.cpu_repeats
    try:
        if is_continuous_spec(spec_dir):
            return
        run_cpu_pass(spec_dir, repeats, progress=not getattr(args, "no_progress", False))
    except LandmarkRLError as error:
        print(f"warning: {error}; Figure 4 uses the in-sweep timings", file=sys.stderr)


def _link_by_name(root: Path, name: str, spec_dir: Path) -> Path | None:
    """Point ``<root>/<spec name>`` at the newest results of that spec (e.g. results/quick).

    Results live under the spec's hash so that different versions never mix; the link gives the
    README and the user a stable path. Replaced atomically; skipped where links are unsupported
    or a real file or directory already has that name.
    """
    alias = root / name
    if not is_safe_name(name) or name == spec_dir.name:
        return None
    if alias.exists() and not alias.is_symlink():
        # Said, or `report <root>/<name>` would read that file or folder instead of these runs.
        print(
            f"warning: {alias} is not a link (a file or folder of that name is in the way), so "
            f"it does not point at these results; use {spec_dir}",
            file=sys.stderr,
        )
        return None
    temporary = root / f".{name}.link-tmp"
    try:
        temporary.unlink(missing_ok=True)
        temporary.symlink_to(spec_dir.name, target_is_directory=True)
        temporary.replace(alias)
    except OSError:
        return None
    return alias


def _runs_text(spec) -> str:
    """The runs per entry: one number, or the range when some entries run more or fewer."""
    counts = {spec.runs_of(a) for a in spec.algorithms}
    low, high = min(counts), max(counts)
    return str(low) if low == high else f"{low}–{high}"
