"""Size sweep of the sparse model: grids of 9 × 9 rooms from ~10³ to ~10⁶ states (issue 17).

For every size a fresh subprocess writes a ``rooms × rooms`` grid of rooms
(:func:`landmark_rl.domains.generator.room_lattice_text`) to a temporary ``.map`` file, loads it
(wall time of :func:`~landmark_rl.domains.mapfile.load_map`; peak resident memory of the process,
``ru_maxrss``, after the load and after learning), and learns with SarsaLandmark+DDCF for a few
episodes: steps per CPU second of the learning kernel (``learning_cpu_seconds``, without
identification or compilation) and identification CPU time per episode. four_rooms is measured
the same way in the same run, once before and once after the sweep, as the baseline of the
"steps/s within 30 % of four_rooms's" target. Every map is learned at the same episode length:
ε = 1 (uniform actions) and episodes truncated at ``--max-steps`` (200), so that the per-episode
costs (one kernel call and one identification per episode with discovery) weigh alike; the
table prints the mean episode length beside the rate. Prints a table and saves a log-log plot
(``size_sweep.png`` / ``.svg``) into ``--out`` (default: a new temporary directory; the sweep
writes nothing into the checkout).

Usage::

    python benchmarks/size_sweep.py [--max-states N] [--episodes N] [--max-steps N] [--out DIR]
        [--json PATH]

``--max-states 20000`` is the quick run (a few seconds per size).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent

#: Rooms per side of the sweep's grids (9 × 9 rooms): 1 320, 10 021, 101 605, 829 800 (the
#: issue's 1001 × 1001 map) and 1 022 421 states.
ROOMS = (4, 11, 35, 100, 111)
ROOM_SIZE = 9
#: Issue 17's acceptance targets for the 1001 × 1001 map.
TARGET_LOAD_SECONDS = 30.0
TARGET_PEAK_GIB = 4.0
TARGET_STEPS_RATIO = 0.7

_CHILD = r"""
import json, os, resource, sys, tempfile, time

def peak_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

rooms, room_size, episodes, max_steps = (int(x) for x in sys.argv[1:5])
from landmark_rl.agents import LearningParams, learn
from landmark_rl.domains import load_domain
from landmark_rl.domains.generator import room_lattice_text
from landmark_rl.domains.mapfile import load_map

learn(load_domain("four_rooms"), "sarsa_landmark_ddcf", episodes=2, seed=0)  # compile / cache
base_mib = peak_mib()
if rooms == 0:
    model, load_seconds, name = load_domain("four_rooms"), 0.0, "four_rooms"
else:
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "grid.map")
        with open(path, "w", encoding="utf-8") as handle:
            handle.write(room_lattice_text(rooms, room_size))
        t0 = time.perf_counter()
        model = load_map(path)
        load_seconds = time.perf_counter() - t0
    name = f"{rooms}x{rooms} rooms"
load_mib = peak_mib()
params = LearningParams(epsilon_schedule="constant", epsilon_start=1.0, max_steps=max_steps)
t0 = time.perf_counter()
result = learn(model, "sarsa_landmark_ddcf", episodes=episodes, seed=0, params=params)
learn_wall = time.perf_counter() - t0
steps = int(result.steps.sum())
print(json.dumps({
    "name": name, "rooms": rooms, "states": model.n_states,
    "observations": model.n_observations, "load_seconds": load_seconds,
    "base_mib": base_mib, "load_peak_mib": load_mib, "peak_mib": peak_mib(),
    "episodes": episodes, "steps": steps, "mean_episode_steps": steps / episodes,
    "steps_per_second": steps / max(result.learning_cpu_seconds, 1e-9),
    "identification_seconds_per_episode":
        result.discovery.identification_cpu_seconds / episodes,
    "learn_wall_seconds": learn_wall,
}))
"""


#: Episode length of every map of the sweep (ε = 1: almost every episode is truncated there).
MAX_STEPS = 200


def measure(rooms: int, episodes: int, max_steps: int = MAX_STEPS) -> dict:
    """One size in its own process (``rooms`` = 0: four_rooms)."""
    env_path = str(REPO / "src")
    run = subprocess.run(
        [sys.executable, "-c", _CHILD, str(rooms), str(ROOM_SIZE), str(episodes), str(max_steps)],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": env_path},
    )
    if run.returncode != 0:
        raise RuntimeError(f"size {rooms}: {run.stderr.strip().splitlines()[-1:]}")
    return json.loads(run.stdout.strip().splitlines()[-1])


def states_of(rooms: int) -> int:
    """States of a ``rooms × rooms`` grid of 9 × 9 rooms: room cells plus one doorway per wall."""
    return rooms * rooms * ROOM_SIZE * ROOM_SIZE + 2 * rooms * (rooms - 1)


def print_table(rows: list[dict], baseline: float) -> None:
    header = (
        f"{'map':<16} {'states':>10} {'obs':>5} {'load s':>8} {'base MiB':>9} "
        f"{'load MiB':>9} {'peak MiB':>9} {'steps/ep':>8} {'steps/s':>10} {'vs 4rooms':>9} "
        f"{'ident ms/ep':>11}"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        print(
            f"{r['name']:<16} {r['states']:>10,} {r['observations']:>5} "
            f"{r['load_seconds']:>8.2f} {r['base_mib']:>9.0f} {r['load_peak_mib']:>9.0f} "
            f"{r['peak_mib']:>9.0f} {r['mean_episode_steps']:>8.1f} "
            f"{r['steps_per_second'] / 1e6:>8.2f} M {r['steps_per_second'] / baseline:>9.2f} "
            f"{r['identification_seconds_per_episode'] * 1e3:>11.2f}"
        )


def plot(rows: list[dict], out: Path) -> list[str]:
    """Log-log plot of load time, peak memory, steps/s and identification time against S."""
    from landmark_rl.report.canvas import save, subplots

    grids = [r for r in rows if r["rooms"] > 0]
    states = [r["states"] for r in grids]
    figure, axes = subplots(1, 4, figsize=(15.0, 3.6))
    panels = (
        ("load time (s)", [r["load_seconds"] for r in grids]),
        ("peak memory (MiB)", [r["peak_mib"] for r in grids]),
        ("steps / CPU s", [r["steps_per_second"] for r in grids]),
        (
            "identification CPU s / episode",
            [r["identification_seconds_per_episode"] for r in grids],
        ),
    )
    for ax, (label, values) in zip(axes, panels, strict=True):
        ax.loglog(states, values, marker="o")
        ax.set_xlabel("states")
        ax.set_title(label, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    for r in rows:
        if r["rooms"] == 0:
            axes[2].axhline(r["steps_per_second"], color="0.5", linestyle="--", linewidth=0.8)
    axes[2].text(0.02, 0.04, "dashed: four_rooms", transform=axes[2].transAxes, fontsize=8)
    figure.suptitle("sparse FinitePOMDP: grids of 9×9 rooms (SarsaLandmark+DDCF)", fontsize=11)
    return save(figure, out, "size_sweep")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-states", type=int, default=1_100_000, help="largest map measured")
    parser.add_argument("--episodes", type=int, default=20, help="learning episodes per size")
    parser.add_argument(
        "--max-steps", type=int, default=MAX_STEPS, help="episode length of every map"
    )
    parser.add_argument(
        "--out", type=Path, help="directory of the plot (default: a new temporary directory)"
    )
    parser.add_argument("--json", type=Path, help="also write the rows here")
    args = parser.parse_args(argv)
    out = args.out if args.out is not None else Path(tempfile.mkdtemp(prefix="size-sweep-"))
    sizes = [k for k in ROOMS if states_of(k) <= args.max_states]
    rows = [measure(0, args.episodes, args.max_steps)]
    for k in sizes:
        rows.append(measure(k, args.episodes, args.max_steps))
        print(f"measured {rows[-1]['name']}", file=sys.stderr, flush=True)
    rows.append(measure(0, args.episodes, args.max_steps))
    four_rooms = [r for r in rows if r["rooms"] == 0]
    baseline = sum(r["steps_per_second"] for r in four_rooms) / len(four_rooms)
    grids = [r for r in rows if r["rooms"] > 0]
    print_table([four_rooms[0], *grids, four_rooms[1]], baseline)
    for r in grids:
        if r["rooms"] == 100:
            met = (
                r["load_seconds"] <= TARGET_LOAD_SECONDS,
                r["peak_mib"] / 1024 <= TARGET_PEAK_GIB,
                r["steps_per_second"] / baseline >= TARGET_STEPS_RATIO,
            )
            word = ["met" if ok else "MISSED" for ok in met]
            print(
                f"1001x1001 targets: load ≤ {TARGET_LOAD_SECONDS:g} s {word[0]}"
                f", peak ≤ {TARGET_PEAK_GIB:g} GiB {word[1]}, steps/s ≥ "
                f"{TARGET_STEPS_RATIO:g} × four_rooms {word[2]}"
            )
    if grids:
        print("plot:", ", ".join(str(out / name) for name in plot(rows, out)))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
