"""``gym:<id>?observe=...&bins=...`` targets: a Gymnasium env with a ``Box`` observation space,
discretised (docs/continuous.md).

Options (all optional; ``&``-separated after ``?``):

- ``observe=0,2``: the observed dimensions (default: all); the others are hidden.
- ``bins=10`` or ``bins=6,6,8,8``: bins for every observed dimension, or one each.
- ``low=...&high=...``: bounds, one value per dimension of the *full* observation (default: the
  env's entry in :data:`DEFAULT_DISCRETISATION`, else the space's bounds, which must then be
  finite for the observed dimensions).
- ``actions=5``: for a ``Box`` action space, that many evenly spaced values per action
  dimension, from its low to its high bound (their product for several dimensions); required,
  as a continuous action space is refused without it.

The canonical name (:attr:`ContinuousTarget.canonical`) writes every option out, so two spellings of
one discretisation name the same task.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from landmark_rl.continuous import dynamics
from landmark_rl.continuous.discretise import Discretiser
from landmark_rl.errors import LandmarkRLError

GYM_PREFIX = "gym:"
OPTIONS = ("observe", "bins", "low", "high", "actions")

#: The documented default discretisation of the compiled environments: (bins per dimension,
#: low, high) of the full observation. CartPole's velocities are unbounded in its space; its
#: position and angle bounds are the termination thresholds (±2.4, ±12°).
DEFAULT_DISCRETISATION: dict[str, tuple[int, tuple[float, ...], tuple[float, ...]]] = {
    "CartPole-v1": (
        6,
        (-2.4, -3.0, -dynamics._CP_THETA_THRESHOLD, -3.5),
        (2.4, 3.0, dynamics._CP_THETA_THRESHOLD, 3.5),
    ),
    "MountainCar-v0": (12, (-1.2, -0.07), (0.6, 0.07)),
    "Acrobot-v1": (
        4,
        (-1.0, -1.0, -1.0, -1.0, -dynamics._AC_MAX_VEL_1, -dynamics._AC_MAX_VEL_2),
        (1.0, 1.0, 1.0, 1.0, dynamics._AC_MAX_VEL_1, dynamics._AC_MAX_VEL_2),
    ),
}
#: Bins per dimension of any other Box env when ``bins`` is not given.
FALLBACK_BINS = 6


def split_target(target: str) -> tuple[str, dict[str, str]]:
    """``gym:<id>?k=v&...`` → (id, {k: v}); unknown or repeated options are refused."""
    body = target[len(GYM_PREFIX) :] if target.startswith(GYM_PREFIX) else target
    env_id, _, query = body.partition("?")
    options: dict[str, str] = {}
    for item in filter(None, query.split("&")):
        key, sep, value = item.partition("=")
        if not sep or key not in OPTIONS:
            raise LandmarkRLError(
                f"TARGET {target}: option {item!r}: expected one of "
                f"{', '.join(o + '=...' for o in OPTIONS)}"
            )
        if key in options:
            raise LandmarkRLError(f"TARGET {target}: option {key} given twice")
        options[key] = value
    return env_id, options


def _numbers(target: str, key: str, text: str, kind: type) -> list[Any]:
    try:
        values = [kind(v) for v in text.split(",")]
    except ValueError:
        raise LandmarkRLError(
            f"TARGET {target}: {key}={text}: expected comma-separated "
            f"{'integers' if kind is int else 'numbers'}"
        ) from None
    return values


@dataclass(frozen=True, eq=False)
class ContinuousTarget:
    """A Gymnasium env with a Box observation space and its discretisation.

    Attributes:
        name: the TARGET as written.
        canonical: the TARGET with every option written out (one name per discretisation).
        env_id: the Gymnasium id.
        discretiser: the :class:`Discretiser` of its observations.
        n_actions: discrete actions the agent chooses from.
        action_values: for a Box action space, the (n_actions, k) action values; else ``None``.
        action_start: ``start`` of a Discrete action space.
        kind: the compiled dynamics (:data:`dynamics.COMPILED_ENVS`), or ``None`` (Python loop).
        time_limit: the env's ``max_episode_steps`` (``None``: none).
    """

    name: str
    canonical: str
    env_id: str
    discretiser: Discretiser
    n_actions: int
    action_values: np.ndarray | None
    action_start: int
    kind: int | None
    time_limit: int | None
    env: Any

    @property
    def n_observations(self) -> int:
        return self.discretiser.n_observations

    @property
    def fingerprint(self) -> str:
        """16 hex digits over what decides its runs: the canonical discretisation, the action
        values, which compiled dynamics run it (if any), the time limit, and for an env run in
        the Python loop the Gymnasium version.

        Compiled dynamics are this package's code (replayed bit for bit against the installed
        Gymnasium by the tests), so a new Gymnasium release does not change their hash; the
        runs record the Gymnasium they were made with all the same.
        """
        actions = None if self.action_values is None else self.action_values.tolist()
        content: list[Any] = [self.canonical, actions, self.kind, self.time_limit]
        if self.kind is None:
            import gymnasium

            content.append(gymnasium.__version__)
        return hashlib.sha256(json.dumps(content).encode()).hexdigest()[:16]

    @property
    def compiled(self) -> bool:
        """Whether episodes run in the compiled kernel."""
        return self.kind is not None

    @property
    def unwrapped(self) -> ContinuousTarget:
        # The command line asks a Gym target for ``unwrapped.model``: there is none.
        return self

    model = None

    def env_action(self, a: int) -> Any:
        """The action passed to ``env.step`` for the agent's action index ``a``."""
        if self.action_values is not None:
            return self.action_values[a].astype(self.env.action_space.dtype)
        return a + self.action_start


def is_continuous(target: str, env: Any) -> bool:
    """Whether a ``gym:`` TARGET (its made env) is one for this module: options given, or a Box
    observation space."""
    from gymnasium.spaces import Box

    return "?" in target or isinstance(env.observation_space, Box)


def continuous_target(target: str, env: Any) -> ContinuousTarget:
    """The :class:`ContinuousTarget` a ``gym:<id>[?options]`` TARGET names, given its made env.

    Raises:
        LandmarkRLError: an option is malformed; the observation space is not a 1-D Box; an
            observed dimension has infinite bounds and none are given; the action space is a
            Box and ``actions`` is not given.
    """
    from gymnasium.spaces import Box, Discrete

    env_id, options = split_target(target)
    space = env.observation_space
    if not isinstance(space, Box) or len(space.shape) != 1:
        raise LandmarkRLError(
            f"TARGET {target}: discretisation options need a 1-D Box observation space, got {space}"
        )
    n_dims = int(space.shape[0])
    default = DEFAULT_DISCRETISATION.get(env_id)
    observe = (
        _numbers(target, "observe", options["observe"], int)
        if "observe" in options
        else list(range(n_dims))
    )
    bins = (
        _numbers(target, "bins", options["bins"], int)
        if "bins" in options
        else [default[0] if default else FALLBACK_BINS]
    )
    if len(bins) == 1:
        bins = bins * len(observe)
    if len(bins) != len(observe):
        raise LandmarkRLError(
            f"TARGET {target}: bins: expected 1 or {len(observe)} values (one per observed "
            f"dimension), got {len(bins)}"
        )
    bounds = []
    for key, space_bound, index in (("low", space.low, 1), ("high", space.high, 2)):
        if key in options:
            values = _numbers(target, key, options[key], float)
            if len(values) != n_dims:
                raise LandmarkRLError(
                    f"TARGET {target}: {key}: expected {n_dims} values (one per dimension of "
                    f"the observation), got {len(values)}"
                )
        elif default is not None:
            values = list(default[index])  # type: ignore[arg-type]
        else:
            values = [float(v) for v in space_bound]
        bounds.append(values)
    low, high = bounds
    if not all(0 <= i < n_dims for i in observe):
        raise LandmarkRLError(
            f"TARGET {target}: observe: expected dimensions in 0..{n_dims - 1}, got "
            f"{options.get('observe')}"
        )
    try:
        discretiser = Discretiser(
            np.array(observe),
            np.array([low[i] for i in observe]),
            np.array([high[i] for i in observe]),
            np.array(bins),
            n_dims,
        )
    except LandmarkRLError as error:
        raise LandmarkRLError(f"TARGET {target}: {error}") from None
    action_values = None
    action_start = 0
    actions = env.action_space
    if isinstance(actions, Discrete):
        if "actions" in options:
            raise LandmarkRLError(
                f"TARGET {target}: actions= discretises a Box action space; this one is {actions}"
            )
        n_actions = int(actions.n)
        action_start = int(actions.start)
    elif isinstance(actions, Box):
        if "actions" not in options:
            raise LandmarkRLError(
                f"TARGET {target}: the action space {actions} is continuous; add actions=N "
                "(N evenly spaced values per action dimension) to discretise it"
            )
        (count,) = _numbers(target, "actions", options["actions"], int)
        if count < 2:
            raise LandmarkRLError(f"TARGET {target}: actions: expected ≥ 2, got {count}")
        if not (np.isfinite(actions.low).all() and np.isfinite(actions.high).all()):
            raise LandmarkRLError(f"TARGET {target}: the action space {actions} is unbounded")
        axes = [
            np.linspace(lo, hi, count)
            for lo, hi in zip(actions.low.ravel(), actions.high.ravel(), strict=True)
        ]
        action_values = np.array(list(itertools.product(*axes)), dtype=np.float64).reshape(
            -1, *actions.shape
        )
        n_actions = len(action_values)
    else:
        raise LandmarkRLError(
            f"TARGET {target}: the action space must be Discrete or Box, got {actions}"
        )
    spec = getattr(env, "spec", None)
    limit = getattr(spec, "max_episode_steps", None)
    kind = dynamics.COMPILED_ENVS.get(env_id)
    made_with = dict(getattr(spec, "kwargs", None) or {})
    made_with.pop("render_mode", None)
    if kind is not None and (limit != dynamics.TIME_LIMIT[kind] or made_with):
        # Made with another time limit or other arguments: not the env the kernel compiles.
        kind = None
    query = "&".join(
        [
            "observe=" + ",".join(map(str, observe)),
            "bins=" + ",".join(map(str, bins)),
            "low=" + ",".join(f"{v:.17g}" for v in low),
            "high=" + ",".join(f"{v:.17g}" for v in high),
        ]
        + ([f"actions={options['actions']}"] if "actions" in options else [])
    )
    return ContinuousTarget(
        name=target if target.startswith(GYM_PREFIX) else GYM_PREFIX + target,
        canonical=f"{GYM_PREFIX}{env_id}?{query}",
        env_id=env_id,
        discretiser=discretiser,
        n_actions=n_actions,
        action_values=action_values,
        action_start=action_start,
        kind=kind,
        time_limit=int(limit) if limit is not None else None,
        env=env,
    )


#: Prefix of the domain name of a continuous target (a safe file-name component, for specs and
#: result stores): ``gym:CartPole-v1?observe=0,2&bins=10`` is
#: ``gym_CartPole-v1+observe_0_2+bins_10``.
DOMAIN_PREFIX = "gym_"


def domain_name(target: str) -> str:
    """The domain name of a ``gym:`` TARGET: options joined by ``+``, values by ``_`` (in the
    order written); :func:`target_of_domain` reads it back."""
    env_id, options = split_target(target)
    parts = [env_id]
    for key, value in options.items():
        values = [v.strip().replace("e+", "e") for v in value.split(",")]
        parts.append("_".join([key, *values]))
    return DOMAIN_PREFIX + "+".join(parts)


def is_domain_name(name: object) -> bool:
    """Whether ``name`` is a domain name of :func:`domain_name`."""
    return isinstance(name, str) and name.startswith(DOMAIN_PREFIX)


def target_of_domain(name: str) -> str:
    """The ``gym:`` TARGET of a domain name of :func:`domain_name`."""
    env_id, *parts = name[len(DOMAIN_PREFIX) :].split("+")
    options = []
    for part in parts:
        key, _, values = part.partition("_")
        options.append(f"{key}={values.replace('_', ',')}")
    return GYM_PREFIX + env_id + ("?" + "&".join(options) if options else "")
