"""Seeded mutation fuzzer for every input format landmark-rl reads (issue 14).

Seeds: the ``.POMDP`` corpus (``../shared/pomdp-corpus`` next to the clone; skipped when absent),
the project's own maps, specs, ``.POMDP`` exports of its domains and results manifests. Case
``i`` of seed ``S`` is always the same input: one seed file, mutated by a ``random.Random`` seeded
with ``(S, i)`` (bit flips, deleted or repeated spans, splices, and hostile tokens: 5000-digit
integers, ``nan``, ``1e308``, ``*`` wildcards, huge counts, deep JSON, ``# landmark-rl`` pragmas).

Each input goes to its reader (``parse_pomdp``, ``parse_map`` + ``build_grid_pomdp``,
``parse_spec``, ``read_manifest`` + ``iter_records``). The only acceptable failure is a
:class:`landmark_rl.errors.LandmarkRLError`. Cases run in worker processes whose address space is
capped by ``resource.setrlimit(RLIMIT_AS)`` (default 4 GiB): a case that needs more dies with
``MemoryError`` and is counted as over the cap; a case running longer than the time limit
(default 10 s) is killed and counted as a timeout.

Usage::

    .venv/bin/python tools/fuzz.py [--cases 10000] [--seed 0] [--workers 1] [--timeout 10]
    make fuzz

Prints a table (cases by format, exceptions by kind, timeouts, over-cap cases) and exits 1 when
anything other than the package's errors happened. :func:`run_case` is imported by the test
suite's fast slice (``tests/test_hardening_fuzz.py``).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import select
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT.parent / "shared" / "pomdp-corpus"
GIB = 2**30

#: Hostile fragments inserted by the mutator.
TOKENS = [
    "9" * 5001, "99999999999999999999", "16384", "65536", "100000", "-1", "0", "1", "-0",
    "nan", "inf", "-inf", "1e308", "-1e308", "1e-320", ".5", "5.", "+", "-", "*", ":", "#", "[",
    "]", "{", "}", '"', "\\", "\x00", "\xff", "é", "\u202e", "\r", "\t", "\n", "uniform",
    "identity", "reset", "start:", "include:", "exclude:", "T:", "O:", "R:", "states:", "actions:",
    "observations:", "discount:", "values:", "cost", "reward", "# landmark-rl card: ",
    "# landmark-rl places: ", "# landmark-rl layout-cells: ", "# landmark-rl layout-positions: ",
    "# landmark-rl layout-phase: ", "# landmark-rl state-names: ", "# landmark-rl reward-axes: ",
    "# landmark-rl name: ../x", "# landmark-rl terminal: ", "# landmark-rl goal: ",
    "# landmark-rl designer-landmarks: ", "[" * 5000, '"ab"', "[1, 2]", '["a", 5]', "null",
    "states: 16384\n", "observations: 1000\n", "actions: 20000\n", "T: * : * : * 0.5\n",
    "R: * : * : * : 0 1\n", "O: * : * : * 1\n", "map:\n", "name: ../../x\n",
    "rewards: goal=1e308 step=-1e308\n",
    "start: nowhere\n", "discount: 2\n", "#" * 200, "." * 200, "G", "D", "S", "L",
    'name = "../victim"\n', "runs = 1000000000000\n", "root_seed = -1\n", 'domains = ["x"]\n',
    "[learning]\n", "alpha = nan\n", "[episodes]\n", "zigzag = 0\n", '"spec_hash": "../x"',
    '"spec_hash": 5', '"results_schema": 3', '"domain": "../../evil"',
]  # fmt: skip
NUMBER_TOKENS = list(TOKENS[:16])
LINE_TOKENS = [t for t in TOKENS if t.startswith("# landmark-rl") or t.endswith(":")]


# ----------------------------------------------------------------------------- seeds
def seed_files() -> list[tuple[str, str, str]]:
    """(kind, name, text) of every seed input: corpus, maps, specs, exports, manifests."""
    seeds: list[tuple[str, str, str]] = []
    if CORPUS.is_dir():
        for path in sorted(CORPUS.iterdir()):
            if path.suffix.lower() == ".pomdp" and path.stat().st_size <= 64 * 1024:
                seeds.append(("pomdp", path.name, path.read_text(errors="replace")))
    maps = ROOT / "src" / "landmark_rl" / "domains" / "maps"
    for path in sorted(maps.glob("*.map")):
        seeds.append(("map", path.name, path.read_text()))
    specs = ROOT / "src" / "landmark_rl" / "experiments_specs"
    for path in sorted(specs.glob("*.toml")):
        seeds.append(("spec", path.name, path.read_text()))
    from landmark_rl.io import format_pomdp
    from landmark_rl.model import corridor

    seeds.append(("pomdp", "corridor-export", format_pomdp(corridor(6))))
    small_map = "name: small\nrewards: goal=1 step=-0.1\nmap:\n#####\n#S.G#\n#####\n"
    from landmark_rl.domains.mapfile import build_grid_pomdp, parse_map

    seeds.append(
        ("pomdp", "small-map-export", format_pomdp(build_grid_pomdp(parse_map(small_map))))
    )
    seeds.append(("map", "small.map", small_map))
    manifest = {
        "spec_hash": "8ffc7b4ff1a1",
        "results_schema": 3,
        "name": "tiny",
        "spec": {"root_seed": 1, "runs": 1, "domains": ["zigzag"], "algorithms": ["sarsa_lambda"]},
    }
    seeds.append(("manifest", "manifest.json", json.dumps(manifest, indent=2)))
    return seeds


# ----------------------------------------------------------------------------- mutation
def mutate(text: str, rng: random.Random, others: list[str]) -> str:
    """One to eight random edits of ``text`` (the result is bounded to ~1 MB)."""
    for _ in range(rng.randint(1, 8)):
        n = len(text)
        op = rng.randrange(9)
        at = rng.randint(0, n)
        if op == 0 and n:  # flip a character
            text = text[:at] + chr(rng.randrange(0, 0x250)) + text[at + 1 :]
        elif op == 1 and n:  # delete a span
            text = text[:at] + text[at + rng.randint(1, 64) :]
        elif op == 2:  # insert a hostile token
            text = text[:at] + rng.choice(TOKENS) + text[at:]
        elif op == 3 and n:  # repeat a span
            span = text[at : at + rng.randint(1, 80)]
            text = text[:at] + span * rng.randint(2, 200) + text[at:]
        elif op == 4:  # replace a number with a hostile one
            digits = [i for i in range(n) if text[i].isdigit()]
            if digits:
                i = rng.choice(digits)
                j = i
                while j < n and (text[j].isdigit() or text[j] in ".e-"):
                    j += 1
                text = text[:i] + rng.choice(NUMBER_TOKENS) + text[j:]
        elif op == 5:  # truncate
            text = text[:at]
        elif op == 6 and others:  # splice another seed in
            other = rng.choice(others)
            k = rng.randint(0, len(other))
            text = text[:at] + other[k : k + rng.randint(1, 400)] + text[at:]
        elif op == 7:  # duplicate a whole line
            lines = text.split("\n")
            if lines:
                k = rng.randrange(len(lines))
                lines[k:k] = [lines[k]] * rng.randint(1, 50)
                text = "\n".join(lines)
        else:  # a pragma or statement line with a hostile value
            text = (
                text[:at] + "\n" + rng.choice(LINE_TOKENS) + rng.choice(TOKENS) + "\n" + text[at:]
            )
        text = text[: 2**20]
    return text


def make_case(seed: int, i: int, seeds: list[tuple[str, str, str]]) -> tuple[str, str, str]:
    """(kind, seed name, text) of case ``i`` of ``seed`` (deterministic)."""
    rng = random.Random(f"{seed}:{i}")
    kinds = sorted({k for k, _, _ in seeds})
    # .POMDP files (the richest grammar) get half the cases; maps, specs, manifests the rest
    wanted = "pomdp" if rng.random() < 0.5 else rng.choice(kinds)
    of_kind = [s for s in seeds if s[0] == wanted]
    kind, name, text = of_kind[rng.randrange(len(of_kind))]
    others = [t for k, _, t in of_kind]
    return kind, name, mutate(text, rng, others)


# ----------------------------------------------------------------------------- targets
def run_case(kind: str, text: str, workdir: Path) -> str:
    """Feed one input to its reader: ``"ok"``, ``"package"`` (a LandmarkRLError) or raise."""
    from landmark_rl.errors import LandmarkRLError

    try:
        if kind == "pomdp":
            from landmark_rl.io import parse_pomdp

            parse_pomdp(text, source="fuzz.POMDP")
        elif kind == "map":
            from landmark_rl.domains.mapfile import build_grid_pomdp, parse_map

            build_grid_pomdp(parse_map(text, source="fuzz.map"))
        elif kind == "spec":
            from landmark_rl.experiments.spec import parse_spec

            parse_spec(text, source="fuzz.toml")
        elif kind == "manifest":
            from landmark_rl.experiments.store import iter_records, read_manifest

            spec_dir = workdir / "results" / "abc"
            spec_dir.mkdir(parents=True, exist_ok=True)
            (spec_dir / "manifest.json").write_bytes(text.encode("utf-8", "surrogatepass"))
            read_manifest(spec_dir)
            list(iter_records(spec_dir))
        else:
            raise ValueError(f"unknown kind {kind}")
    except LandmarkRLError:
        return "package"
    return "ok"


# ----------------------------------------------------------------------------- worker
def _limit_memory(cap_bytes: int) -> None:
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (cap_bytes, cap_bytes))


def worker(seed: int, start: int, stop: int) -> None:
    """Run cases ``start..stop-1``, one JSON line per case (``begin`` first, then the result)."""
    seeds = seed_files()
    workdir = Path(tempfile.mkdtemp(prefix="landmark-rl-fuzz-"))
    for i in range(start, stop):
        kind, name, text = make_case(seed, i, seeds)
        print(json.dumps({"i": i, "begin": True}), flush=True)
        began = time.perf_counter()
        try:
            outcome = run_case(kind, text, workdir)
        except MemoryError:
            outcome = "MemoryError"
        except BaseException as error:  # what the fuzzer looks for
            outcome = type(error).__name__
            detail = str(error).splitlines()[0][:200] if str(error) else ""
            print(json.dumps({"i": i, "detail": detail}), flush=True)
        seconds = time.perf_counter() - began
        record = {"i": i, "kind": kind, "seed": name, "outcome": outcome, "seconds": seconds}
        print(json.dumps(record), flush=True)


def _spawn(seed: int, start: int, stop: int, cap: int) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), OMP_NUM_THREADS="1")
    return subprocess.Popen(
        [sys.executable, __file__, "--worker", "--seed", str(seed), "--start", str(start),
         "--stop", str(stop)],
        stdout=subprocess.PIPE,
        env=env,
        text=True,
        preexec_fn=lambda: _limit_memory(cap),
    )  # fmt: skip


def fuzz(cases: int, seed: int, timeout: float, cap: int) -> dict:
    """Run ``cases`` cases in capped workers; returns the tallies."""
    results: dict[int, dict] = {}
    details: dict[int, str] = {}
    start = 0
    while start < cases:
        process = _spawn(seed, start, cases, cap)
        current, began = None, time.monotonic()
        while True:
            wait = timeout + 5.0 if current is not None else 120.0  # startup imports
            ready, _, _ = select.select(
                [process.stdout], [], [], max(0.0, wait - (time.monotonic() - began))
            )
            if not ready:  # a hang (or a very slow case): kill it, count it, go on after it
                process.kill()
                process.wait()
                if current is None:
                    raise SystemExit("fuzz worker did not start")
                results[current] = {"outcome": "timeout", "seconds": timeout, "kind": "?"}
                start = current + 1
                break
            line = process.stdout.readline()
            if not line:  # the worker died (a signal, or the kernel's OOM killer)
                process.wait()
                if current is not None:
                    results[current] = {
                        "outcome": f"died ({process.returncode})",
                        "seconds": 0.0,
                        "kind": "?",
                    }
                    start = current + 1
                else:
                    start = cases
                break
            record = json.loads(line)
            if record.get("begin"):
                current, began = record["i"], time.monotonic()
            elif "detail" in record:
                details[record["i"]] = record["detail"]
            else:
                results[record["i"]] = record
                current, began = None, time.monotonic()
                if record["i"] == cases - 1:
                    start = cases
        if process.poll() is None:
            process.wait()
    return {"results": results, "details": details}


def report(tallies: dict, cases: int, timeout: float, cap: int, seed: int) -> int:
    results, details = tallies["results"], tallies["details"]
    by_kind = Counter(r.get("kind", "?") for r in results.values())
    outcomes = Counter(r["outcome"] for r in results.values())
    slow = [i for i, r in results.items() if r["seconds"] > timeout or r["outcome"] == "timeout"]
    over = [i for i, r in results.items() if r["outcome"] == "MemoryError"]
    bad = {i: r for i, r in results.items() if r["outcome"] not in ("ok", "package")}
    print(f"landmark-rl fuzz: {len(results)} of {cases} cases, seed {seed}")
    print(f"{'format':<12}{'cases':>8}")
    for kind, count in sorted(by_kind.items()):
        print(f"{kind:<12}{count:>8}")
    print()
    print(f"{'outcome':<36}{'cases':>8}")
    for outcome, count in sorted(outcomes.items(), key=lambda kv: (-kv[1], kv[0])):
        label = {"ok": "accepted", "package": "LandmarkRLError (clean error)"}.get(outcome, outcome)
        print(f"{label:<36}{count:>8}")
    print()
    print(f"{'exceptions other than the package errors':<44}{len(bad) - len(over) - len(slow):>6}")
    print(f"{f'cases over {timeout:g} s':<44}{len(slow):>6}")
    print(f"{f'cases over the {cap / GIB:g} GiB address-space cap':<44}{len(over):>6}")
    slowest = max(results, key=lambda i: results[i]["seconds"], default=None)
    if slowest is not None:
        r = results[slowest]
        print(f"{'slowest case (s)':<44}{r['seconds']:>6.2f}  (case {slowest}, {r.get('seed')})")
    for i in sorted(bad)[:20]:
        r = bad[i]
        print(
            f"  case {i}: {r['outcome']} ({r.get('kind')}, {r.get('seed')}): {details.get(i, '')}"
        )
    return 1 if bad or len(results) < cases else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds per case")
    parser.add_argument("--cap-gib", type=float, default=4.0, help="address-space cap per worker")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--start", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--stop", type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        worker(args.seed, args.start, args.stop)
        return 0
    cap = int(args.cap_gib * GIB)
    began = time.perf_counter()
    tallies = fuzz(args.cases, args.seed, args.timeout, cap)
    status = report(tallies, args.cases, args.timeout, cap, args.seed)
    print(f"{'wall time (s)':<44}{time.perf_counter() - began:>6.0f}")
    return status


if __name__ == "__main__":
    sys.exit(main())
