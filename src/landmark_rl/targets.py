"""What a TARGET names — a paper domain, a grid-map file, a ``.POMDP`` file, a generated map
(``generate:<kind>?seed=N``), a tabular Gymnasium env (``gym:<id>[?observe=f]``) or a MiniGrid
layout (``minigrid:<env-id>?seed=N``) — read in one place.

:func:`load_target` is the one reader: the command line's model targets, :func:`learn` and the
experiment specs (:func:`spec_domain`, which also gives each target the domain name a spec stores
it under) all go through it.

The command line's TARGET and a string given to :func:`landmark_rl.agents.learn` mean the same
(docs/decisions.md#load-target). This module sits above :mod:`landmark_rl.domains` and
:mod:`landmark_rl.io`, the two readers it chooses between; the argparse options of ``.POMDP``
files are in :mod:`landmark_rl.cli.options`.
"""

from __future__ import annotations

import errno
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from landmark_rl import domains
from landmark_rl.domains import gym_tabular
from landmark_rl.domains.generator import KINDS as GENERATOR_KINDS
from landmark_rl.domains.generator import generate
from landmark_rl.errors import LandmarkRLError, PomdpFileError
from landmark_rl.files import is_safe_name
from landmark_rl.io.reader import read_pomdp
from landmark_rl.model import FinitePOMDP

#: Suffix of the grid-map files of :func:`landmark_rl.domains.load_map` (docs/map-format.md).
MAP_SUFFIX = ".map"
#: Prefix of a generated-map TARGET, ``generate:<kind>?seed=N``
#: (:mod:`landmark_rl.domains.generator`).
GENERATE_PREFIX = "generate:"
GYM_PREFIX = "gym:"
#: Every form a TARGET may take, for messages that list them.
TARGET_FORMS = (
    "a .map file",
    "a .POMDP file",
    f"generate:<kind>?seed=N (kind: {'|'.join(GENERATOR_KINDS)})",
    "gym:<id>[?observe=...] (a tabular env such as FrozenLake-v1, Taxi-v4, CliffWalking-v1; "
    "in specs also a continuous one, docs/continuous.md)",
    "minigrid:<env-id>[?seed=N&direction=0|1&actions=auto|all&max_states=N]",
)


#: Gymnasium's environment id: ``[namespace/]name[-vN]`` (gymnasium.envs.registration).
_GYM_ID_RE = re.compile(r"(?:[\w:.-]+/)?[\w.-]+?(?:-v\d+)?")
_MODULE_RE = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*")


@lru_cache(maxsize=1)
def _distribution_packages() -> frozenset[str]:
    from importlib.metadata import packages_distributions

    return frozenset(packages_distributions())


def check_gym_id(env_id: str) -> str:
    """``env_id`` unchanged when ``gymnasium.make`` may be given it, else LandmarkRLError.

    ``module:EnvId`` makes gymnasium import ``module`` first (to register its environments):
    that import runs the module's code, so it is allowed only for a module of an installed
    distribution (not the standard library, not a file of the current folder) and only when the
    rest is a well-formed id; nothing is imported before the id has been checked.
    """
    module, sep, name = env_id.partition(":")
    if not sep:
        module, name = "", env_id
    if not name or ":" in name or not _GYM_ID_RE.fullmatch(name):
        raise LandmarkRLError(
            f"TARGET gym:{env_id}: expected gym:[module:][namespace/]Name[-vN], e.g. "
            "gym:CliffWalking-v1"
        )
    if sep:
        top = module.split(".")[0]
        if not _MODULE_RE.fullmatch(module) or top not in _distribution_packages():
            raise LandmarkRLError(
                f"TARGET gym:{env_id}: {module!r} is not a module of an installed distribution; "
                "gym:module:Id imports only such modules (to register their environments)"
            )
    return env_id


def is_pomdp_path(target: str) -> bool:
    """True when ``target`` names a ``.POMDP`` file: by suffix (any case), or an existing file
    that is not a map file (``.map``)."""
    path = Path(target)
    if path.suffix.lower() == MAP_SUFFIX:
        return False
    # os.path.isfile: False, not OSError, for a name too long to look up.
    return path.suffix.lower() == ".pomdp" or os.path.isfile(path)


def parse_generate(target: str) -> tuple[str, int]:
    """(kind, seed) of a ``generate:<kind>?seed=N`` TARGET (seed 0 when left out)."""
    body = target[len(GENERATE_PREFIX) :]
    kind, _, query = body.partition("?")
    seed: int | None = None
    for item in filter(None, query.split("&")):
        key, sep, value = item.partition("=")
        # str.isdigit() also accepts superscripts and other digits int() refuses.
        if key != "seed" or not sep or not re.fullmatch(r"[0-9]+", value):
            raise LandmarkRLError(
                f"TARGET {target}: option {item!r}: expected seed=N (an integer >= 0)"
            )
        if seed is not None:
            raise LandmarkRLError(f"TARGET {target}: option seed given twice")
        seed = int(value)
    if kind not in GENERATOR_KINDS:
        raise LandmarkRLError(
            f"TARGET {target}: kind {kind!r}: expected one of {', '.join(GENERATOR_KINDS)}"
        )
    return kind, seed or 0


def gym_model(target: str) -> FinitePOMDP:
    """The compiled model of a tabular ``gym:<id>[?observe=f]`` TARGET
    (:mod:`landmark_rl.domains.gym_tabular`), or LandmarkRLError for any other env."""
    env_id = target[len(GYM_PREFIX) :].partition("?")[0]
    check_gym_id(env_id)
    if not is_tabular_gym(target):
        # A live environment without a model has no landmarks to list and nothing to draw.
        raise LandmarkRLError(
            f"TARGET {target}: this needs a model target (a domain name, a .map or .POMDP file, "
            "generate:<kind>, minigrid:<env-id> or a gym:<id> with a tabular model P such as "
            "FrozenLake-v1); other gym:<id> targets are for run and learn() only"
        )
    return gym_tabular.load(target)


@lru_cache(maxsize=64)
def is_tabular_gym(target: str) -> bool:
    """Whether a ``gym:<id>`` TARGET's env carries a tabular model ``P`` (made once to look)."""
    import gymnasium

    env_id = target[len(GYM_PREFIX) :].partition("?")[0]
    check_gym_id(env_id)
    if env_id.startswith("landmark_rl/"):  # the package's own envs: their model is a domain
        return False
    try:
        env = gymnasium.make(env_id)
    except gymnasium.error.Error as error:
        raise LandmarkRLError(f"TARGET {GYM_PREFIX}{env_id}: {error}") from None
    try:
        return gym_tabular.is_tabular_env(env)
    finally:
        env.close()


def load_target(target: str, pomdp_options: Mapping[str, Any] | None = None) -> FinitePOMDP:
    """The model a TARGET names: a domain name, a map file, a ``.POMDP`` file, a generated map,
    a tabular Gymnasium env or a MiniGrid layout.

    ``gym:<id>[?observe=state|row|col]`` is the tabular model ``P`` of a Gymnasium env compiled by
    :mod:`landmark_rl.domains.gym_tabular` (an env without one is refused: it has no model);
    ``generate:<kind>?seed=N`` is :func:`landmark_rl.domains.generator.generate`'s layout, and
    the domain names ``gen_<kind>_<N>`` and ``tabular_<id>[+observe_<f>]`` a spec gives them name
    the same models.
    A name of :data:`landmark_rl.domains.DOMAIN_NAMES` wins over a file of that name; a path
    ending in ``.map`` is read by :func:`landmark_rl.domains.load_map`; a path ending in
    ``.POMDP`` (any case), or any other existing file, by :func:`read_pomdp` with
    ``pomdp_options`` (its keyword arguments). Anything else is looked up as a domain name, so a
    typo gives the list of known domains. ``minigrid:<env-id>[?seed=N&...]`` (and its domain name
    ``minigrid_<env-id>_seed<N>``) is one MiniGrid layout compiled by
    :mod:`landmark_rl.domains.minigrid`. ``<domain>_layout_<index>`` is a member of a domain's
    pool of Table-1-exact layouts (:mod:`landmark_rl.domains.layout_pools`).
    """
    if domains.minigrid.is_minigrid_name(target):
        try:
            return domains.load_domain(target)
        except LandmarkRLError:
            raise
        except Exception as error:  # an optional dependency of one MiniGrid env
            if isinstance(error, ImportError) or type(error).__name__ == "DependencyNotInstalled":
                message = (str(error).splitlines() or [type(error).__name__])[0]
                raise LandmarkRLError(f"TARGET {target}: {message}") from None
            raise
    if target.startswith(GYM_PREFIX):
        return gym_model(target)
    if target.startswith(GENERATE_PREFIX):
        return generate(*parse_generate(target))
    if (
        target in domains.DOMAIN_NAMES
        or domains.layout_pools.is_layout_name(target)
        or target.startswith(gym_tabular.NAME_PREFIX)
        or re.fullmatch(r"gen_[a-z_]+_[0-9]+", target)
    ):
        # A spec's domain names of generated maps and tabular envs name the same models.
        return domains.load_domain(target)
    if Path(target).suffix.lower() == MAP_SUFFIX:
        return domains.load_map(target)
    if Path(target).suffix.lower() == ".npz" and os.path.isfile(target):
        # Read as a .POMDP file, a saved result would fail on its zip bytes, quoted as garbage.
        raise LandmarkRLError(
            f"TARGET {target}: a result file (run --save), not a model; expected the TARGET it "
            f"was learned on (to evaluate the result: landmark-rl evaluate {target}, or "
            "load_result)"
        )
    if is_pomdp_path(target):
        try:
            return read_pomdp(target, **dict(pomdp_options or {}))
        except PomdpFileError as error:
            if Path(target).suffix.lower() == ".pomdp":
                raise
            # A map saved as notes.txt fails here with a line about POMDP statements.
            raise PomdpFileError(
                f"{error} (read as a .POMDP file: a map file must end in {MAP_SUFFIX})"
            ) from None
    if not target.strip():  # Path("") is the current folder, which is not what was meant
        raise LandmarkRLError(
            f"TARGET {target!r}: empty; expected a domain name "
            f"({', '.join(domains.DOMAIN_NAMES)}), a .map or .POMDP file, generate:<kind>, "
            "gym:<id> or minigrid:<env-id>"
        )
    if os.path.exists(target):  # os.path: False, not OSError, for a name too long
        what = (
            "a directory"
            if os.path.isdir(target)
            else "not a regular file (a FIFO, socket or device)"
        )
        raise LandmarkRLError(
            f"TARGET {target}: is {what}; expected a domain name "
            f"({', '.join(domains.DOMAIN_NAMES)}), a .map or .POMDP file, generate:<kind>, "
            "gym:<id> or minigrid:<env-id>"
        )
    raise LandmarkRLError(
        f"unknown domain {target!r}; expected one of {', '.join(domains.DOMAIN_NAMES)}, "
        + ", ".join(TARGET_FORMS)
    )


# ----------------------------------------------------------------------------- spec targets
#: Prefixes of the domain names a spec gives file targets (the store's directory names).
MAP_NAME_PREFIX = "map_"
POMDP_NAME_PREFIX = "pomdp_"


@dataclass(frozen=True)
class SpecDomain:
    """What one entry of a spec's ``domains`` stands for.

    Attributes:
        name: the domain name the spec, the store and the report use (a safe path component;
            the seed of a run depends on it, never on a file's content or place).
        target: the TARGET the model is read from by :func:`load_target` (a file target's
            absolute path), or ``None`` when the name itself is enough (a domain name, a
            MiniGrid layout, a generated map, a tabular env).
    """

    name: str
    target: str | None = None


def _file_name(prefix: str, path: Path) -> str:
    """``map_<stem>`` / ``pomdp_<stem>``: the stem with every character a path component may not
    hold replaced by ``_`` (so the name depends on the file's name only)."""
    stem = re.sub(r"[^A-Za-z0-9_.-]", "_", path.stem).strip(".")[:80] or "file"
    return prefix + stem.replace("..", "_")


def _not_a_file(path: Path) -> str:
    """Why ``path``, which is not a regular file, cannot be read as a model file."""
    if os.path.isdir(path):
        return f"{str(path)!r} is a directory; expected a regular file"
    if os.path.islink(path) and not os.path.exists(path):
        return f"{str(path)!r} is a symbolic link to nothing; expected a regular file"
    if os.path.exists(path):
        return f"{str(path)!r} is not a regular file (a FIFO, socket or device); expected one"
    try:
        os.lstat(path)
    except OSError as error:
        if error.errno == errno.ENAMETOOLONG:
            return f"{str(path)!r}: {error.strerror}"
    return f"no such file {str(path)!r}"


def spec_domain(entry: str, base_dir: str | Path) -> SpecDomain:
    """The :class:`SpecDomain` of a spec's ``domains`` entry (paths relative to ``base_dir``, the
    spec file's directory). Domain names, MiniGrid names and continuous ``gym:`` targets are
    left to the spec's own checks (``name`` unchanged, ``target`` ``None``).

    Raises:
        LandmarkRLError: a generated-map or tabular target is malformed; a file target does not
            exist.
    """
    if entry.startswith(GENERATE_PREFIX):
        kind, seed = parse_generate(entry)
        return SpecDomain(f"gen_{kind}_{seed}")
    if entry.startswith(GYM_PREFIX) and is_tabular_gym(entry):
        return SpecDomain(gym_tabular.parse_target(entry).name)
    if (
        entry in domains.DOMAIN_NAMES
        or entry.startswith(GYM_PREFIX)
        or domains.minigrid.is_minigrid_name(entry)
    ):
        return SpecDomain(entry)
    suffix = Path(entry).suffix.lower()
    if suffix not in (MAP_SUFFIX, ".pomdp"):
        return SpecDomain(entry)
    path = Path(entry)
    if not path.is_absolute():
        path = Path(base_dir) / path
    if not os.path.isfile(path):  # os.path: False, not OSError, for a name too long
        raise LandmarkRLError(f"domain {entry!r}: {_not_a_file(path)}")
    prefix = MAP_NAME_PREFIX if suffix == MAP_SUFFIX else POMDP_NAME_PREFIX
    name = _file_name(prefix, path)
    if not is_safe_name(name):  # pragma: no cover - _file_name only makes safe names
        raise LandmarkRLError(f"domain {entry!r}: cannot make a safe domain name of it")
    return SpecDomain(name, str(path.resolve()))
