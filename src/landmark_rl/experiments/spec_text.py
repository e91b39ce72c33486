"""Where in a spec's TOML text a key was written, for error messages that name ``file:line:col``.

tomllib parses a spec into plain dicts, which keep no positions. Errors about a key or value are
raised with the key's path (``("learning", "alpha")``); :func:`locate` finds the line that wrote
that path by reading the text's table headers (``[learning]``) and ``key =`` lines, with the key
names decoded by tomllib itself (quoted and dotted keys included). :func:`syntax_message` turns
tomllib's own ``(at line L, column C)`` into the same ``file:line:col:`` form.
"""

from __future__ import annotations

import re
import tomllib
from typing import Any

#: A table header line, ``[a.b]`` or ``[[a]]``, with an optional comment.
_HEADER = re.compile(r"^\s*\[\[?(?P<name>[^\]\[]+)\]\]?\s*(?:#.*)?$")
#: The key of a ``key = value`` line: bare, quoted or dotted.
_BARE_OR_QUOTED = r"(?:[A-Za-z0-9_-]+|\"(?:[^\"\\]|\\.)*\"|'[^']*')"
_KEY = re.compile(rf"^(?P<indent>\s*)(?P<key>{_BARE_OR_QUOTED}(?:\s*\.\s*{_BARE_OR_QUOTED})*)\s*=")
_POSITION = re.compile(r"^(?P<message>.*) \(at line (?P<line>\d+), column (?P<col>\d+)\)$")
_END = re.compile(r"^(?P<message>.*) \(at end of document\)$")

#: What tomllib's terser messages expect, added after them.
_EXPECTED = {
    "Invalid value": (
        'expected a value: a quoted "string", a number, true or false, a [list] or an '
        "{ inline = table }"
    ),
    "Cannot overwrite a value": "a key is given twice",
    "Invalid statement": "expected 'key = value' or a [table] header",
    "Unclosed array": "expected ']' after the list's last item",
    "Unterminated string": "expected the closing quote on the same line",
    "Illegal character '\\n'": "expected the string's closing quote before the end of the line",
}


def lines_of(text: str) -> list[str]:
    """The lines of ``text`` as tomllib numbers them: split at line feeds only (``str.splitlines``
    also splits at a form feed or U+2028, which would shift every later line number)."""
    return [line.removesuffix("\r") for line in text.split("\n")]


def _path_of(toml_text: str) -> tuple[str, ...] | None:
    """The one key path of a tiny TOML document (``a.b = 0`` or ``[a.b]``), or None."""
    try:
        data: Any = tomllib.loads(toml_text)
    except tomllib.TOMLDecodeError:
        return None
    path: list[str] = []
    while isinstance(data, dict) and len(data) == 1:
        key, data = next(iter(data.items()))
        path.append(key)
        if isinstance(data, list):  # an array of tables, [[a]]
            data = data[0] if data else None
    return tuple(path) if path else None


def _statements(text: str) -> list[tuple[int, int, tuple[str, ...], bool]]:
    """(line, column, full key path, is a header) of every header and ``key =`` line, in order;
    lines inside multi-line strings are skipped."""
    found: list[tuple[int, int, tuple[str, ...], bool]] = []
    table: tuple[str, ...] = ()
    in_string: str | None = None
    for number, line in enumerate(lines_of(text), start=1):
        if in_string is not None:
            if line.count(in_string) % 2 == 1:
                in_string = None
            continue
        header = _HEADER.match(line)
        if header is not None:
            path = _path_of(f"[{header['name']}]")
            if path is not None:
                table = path
                found.append((number, line.index("[") + 1, table, True))
            continue
        key = _KEY.match(line)
        if key is None:
            continue
        path = _path_of(f"{key['key']} = 0")
        if path is not None:
            found.append((number, len(key["indent"]) + 1, table + path, False))
        rest = line[key.end() :]
        for quotes in ('"""', "'''"):
            if rest.count(quotes) % 2 == 1:
                in_string = quotes
                break
    return found


def locate(
    text: str, path: tuple[str, ...], item: str | None = None, occurrence: int = 1
) -> tuple[int, int] | None:
    """``(line, column)``, 1-based, where ``path`` was written in ``text``; None if nowhere.

    The line of the longest written prefix of ``path`` is taken when the whole path is not on a
    line of its own (a key inside an inline table, ``entry_runs = { qmdp = 20 }``: the line of
    ``entry_runs``); the column is then that of the next key name on the line where it appears.
    ``item`` is a string value of a list (a domain name): its quoted spelling is looked for from
    the key's line to the next statement, so an item of a multi-line list gets its own line;
    ``occurrence`` = 2 points at its second writing (an item listed twice), the first if none.
    """
    if not path or not text:
        return None
    statements = _statements(text)
    lines = lines_of(text)
    for length in range(len(path), 0, -1):
        prefix = path[:length]
        # A key line wins over a header of the same path; failing both, a dotted key under the
        # path (``a.b.c = 1`` writes ``a.b``) is where it was written.
        matches = [s for s in statements if s[2] == prefix and not s[3]]
        matches += [s for s in statements if s[2] == prefix and s[3]]
        matches += [s for s in statements if s[2][:length] == prefix]
        if not matches:
            continue
        number, column, _, _ = matches[0]
        if length < len(path):
            found = re.search(rf"\b{re.escape(path[length])}\b", lines[number - 1][column - 1 :])
            if found is not None:
                column += found.start()
        if item is not None:
            following = [s[0] for s in statements if s[0] > number]
            end = following[0] if following else len(lines) + 1
            quoted = re.compile(rf"([\"']){re.escape(item)}\1")
            # On the key's own line the search starts past the key's first character (a quoted
            # key is not its own item).
            found_at = [
                (row, hit.start() + 1)
                for row in range(number, end)
                for start in (column if row == number else 0,)
                for hit in quoted.finditer(lines[row - 1], start)
            ]
            if found_at:
                return found_at[min(occurrence, len(found_at)) - 1]
        return number, column
    return None


def syntax_message(error: tomllib.TOMLDecodeError, text: str) -> tuple[int, int, str]:
    """``(line, column, message)`` of a TOML syntax error, with what was expected where
    tomllib's own words do not say it. An error "at end of document" is placed after the last
    character of the text."""
    message = str(error)
    match = _POSITION.match(message)
    end = None
    if match is not None:
        line, column, message = int(match["line"]), int(match["col"]), match["message"]
    else:
        end = _END.match(message)
        message = end["message"] if end is not None else message
        lines = lines_of(text)
        last = len(lines)
        while last > 1 and not lines[last - 1].strip():
            last -= 1
        line, column = last, len(lines[last - 1]) + 1
    expected = _EXPECTED.get(message)
    if end is not None:
        message += " at the end of the file"
    if expected is not None:
        message += f"; {expected}"
    return line, column, message
