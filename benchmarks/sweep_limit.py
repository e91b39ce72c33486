"""The least wall time any exact kernel could give a sweep: its steps priced at the roofline.

Reads a results store (a spec directory, ``<results>/<spec_hash>``; read only) and, for every run
of it, takes the learning steps it took and the CPU it spent (docs/results-schema.md). Each run
belongs to a **group**: one entry on one model (a paper domain or a pool layout). Each group is
measured here, side by side on its model, with the entry's learning parameters and the seed of
a sample run of the store (``experiments.worker.run_seed``), in one process:

- **kernel**: the learning kernel the sweep uses for that entry (``run_with_params`` with the
  default kernel; ``sarsa_state``'s own kernel on the state model), CPU ns per step;
- **roofline**: the exact-update roofline of :mod:`roofline` (the inlined floor of
  :mod:`kernel_floor` on the run's final Q plus the Q additions that change a value, counted on
  the reference's compiled twin, each at the cost of one addition in a tight loop);
- for the entries the roofline does not model (**other**: the history-window and QMDP
  baselines, Q(λ), the landmark memory, landmark-order shaping; their own kernels), the kernel is
  ``learn()``'s own learning CPU on the sample run, and the limit is the inlined floor of the
  same model (Sarsa(λ)'s simulation and ε-greedy, no learning): a lower bound, not a roofline.

How an entry is classified (:func:`classify`): ``sarsa_lambda`` and the λ-sweep entries →
Sarsa(λ) at the entry's λ; ``sarsa_landmark`` → SarsaLandmark with the designer landmarks;
``sarsa_landmark_none`` → SarsaLandmark with none; MDD/DDCF (both presets) → **discovery**:
SarsaLandmark with the sample run's final identified set over all its episodes (the sweep runs
its first ``discovery.episodes`` episodes one kernel call each with the set growing, which this
does not model), plus the identification CPU stored with each run (and the report's CPU pass,
``cpu_pass.json``); their oracle runs (SarsaLandmark given the identified set) are priced as the
discovery run itself; ``sarsa_state`` → Sarsa(λ) on the state model.

Pool layouts: each family's layouts are many (142 in the paper spec); ``--layouts-per-family N``
of them (evenly spread over the family's sorted names) are measured, and every other layout of
the family takes the family's mean ratio per entry; the spread of that ratio over the sampled
layouts is printed as the sampling error.

Every scenario (the kernels as they are; each at 0.6 of its roofline, their target, the
entries the roofline does not model as they are; the roofline entries at the roofline, the others
as they are; every entry at its limit) is priced at two machine speeds:

- **sweep**: each run's stored learning CPU (and oracle CPU) × its group's measured limit /
  kernel ratio. The store's seconds are those of the sweep itself (its machine and hour, its two
  workers); the ratios are measured side by side here, so the load now cancels.
- **now**: steps × ns per step as measured here; the store's non-learning and serial seconds are
  divided by the **speed factor**, the median over the replayed sample runs of their stored
  learning CPU / the CPU measured here for the very same episodes (:func:`speed_factor`).

The non-learning CPU is the store's: each run's CPU outside its learning kernels (identification,
kernel warm-up, the record) and its greedy evaluation; the CPU pass's seconds from
``cpu_pass.json`` (one process: serial); the report's time is not stored (give it with
``--post-sweep-seconds``, the reproduction's wall minus the sweep's). The wall-time bound is
(learning at the limit + non-learning CPU of the runs) / 2 cores + the serial phases after the
sweep. CPU the sweep spends outside its runs (model builds, worker start-up, scheduling) is not
stored and not counted: the bound is a lower bound.

Usage: ``python benchmarks/sweep_limit.py [--store DIR | --spec FILE] [--layouts-per-family N]
[--runs N] [--sweep-wall S] [--post-sweep-seconds S] [--json PATH] [--rows]``. ``--spec`` sweeps
a (small) spec into a temporary directory first and times that sweep. Writes nothing but
``--json``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))

#: The target for the full reproduction's wall time on the idle 2-core machine.
TARGET_WALL_SECONDS = 600.0
#: The target share of its roofline for every kernel (as in benchmarks/run.py).
TARGET_VS_ROOFLINE = 0.6
CORES = 2
#: The classes the roofline models (one trace rule on one model each).
ROOFLINE_CLASSES = ("sarsa_lambda", "sarsa_landmark", "sarsa_landmark_none", "discovery",
                    "sarsa_state")  # fmt: skip
OTHER = "other"


@dataclass
class RunRow:
    """One stored run: where it belongs and what it cost."""

    model: str  # the domain or pool layout it ran on
    family: str  # the paper domain (a layout's base domain)
    algorithm: str
    run: int
    steps: int  # learning steps (all episodes)
    oracle_steps: int  # steps of the oracle runs it ran itself (equal sets counted once)
    learning_cpu: float
    oracle_cpu: float
    identification_cpu: float
    other_cpu: float  # run CPU beyond learning and identification, plus the greedy evaluation


@dataclass
class Group:
    """One entry on one model, measured here (ns per CPU step)."""

    model: str
    family: str
    algorithm: str
    klass: str
    kernel_ns: float
    limit_ns: float  # roofline (roofline classes) or inlined floor (other)
    floor_ns: float
    changed_per_step: float | None
    sample_run: int
    sample_steps: int
    replayed: bool | None  # the sample run's episodes equal the stored ones (None: not checked)
    seconds: float = 0.0  # CPU this measurement took
    stored_cpu: float = 0.0  # the sample run's learning CPU as the store has it
    notes: list[str] = field(default_factory=list)

    @property
    def ratio(self) -> float:
        return self.limit_ns / self.kernel_ns


def classify(spec, algorithm: str) -> str:
    """The class of an entry: one of :data:`ROOFLINE_CLASSES` or ``other``."""
    from landmark_rl.agents.beyond import beyond_config
    from landmark_rl.agents.params import DISCOVERY_ALGORITHMS, RULE_SARSA_LAMBDA, rule_of
    from landmark_rl.experiments.spec import algorithm_preset
    from landmark_rl.experiments.worker import run_params

    learner = algorithm_preset(algorithm)[0]
    learning, _ = run_params(spec, algorithm)
    if beyond_config(learner, learning) is not None or learner in ("sarsa_window", "qmdp"):
        return OTHER
    if learner == "sarsa_state":
        return "sarsa_state"
    if learner in DISCOVERY_ALGORITHMS:
        return "discovery"
    if rule_of(learner) == RULE_SARSA_LAMBDA:
        return "sarsa_lambda"
    return learner  # sarsa_landmark, sarsa_landmark_none


def _oracle_steps(data) -> int:
    """Steps of the oracle runs a run ran (two equal landmark sets run once, so count once)."""
    seen: list[np.ndarray] = []
    for key in ("oracle_identified_steps", "oracle_clean_steps", "oracle_truth_steps"):
        if key in data and not any(np.array_equal(data[key], s) for s in seen):
            seen.append(data[key])
    return int(sum(int(s.sum()) for s in seen))


def read_store(spec_dir: Path, keep_runs: set[int]):
    """(spec, rows, samples): samples maps (model, algorithm, run) of the runs in ``keep_runs``
    to (final landmarks, stored steps per episode, stored learning CPU)."""
    from landmark_rl.continuous.target import is_domain_name
    from landmark_rl.domains.layout_pools import base_domain
    from landmark_rl.errors import LandmarkRLError
    from landmark_rl.experiments.spec import load_spec
    from landmark_rl.experiments.store import iter_records, read_manifest

    manifest = read_manifest(spec_dir)
    spec = load_spec(spec_dir / "spec.toml")
    if spec.spec_hash != manifest["spec_hash"]:
        raise LandmarkRLError(f"{spec_dir}/spec.toml does not hash to {manifest['spec_hash']}")
    continuous = [d for d in spec.domains if is_domain_name(d)]
    if continuous:
        raise LandmarkRLError(
            f"{spec_dir}: continuous domains ({', '.join(continuous)}) have no roofline; expected "
            "a store of finite models"
        )
    rows, samples = [], {}
    for address, record in iter_records(spec_dir, layouts=None):
        data, timing = record.data, record.timing
        learning = float(timing.get("learning_cpu_seconds", 0.0))
        identification = float(timing.get("identification_cpu_seconds", 0.0))
        run_cpu = float(timing.get("run_cpu_seconds", learning + identification))
        rows.append(
            RunRow(
                model=address.domain, family=base_domain(address.domain),
                algorithm=address.algorithm, run=address.run, steps=int(data["steps"].sum()),
                oracle_steps=_oracle_steps(data), learning_cpu=learning,
                oracle_cpu=float(timing.get("oracle_cpu_seconds", 0.0)),
                identification_cpu=identification,
                other_cpu=max(run_cpu - learning - identification, 0.0)
                + float(timing.get("greedy_cpu_seconds", 0.0)),
            )
        )  # fmt: skip
        if address.run in keep_runs:
            samples[(address.domain, address.algorithm, address.run)] = (
                np.asarray(data["landmarks"], dtype=np.int64),
                np.asarray(data["steps"], dtype=np.int64),
                learning,
            )
    return spec, rows, samples


def _process_cpu(function, *args, **kwargs):
    t0 = time.process_time()
    out = function(*args, **kwargs)
    return out, time.process_time() - t0


def measure_group(spec, model_name, family, algorithm, klass, run, landmarks, stored_steps,
                  add_ns, floors):  # fmt: skip
    """Measure one group on the sample run ``run`` (see the module docstring)."""
    from kernel import _floor_call
    from roofline import counting_run

    from landmark_rl.agents import learn
    from landmark_rl.agents.api import STATE_KERNEL
    from landmark_rl.agents.kernels import run_with_params
    from landmark_rl.agents.params import RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK
    from landmark_rl.baselines import fully_observable
    from landmark_rl.experiments.spec import algorithm_preset, spec_model
    from landmark_rl.experiments.store import RunAddress
    from landmark_rl.experiments.worker import run_params, run_seed

    started = time.process_time()
    model = spec_model(spec, model_name)
    learning, discovery = run_params(spec, algorithm)
    seed = run_seed(spec, RunAddress(spec.spec_hash, model_name, algorithm, run))
    episodes = int(spec.episodes[model_name])
    epsilons = learning.epsilons(episodes)
    if klass == OTHER:
        learner = algorithm_preset(algorithm)[0]
        learn(model, learner, episodes=1, seed=0, params=learning, discovery=discovery)
        result = learn(
            model, learner, episodes=episodes, seed=seed, params=learning, discovery=discovery
        )
        steps = int(result.steps.sum())
        floor_ns = floors.get(model_name, float("nan"))
        return Group(
            model_name, family, algorithm, klass, result.learning_cpu_seconds / steps * 1e9,
            floor_ns, floor_ns, None, run, steps,
            bool(np.array_equal(result.steps, stored_steps)) if stored_steps is not None
            else None, time.process_time() - started,
        )  # fmt: skip
    kernel = None
    if klass == "sarsa_state":
        model, kernel, rule = fully_observable(model), STATE_KERNEL, RULE_SARSA_LAMBDA
        mask = np.zeros(model.n_observations, dtype=bool)
    else:
        rule = RULE_SARSA_LAMBDA if klass == "sarsa_lambda" else RULE_SARSA_LANDMARK
        mask = np.zeros(model.n_observations, dtype=bool)
        if klass == "sarsa_landmark":
            mask = np.asarray(model.designer_landmark_mask, dtype=bool).copy()
        elif klass == "discovery":
            mask[landmarks] = True
    shape = (model.n_observations, model.n_actions)
    # Compile (or load) outside the timings.
    run_with_params(model, rule, learning, np.zeros(shape), mask, epsilons[:1],
                    np.random.default_rng(0), kernel=kernel)  # fmt: skip
    _floor_call(model, rule, learning, np.zeros(shape), mask, epsilons[:1], np.random.default_rng())
    counting_run(model, rule, learning, mask, epsilons[:1], 0)
    q = np.zeros(shape)
    batch, kernel_cpu = _process_cpu(
        run_with_params,
        model,
        rule,
        learning,
        q,
        mask,
        epsilons,
        np.random.default_rng(seed),
        kernel=kernel,
    )
    steps = int(batch.steps.sum())
    floor_steps, floor_cpu = _process_cpu(
        _floor_call, model, rule, learning, q.copy(), mask, epsilons, np.random.default_rng(seed)
    )
    count_steps, _, changed, count_q = counting_run(model, rule, learning, mask, epsilons, seed)
    notes = []
    if not np.array_equal(count_q.view(np.int64), q.view(np.int64)):
        notes.append("the counting twin's Q differs from the kernel's")
    floor_ns = floor_cpu / max(int(floor_steps.sum()), 1) * 1e9
    changed_per_step = changed / max(int(count_steps.sum()), 1)
    limit_ns = floor_ns + changed_per_step * add_ns
    replayed = None
    if klass != "discovery" and stored_steps is not None:
        replayed = bool(np.array_equal(batch.steps, stored_steps))
    return Group(
        model_name, family, algorithm, klass, kernel_cpu / steps * 1e9, limit_ns, floor_ns,
        changed_per_step, run, steps, replayed, time.process_time() - started, notes,
    )  # fmt: skip


def sample_layouts(names: list[str], n: int) -> list[str]:
    """``n`` of ``names`` (sorted) spread evenly, first and last included."""
    names = sorted(names)
    if n >= len(names):
        return names
    if n <= 1:
        return names[:1]
    return [names[round(i * (len(names) - 1) / (n - 1))] for i in range(n)]


def measure(spec, rows, samples, layouts_per_family, runs, log=print):
    """Every group of the paper domains and of the sampled layouts; returns groups by key."""
    from roofline import addition_cost_ns

    from landmark_rl.domains.layout_pools import is_layout_name

    add_ns = addition_cost_ns()
    cells = sorted({(r.model, r.family, r.algorithm) for r in rows})
    by_family: dict[str, set[str]] = defaultdict(set)
    for model, family, _ in cells:
        if is_layout_name(model):
            by_family[family].add(model)
    chosen = {
        m for names in by_family.values() for m in sample_layouts(list(names), layouts_per_family)
    }
    classes = {a: classify(spec, a) for a in {c[2] for c in cells}}
    groups: dict[tuple[str, str], list[Group]] = defaultdict(list)
    floors: dict[str, float] = {}
    # Sarsa(λ) first on each model: its floor is the limit of the entries the roofline does not
    # model.
    order = sorted(
        (c for c in cells if not is_layout_name(c[0]) or c[0] in chosen),
        key=lambda c: (c[0], classes[c[2]] == OTHER, c[2] != "sarsa_lambda", c[2]),
    )
    for model, family, algorithm in order:
        for run in runs:
            key = (model, algorithm, run)
            if key not in samples:
                continue
            landmarks, stored, stored_cpu = samples[key]
            group = measure_group(spec, model, family, algorithm, classes[algorithm], run,
                                  landmarks, stored, add_ns, floors)  # fmt: skip
            group.stored_cpu = stored_cpu
            if algorithm == "sarsa_lambda":
                floors.setdefault(model, group.floor_ns)
            groups[(model, algorithm)].append(group)
            log(
                f"measured {model} {algorithm} run {run}: kernel {group.kernel_ns:.1f} ns, "
                f"limit {group.limit_ns:.1f} ns ({group.seconds:.1f} s)"
            )
    return groups, classes, add_ns


@dataclass
class Priced:
    """Sums over runs (CPU seconds)."""

    learning_stored: float = 0.0  # the store's learning + oracle CPU
    scaled_limit: float = 0.0
    scaled_target: float = 0.0
    abs_kernel: float = 0.0
    abs_limit: float = 0.0
    abs_target: float = 0.0
    steps: int = 0
    runs: int = 0
    identification: float = 0.0
    other: float = 0.0

    def add(self, other: Priced) -> None:
        for name in asdict(self):
            setattr(self, name, getattr(self, name) + getattr(other, name))


def group_numbers(groups, classes, key, family):
    """(kernel ns, limit ns, ratio, spread of the ratio or None, measured) for a (model, entry).

    A measured group: medians over its sample runs. An unsampled layout: the mean over the
    family's sampled layouts of the entry (``spread``: their standard deviation of the ratio).
    """
    model, algorithm = key
    if key in groups:
        g = groups[key]
        return (
            statistics.median(x.kernel_ns for x in g), statistics.median(x.limit_ns for x in g),
            statistics.median(x.ratio for x in g), None, True,
        )  # fmt: skip
    from landmark_rl.domains.layout_pools import is_layout_name

    # The family's other sampled layouts only: the committed map is not one of its pool.
    peers = [
        gs
        for (m, a), gs in groups.items()
        if a == algorithm and gs[0].family == family and m != model and is_layout_name(m)
    ]
    if not peers:
        raise SystemExit(f"error: nothing measured for {algorithm} on the {family} family")
    ratios = [statistics.median(x.ratio for x in g) for g in peers]
    return (
        float(np.mean([statistics.median(x.kernel_ns for x in g) for g in peers])),
        float(np.mean([statistics.median(x.limit_ns for x in g) for g in peers])),
        float(np.mean(ratios)), float(np.std(ratios)) if len(ratios) > 1 else float("nan"), False,
    )  # fmt: skip


def price(rows, groups, classes):
    """Sums per (family or model, algorithm) cell; plus the layouts' sampling spread."""
    cells: dict[tuple[str, str], Priced] = defaultdict(Priced)
    spread = 0.0  # CPU seconds: Σ over extrapolated runs of stored CPU × ratio's std
    for r in rows:
        kernel_ns, limit_ns, ratio, std, _ = group_numbers(
            groups, classes, (r.model, r.algorithm), r.family
        )
        stored = r.learning_cpu + r.oracle_cpu
        klass = classes[r.algorithm]
        target_ratio = min(1.0, ratio / TARGET_VS_ROOFLINE) if klass != OTHER else 1.0
        steps = r.steps + r.oracle_steps
        cell = Priced(
            learning_stored=stored, scaled_limit=stored * ratio,
            scaled_target=stored * target_ratio, abs_kernel=steps * kernel_ns * 1e-9,
            abs_limit=steps * limit_ns * 1e-9,
            abs_target=steps * (min(kernel_ns, limit_ns / TARGET_VS_ROOFLINE)
                                if klass != OTHER else kernel_ns) * 1e-9,
            steps=steps, runs=1,
            identification=r.identification_cpu, other=r.other_cpu,
        )  # fmt: skip
        name = r.model if r.model == r.family else f"{r.family} layouts"
        cells[(name, r.algorithm)].add(cell)
        if std is not None and np.isfinite(std):
            spread += stored * std
    return cells, spread


def wall(learning: float, non_learning: float, serial: float) -> float:
    """Wall seconds of a sweep on :data:`CORES` cores (perfectly shared) plus serial phases."""
    return (learning + non_learning) / CORES + serial


def _mmss(seconds: float) -> str:
    return f"{int(seconds // 60)} min {seconds % 60:4.1f} s"


def speed_factor(groups) -> tuple[float, float, float, int]:
    """How much more CPU per step the store's runs took than the kernels measured here.

    Over the sample runs replayed episode for episode (``replayed``): stored learning CPU /
    CPU measured here; (median, min, max, count); NaN when none was replayed.
    """
    factors = [
        g.stored_cpu / (g.kernel_ns * g.sample_steps * 1e-9)
        for gs in groups.values()
        for g in gs
        if g.replayed and g.sample_steps > 0 and g.stored_cpu > 0
    ]
    if not factors:
        return float("nan"), float("nan"), float("nan"), 0
    return statistics.median(factors), min(factors), max(factors), len(factors)


#: The scenarios the summary prices: label, and per speed the learning CPU's key.
SCENARIOS = (
    ("kernels as they are", "current"),
    (f"every kernel at {TARGET_VS_ROOFLINE} of its roofline, others as they are", "target"),
    ("roofline entries at the roofline, others as they are", "roofline_only"),
    ("every entry at its limit (others at the inlined floor)", "limit"),
)


def summarise(cells, classes, spread, cpu_pass_seconds, post_sweep, sweep_wall, factor):
    """The totals, as plain data.

    Two speeds: the sweep's (the store's CPU, each run × its group's ratio) and the one measured
    here (steps × ns per step); the store's non-learning CPU and serial seconds are divided by
    ``factor`` (:func:`speed_factor`) for the second, so both columns are one machine speed each.
    """
    total, roof, other = Priced(), Priced(), Priced()
    for (_, algorithm), cell in cells.items():
        total.add(cell)
        (other if classes[algorithm] == OTHER else roof).add(cell)
    non_learning = total.identification + total.other
    serial = post_sweep if post_sweep is not None else cpu_pass_seconds
    learning = {
        "sweep": {
            "current": total.learning_stored,
            "target": roof.scaled_target + other.learning_stored,
            "roofline_only": roof.scaled_limit + other.learning_stored,
            "limit": total.scaled_limit,
        },
        "now": {
            "current": total.abs_kernel,
            "target": roof.abs_target + other.abs_kernel,
            "roofline_only": roof.abs_limit + other.abs_kernel,
            "limit": total.abs_limit,
        },
    }
    scale = {"sweep": 1.0, "now": 1.0 / factor if np.isfinite(factor) else float("nan")}
    walls = {
        speed: {
            name: wall(cpu, non_learning * scale[speed], serial * scale[speed])
            for name, cpu in by_name.items()
        }
        for speed, by_name in learning.items()
    }
    return {
        "runs": total.runs,
        "steps": total.steps,
        "learning_cpu": learning,
        "wall": walls,
        "speed_factor": factor,
        "learning_cpu_stored": total.learning_stored,
        "learning_cpu_limit_scaled": total.scaled_limit,
        "learning_cpu_limit_abs": total.abs_limit,
        "identification_cpu": total.identification,
        "other_cpu": total.other,
        "non_learning_cpu": non_learning,
        "cpu_pass_seconds": cpu_pass_seconds,
        "serial_seconds": serial,
        "layout_sampling_spread_cpu": spread,
        "target_wall_seconds": TARGET_WALL_SECONDS,
        "sweep_wall_measured": sweep_wall,
        "post_sweep_seconds": post_sweep,
    }


def print_tables(cells, groups, classes, totals, show_rows):
    """The per-class, per-domain and total tables."""
    if show_rows:
        header = (
            f"{'domain':<26} {'entry':<36} {'class':<20} {'runs':>5} {'G steps':>8} "
            f"{'stored s':>9} {'kernel ns':>9} {'limit ns':>9} {'ratio':>6} {'limit s':>8}"
        )
        print(header)
        print("-" * len(header))
        for (name, algorithm), c in sorted(cells.items(), key=lambda x: -x[1].learning_stored):
            print(
                f"{name:<26} {algorithm:<36} {classes[algorithm]:<20} {c.runs:>5} "
                f"{c.steps / 1e9:>8.3f} {c.learning_stored:>9.1f} "
                f"{c.abs_kernel / c.steps * 1e9:>9.1f} {c.abs_limit / c.steps * 1e9:>9.1f} "
                f"{c.scaled_limit / c.learning_stored:>6.2f} {c.scaled_limit:>8.1f}"
            )
        print()
    for label, keyer in (("class", lambda k: classes[k[1]]), ("domain", lambda k: k[0])):
        agg: dict[str, Priced] = defaultdict(Priced)
        for key, c in cells.items():
            agg[keyer(key)].add(c)
        header = (
            f"{label:<26} {'runs':>6} {'G steps':>8} {'share':>6} {'stored CPU s':>12} "
            f"{'share':>6} {'at limit s':>10} {'at 0.6 s':>9} {'kernel ns':>9} {'limit ns':>9}"
        )
        print(header)
        print("-" * len(header))
        whole = totals["learning_cpu_stored"]
        for name, c in sorted(agg.items(), key=lambda x: -x[1].learning_stored):
            print(
                f"{name:<26} {c.runs:>6} {c.steps / 1e9:>8.3f} {c.steps / totals['steps']:>6.1%} "
                f"{c.learning_stored:>12.1f} {c.learning_stored / whole:>6.1%} "
                f"{c.scaled_limit:>10.1f} {c.scaled_target:>9.1f} "
                f"{c.abs_kernel / c.steps * 1e9:>9.1f} {c.abs_limit / c.steps * 1e9:>9.1f}"
            )
        print()
    t = totals
    print(
        f"{t['runs']} runs, {t['steps'] / 1e9:.2f} G learning steps (oracle runs included); "
        f"non-learning CPU in the runs {t['non_learning_cpu']:.0f} s (identification "
        f"{t['identification_cpu']:.0f} s, warm-up/records/greedy evaluation {t['other_cpu']:.0f} "
        f"s); serial after the sweep {t['serial_seconds']:.0f} s "
        f"({'given' if t['post_sweep_seconds'] is not None else 'the CPU pass only'})"
    )
    header = (
        f"{'learning priced as':<58} {'CPU s (sweep)':>13} {'wall (sweep)':>15} {'/10 min':>7} "
        f"{'CPU s (now)':>11} {'wall (now)':>15} {'/10 min':>7}"
    )
    print(header)
    print("-" * len(header))
    for label, name in SCENARIOS:
        sweep, now = t["wall"]["sweep"][name], t["wall"]["now"][name]
        print(
            f"{label:<58} {t['learning_cpu']['sweep'][name]:>13.0f} {_mmss(sweep):>15} "
            f"{sweep / TARGET_WALL_SECONDS:>6.2f}× {t['learning_cpu']['now'][name]:>11.0f} "
            f"{_mmss(now):>15} {now / TARGET_WALL_SECONDS:>6.2f}×"
        )
    f, lo, hi, n = t["speed"]
    print(
        f"sweep: the store's CPU, each run × its group's limit/kernel ratio measured here; now: "
        f"steps × ns per step measured here, the store's non-learning and serial seconds / "
        f"{f:.2f} (the store's runs took {f:.2f}× (range {lo:.2f}–{hi:.2f}) the CPU measured here "
        f"for the very same episodes: median over {n} replayed sample runs)"
    )
    if t["sweep_wall_measured"] is not None:
        run_wall = (t["learning_cpu_stored"] + t["non_learning_cpu"]) / CORES
        print(
            f"measured sweep wall {_mmss(t['sweep_wall_measured'])}; the runs' stored CPU / 2 = "
            f"{_mmss(run_wall)}: {t['sweep_wall_measured'] - run_wall:.0f} s of the sweep's wall "
            "are outside the stored runs (model builds, worker start-up, scheduling, the idle "
            "tail; on a loaded machine also the time the workers waited for a core)"
        )
    print(
        f"layout extrapolation: ± {t['layout_sampling_spread_cpu']:.0f} CPU s of the learning at "
        f"the limit (± {t['layout_sampling_spread_cpu'] / CORES:.0f} s wall; one standard "
        "deviation of the sampled layouts' ratios, summed over the unsampled layouts' runs)"
    )


def default_store() -> Path:
    """The full reproduction's spec directory under the checkout's ``results/``."""
    from landmark_rl.experiments.spec import load_spec

    return REPO / "results" / load_spec(REPO / "experiments" / "paper.toml").spec_hash


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    source = parser.add_mutually_exclusive_group()
    source.add_argument(
        "--store", type=Path, help="a spec directory (default: results/<paper hash>)"
    )
    source.add_argument(
        "--spec", type=Path, metavar="FILE",
        help="sweep this spec (e.g. experiments/quick.toml) into a temporary directory first, "
        "on every core, and read that store (its sweep wall is measured)",
    )  # fmt: skip
    parser.add_argument(
        "--layouts-per-family", type=int, default=3, metavar="N",
        help="pool layouts measured per family (default 3)",
    )  # fmt: skip
    parser.add_argument(
        "--runs", type=int, default=1, metavar="N",
        help="sample runs measured per group: run indices 0..N-1 (default 1)",
    )  # fmt: skip
    parser.add_argument(
        "--sweep-wall", type=float, metavar="S",
        help="the sweep's measured wall seconds, printed beside the bound",
    )  # fmt: skip
    parser.add_argument(
        "--post-sweep-seconds", type=float, metavar="S",
        help="wall seconds after the sweep (CPU pass and report); default: the CPU pass's own",
    )  # fmt: skip
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write the numbers as JSON")
    parser.add_argument("--rows", action="store_true", help="also print every (domain, entry)")
    args = parser.parse_args(argv)
    from landmark_rl.errors import LandmarkRLError

    try:
        if args.spec is not None:
            with tempfile.TemporaryDirectory(prefix="sweep-limit-") as tmp:
                return _sweep_and_analyse(args, Path(tmp))
        return analyse(args, args.store or default_store())
    except LandmarkRLError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2


def _sweep_and_analyse(args: argparse.Namespace, tmp: Path) -> int:
    """``--spec``: sweep the spec into ``tmp`` (no report, no CPU pass), then :func:`analyse`."""
    from landmark_rl.experiments.runner import run_sweep
    from landmark_rl.experiments.spec import load_spec

    spec = load_spec(args.spec)
    started = time.perf_counter()
    run_sweep(spec, tmp, progress=False)
    if args.sweep_wall is None:
        args.sweep_wall = time.perf_counter() - started
    return analyse(args, tmp / spec.spec_hash)


def analyse(args: argparse.Namespace, store: Path) -> int:
    """Read ``store``, measure its groups, print the tables (and write ``--json``)."""
    if not (store / "manifest.json").is_file():
        print(f"error: {store}: no manifest.json; expected a spec directory (--store DIR)",
              file=sys.stderr)  # fmt: skip
        return 2
    started = time.perf_counter()
    runs = list(range(max(args.runs, 1)))
    spec, rows, samples = read_store(store, set(runs))
    print(
        f"read {len(rows)} runs of {store} ({time.perf_counter() - started:.0f} s)", file=sys.stderr
    )
    groups, classes, add_ns = measure(
        spec, rows, samples, args.layouts_per_family, runs,
        log=lambda text: print(text, file=sys.stderr),
    )  # fmt: skip
    cells, spread = price(rows, groups, classes)
    cpu_pass_path = store / "cpu_pass.json"
    cpu_pass_seconds = (
        float(json.loads(cpu_pass_path.read_text()).get("seconds", 0.0))
        if cpu_pass_path.is_file() else 0.0
    )  # fmt: skip
    speed = speed_factor(groups)
    totals = summarise(cells, classes, spread, cpu_pass_seconds, args.post_sweep_seconds,
                       args.sweep_wall, speed[0])  # fmt: skip
    totals["speed"] = speed
    totals["addition_ns"] = add_ns
    totals["measured_in_seconds"] = time.perf_counter() - started
    print_tables(cells, groups, classes, totals, args.rows)
    print(
        f"one addition {add_ns:.3f} ns; {len(groups)} groups measured in "
        f"{totals['measured_in_seconds']:.0f} s on this machine as loaded now (ratios side by side)"
    )
    if args.json:
        args.json.write_text(
            json.dumps(
                {
                    "store": str(store),
                    "totals": totals,
                    "classes": classes,
                    "groups": [
                        asdict(g) | {"ratio": g.ratio} for gs in groups.values() for g in gs
                    ],
                    "cells": [
                        {"name": name, "algorithm": a, **asdict(c)}
                        for (name, a), c in cells.items()
                    ],
                },
                indent=1,
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
