"""``learn()``: run Sarsa(λ), SarsaLandmark or SarsaLandmark with landmark discovery on a target.

A target is a :class:`~landmark_rl.model.FinitePOMDP`, a string the command line accepts as
TARGET (a domain name, a ``.map`` or ``.POMDP`` path, ``gym:<id>``), or a ``gymnasium.Env`` with
Discrete observation and action spaces. Models run in compiled kernels; Gymnasium environments
run in a plain-Python loop through ``env.step`` with the reference learner. A ``Box``
observation space (``gym:CartPole-v1``, ``gym:<id>?observe=0,2&bins=10``) is discretised and
runs in :mod:`landmark_rl.agents.continuous` (compiled for CartPole, MountainCar and Acrobot;
docs/continuous.md).

Success of a Gymnasium episode (:data:`GYM_SUCCESS_RULES`): ``info["is_success"]`` at the
episode's last step when the environment gives it (``info["success"]`` for this project's own
environments); otherwise, for an environment with a tabular model ``env.unwrapped.P`` (Gymnasium's
toy_text: FrozenLake, CliffWalking, Taxi, ...), ending the episode by a terminating transition
with the best reward any terminating transition of ``P`` has (FrozenLake: the goal, reward 1,
not a hole, reward 0; CliffWalking: its only terminal, the goal; Taxi: the drop-off, reward 20);
otherwise terminating with a reward > 0. A truncated episode (time limit) is a success only when
``info`` says so. :attr:`LearningResult.success_rule` names the rule used.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import io
import json
import os
import time
import warnings
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium.spaces import Discrete

from landmark_rl.agents.beyond import BEYOND_ALGORITHMS, beyond_config, learn_beyond
from landmark_rl.agents.continuous import learn_continuous
from landmark_rl.agents.continuous_window import learn_continuous_window
from landmark_rl.agents.history import HistoryTable, decoded_windows, run_window_episodes
from landmark_rl.agents.kernels import TraceSettings, run_episodes, run_with_params
from landmark_rl.agents.params import (
    BASELINE_ALGORITHMS,
    DISCOVERY_ALGORITHMS,
    NO_LANDMARKS_ALGORITHM,
    RULE_SARSA_LAMBDA,
    SARSA_LAMBDA_ALGORITHMS,
    LearningParams,
    check_algorithm,
    rule_of,
)
from landmark_rl.agents.qmdp import run_qmdp_episodes
from landmark_rl.agents.reference import TabularSarsa, episode_outputs
from landmark_rl.baselines import fully_observable, optimal_steps
from landmark_rl.continuous.target import (
    ContinuousTarget,
    continuous_target,
    is_continuous,
    is_domain_name,
    target_of_domain,
)
from landmark_rl.discovery import DiscoveryParams, DiscoveryStats, make_identifier
from landmark_rl.discovery import DiscoveryParams as _DiscoveryParamsClass
from landmark_rl.domains.gym_tabular import compile_env, is_tabular_env
from landmark_rl.env import register_domains
from landmark_rl.errors import LandmarkRLError
from landmark_rl.files import atomic_open, read_input_bytes
from landmark_rl.model import FinitePOMDP
from landmark_rl.paper import DOMAIN_NAMES
from landmark_rl.paper import PAPER_EPISODES as DEFAULT_EPISODES
from landmark_rl.targets import check_gym_id, is_pomdp_path, is_tabular_gym, load_target

#: Prefix of a TARGET string that names a Gymnasium environment id (``gym:FrozenLake-v1``).
GYM_PREFIX = "gym:"

#: How ``success`` is decided, as :attr:`LearningResult.success_rule` names it.
GYM_SUCCESS_RULES = {
    "goal_state": "the episode entered a goal state of the model (FinitePOMDP targets)",
    "info_is_success": "info['is_success'] at the episode's last step, given by the environment",
    "info_success": "info['success'] at the episode's last step (landmark_rl environments)",
    "best_terminal_reward": "terminated by a transition with the highest reward of any "
    "terminating transition of the environment's tabular model P (toy_text)",
    "terminated_positive_reward": "terminated with a reward > 0 (no info and no tabular P)",
}

#: Episodes when neither the caller nor the domain says how many.
FALLBACK_EPISODES = 2000

Advance = Callable[[int], None]

#: A batch is split into about this many kernel calls when a progress bar is shown.
PROGRESS_CHUNKS = 100


@dataclass(frozen=True, eq=False)
class GreedyEvaluation:
    """What :meth:`LearningResult.evaluate` measured: the final policy run with ε = 0.

    Attributes:
        episodes: episodes run.
        max_steps: the step cap of an episode.
        steps: int64 (episodes,), steps of each episode (the cap when it was truncated).
        success: bool (episodes,), whether each episode reached a goal state.
    """

    episodes: int
    max_steps: int
    steps: np.ndarray
    success: np.ndarray

    @property
    def mean_steps(self) -> float:
        return float(self.steps.mean())

    @property
    def success_rate(self) -> float:
        return float(self.success.mean())

    def to_dict(self) -> dict[str, Any]:
        """Headline numbers as plain data."""
        return {
            "episodes": int(self.episodes),
            "max_steps": int(self.max_steps),
            "mean_steps": self.mean_steps,
            "success_rate": self.success_rate,
        }


@dataclass(frozen=True, eq=False)
class LearningResult:
    """Everything one learning run produced.

    Attributes:
        domain: name of the target (domain name, model name or Gymnasium id).
        algorithm: one of :data:`landmark_rl.agents.ALGORITHMS`.
        episodes: number of episodes run.
        seed: the seed as given, as JSON-able data (``None`` for a Generator).
        params: the :class:`LearningParams` used (with ``episodes`` filled in).
        steps: int64 (episodes,), actions taken in each episode.
        returns: float64 (episodes,), undiscounted sum of rewards of each episode.
        q: float64 (O, A), the final Q table.
        greedy_policy: int64 (O,), the first maximising action of each observation's Q row.
        landmarks: int64 array of the landmark observations in use at the end.
        landmark_episodes: observation → episode at which it became a landmark (0 for given ones).
        discovery: the identifier's ``stats()`` for discovery algorithms, else ``None``.
        wall_seconds: wall-clock time of the whole call (including compilation on first use).
        learning_cpu_seconds: process CPU time spent in the learning kernels (or the Gym loop),
            excluding landmark identification.
        success: bool (episodes,), whether each episode was a success: it ended in a goal
            state (models) or met the Gymnasium rule of :data:`GYM_SUCCESS_RULES`.
        success_rule: the key of :data:`GYM_SUCCESS_RULES` that decided ``success`` (several
            joined by ``+`` when the environment gave ``info`` for some episodes only).
        rows: what the rows of ``q`` are: ``"observations"``; ``"states"`` (``sarsa_state``,
            and ``qmdp``, whose ``q`` is the MDP's Q*); ``"windows"`` (``sarsa_window``).
        windows: for ``sarsa_window``, (rows, k) observations of each row's window, oldest
            first (-1: before the episode's start), then its k - 1 actions when the window
            holds actions; else ``None``.
    """

    domain: str
    algorithm: str
    episodes: int
    seed: Any
    params: LearningParams
    steps: np.ndarray
    returns: np.ndarray
    q: np.ndarray
    greedy_policy: np.ndarray
    landmarks: np.ndarray
    landmark_episodes: dict[int, int]
    discovery: Any
    wall_seconds: float
    learning_cpu_seconds: float
    success: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    success_rule: str = "goal_state"
    rows: str = "observations"
    windows: np.ndarray | None = None
    #: Landmark memory (``rows == "landmark_memory"``): the landmark observation of each memory
    #: slot (slot 0, -1: none yet); row ``slot · O + o`` of ``q`` is (o, that landmark).
    landmark_slots: np.ndarray | None = None
    #: With ``shaping``: the :class:`~landmark_rl.agents.shaping.LandmarkOrder` counts.
    landmark_order: Any = None
    #: Runs the final policy greedily: (episodes, rng, max_steps) → (steps, success); ``None``
    #: for Gymnasium targets.
    evaluator: Callable[[int, np.random.Generator, int], tuple[np.ndarray, np.ndarray]] | None = (
        field(default=None, repr=False)
    )
    #: The TARGET string the run learned on, when known (kept by :meth:`save` for
    #: ``landmark-rl evaluate``); ``None`` for a model or env object.
    target: str | None = None

    def __getstate__(self) -> dict[str, Any]:
        # pickle cannot take an evaluator that is a local function (sarsa_window's, the
        # learners' beyond trace cutting, a live tabular env's): it becomes a refusal saying so.
        # The model-backed evaluators are partials of module functions and pickle whole.
        state = dict(self.__dict__)
        evaluator = state.get("evaluator")
        if evaluator is not None and "<locals>" in getattr(evaluator, "__qualname__", ""):
            state["evaluator"] = _refusal(
                f"{self.domain}: the greedy evaluator of this {self.algorithm} result (a local "
                "function) does not pickle; call evaluate() before pickling the result"
            )
        return state

    def __copy__(self) -> LearningResult:
        return dataclasses.replace(self)

    def __deepcopy__(self, memo: dict[int, Any]) -> LearningResult:
        # As copy.deepcopy does for any function: the evaluator is shared, not pickled.
        fields = {
            f.name: getattr(self, f.name)
            if f.name == "evaluator"
            else copy.deepcopy(getattr(self, f.name), memo)
            for f in dataclasses.fields(self)
        }
        return LearningResult(**fields)

    def save(
        self,
        path: Any,
        *,
        target: str | None = None,
        model: Any = None,
        target_options: Mapping[str, Any] | None = None,
    ) -> Path:
        """Write the result to ``path`` as one ``.npz`` file (no pickle), atomically.

        Arrays (steps, returns, success, Q table, greedy policy, landmarks, when each was
        identified, sarsa_window's windows, landmark memory's slots) are stored as they are;
        everything else (domain, algorithm, episodes, seed address, learning parameters,
        discovery statistics, timings, success rule, table rows, TARGET) as one JSON string.
        Not stored: the greedy evaluator (rebuilt by :func:`load_result` from the target) and
        ``landmark_order``.

        Args:
            path: the file to write (``.npz`` is not appended).
            target: the TARGET string to record for ``landmark-rl evaluate`` (default:
                :attr:`target`, else the domain name); a ``pathlib.Path`` is recorded by its
                absolute path.
            model: the FinitePOMDP learned on, if at hand: its fingerprint is recorded, and
                :func:`load_result` warns when the result is evaluated on another model.
            target_options: how a ``.POMDP`` TARGET was read (:func:`landmark_rl.io.
                read_pomdp`'s ``terminal_states``, ``goal_states``, ``success_reward``,
                ``tolerance``): recorded, and :func:`load_result` reads the file the same way.

        Returns:
            The path written.
        """
        return save_result(self, path, target=target, model=model, target_options=target_options)

    def evaluate(
        self, episodes: int = 100, seed: Any = 0, max_steps: int | None = None
    ) -> GreedyEvaluation:
        """Run the final policy with ε = 0 (no learning) and report its steps and success.

        Ties between maximising actions are broken uniformly at random, as during learning.
        An episode that does not reach a goal within ``max_steps`` (default: the run's
        ``params.max_steps``) counts with the steps it took (the cap when truncated) and as a
        failure.

        Args:
            episodes: episodes to run, > 0.
            seed: an int, a ``np.random.SeedSequence`` or a ``np.random.Generator``.
            max_steps: the step cap of an evaluation episode.

        Raises:
            LandmarkRLError: a Gymnasium target (no model to run on), or a bad argument.
        """
        if self.evaluator is None:
            raise LandmarkRLError(
                f"{self.domain}: greedy evaluation needs a FinitePOMDP target, and a live "
                "gymnasium env has no model to play the policy on; read the run's last episodes "
                "(result.steps) or record a curve with `run --curve-out` (docs/evaluate.md)"
            )
        n = int(LearningParams(episodes=episodes).episodes or 0)
        cap = (
            self.params.max_steps
            if max_steps is None
            else LearningParams(max_steps=max_steps).max_steps
        )
        steps, success = self.evaluator(n, _make_rng(seed), cap)
        return GreedyEvaluation(
            episodes=n,
            max_steps=int(cap),
            steps=np.asarray(steps, dtype=np.int64),
            success=np.asarray(success, dtype=bool),
        )

    def summary(self) -> dict[str, Any]:
        """Headline numbers as plain JSON-able data.

        ``steps_per_second`` is total steps over ``learning_cpu_seconds`` (the learning loop's own
        speed, without compilation or identification).
        """
        last = self.steps[-100:]
        total_steps = int(self.steps.sum())
        cpu = self.learning_cpu_seconds
        return {
            "domain": self.domain,
            "algorithm": self.algorithm,
            "episodes": int(self.episodes),
            "seed": self.seed,
            "mean_steps": float(self.steps.mean()),
            "last100_mean_steps": float(last.mean()),
            "mean_return": float(self.returns.mean()),
            "last100_mean_return": float(self.returns[-100:].mean()),
            "success_rate": float(self.success.mean()) if len(self.success) else float("nan"),
            "success_rule": self.success_rule,
            "total_steps": total_steps,
            "wall_seconds": float(self.wall_seconds),
            "learning_cpu_seconds": float(cpu),
            "steps_per_second": float(total_steps / cpu) if cpu > 0 else float("nan"),
            "n_landmarks": len(self.landmarks),
        }


# ------------------------------------------------------------------------------ result files
#: Format of a result file written by :meth:`LearningResult.save`; a reader refuses any other.
RESULT_FORMAT = "landmark-rl result 1"
#: A result file larger than this is refused before it is parsed.
MAX_RESULT_BYTES = 1 << 30
#: Array fields of :class:`LearningResult` stored as they are (``None`` ones are left out).
_RESULT_ARRAYS = {
    "steps": np.int64,
    "returns": np.float64,
    "success": np.bool_,
    "q": np.float64,
    "greedy_policy": np.int64,
    "landmarks": np.int64,
    "windows": np.int64,
    "landmark_slots": np.int64,
}
_RESULT_META = "__meta__"
_RESULT_FORMAT_KEY = "__format__"


#: The keys of ``save(target_options=...)``: :func:`landmark_rl.io.read_pomdp`'s episode options.
_TARGET_OPTIONS = ("terminal_states", "goal_states", "success_reward", "tolerance")


def save_result(
    result: LearningResult,
    path: Any,
    *,
    target: str | None = None,
    model: Any = None,
    target_options: Mapping[str, Any] | None = None,
) -> Path:
    """:meth:`LearningResult.save` (see there)."""
    path = Path(path)
    if isinstance(target, os.PathLike):
        target = recorded_target(os.fspath(target))
    if target is not None and not isinstance(target, str):
        hint = " (a model goes in model=)" if isinstance(target, FinitePOMDP) else ""
        raise LandmarkRLError(
            f"save: target must be a TARGET string (a domain name, a .map or .POMDP path, "
            f"gym:<id>), got {type(target).__name__}{hint}"
        )
    if model is not None and not isinstance(model, FinitePOMDP):
        raise LandmarkRLError(f"save: model must be a FinitePOMDP, got {type(model).__name__}")
    unknown = sorted(set(target_options or {}) - set(_TARGET_OPTIONS))
    if unknown:
        raise LandmarkRLError(
            f"save: unknown target_options key {unknown[0]!r}; expected some of "
            f"{', '.join(_TARGET_OPTIONS)}"
        )
    arrays: dict[str, Any] = {}
    for name, dtype in _RESULT_ARRAYS.items():
        value = getattr(result, name)
        if value is not None:
            arrays[name] = np.asarray(value, dtype=dtype)
    order = sorted(int(o) for o in result.landmark_episodes)
    arrays["landmark_episodes_observations"] = np.asarray(order, dtype=np.int64)
    arrays["landmark_episodes_at"] = np.asarray(
        [int(result.landmark_episodes[o]) for o in order], dtype=np.int64
    )
    stats = result.discovery
    meta = {
        "domain": result.domain,
        "target": target or result.target or result.domain,
        "algorithm": result.algorithm,
        "episodes": int(result.episodes),
        "seed": result.seed,
        "params": result.params.to_dict(),
        "discovery": stats.to_dict() if hasattr(stats, "to_dict") else None,
        "wall_seconds": float(result.wall_seconds),
        "learning_cpu_seconds": float(result.learning_cpu_seconds),
        "success_rule": result.success_rule,
        "rows": result.rows,
        "model_fingerprint": model.fingerprint if isinstance(model, FinitePOMDP) else None,
    }
    if target_options:
        meta["target_options"] = {k: v for k, v in target_options.items() if v is not None}
    arrays[_RESULT_META] = np.asarray(json.dumps(meta, sort_keys=True))
    arrays[_RESULT_FORMAT_KEY] = np.asarray(RESULT_FORMAT)
    with atomic_open(path, "wb") as handle:
        np.savez_compressed(handle, **arrays)
    return path


def load_result(path: Any, target: Any = None) -> LearningResult:
    """Read a result written by :meth:`LearningResult.save` (``numpy.load`` without pickle).

    Every stored field comes back bit for bit. The greedy evaluator (:meth:`LearningResult.
    evaluate`) is rebuilt on ``target`` (a FinitePOMDP or a TARGET string; default: the TARGET
    the file records) for the algorithms whose policy is their Q table alone: every algorithm
    with an observation table except the learners beyond trace cutting, ``sarsa_state`` and
    ``qmdp``. Without a target, or for the others, ``evaluate`` refuses in one line.

    Args:
        path: the ``.npz`` file.
        target: the model to evaluate on, or a TARGET string. ``None``: the TARGET the file
            records; when it no longer resolves (a moved ``.map`` file, a model built by hand)
            or the algorithm cannot be evaluated, the result still loads and ``evaluate``
            refuses, in one line, saying why.

    Raises:
        LandmarkRLError: not a readable result file of this format (one line naming the file);
            with ``target`` given: a target that is not a model, a model whose size does not
            fit the stored Q table, an algorithm that cannot be evaluated.
    """
    path = Path(path)
    try:
        raw = read_input_bytes(path, MAX_RESULT_BYTES, "a result file")
    except OSError as error:
        raise LandmarkRLError(f"{path}: cannot read the result file ({error.strerror})") from None
    if not raw.startswith((b"PK\x03\x04", b"PK\x05\x06")):
        # numpy takes any bytes that are neither a zip nor a .npy file for a pickle and would
        # say "pickled data", which misleads about a text or truncated file.
        raise LandmarkRLError(
            f"{path}: not a .npz file (no zip archive); expected a file written by run --save"
        )
    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as npz:
            contents = {key: npz[key] for key in npz.files}
    except Exception as error:
        detail = str(error).split("\n")[0]
        raise LandmarkRLError(
            f"{path}: not a readable .npz result file ({type(error).__name__}: {detail})"
        ) from None
    found = str(contents.get(_RESULT_FORMAT_KEY, ""))
    if found != RESULT_FORMAT:
        raise LandmarkRLError(
            f"{path}: expected a result file of format {RESULT_FORMAT!r} "
            f"(LearningResult.save), found {found or 'none'!r}"
        )
    try:
        meta = json.loads(str(contents[_RESULT_META]))
        landmark_episodes = {
            int(o): int(e)
            for o, e in zip(
                contents["landmark_episodes_observations"],
                contents["landmark_episodes_at"],
                strict=True,
            )
        }
        stats = meta["discovery"]
        if stats is not None:
            stats = DiscoveryStats(
                **{
                    **stats,
                    "landmarks": tuple(int(o) for o in stats["landmarks"]),
                    "landmark_episodes": {
                        int(o): int(e) for o, e in stats["landmark_episodes"].items()
                    },
                }
            )
        arrays = {
            name: contents[name].astype(dtype, copy=False)
            for name, dtype in _RESULT_ARRAYS.items()
            if name in contents
        }
        result = LearningResult(
            domain=str(meta["domain"]),
            algorithm=str(meta["algorithm"]),
            episodes=int(meta["episodes"]),
            seed=meta["seed"],
            params=LearningParams(**meta["params"]),
            steps=arrays["steps"],
            returns=arrays["returns"],
            q=arrays["q"],
            greedy_policy=arrays["greedy_policy"],
            landmarks=arrays["landmarks"],
            landmark_episodes=landmark_episodes,
            discovery=stats,
            wall_seconds=float(meta["wall_seconds"]),
            learning_cpu_seconds=float(meta["learning_cpu_seconds"]),
            success=arrays["success"],
            success_rule=str(meta["success_rule"]),
            rows=str(meta["rows"]),
            windows=arrays.get("windows"),
            landmark_slots=arrays.get("landmark_slots"),
            target=meta.get("target"),
        )
    except LandmarkRLError as error:
        raise LandmarkRLError(f"{path}: {error}") from None
    except (KeyError, TypeError, ValueError, AttributeError, json.JSONDecodeError) as error:
        raise LandmarkRLError(
            f"{path}: damaged result file ({type(error).__name__}: {error})"
        ) from None
    if len(result.steps) != result.episodes or len(result.returns) != result.episodes:
        raise LandmarkRLError(
            f"{path}: damaged result file ({result.episodes} episodes but "
            f"{len(result.steps)} steps and {len(result.returns)} returns)"
        )
    if result.q.dtype.kind == "f" and np.isnan(result.q).any():
        # Learning never writes NaN (rewards are capped at MAX_ABS_REWARD); a greedy policy
        # read from such a table would be argmax over NaN, a silent nonsense evaluation.
        where = tuple(int(i) for i in np.argwhere(np.isnan(result.q))[0])
        raise LandmarkRLError(
            f"{path}: damaged result file (the Q table holds NaN, first at {where}); expected "
            "finite values as run --save writes them"
        )
    if target is None and result.target is not None:
        try:
            model = _evaluation_model(result.target, meta.get("target_options"))
        except LandmarkRLError as error:
            # The fields load all the same; evaluate() says why it cannot run.
            # A file moved or deleted, or a model's name recorded for a run on a model object.
            reason = f"{path}: {error}; give the target to evaluate on (--target, or target=)"
            return dataclasses.replace(result, evaluator=_refusal(reason))
    elif target is None:
        return result
    else:
        model = _evaluation_model(target)
    try:
        evaluator = greedy_evaluator(result, model)
    except LandmarkRLError as error:
        if target is not None:
            raise
        return dataclasses.replace(result, evaluator=_refusal(str(error)))
    learned_on = meta.get("model_fingerprint")
    if learned_on is not None and learned_on != model.fingerprint:
        warnings.warn(
            f"{path}: learned on a model with fingerprint {learned_on}, evaluated on "
            f"{model.fingerprint} (another target of the same size)",
            UserWarning,
            stacklevel=2,
        )
    return dataclasses.replace(result, evaluator=evaluator)


def _evaluation_model(target: Any, options: Mapping[str, Any] | None = None) -> FinitePOMDP:
    """The model a saved result is evaluated on (a FinitePOMDP or a TARGET string naming one).

    A tabular ``gym:<id>`` (FrozenLake, Taxi, ...) is learned on the live env but evaluated on
    its compiled model, whose observation of a state is that state (``observe=state``), as the
    live env's is: the saved table's rows mean the same. ``options``: how a ``.POMDP`` file
    was read when the result was learned (its episode ends), so it is read the same way.
    """
    if isinstance(target, str) and target.startswith(GYM_PREFIX) and is_tabular_gym(target):
        return load_target(target)
    if isinstance(target, str) and options and is_pomdp_path(target):
        return load_target(target, dict(options))
    model, _, name = _resolve_target(target)
    if model is None:
        raise LandmarkRLError(
            f"{name}: greedy evaluation needs a FinitePOMDP target, and a live gymnasium env "
            "has no model to play the policy on; read the run's last episodes (result.steps) "
            "instead (docs/evaluate.md)"
        )
    return model


def _refusal(reason: str) -> Callable[[int, np.random.Generator, int], Any]:
    """An evaluator that refuses, with ``reason``, to run (picklable)."""
    return functools.partial(_refuse, reason)


def _refuse(reason: str, n: int, rng: np.random.Generator, max_steps: int) -> Any:
    raise LandmarkRLError(reason)


def greedy_evaluator(
    result: LearningResult, model: FinitePOMDP
) -> Callable[[int, np.random.Generator, int], tuple[np.ndarray, np.ndarray]]:
    """The greedy evaluation of ``result``'s final table on ``model``, as :func:`learn` builds
    it (the same functions: a loaded result evaluates bit for bit as the one it was saved from).

    Raises:
        LandmarkRLError: an algorithm whose policy is more than its table, or a model whose size
            does not fit the table.
    """
    q = np.asarray(result.q, dtype=np.float64)
    if result.algorithm == "sarsa_state":
        rows, evaluator = (
            model.n_states,
            _kernel_evaluator(fully_observable(model), q.copy(), result.params),
        )
    elif result.algorithm == "qmdp":
        rows, evaluator = model.n_states, _qmdp_evaluator(model, q.copy())
    elif result.rows == "observations" and result.algorithm not in BEYOND_ALGORITHMS:
        rows, evaluator = model.n_observations, _kernel_evaluator(model, q.copy(), result.params)
    else:
        raise LandmarkRLError(
            f"{result.algorithm}: a saved result of this algorithm cannot be evaluated (its "
            f"policy needs more than its {result.rows} table); evaluate before saving"
        )
    if q.shape != (rows, model.n_actions):
        raise LandmarkRLError(
            f"{model.name}: the result's Q table is {q.shape[0]} x {q.shape[1]} but this target "
            f"needs {rows} x {model.n_actions} (a result of another target?)"
        )
    return evaluator


# ------------------------------------------------------------------------------ inputs
def _seed_as_data(seed: Any) -> Any:
    if seed is None or isinstance(seed, np.random.Generator):
        return None
    if isinstance(seed, np.random.SeedSequence):
        entropy: Any = seed.entropy  # numpy's stub: int | Sequence[int]; told apart below
        if isinstance(entropy, (list, tuple, np.ndarray)):
            entropy = [int(x) for x in entropy]
        elif entropy is not None:
            entropy = int(entropy)
        return {"entropy": entropy, "spawn_key": [int(k) for k in seed.spawn_key]}
    return int(seed)


def _make_rng(seed: Any) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool) or not (
        seed is None or isinstance(seed, (int, np.integer, np.random.SeedSequence))
    ):
        raise LandmarkRLError(
            f"seed: expected an int, a numpy SeedSequence or a Generator, got {seed!r}"
        )
    if isinstance(seed, (int, np.integer)) and int(seed) < 0:
        raise LandmarkRLError(f"seed must be a non-negative integer, got {seed}")
    return np.random.default_rng(seed)


def recorded_target(target: str) -> str:
    """The TARGET a saved result records: a map or ``.POMDP`` file by its absolute path, so that
    :func:`load_result` finds it from any working directory; any other TARGET as written."""
    path = Path(target)
    if target not in DOMAIN_NAMES and path.suffix.lower() in (".map", ".pomdp") and path.is_file():
        return str(path.resolve())
    return target


def _resolve_target(target: Any) -> tuple[FinitePOMDP | None, Any, str]:
    """(model, env, name) for a target; exactly one of model and env is set."""
    if isinstance(target, FinitePOMDP):
        return target, None, target.name
    if isinstance(target, os.PathLike):
        target = os.fspath(target)  # a pathlib.Path to a .map or .POMDP file
        if not isinstance(target, str):
            raise LandmarkRLError(f"target: expected a text path, got bytes {target!r}")
    if isinstance(target, str) and is_domain_name(target):
        # A spec's name of a continuous target (gym_<id>+...): the same target, that name kept.
        resolved = make_gym_env(target_of_domain(target))
        return None, dataclasses.replace(resolved, name=target), target
    if isinstance(target, str) and target.startswith(GYM_PREFIX):
        if "?" in target and is_tabular_gym(target):
            # An observation function of a tabular env (?observe=row) exists as a model only.
            model = load_target(target)
            return model, None, model.name
        target = make_gym_env(target)  # a ContinuousTarget for a Box observation space
    elif isinstance(target, str):
        # The same reading of a name as the command line's TARGET: domain, .map or .POMDP file.
        model = load_target(target)
        return model, None, target if target in DOMAIN_NAMES else model.name
    if isinstance(target, ContinuousTarget):
        return None, target, target.name
    if isinstance(target, gymnasium.Env):
        spec = getattr(target, "spec", None)
        if spec is not None and is_continuous(spec.id, target):
            return None, continuous_target(GYM_PREFIX + spec.id, target), GYM_PREFIX + spec.id
        # Named by its id, as the other refusals of a gym:<id> TARGET are.
        who = f"TARGET {GYM_PREFIX}{spec.id}" if spec is not None else "gym environment"
        for label, space in (
            ("observation", target.observation_space),
            ("action", target.action_space),
        ):
            if not isinstance(space, Discrete):
                raise LandmarkRLError(
                    f"{who}: the {label} space must be Discrete, got {space}"
                    + _minigrid_hint(target)
                )
        spec = getattr(target, "spec", None)
        name = spec.id if spec is not None else type(target.unwrapped).__name__
        return None, target, name
    raise LandmarkRLError(
        "target: expected a FinitePOMDP, a domain name, a path to a .map or .POMDP file, a "
        f"'gym:<id>' string or a gymnasium.Env with Discrete spaces, got {type(target).__name__}"
    )


def _needs_model(algorithm: str, params: LearningParams) -> bool:
    """Whether ``algorithm`` runs on a FinitePOMDP only (not on a live Gymnasium env)."""
    return (
        algorithm in BEYOND_ALGORITHMS
        or algorithm in BASELINE_ALGORITHMS
        or algorithm in DISCOVERY_ALGORITHMS
        or params.shaping
    )


def _minigrid_hint(env: Any) -> str:
    """A pointer to ``minigrid:<id>`` for a raw MiniGrid env (its Dict observations are not
    tabular; the compiled layout is)."""
    if not type(env.unwrapped).__module__.startswith("minigrid"):
        return ""
    spec = getattr(env, "spec", None)
    env_id = spec.id if spec is not None else "<env-id>"
    return f"; for a MiniGrid env use the TARGET minigrid:{env_id} (its compiled layout)"


def make_gym_env(target: str) -> Any:
    """``gymnasium.make(id)`` for a TARGET string ``gym:<id>`` (the landmark_rl ids included);
    a :class:`~landmark_rl.continuous.target.ContinuousTarget` for a Box observation space or a
    ``gym:<id>?options`` target (docs/continuous.md).

    Raises:
        LandmarkRLError: the id is not registered or cannot be made; bad discretisation options.
    """
    full = target if target.startswith(GYM_PREFIX) else GYM_PREFIX + target
    env_id = full[len(GYM_PREFIX) :].partition("?")[0]
    check_gym_id(env_id)  # before gymnasium imports the module part of module:Id
    register_domains()  # the landmark_rl/* ids (idempotent)
    if "?" in full and is_tabular_gym(full):
        return load_target(full)  # an observation function of a tabular env: its model
    try:
        env = gymnasium.make(env_id)
        return continuous_target(full, env) if is_continuous(full, env) else env
    except gymnasium.error.Error as error:
        hint = ""
        if env_id.startswith(("MiniGrid-", "BabyAI-")):
            hint = f"; for a MiniGrid layout use the TARGET minigrid:{env_id}"
        message = str(error).rstrip(".") if hint else error
        raise LandmarkRLError(f"TARGET {GYM_PREFIX}{env_id}: {message}{hint}") from None
    except ImportError as error:  # gym:<module>:<id> names a module that does not import
        module = error.name or env_id.split(":")[0]
        detail = f"{type(error).__name__}: {error}".split("\n")[0]
        raise LandmarkRLError(
            f"TARGET {GYM_PREFIX}{env_id}: cannot import module {module!r} ({detail})"
        ) from None


def _default_episodes(name: str, model: FinitePOMDP | None) -> int:
    for key in (name, model.name if model is not None else None):
        if key in DEFAULT_EPISODES:
            return int(DEFAULT_EPISODES[key])
    return FALLBACK_EPISODES


def _landmark_mask(
    landmarks: Any,
    n_observations: int,
    model: FinitePOMDP | None,
    algorithm: str,
    needs_truth: bool = True,
) -> np.ndarray:
    """(O,) bool mask for the given landmarks (None → the model's designer landmarks).

    ``needs_truth``: ``sarsa_landmark`` without landmarks and without a model is refused (a
    discretised continuous env keeps its documented default of none: docs/continuous.md).
    """
    mask = np.zeros(n_observations, dtype=bool)
    if algorithm in SARSA_LAMBDA_ALGORITHMS:
        if landmarks is not None:
            # Refused, as the learners beyond trace cutting and the command line do: taken and
            # ignored, they would make a run look like one with landmarks.
            raise LandmarkRLError(
                f"landmarks: {algorithm} uses no landmarks; sarsa_landmark is the run with them"
            )
        return mask
    if algorithm in DISCOVERY_ALGORITHMS:
        if landmarks is not None:
            raise LandmarkRLError(
                f"landmarks: {algorithm} identifies its landmarks itself; do not pass any"
            )
        return mask
    if algorithm == NO_LANDMARKS_ALGORITHM:
        if landmarks is not None:
            raise LandmarkRLError(
                f"landmarks: {algorithm} runs without landmarks; use sarsa_landmark to give some"
            )
        return mask
    if landmarks is None:
        if model is not None:
            return np.asarray(model.designer_landmark_mask, dtype=bool).copy()
        if algorithm == "sarsa_landmark" and needs_truth:
            # Without a model there is no ground truth: the run would be sarsa_landmark_none.
            raise LandmarkRLError(
                "landmarks: sarsa_landmark on a target without ground-truth landmarks (a "
                "Gymnasium env) needs landmarks=... (--landmarks); sarsa_landmark_none is the "
                "run without landmarks"
            )
        return mask
    arr = np.asarray(landmarks)
    if arr.dtype == bool and arr.ndim > 0:
        if arr.shape != (n_observations,):
            raise LandmarkRLError(
                f"landmarks: a bool mask needs one entry per observation, shape "
                f"({n_observations},), got {arr.shape}; or give observation indices or names"
            )
        return arr.copy()
    for item in np.atleast_1d(arr).tolist():
        if model is not None:
            mask[model.observation_index(item)] = True
            continue
        if isinstance(item, bool) or not isinstance(item, int):
            raise LandmarkRLError(
                f"landmarks: {item!r} is not an observation index (names need a model)"
            )
        if not 0 <= item < n_observations:
            raise LandmarkRLError(
                f"landmarks: observation index {item} is out of range 0..{n_observations - 1}"
            )
        mask[item] = True
    return mask


def _discovery_params(discovery: Any) -> Any:
    """``learn()``'s ``discovery`` as DiscoveryParams (a dict of its fields converted), or None."""
    # Types are checked against the class itself: tests put a stand-in in DiscoveryParams' place.
    if discovery is None or isinstance(discovery, _DiscoveryParamsClass):
        return discovery
    if not isinstance(discovery, dict):
        raise LandmarkRLError(
            f"discovery: expected DiscoveryParams, a dict of its fields or None, got "
            f"{type(discovery).__name__}"
        )
    try:
        return DiscoveryParams(**discovery)
    except TypeError as error:
        if "unexpected keyword argument" not in str(error):
            raise
        known = [f.name for f in dataclasses.fields(_DiscoveryParamsClass)]
        unknown = [key for key in discovery if key not in known and key != "decay"]
        raise LandmarkRLError(
            f"discovery: unknown field {unknown[0]!r}; expected fields of DiscoveryParams: "
            f"{', '.join(known)}"
        ) from None


@contextmanager
def _progress(
    enabled: bool, total: int, description: str
) -> Iterator[Callable[[int], None] | None]:
    """Yield ``advance(n)`` for a rich progress bar, or ``None`` when disabled."""
    if not enabled:
        yield None
        return
    # rich.progress takes ~0.1 s to import and only a progress bar needs it; `import landmark_rl`
    # loads this module, so a script or CLI call without a bar does not pay for it.
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (
        # The description names the user's domain (a map's name: may hold '['): plain text.
        TextColumn("{task.description}", markup=False),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, transient=True) as bar:
        task = bar.add_task(description, total=total)
        yield lambda n: bar.advance(task, n)


# ------------------------------------------------------------------------------- learn
def learn(
    target: Any,
    algorithm: str = "sarsa_landmark",
    *,
    episodes: int | None = None,
    seed: Any = 0,
    params: LearningParams | None = None,
    landmarks: Any = None,
    discovery: Any = None,
    progress: bool = False,
) -> LearningResult:
    """Learn on a target and return the learning curve, Q table and landmarks.

    Args:
        target: a FinitePOMDP, a domain name (``landmark_rl.domains.load_domain``), a path (a
            str or ``pathlib.Path``) to a ``.map`` file (``landmark_rl.domains.load_map``) or a
            ``.POMDP`` file
            (``landmark_rl.io.read_pomdp`` with its defaults), ``gym:<id>`` (``gymnasium.make``)
            or a ``gymnasium.Env`` with Discrete observation and action spaces; a Box
            observation space discretised (``gym:<id>?observe=...&bins=...``, a
            :class:`~landmark_rl.continuous.target.ContinuousTarget`, docs/continuous.md).
        algorithm: a name of :data:`landmark_rl.agents.ALGORITHMS`: the paper's
            ``sarsa_lambda``, ``sarsa_landmark``, ``sarsa_landmark_mdd``,
            ``sarsa_landmark_ddcf``; ``sarsa_landmark_none`` (SarsaLandmark with an empty
            landmark set: Sarsa with λ = 1, the ablation that separates λ = 1 from landmarks);
            the baselines ``sarsa_state``, ``sarsa_window``, ``qmdp``; and the learners beyond
            trace cutting (``q_lambda``, ``q_landmark*``, ``sarsa_landmark_memory*``, ...).
        episodes: number of episodes; ``None`` → ``params.episodes``, else the domain's default
            (``landmark_rl.domains.DEFAULT_EPISODES``), else 2000.
        seed: an int, a ``np.random.SeedSequence`` or a ``np.random.Generator`` (used in place).
        params: :class:`LearningParams` (defaults: the paper's).
        landmarks: for ``sarsa_landmark``: observation indices or names, or an (O,) bool mask;
            ``None`` → the model's designer landmarks (none for a plain Gymnasium env). Refused
            for a learner that uses none or identifies its own.
        discovery: ``landmark_rl.discovery.DiscoveryParams`` (or a dict of its fields) for the
            algorithms that identify landmarks (``None`` → its defaults).
        progress: show a rich progress bar.

    Raises:
        LandmarkRLError: unknown algorithm, bad parameter, landmark out of range, unsupported
            target.
    """
    wall_start = time.perf_counter()
    check_algorithm(algorithm)
    params = LearningParams() if params is None else params
    if not isinstance(params, LearningParams):
        raise LandmarkRLError(f"params: expected LearningParams, got {type(params).__name__}")
    beyond_entry = BEYOND_ALGORITHMS.get(algorithm)
    identifies = algorithm in DISCOVERY_ALGORITHMS or (
        beyond_entry is not None and beyond_entry.landmarks == "online"
    )
    if discovery is not None and not identifies:
        # As the command line's --discovery-preset: parameters nothing would read are refused.
        raise LandmarkRLError(
            f"discovery: {algorithm} identifies no landmarks; discovery parameters apply to "
            f"{', '.join(DISCOVERY_ALGORITHMS)} and the online learners beyond trace cutting"
        )
    discovery = _discovery_params(discovery)
    model, env, name = _resolve_target(target)
    if isinstance(target, os.PathLike):
        target = os.fspath(target)
    # A TARGET string is kept, so that save() and load_result() can rebuild the model to
    # evaluate on (a file by its absolute path); a model or env object has none.
    target_text = recorded_target(target) if isinstance(target, str) else None
    if env is not None and _needs_model(algorithm, params) and is_tabular_env(env):
        # A tabular env (toy_text) carries its whole model: the learners that need one run on
        # the compiled model (domains.gym_tabular); the others keep playing the live env.
        model, env = compile_env(env, name), None
    if episodes is None:
        episodes = params.episodes or _default_episodes(name, model)
    params = params.replace(episodes=episodes)  # validates episodes
    episodes = int(episodes)  # validated above; an np.int64 given stays out of the result
    rng = _make_rng(seed)  # first: a bad seed gets its one-line error, not int()'s
    seed_data = _seed_as_data(seed)
    rule = rule_of(algorithm)
    if isinstance(env, ContinuousTarget):
        return _learn_continuous_target(
            env, algorithm, params, seed_data, rng, landmarks, discovery, progress, wall_start
        )
    n_observations = model.n_observations if model is not None else int(env.observation_space.n)
    n_actions = model.n_actions if model is not None else int(env.action_space.n)
    env_model = getattr(getattr(env, "unwrapped", None), "model", None)
    mask_model = (
        model if model is not None else (env_model if isinstance(env_model, FinitePOMDP) else None)
    )
    mask = _landmark_mask(landmarks, n_observations, mask_model, algorithm)
    epsilons = params.epsilons(params.episodes)
    q = np.zeros((n_observations, n_actions), dtype=np.float64)
    discovery_stats = None
    landmark_episodes = {int(o): 0 for o in np.flatnonzero(mask)}
    success_rule = "goal_state"
    with _progress(progress, episodes, f"{algorithm} on {name}") as advance_bar:

        def advance(n: int) -> None:
            if advance_bar is not None:
                advance_bar(n)

        beyond = beyond_config(algorithm, params) if model is not None else None
        if beyond is not None and model is not None:
            out = learn_beyond(
                model, algorithm, beyond, params, mask, landmarks is not None, epsilons, rng,
                discovery, advance,
            )  # fmt: skip
            steps, returns, success, q, mask = (
                out.pop(k) for k in ("steps", "returns", "success", "q", "mask")
            )
            landmark_episodes, discovery_stats = out.pop("landmark_episodes"), out.pop("discovery")
            cpu, extra = out.pop("cpu"), out
        elif env is not None:
            if algorithm in BEYOND_ALGORITHMS or params.shaping:
                raise LandmarkRLError(
                    f"algorithm: {algorithm} (or shaping) needs a FinitePOMDP target, not a "
                    "gymnasium.Env"
                )
            if algorithm in BASELINE_ALGORITHMS or algorithm in DISCOVERY_ALGORITHMS:
                raise LandmarkRLError(
                    f"algorithm: {algorithm} needs a FinitePOMDP target (a domain name, a model or "
                    "a .POMDP file), not a gymnasium.Env"
                )
            steps, returns, success, q, cpu, success_rule = _learn_gym(
                env, rule, params, mask, epsilons, rng, advance
            )
        elif algorithm in DISCOVERY_ALGORITHMS:
            steps, returns, success, mask, landmark_episodes, discovery_stats, cpu = (
                _learn_with_discovery(
                    model, algorithm, params, q, epsilons, rng, discovery, advance
                )
            )
        elif algorithm in BASELINE_ALGORITHMS:
            steps, returns, success, cpu, q, extra = _learn_baseline(
                model, algorithm, params, epsilons, rng, advance, advance_bar is not None
            )
            mask = np.zeros(0, dtype=bool)
            landmark_episodes = {}
        else:
            steps, returns, success, cpu = _learn_batch(
                model, rule, params, q, mask, epsilons, rng, advance, advance_bar is not None
            )
    if model is not None and algorithm not in BASELINE_ALGORITHMS and beyond is None:
        extra = {"evaluator": _kernel_evaluator(model, q.copy(), params)}
    elif model is None and env is not None and is_tabular_env(env):
        extra = {"evaluator": _compiled_evaluator(env, name, q.copy(), params)}
    elif model is None:
        extra = {}
    _check_divergence(q, returns, model, params, name)
    return LearningResult(
        domain=name,
        algorithm=algorithm,
        episodes=episodes,
        seed=seed_data,
        params=params,
        steps=steps,
        returns=returns,
        q=q,
        greedy_policy=np.argmax(q, axis=1).astype(np.int64),
        landmarks=np.flatnonzero(mask).astype(np.int64),
        landmark_episodes=landmark_episodes,
        discovery=discovery_stats,
        wall_seconds=time.perf_counter() - wall_start,
        learning_cpu_seconds=cpu,
        success=success,
        success_rule=success_rule,
        target=target_text,
        **extra,
    )


#: What the compiled continuous kernels implement (:mod:`landmark_rl.agents.continuous`,
#: :mod:`landmark_rl.agents.continuous_window`). Any other algorithm is refused: a rule the kernel
#: does not know must not run as Sarsa(λ) under another algorithm's name. ``sarsa_landmark_mdd``
#: is listed so that its own, more specific refusal is the one a user sees.
CONTINUOUS_ALGORITHMS = (
    "sarsa_lambda",
    "sarsa_landmark",
    "sarsa_landmark_none",
    "sarsa_landmark_mdd",
    "sarsa_landmark_ddcf",
    "sarsa_window",
)


def check_continuous_algorithm(algorithm: str, params: LearningParams, target_name: str) -> None:
    """Refuse, in one line, an algorithm or option the continuous kernels do not implement."""
    if algorithm not in CONTINUOUS_ALGORITHMS:
        raise LandmarkRLError(
            f"{target_name}: {algorithm} does not run on a discretised continuous target (it "
            "needs a FinitePOMDP: a model, a state or a kernel of its own); expected one of "
            + ", ".join(CONTINUOUS_ALGORITHMS)
        )
    if params.shaping:
        raise LandmarkRLError(
            f"{target_name}: landmark-order shaping does not run on a discretised continuous target"
        )


def _learn_continuous_target(
    target, algorithm, params, seed_data, rng, landmarks, discovery, progress, wall_start
):
    """:func:`learn` on a discretised continuous env (:mod:`landmark_rl.agents.continuous`)."""
    check_continuous_algorithm(algorithm, params, target.name)
    mask = _landmark_mask(landmarks, target.n_observations, None, algorithm, needs_truth=False)
    extra = {}
    with _progress(progress, params.episodes, f"{algorithm} on {target.name}") as bar:
        advance = bar if bar is not None else (lambda n: None)
        epsilons = params.epsilons(params.episodes)
        if algorithm == "sarsa_window":
            parts = learn_continuous_window(target, params, epsilons, rng, advance)
            extra = {"rows": "windows", "windows": parts["windows"]}
        else:
            parts = learn_continuous(
                target, algorithm, params, mask, epsilons, rng, discovery, advance
            )
    q = parts["q"]
    _check_divergence(q, parts["returns"], None, params, target.name)
    return LearningResult(
        domain=target.name,
        algorithm=algorithm,
        episodes=params.episodes,
        seed=seed_data,
        params=params,
        steps=parts["steps"],
        returns=parts["returns"],
        q=q,
        greedy_policy=np.argmax(q, axis=1).astype(np.int64),
        landmarks=np.flatnonzero(parts["mask"]).astype(np.int64),
        landmark_episodes=parts["landmark_episodes"],
        discovery=parts["discovery"],
        wall_seconds=time.perf_counter() - wall_start,
        learning_cpu_seconds=parts["cpu"],
        success=parts["success"],
        success_rule=parts["success_rule"],
        **extra,
    )


#: Q may exceed the largest possible discounted return, max|r| · min(1/(1-γ), max_steps), by at
#: most this factor before a run is stopped as diverging (the learned values cannot be right).
DIVERGENCE_FACTOR = 100.0


def q_bound(model: FinitePOMDP, params: LearningParams) -> float:
    """The bound on |Q| past which a run counts as diverging (see :data:`DIVERGENCE_FACTOR`)."""
    r_max = model.max_abs_reward
    gamma = float(params.gamma)
    horizon = (
        float(params.max_steps) if gamma >= 1.0 else min(1.0 / (1.0 - gamma), params.max_steps)
    )
    return DIVERGENCE_FACTOR * max(r_max, 1e-300) * horizon


def _check_divergence(q, returns, model, params, name) -> None:
    """Stop with a clear error when Q or the returns are not finite or Q is beyond
    :func:`q_bound` (checked once after learning, outside the compiled loop: no episode changes)."""
    finite = bool(np.isfinite(q).all()) and bool(np.isfinite(returns).all())
    if not finite:
        raise LandmarkRLError(
            f"{name}: learning diverged (Q or an episode's return is not finite); the rewards are "
            "too large for float64 sums - rescale them"
        )
    if model is None or not q.size:
        return
    bound = q_bound(model, params)
    worst = float(np.abs(q).max())
    if worst > bound:
        raise LandmarkRLError(
            f"{name}: learning diverged (max |Q| = {worst:.3g} is beyond {bound:.3g} = "
            f"{DIVERGENCE_FACTOR:g} x max|reward| x min(1/(1-gamma), max_steps)); a task without "
            "terminal states needs gamma < 1"
        )


def _warm_up(model, rule, params, q, mask, rng, record=False, kernel=None):
    """A zero-episode call: compiles or loads the kernel outside the timed learning CPU."""
    run_with_params(model, rule, params, q, mask, np.empty(0), rng, record=record, kernel=kernel)


#: ``sarsa_state``'s kernel: with S·A pairs (not O·A) many more traces are young at once, where
#: the write-through window measured 2× faster than Sarsa(λ)'s default (docs/history.md,
#: session 7, baselines).
STATE_KERNEL = "window_wt"


def _learn_batch(model, rule, params, q, mask, epsilons, rng, advance, chunked, kernel=None):
    """All episodes in compiled code; chunked only to drive a progress bar (same results)."""
    n = len(epsilons)
    _warm_up(model, rule, params, q, mask, rng, kernel=kernel)
    chunk = max(1, -(-n // PROGRESS_CHUNKS)) if chunked else max(n, 1)
    parts = []
    cpu = 0.0
    for lo in range(0, n, chunk):
        t0 = time.process_time()
        eps = epsilons[lo : lo + chunk]
        parts.append(run_with_params(model, rule, params, q, mask, eps, rng, kernel=kernel))
        cpu += time.process_time() - t0
        advance(len(parts[-1].steps))
    return (
        np.concatenate([p.steps for p in parts]),
        np.concatenate([p.returns for p in parts]),
        np.concatenate([p.success for p in parts]),
        cpu,
    )


def _compiled_evaluator(env, name, q, params):
    """The greedy evaluation of a table learned on a live tabular env (toy_text): the kernel's
    on the env's compiled model, whose observation of a state is that state, as the env's is.
    The model is compiled on the first evaluation, so learning's timings never include it."""
    compiled: list[Any] = []

    def evaluate(n, rng, max_steps):
        if not compiled:
            compiled.append(_kernel_evaluator(compile_env(env, name), q, params))
        return compiled[0](n, rng, max_steps)

    return evaluate


def _kernel_evaluator(model, q, params):
    """The greedy evaluation of a (observation or state) Q table: the kernel with α = 0 and
    ε = 0 on a copy of ``q``, so nothing changes. A partial of a module function, so that a
    result holding it pickles."""
    return functools.partial(_evaluate_kernel, model, q, params)


def _evaluate_kernel(model, q, params, n, rng, max_steps):
    batch = run_episodes(
        rng, model.kernel_arrays, q.copy(), np.zeros(model.n_observations, dtype=bool),
        np.zeros(n), rule=RULE_SARSA_LAMBDA,
        trace=TraceSettings.of(params, alpha=0.0, max_steps=max_steps),
    )  # fmt: skip
    return batch.steps, batch.success


def _qmdp_evaluator(model, q):
    """The greedy evaluation of QMDP: its filter and Q* with ε = 0 (picklable, as above)."""
    return functools.partial(_evaluate_qmdp, model, q)


def _evaluate_qmdp(model, q, n, eval_rng, max_steps):
    out = run_qmdp_episodes(eval_rng, model, q, np.zeros(n), max_steps)
    return out[0], out[2]


def _learn_baseline(model, algorithm, params, epsilons, rng, advance, chunked):
    """``sarsa_state``, ``sarsa_window`` or ``qmdp`` on ``model``.

    Returns (steps, returns, success, cpu, q, extra fields of the result).
    """
    if algorithm == "sarsa_state":
        state_model = fully_observable(model)
        q = np.zeros((model.n_states, model.n_actions), dtype=np.float64)
        mask = np.zeros(model.n_states, dtype=bool)
        steps, returns, success, cpu = _learn_batch(
            state_model, RULE_SARSA_LAMBDA, params, q, mask, epsilons, rng, advance, chunked,
            STATE_KERNEL,
        )  # fmt: skip
        extra = {"rows": "states", "evaluator": _kernel_evaluator(state_model, q.copy(), params)}
        return steps, returns, success, cpu, q, extra
    if algorithm == "qmdp":
        q = optimal_steps(model, gamma=params.gamma).q_values
        run_qmdp_episodes(rng, model, q, np.empty(0), params.max_steps)  # compile outside timing
        eps = np.full(len(epsilons), params.qmdp_epsilon)
        t0 = time.process_time()
        steps, returns, success = run_qmdp_episodes(rng, model, q, eps, params.max_steps)
        cpu = time.process_time() - t0
        advance(len(steps))

        extra = {"rows": "states", "evaluator": _qmdp_evaluator(model, q)}
        return steps, returns, success, cpu, q, extra
    table = HistoryTable.empty(model.n_actions)
    steps, returns, success, cpu = _learn_window(
        model, params, table, epsilons, rng, advance, chunked
    )
    windows = decoded_windows(
        table, model.n_observations, model.n_actions, params.window, params.window_actions
    )
    frozen = table.copy()

    def evaluate_window(n, eval_rng, max_steps):
        out = _run_window(model, params, frozen.copy(), np.zeros(n), eval_rng, 0.0, max_steps)
        return out[0], out[2]

    extra = {"rows": "windows", "windows": windows, "evaluator": evaluate_window}
    return steps, returns, success, cpu, table.q.copy(), extra


def _run_window(model, params, table, epsilons, rng, alpha, max_steps):
    return run_window_episodes(
        rng, model.kernel_arrays, table, epsilons, params, alpha=alpha, max_steps=max_steps
    )


def _learn_window(model, params, table, epsilons, rng, advance, chunked):
    """All ``sarsa_window`` episodes in compiled code (chunked only for a progress bar)."""
    n = len(epsilons)
    _run_window(model, params, table, np.empty(0), rng, params.alpha, params.max_steps)
    chunk = max(1, -(-n // PROGRESS_CHUNKS)) if chunked else max(n, 1)
    parts = []
    cpu = 0.0
    for lo in range(0, n, chunk):
        t0 = time.process_time()
        eps = epsilons[lo : lo + chunk]
        parts.append(_run_window(model, params, table, eps, rng, params.alpha, params.max_steps))
        cpu += time.process_time() - t0
        advance(len(parts[-1][0]))
    return (
        np.concatenate([p[0] for p in parts]),
        np.concatenate([p[1] for p in parts]),
        np.concatenate([p[2] for p in parts]),
        cpu,
    )


def _learn_with_discovery(model, algorithm, params, q, epsilons, rng, discovery, advance):
    """SarsaLandmark that starts without landmarks and takes them from an identifier.

    The first ``discovery.episodes`` episodes run one at a time with their trajectories
    recorded; after each, the identifier sees the episode and the landmark mask is refreshed.
    The rest run in one compiled batch with the final mask.
    """
    if discovery is None:
        discovery = DiscoveryParams()  # learn() has made a dict DiscoveryParams already
    identifier = make_identifier(DISCOVERY_ALGORITHMS[algorithm], model, discovery)
    rule = rule_of(algorithm)
    n = len(epsilons)
    n_discovery = min(int(discovery.episodes), n)
    mask = np.zeros(model.n_observations, dtype=bool)
    steps, returns, success = episode_outputs(n)
    cpu = 0.0
    _warm_up(model, rule, params, q, mask, rng, record=True)
    for episode in range(n_discovery):
        t0 = time.process_time()
        batch = run_with_params(
            model, rule, params, q, mask, epsilons[episode : episode + 1], rng, record=True
        )
        cpu += time.process_time() - t0
        steps[episode] = batch.steps[0]
        returns[episode] = batch.returns[0]
        success[episode] = batch.success[0]
        identifier.observe_episode(
            batch.observations, batch.actions, int(batch.steps[0]), bool(batch.success[0])
        )
        current = identifier.landmark_mask
        mask = np.array(current() if callable(current) else current, dtype=bool)
        advance(1)
    if n_discovery < n:
        rest = _learn_batch(
            model, rule, params, q, mask, epsilons[n_discovery:], rng, advance, True
        )
        steps[n_discovery:], returns[n_discovery:], success[n_discovery:] = rest[:3]
        cpu += rest[3]
    landmark_episodes = {int(o): int(e) for o, e in dict(identifier.landmark_episodes).items()}
    return steps, returns, success, mask, landmark_episodes, identifier.stats(), cpu


def _learn_gym(env, rule, params, mask, epsilons, rng, advance):
    """Plain-Python loop through ``env.step`` with the reference learner.

    The environment is seeded once, from the agent's stream, at the first reset. ``terminated``
    ends an episode with δ = r − Q(o, a); ``truncated`` (a TimeLimit) or ``max_steps`` ends it
    after a bootstrapped update, as in the kernels. Success follows the module's rule
    (:data:`GYM_SUCCESS_RULES`); the rules used are returned joined by ``+``.
    """
    obs_start = int(getattr(env.observation_space, "start", 0))
    act_start = int(getattr(env.action_space, "start", 0))
    learner = TabularSarsa(
        int(env.observation_space.n), int(env.action_space.n), rule, params, mask
    )
    n = len(epsilons)
    steps, returns, success = episode_outputs(n)
    fallback, best_reward = _fallback_success_rule(env)
    rules_used: set[str] = set()
    env_seed = int(rng.integers(0, 2**31 - 1))
    t0 = time.process_time()
    for episode in range(n):
        epsilon = float(epsilons[episode])
        learner.start_episode()
        obs, _ = env.reset(seed=env_seed if episode == 0 else None)
        o = int(obs) - obs_start
        a = learner.select_action(rng, o, epsilon)
        t, total = 0, 0.0
        while True:
            obs2, r, terminated, truncated, info = env.step(a + act_start)
            o2 = int(obs2) - obs_start
            r = float(r)
            total += r
            t += 1
            a2 = 0 if terminated else learner.select_action(rng, o2, epsilon)
            learner.update(o, a, r, o2, a2, bool(terminated))
            if terminated or truncated or t >= params.max_steps:
                rule_used, ok = _episode_success(info, bool(terminated), r, fallback, best_reward)
                success[episode] = ok
                rules_used.add(rule_used)
                break
            o, a = o2, a2
        steps[episode] = t
        returns[episode] = total
        advance(1)
    cpu = time.process_time() - t0
    success_rule = "+".join(sorted(rules_used)) if rules_used else fallback
    return steps, returns, success, learner.q_table(), cpu, success_rule


def _fallback_success_rule(env: Any) -> tuple[str, float]:
    """The rule for episodes whose ``info`` says nothing, and the best terminating reward.

    An environment with a toy_text tabular model (``env.unwrapped.P[s][a]`` a list of
    ``(p, s2, reward, terminated)``) gets ``best_terminal_reward``; any other
    ``terminated_positive_reward``.
    """
    table = getattr(getattr(env, "unwrapped", env), "P", None)
    best = -np.inf
    if not isinstance(table, dict):
        return "terminated_positive_reward", 0.0
    try:
        for by_action in table.values():
            for outcomes in by_action.values():
                for outcome in outcomes:
                    _, _, reward, terminates = outcome
                    if terminates:
                        best = max(best, float(reward))
    except (AttributeError, TypeError, ValueError):
        best = -np.inf
    if np.isfinite(best):
        return "best_terminal_reward", best
    return "terminated_positive_reward", 0.0


def _episode_success(
    info: dict[str, Any], terminated: bool, reward: float, fallback: str, best_reward: float
) -> tuple[str, bool]:
    """(rule used, success) for an episode whose last step gave ``info``, ``terminated``, ``r``."""
    if "is_success" in info:
        return "info_is_success", bool(info["is_success"])
    if "success" in info:
        return "info_success", bool(info["success"])
    if fallback == "best_terminal_reward":
        return fallback, terminated and reward >= best_reward
    return fallback, terminated and reward > 0
