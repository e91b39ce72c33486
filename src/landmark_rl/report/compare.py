"""Compare entries over stored runs or curve CSVs with rliable-style aggregates.

Each run is scored by its mean steps per episode (**lower is better**). Scores are grouped by
entry (an algorithm of a sweep store, or a directory of curve CSVs) and task (a domain). Over
every task the module gives, after normalising each task's scores (:data:`NORMALISATIONS`):

- the interquartile mean (IQM), mean and median of the pooled scores (Agarwal et al. 2021);
- the performance profile: for each threshold τ, the fraction of runs scoring ≤ τ (the task
  fractions averaged, every task weighted alike);
- the probability of improvement of each entry over the reference, P(X < Y) + ½ P(X = Y) with
  X a run of the entry and Y one of the reference on the same task, averaged over tasks;

each with a 95% *stratified* bootstrap interval: runs are resampled within each task (and within
each entry) independently, by ``scipy.stats.bootstrap`` given one sample per (entry, task), the
percentile interval. The ``rliable`` package computes the same quantities but does not import with
the current ``arch`` (docs/decisions.md#compare-without-rliable). Runs that share a run index
are also compared paired, per task, by :func:`landmark_rl.report.stats.paired_comparison`.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats as scipy_stats

from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.store import MANIFEST, find_spec_dirs, read_manifest
from landmark_rl.experiments.worker import LOG_DIR
from landmark_rl.figures import literal_text
from landmark_rl.files import read_input_text, write_text_atomically
from landmark_rl.paper import ALGORITHMS
from landmark_rl.report import canvas
from landmark_rl.report.results import collect
from landmark_rl.report.stats import BOOTSTRAP_SEED, CONFIDENCE, paired_comparison

#: How each task's scores are made comparable across tasks before they are pooled.
NORMALISATIONS = {
    "median": "mean steps / the median over every run of every entry on that task (1 = typical)",
    "none": "mean steps per episode as measured (only meaningful within one task)",
}
#: Bootstrap resamples of each stratified interval.
COMPARE_RESAMPLES = 2000
#: Thresholds of the performance profile.
PROFILE_POINTS = 101
#: Largest curve CSV read.
MAX_CSV_BYTES = 256 * 2**20
#: Task name of runs read from curve CSVs (they do not say which target they ran on).
CSV_TASK = "curves"


@dataclass
class Scores:
    """Mean steps per episode of each run: entry → task → run key → score."""

    values: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)
    sources: list[str] = field(default_factory=list)

    def add(self, entry: str, task: str, run: str, score: float, where: str) -> None:
        runs = self.values.setdefault(entry, {}).setdefault(task, {})
        if run in runs:
            raise LandmarkRLError(f"{where}: run {run} of {entry} on {task} is given twice")
        runs[run] = score

    @property
    def entries(self) -> list[str]:
        """Store entries in the paper's table order (Sarsa(λ) first), then the rest in the
        order found."""
        order = {name: i for i, name in enumerate(a.name for a in ALGORITHMS)}
        found = list(self.values)
        return sorted(
            found, key=lambda e: (order.get(e.rsplit("/", 1)[-1], len(order)), found.index(e))
        )

    @property
    def tasks(self) -> list[str]:
        seen: dict[str, None] = {}
        for by_task in self.values.values():
            seen.update(dict.fromkeys(by_task))
        return list(seen)


# ----------------------------------------------------------------------------- reading
def _spec_dir_of(path: Path) -> Path | None:
    """The spec directory (``results/<hash>``) ``path`` is or lies in, else ``None`` (also for
    a directory of its per-run logs, ``logs/...``: those are curve CSVs)."""
    for candidate in (path, *path.parents):
        if (candidate / MANIFEST).exists():
            inside = path.relative_to(candidate).parts
            return None if inside[:1] == (LOG_DIR,) else candidate
    return None


def read_csv_run(path: Path) -> float:
    """Mean steps per episode of one curve CSV (``run --curve-out``: episode, steps, ...)."""
    try:
        text = read_input_text(path, MAX_CSV_BYTES, "a curve CSV")
    except UnicodeDecodeError:
        raise LandmarkRLError(f"{path}: not UTF-8 text; expected a curve CSV") from None
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None or "steps" not in header:
        raise LandmarkRLError(
            f"{path}:1: expected a header with a 'steps' column (run --curve-out), got "
            + ("an empty file" if header is None else repr(header))
        )
    if header.count("steps") > 1:
        raise LandmarkRLError(
            f"{path}:1: the header names 'steps' {header.count('steps')} times; expected one "
            "'steps' column (run --curve-out)"
        )
    column = header.index("steps")
    steps = []
    for number, row in enumerate(reader, start=2):
        try:
            value = float(row[column])
        except (IndexError, ValueError):
            raise LandmarkRLError(
                f"{path}:{number}: expected a number in column 'steps', got {row}"
            ) from None
        if not math.isfinite(value) or value < 0:
            raise LandmarkRLError(f"{path}:{number}: steps must be a count ≥ 0, got {value}")
        steps.append(value)
    if not steps:
        raise LandmarkRLError(f"{path}: no episode rows below the header")
    return float(np.mean(steps))


def load_scores(paths: list[str | Path]) -> Scores:
    """Scores of every run under ``paths``.

    A path is a results root (every spec directory in it), a spec directory of a sweep store
    (``results/<hash>``), a directory below one (``results/<hash>/<domain>`` or
    ``.../<domain>/<algorithm>``: those runs only), a curve CSV, or a directory of curve CSVs.

    Store runs: entry = algorithm, task = domain, run key = run index; with several spec
    directories the entry is prefixed by the spec's name (``quick/sarsa_lambda``), with its spec
    hash when two specs share the name (``quick@3f2a…/sarsa_lambda``), and its results root's
    when two share the hash too. CSVs: entry = the directory holding the file, task
    ``curves``, run key = the file's stem, so that CSVs of the same name in two directories
    (``seed3.csv``) pair up.

    Raises:
        LandmarkRLError: a path that is none of these, or holds no run.
    """
    scores = Scores()
    resolved: list[tuple[Path, Path | None]] = []
    given: dict[Path, Path] = {}
    for raw in paths:
        path = Path(raw)
        if not os.path.exists(path):  # False, not OSError, for a name too long to look up
            raise LandmarkRLError(f"{path}: no such file or directory")
        if path.resolve() in given:
            # A spec directory's name link and its hash directory, say: every run would be
            # "given twice", which does not say why.
            raise LandmarkRLError(
                f"{path}: the same directory as {given[path.resolve()]} (given twice); "
                "expected each DIR once"
            )
        given[path.resolve()] = path
        spec_dir = _spec_dir_of(path.resolve()) if path.is_dir() else None
        if path.is_dir() and spec_dir is None and list(path.glob(f"*/{MANIFEST}")):
            # A results root: every spec directory in it (name links listed once).
            resolved += [(found, found.resolve()) for found in find_spec_dirs(path)]
            continue
        resolved.append((path, spec_dir))
    labels = _store_labels({spec_dir for _, spec_dir in resolved if spec_dir is not None})
    for path, spec_dir in resolved:
        before = sum(len(runs) for t in scores.values.values() for runs in t.values())
        if spec_dir is not None:
            _add_store_runs(scores, path, spec_dir, labels[spec_dir])
        elif path.is_dir():
            files = sorted(path.glob("*.csv"))
            in_logs = any(
                p.name == LOG_DIR and (p.parent / MANIFEST).exists()
                for p in (path.resolve(), *path.resolve().parents)
            )
            if not files and in_logs:
                # Above the CSVs of a sweep's per-run logs (logs/ or logs/<domain>).
                raise LandmarkRLError(
                    f"{path}: a folder of per-run logs holds no CSV itself; expected "
                    f"{LOG_DIR}/<domain>/<algorithm> (a directory of curve CSVs), or the sweep's "
                    "spec directory for its stored runs"
                )
            if not files:
                raise LandmarkRLError(
                    f"{path}: neither a sweep store (no {MANIFEST} here or above) nor a "
                    "directory of curve CSVs"
                )
            if path.name in scores.values and any(
                file.stem in scores.values[path.name].get(CSV_TASK, {}) for file in files
            ):
                # Two directories of one name (logs/a/sarsa_lambda, logs/b/sarsa_lambda).
                raise LandmarkRLError(
                    f"{path}: another DIR given is also named {path.name!r} and holds the same "
                    "file names; the CSVs of a directory are one entry named after it, so "
                    "compare directories of different names (or a sweep's spec directory)"
                )
            for file in files:
                scores.add(path.name, CSV_TASK, file.stem, read_csv_run(file), str(file))
        elif path.suffix.lower() == ".csv":
            entry = path.resolve().parent.name
            scores.add(entry, CSV_TASK, path.stem, read_csv_run(path), str(path))
        else:
            raise LandmarkRLError(
                f"{path}: expected a sweep store directory, a directory of curve CSVs or a .csv"
            )
        after = sum(len(runs) for t in scores.values.values() for runs in t.values())
        if after == before:
            raise LandmarkRLError(f"{path}: no stored run found there")
        scores.sources.append(str(path))
    return scores


def _store_labels(spec_dirs: set[Path]) -> dict[Path, str]:
    """The prefix of each store's entries: none for one store, else the spec's name (its
    manifest's), with ``@<spec hash>`` when two stores have that name, and their results root
    too when two share the hash as well (the same spec run twice)."""
    if len(spec_dirs) <= 1:
        return dict.fromkeys(spec_dirs, "")
    names = {d: str(read_manifest(d).get("name") or d.name) for d in spec_dirs}
    labels = {}
    for spec_dir, name in names.items():
        label = name
        if sum(other == name for other in names.values()) > 1:
            label = name if name == spec_dir.name else f"{name}@{spec_dir.name}"
            if sum(d.name == spec_dir.name for d in spec_dirs) > 1:
                label = f"{spec_dir.parent.name}/{label}"
        labels[spec_dir] = f"{label}/"
    return labels


def _add_store_runs(scores: Scores, path: Path, spec_dir: Path, prefix: str) -> None:
    relative = path.resolve().relative_to(spec_dir).parts
    for run in collect(spec_dir):
        if relative and run.domain != relative[0]:
            continue
        if len(relative) > 1 and run.algorithm != relative[1]:
            continue
        entry = prefix + run.algorithm
        scores.add(entry, run.domain, str(run.run), run.mean_steps, str(path))


# ----------------------------------------------------------------------------- statistics
def normalised(scores: Scores, how: str) -> dict[str, dict[str, np.ndarray]]:
    """entry → task → its runs' scores after :data:`NORMALISATIONS` ``how``."""
    if how not in NORMALISATIONS:
        raise LandmarkRLError(f"normalisation {how!r}: expected one of {', '.join(NORMALISATIONS)}")
    scale = {}
    for task in scores.tasks:
        pooled = [v for by_task in scores.values.values() for v in by_task.get(task, {}).values()]
        median = float(np.median(pooled))
        scale[task] = median if how == "median" and median > 0 else 1.0
    return {
        entry: {
            task: np.asarray(list(runs.values()), dtype=np.float64) / scale[task]
            for task, runs in by_task.items()
        }
        for entry, by_task in scores.values.items()
    }


def _iqm(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
    return scipy_stats.trim_mean(np.concatenate(samples, axis=axis), 0.25, axis=axis)


def _mean(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(np.concatenate(samples, axis=axis), axis=axis)


def _median(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.median(np.concatenate(samples, axis=axis), axis=axis)


#: The aggregates of the pooled scores.
AGGREGATES = {"IQM": _iqm, "mean": _mean, "median": _median}


def stratified_interval(
    samples: list[np.ndarray], statistic: Any, confidence: float = CONFIDENCE
) -> tuple[Any, Any, Any, str]:
    """(point, low, high, method) of ``statistic`` with a stratified percentile bootstrap.

    ``samples`` are resampled each on its own (one per task, or per (entry, task)); with a
    sample of fewer than two runs there is no interval (NaN, method ``none``).
    """
    point = statistic(*samples, axis=-1)
    if any(len(s) < 2 for s in samples):
        nan = np.full_like(np.asarray(point, dtype=np.float64), np.nan)
        return point, nan, nan, "none"
    result = scipy_stats.bootstrap(
        tuple(samples),
        statistic,
        vectorized=True,
        paired=False,
        confidence_level=confidence,
        n_resamples=COMPARE_RESAMPLES,
        method="percentile",
        rng=np.random.default_rng(BOOTSTRAP_SEED),
    )
    low, high = result.confidence_interval.low, result.confidence_interval.high
    return point, low, high, "stratified percentile bootstrap"


def profile_thresholds(data: dict[str, dict[str, np.ndarray]]) -> np.ndarray:
    """τ from the smallest to the largest score of any run: evenly spaced, or geometrically
    when the scores span more than :data:`~landmark_rl.report.canvas.LOG_RATIO` (a few slow
    runs would otherwise squeeze every other profile into the first steps)."""
    pooled = np.concatenate([s for by_task in data.values() for s in by_task.values()])
    low, high = float(pooled.min()), float(pooled.max())
    if low > 0 and high / low > canvas.LOG_RATIO:
        return np.geomspace(low, high, PROFILE_POINTS)
    return np.linspace(low, high, PROFILE_POINTS)


def _profile_statistic(taus: np.ndarray) -> Any:
    def fraction_at_most(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
        per_task = [
            np.mean(np.expand_dims(s, 0) <= taus.reshape(-1, *([1] * s.ndim)), axis=axis)
            for s in samples
        ]
        return np.mean(per_task, axis=0)

    return fraction_at_most


def _improvement_statistic(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
    """P(X < Y) + ½ P(X = Y) per task, averaged; samples are (x_1, y_1, x_2, y_2, ...)."""
    per_task = []
    for x, y in zip(samples[::2], samples[1::2], strict=True):
        xs, ys = np.expand_dims(x, -1), np.expand_dims(y, -2)
        per_task.append(np.mean((xs < ys) + 0.5 * (xs == ys), axis=(-2, -1)))
    return np.mean(per_task, axis=0)


def compare_scores(scores: Scores, *, normalise: str = "median", reference: str | None = None):
    """Every table and curve of a comparison, as plain data (see the module docstring)."""
    entries = scores.entries
    if reference is None:
        reference = entries[0]
    if reference not in scores.values:
        raise LandmarkRLError(f"--reference {reference!r}: expected one of {', '.join(entries)}")
    data = normalised(scores, normalise)
    aggregates: dict[str, dict[str, Any]] = {}
    for entry in entries:
        samples = list(data[entry].values())
        aggregates[entry] = {}
        for name, statistic in AGGREGATES.items():
            point, low, high, method = stratified_interval(samples, statistic)
            aggregates[entry][name] = _interval(point, low, high, method)
        aggregates[entry]["runs"] = int(sum(len(s) for s in samples))
        aggregates[entry]["tasks"] = len(samples)
        aggregates[entry]["task_names"] = list(data[entry])
    taus = profile_thresholds(data)
    statistic = _profile_statistic(taus)
    profiles = {}
    for entry in entries:
        point, low, high, method = stratified_interval(list(data[entry].values()), statistic)
        profiles[entry] = {
            "fraction": np.asarray(point).tolist(),
            "low": np.asarray(low).tolist(),
            "high": np.asarray(high).tolist(),
            "method": method,
        }
    improvements = {}
    paired = []
    for entry in entries:
        if entry == reference:
            continue
        common = [t for t in data[entry] if t in data[reference]]
        if common:
            samples = [s for t in common for s in (data[entry][t], data[reference][t])]
            point, low, high, method = stratified_interval(samples, _improvement_statistic)
            improvements[entry] = {**_interval(point, low, high, method), "tasks": common}
        for task in common:
            shared = [r for r in scores.values[entry][task] if r in scores.values[reference][task]]
            if len(shared) < 2:
                continue
            result = paired_comparison(
                [scores.values[entry][task][r] for r in shared],
                [scores.values[reference][task][r] for r in shared],
            )
            paired.append({"entry": entry, "task": task, **result.to_json()})
    return {
        "score": "mean steps per episode of a run; lower is better",
        "normalisation": {"name": normalise, "rule": NORMALISATIONS[normalise]},
        "reference": reference,
        "entries": entries,
        "tasks": scores.tasks,
        "sources": scores.sources,
        "confidence": CONFIDENCE,
        "bootstrap_resamples": COMPARE_RESAMPLES,
        "aggregates": aggregates,
        "profile": {"thresholds": taus.tolist(), "entries": profiles},
        "probability_of_improvement": {
            "definition": "P(run of entry has fewer steps than a run of the reference) "
            "+ 1/2 P(equal), per task, averaged over tasks",
            "entries": improvements,
        },
        "paired": paired,
    }


def _finite(value: Any) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _interval(point: Any, low: Any, high: Any, method: str) -> dict[str, Any]:
    return {
        "value": _finite(point),
        "ci_low": _finite(low),
        "ci_high": _finite(high),
        "ci_method": method,
    }


# ----------------------------------------------------------------------------- output
def _text(interval: dict[str, Any], digits: int = 3) -> str:
    if interval["value"] is None:
        return "–"
    if interval["ci_low"] is None:
        return f"{interval['value']:.{digits}f}"
    return (
        f"{interval['value']:.{digits}f} "
        f"[{interval['ci_low']:.{digits}f}, {interval['ci_high']:.{digits}f}]"
    )


def markdown(comparison: dict[str, Any]) -> str:
    """The comparison's tables as Markdown."""
    norm = comparison["normalisation"]
    lines = [
        "# Comparison",
        "",
        f"Score: {comparison['score']}; normalised: {norm['name']} ({norm['rule']}). Intervals: "
        f"{comparison['confidence']:.0%} stratified percentile bootstrap "
        f"({comparison['bootstrap_resamples']} resamples).",
        "",
        f"Tasks: {', '.join(comparison['tasks'])}. Reference: {comparison['reference']}.",
        "",
        "| entry | tasks | runs | IQM | mean | median |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for entry, agg in comparison["aggregates"].items():
        lines.append(
            f"| {entry} | {agg['tasks']} | {agg['runs']} | {_text(agg['IQM'])} | "
            f"{_text(agg['mean'])} | {_text(agg['median'])} |"
        )
    if len({tuple(sorted(a["task_names"])) for a in comparison["aggregates"].values()}) > 1:
        lines += [
            "",
            "Entries cover different tasks: compare aggregates only between rows of the same "
            "tasks (or pass one task's directory).",
        ]
    improvements = comparison["probability_of_improvement"]["entries"]
    if improvements:
        lines += [
            "",
            f"Probability of improvement over {comparison['reference']} (fewer steps):",
            "",
            "| entry | P(entry < reference) |",
            "| --- | ---: |",
        ]
        lines += [f"| {e} | {_text(v)} |" for e, v in improvements.items()]
    if comparison["paired"]:
        lines += [
            "",
            "Paired by run (a sweep's run index, a CSV's file name), per task (mean steps, "
            "entry − reference):",
            "",
            "| entry | task | n | difference | ratio | p | verdict |",
            "| --- | --- | ---: | ---: | ---: | ---: | --- |",
        ]
        for row in comparison["paired"]:
            diff = {**row["difference"], "value": row["difference"]["mean"]}
            ratio = {**row["ratio"], "value": row["ratio"]["mean"]}
            p = "–" if row["p_value"] is None else f"{row['p_value']:.3g}"
            verdict = "identical" if row["identical"] else row["equivalence"]
            lines.append(
                f"| {row['entry']} | {row['task']} | {row['n']} | {_text(diff, 1)} | "
                f"{_text(ratio)} | {p} | {verdict} |"
            )
    return "\n".join(lines) + "\n"


def figure(comparison: dict[str, Any]) -> Any:
    """One figure: IQM with intervals, the performance profiles, probability of improvement."""
    entries = comparison["entries"]
    height = max(4.0, 1.5 + 0.3 * len(entries))
    fig, (ax_iqm, ax_profile, ax_poi) = canvas.subplots(
        1, 3, figsize=(15, height), gridspec_kw={"width_ratios": [1, 1.5, 1]}
    )
    colours = [canvas.COLOURS.get(e.rsplit("/", 1)[-1], f"C{i}") for i, e in enumerate(entries)]
    styles = ["-", "--", "-.", ":"]
    for i, entry in enumerate(entries):
        iqm = comparison["aggregates"][entry]["IQM"]
        if iqm["value"] is None:
            continue
        err = None
        if iqm["ci_low"] is not None:
            err = [[iqm["value"] - iqm["ci_low"]], [iqm["ci_high"] - iqm["value"]]]
        ax_iqm.errorbar(iqm["value"], i, xerr=err, fmt="o", color=colours[i], capsize=4)
    # Entry names come from the user's folders and files: drawn literally, never as mathtext.
    ax_iqm.set_yticks(range(len(entries)), [literal_text(e) for e in entries])
    ax_iqm.invert_yaxis()
    ax_iqm.set_xlabel(f"IQM of normalised steps ({comparison['normalisation']['name']})")
    ax_iqm.set_title("IQM (lower is better)")
    taus = comparison["profile"]["thresholds"]
    for i, entry in enumerate(entries):
        profile = comparison["profile"]["entries"][entry]
        ax_profile.plot(
            taus, profile["fraction"], color=colours[i], ls=styles[i % 4], label=literal_text(entry)
        )
        if profile["method"] != "none":
            ax_profile.fill_between(
                taus, profile["low"], profile["high"], color=colours[i], alpha=0.2
            )
    if taus[0] > 0 and taus[-1] / taus[0] > canvas.LOG_RATIO:
        ax_profile.set_xscale("log")
    ax_profile.set_xlabel("normalised steps τ")
    ax_profile.set_ylabel("fraction of runs with steps ≤ τ")
    ax_profile.set_title("performance profile (higher is better)")
    # Below the panel, outside the data: the profiles overlap where the legend would sit.
    ax_profile.legend(
        loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2, fontsize="small", frameon=False
    )
    improvements = comparison["probability_of_improvement"]["entries"]
    names = list(improvements)
    for i, entry in enumerate(names):
        value = improvements[entry]
        err = None
        if value["ci_low"] is not None:
            err = [[value["value"] - value["ci_low"]], [value["ci_high"] - value["value"]]]
        ax_poi.errorbar(value["value"], i, xerr=err, fmt="o", color="black", capsize=4)
    ax_poi.axvline(0.5, color="grey", lw=0.8, ls=":")
    ax_poi.set_yticks(range(len(names)), [literal_text(n) for n in names])
    ax_poi.invert_yaxis()
    ax_poi.set_xlim(0, 1)
    ax_poi.set_xlabel(literal_text(f"P(fewer steps than {comparison['reference']})"))
    ax_poi.set_title("probability of improvement")
    fig.tight_layout()
    return fig


def json_text(comparison: dict[str, Any], indent: int | None = None) -> str:
    """The comparison as standard JSON: an undefined number (NaN: the interval of an entry with
    one run) is ``null``, which every JSON reader accepts, unlike Python's bare ``NaN``."""

    def finite(value: Any) -> Any:
        if isinstance(value, dict):
            return {str(k): finite(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [finite(v) for v in value]
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, float) and not math.isfinite(value):
            return None
        return value

    return json.dumps(finite(comparison), indent=indent, allow_nan=False)


def comparison_paths(out: Path, figures: bool = True) -> list[Path]:
    """The files :func:`write_comparison` writes in ``out`` (to check them all before any)."""
    names = ["compare.md", "compare.json"] + (["compare.png", "compare.svg"] if figures else [])
    return [out / name for name in names]


def write_comparison(comparison: dict[str, Any], out: Path, figures: bool = True) -> list[str]:
    """compare.md, compare.json and (``figures``) compare.png / compare.svg in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    written = [
        str(write_text_atomically(out / "compare.md", markdown(comparison))),
        str(write_text_atomically(out / "compare.json", json_text(comparison, indent=1) + "\n")),
    ]
    if figures:
        written += [str(out.parent / f) for f in canvas.save(figure(comparison), out, "compare")]
    return written
