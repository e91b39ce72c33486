"""The import graph of src/ (read with ast, nothing imported): no cycle, and no import of a package
above the importer in the layer order of docs/architecture.md."""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
ARCHITECTURE = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"


def modules() -> dict[str, tuple[Path, bool]]:
    """Dotted module name → (file, is a package ``__init__``)."""
    out = {}
    for path in sorted((SRC / "landmark_rl").rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        package = parts[-1] == "__init__"
        out[".".join(parts[:-1] if package else parts)] = (path, package)
    return out


def imports_of(name: str, path: Path, package: bool, known: set[str]) -> list[tuple[str, int]]:
    """Project modules ``name`` imports (anywhere in the file, TYPE_CHECKING blocks included)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if package else name.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            targets = [
                f"{module}.{alias.name}" if f"{module}.{alias.name}" in known else module
                for alias in node.names
            ]
        else:
            continue
        out += [(t, node.lineno) for t in targets if t.split(".")[0] == "landmark_rl"]
    return out


def graph() -> dict[str, list[tuple[str, int]]]:
    mods = modules()
    return {name: imports_of(name, path, pkg, set(mods)) for name, (path, pkg) in mods.items()}


def documented_layers() -> dict[str, int]:
    """Top-level module or package → layer, from the numbered list in docs/architecture.md."""
    text = ARCHITECTURE.read_text(encoding="utf-8")
    section = text.split("## Layers", 1)[1].split("\n## ", 1)[0]
    layers = {}
    for match in re.finditer(r"^(\d+)\. (.+?)(?: —|$)", section, flags=re.M):
        for part in re.findall(r"`([\w.]+)`", match[2]):
            layers[part] = int(match[1])
    return layers


def top(name: str) -> str:
    parts = name.split(".")
    return parts[1] if len(parts) > 1 else "landmark_rl"


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    counter = 0
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in edges:
                    continue
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(edges[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_the_graph_is_read():
    g = graph()
    assert "landmark_rl.paper" in g and "landmark_rl.report.build" in g
    assert ("landmark_rl.report.plots", 0) not in g["landmark_rl.report.build"]
    assert any(t == "landmark_rl.report.plots" for t, _ in g["landmark_rl.report.build"])


def test_no_import_cycle():
    g = graph()
    # A package's __init__ re-exporting its own submodules is not a cycle by itself; a
    # submodule importing that __init__ back would be, and is refused below.
    edges = {
        name: {t for t, _ in targets if not t.startswith(name + ".")} for name, targets in g.items()
    }
    assert not cycles(edges)


def test_cycle_detection_can_fail():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_submodule_imports_its_own_package():
    mods = modules()
    offenders = [
        f"{name} imports {target} (line {line})"
        for name, targets in graph().items()
        for target, line in targets
        if mods.get(target, (None, False))[1] and name.startswith(target + ".")
    ]
    assert not offenders, "\n".join(offenders)


def test_every_module_has_a_documented_layer():
    layers = documented_layers()
    assert (
        layers["errors"] == 0
        and layers["paper"] == 1
        and layers["cli"] > layers["report"] > layers["experiments"]
    )
    missing = sorted({top(name) for name in modules()} - set(layers))
    assert not missing, f"add these to the layer list of docs/architecture.md: {missing}"


def test_no_upward_or_sideways_import():
    layers = documented_layers()
    offenders = []
    for name, targets in graph().items():
        here = top(name)
        for target, line in targets:
            there = top(target)
            if there != here and layers[there] >= layers[here]:
                offenders.append(
                    f"{name}:{line} imports {target} (layer {layers[there]} ≥ {layers[here]})"
                )
    assert not offenders, "\n".join(offenders)


@pytest.mark.parametrize(
    "pattern",
    [r"^\s*(import matplotlib\.pyplot|from matplotlib import pyplot)", r"matplotlib\.use\("],
)
def test_no_pyplot_and_no_backend_switch(pattern):
    """Figures use the object API on an Agg canvas (docs/decisions.md#figures-object-api)."""
    offenders = [
        f"{path.relative_to(SRC)}:{number}"
        for path in sorted(SRC.rglob("*.py"))
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if re.search(pattern, line) and not line.lstrip().startswith(("#", '"', "``"))
    ]
    assert not offenders, offenders


def test_no_importlib_lookup_of_own_modules():
    """Plain imports: ``importlib.import_module("landmark_rl...")`` only where names are data (the
    CLI's subcommand table and the package's lazy attributes)."""
    allowed = {"landmark_rl/__init__.py", "landmark_rl/cli/__init__.py"}
    offenders = []
    for path in sorted(SRC.rglob("*.py")):
        if str(path.relative_to(SRC)) in allowed:
            continue
        if "import_module(" in path.read_text(encoding="utf-8"):
            offenders.append(str(path.relative_to(SRC)))
    assert not offenders, offenders


def test_layers_of_a_made_up_upward_import_fail():
    layers = documented_layers()
    assert layers[top("landmark_rl.report.build")] >= layers[top("landmark_rl.model")]
    assert layers["model"] < layers["report"]  # model importing report would be flagged
    by_layer = defaultdict(list)
    for name, layer in layers.items():
        by_layer[layer].append(name)
    assert len(by_layer) >= 6


#: What the report may import from the domains: layout names parsed as strings (the pool member
#: a stored run belongs to), nothing that builds a model.
REPORT_MAY_IMPORT_FROM_DOMAINS = {
    ("landmark_rl.domains.layout_pools", "base_domain"),
    ("landmark_rl.domains.layout_pools", "parse_layout_name"),
}


def report_imports_of_domains(sources: dict[str, str]) -> list[str]:
    """``module:line imports name`` of every import of the domains by a report module (module
    name → its source), names of :data:`REPORT_MAY_IMPORT_FROM_DOMAINS` left out."""
    out = []
    for name, source in sources.items():
        if top(name) != "report":
            continue
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, ast.Import):
                found = [(alias.name, "") for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found = [(node.module, alias.name) for alias in node.names]
            else:
                continue
            for module, imported in found:
                if (
                    top(module) == "domains"
                    and (module, imported) not in REPORT_MAY_IMPORT_FROM_DOMAINS
                ):
                    out.append(f"{name}:{node.lineno} imports {module} {imported}".rstrip())
    return out


def test_the_report_never_imports_the_domains():
    """The report reads each domain's ground truth from the store (truth.json), never today's
    build of it: a changed domain must not silently change the report of older runs."""
    sources = {name: path.read_text(encoding="utf-8") for name, (path, _) in modules().items()}
    offenders = report_imports_of_domains(sources)
    assert not offenders, "\n".join(offenders)


def test_a_made_up_report_import_of_the_domains_fails():
    made_up = {
        "landmark_rl.report.build": "from landmark_rl.domains import load_domain\n",
        "landmark_rl.report.plots": "def f():\n    import landmark_rl.domains.mapfile\n",
        "landmark_rl.report.robustness": (
            "from landmark_rl.domains.layout_pools import base_domain, load_layout\n"
        ),
        "landmark_rl.experiments.worker": "from landmark_rl.domains import load_domain\n",
    }
    assert report_imports_of_domains(made_up) == [
        "landmark_rl.report.build:1 imports landmark_rl.domains load_domain",
        "landmark_rl.report.plots:2 imports landmark_rl.domains.mapfile",
        "landmark_rl.report.robustness:1 imports landmark_rl.domains.layout_pools load_layout",
    ]
