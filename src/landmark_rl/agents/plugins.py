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

- ``steps``: int in [0, ``params.max_steps``], one per episode — actions taken in each episode
  (required; an episode is cut at ``max_steps``, as a built-in's is);
- ``returns``: finite float, one per episode — undiscounted return of each episode (required);
- ``success``: bool, one per episode (optional; default: ``steps < params.max_steps``);
- ``q``: (O, A) float Q table whose greedy policy the run's greedy evaluation plays (optional;
  default zeros: every action ties, and the evaluation breaks ties uniformly at random);
- ``landmarks``: observation indices the plug-in identified (optional; they are stored with the
  run, and the report's identification table scores them against the ground truth: precision
  and recall, goal observations left out, as for MDD and DDCF, and Figure 5 draws them);
- ``landmark_episodes``: mapping of those landmarks to the episode (0-based) after which each
  was identified (optional; the report's "When landmarks are identified" table and timeline
  figures read it; a landmark without an episode is counted there but has no episode).

An output that breaks this (wrong shape or dtype, steps above ``max_steps``, a non-finite
return, ...) is refused with one line naming the plug-in, the output and what was expected.
"""

from __future__ import annotations

import hashlib
import inspect
import pkgutil
import re
import time
import traceback
import warnings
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


def _array(reference: str, key: str, value: Any, expected: str) -> np.ndarray:
    """``value`` as an array; a ragged or non-numeric value is refused (one line)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # numpy's ragged-sequence warning: refuse it
            return np.asarray(value)
    except (ValueError, TypeError, Warning):
        raise LandmarkRLError(
            f"plug-in {reference!r}: {key!r} must be {expected}, got a ragged or mixed "
            f"{type(value).__name__}"
        ) from None


def _per_episode(
    reference: str, output: Any, key: str, kinds: str, expected: str, episodes: int
) -> np.ndarray | None:
    """A per-episode output of numpy kind in ``kinds`` (``None`` when the plug-in omitted it)."""
    value = _field(output, key)
    if value is None:
        return None
    what = f"{expected}, one per episode ({episodes})"
    array = _array(reference, key, value, what)
    if array.shape != (episodes,):
        raise LandmarkRLError(
            f"plug-in {reference!r}: {key!r} must be {what}, got shape {array.shape}"
        )
    if array.dtype.kind not in kinds:
        raise LandmarkRLError(
            f"plug-in {reference!r}: {key!r} must be {what}, got dtype {array.dtype}"
        )
    return array


def _validated_output(
    reference: str, output: Any, model: FinitePOMDP, params: Any, episodes: int
) -> dict[str, Any]:
    """The plug-in's outputs checked against the documented signature (module docstring), as
    the arrays a run record stores.

    Raises:
        LandmarkRLError: one line naming the plug-in, the output and what was expected.
    """
    name = f"plug-in {reference!r}"
    max_steps = int(params.max_steps)
    steps = _per_episode(
        reference, output, "steps", "iu", f"integers in [0, max_steps = {max_steps}]", episodes
    )
    returns = _per_episode(reference, output, "returns", "iuf", "finite numbers", episodes)
    if steps is None or returns is None:
        raise LandmarkRLError(f"{name}: must return 'steps' and 'returns'")
    if steps.size and int(steps.min()) < 0:
        raise LandmarkRLError(f"{name}: 'steps' must be counts >= 0, got {int(steps.min())}")
    if steps.size and int(steps.max()) > max_steps:
        episode = int(np.argmax(steps > max_steps))
        raise LandmarkRLError(
            f"{name}: 'steps' must be at most max_steps = {max_steps} (an episode is cut "
            f"there), got {int(steps[episode])} in episode {episode}"
        )
    returns = returns.astype(np.float64)
    if not np.isfinite(returns).all():
        raise LandmarkRLError(f"{name}: 'returns' must be finite numbers")
    success = _per_episode(reference, output, "success", "biu", "booleans", episodes)
    if success is None:
        success = steps < max_steps
    elif success.dtype.kind != "b" and not np.isin(success, (0, 1)).all():
        raise LandmarkRLError(f"{name}: 'success' must be booleans (or 0/1), one per episode")
    shape = (model.n_observations, model.n_actions)
    q_value = _field(output, "q")
    if q_value is None:
        q = np.zeros(shape)
    else:
        q = _array(reference, "q", q_value, f"an {shape} array of finite numbers")
        if q.shape != shape or q.dtype.kind not in "biuf":
            got = f"shape {q.shape}" if q.shape != shape else f"dtype {q.dtype}"
            raise LandmarkRLError(f"{name}: 'q' must be a {shape} float array, got {got}")
        q = q.astype(np.float64)
    if not np.isfinite(q).all():
        raise LandmarkRLError(f"{name}: 'q' must hold finite numbers")
    last = model.n_observations - 1
    landmark_value = _field(output, "landmarks")
    found = _array(
        reference,
        "landmarks",
        [] if landmark_value is None else landmark_value,
        f"observation indices 0..{last}",
    )
    if found.size and (found.ndim != 1 or found.dtype.kind not in "iu"):
        raise LandmarkRLError(
            f"{name}: 'landmarks' must be a sequence of observation indices 0..{last} "
            f"(integers), got {found.dtype} of shape {found.shape}"
        )
    landmarks = np.unique(found.astype(np.int64))
    if landmarks.size and not (0 <= landmarks.min() and landmarks.max() <= last):
        raise LandmarkRLError(f"{name}: 'landmarks' must be observation indices 0..{last}")
    return {
        "steps": steps.astype(np.int64),
        "returns": returns,
        "success": np.asarray(success, dtype=bool),
        "q": q,
        "landmarks": landmarks,
        "landmark_episodes": _landmark_episodes(reference, output, landmarks, episodes),
        "identified": landmark_value is not None,
    }


def _landmark_episodes(
    reference: str, output: Any, landmarks: np.ndarray, episodes: int
) -> dict[int, int]:
    """The optional ``landmark_episodes`` (observation → episode) checked against the
    landmarks and the episode count."""
    value = _field(output, "landmark_episodes")
    if value is None:
        return {}
    expected = (
        f"a mapping of its 'landmarks' to the episode (0..{episodes - 1}) after which each was "
        "identified"
    )
    if not isinstance(value, Mapping):
        raise LandmarkRLError(
            f"plug-in {reference!r}: 'landmark_episodes' must be {expected}, "
            f"got {type(value).__name__}"
        )
    known = {int(o) for o in landmarks}
    out: dict[int, int] = {}
    for observation, episode in value.items():
        integral = all(
            isinstance(v, int | np.integer) and not isinstance(v, bool | np.bool_)
            for v in (observation, episode)
        )
        if not integral or int(observation) not in known or not 0 <= int(episode) < episodes:
            raise LandmarkRLError(
                f"plug-in {reference!r}: 'landmark_episodes' must be {expected}, got "
                f"{observation!r}: {episode!r}"
            )
        out[int(observation)] = int(episode)
    return out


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
    rng = np.random.default_rng(seed)
    try:
        inspect.signature(function).bind(
            model, params=params, episodes=episodes, rng=rng, seed=seed
        )
    except TypeError as error:
        raise LandmarkRLError(
            f"plug-in {reference!r}: cannot be called as f(model, *, params, episodes, rng, "
            f"seed) ({error})"
        ) from None
    except ValueError:  # no signature to read (a builtin): the call itself will tell
        pass
    wall0, cpu0 = time.perf_counter(), time.process_time()
    try:
        output = function(model, params=params, episodes=episodes, rng=rng, seed=seed)
    except LandmarkRLError:
        raise
    except Exception as error:  # the plug-in's own code failed: say so, and where
        frame = traceback.extract_tb(error.__traceback__)[-1]
        detail = (str(error).splitlines() or [""])[0]
        raise LandmarkRLError(
            f"plug-in {reference!r} raised {type(error).__name__}: {detail} (at "
            f"{Path(frame.filename).name}:{frame.lineno}; call it directly for the traceback)"
        ) from error
    cpu = time.process_time() - cpu0
    checked = _validated_output(reference, output, model, params, episodes)
    landmarks, q = checked["landmarks"], checked["q"]
    return LearningResult(
        discovery=identification_scores(model, landmarks) if checked["identified"] else None,
        domain=model.name,
        algorithm=plugin_entry_name(reference),
        episodes=episodes,
        seed={"entropy": seed.entropy, "spawn_key": [int(k) for k in seed.spawn_key]},
        params=params,
        steps=checked["steps"],
        returns=checked["returns"],
        q=q,
        greedy_policy=np.argmax(q, axis=1).astype(np.int64),
        landmarks=landmarks,
        landmark_episodes=checked["landmark_episodes"],
        wall_seconds=time.perf_counter() - wall0,
        learning_cpu_seconds=cpu,
        success=checked["success"],
        evaluator=_kernel_evaluator(model, q.copy(), params),
    )
