"""docs/architecture.md names only what exists: every ``subsymbolic.…`` name in it resolves."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"
NAMES = sorted(set(re.findall(r"`(subsymbolic(?:\.[A-Za-z_][A-Za-z0-9_]*)+)", DOC.read_text())))


def _resolve(dotted: str) -> object:
    parts = dotted.split(".")
    # the longest importable module prefix, then attributes
    for i in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:i]))
        except ModuleNotFoundError:
            continue
        for attr in parts[i:]:
            obj = getattr(obj, attr)
        return obj
    raise ModuleNotFoundError(dotted)


def test_the_doc_names_many_things() -> None:
    assert len(NAMES) > 60


@pytest.mark.parametrize("dotted", NAMES)
def test_documented_name_exists(dotted: str) -> None:
    assert _resolve(dotted) is not None


def test_a_missing_name_is_caught() -> None:
    with pytest.raises(AttributeError):
        _resolve("subsymbolic.planning.planners.NoSuchPlanner")
