"""The public API: what ``subsymbolic`` exports and what the README's scripts import exists."""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

import subsymbolic

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", subsymbolic.__all__)
def test_every_exported_name_resolves(name: str) -> None:
    assert getattr(subsymbolic, name) is not None


def test_unknown_attribute_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no_such_name"):
        subsymbolic.no_such_name  # noqa: B018


def test_import_stays_cheap() -> None:
    """``import subsymbolic`` loads neither Numba nor Matplotlib (the CLI starts fast)."""
    code = (
        "import sys, subsymbolic; "
        "print(sorted(m for m in ('numba', 'matplotlib', 'scipy') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def _python_blocks(markdown: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", markdown, flags=re.S)


def test_readme_scripts_import_only_what_exists() -> None:
    blocks = _python_blocks((ROOT / "README.md").read_text(encoding="utf-8"))
    assert blocks, "the README shows a Python script"
    checked = 0
    for block in blocks:
        for node in ast.walk(ast.parse(block)):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith(
                "subsymbolic"
            ):
                module = importlib.import_module(node.module)
                for alias in node.names:
                    assert hasattr(module, alias.name), f"{node.module}.{alias.name}"
                    checked += 1
    assert checked > 0
