"""The phases' times (``timings.json``) and the simulation's speed."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, TypeGuard

from subsymbolic.fmt import duration_s
from subsymbolic.report.blocks import Bullets, Heading, Paragraph, Report
from subsymbolic.report.sections import ReportInputs
from subsymbolic.report.sections.front import TITLE
from subsymbolic.report.tables import Table

__all__ = ["PHASE_HEADER", "phase_table", "timings"]

#: ``timings.json`` keys that are not phase durations although they end in ``_s``.
_NOT_PHASES = ("sim_time_s",)
#: The phases in the order they run, with the names the progress bars give them.
_PHASE_NAMES = {"explore_s": "explore", "train_s": "train", "sweep_s": "rbf sweep",
                "experiment_s": "experiment", "report_s": "report"}
#: The header of :func:`phase_table`'s table (how a report finds it to update it).
PHASE_HEADER = ("phase", "wall-clock time")


def _phase_order(key: str) -> tuple[int, str]:
    order = list(_PHASE_NAMES)
    return (order.index(key), key) if key in order else (len(order), key)


def phase_table(timings: Mapping[str, Any], report_now_s: float | None = None) -> Table | None:
    """The phases' seconds in the order they run, and their total (None if none recorded).

    ``report_now_s`` is this write's report phase (drawing, before the files are rendered);
    without it a ``report_s`` recorded by an earlier write is shown.

    Examples
    --------
    >>> phase_table({"train_s": 2.0, "explore_s": 1.0}, 0.5).rows[-2:]
    (('report', '0.5 s (this write)'), ('total', '3.5 s'))
    """
    phases: list[tuple[str, float, str]] = []
    for key in sorted(timings, key=_phase_order):
        value = timings[key]
        is_number = isinstance(value, int | float) and not isinstance(value, bool)
        if key.endswith("_s") and key not in _NOT_PHASES and is_number:
            if key == "report_s" and report_now_s is not None:
                continue
            note = " (an earlier write)" if key == "report_s" else ""
            phases.append((_PHASE_NAMES.get(key, key[:-2]), float(value), note))
    if report_now_s is not None:
        phases.append(("report", float(report_now_s), " (this write)"))
    if not phases:
        return None
    rows = [(name, duration_s(v) + note) for name, v, note in phases]
    rows.append(("total", duration_s(sum(v for _, v, _ in phases))))
    return Table(PHASE_HEADER, tuple(rows),
                 "In the order the phases run, the names the progress bars give them.")


def timings(inputs: ReportInputs) -> Report:
    """The phases' times, other recorded values, and simulated against wall-clock seconds."""
    timings, results = inputs.timings, inputs.results
    part = Report(TITLE)
    part.add(Heading("Timings"))
    other: list[tuple[str, str]] = []
    if timings is None:
        part.add(Paragraph("No timings.json in the run directory; phase times are unknown."))
    else:
        for key in sorted(timings, key=_phase_order):
            value = timings[key]
            is_number = isinstance(value, int | float) and not isinstance(value, bool)
            if not (key.endswith("_s") and is_number) and value is not None:
                text = f"{value:.6g}" if isinstance(value, float) else str(value)
                other.append((key, text))
        table = phase_table(timings)
        if table is not None:
            part.add(table)
        if other:
            part.add(Table(("recorded", "value"), tuple(other)))
    sim = [float(r["sim_time_s"]) for r in results if _finite(r.get("sim_time_s"))]
    wall = [float(r["wall_s"]) for r in results if _finite(r.get("wall_s"))]
    lines = []
    if sim and wall and sum(wall) > 0:
        lines.append(
            f"Per run: {sum(sim):.0f} simulated robot-seconds in {sum(wall):.3g} s of run time, "
            f"{sum(sim) / sum(wall):.1f} simulated seconds per wall-clock second of one worker."
        )
    exp_s = None if timings is None else timings.get("experiment_s")
    total_sim = None if timings is None else timings.get("sim_time_s")
    if _finite(exp_s) and _finite(total_sim) and float(exp_s) > 0:
        e, t = float(exp_s), float(total_sim)
        lines.append(
            f"Whole experiment: {t:.0f} simulated robot-seconds in {duration_s(e)}, "
            f"{t / e:.1f} simulated seconds per wall-clock second (all workers)."
        )
    if lines:
        part.add(Bullets(tuple(lines)))
    return part


def _finite(value: Any) -> TypeGuard[float]:
    """Whether ``value`` is a finite real number (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    return math.isfinite(float(value))
