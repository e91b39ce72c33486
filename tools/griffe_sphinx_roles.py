"""A griffe extension for the docs site: Sphinx roles in docstrings become cross-reference links.

The docstrings keep the Sphinx spelling (``:class:`~landmark_rl.model.FinitePOMDP```), which
``help()`` and IDEs read as it is; mkdocstrings would print it as literal text. This extension,
loaded by mkdocs.yml (``handlers.python.options.extensions``), rewrites each role, once the
package is loaded, into an *optional* autorefs reference: a link where the object has a page on
the site, plain code where it has none (a role naming numpy, or a private helper), so the strict
build never fails on a role (docs/decisions.md#docs-cross-references).

``~`` shows the last component only, as in Sphinx; a relative name (``:func:`learn```) is
resolved in the scope of the docstring's object, as Python would.
"""

from __future__ import annotations

import html
import re
from typing import Any

import griffe

#: A Sphinx Python role: ``:class:`target```, ``:py:func:`~target```, ``:meth:`title <target>```.
ROLE = re.compile(
    r":(?:py:)?(?P<role>class|func|meth|mod|data|attr|exc|obj|const|type):"
    r"`(?P<body>[^`]+)`"
)

#: The roles the site renders (the Sphinx roles of Python objects).
ROLES = ("class", "func", "meth", "mod", "data", "attr", "exc", "obj", "const", "type")


def resolve(name: str, scope: Any | None) -> str:
    """The full path of ``name`` seen from ``scope`` (a griffe object), else ``name`` itself."""
    name = name.lstrip(".")
    if scope is None or name.startswith("landmark_rl."):
        return name
    head, _, rest = name.partition(".")
    for candidate in (scope, getattr(scope, "parent", None)):
        if candidate is None:
            continue
        try:
            full = candidate.resolve(head)
        except Exception:  # griffe's NameResolutionError, or an alias it cannot follow
            continue
        return f"{full}.{rest}" if rest else full
    return name


def convert(text: str, scope: Any | None = None) -> str:
    """``text`` with every Sphinx role replaced by an optional autorefs cross-reference."""

    def replace(match: re.Match[str]) -> str:
        body = match["body"].strip()
        title, target = None, body
        explicit = re.fullmatch(r"(?P<title>.+?)\s*<(?P<target>[^<>]+)>", body)
        if explicit:
            title, target = explicit["title"], explicit["target"]
        short = target.startswith("~")
        target = target.lstrip("~").removesuffix("()")
        if title is None:
            title = target.rsplit(".", 1)[-1] if short else target.lstrip(".")
        identifier = resolve(target, scope)
        return (
            f'<autoref identifier="{html.escape(identifier)}" optional>'
            f"<code>{html.escape(title)}</code></autoref>"
        )

    return ROLE.sub(replace, text)


def _walk(obj: Any, seen: set[int]) -> None:
    if id(obj) in seen or getattr(obj, "is_alias", False):
        return
    seen.add(id(obj))
    docstring = getattr(obj, "docstring", None)
    if docstring is not None and ":" in docstring.value:
        docstring.value = convert(docstring.value, obj)
    for member in getattr(obj, "members", {}).values():
        _walk(member, seen)


class SphinxRoles(griffe.Extension):
    """Rewrite the Sphinx roles of every docstring of a loaded package (see the module)."""

    def on_package(self, *, pkg: Any, **kwargs: Any) -> None:
        _walk(pkg, set())
