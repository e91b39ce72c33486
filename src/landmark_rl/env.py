"""A Gymnasium environment over any :class:`~landmark_rl.model.FinitePOMDP`.

:class:`FinitePOMDPEnv` exposes the model's observations and actions as ``Discrete`` spaces and
hides the state (it is in ``info["state"]``, for analysis only). It samples with
:func:`landmark_rl.model.sample_start` and :func:`landmark_rl.model.sample_step` (the plain-Python
episode start and step of the reference learners) on ``model.kernel_arrays`` using
``self.np_random``, in the order the compiled kernels use, so a seeded environment consumes
randomness exactly like them:

* ``reset``: the start state (one draw unless a single start state), then the first observation
  from ``observations[0, s0]`` (one draw unless a single possible observation);
* ``step(a)``: the successor ``s2`` from row ``(s, a)``, then the observation from row
  ``(s2, a)``; the reward is ``R[a, s, s2]`` or ``R[a, s, s2, o]``.

An episode terminates when it enters a terminal state; ``info["success"]`` says whether that state
is a goal. The environment never truncates; the registered domains get ``max_episode_steps=5000``
(docs/semantics.md#learning) through Gymnasium's ``TimeLimit`` wrapper.

The paper's five domains are registered as ``landmark_rl/<Name>-v0``
(``landmark_rl.domains.GYM_IDS``) when :mod:`landmark_rl` is imported; registration stores only an
entry point string and the domain name, so no model is built until ``gymnasium.make`` is called.
"""

from __future__ import annotations

import operator
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import register, registry

from landmark_rl import figures
from landmark_rl.domains import GYM_IDS, load_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP, sample_start, sample_step

#: The step limit of the registered domains (docs/semantics.md#learning: at most 5000 steps per
#: episode).
MAX_EPISODE_STEPS = 5000

_ENTRY_POINT = "landmark_rl.env:FinitePOMDPEnv"


class FinitePOMDPEnv(gymnasium.Env):
    """A finite POMDP as a Gymnasium environment with discrete observations and actions.

    Give either a model or the name of one of the paper's domains::

        env = FinitePOMDPEnv(domain="four_rooms", render_mode="ansi")
        obs, info = env.reset(seed=1)
        obs, reward, terminated, truncated, info = env.step(0)

    Args:
        model: the POMDP to run.
        domain: instead of ``model``, a domain name for :func:`landmark_rl.domains.load_domain`.
        render_mode: ``None``, ``"ansi"`` (the grid with the agent as ``@``, or a line naming
            the state and observation for non-grid models) or ``"rgb_array"`` (a uint8 image,
            see :func:`landmark_rl.figures.rgb_map`).

    Attributes:
        model: the :class:`FinitePOMDP`.
        state: the hidden state (``None`` before the first reset).
        last_observation: the observation last returned.
    """

    # Declared as gymnasium.Env declares it (a plain attribute: a ClassVar here is an incompatible
    # override for mypy); gymnasium.make reads it from the class, so it stays a class attribute.
    metadata: dict[str, Any] = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}  # noqa: RUF012

    def __init__(
        self,
        model: FinitePOMDP | None = None,
        *,
        domain: str | None = None,
        render_mode: str | None = None,
    ) -> None:
        if (model is None) == (domain is None):
            raise LandmarkRLError("FinitePOMDPEnv: give exactly one of model= or domain=")
        if model is None:
            model = load_domain(domain)
        if not isinstance(model, FinitePOMDP):
            raise LandmarkRLError(
                f"FinitePOMDPEnv: model must be a FinitePOMDP, got {type(model).__name__}"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise LandmarkRLError(
                f"render_mode {render_mode!r} is not supported; expected one of "
                f"{', '.join(self.metadata['render_modes'])} or None"
            )
        self.model = model
        self.render_mode = render_mode
        self.observation_space = spaces.Discrete(model.n_observations)
        self.action_space = spaces.Discrete(model.n_actions)
        self._arrays = model.kernel_arrays
        self.state: int | None = None
        self.last_observation: int | None = None
        self._done = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        """Start an episode: draw the start state, then the first observation.

        Args:
            seed: reseeds ``self.np_random`` (Gymnasium semantics).
            options: unused; accepted for the Gymnasium API.

        Returns:
            ``(observation, {"state": s0})``.
        """
        super().reset(seed=seed)
        state, observation = sample_start(self.np_random, self._arrays)
        self.state, self.last_observation, self._done = state, observation, False
        return observation, {"state": state}

    def step(self, action: Any) -> tuple[int, float, bool, bool, dict[str, Any]]:
        """Take an action: sample the successor state, then the observation.

        Returns:
            ``(observation, reward, terminated, False, {"state": s2, "success": bool})``.

        Raises:
            LandmarkRLError: before ``reset``, after the episode ended, or on an invalid action.
        """
        if self.state is None:
            raise LandmarkRLError("FinitePOMDPEnv.step called before reset()")
        if self._done:
            raise LandmarkRLError(
                "FinitePOMDPEnv.step called after the episode ended; call reset()"
            )
        try:
            if isinstance(action, (bool, np.bool_)):
                raise TypeError
            a = operator.index(action)
        except TypeError:
            raise LandmarkRLError(
                f"action must be an integer in 0..{self.model.n_actions - 1}, got {action!r}"
            ) from None
        if not 0 <= a < self.model.n_actions:
            raise LandmarkRLError(f"action {a} is out of range 0..{self.model.n_actions - 1}")
        s2, observation, reward, terminated = sample_step(
            self.np_random, self._arrays, self.state, a
        )
        success = bool(self._arrays.goal[s2])
        self.state, self.last_observation, self._done = s2, observation, terminated
        return observation, reward, terminated, False, {"state": s2, "success": success}

    def render(self) -> str | np.ndarray | None:
        """Render the current state in ``render_mode`` (``None`` mode: warns, returns ``None``)."""
        if self.render_mode is None:
            gymnasium.logger.warn(
                "render() called without a render_mode; pass render_mode='ansi' or 'rgb_array'"
            )
            return None
        model = self.model
        phase = None
        if model.layout is not None and model.layout.phase is not None and self.state is not None:
            phase = int(np.asarray(model.layout.phase)[self.state])
        if self.render_mode == "ansi":
            if model.layout is None:
                return (
                    figures.text_summary(model, state=self.state, observation=self.last_observation)
                    + "\n"
                )
            header = ""
            if phase is not None and len(figures.phases(model)) > 1:
                header = f"[{figures.phase_title(model, phase)}]\n"
            return header + figures.text_map(model, phase=phase, agent_state=self.state) + "\n"
        return figures.rgb_map(model, phase=phase, agent_state=self.state)


def register_domains() -> list[str]:
    """Register the paper's five domains with Gymnasium (idempotent; builds no model).

    Each id of :data:`landmark_rl.domains.GYM_IDS` gets the entry point
    ``landmark_rl.env:FinitePOMDPEnv`` with ``kwargs={"domain": name}`` and
    ``max_episode_steps=5000``. Ids already registered are left alone.

    Returns:
        The ids registered by this call.
    """
    added = []
    for name, env_id in GYM_IDS.items():
        if env_id in registry:
            continue
        register(
            id=env_id,
            entry_point=_ENTRY_POINT,
            kwargs={"domain": name},
            max_episode_steps=MAX_EPISODE_STEPS,
        )
        added.append(env_id)
    return added
