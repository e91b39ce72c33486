"""Reader for Cassandra's ``.POMDP`` file format (the format of pomdp.org and pomdp-solve).

The whole grammar is accepted: the preamble (``discount:``, ``values: reward|cost``, ``states:``,
``actions:``, ``observations:`` as a count or a list of names) in any order; ``start:`` as a
vector, ``uniform``, a single state, or ``start include:`` / ``start exclude:`` lists; ``T:``,
``O:`` and ``R:`` specifications as single entries, rows and matrices (``uniform``, ``identity``,
``reset``), with ``*`` wildcards and names or indices anywhere; ``#`` comments. Later
specifications overwrite earlier ones. Costs are negated into rewards.

Beyond pomdp-solve the reader accepts numbers written ``.5``, a single state index after
``start:``, and names made of any characters other than white space, ``:`` and ``#`` that do not
start with a digit, sign, ``.`` or ``*``. MDP files (no ``observations:``) are refused. A state
whose ``T`` rows are never given for any action is read as absorbing (pomdp-solve refuses such a
file); a row missing for only some actions is an error.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl.errors import LandmarkRLError, PomdpFileError
from landmark_rl.files import read_input_text
from landmark_rl.io.episodes import apply_episode_options
from landmark_rl.model import (
    MAX_DENSE_ENTRIES,
    PROBABILITY_TOLERANCE,
    FinitePOMDP,
    GridLayout,
    ModelError,
    ModelNames,
    Presentation,
)

#: Rows of T and O and the start vector may deviate from 1 by this much (pomdp-solve's EPSILON);
#: rows off by more than :data:`landmark_rl.model.PROBABILITY_TOLERANCE` are renormalised.
DEFAULT_TOLERANCE = 1e-5

# Size caps (docs/map-format.md, "Size caps"), checked before anything is allocated, so that a
# mistyped count or a hostile file gets one clear error instead of a MemoryError or a hang.
#: Largest ``.POMDP`` file read, in bytes (the largest corpus file is 0.6 MB).
MAX_FILE_BYTES = 32 * 2**20
#: Most states, actions or observations one file may declare.
MAX_COUNT = 65_536
#: Largest dense array the reader fills, in entries (8 bytes each): T (A·S·S), O (A·S·O),
#: R (A·S·S) and the observation-dependent rewards (A·S·S·O). The model's own cap
#: (2**24 entries = 128 MiB per array), imported from landmark_rl.model.
#: Most array entries all T/O/R statements of a file may write together (``*`` wildcards make
#: one line cost A·S·S entries); past it the file is refused instead of running for minutes.
MAX_EXPANSION = 2**29
#: Longest integer token (state index, count, pragma value) in digits.
MAX_INT_DIGITS = 9

_TOKEN_RE = re.compile(r"#[^\n]*|:|[+-][ \t]+[^\s:#]+|[^\s:#]+")
_NUMBER_RE = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")  # no backtracking
_INT_RE = re.compile(r"\d+")
_PRAGMA_LINE_RE = re.compile(r"^[ \t]*#[ \t]*landmark-rl(?![\w-])(.*)$", re.M)
_PRAGMA_RE = re.compile(r"[ \t]+([a-z-]+):(.*)")  # the value is stripped in Python: no backtracking
_PRAGMA_INT_RE = re.compile(rf"\d{{1,{MAX_INT_DIGITS}}}")
#: Every ``# landmark-rl key:`` the writer emits; any other key is an error.
PRAGMA_KEYS = frozenset(
    {
        "name",
        "terminal",
        "goal",
        "places",
        "designer-landmarks",
        "layout-cells",
        "layout-positions",
        "layout-phase",
        "reward-axes",
        "card",
        "state-names",
        "action-names",
        "observation-names",
    }
)

_STATEMENTS = frozenset(
    {"discount", "values", "states", "actions", "observations", "start", "T", "O", "R"}
)
_RESERVED = _STATEMENTS | {"uniform", "identity", "reward", "cost", "include", "exclude", "reset"}


def _article(word: str) -> str:
    """``an`` before a word beginning with a vowel (action, observation), else ``a`` (state)."""
    return "an" if word[:1] in "aeiou" else "a"


def _describe(token: str | None) -> str:
    if token is None:
        return "end of file"
    if len(token) > 40:
        token = token[:37] + "..."
    return repr(token)


class _Parser:
    """Recursive-descent parser over the token list of a whole file."""

    def __init__(self, text: str, source: str, tolerance: float) -> None:
        self.text = text
        self.source = source
        self.tolerance = float(tolerance)
        raw = _TOKEN_RE.findall(text)
        self.tokens: list[str] = [t for t in raw if t[0] != "#"]
        for k, tok in enumerate(self.tokens):
            if tok[0] in "+-" and len(tok) > 1 and tok[1] in " \t":
                self.tokens[k] = re.sub(r"[ \t]+", "", tok)  # pomdp-solve allows "- 5"
        self.n = len(self.tokens)
        self.pos = 0
        self.discount: float | None = None
        self.cost = False
        self.names: dict[str, list[str] | None] = {}
        self.counts: dict[str, int] = {}
        self.index: dict[str, dict[str, int]] = {}
        self.start: np.ndarray | None = None
        self.start_at = -1
        # require_preamble allocates T, O, R3 and R4 once the declarations are complete.
        self.have_arrays = False
        self.expansion = 0  # array entries written so far (bounded by MAX_EXPANSION)
        self.statement = 0  # token index of the statement being parsed

    # ------------------------------------------------------------------ errors
    def location(self, k: int) -> str:
        """``file:line:col`` of token ``k`` (the end of the file when ``k`` is past the end)."""
        if k >= self.n:
            offset = len(self.text.rstrip())
        else:
            seen = -1
            offset = len(self.text)
            for match in _TOKEN_RE.finditer(self.text):
                if match.group()[0] != "#":
                    seen += 1
                    if seen == k:
                        offset = match.start()
                        break
        line = self.text.count("\n", 0, offset) + 1
        col = offset - (self.text.rfind("\n", 0, offset) + 1) + 1
        return f"{self.source}:{line}:{col}"

    def fail(self, k: int, expected: str) -> PomdpFileError:
        found = self.tokens[k] if k < self.n else None
        return PomdpFileError(f"{self.location(k)}: expected {expected}, found {_describe(found)}")

    def fail_at(self, k: int, message: str) -> PomdpFileError:
        return PomdpFileError(f"{self.location(k)}: {message}")

    # ------------------------------------------------------------------ tokens
    def peek(self, ahead: int = 0) -> str | None:
        k = self.pos + ahead
        return self.tokens[k] if k < self.n else None

    def expect_colon(self) -> None:
        if self.peek() != ":":
            raise self.fail(self.pos, "':'")
        self.pos += 1

    def at_statement(self, k: int) -> bool:
        return k >= self.n or self.tokens[k] in _STATEMENTS

    def number(self, what: str) -> float:
        tok = self.peek()
        if tok is None or not _NUMBER_RE.fullmatch(tok):
            raise self.fail(self.pos, what)
        value = float(tok)
        if not np.isfinite(value):
            raise self.fail_at(self.pos, f"number {tok} is out of range")
        self.pos += 1
        return value

    def probability(self, what: str) -> float:
        k = self.pos
        value = self.number(what)
        if not 0.0 <= value <= 1.0:
            raise self.fail_at(k, f"probability {self.tokens[k]} is outside [0, 1]")
        return value

    def numbers(self, count: int, what: str, probabilities: bool) -> np.ndarray:
        """The next ``count`` numbers as an array; errors name the first token that is not one."""
        chunk = self.tokens[self.pos : self.pos + count]
        full = _NUMBER_RE.fullmatch
        if len(chunk) < count or not all(map(full, chunk)):
            bad = next((j for j, tok in enumerate(chunk) if not full(tok)), len(chunk))
            raise self.fail(self.pos + bad, f"{count} numbers for {what} (number {bad + 1})")
        values = np.array(chunk, dtype=np.float64)
        if not np.isfinite(values).all():
            j = int(np.argmin(np.isfinite(values)))
            raise self.fail_at(self.pos + j, f"number {chunk[j]} is out of range")
        if probabilities:
            outside = (values < 0.0) | (values > 1.0)
            if outside.any():
                j = int(np.argmax(outside))
                raise self.fail_at(
                    self.pos + j, f"probability {chunk[j]} in {what} is outside [0, 1]"
                )
        self.pos += count
        tok = self.peek()
        if tok is not None and _NUMBER_RE.fullmatch(tok):
            raise self.fail(self.pos, f"a new statement after the {count} numbers of {what}")
        return values

    def ref(self, kind: str) -> int | slice:
        """A state, action or observation: a name, an index or ``*`` (all)."""
        tok = self.peek()
        if tok is None or tok == ":":
            raise self.fail(self.pos, f"{_article(kind)} {kind} name, index or '*'")
        if tok == "*":
            self.pos += 1
            return slice(None)
        found = self.index[kind].get(tok)
        if found is None:
            if _INT_RE.fullmatch(tok):
                found = int(tok) if len(tok) <= MAX_INT_DIGITS else self.counts[kind]
                if found >= self.counts[kind]:
                    raise self.fail_at(
                        self.pos,
                        f"{kind} index {_describe(tok)[1:-1]} is out of range "
                        f"0..{self.counts[kind] - 1}",
                    )
            else:
                raise self.fail(self.pos, f"{_article(kind)} {kind} name, index or '*'")
        self.pos += 1
        return found

    def size(self, kind: str, ref: int | slice) -> int:
        """How many entries ``ref`` selects along the axis of ``kind`` (``*`` selects all)."""
        return self.counts[kind] if isinstance(ref, slice) else 1

    def charge(self, entries: int) -> None:
        """Count ``entries`` array writes; refuse the file once they pass MAX_EXPANSION."""
        self.expansion += entries
        if self.expansion > MAX_EXPANSION:
            raise self.fail_at(
                self.statement,
                f"the statements up to here write {self.expansion} array entries, more than the "
                f"cap MAX_EXPANSION={MAX_EXPANSION} ('*' wildcards expand to every index)",
            )

    def name_of(self, kind: str, ref: int | slice) -> str:
        if isinstance(ref, slice):
            return "*"
        names = self.names.get(kind)
        return names[ref] if names else str(ref)

    # --------------------------------------------------------------- statements
    def parse(self) -> None:
        while self.pos < self.n:
            k = self.pos
            self.statement = k
            tok = self.tokens[k]
            if tok not in _STATEMENTS:
                raise self.fail(
                    k,
                    "a statement (discount, values, states, actions, "
                    "observations, start, T, O or R)",
                )
            self.pos += 1
            if tok == "start":
                self.parse_start(k)
                continue
            self.expect_colon()
            if tok == "discount":
                vk = self.pos
                self.discount = self.number("a number for discount")
                if not 0.0 <= self.discount <= 1.0:
                    raise self.fail_at(vk, f"discount {self.tokens[vk]} is outside [0, 1]")
            elif tok == "values":
                value = self.peek()
                if value not in ("reward", "cost"):
                    raise self.fail(self.pos, "'reward' or 'cost'")
                self.cost = value == "cost"
                self.pos += 1
            elif tok in ("states", "actions", "observations"):
                self.parse_declaration(k, tok)
            else:
                self.require_preamble(k, tok)
                {"T": self.parse_t, "O": self.parse_o, "R": self.parse_r}[tok](k)

    def parse_declaration(self, k: int, keyword: str) -> None:
        kind = keyword[:-1]  # states -> state, ...
        if kind in self.counts:
            raise self.fail_at(k, f"'{keyword}:' is declared twice")
        tok = self.peek()
        # A name never starts with a digit, so a leading integer is the count; whatever follows
        # it must be the next statement (the main loop says so, at that token).
        if tok is not None and _INT_RE.fullmatch(tok):
            count = int(tok) if len(tok) <= MAX_INT_DIGITS else MAX_COUNT + 1
            if count < 1:
                raise self.fail_at(self.pos, f"'{keyword}:' needs at least 1, got {tok}")
            if count > MAX_COUNT:
                raise self.fail_at(
                    self.pos,
                    f"'{keyword}:' {_describe(tok)[1:-1]} is more than the cap "
                    f"MAX_COUNT={MAX_COUNT}",
                )
            self.pos += 1
            names = None
        else:
            names = []
            while not self.at_statement(self.pos):
                tok = self.tokens[self.pos]
                if tok in _RESERVED or tok in (":", "*") or tok[0] in "0123456789+-.":
                    raise self.fail(self.pos, f"a {kind} name")
                names.append(tok)
                self.pos += 1
            if not names:
                raise self.fail(self.pos, f"a count or a list of {kind} names")
            if len(names) > MAX_COUNT:
                raise self.fail_at(
                    k, f"{len(names)} {kind} names are more than the cap MAX_COUNT={MAX_COUNT}"
                )
            if len(set(names)) != len(names):
                dup = next(n for j, n in enumerate(names) if n in names[:j])
                raise self.fail_at(k, f"{kind} name {dup!r} is declared twice")
            count = len(names)
        self.counts[kind] = count
        self.names[kind] = names
        self.index[kind] = {n: j for j, n in enumerate(names or ())}

    def require_preamble(self, k: int, keyword: str) -> None:
        if self.have_arrays:
            return
        for kind, decl in (
            ("state", "states"),
            ("action", "actions"),
            ("observation", "observations"),
        ):
            if kind not in self.counts:
                raise self.fail_at(k, f"'{keyword}:' before '{decl}:' is declared")
        S, A, n_obs = self.counts["state"], self.counts["action"], self.counts["observation"]
        if A * S * S > MAX_DENSE_ENTRIES or A * S * n_obs > MAX_DENSE_ENTRIES:
            raise self.fail_at(
                k,
                f"model too large ({S} states, {A} actions, {n_obs} observations need "
                f"{max(A * S * S, A * S * n_obs)} entries in one array; the cap "
                f"MAX_DENSE_ENTRIES is {MAX_DENSE_ENTRIES})",
            )
        self.T = np.zeros((A, S, S))
        self.O = np.zeros((A, S, n_obs))
        self.R3 = np.zeros((A, S, S))
        self.R4: np.ndarray | None = None
        # The statement that last wrote each row, so that a bad row sum points at a line.
        self.t_last = np.full((A, S), -1, dtype=np.int64)
        self.o_last = np.full((A, S), -1, dtype=np.int64)
        self.have_arrays = True

    def parse_start(self, k: int) -> None:
        if "state" not in self.counts:
            raise self.fail_at(k, "'start:' before 'states:' is declared")
        S = self.counts["state"]
        mode = self.peek()
        if mode in ("include", "exclude"):
            self.pos += 1
            self.expect_colon()
            chosen = np.zeros(S, dtype=bool)
            first = self.pos
            while not self.at_statement(self.pos):
                ref = self.ref("state")
                chosen[ref] = True
            if self.pos == first:
                raise self.fail(self.pos, f"a list of states for 'start {mode}:'")
            mask = chosen if mode == "include" else ~chosen
            if not mask.any():
                raise self.fail_at(k, f"'start {mode}:' leaves no start state")
            start = mask / mask.sum()
        else:
            self.expect_colon()
            tok = self.peek()
            if tok == "uniform":
                self.pos += 1
                start = np.full(S, 1.0 / S)
            elif tok is not None and tok in self.index["state"]:
                start = np.zeros(S)
                start[self.index["state"][tok]] = 1.0
                self.pos += 1
            elif (
                S > 1
                and tok is not None
                and _INT_RE.fullmatch(tok)
                and self.at_statement(self.pos + 1)
            ):
                s = self.ref("state")
                start = np.zeros(S)
                start[s] = 1.0
            else:
                start = self.numbers(S, "the start distribution", probabilities=True)
                start = self.normalised(start, start.sum(), k, "start distribution")
        self.start = start
        self.start_at = k

    def normalised(self, row: np.ndarray, total: float, k: int, what: str) -> np.ndarray:
        deviation = abs(total - 1.0)
        if deviation > self.tolerance:
            raise self.fail_at(
                k, f"{what} sums to {total:.9g}, expected 1 (tolerance {self.tolerance:g})"
            )
        return row / total if deviation > PROBABILITY_TOLERANCE else row

    def current_start(self) -> np.ndarray:
        if self.start is None:
            S = self.counts["state"]
            return np.full(S, 1.0 / S)
        return self.start

    def parse_t(self, k: int) -> None:
        S = self.counts["state"]
        a = self.ref("action")
        if self.peek() != ":":
            self.charge(self.size("action", a) * S * S)
            body = self.peek()
            if body in ("uniform", "identity"):
                self.pos += 1
                self.T[a] = np.full((S, S), 1.0 / S) if body == "uniform" else np.eye(S)
            else:
                what = f"T: {self.name_of('action', a)} (a {S}x{S} matrix)"
                self.T[a] = self.numbers(S * S, what, True).reshape(S, S)
            self.t_last[a] = k
            return
        self.pos += 1
        s = self.ref("state")
        if self.peek() != ":":
            self.charge(self.size("action", a) * self.size("state", s) * S)
            body = self.peek()
            if body in ("uniform", "reset"):
                self.pos += 1
                self.T[a, s] = 1.0 / S if body == "uniform" else self.current_start()
            else:
                what = f"T: {self.name_of('action', a)} : {self.name_of('state', s)}"
                self.T[a, s] = self.numbers(S, what, True)
            self.t_last[a, s] = k
            return
        self.pos += 1
        s2 = self.ref("state")
        self.charge(self.size("action", a) * self.size("state", s) * self.size("state", s2))
        self.T[a, s, s2] = self.probability("a probability")
        self.t_last[a, s] = k

    def parse_o(self, k: int) -> None:
        S, n_obs = self.counts["state"], self.counts["observation"]
        a = self.ref("action")
        if self.peek() != ":":
            self.charge(self.size("action", a) * S * n_obs)
            if self.peek() == "uniform":
                self.pos += 1
                self.O[a] = 1.0 / n_obs
            else:
                what = f"O: {self.name_of('action', a)} (a {S}x{n_obs} matrix)"
                self.O[a] = self.numbers(S * n_obs, what, True).reshape(S, n_obs)
            self.o_last[a] = k
            return
        self.pos += 1
        s2 = self.ref("state")
        if self.peek() != ":":
            self.charge(self.size("action", a) * self.size("state", s2) * n_obs)
            if self.peek() == "uniform":
                self.pos += 1
                self.O[a, s2] = 1.0 / n_obs
            else:
                what = f"O: {self.name_of('action', a)} : {self.name_of('state', s2)}"
                self.O[a, s2] = self.numbers(n_obs, what, True)
            self.o_last[a, s2] = k
            return
        self.pos += 1
        o = self.ref("observation")
        self.charge(self.size("action", a) * self.size("state", s2) * self.size("observation", o))
        self.O[a, s2, o] = self.probability("a probability")
        self.o_last[a, s2] = k

    def rewards_4d(self) -> np.ndarray:
        if self.R4 is None:
            n_obs = self.counts["observation"]
            entries = self.R3.size * n_obs
            if entries > MAX_DENSE_ENTRIES:
                A, S = self.counts["action"], self.counts["state"]
                raise self.fail_at(
                    self.statement,
                    f"observation-dependent rewards need {A}x{S}x{S}x{n_obs} = {entries} "
                    f"entries, more than the cap MAX_DENSE_ENTRIES={MAX_DENSE_ENTRIES}",
                )
            self.charge(entries)
            self.R4 = np.repeat(self.R3[..., None], n_obs, axis=3)
        return self.R4

    def set_reward(self, index: tuple, values: np.ndarray | float, over_obs: bool) -> None:
        """Store rewards for ``index`` (a, s, s2); ``values`` varies over o when ``over_obs``."""
        if self.R4 is None and over_obs:
            vals = np.asarray(values)
            if (vals == vals[..., :1]).all():
                self.R3[index] = vals[..., 0]
                return
            self.rewards_4d()
        if self.R4 is None:
            self.R3[index] = values
        else:
            self.R4[index] = values if over_obs else np.asarray(values)[..., None]

    def parse_r(self, k: int) -> None:
        S, n_obs = self.counts["state"], self.counts["observation"]
        a = self.ref("action")
        self.expect_colon()
        s = self.ref("state")
        block = self.size("action", a) * self.size("state", s)
        if self.peek() != ":":
            self.charge(block * S * n_obs)
            what = f"R: {self.name_of('action', a)} : {self.name_of('state', s)}"
            what += f" (a {S}x{n_obs} matrix)"
            matrix = self.numbers(S * n_obs, what, False).reshape(S, n_obs)
            self.set_reward((a, s, slice(None)), matrix, over_obs=True)
            return
        self.pos += 1
        s2 = self.ref("state")
        block *= self.size("state", s2)
        if self.peek() != ":":
            self.charge(block * n_obs)
            what = (
                f"R: {self.name_of('action', a)} : {self.name_of('state', s)} : "
                f"{self.name_of('state', s2)}"
            )
            self.set_reward((a, s, s2), self.numbers(n_obs, what, False), over_obs=True)
            return
        self.pos += 1
        o = self.ref("observation")
        self.charge(block * (n_obs if self.R4 is not None and isinstance(o, slice) else 1))
        value = self.number("a reward value")
        if isinstance(o, slice):
            if self.R4 is None:
                self.R3[a, s, s2] = value
            else:
                self.R4[a, s, s2, :] = value
        else:
            self.rewards_4d()[a, s, s2, o] = value

    # ----------------------------------------------------------------- results
    def check_rows(self, P: np.ndarray, last: np.ndarray, letter: str, second: str) -> None:
        sums = P.sum(axis=2)
        deviation = np.abs(sums - 1.0)
        bad = np.argwhere(deviation > self.tolerance)
        if len(bad):
            a, s = (int(x) for x in bad[0])
            where = self.location(int(last[a, s])) if last[a, s] >= 0 else self.location(self.n)
            row = f"{letter}: a={self.name_of('action', a)} {second}={self.name_of('state', s)}"
            if last[a, s] < 0:
                # A file cut short mid-body looks like this; one without its final newline was
                # most likely cut (every writer of the format ends its last line).
                cut = (
                    ""
                    if self.text.endswith("\n")
                    else "; the file ends without a newline: cut short?"
                )
                raise PomdpFileError(
                    f"{where}: {row} is never specified (sums to 0, expected 1){cut}"
                )
            raise PomdpFileError(
                f"{where}: {row} sums to {sums[a, s]:.9g}, expected 1 "
                f"(tolerance {self.tolerance:g})"
            )
        fix = deviation > PROBABILITY_TOLERANCE
        if fix.any():
            P[fix] /= sums[fix][:, None]

    def ended_early(self) -> PomdpFileError:
        """The error for a file that ends before its first ``T:``, ``O:`` or ``R:`` statement:
        cut short inside or right after its header (a truncated download, say)."""
        if self.n == 0:
            return self.fail_at(
                0,
                "the file has no statements: expected a .POMDP header ('discount:', 'states:', "
                "'actions:', 'observations:'), then 'T:' and 'O:' specifications",
            )
        missing = [
            f"'{keyword}:'"
            for keyword, known in (
                ("discount", self.discount is not None),
                ("states", "state" in self.counts),
                ("actions", "action" in self.counts),
                ("observations", "observation" in self.counts),
            )
            if not known
        ]
        if not missing:
            return self.fail_at(
                self.n, "the file ends after its header: expected 'T:' and 'O:' specifications next"
            )
        message = f"the file ends inside its header: expected {missing[0]} next"
        if len(missing) > 1:
            message += f" (also missing: {', '.join(missing[1:])})"
        if missing == ["'observations:'"]:
            message += " (MDP files, without observations, are not supported)"
        return self.fail_at(self.n, message)

    def arrays(self) -> dict[str, Any]:
        if not self.have_arrays:
            raise self.ended_early()
        if self.discount is None:
            raise self.fail_at(self.n, "the file has no 'discount:'")
        for kind, decl in (("state", "states"), ("action", "actions")):
            if kind not in self.counts:
                raise self.fail_at(self.n, f"the file has no '{decl}:'")
        if "observation" not in self.counts:
            raise self.fail_at(
                self.n, "the file has no 'observations:' (MDP files are not supported)"
            )
        self.require_preamble(self.n, "end of file")
        # A state whose transitions are never given, for any action, is read as absorbing (a
        # dead end; mini-hall2.pomdp comments out its goal's reset). pomdp-solve refuses it.
        dead_ends = np.flatnonzero((self.t_last < 0).all(axis=0))
        self.T[:, dead_ends, dead_ends] = 1.0
        self.t_last[:, dead_ends] = self.n
        self.dead_ends = dead_ends
        self.check_rows(self.T, self.t_last, "T", "s")
        self.check_rows(self.O, self.o_last, "O", "s'")
        R = self.R3
        if self.R4 is not None:
            R = self.R4
            if (R == R[..., :1]).all():
                R = np.ascontiguousarray(R[..., 0])
        if self.cost:
            R = np.subtract(0.0, R)  # 0 - x rather than -x: no negative zeros
        return {
            "transitions": self.T,
            "observations": self.O,
            "rewards": R,
            "start": self.current_start(),
            "discount": self.discount,
            "state_names": self.names["state"],
            "action_names": self.names["action"],
            "observation_names": self.names["observation"],
        }


# --------------------------------------------------------------------- pragmas
def _pragmas(text: str, source: str) -> dict[str, tuple[int, str]]:
    """``# landmark-rl key: value`` comment lines (written by :func:`format_pomdp`).

    Every comment line that starts with ``landmark-rl`` must be one of :data:`PRAGMA_KEYS`,
    given once; its value is checked by the key's own reader below.
    """
    found: dict[str, tuple[int, str]] = {}
    for match in _PRAGMA_LINE_RE.finditer(text):
        line = text.count("\n", 0, match.start()) + 1
        pragma = _PRAGMA_RE.fullmatch(match.group(1))
        if pragma is None or pragma.group(1) not in PRAGMA_KEYS:
            raise PomdpFileError(
                f"{source}:{line}:1: expected '# landmark-rl <key>: <value>' with a key among "
                f"{', '.join(sorted(PRAGMA_KEYS))}, found {_describe(match.group(0).strip())}"
            )
        key = pragma.group(1)
        if key in found:
            raise PomdpFileError(
                f"{source}:{line}:1: 'landmark-rl {key}:' is given twice "
                f"(first on line {found[key][0]})"
            )
        found[key] = (line, pragma.group(2).strip(" \t\r"))
    return found


def _pragma_ints(
    pragmas: dict[str, tuple[int, str]],
    key: str,
    source: str,
    *,
    below: int | None = None,
    length: int | None = None,
) -> list[int] | None:
    """Non-negative integers of at most MAX_INT_DIGITS digits (``length`` of them, ``< below``)."""
    if key not in pragmas:
        return None
    line, value = pragmas[key]
    parts = value.split()
    where = f"{source}:{line}:1"
    bad = next((p for p in parts if not _PRAGMA_INT_RE.fullmatch(p)), None)
    if bad is not None:
        raise PomdpFileError(
            f"{where}: expected non-negative integers of at most {MAX_INT_DIGITS} digits after "
            f"'landmark-rl {key}:', found {_describe(bad)}"
        )
    if length is not None and len(parts) != length:
        raise PomdpFileError(
            f"{where}: expected {length} integers after 'landmark-rl {key}:', found {len(parts)}"
        )
    ints = [int(p) for p in parts]
    if below is not None:
        over = next((v for v in ints if v >= below), None)
        if over is not None:
            raise PomdpFileError(
                f"{where}: 'landmark-rl {key}:' value {over} is out of range 0..{below - 1}"
            )
    return ints


def _pragma_json(pragmas: dict[str, tuple[int, str]], key: str, source: str, kind: str) -> Any:
    """A JSON value of ``kind`` ``"string"`` or ``"list of strings"``."""
    if key not in pragmas:
        return None
    line, value = pragmas[key]
    try:
        parsed = json.loads(value)
    except (ValueError, RecursionError):  # RecursionError: thousands of nested brackets
        raise PomdpFileError(
            f"{source}:{line}:1: expected JSON after 'landmark-rl {key}:', found {_describe(value)}"
        ) from None
    if kind == "string":
        ok = isinstance(parsed, str)
    else:
        ok = isinstance(parsed, list) and all(isinstance(v, str) for v in parsed)
    if not ok:
        raise PomdpFileError(
            f"{source}:{line}:1: expected a JSON {kind} after 'landmark-rl {key}:', "
            f"found {_describe(value)}"
        )
    return parsed


def _metadata(fields: dict[str, Any], pragmas: dict[str, tuple[int, str]], source: str) -> None:
    """Apply the writer's comment pragmas that carry what the format lacks."""
    A, S, n_obs = fields["observations"].shape
    counts = {"state": S, "action": A, "observation": n_obs}
    for kind, key in (
        ("state", "state_names"),
        ("action", "action_names"),
        ("observation", "observation_names"),
    ):
        names = _pragma_json(pragmas, f"{kind}-names", source, "list of strings")
        if names is not None:
            line = pragmas[f"{kind}-names"][0]
            if fields[key] is not None:
                raise PomdpFileError(
                    f"{source}:{line}:1: '{kind}-names' given for {kind}s that have names"
                )
            if len(names) != counts[kind]:
                raise PomdpFileError(
                    f"{source}:{line}:1: expected {counts[kind]} names after "
                    f"'landmark-rl {kind}-names:', found {len(names)}"
                )
            if len(set(names)) != len(names) or not all(names):
                raise PomdpFileError(
                    f"{source}:{line}:1: 'landmark-rl {kind}-names:' has an empty or repeated name"
                )
            fields[key] = names
    if "name" in pragmas:
        line, value = pragmas["name"]
        if not value or len(value) > 200:
            raise PomdpFileError(
                f"{source}:{line}:1: expected a name of 1 to 200 characters after "
                f"'landmark-rl name:', found {_describe(value)}"
            )
        fields["name"] = value
    places = _pragma_ints(pragmas, "places", source, length=S)
    if places is not None:
        fields["places"] = np.array(places, dtype=np.int64)
    designer = _pragma_ints(pragmas, "designer-landmarks", source, below=n_obs)
    if designer is not None:
        fields["designer_landmarks"] = tuple(designer)
    layout_keys = [k for k in ("layout-cells", "layout-positions", "layout-phase") if k in pragmas]
    if layout_keys and not {"layout-cells", "layout-positions"} <= set(layout_keys):
        line = pragmas[layout_keys[0]][0]
        raise PomdpFileError(
            f"{source}:{line}:1: 'landmark-rl layout-cells:' and 'layout-positions:' go together"
        )
    if layout_keys:
        cells = _pragma_json(pragmas, "layout-cells", source, "list of strings")
        positions = np.array(
            _pragma_ints(pragmas, "layout-positions", source, length=2 * S), dtype=np.int64
        ).reshape(S, 2)
        height = len(cells)
        inside = (positions[:, 0] < height) & np.array(
            [c < len(cells[r]) if r < height else False for r, c in positions.tolist()], dtype=bool
        )
        if not inside.all():
            s = int(np.argmin(inside))
            line = pragmas["layout-positions"][0]
            raise PomdpFileError(
                f"{source}:{line}:1: layout position {tuple(positions[s].tolist())} of state {s} "
                "is outside the layout's cells"
            )
        phase = _pragma_ints(pragmas, "layout-phase", source, length=S)
        fields["layout"] = GridLayout(
            cells=tuple(cells),
            positions=positions,
            phase=None if phase is None else np.array(phase, dtype=np.int64),
        )
    if "reward-axes" in pragmas:
        line, value = pragmas["reward-axes"]
        if value.split() != ["a", "s", "s'", "o"]:
            raise PomdpFileError(
                f"{source}:{line}:1: expected \"a s s' o\" after 'landmark-rl reward-axes:', "
                f"found {_describe(value)}"
            )
        if fields["rewards"].ndim == 3:
            if fields["rewards"].size * n_obs > MAX_DENSE_ENTRIES:
                raise PomdpFileError(
                    f"{source}:{line}:1: observation-dependent rewards need "
                    f"{fields['rewards'].size * n_obs} entries, more than the cap "
                    f"MAX_DENSE_ENTRIES={MAX_DENSE_ENTRIES}"
                )
            fields["rewards"] = np.repeat(fields["rewards"][..., None], n_obs, axis=3)
    card = _pragma_json(pragmas, "card", source, "string")
    if card is not None:
        fields["card"] = card


def _split_names(text: str, names: Mapping[str, int]) -> list[str]:
    """The items of a comma or space separated list of state names and indices.

    A name may hold commas itself (a map's states are named ``(r,c)``): at each position the
    longest run of comma-separated pieces that is a name is taken as one item.
    """
    items: list[str] = []
    for chunk in text.split():  # names hold no white space
        pieces = chunk.split(",")
        i = 0
        while i < len(pieces):
            for j in range(len(pieces), i + 1, -1):
                if ",".join(pieces[i:j]) in names:
                    items.append(",".join(pieces[i:j]))
                    i = j
                    break
            else:
                if pieces[i]:
                    items.append(pieces[i])
                i += 1
    return items


def _indices(selection: Sequence[str | int] | str, names: Sequence[str], what: str) -> np.ndarray:
    """Bool mask over states from names, indices or a comma/space separated string."""
    lookup = {n: j for j, n in enumerate(names)}
    if isinstance(selection, str):
        selection = _split_names(selection, lookup)
    mask = np.zeros(len(names), dtype=bool)
    for item in selection:
        if isinstance(item, (int, np.integer)) and not isinstance(item, bool):
            j = int(item)
        elif str(item) in lookup:
            j = lookup[str(item)]
        elif _INT_RE.fullmatch(str(item)):
            j = int(item)
        else:
            raise PomdpFileError(f"{what}: unknown state {item!r}")
        if not 0 <= j < len(names):
            raise PomdpFileError(f"{what}: state index {j} is out of range 0..{len(names) - 1}")
        mask[j] = True
    return mask


def parse_pomdp(
    text: str,
    *,
    source: str = "<string>",
    terminal_states: Sequence[str | int] | str | None = None,
    goal_states: Sequence[str | int] | str | None = None,
    success_reward: float | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
) -> FinitePOMDP:
    """Parse the text of a ``.POMDP`` file into a :class:`~landmark_rl.model.FinitePOMDP`.

    See :func:`read_pomdp` for the episode options; ``source`` names the text in error messages.
    """
    if not isinstance(text, str):
        raise PomdpFileError(
            f"{source}: expected the text of a .POMDP file as a str, got {type(text).__name__}"
            + (" (decode it, or give the path to read_pomdp)" if isinstance(text, bytes) else "")
        )
    if len(text) > MAX_FILE_BYTES:
        raise PomdpFileError(
            f"{source}: {len(text)} characters, more than the cap MAX_FILE_BYTES={MAX_FILE_BYTES}"
        )
    if success_reward is not None:
        value = success_reward
        try:
            success_reward = float(value)
        except (TypeError, ValueError):
            success_reward = float("nan")
        if isinstance(value, bool) or not np.isfinite(success_reward):
            raise PomdpFileError(f"{source}: --success-reward {value!r}: expected a finite number")
    try:
        tolerance = float(tolerance)
    except (TypeError, ValueError):
        raise PomdpFileError(
            f"{source}: tolerance {tolerance!r} must be a number in [0, 1)"
        ) from None
    if not 0.0 <= tolerance < 1.0:  # NaN fails too: it would switch the row-sum check off
        raise PomdpFileError(f"{source}: tolerance {tolerance!r} must be a number in [0, 1)")
    # A byte-order mark (some Windows editors write one) is no token; pomdp-solve's files have none.
    text = text.removeprefix("\ufeff")
    if text.count("\r") > 1 and "\n" not in text:
        # '#' comments run to the end of a line: with '\r' line ends the first one hides the rest.
        raise PomdpFileError(
            f"{source}:1:1: the lines end in '\\r' only (classic Mac OS); expected '\\n' or "
            "'\\r\\n' line ends"
        )
    pragmas = _pragmas(text, source)
    parser = _Parser(text, source, tolerance)
    parser.parse()
    fields = parser.arrays()
    fields["name"] = Path(source).stem if source != "<string>" else "pomdp"
    _metadata(fields, pragmas, source)
    S = fields["transitions"].shape[1]
    names = fields["state_names"] or [f"s{j}" for j in range(S)]
    if "goal" in pragmas and "terminal" not in pragmas:
        raise PomdpFileError(
            f"{source}:{pragmas['goal'][0]}:1: 'landmark-rl goal:' without 'landmark-rl "
            "terminal:'; expected both (goal states are terminal states that count as successes)"
        )
    if terminal_states is None and "terminal" in pragmas:
        terminal_states = _pragma_ints(pragmas, "terminal", source, below=S)
        if goal_states is None and "goal" in pragmas:
            goal_states = _pragma_ints(pragmas, "goal", source, below=S)
    terminal = (
        np.zeros(S, dtype=bool)
        if terminal_states is None
        else _indices(terminal_states, names, "--terminal-states")
    )
    goal = None
    if goal_states is not None:
        goal = _indices(goal_states, names, "--goal-states")
        terminal |= goal  # a goal ends the episode
    fields["terminal"] = terminal
    fields["goal"] = goal
    try:
        if success_reward is not None:
            fields = apply_episode_options(fields, float(success_reward))
        return _model(fields)
    except ModelError as error:
        raise PomdpFileError(f"{source}: {error}") from None


def _model(fields: dict[str, Any]) -> FinitePOMDP:
    """The model of the reader's fields, which keep each name and presentation part on its own
    as the file does; they go into the constructor as its two bundles."""
    names = ModelNames(
        *(fields.pop(f"{kind}_names") for kind in ("state", "action", "observation"))
    )
    shown = Presentation(fields.pop("name"), fields.pop("layout", None), fields.pop("card", ""))
    return FinitePOMDP(**fields, names=names, presentation=shown)


def read_pomdp(
    path: str | Path,
    *,
    terminal_states: Sequence[str | int] | str | None = None,
    goal_states: Sequence[str | int] | str | None = None,
    success_reward: float | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
) -> FinitePOMDP:
    """Read a Cassandra ``.POMDP`` file.

    A ``.POMDP`` file has no episode ends, so by default no state is terminal and episodes end
    only at the learner's step cap. The options add them:

    Args:
        path: the file.
        terminal_states: states (names or indices, or one comma/space separated string) whose
            entry ends an episode. ``None`` takes them from a ``# landmark-rl terminal:`` comment
            (written by :func:`write_pomdp`), else none.
        goal_states: states whose entry ends the episode as a success (they become terminal
            too). ``None``: from the ``# landmark-rl goal:`` comment, else equal to the terminal
            states.
        success_reward: when given, every transition (s, a, s') of a non-terminal s with
            T(s'|s,a) > 0 whose reward is at least this value (the expected reward over
            observations when rewards depend on them) ends the episode as a success: it is
            redirected to a new absorbing goal state ``<s'>-goal`` that copies the observations
            of s' (see :mod:`landmark_rl.io.episodes`).
        tolerance: rows of T and O and the start vector may deviate from 1 by this much
            (default 1e-5, pomdp-solve's); rows off by more than 1e-6 are renormalised.

    Raises:
        PomdpFileError: ``file:line:col: expected …, found …`` on malformed input.
    """
    path = Path(path)
    try:
        text = read_input_text(
            path, MAX_FILE_BYTES, "a .POMDP file", "MAX_FILE_BYTES", errors="replace"
        )
    except LandmarkRLError as error:
        raise PomdpFileError(str(error)) from None
    except OSError as error:
        raise PomdpFileError(f"{path}: cannot read ({error.strerror or error})") from None
    return parse_pomdp(
        text,
        source=str(path),
        terminal_states=terminal_states,
        goal_states=goal_states,
        success_reward=success_reward,
        tolerance=tolerance,
    )
