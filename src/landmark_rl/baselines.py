"""What the fully observable MDP under a POMDP allows: the optimum that learners are compared with.

:func:`optimal_steps` solves the MDP the agents would face if they saw the true state (value
iteration on the sparse model, nothing S × S): the expected number of steps to a terminal state
from the start distribution under the min-steps policy, and the optimal expected discounted
return for the model's rewards. :func:`fully_observable` is that MDP as a FinitePOMDP whose
observation is the state (the model ``sarsa_state`` learns on).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_array
from scipy.sparse.csgraph import breadth_first_order

from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP, ModelNames, Presentation

#: Value iteration stops when no value changes by more than this (relative to 1 + |value|).
VI_TOLERANCE = 1e-13
#: ... or after this many sweeps, with a one-line error (no proper policy, or γ = 1 with rewards
#: that never end).
VI_MAX_SWEEPS = 1_000_000


@dataclass(frozen=True, eq=False)
class Optimum:
    """The fully observable optimum of a model.

    Attributes:
        steps: expected steps to a goal (or terminal) state from the start distribution under
            the min-steps policy (``inf`` when some start state cannot reach one).
        discounted_return: optimal expected discounted return from the start distribution,
            Σ_s start(s) V*(s).
        gamma: the discount used for ``discounted_return``.
        state_steps: (S,) expected steps of each state (0 at the target states).
        q_steps: (S, A) expected steps after taking a in s, then acting min-steps.
        state_values: (S,) V*(s) of the discounted return (0 at terminals).
        q_values: (S, A) Q*(s, a) of the discounted return.
    """

    steps: float
    discounted_return: float
    gamma: float
    state_steps: np.ndarray
    q_steps: np.ndarray
    state_values: np.ndarray
    q_values: np.ndarray

    def to_dict(self) -> dict[str, float]:
        """The two headline numbers as plain data."""
        return {
            "steps": float(self.steps),
            "discounted_return": float(self.discounted_return),
            "gamma": float(self.gamma),
        }


def expected_rewards(model: FinitePOMDP) -> np.ndarray:
    """(S·A,) expected immediate reward of row ``s * A + a``: Σ_s' T(s'|s,a) R̄(s,a,s').

    R̄(s, a, s') = Σ_o O(o | a, s') R(s, a, s', o) when rewards depend on the observation.
    """
    S, A = model.n_states, model.n_actions
    out = np.zeros(S * A, dtype=np.float64)
    triples = model.reward_triples()
    if model.reward_depends_on_observation:
        a, s, s2, o, r = triples
        obs = model.sparse_observations
        r = r * np.asarray(obs[s2 * A + a, o]).reshape(-1)
    else:
        a, s, s2, r = triples
    if len(r) == 0:
        return out
    trans = model.sparse_transitions
    p = np.asarray(trans[s * A + a, s2]).reshape(-1)
    np.add.at(out, s * A + a, p * r)
    return out


#: What :func:`optimal_steps` counts the steps to: a goal state (a terminal that is not a goal
#: ends the episode without reaching it: a dead end), or any terminal state.
STEP_TARGETS = ("goal", "terminal")


def _can_reach(model: FinitePOMDP, target: np.ndarray) -> np.ndarray:
    """(S,) bool: some policy reaches a ``target`` state from s with positive probability
    (no path continues through a terminal state: the episode ends there)."""
    S = model.n_states
    _, s, s2, _ = model.transition_triples()
    acting = ~np.asarray(model.terminal, dtype=bool)[s]
    s, s2 = s[acting], s2[acting]
    # Edges reversed (s' → s) from a virtual root S linked to every target state.
    targets = np.flatnonzero(target)
    rows = np.concatenate([s2, np.full(len(targets), S)])
    cols = np.concatenate([s, targets])
    graph = csr_array((np.ones(len(rows)), (rows, cols)), shape=(S + 1, S + 1))
    order = breadth_first_order(graph, S, directed=True, return_predecessors=False)
    reach = np.zeros(S + 1, dtype=bool)
    reach[order] = True
    return reach[:S]


def _min_steps(model: FinitePOMDP, to: str) -> tuple[np.ndarray, np.ndarray]:
    """(V, Q) of expected steps to a target state under the min-steps policy (value iteration)."""
    S, A = model.n_states, model.n_actions
    trans = model.sparse_transitions
    target = np.asarray(model.goal if to == "goal" else model.terminal, dtype=bool)
    reach = _can_reach(model, target)
    # A row that may enter a state that can never reach a terminal costs infinitely many steps.
    bad_row = (trans @ (~reach).astype(np.float64)) > 0
    v = np.zeros(S)
    v[~reach] = np.inf
    finite = reach & ~target
    for _ in range(VI_MAX_SWEEPS):
        vv = np.where(np.isfinite(v), v, 0.0)
        q = 1.0 + trans @ vv
        q[bad_row] = np.inf
        q = q.reshape(S, A)
        new = v.copy()
        new[finite] = q[finite].min(axis=1)
        new[target] = 0.0
        both = np.isfinite(new) & np.isfinite(v)
        change = np.abs(new[both] - v[both]) / (1.0 + np.abs(new[both]))
        moved = (np.isfinite(new) != np.isfinite(v)).any()
        v = new
        if not moved and (change.size == 0 or change.max() <= VI_TOLERANCE):
            q[target] = 0.0
            return v, q
    raise LandmarkRLError(
        f"{model.name}: value iteration of the expected steps did not converge in "
        f"{VI_MAX_SWEEPS} sweeps (a state reaches a terminal only under no proper policy)"
    )


def _discounted(model: FinitePOMDP, gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """(V*, Q*) of the expected discounted return (value iteration, V = 0 at terminals)."""
    S, A = model.n_states, model.n_actions
    trans = model.sparse_transitions
    terminal = np.asarray(model.terminal, dtype=bool)
    reward = expected_rewards(model)
    v = np.zeros(S)
    for _ in range(VI_MAX_SWEEPS):
        q = (reward + gamma * (trans @ v)).reshape(S, A)
        new = q.max(axis=1)
        new[terminal] = 0.0
        change = np.abs(new - v) / (1.0 + np.abs(new))
        v = new
        if change.max() <= VI_TOLERANCE:
            q[terminal] = 0.0
            return v, q
        if not np.isfinite(v).all():
            break
    raise LandmarkRLError(
        f"{model.name}: value iteration of the discounted return did not converge with "
        f"gamma={gamma:g} (with gamma = 1 the task needs a proper policy and bounded returns)"
    )


def optimal_steps(model: FinitePOMDP, *, gamma: float | None = None, to: str = "goal") -> Optimum:
    """The fully observable optimum of ``model`` (value iteration on its sparse MDP).

    Args:
        model: any FinitePOMDP; only its states, transitions, rewards, start and terminals are
            used (the observations are ignored: the agent is assumed to see the state).
        gamma: discount of the returned discounted return; ``None`` → ``model.discount``.
        to: ``"goal"`` (default): steps to a goal state, a terminal that is not a goal being a
            dead end (infinitely many steps); ``"terminal"``: steps to any terminal state. The
            paper's domains have no other terminal than their goals, so both agree there.

    Returns:
        An :class:`Optimum`; ``steps`` is Σ_s start(s) · (expected steps from s).

    Raises:
        LandmarkRLError: value iteration did not converge.
    """
    g = float(model.discount if gamma is None else gamma)
    if not 0.0 <= g <= 1.0:
        raise LandmarkRLError(f"gamma must lie in [0, 1], got {gamma!r}")
    if to not in STEP_TARGETS:
        raise LandmarkRLError(f"to must be one of {', '.join(STEP_TARGETS)}, got {to!r}")
    v_steps, q_steps = _min_steps(model, to)
    v_ret, q_ret = _discounted(model, g)
    start = np.asarray(model.start, dtype=np.float64)
    on = start > 0
    steps = float(start[on] @ v_steps[on])
    ret = float(start[on] @ v_ret[on])
    return Optimum(steps, ret, g, v_steps, q_steps, v_ret, q_ret)


def fully_observable(model: FinitePOMDP) -> FinitePOMDP:
    """The MDP under ``model`` as a FinitePOMDP whose observation is the state.

    Same states, actions, transitions, start, terminals and goals; observation ``s'`` after
    landing in ``s'`` (deterministic, so simulating it draws no observation). Rewards R(s, a, s');
    a model whose rewards depend on the observation gets R̄(s, a, s') = Σ_o O(o | a, s')
    R(s, a, s', o), which keeps every expected return.

    It is what ``sarsa_state`` learns on. Gymnasium-style: observation space ``Discrete(S)``
    (the state), action space the model's ``Discrete(A)``, rewards R̄(s, a, s'), the model's
    start distribution and terminal states; episodes end at a terminal state or after
    ``max_steps`` actions.
    """
    S, A = model.n_states, model.n_actions
    states = np.tile(np.arange(S), A)
    actions = np.repeat(np.arange(A), S)
    if model.reward_depends_on_observation:
        a, s, s2, o, r = model.reward_triples()
        obs = model.sparse_observations
        r = r * np.asarray(obs[s2 * A + a, o]).reshape(-1)
        rewards: tuple[np.ndarray, ...] = (a, s, s2, r)
    else:
        rewards = model.reward_triples()
    return FinitePOMDP.from_triples(
        S, A, S,
        transitions=model.transition_triples(),
        observations=(actions, states, states, np.ones(S * A)),
        rewards=rewards,
        start=model.start, terminal=model.terminal, goal=model.goal, discount=model.discount,
        names=ModelNames(model.state_names, model.action_names, model.state_names),
        places=model.places, designer_landmarks=(),
        presentation=Presentation(f"{model.name} (fully observable)", model.layout),
    )  # fmt: skip
