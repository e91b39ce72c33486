"""The ground truth of a model: its sizes, its landmarks and its fingerprint, as plain data.

A sweep stores one :class:`DomainTruth` per domain when it starts (``truth.json`` of the spec
directory); the report reads the landmarks from there instead of rebuilding the domain from
today's code, and a run whose domain no longer has the stored fingerprint is refused. The ground
truth is computed here from a model's emissions (:func:`landmark_observations` and the functions
beside it); :class:`~landmark_rl.model.FinitePOMDP`'s properties call them, and
:attr:`FinitePOMDP.truth <landmark_rl.model.FinitePOMDP.truth>` bundles them.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from landmark_rl.model.sparse import MAX_DENSE_ENTRIES, ModelError, unique_ints

#: Version of the JSON form of :class:`DomainTruth` (``DomainTruth.to_json``).
TRUTH_SCHEMA = 1

# --------------------------------------------------------------- the ground truth of emissions


def landmark_observations(
    states: np.ndarray, observations: np.ndarray, places: np.ndarray, n_observations: int
) -> np.ndarray:
    """Sorted landmark observations of the emissions ``(states[i], observations[i])``.

    An observation is a landmark when exactly one place emits it with positive probability
    (docs/semantics.md#landmarks); by default every state is its own place.
    """
    place_obs = unique_ints(places[states] * n_observations + observations)
    counts = np.bincount(place_obs % n_observations, minlength=n_observations)
    return np.flatnonzero(counts == 1)


def observation_mask(indices: Any, n_observations: int) -> np.ndarray:
    """(O,) bool mask with ``True`` at ``indices``."""
    mask = np.zeros(n_observations, dtype=bool)
    mask[np.asarray(indices, dtype=np.int64).reshape(-1)] = True
    return mask


def emitting_states(states: np.ndarray, observations: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Sorted states that emit an observation of ``mask`` (the landmark states of Table 1)."""
    return unique_ints(states[mask[observations]])


def emitted_observations(
    states: np.ndarray, observations: np.ndarray, state_mask: np.ndarray
) -> np.ndarray:
    """Sorted observations emitted by the states of ``state_mask`` (the goal observations)."""
    return unique_ints(observations[state_mask[states]])


# --------------------------------------------------------------------------- the fingerprint


def fingerprint(model: Any) -> str:
    """16 hex digits of SHA-256 over everything that shapes an episode or its scoring.

    ``model`` is a :class:`~landmark_rl.model.FinitePOMDP` (not imported here: it imports this).

    Dynamics, rewards, start and episode ends, places, designer landmarks and names: two models
    with the same fingerprint give the same runs. Sweeps fold it into their spec hash, so results
    of an older version of a domain are never mixed with a newer one's.

    Models whose dense arrays fit :data:`MAX_DENSE_ENTRIES` hash those arrays, one action at a
    time; larger models hash their sparse form. The dense digest is kept because every committed
    spec hash (the paper's five domains are all small) is made of it.
    """
    A, S, n_obs = model.n_actions, model.n_states, model.n_observations
    shapes = {
        "transitions": (A, S, S),
        "observations": (A, S, n_obs),
        "rewards": model.reward_shape,
    }
    digest = hashlib.sha256()
    if all(int(np.prod(shape, dtype=object)) <= MAX_DENSE_ENTRIES for shape in shapes.values()):
        for kind, shape in shapes.items():
            digest.update(str(shape).encode())
            for a in range(A):
                digest.update(np.ascontiguousarray(model._dense_block(kind, a)).tobytes())
    else:
        digest.update(b"sparse-v1")
        for kind, shape in shapes.items():
            digest.update(f"{kind}{shape}".encode())
        for array in model._stored_arrays():
            digest.update(str(array.shape).encode())
            digest.update(np.ascontiguousarray(array).tobytes())
    for array in (model.start, model.terminal, model.goal, model.places):
        digest.update(str(array.shape).encode())
        digest.update(np.ascontiguousarray(array).tobytes())
    names = [model.state_names, model.action_names, model.observation_names]
    extra = {"discount": model.discount, "designer": model.designer_landmarks, "names": names}
    digest.update(json.dumps(extra, sort_keys=True).encode())
    return digest.hexdigest()[:16]


# --------------------------------------------------------------------------- DomainTruth

_INDEX_FIELDS = (
    "landmark_observations",
    "designer_landmark_observations",
    "goal_observations",
    "landmark_states",
    "designer_landmark_states",
)
_SIZE_FIELDS = ("n_states", "n_actions", "n_observations")


@dataclass(frozen=True, eq=False)
class DomainTruth:
    """What a domain's model is, as a report needs it, without the model.

    Attributes:
        name: the model's name.
        n_states, n_actions, n_observations: |S|, |A|, |Ω| (Table 1).
        landmark_observations: sorted ground-truth landmark observations.
        designer_landmark_observations: sorted observations SarsaLandmark is given.
        goal_observations: sorted observations emitted by goal states.
        landmark_states: sorted states emitting a landmark (Table 1 counts these).
        designer_landmark_states: sorted states emitting a designer landmark.
        fingerprint: :func:`fingerprint` of the model (what a run checks its domain against).
    """

    name: str
    n_states: int
    n_actions: int
    n_observations: int
    landmark_observations: np.ndarray
    designer_landmark_observations: np.ndarray
    goal_observations: np.ndarray
    landmark_states: np.ndarray
    designer_landmark_states: np.ndarray
    fingerprint: str

    @classmethod
    def of(cls, model: Any) -> DomainTruth:
        """The ground truth of a FinitePOMDP (its cached properties, nothing computed twice)."""
        return cls(
            name=model.name,
            n_states=model.n_states,
            n_actions=model.n_actions,
            n_observations=model.n_observations,
            landmark_observations=model.landmark_observations,
            designer_landmark_observations=np.flatnonzero(model.designer_landmark_mask),
            goal_observations=model.goal_observations,
            landmark_states=model.landmark_states,
            designer_landmark_states=model.designer_landmark_states,
            fingerprint=model.fingerprint,
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, DomainTruth) and self.to_json() == other.to_json()

    __hash__ = None  # type: ignore[assignment]

    def to_json(self) -> dict[str, Any]:
        """Plain JSON data (lists of ints); :meth:`from_json` reads it back."""
        out: dict[str, Any] = {"schema": TRUTH_SCHEMA}
        for f in fields(self):
            value = getattr(self, f.name)
            out[f.name] = [int(v) for v in value] if f.name in _INDEX_FIELDS else value
        return out

    @classmethod
    def from_json(cls, data: Any, source: str) -> DomainTruth:
        """A DomainTruth from :meth:`to_json`'s data; one-line ModelError naming ``source``."""
        if not isinstance(data, dict):
            raise ModelError(f"{source}: expected a JSON object, found {type(data).__name__}")
        if data.get("schema") != TRUTH_SCHEMA:
            raise ModelError(
                f"{source}: truth schema {data.get('schema')!r}, expected {TRUTH_SCHEMA}"
            )
        values: dict[str, Any] = {}
        if not isinstance(data.get("name"), str):
            raise ModelError(f"{source}: expected 'name' as a string")
        values["name"] = data["name"]
        for key in _SIZE_FIELDS:
            size = data.get(key)
            if isinstance(size, bool) or not isinstance(size, int) or size < 1:
                raise ModelError(f"{source}: expected {key!r} as an integer >= 1, found {size!r}")
            values[key] = size
        limits = {"states": values["n_states"], "observations": values["n_observations"]}
        for key in _INDEX_FIELDS:
            items = data.get(key)
            bound = limits["states" if key.endswith("_states") else "observations"]
            if not isinstance(items, list) or not all(
                isinstance(i, int) and not isinstance(i, bool) and 0 <= i < bound for i in items
            ):
                raise ModelError(f"{source}: expected {key!r} as a list of indices below {bound}")
            array = np.asarray(items, dtype=np.int64)
            if len(array) > 1 and not (array[1:] > array[:-1]).all():
                raise ModelError(f"{source}: {key!r} is not sorted without repeats")
            array.setflags(write=False)
            values[key] = array
        digest = data.get("fingerprint")
        if not isinstance(digest, str) or not re.fullmatch(r"[0-9a-f]{16}", digest):
            raise ModelError(f"{source}: expected 'fingerprint' as 16 hex digits, found {digest!r}")
        values["fingerprint"] = digest
        return cls(**values)
