"""Episode ends for imported ``.POMDP`` files, which have none of their own.

``--success-reward R`` turns every transition whose reward is at least R into a success: the
transition is redirected from its target s' to a new absorbing state ``<s'>-goal`` that is terminal
and a goal, observes exactly like s' (so the agent sees what the file says it sees) and shares the
place of s' (so the ground-truth landmarks do not change). Transitions out of terminal states are
left alone: the agent never acts there.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from landmark_rl.errors import PomdpFileError
from landmark_rl.model import GridLayout


def _unique(name: str, taken: set[str]) -> str:
    candidate = f"{name}-goal"
    k = 2
    while candidate in taken:
        candidate = f"{name}-goal{k}"
        k += 1
    taken.add(candidate)
    return candidate


def apply_episode_options(fields: dict[str, Any], success_reward: float) -> dict[str, Any]:
    """Add absorbing goal twins for the transitions rewarded with at least ``success_reward``.

    ``fields`` are the ``.POMDP`` reader's: FinitePOMDP's arguments, with the names
    (``state_names``...) and the presentation parts (``name``, ``layout``, ``card``) each on its
    own; a new dict is returned. When rewards depend on the observation, a transition's reward
    is its expectation over the observation drawn after it.
    """
    T = np.asarray(fields["transitions"], dtype=np.float64)
    O_ = np.asarray(fields["observations"], dtype=np.float64)
    R = np.asarray(fields["rewards"], dtype=np.float64)
    A, S, _ = T.shape
    terminal = np.asarray(fields["terminal"], dtype=bool)
    expected = np.einsum("asto,ato->ast", R, O_) if R.ndim == 4 else R
    success = (T > 0) & (expected >= success_reward) & ~terminal[None, :, None]
    targets = np.flatnonzero(success.any(axis=(0, 1)))
    if len(targets) == 0:
        possible = expected[(T > 0) & ~terminal[None, :, None]]
        top = float(possible.max()) if possible.size else float("nan")
        raise PomdpFileError(
            f"--success-reward {success_reward:g}: no transition earns that much "
            f"(the largest reward of a possible transition is {top:g})"
        )
    K = len(targets)
    S2 = S + K
    twins = np.arange(S, S2)
    T2 = np.zeros((A, S2, S2))
    T2[:, :S, :S] = T
    hit = success[:, :, targets]
    T2[:, :S, twins] = np.where(hit, T[:, :, targets], 0.0)
    T2[:, :S, targets] = np.where(hit, 0.0, T[:, :, targets])
    T2[:, twins, twins] = 1.0  # absorbing
    O2 = np.concatenate([O_, O_[:, targets]], axis=1)
    R2 = np.zeros((A, S2, S2, *R.shape[3:]))
    R2[:, :S, :S] = R
    R2[:, :S, twins] = R[:, :, targets]
    start = np.concatenate([np.asarray(fields["start"], dtype=np.float64), np.zeros(K)])
    goal = fields.get("goal")
    goal = np.zeros(S, dtype=bool) if goal is None else np.asarray(goal, dtype=bool)
    names = fields.get("state_names") or [f"s{j}" for j in range(S)]
    taken = set(names)
    places = fields.get("places")
    places = np.arange(S, dtype=np.int64) if places is None else np.asarray(places, np.int64)
    out = dict(fields)
    out.update(
        transitions=T2,
        observations=O2,
        rewards=R2,
        start=start,
        terminal=np.concatenate([terminal, np.ones(K, dtype=bool)]),
        goal=np.concatenate([goal, np.ones(K, dtype=bool)]),
        state_names=[*names, *(_unique(names[t], taken) for t in targets)],
        places=np.concatenate([places, places[targets]]),
    )
    layout = fields.get("layout")
    if layout is not None:
        pos = np.asarray(layout.positions)
        phase = None if layout.phase is None else np.asarray(layout.phase)
        out["layout"] = GridLayout(
            cells=layout.cells,
            positions=np.concatenate([pos, pos[targets]]),
            phase=None if phase is None else np.concatenate([phase, phase[targets]]),
        )
    return out
