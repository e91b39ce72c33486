"""The learners beyond trace cutting on generated map families: run a generated-maps spec, report.

Reads a spec (default ``experiments/beyond_generated.toml``; format in
``landmark_rl.report.beyond.parse_generated_spec``), runs every (set, map, entry, run) in this
process, and writes into ``--out``: ``runs.json`` (one mean-steps row per run), ``report.json``
(the paired comparisons, their per-set summary and the landmark memory's acceptance line) and
``report.md`` (the section "Beyond trace cutting on generated maps"). ``--sets`` and
``--learning key=value`` override the spec for design experiments (run those on the design sets
only). One process, one run at a time.

Usage::

    .venv/bin/python benchmarks/beyond_generated.py [experiments/beyond_generated.toml]
        [--out results/beyond_generated] [--sets design,design_2] [--learning memory_split=zero]
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl.agents import LearningParams, learn
from landmark_rl.domains import generator
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import (
    algorithm_preset,
    discovery_params,
    domain_index,
    entry_learning,
)
from landmark_rl.files import write_text_atomically
from landmark_rl.report import beyond

DEFAULT_SPEC = Path(__file__).resolve().parents[1] / "experiments" / "beyond_generated.toml"


def _value(text: str):
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def generated_maps(set_name: str) -> tuple[tuple[str, int], ...]:
    """The (kind, seed) maps of one of ``beyond.GENERATED_SETS``."""
    return tuple(getattr(generator, beyond.GENERATED_SETS[set_name]))


def generated_runs(spec: beyond.GeneratedSpec, progress: Any = None) -> list[dict[str, Any]]:
    """Run every (set, map, entry, run) of ``spec``; one row each: its mean steps per episode.

    Args:
        progress: called with a line of text after each map (``None``: silent).
    """
    rows: list[dict[str, Any]] = []
    for set_name in spec.sets:
        for kind, map_seed in generated_maps(set_name):
            model = generator.generate(kind, map_seed)
            name = f"{kind}/{map_seed}"
            goals = np.zeros(model.n_observations, dtype=bool)
            goals[np.asarray(model.goal_observations, dtype=np.int64)] = True
            landmarks = int((model.designer_landmark_mask & ~goals).sum())
            for entry in spec.entries:
                params = LearningParams(**{**spec.learning, **entry_learning(entry)})
                discovery = discovery_params(spec.discovery, entry)
                for run in range(spec.runs):
                    seed = np.random.SeedSequence(
                        spec.root_seed,
                        spawn_key=(domain_index(f"generated_{kind}_{map_seed}"), run),
                    )
                    result = learn(
                        model, algorithm_preset(entry)[0], episodes=spec.episodes, seed=seed,
                        params=params, discovery=discovery, progress=False,
                    )  # fmt: skip
                    rows.append(
                        {
                            "set": set_name,
                            "map": name,
                            "landmarks": landmarks,
                            "entry": entry,
                            "run": run,
                            "mean_steps": float(np.mean(result.steps)),
                        }
                    )
            if progress is not None:
                progress(f"{set_name} {name}")
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("spec", nargs="?", default=str(DEFAULT_SPEC))
    parser.add_argument("--out", default="results/beyond_generated")
    parser.add_argument("--sets", help="comma-separated set names instead of the spec's")
    parser.add_argument("--learning", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    try:
        path = Path(args.spec)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as error:
            raise LandmarkRLError(f"{path}: cannot read the spec ({error.strerror})") from None
        spec = beyond.parse_generated_spec(text, str(path))
        if args.sets or args.learning:
            overrides = dict(kv.split("=", 1) for kv in args.learning if "=" in kv)
            if len(overrides) != len(args.learning):
                raise LandmarkRLError("--learning: expected KEY=VALUE")
            learning = {**spec.learning, **{k: _value(v) for k, v in overrides.items()}}
            sets = tuple(args.sets.split(",")) if args.sets else spec.sets
            for s in sets:
                if s not in beyond.GENERATED_SETS:
                    raise LandmarkRLError(f"--sets: unknown set {s!r}")
            spec = dataclasses.replace(spec, learning=learning, sets=sets)
        t0 = time.process_time()
        say = None if args.quiet else (lambda line: print(line, file=sys.stderr, flush=True))
        runs = generated_runs(spec, say)
        cpu = time.process_time() - t0
        table_rows = beyond.generated_table(runs)
        summary = beyond.generated_summary(table_rows)
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        content = {
            "spec": dataclasses.asdict(spec),
            "learning_cpu_seconds": cpu,
            "summary": summary,
            "acceptance": beyond.memory_acceptance(summary),
            "comparisons": table_rows,
        }
        write_text_atomically(out / "runs.json", json.dumps(runs, indent=1) + "\n")
        write_text_atomically(out / "report.json", json.dumps(content, indent=1) + "\n")
        lines = beyond.render_generated_markdown(summary, spec)
        write_text_atomically(out / "report.md", "\n".join(lines).lstrip("\n") + "\n")
        print(f"{out / 'report.md'} ({len(runs)} runs, {cpu:.0f} CPU s)")
    except LandmarkRLError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
