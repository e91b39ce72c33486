"""Plug-in algorithms: your own learner beside the paper's in an experiment spec.

A spec's ``algorithms`` may name, besides the built-in entries, a plug-in as

- ``"module:function"``: ``function`` of an importable ``module`` (installed, or on
  ``PYTHONPATH``); its table entry is named ``function``;
- the name of an entry point of the group ``landmark_rl.algorithms`` (in a package's
  ``pyproject.toml``: ``[project.entry-points."landmark_rl.algorithms"] my_rule =
  "my_pkg.rules:my_rule"``); its table entry is that name.

The plug-in's signature::

    def my_rule(model, *, params, episodes, rng, seed) -> Mapping | object

with ``model`` the :class:`~landmark_rl.model.FinitePOMDP` of the run's domain, ``params`` the
spec's :class:`~landmark_rl.agents.LearningParams` (α, γ, λ, ε schedule — ``params.epsilons
(episodes)`` — and ``max_steps``), ``episodes`` the run's episode count, ``rng`` a
``numpy.random.Generator`` of the run's seed sequence and ``seed`` that
``numpy.random.SeedSequence`` itself (the run's address: root seed and spawn key, so the run is
reproducible as every built-in run is; draw every random number from ``rng`` or from generators
spawned of ``seed``). It returns (as mapping keys or attributes):

- ``steps``: int ≥ 0, one per episode — actions taken in each episode (required);
- ``returns``: finite float, one per episode — undiscounted return of each episode (required);
- ``success``: bool, one per episode (optional; default: ``steps < params.max_steps``);
- ``q``: (O, A) float Q table whose greedy policy the run's greedy evaluation plays (optional;
  default zeros: every action ties, and the evaluation breaks ties uniformly at random);
- ``landmarks``: observation indices the plug-in identified (optional; they are stored with the
  run, and the report's identification table scores them against the ground truth: precision
  and recall, goal observations left out, as for MDD and DDCF).
"""

from __future__ import annotations

import hashlib
import inspect
import pkgutil
import re
import time
from collections.abc import Callable, Mapping
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP

#: The entry-point group plug-in packages register their algorithms in.
ENTRY_POINT_GROUP = "landmark_rl.algorithms"
_REFERENCE_RE = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*:[A-Za-z_]\w*")


def is_plugin_reference(name: str) -> bool:
    """Whether an ``algorithms`` entry has the form ``module:function``."""
    return ":" in name


def plugin_entry_name(reference: str) -> str:
    """The table entry of a plug-in: ``function`` of ``module:function``, else the entry point's
    name."""
    return reference.rpartition(":")[2] if is_plugin_reference(reference) else reference


def entry_point_names() -> tuple[str, ...]:
    """The names registered under :data:`ENTRY_POINT_GROUP` by installed distributions."""
    from importlib.metadata import entry_points

    return tuple(sorted(ep.name for ep in entry_points(group=ENTRY_POINT_GROUP)))


def plugin_fingerprint(reference: str) -> str:
    """SHA-256 (16 hex digits) of the source file of the module that defines a plug-in's
    function, so that a spec hash changes when the plug-in's code does; ``"unknown"`` when the
    function has no readable source file (a compiled extension, say)."""
    function = resolve_plugin(reference)
    try:
        source = inspect.getsourcefile(function)
        data = Path(source).read_bytes() if source else None
    except (TypeError, OSError):
        data = None
    return "unknown" if data is None else hashlib.sha256(data).hexdigest()[:16]


@cache
def resolve_plugin(reference: str) -> Callable[..., Any]:
    """The function a plug-in reference names.

    Raises:
        LandmarkRLError: malformed reference, module not importable, no such function, not
            callable (one line).
    """
    if is_plugin_reference(reference):
        if not _REFERENCE_RE.fullmatch(reference):
            raise LandmarkRLError(
                f"plug-in {reference!r}: expected module:function (a dotted module name, a "
                "function name)"
            )
        module_name, _, function = reference.partition(":")
        try:
            module = pkgutil.resolve_name(module_name)
        except Exception as error:  # its import runs the plug-in's code: any failure is its own
            detail = (str(error).splitlines() or [""])[0]
            raise LandmarkRLError(
                f"plug-in {reference!r}: cannot import module {module_name!r} "
                f"({type(error).__name__}: {detail}); install it or put it on PYTHONPATH"
            ) from None
        value = getattr(module, function, None)
        if value is None:
            raise LandmarkRLError(
                f"plug-in {reference!r}: module {module_name!r} has no {function!r}"
            )
    else:
        from importlib.metadata import entry_points

        found = [ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == reference]
        if not found:
            raise LandmarkRLError(f"plug-in {reference!r}: no entry point of {ENTRY_POINT_GROUP}")
        try:
            value = found[0].load()
        except Exception as error:
            detail = (str(error).splitlines() or [""])[0]
            raise LandmarkRLError(
                f"plug-in {reference!r}: entry point {found[0].value!r} does not load "
                f"({type(error).__name__}: {detail})"
            ) from None
    if not callable(value):
        raise LandmarkRLError(f"plug-in {reference!r}: {type(value).__name__} is not callable")
    return value


def _field(output: Any, key: str) -> Any:
    if isinstance(output, Mapping):
        return output.get(key)
    return getattr(output, key, None)


def _per_episode(reference: str, output: Any, key: str, kind: type, episodes: int) -> Any:
    value = _field(output, key)
    if value is None:
        return None
    array = np.asarray(value)
    if array.shape != (episodes,):
        raise LandmarkRLError(
            f"plug-in {reference!r}: {key!r} must have one value per episode ({episodes}), "
            f"got shape {array.shape}"
        )
    try:
        return array.astype(kind, casting="same_kind" if kind is not bool else "unsafe")
    except TypeError:
        raise LandmarkRLError(
            f"plug-in {reference!r}: {key!r} must hold {kind.__name__} values"
        ) from None


def identification_scores(model: FinitePOMDP, landmarks: np.ndarray) -> dict[str, float]:
    """Precision and recall of a plug-in's identified landmarks against the model's ground truth,
    goal observations left out and kept (the fields of the built-in identifiers' stats that the
    report's identification table reads)."""
    from landmark_rl.discovery.identify import precision_recall

    truth_all = np.asarray(model.landmark_observations, dtype=np.int64)
    goals = np.asarray(model.goal_observations, dtype=np.int64)
    found_all = np.asarray(landmarks, dtype=np.int64)
    precision, recall = precision_recall(
        np.setdiff1d(found_all, goals), np.setdiff1d(truth_all, goals)
    )
    precision_g, recall_g = precision_recall(found_all, truth_all)
    return {
        "precision": precision,
        "recall": recall,
        "precision_with_goals": precision_g,
        "recall_with_goals": recall_g,
    }


def run_plugin(
    reference: str,
    model: FinitePOMDP,
    *,
    params: Any,
    episodes: int,
    seed: np.random.SeedSequence,
) -> Any:
    """Call a plug-in on one run and return its :class:`~landmark_rl.agents.LearningResult`
    (its greedy evaluation plays the returned ``q``, as a built-in's does).

    Raises:
        LandmarkRLError: the plug-in cannot be resolved or its output breaks the documented
            signature (module docstring).
    """
    from landmark_rl.agents.api import LearningResult, _kernel_evaluator

    function = resolve_plugin(reference)
    params = params.replace(episodes=episodes)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    output = function(
        model, params=params, episodes=episodes, rng=np.random.default_rng(seed), seed=seed
    )
    cpu = time.process_time() - cpu0
    steps = _per_episode(reference, output, "steps", np.int64, episodes)
    returns = _per_episode(reference, output, "returns", np.float64, episodes)
    if steps is None or returns is None:
        raise LandmarkRLError(f"plug-in {reference!r}: must return 'steps' and 'returns'")
    if steps.size and int(steps.min()) < 0:
        raise LandmarkRLError(
            f"plug-in {reference!r}: 'steps' must be counts >= 0, got {int(steps.min())}"
        )
    if not np.isfinite(returns).all():
        raise LandmarkRLError(f"plug-in {reference!r}: 'returns' must be finite numbers")
    success = _per_episode(reference, output, "success", bool, episodes)
    if success is None:
        success = steps < params.max_steps
    shape = (model.n_observations, model.n_actions)
    q_value = _field(output, "q")
    q = np.zeros(shape) if q_value is None else np.asarray(q_value, dtype=np.float64)
    if q.shape != shape:
        raise LandmarkRLError(f"plug-in {reference!r}: 'q' must have shape {shape}, got {q.shape}")
    if not np.isfinite(q).all():
        raise LandmarkRLError(f"plug-in {reference!r}: 'q' must hold finite numbers")
    landmark_value = _field(output, "landmarks")
    landmarks = np.unique(np.asarray(landmark_value if landmark_value is not None else [], int))
    if landmarks.size and not (0 <= landmarks.min() and landmarks.max() < model.n_observations):
        raise LandmarkRLError(
            f"plug-in {reference!r}: 'landmarks' must be observation indices "
            f"0..{model.n_observations - 1}"
        )
    return LearningResult(
        discovery=None if landmark_value is None else identification_scores(model, landmarks),
        domain=model.name,
        algorithm=plugin_entry_name(reference),
        episodes=episodes,
        seed={"entropy": seed.entropy, "spawn_key": [int(k) for k in seed.spawn_key]},
        params=params,
        steps=steps,
        returns=returns,
        q=q,
        greedy_policy=np.argmax(q, axis=1).astype(np.int64),
        landmarks=landmarks.astype(np.int64),
        landmark_episodes={},
        wall_seconds=time.perf_counter() - wall0,
        learning_cpu_seconds=cpu,
        success=np.asarray(success, dtype=bool),
        evaluator=_kernel_evaluator(model, q.copy(), params),
    )
