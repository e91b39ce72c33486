"""Is numba's on-disk cache of the compiled kernels cold? (for a one-line notice before a run)

Every per-step loop is ``@njit(cache=True)``: the first run after an install compiles it (tens of
seconds) and writes the machine code to numba's cache (``__pycache__`` beside the module, or a
user-wide directory when that is not writable, or ``NUMBA_CACHE_DIR``); later runs load it in a
fraction of a second. :func:`cold_kernels` tells which compiled functions of the given modules
have neither been compiled in this process nor have a usable cache index (one whose source stamp
matches the module), so the command line can say why the first run is slow
(:func:`notify_if_cold`).
"""

from __future__ import annotations

import sys
from types import ModuleType
from typing import TextIO

from numba.core.registry import CPUDispatcher

# The modules whose dispatchers cold_kernels inspects (looked up in sys.modules by name).
import landmark_rl.agents.kernels
import landmark_rl.discovery.bag_terms
import landmark_rl.discovery.dd_search
import landmark_rl.discovery.interaction_graph
import landmark_rl.model.kernel_layout  # noqa: F401

#: Modules whose compiled functions every learning run uses.
LEARNING_MODULES = ("landmark_rl.model.kernel_layout", "landmark_rl.agents.kernels")
#: Modules the baselines add (``sarsa_window``, ``qmdp``).
BASELINE_MODULES = (
    "landmark_rl.agents.history",
    "landmark_rl.agents.qmdp",
    "landmark_rl.agents.continuous_window",
)
#: Module the learners beyond trace cutting add (Q(λ), landmark memory, shaping).
BEYOND_MODULES = ("landmark_rl.agents.beyond_kernel",)
#: Modules the discovery algorithms add.
DISCOVERY_MODULES = (
    "landmark_rl.discovery.dd_search",
    "landmark_rl.discovery.interaction_graph",
    "landmark_rl.discovery.bag_terms",
)

NOTICE = "compiling kernels (once; later runs load them from numba's cache)…"


def cold_kernels(modules: tuple[str, ...] = LEARNING_MODULES) -> list[str]:
    """The modules among ``modules`` whose compiled functions would all compile on first call.

    A function is warm when it has a signature compiled in this process or an entry in its
    cache index (numba drops the index when the module's source changed). A module is cold when
    none of its cached functions is warm: helpers that are only called from other compiled
    functions never get an index of their own, so one warm function (an entry point) means the
    module's code is in the cache. Anything this check cannot read (a numba without these
    internals) counts as warm: the notice is a hint, never an error.
    """
    cold = []
    for name in modules:
        module = _module(name)
        dispatchers = [
            value
            for value in vars(module).values()
            if isinstance(value, CPUDispatcher) and value.__module__ == name
        ]
        if dispatchers and not any(_is_warm(d) for d in dispatchers):
            cold.append(name)
    return cold


def _module(name: str) -> ModuleType:
    """The module of a name of :data:`LEARNING_MODULES` or :data:`DISCOVERY_MODULES`."""
    return sys.modules[name]


def _is_warm(dispatcher) -> bool:
    if dispatcher.signatures:
        return True
    try:
        return bool(dispatcher._cache._cache_file._load_index())  # numba internals (0.60+)
    except Exception:  # unknown cache layout: assume warm
        return True


def notify_if_cold(
    modules: tuple[str, ...] = LEARNING_MODULES, stream: TextIO | None = None
) -> bool:
    """Print :data:`NOTICE` on ``stream`` (stderr) when any kernel of ``modules`` is cold."""
    if not cold_kernels(modules):
        return False
    print(NOTICE, file=sys.stderr if stream is None else stream, flush=True)
    return True
