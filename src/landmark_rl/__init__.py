"""landmark-rl: Sarsa(λ), SarsaLandmark and automatic landmark discovery on finite POMDPs."""

import importlib as _importlib

from landmark_rl.env import register_domains as _register_domains

# Registration stores entry-point strings only (no model is built); it makes
# gymnasium.make("landmark_rl/FourRooms-v0") work after `import landmark_rl`.
_register_domains()

#: Names re-exported lazily from subpackages, so that ``import landmark_rl`` stays light.
_LAZY_EXPORTS = {
    "learn": "landmark_rl.agents",
    "LearningParams": "landmark_rl.agents",
    "LearningResult": "landmark_rl.agents",
    "load_result": "landmark_rl.agents",
}


#: Subpackages reachable as attributes (``lrl.io.read_pomdp``) without importing them up front.
_LAZY_SUBMODULES = frozenset(
    {
        "agents",
        "baselines",
        "discovery",
        "domains",
        "env",
        "experiments",
        "figures",
        "io",
        "model",
        "report",
    }
)


def __getattr__(name: str):
    if name == "__version__":  # the installed distribution's, as ``landmark-rl --version``
        from importlib.metadata import PackageNotFoundError, version

        try:
            return version("landmark-rl")
        except PackageNotFoundError:  # a source tree on sys.path, not installed
            return "unknown"
    if name in _LAZY_SUBMODULES:
        return _importlib.import_module(f"landmark_rl.{name}")
    module = _LAZY_EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'landmark_rl' has no attribute {name!r}")
    return getattr(_importlib.import_module(module), name)


def __dir__() -> list[str]:
    public = {n for n in globals() if not n.startswith("_")}
    return sorted(public | _LAZY_SUBMODULES | set(_LAZY_EXPORTS) | {"__version__"})
