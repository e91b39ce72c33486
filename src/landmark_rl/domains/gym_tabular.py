"""Gymnasium environments with a tabular model ``P`` (toy_text: FrozenLake, Taxi, CliffWalking)
compiled into a :class:`~landmark_rl.model.FinitePOMDP`.

A TARGET ``gym:<id>`` whose unwrapped env has Discrete spaces and a dict ``P[s][a]`` of
``(probability, next state, reward, terminated)`` tuples names the model written in ``P``: every
algorithm, MDD/DDCF discovery and the compiled kernels then run on it (the live env is what
``run gym:<id>`` with a Sarsa(λ) learner plays, unchanged).

The compilation:

- T(s2 | s, a) is the sum of the probabilities of ``P[s][a]``'s entries with next state s2;
  R(s, a, s2) is their reward (entries of one (s, a, s2) with different rewards are refused: a
  FinitePOMDP's reward is a function of (s, a, s2)).
- A state entered by a ``terminated`` entry is terminal (absorbing, as the episode ends there).
  A state entered both by ending and by non-ending entries gets a terminal copy, which the ending
  entries enter instead.
- A terminal state is a goal (the episode counts as a success) when the reward of entering it is
  the largest reward of any ending entry: FrozenLake's goal (1) and not its holes (0), Taxi's
  drop-off (20), CliffWalking's goal (−1, its only end).
- The start distribution is the env's ``initial_state_distrib``.

**Observation functions** (``gym:<id>?observe=NAME``) make a partially observable version; the
model's observation is ``f(s2)``, of the state entered:

- ``state`` (default): the state itself (fully observable);
- ``row``: the grid row of the agent (FrozenLake and CliffWalking: ``s // ncol``; Taxi: the taxi's
  row from ``decode``);
- ``col``: the grid column likewise.

The domain name (for specs and the store) is ``tabular_<id>`` and ``tabular_<id>+observe_<f>``
when an observation function other than ``state`` is given.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP, ModelNames, Presentation

GYM_PREFIX = "gym:"
#: Prefix of a compiled tabular Gymnasium env's domain name.
NAME_PREFIX = "tabular_"
#: The observation functions of ``?observe=`` (see the module docstring).
OBSERVATIONS = ("state", "row", "col")
#: Most states compiled (``P`` is a dict of Python lists; beyond this the live env is the way).
MAX_STATES = 200_000


@dataclass(frozen=True)
class TabularTarget:
    """A parsed ``gym:<id>[?observe=f]`` TARGET of a tabular env."""

    env_id: str
    observe: str = "state"

    @property
    def name(self) -> str:
        """The domain name: ``tabular_<id>`` (+ ``+observe_<f>`` unless ``state``)."""
        suffix = "" if self.observe == "state" else f"+observe_{self.observe}"
        return NAME_PREFIX + self.env_id.replace("/", ".") + suffix

    @property
    def target(self) -> str:
        suffix = "" if self.observe == "state" else f"?observe={self.observe}"
        return GYM_PREFIX + self.env_id + suffix


def parse_target(text: str) -> TabularTarget:
    """The :class:`TabularTarget` of a ``gym:<id>[?observe=f]`` TARGET or a ``tabular_`` name."""
    if text.startswith(NAME_PREFIX):
        body, _, option = text[len(NAME_PREFIX) :].partition("+")
        observe = "state"
        if option:
            key, _, observe = option.partition("_")
            if key != "observe":
                raise LandmarkRLError(f"domain {text!r}: expected tabular_<id>[+observe_<f>]")
        return _checked(text, body, observe)
    body = text[len(GYM_PREFIX) :] if text.startswith(GYM_PREFIX) else text
    env_id, _, query = body.partition("?")
    chosen: str | None = None
    for item in filter(None, query.split("&")):
        key, sep, value = item.partition("=")
        if key != "observe" or not sep:
            raise LandmarkRLError(
                f"TARGET {text}: option {item!r}: a tabular env takes only "
                f"observe={'|'.join(OBSERVATIONS)}"
            )
        if chosen is not None:
            raise LandmarkRLError(f"TARGET {text}: option observe given twice")
        chosen = value
    return _checked(text, env_id, "state" if chosen is None else chosen)


def _checked(text: str, env_id: str, observe: str) -> TabularTarget:
    if observe not in OBSERVATIONS:
        raise LandmarkRLError(
            f"TARGET {text}: observe={observe!r}: expected one of {', '.join(OBSERVATIONS)}"
        )
    if not env_id or not re.fullmatch(r"[\w:./-]+", env_id):
        raise LandmarkRLError(f"TARGET {text}: expected gym:<id>[?observe=f]")
    return TabularTarget(env_id, observe)


def is_tabular_env(env: Any) -> bool:
    """Whether a made env carries its whole model: Discrete spaces and a dict ``P``."""
    from gymnasium.spaces import Discrete

    base = getattr(env, "unwrapped", env)
    return (
        isinstance(getattr(env, "observation_space", None), Discrete)
        and isinstance(getattr(env, "action_space", None), Discrete)
        and isinstance(getattr(base, "P", None), dict)
    )


def _grid_position(base: Any) -> Callable[[int], tuple[int, int]]:
    """(row, col) of the agent in state s, for the ``row``/``col`` observation functions."""
    if hasattr(base, "decode"):  # Taxi: (taxi row, taxi col, passenger, destination)
        return lambda s: tuple(list(base.decode(s))[:2])
    ncol = getattr(base, "ncol", None)
    if ncol is None and hasattr(base, "shape"):
        ncol = base.shape[1]
    if ncol is None:
        raise LandmarkRLError(
            f"{type(base).__name__}: observe=row|col needs a grid env (ncol, shape or decode)"
        )
    return lambda s: divmod(int(s), int(ncol))


def observation_function(
    observe: str, base: Any, n_states: int
) -> tuple[np.ndarray, tuple[str, ...]]:
    """(observation of each state, observation names) of an observation function."""
    if observe == "state":
        return np.arange(n_states, dtype=np.int64), tuple(f"s{s}" for s in range(n_states))
    position = _grid_position(base)
    axis = 0 if observe == "row" else 1
    raw = np.asarray([position(s)[axis] for s in range(n_states)], dtype=np.int64)
    values, codes = np.unique(raw, return_inverse=True)
    return codes.astype(np.int64), tuple(f"{observe}{v}" for v in values)


def compile_env(env: Any, name: str, observe: str = "state") -> FinitePOMDP:
    """The FinitePOMDP of a tabular env's ``P`` (rules: the module docstring).

    Raises:
        LandmarkRLError: the env has no tabular ``P``; an entry is malformed; entries of one
            (s, a, s2) disagree on the reward.
    """
    if not is_tabular_env(env):
        raise LandmarkRLError(
            f"{name}: not a tabular env (needs Discrete spaces and a dict P[s][a] of "
            "(probability, next state, reward, terminated))"
        )
    base = env.unwrapped
    n_states, n_actions = int(env.observation_space.n), int(env.action_space.n)
    if n_states > MAX_STATES:
        raise LandmarkRLError(f"{name}: {n_states} states, more than MAX_STATES={MAX_STATES}")
    # (s, a, s2) → [probability, reward, ends]; a state entered by an ending entry is terminal.
    entries: dict[tuple[int, int, int, bool], list[float]] = {}
    for s in range(n_states):
        for a in range(n_actions):
            try:
                rows = base.P[s][a]
            except (KeyError, IndexError, TypeError):
                raise LandmarkRLError(f"{name}: P[{s}][{a}] is missing") from None
            for row in rows:
                p, s2, r, ends = float(row[0]), int(row[1]), float(row[2]), bool(row[3])
                if p == 0.0:
                    continue
                key = (s, a, s2, ends)
                if key in entries and entries[key][1] != r:
                    raise LandmarkRLError(
                        f"{name}: P[{s}][{a}] enters state {s2} with rewards "
                        f"{entries[key][1]} and {r}; a FinitePOMDP needs one reward per (s, a, s2)"
                    )
                entries.setdefault(key, [0.0, r])[0] += p
    ending = {(s2, r) for (_, _, s2, ends), (_, r) in entries.items() if ends}
    entered_ending = {s2 for s2, _ in ending}
    entered_plain = {s2 for (_, _, s2, ends) in entries if not ends}
    # A state entered both ways: the ending entries go to a terminal copy of it.
    copies = {s2: n_states + i for i, s2 in enumerate(sorted(entered_ending & entered_plain))}
    total = n_states + len(copies)
    terminal = np.zeros(total, dtype=bool)
    for s2 in entered_ending:
        terminal[copies.get(s2, s2)] = True
    best = max((r for _, r in ending), default=None)
    goal = np.zeros(total, dtype=bool)
    for s2, r in ending:
        if r == best:
            goal[copies.get(s2, s2)] = True
    acts, src, dst, prob, rew = [], [], [], [], []
    for (s, a, s2, ends), (p, r) in sorted(entries.items()):
        if terminal[s] and s not in copies.values():
            continue  # an absorbing state: its rows are the self-loops below
        acts.append(a)
        src.append(s)
        dst.append(copies.get(s2, s2) if ends else s2)
        prob.append(p)
        rew.append(r)
    for end in np.flatnonzero(terminal).tolist():
        for a in range(n_actions):
            acts.append(a)
            src.append(end)
            dst.append(end)
            prob.append(1.0)
            rew.append(0.0)
    emits, observation_names = observation_function(observe, base, n_states)
    originals = np.arange(total)
    for original, copy in copies.items():
        originals[copy] = original
    emits = emits[originals]
    start = np.zeros(total)
    start[:n_states] = np.asarray(base.initial_state_distrib, dtype=np.float64)
    every_action = np.repeat(np.arange(n_actions), total)
    every_state = np.tile(np.arange(total), n_actions)
    state_names = tuple(f"s{s}" for s in range(n_states)) + tuple(
        f"s{original}_end" for original in copies
    )
    action_names = tuple(f"a{a}" for a in range(n_actions))
    return FinitePOMDP.from_triples(
        total,
        n_actions,
        len(observation_names),
        transitions=(np.asarray(acts), np.asarray(src), np.asarray(dst), np.asarray(prob)),
        observations=(every_action, every_state, emits[every_state], np.ones(len(every_state))),
        rewards=(np.asarray(acts), np.asarray(src), np.asarray(dst), np.asarray(rew)),
        start=start,
        terminal=terminal,
        goal=goal,
        discount=1.0,
        names=ModelNames(state_names, action_names, observation_names),
        presentation=Presentation(
            name=name,
            card=f"Compiled from the tabular model P of a Gymnasium env ({name}); "
            "rules: landmark_rl.domains.gym_tabular.\n",
        ),
    )


@cache
def load(text: str) -> FinitePOMDP:
    """The compiled model of a ``gym:<id>[?observe=f]`` TARGET or ``tabular_`` name (cached)."""
    import gymnasium

    target = parse_target(text)
    try:
        env = gymnasium.make(target.env_id)
    except gymnasium.error.Error as error:
        raise LandmarkRLError(f"TARGET {target.target}: {error}") from None
    try:
        return compile_env(env, target.name, target.observe)
    finally:
        env.close()
