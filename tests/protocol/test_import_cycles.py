"""No two protocol modules import each other, directly or round a longer loop.

Read from the source with `ast`, so that every import counts wherever it is written: at module
level, inside a function (a lazy import that dodges the cycle at run time is still one) and
under `if TYPE_CHECKING:` (a cycle for the reader and the type checker). The buses once did:
memory_bus <-> memory_network, zenoh_bus <-> zenoh_receive, each reaching into the other's
private members.
"""

from __future__ import annotations

import ast
from pathlib import Path

PROTOCOL = Path(__file__).resolve().parents[2] / "protocol"


def module_name(path: Path, package: str) -> str:
    return package if path.name == "__init__.py" else f"{package}.{path.stem}"


def imports_of(path: Path, package: str, modules: set[str]) -> set[str]:
    """The modules of `modules` that the file at `path` (in `package`) imports, anywhere."""
    here = module_name(path, package)
    base = here if path.name == "__init__.py" else here.rsplit(".", 1)[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = base.split(".")
                root = ".".join(parts[:len(parts) - node.level + 1])
                module = f"{root}.{node.module}" if node.module else root
            else:
                module = node.module or ""
            # `from pkg import name`: name may be a submodule, else it comes from pkg itself
            targets = [f"{module}.{alias.name}" if f"{module}.{alias.name}" in modules
                       else module for alias in node.names]
        else:
            continue
        found |= {t for t in targets if t in modules and t != here}
    return found


def import_graph(root: Path, package: str) -> dict[str, set[str]]:
    files = sorted(root.glob("*.py"))
    modules = {module_name(f, package) for f in files}
    return {module_name(f, package): imports_of(f, package, modules) for f in files}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of `graph` as [a, b, ..., a], or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (cycle := visit(nxt)) is not None:
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)) is not None:
            return cycle
    return None


def test_protocol_modules_import_no_cycle() -> None:
    graph = import_graph(PROTOCOL, "protocol")
    assert "protocol.memory_network" in graph["protocol.memory_bus"]  # the graph is read at all
    cycle = find_cycle(graph)
    assert cycle is None, "protocol modules import each other: " + " -> ".join(cycle or [])


def test_lazy_and_type_checking_imports_count(tmp_path: Path) -> None:
    """The reader sees the imports that dodge a cycle at run time."""
    (tmp_path / "__init__.py").write_text("")
    (tmp_path / "a.py").write_text("from .b import B\n")
    (tmp_path / "b.py").write_text("from typing import TYPE_CHECKING\n"
                                   "if TYPE_CHECKING:\n    from .a import A\n")
    (tmp_path / "c.py").write_text("def f():\n    from pkg import d\n")
    (tmp_path / "d.py").write_text("import pkg.c\n")
    graph = import_graph(tmp_path, "pkg")
    assert graph["pkg.b"] == {"pkg.a"} and graph["pkg.c"] == {"pkg.d"}
    assert find_cycle(graph) == ["pkg.a", "pkg.b", "pkg.a"]
    assert find_cycle({k: v for k, v in graph.items() if k not in ("pkg.a", "pkg.b")}) \
        == ["pkg.c", "pkg.d", "pkg.c"]
