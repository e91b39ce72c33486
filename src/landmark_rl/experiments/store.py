"""The result store: one ``.npz`` file per run, written atomically, checked when read.

Layout (see docs/results-schema.md)::

    <results>/<spec_hash>/spec.toml            the spec, as given
    <results>/<spec_hash>/manifest.json        spec hash, schema version, normalised spec
    <results>/<spec_hash>/truth.json           each domain's ground truth and fingerprint
    <results>/<spec_hash>/<domain>/<algorithm>/run_0000.npz
    <results>/<spec_hash>/layouts/<layout>/<algorithm>/run_0000.npz   the [layouts] sweep

Each run file keeps the deterministic result arrays (``steps``, ``returns``, ...) apart from the
timings and metadata; ``data_digest`` is a SHA-256 over the deterministic arrays (name, dtype,
shape, bytes), so two runs can be compared byte for byte through it, and a damaged file is
recognised (it fails to load, lacks a key or its arrays no longer match the digest) and redone.
``record_digest`` is a second SHA-256, over the data digest, the timings and the metadata
together, so an edited timing or metadata field is recognised too; and a run is used only at
the path its metadata names (spec hash, domain, algorithm, run index), so a file copied to
another run or algorithm is refused. Both digests check integrity, not authorship: they are not
signatures. A run file written before the record digest is read with one warning per spec
directory (its timings and metadata are not verified).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import platform
import re
import sys
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from importlib.metadata import version
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from landmark_rl.continuous.target import is_domain_name as is_continuous_domain
from landmark_rl.domains import load_domain
from landmark_rl.domains.layout_pools import is_layout_name
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import RESULTS_SCHEMA_VERSION, ExperimentSpec, domain_fingerprint
from landmark_rl.files import (
    atomic_open,
    check_writing_allowed,
    file_kind,
    is_safe_name,
    read_input_bytes,
    remove_temporaries,
    write_text_atomically,
)
from landmark_rl.model import DomainTruth, FinitePOMDP, ModelError

MANIFEST = "manifest.json"
#: Each domain's ground truth (:class:`~landmark_rl.model.DomainTruth`) and fingerprint, written
#: when the sweep is prepared: what the report reads instead of rebuilding the domains.
TRUTH = "truth.json"
#: Version of the layout of truth.json.
TRUTH_FILE_SCHEMA = 1
#: Subdirectory of a spec directory holding the runs of the [layouts] sweep.
LAYOUTS_DIR = "layouts"
STORED_TOML = "spec.toml"

#: Arrays every run file holds in its deterministic part.
REQUIRED_DATA = ("steps", "returns")
#: Timing fields (seconds); never part of the digest.
TIMING_FIELDS = ("wall_seconds", "learning_cpu_seconds", "identification_cpu_seconds")
_TIMING_PREFIX = "timing__"
_META_KEY = "meta_json"
_DIGEST_KEY = "data_digest"
_RECORD_DIGEST_KEY = "record_digest"
#: Caps on the bytes read from a run file and a manifest (far above what the project writes).
MAX_RUN_BYTES = 256 * 2**20
MAX_MANIFEST_BYTES = 16 * 2**20
_RUN_NAME_RE = re.compile(r"run_([0-9]{4,9})\.npz")
#: Spec directories already warned about run files without a record digest (one line each).
_WARNED_LEGACY: set[str] = set()


class CorruptRunError(LandmarkRLError):
    """A stored run file cannot be trusted (unreadable, incomplete, or its digest differs)."""


class RunAddress(NamedTuple):
    """Where a run lives: the spec it belongs to, its cell and its index in that cell."""

    spec_hash: str
    domain: str
    algorithm: str
    run: int

    def relative_path(self) -> Path:
        # Runs on a pool layout live one level down, apart from the runs every table reads.
        parent = Path(LAYOUTS_DIR) if is_layout_name(self.domain) else Path()
        return parent / self.domain / self.algorithm / f"run_{self.run:04d}.npz"

    def label(self) -> str:
        return f"{self.domain}/{self.algorithm}/run {self.run}"


@dataclass
class RunRecord:
    """One run's results as stored.

    Attributes:
        data: deterministic arrays (digest covers exactly these).
        timing: seconds spent (wall, learning CPU, identification CPU); vary between machines.
        meta: address, seed, library versions, host...; plain JSON data.
    """

    data: dict[str, np.ndarray]
    timing: dict[str, float] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    #: False for a file written before the record digest (timings and meta unverified).
    record_verified: bool = True

    @property
    def digest(self) -> str:
        return data_digest(self.data)


def data_digest(data: Mapping[str, np.ndarray]) -> str:
    """SHA-256 hex digest over arrays in key order: name, dtype, shape and C-order bytes."""
    h = hashlib.sha256()
    for key in sorted(data):
        arr = np.ascontiguousarray(data[key])
        h.update(key.encode())
        h.update(b"\0")
        h.update(arr.dtype.str.encode())
        h.update(repr(arr.shape).encode())
        h.update(arr.tobytes())
    return h.hexdigest()


def record_digest(data_digest_hex: str, timing: Mapping[str, float], meta_json: str) -> str:
    """SHA-256 hex digest binding the data digest, the timings and the metadata JSON together."""
    h = hashlib.sha256()
    h.update(data_digest_hex.encode())
    h.update(b"\0")
    h.update(json.dumps({k: float(v) for k, v in timing.items()}, sort_keys=True).encode())
    h.update(b"\0")
    h.update(meta_json.encode())
    return h.hexdigest()


def library_versions() -> dict[str, str]:
    """Versions of the libraries that can change results, for the run's metadata."""
    versions = {"python": platform.python_version()}
    for name in ("numpy", "numba", "scipy", "landmark_rl"):
        module = sys.modules.get(name)
        if module is None:
            try:
                module = __import__(name)
            except ImportError:
                continue
        versions[name] = str(getattr(module, "__version__", "unknown"))
    if versions.get("landmark_rl") == "unknown":
        try:
            versions["landmark_rl"] = version("landmark-rl")
        except Exception:
            pass
    return versions


# ----------------------------------------------------------------------------- files


def write_run(path: Path, record: RunRecord) -> None:
    """Write a run file atomically: temp file in its directory, fsync, os.replace, fsync dir."""
    arrays: dict[str, Any] = {}  # np.savez_compressed's stub types **kwds as its own flag
    for key, value in record.data.items():
        if key in (_META_KEY, _DIGEST_KEY, _RECORD_DIGEST_KEY) or key.startswith(_TIMING_PREFIX):
            raise ValueError(f"reserved result key {key!r}")
        arrays[key] = np.asarray(value)
    for key, seconds in record.timing.items():
        arrays[_TIMING_PREFIX + key] = np.asarray(float(seconds))
    meta_json = json.dumps(record.meta, sort_keys=True)
    digest = data_digest(record.data)
    arrays[_META_KEY] = np.asarray(meta_json)
    arrays[_DIGEST_KEY] = np.asarray(digest)
    arrays[_RECORD_DIGEST_KEY] = np.asarray(record_digest(digest, record.timing, meta_json))
    with atomic_open(path, "wb", durable=True) as handle:
        np.savez_compressed(handle, **arrays)


def read_run(path: Path) -> RunRecord:
    """Load and verify a run file; raises :class:`CorruptRunError` when it cannot be trusted."""
    try:
        raw = read_input_bytes(path, MAX_RUN_BYTES, "a run file")
        if not raw.startswith((b"PK\x03\x04", b"PK\x05\x06")):
            # numpy takes bytes that are neither a zip nor a .npy file for a pickle and says
            # "pickled data", which misleads about a text or foreign file.
            raise CorruptRunError(f"{path}: unreadable run file (not a zip archive)")
        with np.load(io.BytesIO(raw), allow_pickle=False) as npz:
            contents = {key: npz[key] for key in npz.files}
    except CorruptRunError:
        raise
    except Exception as error:
        raise CorruptRunError(
            f"{path}: unreadable run file ({type(error).__name__}: {error})"
        ) from None
    if _META_KEY not in contents or _DIGEST_KEY not in contents:
        raise CorruptRunError(f"{path}: run file lacks its metadata or digest")
    meta_json = str(contents.pop(_META_KEY))
    try:
        meta = json.loads(meta_json)
    except (json.JSONDecodeError, RecursionError):
        raise CorruptRunError(f"{path}: run metadata is not valid JSON") from None
    stored_digest = str(contents.pop(_DIGEST_KEY))
    stored_record_digest = contents.pop(_RECORD_DIGEST_KEY, None)
    try:
        timing = {
            key.removeprefix(_TIMING_PREFIX): float(value)
            for key, value in contents.items()
            if key.startswith(_TIMING_PREFIX)
        }
    except (TypeError, ValueError):
        raise CorruptRunError(f"{path}: a timing is not one number") from None
    data = {key: value for key, value in contents.items() if not key.startswith(_TIMING_PREFIX)}
    missing = [key for key in REQUIRED_DATA if key not in data]
    if missing:
        raise CorruptRunError(f"{path}: run file lacks {', '.join(missing)}")
    digest = data_digest(data)
    if digest != stored_digest:
        raise CorruptRunError(f"{path}: data digest does not match the stored arrays")
    if stored_record_digest is not None and str(stored_record_digest) != record_digest(
        digest, timing, meta_json
    ):
        raise CorruptRunError(
            f"{path}: record digest does not match its timings and metadata (edited?)"
        )
    return RunRecord(
        data=data, timing=timing, meta=meta, record_verified=stored_record_digest is not None
    )


def path_problem(path: Path, spec_dir: Path, meta: Any) -> str | None:
    """Why a run file's metadata does not match where it lies (``<domain>/<algorithm>/run_N``,
    ``layouts/<layout>/<algorithm>/run_N`` for a pool layout)."""
    match = _RUN_NAME_RE.fullmatch(path.name)
    relative = path.relative_to(spec_dir).parts
    layout = is_layout_name(meta.get("domain"))
    if layout != (relative[:1] == (LAYOUTS_DIR,)):
        return f"a pool layout's run lies under {LAYOUTS_DIR}/, no other run does"
    if layout:
        relative = relative[1:]
    if match is None or len(relative) != 3:
        return "not at <domain>/<algorithm>/run_NNNN.npz"
    where = {"domain": relative[0], "algorithm": relative[1], "run": int(match.group(1))}
    for key, value in where.items():
        if meta.get(key) != value:
            return (
                f"its metadata says {key} {meta.get(key)!r} but it lies at {key} {value!r} "
                "(copied or moved?)"
            )
    return None


# ----------------------------------------------------------------------------- the store


class RunStore:
    """The results of one spec under ``<results>/<spec_hash>/``.

    Args:
        results_dir: the results root (several specs can share it, one subdirectory each).
        spec: the spec whose runs this store holds.
    """

    def __init__(self, results_dir: str | Path, spec: ExperimentSpec):
        if not isinstance(spec, ExperimentSpec):
            raise LandmarkRLError(
                f"RunStore: spec must be an ExperimentSpec (load_spec(path), "
                f"load_packaged_spec(name)), got {type(spec).__name__}"
            )
        self.results_dir = Path(results_dir)
        self.spec = spec
        self.spec_hash = spec.spec_hash
        self.root = self.results_dir / self.spec_hash

    # ---------------------------------------------------------------- setup
    def prepare(self) -> None:
        """Create the directory with its spec copy and manifest, or check the existing one.

        A directory whose manifest names another spec hash or schema version is refused rather
        than mixed into.
        """
        self.root.mkdir(parents=True, exist_ok=True)
        manifest_path = self.root / MANIFEST
        manifest = {
            "spec_hash": self.spec_hash,
            "results_schema": RESULTS_SCHEMA_VERSION,
            "name": self.spec.name,
            "spec": self.spec.normalised(),
        }
        if self.spec.targets:  # where the file targets were read (the report builds them again)
            manifest["targets"] = dict(sorted(self.spec.targets.items()))
        if manifest_path.exists():
            existing = read_manifest(self.root)
            if (
                existing.get("spec_hash") != self.spec_hash
                or existing.get("results_schema") != RESULTS_SCHEMA_VERSION
            ):
                raise LandmarkRLError(
                    f"{manifest_path}: holds results of spec {existing.get('spec_hash')} "
                    f"(schema {existing.get('results_schema')}), not {self.spec_hash} "
                    f"(schema {RESULTS_SCHEMA_VERSION}); use another --out directory"
                )
        else:
            write_text_atomically(
                manifest_path, json.dumps(manifest, indent=2, sort_keys=True) + "\n"
            )
        if not (self.root / STORED_TOML).exists():
            write_text_atomically(self.root / STORED_TOML, self.spec.to_toml())
        self.store_truth()
        self.remove_stale_temporaries()

    def store_truth(self) -> None:
        """Write truth.json, or check the stored one against the domains as built now.

        A store made before truth.json existed gets it here, at its first resume: the spec hash
        folds in every domain's fingerprint, so the domains built now are the ones its runs used.
        """
        path = self.root / TRUTH
        current = sweep_truth(self.spec)
        if not path.exists():
            write_text_atomically(path, json.dumps(current, indent=2, sort_keys=True) + "\n")
            return
        stored = stored_fingerprints(self.root)
        for domain, digest in current["fingerprints"].items():
            if stored.get(domain) != digest:
                raise LandmarkRLError(domain_changed(path, domain, stored.get(domain), digest))

    def remove_stale_temporaries(self) -> int:
        """Delete temp files left by killed writers (a finished write never leaves one).

        Only when no live writer holds the directory's writers lock (:func:`writer_lock`), so a
        file another process is still writing is never touched.
        """
        removed = remove_temporaries(self.root, "*/*/.run_*.tmp")
        return removed + remove_temporaries(self.root, f"{LAYOUTS_DIR}/*/*/.run_*.tmp")

    # ---------------------------------------------------------------- runs
    def addresses(self) -> list[RunAddress]:
        """Every run of the spec, in the spec's order."""
        return [
            RunAddress(self.spec_hash, d, a, r)
            for d, a, runs in self.spec.run_cells()
            for r in range(runs)
        ]

    def path(self, address: RunAddress) -> Path:
        return self.root / address.relative_path()

    def write(self, address: RunAddress, record: RunRecord) -> Path:
        """Store a run's record (its metadata gets the address and the spec hash)."""
        if address.spec_hash != self.spec_hash:
            raise ValueError(f"address {address} belongs to another spec")
        record.meta.update(
            {
                "results_schema": RESULTS_SCHEMA_VERSION,
                "spec_hash": address.spec_hash,
                "domain": address.domain,
                "algorithm": address.algorithm,
                "run": address.run,
            }
        )
        path = self.path(address)
        check_writing_allowed(self.root)
        write_run(path, record)
        return path

    def read(self, address: RunAddress) -> RunRecord:
        """Load a run, checking that it is intact and belongs to this address."""
        path = self.path(address)
        if any(p.is_symlink() for p in (path, path.parent, path.parent.parent)):
            raise CorruptRunError(f"{path}: a link inside the results folder, not a run file")
        record = read_run(path)
        expected = {
            "spec_hash": address.spec_hash,
            "domain": address.domain,
            "algorithm": address.algorithm,
            "run": address.run,
            "results_schema": RESULTS_SCHEMA_VERSION,
        }
        if not isinstance(record.meta, dict):
            raise CorruptRunError(f"{path}: run metadata is not a JSON object")
        for key, value in expected.items():
            if record.meta.get(key) != value:
                raise CorruptRunError(
                    f"{path}: {key} is {record.meta.get(key)!r}, expected {value!r}"
                )
        return record

    def is_complete(self, address: RunAddress) -> bool:
        """True when the run's file exists and verifies."""
        try:
            self.read(address)
        except CorruptRunError:
            return False
        return True

    def missing(self, addresses: Iterable[RunAddress] | None = None) -> list[RunAddress]:
        """The runs still to do; damaged files are moved aside (``*.corrupt``) and redone."""
        todo = []
        for address in self.addresses() if addresses is None else addresses:
            path = self.path(address)
            if not path.exists():
                todo.append(address)
                continue
            try:
                self.read(address)
            except CorruptRunError as error:
                print(f"warning: {error}; the run will be redone", file=sys.stderr)
                if not (path.parent.is_symlink() or path.parent.parent.is_symlink()):
                    # Moved aside inside the results folder only: never rename through a link.
                    os.replace(path, path.with_suffix(".npz.corrupt"))
                todo.append(address)
        return todo


def read_manifest(spec_dir: Path) -> dict[str, Any]:
    """The manifest of a spec directory; LandmarkRLError when it is missing or malformed."""
    path = Path(spec_dir) / MANIFEST
    try:
        manifest = json.loads(read_input_bytes(path, MAX_MANIFEST_BYTES, "a manifest"))
    except FileNotFoundError:
        raise LandmarkRLError(f"{spec_dir}: not a results directory (no {MANIFEST})") from None
    except (OSError, ValueError, RecursionError) as error:  # ValueError: bad JSON or UTF-8
        raise LandmarkRLError(f"{path}: unreadable manifest ({error})") from None
    if not isinstance(manifest, dict):
        raise LandmarkRLError(f"{path}: expected a JSON object, found {type(manifest).__name__}")
    spec_hash = manifest.get("spec_hash")
    if not isinstance(spec_hash, str) or not re.fullmatch(r"[0-9a-f]{4,64}", spec_hash):
        raise LandmarkRLError(f"{path}: expected 'spec_hash' as a hex string, found {spec_hash!r}")
    if not isinstance(manifest.get("spec", {}), dict):
        raise LandmarkRLError(f"{path}: expected 'spec' as a JSON object")
    name = manifest.get("name")
    if name is not None and not is_safe_name(name):
        raise LandmarkRLError(f"{path}: 'name' {name!r} is not a safe name")
    return manifest


# ----------------------------------------------------------------------------- ground truth


def sweep_truth(spec: ExperimentSpec) -> dict[str, Any]:
    """truth.json's content: every domain's fingerprint, and the ground truth of the finite ones
    (a continuous ``gym:`` domain has a fingerprint but no landmark ground truth)."""
    domains = list(dict.fromkeys(spec.domains + spec.layout_domains))
    truths = {d: load_domain(d).truth.to_json() for d in domains if not is_continuous_domain(d)}
    return {
        "schema": TRUTH_FILE_SCHEMA,
        "fingerprints": {d: domain_fingerprint(d) for d in domains},
        "domains": truths,
    }


def _read_truth_file(spec_dir: Path) -> dict[str, Any]:
    path = Path(spec_dir) / TRUTH
    try:
        content = json.loads(read_input_bytes(path, MAX_MANIFEST_BYTES, "a truth file"))
    except FileNotFoundError:
        raise LandmarkRLError(
            f"{path}: missing (the store predates stored ground truth); resume the sweep once "
            "(`landmark-rl reproduce` with the same spec and --out) to write it"
        ) from None
    except (OSError, ValueError, RecursionError) as error:  # ValueError: bad JSON or UTF-8
        raise LandmarkRLError(f"{path}: unreadable truth file ({error})") from None
    if not isinstance(content, dict) or content.get("schema") != TRUTH_FILE_SCHEMA:
        raise LandmarkRLError(f"{path}: expected a JSON object with schema {TRUTH_FILE_SCHEMA}")
    fingerprints, domains = content.get("fingerprints"), content.get("domains")
    if not isinstance(fingerprints, dict) or not all(
        isinstance(v, str) for v in fingerprints.values()
    ):
        raise LandmarkRLError(f"{path}: expected 'fingerprints' as an object of strings")
    if not isinstance(domains, dict):
        raise LandmarkRLError(f"{path}: expected 'domains' as a JSON object")
    return content


def stored_fingerprints(spec_dir: Path) -> dict[str, str]:
    """Domain → fingerprint its runs were made with (truth.json); LandmarkRLError if unreadable."""
    return dict(_read_truth_file(spec_dir)["fingerprints"])


def load_truth(spec_dir: str | Path) -> dict[str, DomainTruth]:
    """Domain → the ground truth its runs were made with, as stored in ``<spec_dir>/truth.json``.

    Raises:
        LandmarkRLError: the file is missing or malformed, or an entry's fingerprint is not the
            one stored for its domain; one line naming the file.
    """
    path = Path(spec_dir) / TRUTH
    content = _read_truth_file(Path(spec_dir))
    out = {}
    for domain, data in content["domains"].items():
        try:
            truth = DomainTruth.from_json(data, f"{path}: {domain}")
        except ModelError as error:
            raise LandmarkRLError(str(error)) from None
        if truth.fingerprint != content["fingerprints"].get(domain):
            raise LandmarkRLError(f"{path}: {domain}: its fingerprint differs from 'fingerprints'")
        out[domain] = truth
    return out


def domain_changed(path: Path, domain: str, stored: str | None, built: str) -> str:
    """The one line that refuses a domain whose fingerprint is not the stored one."""
    return (
        f"{path}: {domain} was fingerprint {stored} when this sweep began, but its model is "
        f"now fingerprint {built}: the domain (its file, or the code that builds it) changed, "
        "and its runs would mix two models "
        "(a new sweep of the changed domain gets a spec directory of its own)"
    )


def check_domains(spec_dir: Path, domains: Iterable[str]) -> None:
    """Refuse (LandmarkRLError, one line) when a domain built here is not the one stored."""
    stored = stored_fingerprints(spec_dir)
    for domain in dict.fromkeys(domains):
        built = domain_fingerprint(domain)
        if stored.get(domain) != built:
            raise LandmarkRLError(
                domain_changed(Path(spec_dir) / TRUTH, domain, stored.get(domain), built)
            )


def stored_domain(spec_dir: str | Path, domain: str) -> FinitePOMDP:
    """The model of a finite domain, built now and checked against the stored fingerprint (for
    what needs the model itself, such as the domain figures); LandmarkRLError when it differs."""
    check_domains(Path(spec_dir), [domain])
    return load_domain(domain)


def find_spec_dirs(results_dir: str | Path) -> list[Path]:
    """Spec directories under a results root, or the directory itself when it is one."""
    results_dir = Path(results_dir)
    # os.path, not Path methods: False, not OSError, for a name too long to look up.
    if not os.path.isdir(results_dir):
        if os.path.exists(results_dir):
            kind = file_kind(results_dir.stat().st_mode)
            raise LandmarkRLError(f"{results_dir}: is {kind}; expected a results directory")
        raise LandmarkRLError(f"{results_dir}: no such results directory")
    if (results_dir / MANIFEST).exists():
        return [results_dir]
    # Name links (results/quick -> <hash>, written by `reproduce`) would list a spec twice.
    found = sorted(p.parent for p in results_dir.glob(f"*/{MANIFEST}") if not p.parent.is_symlink())
    if not found:
        # Shown as the user wrote the path where it can be (``results/x/zigzag`` → ``results/x``).
        ancestors = [*results_dir.parents, *results_dir.resolve().parents]
        above = next((p for p in ancestors if (p / MANIFEST).is_file()), None)
        hint = f"; it lies inside the spec directory {above}: give that" if above else ""
        raise LandmarkRLError(f"{results_dir}: no results found (no */{MANIFEST}){hint}")
    return found


def iter_records(
    spec_dir: str | Path, layouts: bool | None = False
) -> Iterator[tuple[RunAddress, RunRecord]]:
    """Every intact run under a spec directory, checked against the directory's spec hash.

    Args:
        spec_dir: the spec directory.
        layouts: read the runs of the [layouts] sweep (``layouts/``) instead of the others;
            ``None``: both, the others first (a run of the [layouts] sweep is the one whose
            domain is a layout name, :func:`~landmark_rl.domains.layout_pools.is_layout_name`:
            :func:`path_problem` refuses a layout's run anywhere else).
    """
    spec_dir = Path(spec_dir)
    manifest = read_manifest(spec_dir)
    spec_hash = manifest["spec_hash"]
    if manifest.get("results_schema") != RESULTS_SCHEMA_VERSION:
        raise LandmarkRLError(
            f"{spec_dir}: results schema {manifest.get('results_schema')} is not the supported "
            f"{RESULTS_SCHEMA_VERSION}"
        )
    # The run file and its directories up to the spec directory: 3 levels, 4 under layouts/.
    parts = {False: [("*/*/run_*.npz", 3)], True: [(f"{LAYOUTS_DIR}/*/*/run_*.npz", 4)]}
    chosen = parts[False] + parts[True] if layouts is None else parts[bool(layouts)]
    paths = [(path, depth) for pattern, depth in chosen for path in sorted(spec_dir.glob(pattern))]
    for path, depth in paths:
        if any(p.is_symlink() for p in (path, *path.parents[: depth - 1])):
            print(f"warning: skipping {path}: a link inside the results folder", file=sys.stderr)
            continue
        try:
            record = read_run(path)
        except CorruptRunError as error:
            print(f"warning: skipping {error}", file=sys.stderr)
            continue
        meta = record.meta
        if not isinstance(meta, dict):
            print(f"warning: skipping {path}: run metadata is not a JSON object", file=sys.stderr)
            continue
        if meta.get("spec_hash") != spec_hash:
            print(
                f"warning: skipping {path}: it belongs to spec {meta.get('spec_hash')}",
                file=sys.stderr,
            )
            continue
        problem = _meta_problem(meta) or path_problem(path, spec_dir, meta)
        if problem:
            print(f"warning: skipping {path}: {problem}", file=sys.stderr)
            continue
        if not record.record_verified:
            key = os.path.abspath(spec_dir)
            if key not in _WARNED_LEGACY:
                _WARNED_LEGACY.add(key)
                print(
                    f"warning: {spec_dir}: run files written before the record digest; their "
                    "timings and metadata are used unverified (rerun the sweep in a new --out "
                    "to verify them)",
                    file=sys.stderr,
                )
        yield RunAddress(spec_hash, meta["domain"], meta["algorithm"], int(meta["run"])), record


def _meta_problem(meta: Any) -> str | None:
    """Why a run's metadata cannot be used (its domain and algorithm become file names)."""
    for key in ("domain", "algorithm"):
        if not is_safe_name(meta.get(key)):
            return f"run metadata {key} {meta.get(key)!r} is not a safe name"
    run = meta.get("run")
    if isinstance(run, bool) or not isinstance(run, int) or run < 0:
        return f"run metadata run {run!r} is not a non-negative integer"
    return None
