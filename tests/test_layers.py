"""The floors of docs/architecture.md hold for every import of src/, and no import circle exists."""

from __future__ import annotations

from pathlib import Path

from layering import (
    circles,
    declared_floors,
    floor_of,
    floor_violations,
    import_edges,
    module_files,
)

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
DOC = ROOT / "docs" / "architecture.md"


def _floors() -> dict[str, int]:
    floors = declared_floors(DOC.read_text(encoding="utf-8"))
    assert len(floors) > 20, "the floor table of docs/architecture.md was not found"
    return floors


def test_every_module_has_a_floor() -> None:
    floors = _floors()
    missing = [m for m in module_files(SRC) if floor_of(m, floors) is None]
    assert not missing, f"modules with no row in docs/architecture.md's floor table: {missing}"


def test_every_declared_name_exists() -> None:
    files = module_files(SRC)
    packages = {m.rpartition(".")[0] for m in files} | set(files)
    stale = [n for n in _floors() if n.rstrip("/") not in packages and n not in files]
    assert not stale, f"floor table names modules that do not exist: {stale}"


def test_no_import_against_the_floors() -> None:
    files = module_files(SRC)
    bad = floor_violations(import_edges(files), _floors())
    assert not bad, "imports against the declared floors:\n" + "\n".join(bad)


def test_no_import_circles() -> None:
    files = module_files(SRC)
    found = circles(files, import_edges(files))
    assert not found, "import circles (imports inside functions count):\n" + "\n".join(
        ", ".join(c) for c in found
    )


def _tree(tmp_path: Path, sources: dict[str, str]) -> Path:
    for rel, text in sources.items():
        path = tmp_path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return tmp_path


TABLE = """
| floor | what | modules |
|---|---|---|
| 1 | low | `pkg.low` |
| 2 | high | `pkg.high/` |
"""


def test_the_checker_catches_a_lower_module_importing_a_higher_one(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "pkg/__init__.py": "",
        "pkg/low.py": "def f():\n    from pkg.high import thing  # deferred: still counts\n",
        "pkg/high/__init__.py": "",
        "pkg/high/thing.py": "from pkg import low\n",
    })
    files = module_files(root)
    edges = import_edges(files)
    bad = floor_violations(edges, declared_floors(TABLE))
    assert bad == ["pkg.low (floor 1) imports pkg.high.thing (floor 2), line 2"]
    assert circles(files, edges) == [["pkg.high.thing", "pkg.low"]]


def test_the_checker_leaves_type_checking_imports_out(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "pkg/__init__.py": "",
        "pkg/low.py": (
            "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.high import x\n"
        ),
        "pkg/high.py": "import pkg.low\n",
    })
    files = module_files(root)
    assert floor_violations(import_edges(files), {"pkg.low": 1, "pkg.high": 2}) == []
