"""What the report's figures share: the planners' colours and the files a figure writes.

Every figure function of the report (:mod:`~subsymbolic.report.map_figure`,
:mod:`~subsymbolic.report.arena_figures`, :mod:`~subsymbolic.report.bar_figures`,
:mod:`~subsymbolic.report.diagnostics`) builds a :class:`matplotlib.figure.Figure` (never pyplot),
writes it with :func:`subsymbolic.report.saver.save_figure` (PNG plus a PDF beside it,
atomically) and writes the numbers it drew as a CSV file beside the figure (same stem, ``.csv``)
with :func:`save_with_numbers`, so every bar and every arrow can be checked without reading
pixels. Each returns the three paths as a :class:`FigureFiles`. In CSV files a missing value (no
runs, no paper value) is an empty cell.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from matplotlib.figure import Figure

from subsymbolic.io import atomic_write_csv
from subsymbolic.report.saver import save_figure

__all__ = [
    "PLANNER_COLOURS",
    "FigureFiles",
    "as_run_dict",
    "planner_colour",
    "read_csv",
    "save_with_numbers",
]

#: Colour of each planner in every figure.
PLANNER_COLOURS: dict[str, str] = {
    "original": "#1f77b4",
    "neighbourhood": "#ff7f0e",
    "rbf": "#2ca02c",
}
_EXTRA_COLOURS = ("#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")


class FigureFiles(NamedTuple):
    """The files one figure function wrote."""

    png: Path
    pdf: Path
    csv: Path


def planner_colour(planner: str, planners: Sequence[str] = ()) -> str:
    """The colour of ``planner``: fixed for the paper's three, from a cycle for others.

    Examples
    --------
    >>> planner_colour("rbf")
    '#2ca02c'
    """
    if planner in PLANNER_COLOURS:
        return PLANNER_COLOURS[planner]
    others = [p for p in planners if p not in PLANNER_COLOURS]
    i = others.index(planner) if planner in others else len(others)
    return _EXTRA_COLOURS[i % len(_EXTRA_COLOURS)]


def read_csv(path: str | os.PathLike[str]) -> list[dict[str, str]]:
    """Read a CSV file written beside a figure as a list of dicts.

    Examples
    --------
    >>> import tempfile
    >>> p = Path(tempfile.mkdtemp()) / "t.csv"
    >>> _ = atomic_write_csv(p, ["a", "b"], [[1, float("nan")]])
    >>> read_csv(p)
    [{'a': '1', 'b': ''}]
    """
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def save_with_numbers(fig: Figure, out: str | os.PathLike[str], header: Sequence[str],
                      rows: Iterable[Sequence[Any]]) -> FigureFiles:
    """Write ``fig`` as PNG and PDF (:func:`~subsymbolic.report.saver.save_figure`) and the
    numbers it draws as the CSV beside them (:func:`subsymbolic.io.csv_text`'s cells)."""
    png, pdf = save_figure(fig, out)
    table = atomic_write_csv(png.with_suffix(".csv"), header, rows)
    return FigureFiles(png, pdf, table)


def as_run_dict(record: Any) -> dict[str, Any]:
    """A run as a dict: a run result dict, or a :class:`~subsymbolic.agent.RunRecord`'s."""
    if isinstance(record, Mapping):
        return dict(record)
    to_dict = getattr(record, "to_dict", None)
    if callable(to_dict):
        out = to_dict()
        if isinstance(out, Mapping):
            return dict(out)
    raise TypeError(f"expected a RunRecord or a run result dict, got {type(record).__name__}")
