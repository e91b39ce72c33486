"""The report of a continuous spec (docs/continuous.md): learning, and the bins DDCF identified.

``landmark-rl reproduce --spec SPEC`` and ``landmark-rl report DIR`` (through
:func:`landmark_rl.report.write_report`) write it instead of the paper's report for a spec whose
domains are discretised continuous envs (:func:`is_continuous_spec`): ``report.md``,
``report.json`` and ``figures/``. Per (domain,
algorithm): mean steps per episode over the whole run and over its last 100 episodes, the success
rate of the last 100 episodes (mean and Student-t 95% interval over runs), and for DDCF the
identified observation bins (how many runs identified each, where its cell lies on the observed
dimensions). A discretised env has no ground-truth landmarks: precision and recall are "not
computable".
"""

from __future__ import annotations

import json
from collections import Counter, defaultdict
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl.agents.api import make_gym_env
from landmark_rl.continuous.target import ContinuousTarget, is_domain_name, target_of_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import ExperimentSpec, load_spec
from landmark_rl.experiments.store import STORED_TOML, RunRecord, iter_records, read_manifest
from landmark_rl.files import directory_lock, remove_temporaries, write_text_atomically
from landmark_rl.report.canvas import COLOURS, legend_below, save, style, subplots
from landmark_rl.report.stats import mean_ci, smooth

NOT_COMPUTABLE = "not computable (a discretised env has no ground-truth landmarks)"
LAST = 100
ALGORITHM_LABELS = {
    "sarsa_lambda": "Sarsa(λ)",
    "sarsa_landmark_none": "SarsaLandmark, no landmarks",
    "sarsa_landmark_ddcf": "SarsaLandmark + DDCF (paper preset)",
    "sarsa_landmark_ddcf_improved": "SarsaLandmark + DDCF (improved preset)",
    "sarsa_window": "Sarsa(λ), window k = 2",
    "sarsa_window_3": "Sarsa(λ), window k = 3",
}
DIMENSION_NAMES = {
    "CartPole-v1": ("x", "x_dot", "theta", "theta_dot"),
    "MountainCar-v0": ("position", "velocity"),
    "Acrobot-v1": ("cos t1", "sin t1", "cos t2", "sin t2", "dt1", "dt2"),
}


def _estimate(values: list[float]) -> dict[str, Any]:
    e = mean_ci(values)
    return {
        "mean": None if not np.isfinite(e.mean) else round(float(e.mean), 4),
        "ci95_half_width": None if not np.isfinite(e.half_width) else round(float(e.half_width), 4),
        "n": int(e.n),
    }


@cache  # one env per domain, not one per table row and figure panel (only its discretiser is read)
def _target(domain: str) -> ContinuousTarget:
    target = make_gym_env(target_of_domain(domain))
    if not isinstance(target, ContinuousTarget):
        raise LandmarkRLError(f"{domain}: not a continuous target")
    return target


def stored_runs(spec_dir: Path) -> dict[tuple[str, str], list[RunRecord]]:
    """Every stored run of a spec directory by (domain, algorithm), in one pass."""
    cells: dict[tuple[str, str], list[RunRecord]] = defaultdict(list)
    for address, record in iter_records(spec_dir):
        cells[(address.domain, address.algorithm)].append(record)
    return cells


def collect(
    spec: ExperimentSpec, spec_dir: Path, cells: Mapping[tuple[str, str], list[RunRecord]]
) -> dict[str, Any]:
    """The report's numbers (report.json) from the stored runs of ``spec`` (:func:`stored_runs`
    of ``spec_dir``)."""
    gymnasium_versions = {
        str(record.meta["versions"].get("gymnasium", "unknown"))
        for records in cells.values()
        for record in records
    }
    domains: dict[str, Any] = {}
    for domain in spec.domains:
        target = _target(domain)
        d = target.discretiser
        hidden = sorted(set(range(d.n_dims)) - set(d.observe.tolist()))
        names = DIMENSION_NAMES.get(target.env_id, tuple(str(i) for i in range(d.n_dims)))
        entry: dict[str, Any] = {
            "target": target_of_domain(domain),
            "env_id": target.env_id,
            "observations": target.n_observations,
            "observed_dimensions": [names[i] for i in d.observe.tolist()],
            "hidden_dimensions": [names[i] for i in hidden],
            "bins": d.bins.tolist(),
            "compiled": target.compiled,
            "algorithms": {},
        }
        for algorithm in spec.algorithms:
            records = cells.get((domain, algorithm), [])
            if not records:
                continue
            steps = [r.data["steps"] for r in records]
            success = [r.data["success"] for r in records]
            row: dict[str, Any] = {
                "runs": len(records),
                "episodes": len(steps[0]),
                "mean_steps": _estimate([float(s.mean()) for s in steps]),
                "last100_mean_steps": _estimate([float(s[-LAST:].mean()) for s in steps]),
                "last100_success_rate": _estimate([float(s[-LAST:].mean()) for s in success]),
                "learning_cpu_seconds": round(
                    float(sum(r.timing["learning_cpu_seconds"] for r in records)), 3
                ),
            }
            if "ddcf" in algorithm:
                counts = Counter(int(o) for r in records for o in r.data["landmarks"].tolist())
                row["landmarks_per_run"] = _estimate(
                    [float(len(r.data["landmarks"])) for r in records]
                )
                row["identified_bins"] = [
                    {
                        "observation": o,
                        "bin": list(d.bin_of(o)),
                        "centre": [round(float(c), 4) for c in d.centre(o)],
                        "runs": k,
                    }
                    for o, k in sorted(counts.items(), key=lambda item: (-item[1], item[0]))
                ]
                # DD's positive bags are successful episodes: none among them, no landmark.
                row["discovery_episodes"] = int(records[0].meta["discovery"]["episodes"])
                row["successful_discovery_episodes"] = int(
                    sum(
                        r.data["success"][: int(r.meta["discovery"]["episodes"])].sum()
                        for r in records
                    )
                )
                row["identification_cpu_seconds"] = round(
                    float(sum(r.timing["identification_cpu_seconds"] for r in records)), 3
                )
                row["precision"] = NOT_COMPUTABLE
                row["recall"] = NOT_COMPUTABLE
            entry["algorithms"][algorithm] = row
        domains[domain] = entry
    return {
        "spec": spec.name,
        "description": spec.description,
        # The directory's: a Python-loop env under another Gymnasium would re-hash the spec.
        "spec_hash": read_manifest(spec_dir)["spec_hash"],
        "runs": spec.runs,
        "last_episodes": LAST,
        "learning": dict(spec.learning),
        # The runs' Gymnasium (not in the spec hash for the compiled envs: their dynamics are
        # ours, replayed against the installed Gymnasium by tests/test_continuous_dynamics.py).
        "gymnasium_versions": sorted(gymnasium_versions),
        "domains": domains,
    }


def _curve_figure(
    cells: Mapping[tuple[str, str], list[RunRecord]], report: dict[str, Any], out: Path
) -> list[str]:
    names = list(report["domains"])
    cols = 2
    rows = -(-len(names) // cols)
    figure, axes = subplots(rows, cols, figsize=(11, 3.2 * rows), squeeze=False)
    for ax, domain in zip(axes.ravel(), names, strict=False):
        for algorithm in report["domains"][domain]["algorithms"]:
            runs = [record.data["steps"] for record in cells.get((domain, algorithm), [])]
            mean = np.mean(np.stack(runs).astype(float), axis=0)
            ax.plot(
                smooth(mean, 25), lw=1.2, label=ALGORITHM_LABELS.get(algorithm, algorithm),
                **style(algorithm).kwargs(),
            )  # fmt: skip
        ax.set_title(report["domains"][domain]["target"], fontsize=8)
        ax.set_xlabel("episode")
        ax.set_ylabel("steps (mean over runs)")
    for ax in axes.ravel()[len(names) :]:
        ax.set_visible(False)
    figure.tight_layout()
    legend_below(figure, axes.ravel()[0])
    return save(figure, out, "learning_curves")


def _landmark_figure(report: dict[str, Any], out: Path) -> list[str]:
    """Identified bins on the first two observed dimensions (one dimension: against the number
    of runs), marker area by the number of runs that identified the bin."""
    panels = [
        (domain, algorithm, row)
        for domain, entry in report["domains"].items()
        for algorithm, row in entry["algorithms"].items()
        if "identified_bins" in row
    ]
    if not panels:
        return []
    cols = 4
    rows = -(-len(panels) // cols)
    figure, axes = subplots(rows, cols, figsize=(14, 3.2 * rows), squeeze=False)
    for ax, (domain, algorithm, row) in zip(axes.ravel(), panels, strict=False):
        entry = report["domains"][domain]
        target = _target(domain)
        d = target.discretiser
        dims = entry["observed_dimensions"]
        bins = row["identified_bins"]
        if bins:
            centres = np.array([b["centre"] for b in bins])
            weight = np.array([b["runs"] for b in bins], dtype=float)
            x = centres[:, 0]
            y = centres[:, 1] if centres.shape[1] > 1 else weight
            ax.scatter(x, y, s=20 * weight, alpha=0.6, color=COLOURS["sarsa_landmark_ddcf"])
        ax.set_xlim(d.low[0], d.high[0])
        ax.set_xticks(np.linspace(d.low[0], d.high[0], int(d.bins[0]) + 1), minor=True)
        ax.set_xlabel(dims[0])
        if len(dims) > 1:
            ax.set_ylim(d.low[1], d.high[1])
            ax.set_yticks(np.linspace(d.low[1], d.high[1], int(d.bins[1]) + 1), minor=True)
            ax.set_ylabel(dims[1] + (f" (+{len(dims) - 2} more dims)" if len(dims) > 2 else ""))
        else:
            ax.set_ylabel("runs identifying the bin")
        ax.grid(which="minor", lw=0.3)
        preset = "improved" if algorithm.endswith("_improved") else "paper"
        ax.set_title(f"{entry['target']}\nDDCF {preset}: {len(bins)} bins", fontsize=7)
    for ax in axes.ravel()[len(panels) :]:
        ax.set_visible(False)
    figure.tight_layout()
    return save(figure, out, "identified_bins")


def _estimate_text(estimate: dict[str, Any], digits: int = 1) -> str:
    if estimate["mean"] is None:
        return "n/a"
    half = estimate["ci95_half_width"]
    return f"{estimate['mean']:.{digits}f}" + (f" ± {half:.{digits}f}" if half is not None else "")


def markdown(report: dict[str, Any], figures: list[str]) -> str:
    """report.md."""
    lines = [
        f"# Continuous spaces: {report['spec']}",
        "",
        report["description"],
        "",
        f"{report['runs']} runs per cell; spec hash `{report['spec_hash']}`; the paper's learning "
        f"parameters ({', '.join(f'{k}={v}' for k, v in sorted(report['learning'].items()))}). "
        f"Intervals: Student-t 95% over runs. Last {report['last_episodes']} episodes: the "
        "greedy-ending part of the linear ε schedule.",
        "",
        f"Precision and recall of the identified landmarks: {NOT_COMPUTABLE}. MDD is not run: it "
        "needs the true observation graph (docs/continuous.md#mdd).",
        "",
        "| target | O | hidden | algorithm | mean steps | last-100 steps | last-100 success "
        "| landmarks/run |",
        "|---|---:|---|---|---:|---:|---:|---:|",
    ]
    for entry in report["domains"].values():
        for algorithm, row in entry["algorithms"].items():
            marks = _estimate_text(row["landmarks_per_run"]) if "landmarks_per_run" in row else ""
            lines.append(
                f"| `{entry['target']}` | {entry['observations']} | "
                f"{', '.join(entry['hidden_dimensions']) or '-'} | "
                f"{ALGORITHM_LABELS.get(algorithm, algorithm)} | "
                f"{_estimate_text(row['mean_steps'])} | "
                f"{_estimate_text(row['last100_mean_steps'])} | "
                f"{_estimate_text(row['last100_success_rate'], 2)} | "
                f"{marks} |"
            )
    identifying = any(
        "identified_bins" in row
        for entry in report["domains"].values()
        for row in entry["algorithms"].values()
    )
    if identifying:
        lines += ["", "## Identified bins", ""]
    else:
        lines += ["", "*Identified bins are left out: the spec runs no learner that identifies "
                  "landmarks (sarsa_landmark_ddcf).*"]  # fmt: skip
    for entry in report["domains"].values():
        for algorithm, row in entry["algorithms"].items():
            if "identified_bins" not in row:
                continue
            top = row["identified_bins"][:5]
            names = entry["observed_dimensions"]

            def cell(b: dict[str, Any], names: list[str] = names) -> str:
                at = ", ".join(f"{n}={c:g}" for n, c in zip(names, b["centre"], strict=True))
                return f"bin {tuple(b['bin'])} at ({at}) in {b['runs']} runs"

            where = "; ".join(cell(b) for b in top)
            lines.append(
                f"- `{entry['target']}`, {ALGORITHM_LABELS[algorithm]}: "
                f"{row['successful_discovery_episodes']} successful discovery episodes over all "
                f"runs, {len(row['identified_bins'])} distinct bins"
                + (f"; most often {where}" if top else "")
            )
    pngs = [f for f in figures if f.endswith(".png")]
    if pngs:
        lines += ["", "## Figures", ""]
        lines += [f"![{Path(f).stem}]({f})" for f in pngs]
    return "\n".join(lines) + "\n"


def is_continuous_spec(spec_dir: str | Path) -> bool:
    """Whether a spec directory's domains are all continuous ``gym_`` domains."""
    domains = read_manifest(Path(spec_dir)).get("spec", {}).get("domains") or ()
    return bool(domains) and all(is_domain_name(d) for d in domains)


def write_continuous_report(
    spec_dir: str | Path, out_dir: str | Path | None = None, figures: bool = True
) -> Path:
    """Write report.json, report.md and figures/ of a continuous spec directory (or into
    ``out_dir``); returns report.md."""
    spec_dir = Path(spec_dir)
    out = Path(out_dir) if out_dir is not None else spec_dir
    spec = load_spec(spec_dir / STORED_TOML)
    out.mkdir(parents=True, exist_ok=True)
    with directory_lock(spec_dir), directory_lock(out):
        remove_temporaries(out, ".*.tmp")
        remove_temporaries(out / "figures", ".*.tmp")
        cells = stored_runs(spec_dir)
        report = collect(spec, spec_dir, cells)
        files: list[str] = []
        if figures:
            files = _curve_figure(cells, report, out / "figures")
            files += _landmark_figure(report, out / "figures")
        write_text_atomically(out / "report.json", json.dumps(report, indent=2) + "\n")
        write_text_atomically(out / "report.md", markdown(report, files))
    return out / "report.md"
