"""minigrid — one layout of a Farama MiniGrid environment, compiled into a tabular POMDP.

## Description

``minigrid:<env-id>[?seed=N&direction=0|1&actions=auto|all&max_states=N]`` names one layout of a
registered MiniGrid environment (``minigrid`` on PyPI; the optional extra
``landmark-rl[minigrid]``): the layout ``env.reset(seed=N)`` draws (default seed 0). Each seed
is a different layout (FourRooms also draws the start and the goal), so a compiled model is one
seed's layout. The model is built by breadth-first search from the start state with MiniGrid's
own ``step()``: one environment is patched in place into each reachable state and stepped once
per action.

## State Space

A state is the agent's position and direction, the carried object (type and colour) and the
grid's contents as ``Grid.encode()`` gives them (door open/closed/locked, keys and balls where they
lie), and where each object the environment refers to outside its grid lies (``self.door``,
``self.obj``, BabyAI's instruction objects). The environment's own objects are restored from a
deep copy per object configuration, never rebuilt from the encoding, so that ``step()``'s tests
on them (``self.door.is_open``, ``carrying is obj``) see the restored state. BabyAI missions with
sub-goals (``… then …``, ``… after …``, ``… and …``) keep progress outside the grid and are
refused. ``step_count`` is not state: it is set before each expansion so that MiniGrid's
time-dependent terms vanish (see Rewards). A step with ``terminated`` leads to a terminal copy of
the state it reaches (absorbing), so terminal status comes from ``terminated``, never from the view
(the agent's own cell always renders empty). The search stops with an error past ``max_states``
states (default 20 000, :data:`DEFAULT_MAX_STATES`; at most 2^21, :data:`MAX_STATES_CAP`) and
prints a progress line on stderr every 5 s (:data:`PROGRESS_SECONDS`) while it runs.

## Action Space

``actions=auto`` (default): MiniGrid's ``left``, ``right``, ``forward``; ``pickup`` and ``drop``
when the layout holds a key or a ball; ``toggle`` when it holds a door. ``actions=all``: all seven
(``done`` is a self-loop in MiniGrid's own ``step()``). Layouts with boxes (hidden contents) are
refused. Action indices of the model map to MiniGrid's through :attr:`MiniGridLayout.env_actions`.

## Observation Space

The symbolic egocentric view (``obs["image"]``, 7×7×3 by default) and, with ``direction=1``, the
agent's direction; identical views share one observation id, numbered in order of discovery. The
observation depends on the state entered only.

## Rewards

MiniGrid's own rewards, taken with ``step_count`` at 0: the goal gives exactly 1.0 (MiniGrid gives
1 − 0.9·step_count/max_steps, which depends on time and cannot be tabular), every other step 0.

## Starting State

The agent's position and direction after ``reset(seed=N)``: one start state.

## Episode End

A step MiniGrid reports as ``terminated`` (the goal, lava); a success when its reward is positive.
MiniGrid's truncation at ``max_steps`` is left to the learners' own step cap.

## Landmarks

Ground truth as for every model: an observation emitted by exactly one state. SarsaLandmark is
given every ground-truth landmark.
"""

from __future__ import annotations

import dataclasses
import re
import sys
from collections import deque
from dataclasses import dataclass, field
from functools import cache
from typing import Any
from urllib.parse import parse_qsl

import numpy as np

from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP, GridLayout, ModelNames, Presentation

#: Prefix of a TARGET naming a MiniGrid layout: ``minigrid:MiniGrid-FourRooms-v0?seed=0``.
PREFIX = "minigrid:"
#: Prefix of the same layout's domain name (a safe file name: specs, stores, figures).
NAME_PREFIX = "minigrid_"
#: States the breadth-first search may enumerate before it stops with an error.
DEFAULT_MAX_STATES = 20_000
#: The largest ``max_states`` a TARGET may ask for: 2^21, the map files' cap
#: (:data:`landmark_rl.domains.mapfile.MAX_MAP_STATES`); the search keeps a Python tuple per state.
MAX_STATES_CAP = 2**21
#: Seconds between progress lines on stderr while a layout compiles (the first after this long):
#: a large layout can search for a minute before it ends or hits its cap.
PROGRESS_SECONDS = 5.0
#: MiniGrid's actions, in its own index order (``minigrid.core.actions.Actions``).
MINIGRID_ACTIONS = ("left", "right", "forward", "pickup", "drop", "toggle", "done")
#: Actions that may change the grid (only after these is the grid re-encoded).
_GRID_ACTIONS = frozenset({3, 4, 5})
_ENV_ID_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9-]{0,70}")
_OPTIONS = ("seed", "direction", "actions", "max_states")
#: Map characters of the layout figure per MiniGrid object type (figures.py shows letters).
_CELL_CHARS = {"wall": "#", "door": "D", "goal": "G", "lava": "V", "key": "K", "ball": "A"}
_DIRECTIONS = ">v<^"  # MiniGrid's agent_dir 0 east, 1 south, 2 west, 3 north
#: Expansions re-run under another random state to catch a step() that draws randomness.
_DETERMINISM_CHECKS = 200
INSTALL_HINT = "install the extra: pip install 'landmark-rl[minigrid]'"


@dataclass(frozen=True)
class MiniGridTarget:
    """A parsed ``minigrid:`` TARGET.

    Attributes:
        env_id: the registered MiniGrid id, e.g. ``MiniGrid-FourRooms-v0``.
        seed: the reset seed that draws the layout.
        direction: observations include the agent's direction.
        actions: ``"auto"`` (the actions the layout can use) or ``"all"`` (MiniGrid's seven).
        max_states: the cap on enumerated states.
    """

    env_id: str
    seed: int = 0
    direction: bool = False
    actions: str = "auto"
    max_states: int = DEFAULT_MAX_STATES

    @property
    def name(self) -> str:
        """The domain name: ``minigrid_<env-id>_seed<N>`` (+ ``_dir``, ``_all``, ``_max<N>``).

        The cap appears only when it is not the default: it changes whether a model is built,
        never which one, but a spec keeps only the name, and a sweep's workers rebuild the
        layout from it (with the spec's cap, not the default).
        """
        name = f"{NAME_PREFIX}{self.env_id}_seed{self.seed}"
        name += ("_dir" if self.direction else "") + ("_all" if self.actions == "all" else "")
        return name + (f"_max{self.max_states}" if self.max_states != DEFAULT_MAX_STATES else "")

    @property
    def target(self) -> str:
        """The canonical TARGET string (options at their defaults left out)."""
        options = [f"seed={self.seed}"]
        if self.direction:
            options.append("direction=1")
        if self.actions != "auto":
            options.append(f"actions={self.actions}")
        if self.max_states != DEFAULT_MAX_STATES:
            options.append(f"max_states={self.max_states}")
        return f"{PREFIX}{self.env_id}?{'&'.join(options)}"


def is_minigrid_name(text: object) -> bool:
    """True when ``text`` is a ``minigrid:`` TARGET or a ``minigrid_`` domain name."""
    return isinstance(text, str) and (text.startswith(PREFIX) or text.startswith(NAME_PREFIX))


def _int_option(key: str, value: str, text: str, minimum: int, maximum: int | None = None) -> int:
    if not re.fullmatch(r"[0-9]{1,12}", value) or int(value) < minimum:
        raise LandmarkRLError(f"TARGET {text}: {key} must be an integer ≥ {minimum}, got {value!r}")
    if maximum is not None and int(value) > maximum:
        raise LandmarkRLError(
            f"TARGET {text}: {key} is {value}, more than the cap {maximum} (MAX_STATES_CAP, "
            "the map files' state cap)"
        )
    return int(value)


def parse_target(text: str) -> MiniGridTarget:
    """Parse ``minigrid:<env-id>[?key=value&...]`` or a ``minigrid_<env-id>_seed<N>`` name.

    Raises:
        LandmarkRLError: malformed id, unknown option, bad value (one line).
    """
    if text.startswith(NAME_PREFIX):
        return _parse_name(text)
    if not text.startswith(PREFIX):
        raise LandmarkRLError(f"TARGET {text!r}: expected minigrid:<env-id>[?seed=N]")
    body = text[len(PREFIX) :]
    env_id, _, query = body.partition("?")
    _check_env_id(env_id, text)
    options: dict[str, Any] = {}
    for key, value in parse_qsl(query, keep_blank_values=True, strict_parsing=False):
        if key not in _OPTIONS:
            raise LandmarkRLError(
                f"TARGET {text}: unknown option {key!r}; expected one of {', '.join(_OPTIONS)}"
            )
        if key in options:
            raise LandmarkRLError(f"TARGET {text}: option {key!r} given twice")
        if key == "seed":
            options[key] = _int_option(key, value, text, 0)
        elif key == "max_states":
            options[key] = _int_option(key, value, text, 1, MAX_STATES_CAP)
        elif key == "direction":
            if value not in ("0", "1"):
                raise LandmarkRLError(f"TARGET {text}: direction must be 0 or 1, got {value!r}")
            options[key] = value == "1"
        else:
            if value not in ("auto", "all"):
                raise LandmarkRLError(
                    f"TARGET {text}: actions must be 'auto' or 'all', got {value!r}"
                )
            options[key] = value
    if query and not options:
        raise LandmarkRLError(f"TARGET {text}: cannot read the options {query!r}")
    return MiniGridTarget(env_id, **options)


def _check_env_id(env_id: str, text: str) -> None:
    # No '_' (it separates the parts of the domain name) and no namespace '/', so that the
    # domain name stays a safe file name that reads back into the same target.
    if not _ENV_ID_RE.fullmatch(env_id):
        raise LandmarkRLError(
            f"TARGET {text}: expected a MiniGrid id of letters, digits and '-' "
            f"(e.g. MiniGrid-FourRooms-v0), got {env_id!r}"
        )


def _parse_name(text: str) -> MiniGridTarget:
    parts = text[len(NAME_PREFIX) :].split("_")
    max_states = DEFAULT_MAX_STATES
    if parts and re.fullmatch(r"max[0-9]{1,12}", parts[-1]):
        max_states = _int_option("max_states", parts.pop()[3:], text, 1, MAX_STATES_CAP)
    direction = actions_all = False
    while parts and parts[-1] in ("dir", "all"):
        flag = parts.pop()
        direction |= flag == "dir"
        actions_all |= flag == "all"
    if len(parts) != 2 or not re.fullmatch(r"seed[0-9]{1,12}", parts[1]):
        raise LandmarkRLError(
            f"domain {text!r}: expected minigrid_<env-id>_seed<N>[_dir][_all][_max<N>] "
            "(or a TARGET minigrid:<env-id>?seed=N)"
        )
    _check_env_id(parts[0], text)
    actions = "all" if actions_all else "auto"
    return MiniGridTarget(parts[0], int(parts[1][4:]), direction, actions, max_states)


def domain_name(text: str) -> str:
    """The domain name of a ``minigrid:`` TARGET (or of a domain name: itself, checked)."""
    return parse_target(text).name


# --------------------------------------------------------------------------- environment
def make_env(env_id: str) -> Any:
    """``gymnasium.make(env_id)`` of a MiniGrid environment (the package imported lazily).

    Raises:
        LandmarkRLError: minigrid is not installed, the id is unknown or not a MiniGrid env.
    """
    try:
        import minigrid  # noqa: F401  (registers the MiniGrid-* ids)
        from minigrid.minigrid_env import MiniGridEnv
    except ImportError as error:
        if error.name == "minigrid":
            raise LandmarkRLError(
                f"TARGET {PREFIX}{env_id}: the package 'minigrid' is not installed; {INSTALL_HINT}"
            ) from None
        detail = str(error).split("\n")[0]
        raise LandmarkRLError(
            f"TARGET {PREFIX}{env_id}: cannot import minigrid ({detail})"
        ) from None
    import gymnasium

    try:
        env = gymnasium.make(env_id)
    except gymnasium.error.Error as error:
        message = str(error).split("\n")[0]
        raise LandmarkRLError(f"TARGET {PREFIX}{env_id}: {message}") from None
    if not isinstance(env.unwrapped, MiniGridEnv):
        env.close()
        raise LandmarkRLError(f"TARGET {PREFIX}{env_id}: not a MiniGrid environment")
    return env


def view_key(obs: dict, direction: bool) -> bytes:
    """The bytes that identify an observation: the symbolic view (and the direction)."""
    image = np.ascontiguousarray(obs["image"], dtype=np.uint8).tobytes()
    return image + bytes([int(obs["direction"])]) if direction else image


@dataclass(frozen=True, eq=False)
class MiniGridLayout:
    """A compiled layout: the model and what maps it back onto the MiniGrid environment.

    Attributes:
        target: the parsed TARGET.
        model: the FinitePOMDP.
        env_actions: MiniGrid's action index of each model action.
        view_ids: observation id of each view key (:func:`view_key`).
        max_steps: the environment's ``max_steps`` (its reward's time scale).
        seconds: wall time of the compilation.
    """

    target: MiniGridTarget
    model: FinitePOMDP
    env_actions: tuple[int, ...]
    view_ids: dict[bytes, int] = field(repr=False)
    max_steps: int
    seconds: float


def _object_types(grid: Any) -> set[str]:
    return {obj.type for obj in grid.grid if obj is not None}


def _choose_actions(types: set[str], mode: str, text: str) -> tuple[int, ...]:
    if "box" in types:
        raise LandmarkRLError(
            f"TARGET {text}: boxes hide their contents from the grid encoding; "
            "layouts with boxes are not supported"
        )
    if mode == "all":
        return tuple(range(len(MINIGRID_ACTIONS)))
    actions = [0, 1, 2]
    if types & {"key", "ball"}:
        actions += [3, 4]
    if "door" in types:
        actions.append(5)
    return tuple(actions)


def compile_layout(target: MiniGridTarget | str) -> MiniGridLayout:
    """Enumerate one MiniGrid layout's reachable states and build its FinitePOMDP.

    Raises:
        LandmarkRLError: see :func:`parse_target` and :func:`make_env`; more than
            ``max_states`` states; a ``step()`` that is not deterministic given the state.
    """
    import time

    started = time.perf_counter()
    if isinstance(target, str):
        target = parse_target(target)
    text = target.target
    env = make_env(target.env_id)
    try:
        return _compile(env, target, text, started)
    finally:
        env.close()


#: Environment attributes that are not layout state: spaces, rendering, the random generator.
#: A snapshot shares these with the live environment instead of copying them.
_NOT_STATE = frozenset({
    "actions", "action_space", "observation_space", "reward_range", "window", "clock",
    "render_mode", "spec", "_np_random", "_np_random_seed", "np_random", "metadata",
})  # fmt: skip


def _copy_state(base: Any, state: dict[str, Any] | None = None) -> dict[str, Any]:
    """A deep copy of the environment's layout state (grid, carried object, ``self.door``, …),
    or of a snapshot ``state`` taken before (stepping mutates what it is given, so each restore
    gets a fresh copy).

    One ``deepcopy`` call copies all of them at once, so references between them survive: the
    copy's ``door`` attribute is the copy's grid cell, ``carrying is obj`` still holds. References
    back to the environment itself (BabyAI's instruction verifier keeps ``env``) and to what is
    not state (spaces, the random generator) stay the live environment's.
    """
    import copy

    memo: dict[int, Any] = {id(base): base}
    live = {}
    for key, value in vars(base).items():
        if key in _NOT_STATE:
            memo[id(value)] = value
        else:
            live[key] = value
    return copy.deepcopy(live if state is None else state, memo)


def _references(base: Any) -> tuple:
    """Where each object the environment refers to outside its grid lies: its cell index, -1
    when carried, -2 elsewhere (in the attribute order of ``vars(base)``, depth-first).

    Part of the state: two layouts with equal encodings may differ in *which* object is where
    (two yellow balls, one of them ``self.obj``), and ``step()`` may tell them apart.
    """
    from minigrid.core.grid import Grid
    from minigrid.core.world_object import WorldObj

    cells = {id(obj): i for i, obj in enumerate(base.grid.grid) if obj is not None}
    found: list[int] = []
    seen: set[int] = set()

    def walk(value: Any, depth: int) -> None:
        if id(value) in seen or depth > 6 or value is base or isinstance(value, Grid):
            return
        seen.add(id(value))
        if isinstance(value, WorldObj):
            found.append(-1 if value is base.carrying else cells.get(id(value), -2))
        elif isinstance(value, (list, tuple)):
            for item in value:
                walk(item, depth + 1)
        elif isinstance(value, dict):
            for item in value.values():
                walk(item, depth + 1)
        elif hasattr(value, "__dict__") and not isinstance(value, type):
            for item in vars(value).values():
                walk(item, depth + 1)

    for key, value in vars(base).items():
        if key not in _NOT_STATE and key not in ("grid", "carrying"):
            walk(value, 0)
    return tuple(found)


def _check_instructions(base: Any, text: str) -> None:
    """Refuse BabyAI missions whose verifier keeps progress that is not in the grid."""
    instrs = getattr(base, "instrs", None)
    if instrs is None:
        return
    from minigrid.envs.babyai.core import verifier

    if isinstance(instrs, (verifier.BeforeInstr, verifier.AfterInstr, verifier.AndInstr)):
        raise LandmarkRLError(
            f"TARGET {text}: the mission ({base.mission!r}) has sub-goals whose progress is not "
            "in the grid; layouts with such missions are not supported"
        )
    if verifier.use_done_actions:
        raise LandmarkRLError(
            f"TARGET {text}: BabyAI's use_done_actions keeps the last step's match outside the "
            "grid; it is not supported"
        )


def _compile(env: Any, target: MiniGridTarget, text: str, started: float) -> MiniGridLayout:
    import time

    base = env.unwrapped
    obs, _ = env.reset(seed=target.seed)
    env_actions = _choose_actions(_object_types(base.grid), target.actions, text)
    _check_instructions(base, text)
    n_actions = len(env_actions)

    grid_ids: dict[bytes, int] = {}

    def grid_id() -> int:
        return grid_ids.setdefault(base.grid.encode().tobytes(), len(grid_ids))

    # A state: (x, y, direction, carried (type, colour) or None, grid id, end, references)
    # where end is None for a live state, else the success flag of the terminal copy, and
    # references is :func:`_references` (empty for envs that keep no object references).
    states: list[tuple] = []
    index: dict[tuple, int] = {}
    view_ids: dict[bytes, int] = {}
    emits: list[int] = []

    def add(state: tuple, obs: dict) -> int:
        s = index.get(state)
        if s is None:
            if len(states) >= target.max_states:
                raise LandmarkRLError(
                    f"TARGET {text}: more than max_states={target.max_states} reachable "
                    "states; raise it with ?max_states=N"
                )
            s = index[state] = len(states)
            states.append(state)
            key = view_key(obs, target.direction)
            emits.append(view_ids.setdefault(key, len(view_ids)))
        return s

    def carried() -> tuple[int, int] | None:
        obj = base.carrying
        if obj is None:
            return None
        type_idx, colour_idx, _ = obj.encode()
        return int(type_idx), int(colour_idx)

    start_state = (
        *(int(v) for v in base.agent_pos),
        int(base.agent_dir),
        carried(),
        grid_id(),
        None,
        _references(base),
    )
    add(start_state, obs)
    # The environment's objects are restored from snapshots, one per object configuration
    # (grid, carried object, references), never rebuilt from the encoding: env subclasses keep
    # references to them (``self.door.is_open``, ``carrying is obj``) that a rebuilt grid breaks.
    configs: dict[tuple, dict[str, Any]] = {}

    def config(state: tuple) -> tuple:
        return state[3], state[4], state[6]

    current = config(start_state)
    configs[current] = _copy_state(base)
    rows: list[int] = []
    cols: list[int] = []
    acts: list[int] = []
    rewards: list[float] = []
    queue = deque([0])
    checks = 0

    def restore(state: tuple) -> None:
        nonlocal current
        x, y, d = state[:3]
        if config(state) != current:
            vars(base).update(_copy_state(base, configs[config(state)]))
            current = config(state)
        base.agent_pos = (x, y)
        base.agent_dir = d
        # step() adds 1 first: at 0 inside step() the goal reward is exactly 1.0 and MiniGrid's
        # truncation never fires (our runner caps episodes).
        base.step_count = -1

    def expand(state: tuple, a_env: int) -> tuple[tuple, dict, float]:
        nonlocal current
        restore(state)
        obs, reward, terminated, _, _ = base.step(a_env)
        gid, refs, carry = state[4], state[6], carried()
        if a_env in _GRID_ACTIONS:
            gid, refs = grid_id(), _references(base)
            current = (carry, gid, refs)
            if current not in configs:
                configs[current] = _copy_state(base)
        end = (float(reward) > 0) if terminated else None
        position = (int(v) for v in base.agent_pos)
        nxt = (*position, int(base.agent_dir), carry, gid, end, refs)
        return nxt, obs, float(reward)

    next_notice = started + PROGRESS_SECONDS
    while queue:
        s = queue.popleft()
        if s % 64 == 0 and time.perf_counter() >= next_notice:
            next_notice = time.perf_counter() + PROGRESS_SECONDS
            print(
                f"compiling {text}: {len(states)} states so far (cap max_states="
                f"{target.max_states}), {time.perf_counter() - started:.0f} s",
                file=sys.stderr,
                flush=True,
            )
        state = states[s]
        for a, a_env in enumerate(env_actions):
            if state[5] is not None:  # terminal: absorbing, the agent never acts here
                _edge(rows, cols, acts, rewards, s, s, a, 0.0)
                continue
            nxt, obs, reward = expand(state, a_env)
            if checks < _DETERMINISM_CHECKS:
                checks += 1
                base.np_random = np.random.default_rng(checks)
                again = expand(state, a_env)
                if again[0] != nxt or again[2] != reward:
                    raise LandmarkRLError(
                        f"TARGET {text}: step() is not deterministic given the state "
                        "(the environment draws randomness while stepping); it cannot be compiled"
                    )
            known = len(states)
            s2 = add(nxt, obs)
            if s2 == known:
                queue.append(s2)
            _edge(rows, cols, acts, rewards, s, s2, a, reward)

    is_end = np.array([st[5] is not None for st in states])
    goal = np.array([st[5] is True for st in states])
    if not goal.any():
        hint = ""
        if target.actions == "auto":
            # GoTo missions succeed only on MiniGrid's `done`, which auto leaves out (probe F7).
            every = dataclasses.replace(target, actions="all").target
            hint = f"; if success needs MiniGrid's done action, try {every}"
        raise LandmarkRLError(
            f"TARGET {text}: no reachable state ends the episode with reward{hint}"
        )
    model = _build_model(
        target, base, states, np.array(emits, dtype=np.int64), len(view_ids),
        (np.array(acts), np.array(rows), np.array(cols), np.array(rewards)),
        n_actions, is_end, goal, env_actions, len(grid_ids),
    )  # fmt: skip
    return MiniGridLayout(
        target, model, env_actions, view_ids, int(base.max_steps), time.perf_counter() - started
    )


def _edge(rows: list, cols: list, acts: list, rewards: list, s: int, s2: int, a: int, r: float):
    rows.append(s)
    cols.append(s2)
    acts.append(a)
    rewards.append(r)


def _layout(base: Any, states: list[tuple]) -> GridLayout:
    """The start grid as map characters (row = y, column = x) and each state's cell."""
    grid = base.grid
    cells = []
    for y in range(grid.height):
        row = []
        for x in range(grid.width):
            obj = grid.get(x, y)
            row.append("." if obj is None else _CELL_CHARS.get(obj.type, "."))
        cells.append("".join(row))
    positions = np.array([(st[1], st[0]) for st in states], dtype=np.int64)
    return GridLayout(cells=tuple(cells), positions=positions)


def _state_name(state: tuple, n_grids: int) -> str:
    from minigrid.core.constants import IDX_TO_COLOR, IDX_TO_OBJECT

    x, y, d, carry, gid, end = state[:6]
    name = f"({x},{y}){_DIRECTIONS[d]}"
    if carry is not None:
        name += f" {IDX_TO_COLOR[carry[1]]}-{IDX_TO_OBJECT[carry[0]]}"
    if n_grids > 1:
        name += f" g{gid}"
    if end is not None:
        name += " goal" if end else " end"
    return name


def _card_text(doc: str) -> str:
    """The module docstring as a model card: Sphinx roles (:data:`X`) as plain ``X``, since
    ``show --card`` prints the card as text."""
    return re.sub(r":[a-z]+:`~?([^`]+)`", r"``\1``", doc)


def _build_model(
    target: MiniGridTarget,
    base: Any,
    states: list[tuple],
    emits: np.ndarray,
    n_obs: int,
    coo: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    n_actions: int,
    terminal: np.ndarray,
    goal: np.ndarray,
    env_actions: tuple[int, ...],
    n_grids: int,
) -> FinitePOMDP:
    """The one place the FinitePOMDP is constructed, from COO triples (a, s, s2) → 1, reward.

    Every (s, a) has exactly one successor, so the triples are the whole transition model, and
    the model is sparse: layouts of tens of thousands of states fit (DoorKey-8x8: 9210).
    """
    n_states = len(states)
    acts, rows, cols, rews = coo
    every_action = np.repeat(np.arange(n_actions), n_states)
    every_state = np.tile(np.arange(n_states), n_actions)
    start = np.zeros(n_states)
    start[0] = 1.0
    return FinitePOMDP.from_triples(
        n_states,
        n_actions,
        n_obs,
        transitions=(acts, rows, cols, np.ones(len(acts))),
        observations=(every_action, every_state, emits[every_state], np.ones(len(every_state))),
        rewards=(acts, rows, cols, rews),
        start=start,
        terminal=terminal,
        goal=goal,
        discount=0.9,
        names=ModelNames(
            states=tuple(_state_name(st, n_grids) for st in states),
            actions=tuple(MINIGRID_ACTIONS[a] for a in env_actions),
            observations=tuple(f"view{o}" for o in range(n_obs)),
        ),
        presentation=Presentation(
            name=target.name,
            layout=_layout(base, states),
            card=_card_text(__doc__ or "") + f"\n\nCompiled from {target.target}.\n",
        ),
    )


@cache
def _compiled(target: MiniGridTarget) -> MiniGridLayout:
    return compile_layout(target)


def load_layout(text: str) -> MiniGridLayout:
    """The compiled layout a ``minigrid:`` TARGET or ``minigrid_`` name names (cached per target:
    the same layout under another ``max_states`` is compiled again, with that cap)."""
    return _compiled(parse_target(text))


def load(text: str) -> FinitePOMDP:
    """The FinitePOMDP of a ``minigrid:`` TARGET or ``minigrid_`` domain name (cached)."""
    return load_layout(text).model


# --------------------------------------------------------------------------- Gymnasium view
def discrete_env(text: str) -> Any:
    """The real MiniGrid env of a TARGET with Discrete spaces: the model's observation ids and
    action subset, for the generic Gymnasium loop (``learn(env, ...)``) on the same layout.

    Every reset uses the layout's seed, so each episode is played on the compiled layout.
    """
    import gymnasium
    from gymnasium.spaces import Discrete

    layout = load_layout(text)

    class MiniGridDiscrete(gymnasium.Wrapper):
        def __init__(self, env: Any) -> None:
            super().__init__(env)
            self.observation_space = Discrete(layout.model.n_observations)
            self.action_space = Discrete(len(layout.env_actions))

        def _id(self, obs: dict) -> int:
            key = view_key(obs, layout.target.direction)
            if key not in layout.view_ids:
                raise LandmarkRLError(f"{text}: a view the compiled model does not have")
            return layout.view_ids[key]

        def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[int, dict]:
            obs, info = self.env.reset(seed=layout.target.seed, options=options)
            return self._id(obs), info

        def step(self, action: Any) -> tuple[int, float, bool, bool, dict]:
            obs, reward, terminated, truncated, info = self.env.step(
                layout.env_actions[int(action)]
            )
            return self._id(obs), float(reward), terminated, truncated, info

    return MiniGridDiscrete(make_env(layout.target.env_id))
