"""The import graph of src/ and its floors: an independent reading of every import statement.

Used by ``tests/test_layers.py``. Every ``import``/``from ... import`` of a module of the package
counts, also those inside functions; only those inside ``if TYPE_CHECKING:`` blocks are left out
(they never run). An import of a package resolves to its ``__init__.py`` unless it names a
submodule.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

PACKAGE = "subsymbolic"


def module_files(src: Path) -> dict[str, Path]:
    """``{module name: file}`` for every ``.py`` file under ``src`` (a ``src/`` layout root)."""
    out = {}
    for path in sorted(src.rglob("*.py")):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If):
            test = node.test
            name = test.id if isinstance(test, ast.Name) else getattr(test, "attr", None)
            if name == "TYPE_CHECKING":
                for stmt in node.body:
                    skip.update(id(x) for x in ast.walk(stmt))
    return skip


@dataclass(frozen=True)
class Edge:
    """``importer`` imports ``imported`` at ``line``."""

    importer: str
    imported: str
    line: int


def import_edges(files: Mapping[str, Path]) -> list[Edge]:
    """Every import between the modules of ``files`` (self-imports left out)."""
    edges = []
    for name, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        skip = _type_checking_nodes(tree)
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            targets: list[str] = []
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    parts = package.split(".")
                    parts = parts[: len(parts) - (node.level - 1)]
                    base = ".".join(parts + ([node.module] if node.module else []))
                else:
                    base = node.module or ""
                subs = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in files]
                targets = subs or [base]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            for target in targets:
                while target and target not in files:
                    target = target.rpartition(".")[0]
                if target and target != name:
                    edges.append(Edge(name, target, node.lineno))
    return edges


def circles(modules: Iterable[str], edges: Iterable[Edge]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for e in edges:
        graph.setdefault(e.importer, set()).add(e.imported)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    found: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        found.append(sorted(comp))
    return found


_FLOOR_ROW = re.compile(r"^\|\s*(\d+)\s*\|([^|]*)\|([^|]*)\|\s*$")


def declared_floors(doc: str) -> dict[str, int]:
    """``{module or package name: floor}`` from the floor table of ``docs/architecture.md``.

    A row is ``| N | what | `subsymbolic.a`, `subsymbolic.b/` |``; a name ending in ``/`` is a
    package and covers its modules.
    """
    floors: dict[str, int] = {}
    for line in doc.splitlines():
        m = _FLOOR_ROW.match(line)
        if not m:
            continue
        for name in re.findall(r"`([A-Za-z0-9_.]+/?)`", m.group(3)):
            floors[name] = int(m.group(1))
    return floors


def floor_of(module: str, floors: Mapping[str, int]) -> int | None:
    """The floor of ``module``: its own row, else the row of the nearest package above it."""
    if module in floors:
        return floors[module]
    parts = module.split(".")
    for i in range(len(parts), 0, -1):
        key = ".".join(parts[:i]) + "/"
        if key in floors:
            return floors[key]
    return None


def floor_violations(edges: Iterable[Edge], floors: Mapping[str, int]) -> list[str]:
    """Every import of a module on a higher floor than the importer's, as readable lines."""
    out = []
    for e in edges:
        a, b = floor_of(e.importer, floors), floor_of(e.imported, floors)
        if a is not None and b is not None and b > a:
            out.append(f"{e.importer} (floor {a}) imports {e.imported} (floor {b}), line {e.line}")
    return out
