"""``subsymbolic planners``: the built-in planners and the plug-ins found."""

from __future__ import annotations

import typer
from rich.markup import escape
from rich.table import Table

from subsymbolic.cli._common import command, console, printable


def planners() -> None:
    """List the planners usable in experiment.planners and `plan --planner`, plug-ins included.

    A plug-in is a package publishing a factory under the entry-point group
    ``subsymbolic.planners`` (docs/planners.md).
    """
    from subsymbolic.planning.registry import ENTRY_POINT_GROUP, available_planners

    entries = available_planners()
    table = Table(title="planners")
    for col in ("name", "origin", "description"):
        table.add_column(col)
    for e in entries:
        error = None if e.error is None else escape(printable(e.error))
        what = escape(printable(e.description)) if error is None else f"[red]unusable:[/] {error}"
        table.add_row(escape(printable(e.name)), escape(printable(e.origin)), what)
    console.print(table)
    n_plugins = sum(not e.builtin for e in entries)
    console.print(
        f"{len(entries) - n_plugins} built-in, {n_plugins} plug-in(s) "
        f"(entry-point group {ENTRY_POINT_GROUP})"
    )


def register(app: typer.Typer) -> None:
    """Add ``planners``."""
    command(app, "planners")(planners)
