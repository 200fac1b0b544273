"""CLI commands for arenas: ``subsymbolic arena list`` and ``subsymbolic arena show``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from subsymbolic.cli._common import ForceOpt, command, console, printable

arena_app = typer.Typer(
    name="arena",
    help="List the shipped arenas and draw an arena (optionally with an exploration trajectory).",
    no_args_is_help=True,
)


def list_command() -> None:
    """List the arenas shipped with the package (name and description)."""
    from rich.table import Table

    from subsymbolic.world.arena import list_arenas, load_arena

    table = Table("name", "description", box=None, header_style="bold")
    for name in list_arenas():
        table.add_row(escape(printable(name)), escape(printable(load_arena(name).description)))
    console.print(table)


def show_command(
    arena: Annotated[
        str, typer.Argument(help="A shipped arena name (see 'arena list') or a .toml file.")
    ],
    out: Annotated[
        Path, typer.Option("--out", "-o", help="Output PNG; a PDF is written beside it.")
    ],
    dataset: Annotated[
        Path | None,
        typer.Option("--dataset", help="An exploration dataset (.npz) whose trajectory is drawn."),
    ] = None,
    force: ForceOpt = False,
) -> None:
    """Draw an arena: walls, objects, task area (grey), exploration region (dashed)."""
    from subsymbolic.io import write_group
    from subsymbolic.outputs import check_output
    from subsymbolic.report.saver import save_figure
    from subsymbolic.world.arena import load_arena
    from subsymbolic.world.drawing import arena_figure

    check_output(out, "figure", force=force, beside=(".png", ".pdf"))
    world_arena = load_arena(arena)
    trajectory = None
    if dataset is not None:
        from subsymbolic.exploration import Experience

        trajectory = Experience.load(dataset).pose_before
    fig = arena_figure(world_arena, trajectory=trajectory)
    with write_group():
        png, pdf = save_figure(fig, out)
    console.print(
        f"wrote {escape(printable(png))} and {escape(printable(pdf))}", highlight=False
    )


def register(app: typer.Typer) -> None:
    """Add the ``arena`` group (``list``, ``show``) to ``app``."""
    command(arena_app, "list")(list_command)
    command(arena_app, "show")(show_command)
    app.add_typer(arena_app, name="arena")
