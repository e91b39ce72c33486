"""Seeded mutation fuzzer for every input format landmark-rl reads (issue 14).

Seeds: the ``.POMDP`` corpus (``../shared/pomdp-corpus`` next to the clone; skipped when absent),
the project's own maps, specs, ``.POMDP`` exports of its domains and results manifests. Case
``i`` of seed ``S`` is always the same input: one seed file, mutated by a ``random.Random`` seeded
with ``(S, i)`` (bit flips, deleted or repeated spans, splices, and hostile tokens: 5000-digit
integers, ``nan``, ``1e308``, ``*`` wildcards, huge counts, deep JSON, ``# landmark-rl`` pragmas).

Each input goes to its reader (``parse_pomdp``, ``parse_map`` + ``build_grid_pomdp``,
``parse_spec``, ``read_manifest`` + ``iter_records``). The only acceptable failure is a
:class:`landmark_rl.errors.LandmarkRLError`.

The hostile-filesystem mode (kind ``disk``, about one case in ten) plants, in a fresh results
folder, a symbolic link (to a folder or file outside, to ``/dev/null``, ``/dev/zero``, a FIFO), a
FIFO or a copied or edited run file at a random place, then reads inputs through it and writes a
sweep's files (manifest, lock, run files, report-like files) around it. A byte written (or a file
removed) outside the results folder, a replaced FIFO or link to a device, or a damaged run file
the store still yields is a failure like an exception; a blocked read is a timeout.

Cases run in worker processes whose address space is capped by
``resource.setrlimit(RLIMIT_AS)`` (default 4 GiB): a case that needs more dies with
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
    from landmark_rl.domains.mapfile import build_grid_pomdp, parse_map
    from landmark_rl.io import format_pomdp

    corridor_map = "name: corridor\nrewards: goal=1 step=-0.1\nmap:\n########\n#S....G#\n########\n"
    seeds.append(
        ("pomdp", "corridor-export", format_pomdp(build_grid_pomdp(parse_map(corridor_map))))
    )
    small_map = "name: small\nrewards: goal=1 step=-0.1\nmap:\n#####\n#S.G#\n#####\n"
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
    seeds.append(("disk", "hostile-filesystem", ""))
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
    if kind == "disk":
        return kind, name, json.dumps(disk_attack(rng))
    others = [t for k, _, t in of_kind]
    return kind, name, mutate(text, rng, others)


# ----------------------------------------------------------------------------- hostile disk
#: Where a link or FIFO is planted, relative to the spec directory ``H``.
DISK_PLACES = [
    "H", "H/four_rooms", "H/four_rooms/sarsa_lambda", "H/figures", "H/.lock", "H/.writers",
    "H/manifest.json", "H/spec.toml", "H/four_rooms/sarsa_lambda/run_0000.npz", "H/report.md",
    "H/figures/f.png", "H/four_rooms/sarsa_lambda/run_0001.npz",
]  # fmt: skip
#: What a planted entry is.
DISK_PLANTS = ["link-outside-dir", "link-outside-file", "link-missing-outside", "link-devnull",
               "link-devzero", "link-fifo", "fifo", "none"]  # fmt: skip
#: What is done with the run files before the store reads them.
DISK_EDITS = ["none", "copy-run", "copy-algorithm", "edit-timing", "edit-meta", "flip-byte",
              "truncate", "drop-record-digest"]  # fmt: skip
#: Inputs read through a planted entry.
DISK_INPUTS = ["none", "pomdp", "map", "spec", "manifest"]


def disk_attack(rng: random.Random) -> dict:
    """One hostile-filesystem case: where to plant what, which run-file edit, which input."""
    return {
        "place": rng.choice(DISK_PLACES),
        "plant": rng.choice(DISK_PLANTS),
        "edit": rng.choice(DISK_EDITS),
        "input": rng.choice(DISK_INPUTS),
        "runs_written": rng.randint(0, 3),
    }


_DISK_SPEC = """
name = "disk"
root_seed = 1
runs = 3
domains = ["four_rooms"]
algorithms = ["sarsa_lambda", "sarsa_landmark"]
[episodes]
four_rooms = 5
"""


def _snapshot(directory: Path) -> dict[str, object]:
    out: dict[str, object] = {}
    for path in sorted(directory.rglob("*")):
        key = str(path.relative_to(directory))
        if path.is_symlink():
            out[key] = ("link", os.readlink(path))
        elif path.is_file():
            out[key] = path.read_bytes()
        else:
            out[key] = "dir" if path.is_dir() else "other"
    return out


class HostileDiskFailure(Exception):
    """A promise of the hostile-filesystem mode broke (a write outside, a trusted damaged run)."""


def _plant(path: Path, plant: str, outside: Path, fifo: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.is_dir() and not path.is_symlink():
        import shutil

        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()
    target = {
        "link-outside-dir": outside,
        "link-outside-file": outside / "victim",
        "link-missing-outside": outside / "created-by-link",
        "link-devnull": Path(os.devnull),
        "link-devzero": Path("/dev/zero"),
        "link-fifo": fifo,
    }.get(plant)
    if target is not None:
        path.symlink_to(target)
    elif plant == "fifo":
        os.mkfifo(path)


def _edit_runs(spec_dir: Path, edit: str) -> Path | None:
    """Damage one stored run file; returns the path the store must no longer trust."""
    import shutil

    import numpy as np

    runs = sorted(p for p in spec_dir.glob("four_rooms/sarsa_lambda/run_*.npz") if p.is_file())
    if not runs or edit == "none" or runs[0].is_symlink():
        return None
    source = runs[0]
    if edit == "copy-run":
        target = source.with_name("run_0002.npz")
        if target.exists() or target.is_symlink():
            return None
        shutil.copy(source, target)
        return target
    if edit == "copy-algorithm":
        target = spec_dir / "four_rooms" / "sarsa_landmark" / "run_0002.npz"
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(source, target)
        return target
    raw = source.read_bytes()
    if edit == "flip-byte":
        at = len(raw) // 2
        source.write_bytes(raw[:at] + bytes([raw[at] ^ 0xFF]) + raw[at + 1 :])
        # A flip in a zip header field numpy never reads (a time stamp) leaves the contents
        # as they were: then the file is not damaged, and trusting it is right.
        return source if _contents(source) != _contents_of(raw) else None
    if edit == "truncate":
        source.write_bytes(raw[: len(raw) // 2])
        return source
    with np.load(source) as npz:
        contents = {key: npz[key] for key in npz.files}
    if edit == "edit-timing":
        contents["timing__wall_seconds"] = np.asarray(12345.0)
    elif edit == "edit-meta":
        meta = json.loads(str(contents["meta_json"]))
        meta["root_seed"] = 999
        contents["meta_json"] = np.asarray(json.dumps(meta, sort_keys=True))
    elif edit == "drop-record-digest":  # an older store: still trusted (with a warning)
        contents.pop("record_digest", None)
        source.write_bytes(b"")
        with open(source, "wb") as handle:
            np.savez_compressed(handle, **contents)
        return None
    with open(source, "wb") as handle:
        np.savez_compressed(handle, **contents)
    return source


def _contents_of(raw: bytes) -> object:
    import io

    import numpy as np

    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as npz:
            return {key: npz[key].tobytes() for key in npz.files}
    except Exception as error:
        return type(error).__name__


def _contents(path: Path) -> object:
    return _contents_of(path.read_bytes())


def run_disk_case(attack: dict, workdir: Path) -> str:
    """:func:`_run_disk_case` with the store's warnings (one per skipped file) silenced."""
    import contextlib
    import io

    with contextlib.redirect_stderr(io.StringIO()):
        return _run_disk_case(attack, workdir)


def _run_disk_case(attack: dict, workdir: Path) -> str:
    """One hostile-filesystem case (see the module docstring): ``"ok"``, ``"package"`` or raise."""
    import shutil

    import numpy as np

    from landmark_rl import files
    from landmark_rl.errors import LandmarkRLError
    from landmark_rl.experiments.spec import parse_spec
    from landmark_rl.experiments.store import RunAddress, RunRecord, RunStore, iter_records

    case = workdir / "disk"
    if case.exists():
        shutil.rmtree(case)
    case.mkdir(parents=True)
    outside = case / "outside"
    outside.mkdir()
    (outside / "victim").write_text("keep\n")
    (outside / ".old.tmp").write_text("not a temporary of ours\n")
    (outside / "run_0000.npz").write_text("not a run file of this folder\n")
    fifo = case / "pipe"
    os.mkfifo(fifo)
    spec = parse_spec(_DISK_SPEC, source="disk.toml")
    results = case / "out"
    spec_dir = results / spec.spec_hash
    place = results / attack["place"].replace("H", spec.spec_hash, 1)
    store = RunStore(results, spec)
    before = _snapshot(outside)
    outcome = "ok"
    damaged: Path | None = None
    try:
        with files.directory_lock(spec_dir, root=results):  # a clean store first
            store.prepare()
            for r in range(attack["runs_written"]):
                rng = np.random.default_rng(r)
                record = RunRecord(
                    data={"steps": rng.integers(1, 9, 5), "returns": rng.random(5)},
                    timing={"wall_seconds": 1.0},
                )
                store.write(RunAddress(spec.spec_hash, "four_rooms", "sarsa_lambda", r), record)
        damaged = _edit_runs(spec_dir, attack["edit"])
        if attack["plant"] != "none":
            _plant(place, attack["plant"], outside, fifo)
        try:
            _disk_input(attack["input"], place)
        except LandmarkRLError:
            outcome = "package"
        try:
            trusted = {path for path in _trusted_paths(spec_dir, iter_records)}
            if damaged is not None and damaged in trusted:
                raise HostileDiskFailure(f"damaged run file {damaged.name} trusted")
        except LandmarkRLError:
            outcome = "package"
        with files.directory_lock(spec_dir, root=results):
            store.prepare()
            todo = store.missing()
            with files.writer_lock(store.root):
                for address in todo:
                    store.write(
                        address, RunRecord(data={"steps": np.ones(5), "returns": np.ones(5)})
                    )
            files.write_text_atomically(spec_dir / "report.md", "report\n")
            files.write_text_atomically(spec_dir / "figures" / "f.png", "png\n")
            files.remove_temporaries(spec_dir / "figures")
            store.remove_stale_temporaries()
    except LandmarkRLError:
        outcome = "package"
    except OSError as error:
        # Any OS error here is a planted entry the project did not word: count it as found.
        raise HostileDiskFailure(f"unworded OSError: {error}") from None
    after = _snapshot(outside)
    if after != before:
        changed = sorted(
            set(after) ^ set(before) | {k for k in after if after.get(k) != before.get(k)}
        )
        raise HostileDiskFailure(f"outside changed: {changed[:3]}")
    if not fifo.is_fifo():
        raise HostileDiskFailure("the FIFO was replaced")
    for device in ("/dev/null", "/dev/zero"):
        if not Path(device).is_char_device():
            raise HostileDiskFailure(f"{device} is no longer a device")
    return outcome


def _trusted_paths(spec_dir: Path, iter_records) -> list[Path]:
    return [spec_dir / a.relative_path() for a, _ in iter_records(spec_dir)]


def _disk_input(kind: str, place: Path) -> None:
    """Read a planted entry as an input of ``kind`` (a link or FIFO must give one error line)."""
    if kind == "none" or not (place.exists() or place.is_symlink()):
        return
    if kind == "pomdp":
        from landmark_rl.io import read_pomdp

        read_pomdp(place)
    elif kind == "map":
        from landmark_rl.domains import load_map

        load_map(place)
    elif kind == "spec":
        from landmark_rl.experiments.spec import load_spec

        load_spec(place)
    elif kind == "manifest":
        from landmark_rl.experiments.store import read_manifest

        read_manifest(place if place.is_dir() else place.parent)


# ----------------------------------------------------------------------------- targets
def run_case(kind: str, text: str, workdir: Path) -> str:
    """Feed one input to its reader: ``"ok"``, ``"package"`` (a LandmarkRLError) or raise."""
    from landmark_rl.errors import LandmarkRLError

    try:
        if kind == "disk":
            return run_disk_case(json.loads(text), workdir)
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
    broken = sum(1 for r in results.values() if r["outcome"] == "HostileDiskFailure")
    print(f"{'hostile disk: writes outside, trusted damage':<44}{broken:>6}")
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
