"""No function in src/ takes more than 12 parameters: beyond that, arguments travel as named
bundles (a frozen dataclass of settings, a numba structref of arrays). The functions allowed
more are named below, each with the reason."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "landmark_rl"
#: The most parameters a function may take.
MAX_PARAMETERS = 12
#: Compiled kernels whose arguments stay flat: qualified name → reason.
KERNEL_ENTRY_POINTS = {
    "agents.beyond_kernel.beyond_kernel": "compiled kernel entry point",
    "agents.continuous.continuous_kernel": "compiled kernel entry point",
    "agents.continuous_window.continuous_window_kernel": "compiled kernel entry point",
    "agents.history.history_window_kernel": "compiled kernel entry point",
    "agents.history.history_window_wt_kernel": "compiled kernel entry point",
    "agents.kernels.lazy_kernel": "compiled kernel entry point",
    "agents.kernels.window_kernel": "compiled kernel entry point",
    "agents.kernels.window_wt_kernel": "compiled kernel entry point",
    "agents.kernels.live_list_kernel": "compiled kernel entry point",
    "agents.qmdp.qmdp_kernel": "compiled kernel entry point",
    "agents.step.env_step": "compiled kernel entry point (inlined environment step)",
    "discovery.history_test.history_episode": "compiled kernel entry point",
    "discovery.purity_test.purity_episode": "compiled kernel entry point",
}


def _parameters(function: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = function.args
    return (
        len(a.posonlyargs)
        + len(a.args)
        + len(a.kwonlyargs)
        + (a.vararg is not None)
        + (a.kwarg is not None)
    )


def _functions(path: Path, package: Path | None = None) -> list[tuple[str, int]]:
    """(qualified name below the package, parameter count) of every function in a module."""
    module = ".".join(path.relative_to(package or PACKAGE).with_suffix("").parts)
    found: list[tuple[str, int]] = []

    def visit(node: ast.AST, scope: list[str]) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                found.append((".".join([module, *scope, child.name]), _parameters(child)))
                visit(child, [*scope, child.name])
            elif isinstance(child, ast.ClassDef):
                visit(child, [*scope, child.name])
            else:
                visit(child, scope)

    visit(ast.parse(path.read_text(encoding="utf-8")), [])
    return found


def _all_functions() -> dict[str, int]:
    return {
        name: count for path in sorted(PACKAGE.rglob("*.py")) for name, count in _functions(path)
    }


def _over_the_limit(functions: dict[str, int]) -> list[str]:
    """``name (count)`` of every function over the limit that is not a kernel entry point."""
    return sorted(
        f"{name} ({count})"
        for name, count in functions.items()
        if count > MAX_PARAMETERS and name not in KERNEL_ENTRY_POINTS
    )


def test_no_function_takes_more_than_twelve_parameters_unless_allowed():
    functions = _all_functions()
    assert len(functions) > 500  # the package was found
    too_many = _over_the_limit(functions)
    assert not too_many, "bundle the arguments or allow-list with a reason: " + ", ".join(too_many)


def test_a_method_over_the_limit_is_reported_even_under_a_kernel_module(tmp_path):
    package = tmp_path / "landmark_rl"
    (package / "agents").mkdir(parents=True)
    module = package / "agents" / "kernels.py"
    module.write_text(
        "class Model:\n"
        f"    def __init__(self, {', '.join(f'p{i}' for i in range(12))}): ...\n"
        f"def lazy_kernel({', '.join(f'p{i}' for i in range(20))}): ...\n"
        f"def small({', '.join(f'p{i}' for i in range(12))}): ...\n"
    )
    functions = dict(_functions(module, package))
    assert _over_the_limit(functions) == ["agents.kernels.Model.__init__ (13)"]


def test_every_allowed_function_exists_and_still_needs_it():
    """An entry whose function went away or came under the limit leaves the list."""
    functions = _all_functions()
    stale = sorted(name for name in KERNEL_ENTRY_POINTS if functions.get(name, 0) <= MAX_PARAMETERS)
    assert not stale


def test_the_allowed_kernels_are_compiled():
    """Only numba-compiled functions are kernel entry points."""
    decorated = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        module = ".".join(path.relative_to(PACKAGE).with_suffix("").parts)
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.FunctionDef):
                decorated[f"{module}.{node.name}"] = [ast.unparse(d) for d in node.decorator_list]
    for name in KERNEL_ENTRY_POINTS:
        assert any(d.startswith("njit") for d in decorated[name]), name


def test_the_walk_names_methods_and_nested_functions_and_counts_every_kind_of_parameter(
    tmp_path,
):
    package = tmp_path / "landmark_rl"
    (package / "sub").mkdir(parents=True)
    module = package / "sub" / "probe.py"
    module.write_text(
        "class A:\n"
        "    def method(self, a, /, b, *args, c, **kwargs):\n"
        "        def inner(x): ...\n"
        "async def free(): ...\n"
    )
    assert _functions(module, package) == [
        ("sub.probe.A.method", 6),
        ("sub.probe.A.method.inner", 1),
        ("sub.probe.free", 0),
    ]
