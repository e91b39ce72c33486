"""Experiment specs: which (domain, algorithm, run) cells a sweep runs, and with which parameters.

A spec is a TOML file::

    name = "paper"
    root_seed = 20190101
    runs = 50
    domains = ["four_rooms", "zigzag", ...]
    algorithms = ["sarsa_lambda", "sarsa_landmark", ...]

    [episodes]            # per domain; a domain left out gets the paper's count
    four_rooms = 2000

A domain may also be a MiniGrid layout, given as a TARGET ``"minigrid:<env-id>?seed=N"`` or as its
domain name ``minigrid_<env-id>_seed<N>`` (:mod:`landmark_rl.domains.minigrid`); the spec keeps
the name (a safe file name for the store and the figures; a ``max_states`` other than the default
stays in it as ``_max<N>``, so that the workers compile with the spec's cap), and ``[episodes]``
accepts either form as a key, with or without the cap (MiniGrid layouts have no paper count, so
they need one). Messages quote domains and keys as the spec wrote them.

Every TARGET of the command line is a domain too (docs/experiments.md#targets-in-specs): a
``.map`` or ``.POMDP`` path (relative to the spec file's directory) is stored as ``map_<stem>`` /
``pomdp_<stem>``, ``generate:<kind>?seed=N`` as ``gen_<kind>_<N>``, a tabular ``gym:<id>``
(FrozenLake, Taxi, CliffWalking; ``?observe=row|col``) as ``tabular_<id>[+observe_<f>]``. A run's
seed depends on that name only; the spec hash covers the file's content, so an edited file gives a
new results directory with the same seeds. ``algorithms`` may also name plug-ins
(:mod:`landmark_rl.agents.plugins`): ``"module:function"`` or an entry point of
``landmark_rl.algorithms``.

    [learning]            # fields of landmark_rl.agents.LearningParams
    alpha = 0.01

    [discovery]           # fields of landmark_rl.discovery.DiscoveryParams
    theta = 8.8

    [layouts]             # robustness over layouts: every algorithm also runs `runs` runs on
    runs = 10             # each of N layouts sampled from the domain's pool
    four_rooms = 30       # (landmark_rl.domains.layout_pools); the domain must be in `domains`
    zigzag = [10, 3]      # [layouts, runs]: this domain's own runs per layout
    seeding = "common"    # or "per_algorithm" (the former design); see SEEDING_DESIGNS
    oracles = true        # MDD/DDCF runs also run their oracle diagnostics (false: none;
                          # an integer N: only the runs with index < N)

    entry_runs = { qmdp = 20 }  # optional: fewer (or more) runs for some entries

    [sweep]               # optional: one entry per value of a learning parameter
    algorithm = "sarsa_lambda"
    runs = 20             # runs of each sweep entry (default: the spec's runs)
    lam = [0, 0.5, 0.9, 0.95, 0.99, 1.0]

Unknown keys, bad values and TOML syntax errors raise :class:`~landmark_rl.errors.LandmarkRLError`
naming ``file:line:col`` (:mod:`~landmark_rl.experiments.spec_text` finds the key's line), the key
and what is allowed. :attr:`ExperimentSpec.spec_hash` hashes the *normalised* content (every
parameter resolved to its value, defaults included) together with :data:`RESULTS_SCHEMA_VERSION`
and the fingerprint of each domain's model, so two specs that would produce the same results
share a hash and a changed default, result format or domain gives a new one.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import re
import tomllib
import warnings
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from landmark_rl import paper
from landmark_rl.agents import plugins
from landmark_rl.agents.api import check_continuous_algorithm
from landmark_rl.agents.beyond import ONLINE_PRESETS
from landmark_rl.agents.params import NEW_FIELDS as LEARNING_NEW_FIELDS
from landmark_rl.agents.params import LearningParams, check_parameters_apply
from landmark_rl.discovery import PRESETS, DiscoveryParams
from landmark_rl.domains import gym_tabular, layout_pools, load_domain, register_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments import spec_text
from landmark_rl.files import check_safe_name, is_safe_name, read_input_text
from landmark_rl.paper import PAPER_EPISODES
from landmark_rl.targets import TARGET_FORMS, load_target, spec_domain

#: Prefix of a continuous Gymnasium TARGET in a spec's domains, and of its domain name
#: (docs/continuous.md).
GYM_PREFIX = "gym:"
GYM_DOMAIN_PREFIX = "gym_"

#: Bump when the layout or meaning of the stored per-run files changes. 2: version 1 stored
#: DiscoveryStats.structure_cpu_seconds (a part of it) as timing__identification_cpu_seconds.
#: 3: MDD/DDCF runs store their oracle runs (``oracle_*``) and the identifiers' work counts
#: (``discovery_dd_bag_terms``, ...).
RESULTS_SCHEMA_VERSION = 3

#: Caps on a spec (each run is one file, and its episodes are arrays in memory): runs per
#: (domain, algorithm), episodes per run, and the spec file's size.
MAX_RUNS = 10_000
MAX_EPISODES = 10_000_000
MAX_TOML_BYTES = 2**20

#: Fixed name tables. A run's seed uses the *position in these tables*, never the order a spec
#: lists things in, so adding or reordering domains in a spec leaves every other run's seed alone.
DOMAIN_TABLE: tuple[str, ...] = paper.DOMAIN_NAMES
#: New algorithms are appended (never inserted), so existing runs keep their seeds.
ALGORITHM_TABLE: tuple[str, ...] = paper.ALGORITHM_NAMES
#: The entries the [layouts] sweep runs on pool layouts (the robustness section compares these;
#: the context baselines and the λ sweep would multiply its cost for no comparison of it).
LAYOUT_ENTRIES: tuple[str, ...] = (
    "sarsa_lambda",
    "sarsa_landmark",
    "sarsa_landmark_mdd",
    "sarsa_landmark_ddcf",
    "sarsa_landmark_none",
    "sarsa_landmark_mdd_improved",
    "sarsa_landmark_ddcf_improved",
)
#: Algorithms that run a landmark identifier (and so use the [discovery] table).
DISCOVERY_ALGORITHMS = paper.DISCOVERY_ENTRIES
#: Discovery presets a spec may run (``discovery_presets``); ``paper`` is always run.
DISCOVERY_PRESETS = paper.DISCOVERY_PRESETS
#: A discovery algorithm run with a non-paper preset is a table entry of its own,
#: ``<algorithm>_<preset>`` (appended to :data:`ALGORITHM_TABLE`, so the paper preset's runs keep
#: their spawn keys, seeds and numbers): entry → (algorithm ``learn`` runs, preset).
PRESET_ALGORITHMS = paper.PRESET_ENTRIES
#: Renamed [discovery] keys: former name → current field. The former name is still read (with a
#: ``FutureWarning``), and the spec hash keeps hashing the value under the former name
#: (:data:`HASHED_NAMES`), so existing results directories keep their hash.
RENAMED_DISCOVERY_KEYS = {"decay": "rho_decay"}
#: Field → the name its value is hashed under (:attr:`ExperimentSpec.spec_hash`): the name it had
#: when the hash of stored results was made. ``DiscoveryParams.rho_decay`` was ``decay``.
HASHED_NAMES = {new: old for old, new in RENAMED_DISCOVERY_KEYS.items()}
#: DiscoveryParams fields added after results were stored: hashed only when not the default.
DISCOVERY_NEW_FIELDS = (
    "noisy_purity", "landmark_rule", "history_alpha", "history_min_visits", "history_context",
    "purity_margin",
)  # fmt: skip


#: How a run's seed is formed (docs/semantics.md#seeding): ``common`` — spawn key (domain, run):
#: runs of different entries with the same (domain, run) share their random stream (common random
#: numbers, paired comparisons); ``per_algorithm`` — spawn key (domain, algorithm, run): the
#: former design, independent streams per entry. A spec without the key gets ``common``; a store
#: whose manifest has no ``seeding`` was made under ``per_algorithm`` (specs of that design hash
#: without the key, so their stores keep their hash).
SEEDING_DESIGNS = ("common", "per_algorithm")
DEFAULT_SEEDING = "common"
#: The seeding of a store whose manifest does not name one (made before the key existed).
LEGACY_SEEDING = "per_algorithm"


#: Algorithms a [sweep] may sweep (no discovery entry: its oracles and presets stay as they are).
SWEEP_ALGORITHMS = ("sarsa_lambda", "sarsa_landmark", "sarsa_landmark_none", "sarsa_state",
                    "sarsa_window")  # fmt: skip
#: Separates a sweep entry's algorithm, parameter and value: ``sarsa_lambda+lam+0.5`` (a safe
#: path component, :func:`landmark_rl.files.is_safe_name`; no field name holds a ``+``).
SWEEP_MARK = "+"
#: Registry entries that set learning parameters (``sarsa_window_3``): entry → (learner, fields).
ENTRY_LEARNING = {a.name: (a.learner, dict(a.learning)) for a in paper.ALGORITHMS if a.learning}


def sweep_entry_name(algorithm: str, key: str, value: Any) -> str:
    """The stable name of one sweep value's entry, e.g. ``sarsa_lambda+lam+0.5``."""
    text = json.dumps(value) if isinstance(value, (bool, int, float)) else str(value)
    return f"{algorithm}{SWEEP_MARK}{key}{SWEEP_MARK}{text}"


def parse_sweep_entry(name: str) -> tuple[str, dict[str, Any]] | None:
    """(algorithm, {field: value}) of a sweep entry name; ``None`` for any other name."""
    if SWEEP_MARK not in name:
        return None
    algorithm, key, text = name.split(SWEEP_MARK, 2)
    default = getattr(LearningParams(), key)
    value = text if isinstance(default, str) else json.loads(text)
    return algorithm, {key: float(value) if isinstance(default, float) else value}


def entry_learning(name: str) -> dict[str, Any]:
    """The learning parameters an entry sets over the spec's [learning] (none for most)."""
    sweep = parse_sweep_entry(name)
    if sweep is not None:
        return sweep[1]
    return dict(ENTRY_LEARNING.get(name, ("", {}))[1])


def algorithm_preset(name: str) -> tuple[str, str]:
    """(algorithm ``learn`` runs, discovery preset) of a table entry; ``paper`` for plain ones."""
    sweep = parse_sweep_entry(name)
    if sweep is not None:
        return sweep[0], "paper"
    if name in ENTRY_LEARNING:
        return ENTRY_LEARNING[name][0], "paper"
    return PRESET_ALGORITHMS.get(name, (name, "paper"))


_TOP_LEVEL_KEYS = (
    "name",
    "description",
    "root_seed",
    "runs",
    "domains",
    "algorithms",
    "episodes",
    "learning",
    "discovery",
    "discovery_presets",
    "layouts",
    "seeding",
    "oracles",
    "sweep",
    "entry_runs",
)
_PACKAGED_TOMLS = "landmark_rl.experiments_specs"


def entry_discovery_preset(algorithm: str) -> str | None:
    """The discovery preset a table entry identifies landmarks with; ``None`` for entries that
    identify none. SarsaLandmark's discovery entries and the learners beyond trace cutting that
    identify online (``q_landmark_ddcf_improved``, ...) alike."""
    if algorithm in ONLINE_PRESETS:
        return ONLINE_PRESETS[algorithm]
    if algorithm in DISCOVERY_ALGORITHMS:
        return algorithm_preset(algorithm)[1]
    return None


def discovery_params(discovery: Mapping[str, Any], algorithm: str) -> Any:
    """``DiscoveryParams`` of a table entry: the spec's [discovery] values, and for a preset
    entry (``*_improved``) the preset's changes on top; ``None`` for entries identifying none."""
    preset = entry_discovery_preset(algorithm)
    if preset is None:
        return None
    return DiscoveryParams(**{**discovery, **PRESETS[preset]})


#: Seed index of pool layout ``i`` of table domain ``d``: ``LAYOUT_INDEX_BASE + d * 10**6 + i``,
#: above every other index (table < 1000, crc32 names < 1 001 000), so a layout never shares a
#: stream with another domain or layout.
LAYOUT_INDEX_BASE = 10**8


def domain_index(name: str) -> int:
    """Stable index of a domain for seeding: its place in :data:`DOMAIN_TABLE`.

    A registered domain outside the table (a later addition) gets ``1000 + crc32(name) % 10**6``,
    which is stable too and cannot collide with the table. A pool layout
    (:mod:`landmark_rl.domains.layout_pools`) gets its own index from (domain, layout index):
    :data:`LAYOUT_INDEX_BASE`.
    """
    if name in DOMAIN_TABLE:
        return DOMAIN_TABLE.index(name)
    layout = layout_pools.parse_layout_name(name)
    if layout is not None:
        return LAYOUT_INDEX_BASE + DOMAIN_TABLE.index(layout[0]) * 10**6 + layout[1]
    return 1000 + zlib.crc32(name.encode()) % 10**6


def algorithm_index(name: str) -> int:
    """Stable index of an algorithm for seeding: its place in :data:`ALGORITHM_TABLE`; a [sweep]
    entry's is fixed by its name (``SWEEP_INDEX_BASE`` + CRC-32 of the name), a plug-in's likewise
    (``PLUGIN_INDEX_BASE``)."""
    if SWEEP_MARK in name:
        return SWEEP_INDEX_BASE + zlib.crc32(name.encode())
    if name not in ALGORITHM_TABLE:
        return PLUGIN_INDEX_BASE + zlib.crc32(name.encode())
    return ALGORITHM_TABLE.index(name)


#: Seeding index of the [sweep] entries: far past the table, so they never meet its entries.
SWEEP_INDEX_BASE = 1 << 40
#: Seeding index of the plug-in entries, past the [sweep] ones.
PLUGIN_INDEX_BASE = 1 << 41


def known_domains() -> tuple[str, ...]:
    """Domain names a spec may use: those of :data:`landmark_rl.paper.DOMAIN_NAMES` (and any
    MiniGrid layout, see :func:`normalise_domain`)."""
    return DOMAIN_TABLE


def _gym_target(name: str) -> Any:
    """The :class:`~landmark_rl.continuous.target.ContinuousTarget` of a ``gym_`` domain name
    (a Gymnasium env with Discrete observations has no discretisation and is refused)."""
    from landmark_rl.agents.api import make_gym_env
    from landmark_rl.continuous.target import ContinuousTarget, target_of_domain

    target = make_gym_env(target_of_domain(name))
    if not isinstance(target, ContinuousTarget):
        raise LandmarkRLError(f"{name}: a spec's gym: domain must have a Box observation space")
    return target


#: A file target's model, cached by (path, SHA-256 of its bytes): an edited file is read again.
_FILE_MODELS: dict[tuple[str, str], Any] = {}


def _file_builder(path: str) -> Any:
    def build() -> Any:
        try:
            digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
        except OSError as error:
            raise LandmarkRLError(f"{path}: cannot read ({error.strerror or error})") from None
        key = (path, digest)
        if key not in _FILE_MODELS:
            _FILE_MODELS[key] = load_target(path)
        return _FILE_MODELS[key]

    return build


def register_targets(targets: Mapping[str, str]) -> None:
    """Make :func:`landmark_rl.domains.load_domain` build each file target's domain name
    (``map_<stem>``, ``pomdp_<stem>`` → absolute path), in this process."""
    for name, path in targets.items():
        register_domain(name, _file_builder(path))


def spec_model(spec: ExperimentSpec, domain: str) -> Any:
    """The model of one of the spec's domains (its file targets registered first: a worker
    process has only the spec)."""
    register_targets(spec.targets)
    return load_domain(domain)


def domain_fingerprint(domain: str) -> str:
    """The fingerprint of a domain's content: its model's, or for a continuous ``gym:`` target
    its discretisation and dynamics (:attr:`ContinuousTarget.fingerprint`)."""
    if domain.startswith(GYM_DOMAIN_PREFIX):
        return str(_gym_target(domain).fingerprint)
    return str(load_domain(domain).fingerprint)


def normalise_domain(name: Any, source: str, path: tuple[str, ...] = ("domains",)) -> Any:
    """A spec's domain entry as the domain name it stands for.

    A MiniGrid TARGET ``minigrid:<env-id>?seed=N`` becomes its name ``minigrid_<env-id>_seed<N>``
    (checked); a continuous Gymnasium TARGET ``gym:<id>[?observe=...&bins=...]``
    (docs/continuous.md) becomes its name ``gym_<id>+<option>_<values>...`` (checked); anything
    else is returned unchanged for the usual checks. ``path`` is the key the entry was written
    under, for the error.
    """
    from landmark_rl.continuous import target as continuous
    from landmark_rl.domains.minigrid import domain_name, is_minigrid_name

    written = name if isinstance(name, str) and path == ("domains",) else None
    if isinstance(name, str) and name.startswith((GYM_PREFIX, continuous.DOMAIN_PREFIX)):
        try:
            if name.startswith(GYM_PREFIX):
                name = continuous.domain_name(name)
            check_safe_name(name, "gym domain name")
            _gym_target(name)
        except LandmarkRLError as error:
            raise SpecKeyError(source, f"'domains': {error}", path, written) from None
        return name
    if not is_minigrid_name(name):
        return name
    try:
        return domain_name(name)
    except LandmarkRLError as error:
        raise SpecKeyError(source, f"'domains': {error}", path, written) from None


@dataclass(frozen=True)
class ExperimentSpec:
    """A validated experiment spec.

    Attributes:
        name: short name (not part of the hash).
        description: free text (not part of the hash).
        root_seed: root of every run's ``np.random.SeedSequence``.
        runs: independent runs per (domain, algorithm).
        domains: domain registry names, in the order the report lists them.
        algorithms: algorithm names (see :data:`ALGORITHM_TABLE`).
        episodes: episodes per domain, resolved for every domain of the spec.
        learning: [learning] values, every field of ``LearningParams`` resolved.
        discovery: [discovery] values, every field of ``DiscoveryParams`` resolved.
        layouts: the [layouts] sweep, domain → (pool layouts sampled, runs per layout and
            algorithm); empty: none.
        seeding: ``common`` or ``per_algorithm`` (:data:`SEEDING_DESIGNS`).
        oracles: whether MDD/DDCF runs also run their oracle diagnostics: ``True`` (every run),
            ``False`` (none) or N (the runs with index < N; oracles cost a full learning run
            each, so a sample of runs keeps their CPU small).
        entry_runs: entries that run another number of runs than ``runs`` (the [sweep]
            entries, whose names are in ``algorithms``, included) → their runs.
        source: where the spec was read from (for messages).
        text: the TOML text it was read from (copied next to the results).
        targets: the file targets' domain names → the absolute path each is read from (not
            hashed: the hash covers the file's content, not where it is).
        plugins: the plug-in entries → their references (``module:function`` or an entry
            point's name; :mod:`landmark_rl.agents.plugins`).
    """

    name: str
    root_seed: int
    runs: int
    domains: tuple[str, ...]
    algorithms: tuple[str, ...]
    episodes: Mapping[str, int]
    learning: Mapping[str, Any] = field(default_factory=dict)
    discovery: Mapping[str, Any] = field(default_factory=dict)
    layouts: Mapping[str, tuple[int, int]] = field(default_factory=dict)
    description: str = ""
    seeding: str = DEFAULT_SEEDING
    oracles: bool | int = True
    entry_runs: Mapping[str, int] = field(default_factory=dict)
    source: str = "<spec>"
    text: str = ""
    targets: Mapping[str, str] = field(default_factory=dict)
    plugins: Mapping[str, str] = field(default_factory=dict)

    def normalised(self) -> dict[str, Any]:
        """The content that determines the results, as plain JSON-able data.

        ``seeding`` appears unless it is ``per_algorithm`` and ``oracles`` unless it is true: the
        former design's specs normalise (and hash) as they always did.
        """
        out: dict[str, Any] = {
            "root_seed": self.root_seed,
            "runs": self.runs,
            "domains": list(self.domains),
            "algorithms": list(self.algorithms),
            "episodes": {d: int(self.episodes[d]) for d in self.domains},
            "learning": dict(sorted(self.learning.items())),
            "discovery": dict(sorted(self.discovery.items())),
        }
        if self.seeding != LEGACY_SEEDING:
            out["seeding"] = self.seeding
        if self.oracles is not True:
            out["oracles"] = self.oracles
        if self.entry_runs:
            out["entry_runs"] = dict(sorted(self.entry_runs.items()))
        if self.layouts:  # only then: a spec without [layouts] keeps its hash
            out["layouts"] = {d: list(v) for d, v in self.layouts.items()}
        return out

    def __post_init__(self) -> None:
        register_targets(self.targets)

    def runs_of(self, algorithm: str) -> int:
        """Runs of one entry: its ``entry_runs`` value, else ``runs``."""
        return int(self.entry_runs.get(algorithm, self.runs))

    @property
    def layout_domains(self) -> tuple[str, ...]:
        """The pool layouts of the [layouts] sweep (domain names), by domain then sample order."""
        return tuple(
            name
            for domain in self.domains
            if domain in self.layouts
            for name in layout_pools.sample_layouts(domain, self.layouts[domain][0])
        )

    @property
    def layout_algorithms(self) -> tuple[str, ...]:
        """The entries the [layouts] sweep runs: those of :data:`LAYOUT_ENTRIES` in the spec."""
        return tuple(a for a in self.algorithms if a in LAYOUT_ENTRIES)

    def run_cells(self) -> list[tuple[str, str, int]]:
        """(domain, entry, runs) of every cell the spec runs, [layouts] ones last."""
        cells = [(d, a, self.runs_of(a)) for d in self.domains for a in self.algorithms]
        for d in self.layout_domains:
            runs = self.layouts[layout_pools.base_domain(d)][1]
            cells += [(d, a, runs) for a in self.layout_algorithms]
        return cells

    @property
    def spec_hash(self) -> str:
        """12 hex digits of SHA-256 over the normalised content, the results-schema version and
        the fingerprint of every domain's model (:attr:`landmark_rl.model.FinitePOMDP.fingerprint`).
        """
        # The domains' own content counts too: a changed map must not reuse old results.
        register_targets(self.targets)  # a worker's spec is unpickled, not constructed
        try:
            models = {
                domain: domain_fingerprint(domain) for domain in self.domains + self.layout_domains
            }
        except LandmarkRLError as error:  # a MiniGrid layout that does not compile
            raise LandmarkRLError(f"{self.source}: 'domains': {error}") from None
        spec = self.normalised()
        # Renamed fields are hashed under their former names: the same hash as before the rename.
        spec["discovery"] = _hashed_names(spec["discovery"])
        # DiscoveryParams fields added later are hashed only when set: older hashes stay valid.
        discovery_defaults = DiscoveryParams()
        spec["discovery"] = {
            k: v
            for k, v in spec["discovery"].items()
            if k not in DISCOVERY_NEW_FIELDS or v != getattr(discovery_defaults, k)
        }
        # LearningParams fields added later are hashed only when set: older hashes stay valid.
        defaults = LearningParams()
        spec["learning"] = {
            k: v
            for k, v in spec["learning"].items()
            if k not in LEARNING_NEW_FIELDS or v != getattr(defaults, k)
        }
        content = {"results_schema": RESULTS_SCHEMA_VERSION, "spec": spec}
        content["models"] = models
        # A preset's values live in code (PRESETS), not in the spec: a spec that runs a non-paper
        # preset hashes them too, so a changed preset never reuses old results. Specs without
        # one keep their hash.
        presets = sorted(
            {entry_discovery_preset(a) or "paper" for a in self.algorithms} - {"paper"}
        )
        if presets:
            content["presets"] = {p: _hashed_names(PRESETS[p]) for p in presets}
        # A plug-in's code lives outside the spec, as a map file's grid does: its source is
        # hashed, so editing it never reuses the old code's runs. Specs without one keep their hash.
        if self.plugins:
            content["plugins"] = {
                name: plugins.plugin_fingerprint(reference)
                for name, reference in sorted(self.plugins.items())
            }
        payload = json.dumps(content, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(payload.encode()).hexdigest()[:12]

    @property
    def total_runs(self) -> int:
        return sum(runs for _, _, runs in self.run_cells())

    def to_toml(self) -> str:
        """The spec as TOML: the original text when there is one, else generated from the fields.

        A spec with file targets is written with their absolute paths (the copy next to the
        results lives in another directory than the spec its relative paths were relative to).
        """
        if self.text and self.targets:
            data = dict(tomllib.loads(self.text))
            paths = {}
            for written in data.get("domains", []):
                name = spec_domain(written, Path(self.source).parent).name
                if name in self.targets:
                    paths[written] = self.targets[name]
            data["domains"] = [paths.get(d, d) for d in data["domains"]]
            if isinstance(data.get("episodes"), Mapping):
                data["episodes"] = {paths.get(k, k): v for k, v in data["episodes"].items()}
            return dumps_toml(data)
        if self.text:
            return self.text
        return dumps_toml({"name": self.name, "description": self.description, **self.normalised()})


# ----------------------------------------------------------------------------- loading


def load_spec(path: str | Path) -> ExperimentSpec:
    """Read and validate a spec file. Raises LandmarkRLError (one line) on any problem."""
    path = Path(path)
    try:
        text = read_input_text(path, MAX_TOML_BYTES, "a spec", "MAX_TOML_BYTES")
    except OSError as error:
        raise LandmarkRLError(f"{path}: cannot read spec ({error.strerror or error})") from None
    except UnicodeDecodeError as error:
        raise LandmarkRLError(
            f"{path}: not a UTF-8 text file (byte {error.start}); expected a TOML spec"
        ) from None
    return parse_spec(text, source=str(path))


def packaged_spec_path(name: str) -> Path:
    """Path of a spec shipped inside the package (``quick`` or ``paper``)."""
    root = resources.files(_PACKAGED_TOMLS)
    candidate = root / f"{name}.toml"
    if not candidate.is_file():
        shipped = sorted(
            p.name.removesuffix(".toml") for p in root.iterdir() if p.name.endswith(".toml")
        )
        raise LandmarkRLError(f"no packaged spec {name!r}; shipped: {', '.join(shipped)}")
    return Path(str(candidate))


def load_packaged_spec(name: str) -> ExperimentSpec:
    """Load ``quick`` or ``paper`` from the package data."""
    return load_spec(packaged_spec_path(name))


class SpecKeyError(LandmarkRLError):
    """A spec error about the key ``path`` (``("learning", "alpha")``) or one string ``item`` of
    its list; :func:`parse_spec` puts the line and column they were written at after the file."""

    def __init__(
        self,
        source: str,
        detail: str,
        path: tuple[str, ...],
        item: str | None = None,
        occurrence: int = 1,
    ) -> None:
        super().__init__(f"{source}: {detail}")
        self.detail = detail
        self.path = path
        self.item = item
        self.occurrence = occurrence  # which writing of ``item`` to point at (a duplicate: 2)

    def __reduce__(self) -> Any:  # pickled (to another process) as the plain error it reads as
        return LandmarkRLError, (str(self),)


def parse_spec(text: str, source: str = "<spec>") -> ExperimentSpec:
    """Validate TOML text as a spec; ``source`` names it in error messages.

    Errors name ``source:line:col:`` where the text locates them: a TOML syntax error at the
    parser's position, a bad value or unknown key at the key (or list item) it concerns.
    """
    if not isinstance(text, str):
        raise LandmarkRLError(
            f"{source}: expected the TOML text of a spec as a str, got {type(text).__name__} "
            "(a file: load_spec(path))"
        )
    # Editors on Windows may save a byte-order mark, which TOML does not allow: ignored, as in
    # map and .POMDP files.
    text = text.removeprefix("\ufeff")
    if text.count("\r") > 1 and "\n" not in text:
        raise LandmarkRLError(
            f"{source}:1:1: the lines end in '\\r' only (classic Mac OS); expected '\\n' or "
            "'\\r\\n' line ends"
        )
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        line, column, message = spec_text.syntax_message(error, text)
        raise LandmarkRLError(f"{source}:{line}:{column}: invalid TOML: {message}") from None
    except (ValueError, RecursionError) as error:  # an integer of > 4300 digits; deep nesting
        message = str(error).split(";")[0]
        raise LandmarkRLError(f"{source}: invalid TOML: {message}") from None
    try:
        return spec_from_mapping(data, source=source, text=text)
    except SpecKeyError as error:
        place = spec_text.locate(text, error.path, error.item, error.occurrence)
        if place is None:
            raise
        raise LandmarkRLError(f"{source}:{place[0]}:{place[1]}: {error.detail}") from None


def spec_from_mapping(
    data: Mapping[str, Any], source: str = "<spec>", text: str = ""
) -> ExperimentSpec:
    """Validate an already-parsed spec mapping (used by tests and by :func:`parse_spec`)."""
    _check_keys(data, _TOP_LEVEL_KEYS, source, "top level")
    for required in ("root_seed", "runs", "domains", "algorithms"):
        if required not in data:
            raise LandmarkRLError(f"{source}: missing key {required!r}")
    stem = Path(source).stem
    name = _get_str(data, "name", source, default=stem if is_safe_name(stem) else "spec")
    try:  # it becomes the link <out>/<name>
        check_safe_name(name, "'name'")
    except LandmarkRLError as error:
        raise SpecKeyError(source, str(error), ("name",)) from None
    description = _get_str(data, "description", source, default="")
    root_seed = _get_int(data, "root_seed", source, minimum=0)
    seeding = _get_str(data, "seeding", source, default=DEFAULT_SEEDING)
    if seeding not in SEEDING_DESIGNS:
        raise SpecKeyError(
            source,
            f"'seeding' must be one of {', '.join(SEEDING_DESIGNS)}, got {seeding!r}",
            ("seeding",),
        )
    oracles = data.get("oracles", True)
    if not isinstance(oracles, bool) and not (isinstance(oracles, int) and oracles >= 0):
        raise SpecKeyError(
            source,
            f"'oracles' must be true, false or a number of runs ≥ 0, got {oracles!r}",
            ("oracles",),
        )
    if oracles == 0:  # zero runs with oracles is false, and hashes as false does
        oracles = False
    runs = _get_int(data, "runs", source, minimum=1, maximum=MAX_RUNS)
    raw_domains = data["domains"]
    if not _is_name_list(raw_domains):
        raise SpecKeyError(
            source,
            f"'domains' must be a non-empty list of strings, got {_shown(raw_domains)}; "
            f"each one of: {', '.join(known_domains())}, {', '.join(TARGET_FORMS)}",
            ("domains",),
        )
    base_dir = Path(source).parent
    file_targets: dict[str, str] = {}
    target_domains: tuple[str, ...] = ()
    if isinstance(raw_domains, list):
        # TARGETs are checked (and renamed) here; they are allowed names from then on.
        raw_domains = [
            _target_domain(d, source, base_dir, file_targets) if isinstance(d, str) else d
            for d in raw_domains
        ]
        raw_domains = [normalise_domain(d, source) for d in raw_domains]
        target_domains = tuple(d for d in raw_domains if isinstance(d, str) and _is_target_name(d))
        for d in raw_domains:
            if isinstance(d, str) and d not in known_domains() + target_domains:
                raise SpecKeyError(
                    source,
                    f"'domains' has unknown name {d!r}; allowed: "
                    f"{', '.join(known_domains())}, {', '.join(TARGET_FORMS)}",
                    ("domains",),
                    d,
                )
    register_targets(file_targets)
    domains = _get_names(
        {"domains": raw_domains}, "domains", known_domains() + target_domains, source
    )
    algorithms, plugin_refs = _algorithm_names(data, source)
    if "discovery_presets" in data:
        _refuse_single_run_presets(data["discovery_presets"], source)
        presets = _get_names(data, "discovery_presets", DISCOVERY_PRESETS, source)
        # Every discovery algorithm listed also runs with each other preset, as its own entry.
        extra = tuple(
            f"{algorithm}_{preset}"
            for preset in presets
            if preset != "paper"
            for algorithm in algorithms
            if f"{algorithm}_{preset}" in PRESET_ALGORITHMS
            or ONLINE_PRESETS.get(f"{algorithm}_{preset}") == preset
        )
        algorithms += tuple(a for a in extra if a not in algorithms)
    entry_runs: dict[str, int] = {}
    if "sweep" in data:
        sweep_names, sweep_runs = _sweep_entries(data, runs, source)
        algorithms += tuple(a for a in sweep_names if a not in algorithms)
        entry_runs.update({a: sweep_runs for a in sweep_names if sweep_runs != runs})
    if "entry_runs" in data:
        table = data["entry_runs"]
        if not isinstance(table, Mapping):
            raise SpecKeyError(
                source, "'entry_runs' must be a table of entry = runs", ("entry_runs",)
            )
        for key in table:
            if key not in algorithms:
                raise SpecKeyError(
                    source,
                    f"'entry_runs' names {key!r}, not an entry of the spec; entries: "
                    f"{', '.join(algorithms)}",
                    ("entry_runs", key),
                )
            entry_runs[key] = _get_int(
                table, key, source, minimum=1, maximum=MAX_RUNS, section="entry_runs"
            )

    episodes_table = data.get("episodes", {})
    if not isinstance(episodes_table, Mapping):
        raise SpecKeyError(source, "'episodes' must be a table of domain = count", ("episodes",))
    # Keys are matched by the layout they name (a key may leave out the domain's max_states),
    # while messages quote the key as the user wrote it.
    written: dict[str, str] = {}
    for key in episodes_table:
        domain = _target_domain(
            key, source, base_dir, {}, section=f"[episodes] key {key!r}", path=("episodes", key)
        )
        layout = _episodes_key(normalise_domain(domain, source, ("episodes", key)))
        if layout in written:
            raise SpecKeyError(
                source,
                f"[episodes] gives {written[layout]!r} and {key!r}, the same domain",
                ("episodes", key),
            )
        written[layout] = key
    allowed = {_episodes_key(d): d for d in domains}
    for layout, key in written.items():
        if layout not in allowed:
            raise SpecKeyError(
                source,
                f"unknown key {key!r} in [episodes]; allowed: "
                f"{', '.join(_written_domains(data, domains))}",
                ("episodes", key),
            )
    episodes: dict[str, int] = {}
    for domain in domains:
        key = written.get(_episodes_key(domain))
        if key is not None:
            episodes[domain] = _get_int(
                episodes_table, key, source, minimum=1, section="episodes", maximum=MAX_EPISODES
            )
        elif domain in PAPER_EPISODES:
            episodes[domain] = PAPER_EPISODES[domain]
        else:
            shown = _written_domains(data, domains)[domains.index(domain)]
            raise SpecKeyError(
                source, f"[episodes] needs a count for domain {shown!r}", ("domains",), shown
            )

    learning = _resolve_params(
        data.get("learning", {}), LearningParams, "learning", source, exclude=("episodes",)
    )
    discovery = _resolve_params(
        _renamed_keys(data.get("discovery", {}), source), DiscoveryParams, "discovery",
        source,
    )  # fmt: skip
    if "episodes" in discovery:
        # The identifier runs after each of the first N episodes; N beyond a run's length is allowed
        # (it just runs throughout) but must be a positive count.
        if not isinstance(discovery["episodes"], int) or discovery["episodes"] < 1:
            raise SpecKeyError(
                source, "[discovery] episodes must be a positive integer", ("discovery", "episodes")
            )
    _check_continuous_entries(domains, algorithms, learning, source, plugin_refs)
    layouts = _parse_layouts(data.get("layouts", {}), domains, source)
    for domain, (count, _) in layouts.items():
        for layout in layout_pools.sample_layouts(domain, count):
            episodes[layout] = episodes[domain]
    return ExperimentSpec(
        name=name,
        description=description,
        root_seed=root_seed,
        runs=runs,
        domains=domains,
        algorithms=algorithms,
        episodes=episodes,
        learning=learning,
        discovery=discovery,
        layouts=layouts,
        seeding=seeding,
        oracles=oracles,
        entry_runs=entry_runs,
        source=source,
        text=text,
        targets=file_targets,
        plugins=plugin_refs,
    )


def _target_domain(
    entry: str,
    source: str,
    base_dir: Path,
    file_targets: dict[str, str],
    section: str = "'domains'",
    path: tuple[str, ...] = ("domains",),
) -> str:
    """The domain name of a TARGET entry (:func:`landmark_rl.targets.spec_domain`); a file
    target's path is added to ``file_targets``. ``section`` names where the entry was written,
    for the error, and ``path`` its key."""
    item = entry if path == ("domains",) else None
    try:
        found = spec_domain(entry, base_dir)
    except LandmarkRLError as error:
        raise SpecKeyError(source, f"{section}: {error}", path, item) from None
    if found.target is not None:
        if file_targets.get(found.name, found.target) != found.target:
            raise SpecKeyError(
                source,
                f"'domains': {entry!r} and {file_targets[found.name]!r} both become "
                f"domain {found.name!r} (the name comes from the file name); rename one",
                path,
                item,
            )
        file_targets[found.name] = found.target
    return found.name


def _is_target_name(name: str) -> bool:
    """Domain names of TARGETs (not in :data:`DOMAIN_TABLE`) a spec accepts."""
    if name.startswith(("minigrid_", GYM_DOMAIN_PREFIX, "map_", "pomdp_")):
        return True
    if name.startswith(gym_tabular.NAME_PREFIX):
        return True
    return re.fullmatch(r"gen_[a-z_]+_[0-9]+", name) is not None


def _algorithm_names(
    data: Mapping[str, Any], source: str
) -> tuple[tuple[str, ...], dict[str, str]]:
    """The spec's ``algorithms`` as entry names, and the plug-in entries → their references."""
    raw = data["algorithms"]
    refs: dict[str, str] = {}
    if not _is_name_list(raw):
        raise SpecKeyError(
            source,
            f"'algorithms' must be a non-empty list of strings, got {_shown(raw)}; "
            f"each one of: {', '.join(ALGORITHM_TABLE)}, a plug-in module:function",
            ("algorithms",),
        )
    names = []
    entry_points: tuple[str, ...] | None = None
    for item in raw:
        if item in ALGORITHM_TABLE:
            names.append(item)
            continue
        if not plugins.is_plugin_reference(item):
            entry_points = plugins.entry_point_names() if entry_points is None else entry_points
            if item not in entry_points:
                raise SpecKeyError(
                    source,
                    f"'algorithms' has unknown name {item!r}; allowed: "
                    f"{', '.join(ALGORITHM_TABLE)}, a plug-in module:function"
                    + (f", or an entry point: {', '.join(entry_points)}" if entry_points else ""),
                    ("algorithms",),
                    item,
                )
        try:
            plugins.resolve_plugin(item)
        except LandmarkRLError as error:
            raise SpecKeyError(source, f"'algorithms': {error}", ("algorithms",), item) from None
        name = plugins.plugin_entry_name(item)
        check_safe_name(name, f"{source}: 'algorithms': plug-in entry")
        if name in ALGORITHM_TABLE or name in refs:
            whose = (
                "the name of a built-in entry (its tables and claims would take the plug-in for it)"
                if name in ALGORITHM_TABLE
                else f"which plug-in {refs[name]!r} gives too"
            )
            raise SpecKeyError(
                source,
                f"'algorithms': plug-in {item!r} gives the entry name {name!r}, "
                f"{whose}; rename the function",
                ("algorithms",),
                item,
            )
        refs[name] = item
        names.append(name)
    allowed = ALGORITHM_TABLE + tuple(refs)
    return _get_names({"algorithms": names}, "algorithms", allowed, source), refs


def _check_continuous_entries(
    domains: tuple[str, ...],
    algorithms: tuple[str, ...],
    learning: dict[str, Any],
    source: str,
    plugin_refs: Mapping[str, str],
) -> None:
    """Refuse, before any run, an entry the continuous kernels cannot run on a ``gym_`` domain."""
    continuous = [d for d in domains if d.startswith(GYM_DOMAIN_PREFIX)]
    if not continuous:
        return
    if plugin_refs:
        plugin = next(iter(plugin_refs.values()))
        raise SpecKeyError(
            source,
            f"plug-in {plugin!r}: plug-ins take a FinitePOMDP; {continuous[0]!r} is a continuous "
            "domain",
            ("algorithms",),
            plugin,
        )
    for entry in algorithms:
        params = LearningParams(**{**learning, **entry_learning(entry)})
        try:
            check_continuous_algorithm(algorithm_preset(entry)[0], params, continuous[0])
        except LandmarkRLError as error:
            raise SpecKeyError(
                source, f"entry {entry!r}: {error}", ("algorithms",), entry
            ) from None


def _parse_layouts(table: Any, domains: tuple[str, ...], source: str) -> dict[str, tuple[int, int]]:
    """The [layouts] table as domain → (layouts sampled, runs per layout); ``{}`` when absent.

    A domain's value is a count of layouts (run ``runs`` times each) or ``[layouts, runs]``.
    """
    if not isinstance(table, Mapping):
        raise SpecKeyError(
            source, "[layouts] must be a table of domain = count and runs", ("layouts",)
        )
    if not table:
        return {}
    _check_keys(table, ("runs", *layout_pools.POOL_DOMAINS), source, "[layouts]", ("layouts",))
    runs = None
    if "runs" in table:
        runs = _get_int(table, "runs", source, minimum=1, section="layouts", maximum=MAX_RUNS)
    out: dict[str, tuple[int, int]] = {}
    for domain in layout_pools.POOL_DOMAINS:  # the paper's order, whatever the file's
        if domain not in table:
            continue
        if domain not in domains:
            raise SpecKeyError(
                source,
                f"[layouts] {domain!r} is not one of the spec's domains; add it to "
                "'domains' (its committed map is what the layouts are compared with)",
                ("layouts", domain),
            )
        value = table[domain]
        if isinstance(value, list):
            if len(value) != 2:
                raise SpecKeyError(
                    source,
                    f"[layouts] {domain!r} must be a count or [layouts, runs], got {value!r}",
                    ("layouts", domain),
                )
            pair = {"layouts": value[0], "runs": value[1]}
            at = ("layouts", domain)
            count = _get_int(
                pair, "layouts", source, minimum=1, section=f"layouts] [{domain}", path=at
            )
            domain_runs = _get_int(
                pair, "runs", source, 1, section=f"layouts] [{domain}", maximum=MAX_RUNS, path=at
            )
        else:
            count = _get_int(table, domain, source, minimum=1, section="layouts")
            if runs is None:
                raise SpecKeyError(
                    source,
                    "[layouts] needs 'runs' (runs per layout and algorithm) or "
                    f"{domain} = [layouts, runs]",
                    ("layouts", domain),
                )
            domain_runs = runs
        size = layout_pools.pool_size(domain)
        if count > size:
            raise SpecKeyError(
                source,
                f"[layouts] {domain!r} asks for {count} layouts, its pool has {size}",
                ("layouts", domain),
            )
        out[domain] = (count, domain_runs)
    if not out:
        raise SpecKeyError(
            source,
            f"[layouts] names no domain; pools: {', '.join(layout_pools.POOL_DOMAINS)}",
            ("layouts",),
        )
    return out


def _sweep_entries(data: Mapping[str, Any], runs: int, source: str) -> tuple[tuple[str, ...], int]:
    """The [sweep] table's entries (one per value of each listed learning parameter, the others
    at their [learning] values: one parameter at a time, not a grid) and their runs."""
    table = data["sweep"]
    if not isinstance(table, Mapping):
        raise SpecKeyError(source, "[sweep] must be a table", ("sweep",))
    algorithm = _get_str(table, "algorithm", source, "sarsa_lambda", ("sweep", "algorithm"))
    if algorithm not in SWEEP_ALGORITHMS:
        raise SpecKeyError(
            source,
            f"[sweep] algorithm must be one of {', '.join(SWEEP_ALGORITHMS)}, got {algorithm!r}",
            ("sweep", "algorithm"),
        )
    sweep_runs = runs
    if "runs" in table:
        sweep_runs = _get_int(table, "runs", source, minimum=1, maximum=MAX_RUNS, section="sweep")
    fields = [f.name for f in dataclasses.fields(LearningParams) if f.name != "episodes"]
    keys = [k for k in table if k not in ("algorithm", "runs")]
    if not keys:
        raise SpecKeyError(
            source, f"[sweep] needs a parameter to sweep, one of {fields}", ("sweep",)
        )
    base = _resolve_params(
        data.get("learning", {}), LearningParams, "learning", source, ("episodes",)
    )
    names: list[str] = []
    for key in keys:
        values = table[key]
        if key not in fields:
            raise SpecKeyError(
                source,
                f"[sweep] unknown key {key!r}; allowed: algorithm, runs, {', '.join(fields)}",
                ("sweep", key),
            )
        if not isinstance(values, list) or not values:
            raise SpecKeyError(
                source, f"[sweep] {key} must be a non-empty list of values", ("sweep", key)
            )
        try:  # a sweep of a parameter its learner never reads would give equal entries
            check_parameters_apply(algorithm, [key])
        except LandmarkRLError as error:
            raise SpecKeyError(source, f"[sweep] {error}", ("sweep", key)) from None
        for value in values:
            coerced = _coerce(value, getattr(LearningParams(), key), "sweep", key, source)
            try:
                LearningParams(**{**base, key: coerced})
            except LandmarkRLError as error:
                raise SpecKeyError(source, f"[sweep] {error}", ("sweep", key)) from None
            name = sweep_entry_name(algorithm, key, coerced)
            try:
                check_safe_name(name, f"[sweep] {key} value")
            except LandmarkRLError as error:
                raise SpecKeyError(source, str(error), ("sweep", key)) from None
            if name in names:
                raise SpecKeyError(source, f"[sweep] {key} lists {value!r} twice", ("sweep", key))
            names.append(name)
    return tuple(names), sweep_runs


def _episodes_key(domain: str) -> str:
    """The layout a domain names, for matching [episodes] keys: a MiniGrid name without its cap
    (``_max<N>``), which changes whether a model is built, never which one."""
    from landmark_rl.domains.minigrid import NAME_PREFIX

    if domain.startswith(NAME_PREFIX):
        return re.sub(r"_max[0-9]+$", "", domain)
    return domain


def _written_domains(data: Mapping[str, Any], domains: tuple[str, ...]) -> list[str]:
    """The spec's domains as the user wrote them (a TARGET rather than its domain name)."""
    raw = data.get("domains")
    if isinstance(raw, list) and len(raw) == len(domains) and all(isinstance(d, str) for d in raw):
        return list(raw)
    return list(domains)


def _hashed_names(values: Mapping[str, Any]) -> dict[str, Any]:
    """``values`` with renamed fields under the names the hash has always used, sorted."""
    return dict(sorted((HASHED_NAMES.get(k, k), v) for k, v in values.items()))


def _renamed_keys(table: Any, source: str) -> Any:
    """A [discovery] table with former key names replaced by the current ones (one warning
    each); giving both names is an error."""
    if not isinstance(table, Mapping) or not any(k in table for k in RENAMED_DISCOVERY_KEYS):
        return table
    out = dict(table)
    for old, new in RENAMED_DISCOVERY_KEYS.items():
        if old in out:
            if new in out:
                raise SpecKeyError(
                    source, f"[discovery] gives both {new!r} and {old!r}", ("discovery", old)
                )
            warnings.warn(
                f"{source}: [discovery] {old!r} is deprecated, use {new!r} (same meaning)",
                FutureWarning,
                stacklevel=2,
            )
            out[new] = out.pop(old)
    return out


def _check_keys(
    table: Mapping[str, Any],
    allowed: tuple[str, ...] | Any,
    source: str,
    where: str,
    path: tuple[str, ...] = (),
) -> None:
    """Refuse a key of ``table`` (at ``path`` in the spec, named ``where``) not in ``allowed``."""
    allowed = tuple(allowed)
    for key in table:
        if key not in allowed:
            raise SpecKeyError(
                source,
                f"unknown key {key!r} in {where}; allowed: {', '.join(allowed)}",
                (*path, key),
            )


def _get_str(
    data: Mapping[str, Any],
    key: str,
    source: str,
    default: str,
    path: tuple[str, ...] | None = None,
) -> str:
    value = data.get(key, default)
    if not isinstance(value, str):
        raise SpecKeyError(source, f"{key!r} must be a string, got {value!r}", path or (key,))
    return value


def _get_int(
    data: Mapping[str, Any],
    key: str,
    source: str,
    minimum: int,
    section: str | None = None,
    maximum: int | None = None,
    path: tuple[str, ...] | None = None,
) -> int:
    """``data[key]`` checked as an integer in [minimum, maximum]; ``path`` is where the spec
    wrote it (default: ``section``, then ``key``)."""
    value = data[key]
    where = f"[{section}] {key!r}" if section else repr(key)
    if path is None:
        path = (section, key) if section else (key,)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise SpecKeyError(source, f"{where} must be an integer >= {minimum}, got {value!r}", path)
    if maximum is not None and value > maximum:
        raise SpecKeyError(
            source,
            f"{where} is {value}, more than the cap {maximum} (runs are stored one file each)",
            path,
        )
    return value


def _is_name_list(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, str) for v in value)


def _shown(value: Any, limit: int = 60) -> str:
    """A TOML value as a message shows it: its repr, cut at ``limit`` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _refuse_single_run_presets(value: Any, source: str) -> None:
    """A preset of ``DiscoveryParams`` that has no sweep entries (``history``) is named as such:
    it runs with ``landmark-rl run --discovery-preset`` and the benchmarks, not in a sweep."""
    for name in value if isinstance(value, list) else ():
        if isinstance(name, str) and name in PRESETS and name not in DISCOVERY_PRESETS:
            raise SpecKeyError(
                source,
                f"'discovery_presets' has {name!r}, a preset without sweep entries (no "
                f"<algorithm>_{name} in the algorithm table); sweeps run: "
                f"{', '.join(DISCOVERY_PRESETS)}; run it with 'landmark-rl run "
                f"--discovery-preset {name}' or benchmarks/discovery_presets.py",
                ("discovery_presets",),
                name,
            )


def _get_names(
    data: Mapping[str, Any], key: str, allowed: tuple[str, ...], source: str
) -> tuple[str, ...]:
    value = data[key]
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise SpecKeyError(
            source, f"{key!r} must be a non-empty list of names from: {', '.join(allowed)}", (key,)
        )
    for name in value:
        if name not in allowed:
            raise SpecKeyError(
                source,
                f"{key!r} has unknown name {name!r}; allowed: {', '.join(allowed)}",
                (key,),
                name,
            )
    if len(set(value)) != len(value):
        dup = next(v for i, v in enumerate(value) if v in value[:i])
        raise SpecKeyError(source, f"{key!r} lists {dup!r} twice", (key,), dup, occurrence=2)
    return tuple(value)


def _resolve_params(
    table: Any, cls: type | None, section: str, source: str, exclude: tuple[str, ...] = ()
) -> dict[str, Any]:
    """Check a parameter table against a dataclass and return every field's value.

    Fields in ``exclude`` are set elsewhere in the spec (the episode count comes from [episodes])
    and are neither accepted nor stored.

    Without the dataclass (its module not importable) the table is kept as given, so specs can
    still be parsed and hashed; the runner refuses to run such a spec.
    """
    if not isinstance(table, Mapping):
        raise SpecKeyError(source, f"[{section}] must be a table", (section,))
    for key in exclude:
        if key in table:
            raise SpecKeyError(
                source,
                f"[{section}] {key!r} is not allowed here; set it in the [{key}] table",
                (section, key),
            )
    if cls is None:
        return {k: _plain(table[k], section, k, source) for k in sorted(table)}
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init and f.name not in exclude}
    _check_keys(table, tuple(fields), source, f"[{section}]", (section,))
    resolved: dict[str, Any] = {}
    for name, fld in fields.items():
        default = _field_default(fld)
        if name in table:
            resolved[name] = _coerce(table[name], default, section, name, source)
        elif default is not dataclasses.MISSING:
            resolved[name] = _plain(default, section, name, source)
        else:
            raise SpecKeyError(source, f"[{section}] needs a value for {name!r}", (section,))
    try:
        cls(**resolved)
    except (TypeError, ValueError) as error:  # LandmarkRLError is a ValueError
        # The dataclass's message starts with the field it refuses (``alpha must lie in …``).
        named = next((k for k in table if re.match(rf"{re.escape(k)}\b", str(error))), None)
        path = (section, named) if named is not None else (section,)
        raise SpecKeyError(source, f"[{section}] {error}", path) from None
    return resolved


def _field_default(fld: dataclasses.Field) -> Any:
    if fld.default is not dataclasses.MISSING:
        return fld.default
    if fld.default_factory is not dataclasses.MISSING:
        return fld.default_factory()
    return dataclasses.MISSING


def _coerce(value: Any, default: Any, section: str, key: str, source: str) -> Any:
    """Give ``value`` the type of the field's default (int -> float where a float is expected)."""
    where = f"[{section}] {key!r}"
    path = (section, key)
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise SpecKeyError(source, f"{where} must be true or false, got {value!r}", path)
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SpecKeyError(source, f"{where} must be a number, got {value!r}", path)
        value = float(value)
        if not math.isfinite(value):
            raise SpecKeyError(source, f"{where} must be finite, got {value!r}", path)
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise SpecKeyError(source, f"{where} must be an integer, got {value!r}", path)
        return value
    if isinstance(default, str) and not isinstance(value, str):
        raise SpecKeyError(source, f"{where} must be a string, got {value!r}", path)
    return _plain(value, section, key, source)


def _plain(value: Any, section: str, key: str, source: str) -> Any:
    """A JSON-able copy of a parameter value (tuples become lists)."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise SpecKeyError(
                source, f"[{section}] {key!r} must be finite, got {value!r}", (section, key)
            )
        return value
    if isinstance(value, (list, tuple)):
        return [_plain(v, section, key, source) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _plain(v, section, key, source) for k, v in sorted(value.items())}
    if hasattr(value, "value") and isinstance(value.value, (str, int)):  # enums
        return value.value
    raise SpecKeyError(
        source, f"[{section}] {key!r} has an unsupported value {value!r}", (section, key)
    )


def dumps_toml(data: Mapping[str, Any]) -> str:
    """Minimal TOML writer for spec-shaped data (scalars, lists of scalars, one level of tables)."""

    def scalar(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, str):
            return json.dumps(v, ensure_ascii=False)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(scalar(x) for x in v) + "]"
        raise TypeError(f"cannot write {v!r} as TOML")

    def key(k: str) -> str:  # a bare key where TOML allows one, else a quoted one
        return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k, ensure_ascii=False)

    lines = [f"{key(k)} = {scalar(v)}" for k, v in data.items() if not isinstance(v, Mapping)]
    for k, v in data.items():
        if isinstance(v, Mapping):
            lines += ["", f"[{key(k)}]"] + [
                f"{key(kk)} = {scalar(vv)}" for kk, vv in v.items() if vv is not None
            ]
    return "\n".join(lines) + "\n"
