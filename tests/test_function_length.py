"""No function in ``src/guideway`` longer than 80 lines (60 in ``solvers/``).

Length is counted with ``ast`` from the ``def`` line to the function's last line, decorators
excluded, docstring and comments included. Nested functions are checked on their own (and
also count towards the function that encloses them).

``BEING_SPLIT`` names the few functions that are still too long while their owners split
them; an entry must name an existing function that is still over its limit, so an entry goes
the moment its function is short (or renamed) and the list cannot grow stale.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "guideway"
LIMIT_LINES = 80
SOLVERS_LIMIT_LINES = 60

#: qualified name (module.Class.function) -> who is splitting it
BEING_SPLIT: dict[str, str] = {}


def _limit(path: Path) -> int:
    return SOLVERS_LIMIT_LINES if "solvers" in path.relative_to(PACKAGE).parts else LIMIT_LINES


def function_lengths() -> Iterator[tuple[str, int, int]]:
    """Yield (qualified name, length in lines, limit) for every function in the package."""
    for path in sorted(PACKAGE.rglob("*.py")):
        module = ".".join(path.relative_to(SRC).with_suffix("").parts).removesuffix(".__init__")
        limit = _limit(path)
        stack: list[tuple[ast.AST, str]] = [(ast.parse(path.read_text(encoding="utf-8")), module)]
        while stack:
            node, prefix = stack.pop()
            for child in ast.iter_child_nodes(node):
                if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                    name = f"{prefix}.{child.name}"
                    if not isinstance(child, ast.ClassDef):
                        assert child.end_lineno is not None
                        yield name, child.end_lineno - child.lineno + 1, limit
                    stack.append((child, name))


def test_the_counter_sees_the_package():
    lengths = {name: n for name, n, _ in function_lengths()}
    # a known short function and a method, so an empty or broken walk cannot pass
    assert 1 < lengths["guideway.io.pipeline.solve_scenario"] <= LIMIT_LINES
    assert any(name.startswith("guideway.solvers.coupled.CoupledSolver.") for name in lengths)
    assert len(lengths) > 300


def test_no_function_is_too_long():
    too_long = [
        f"{name}: {n} lines (limit {limit})"
        for name, n, limit in function_lengths()
        if n > limit and name not in BEING_SPLIT
    ]
    assert not too_long, "split these functions:\n" + "\n".join(too_long)


def test_the_allow_list_is_not_stale():
    found = {name: (n, limit) for name, n, limit in function_lengths()}
    stale = [
        f"{name} ({owner}): "
        + ("no such function" if name not in found else f"{found[name][0]} lines, already short")
        for name, owner in BEING_SPLIT.items()
        if name not in found or found[name][0] <= found[name][1]
    ]
    assert not stale, "remove these entries from BEING_SPLIT:\n" + "\n".join(stale)
