"""The ``subsymbolic`` command line: a thin layer over the package's public API."""

from __future__ import annotations

import sys

import typer

from subsymbolic._version import __version__
from subsymbolic.cli import (
    arena,
    benchmark,
    data,
    experiment,
    model,
    planners,
    rbf,
    rosbag,
    study,
)
from subsymbolic.cli._common import print_error
from subsymbolic.errors import InputError

app = typer.Typer(
    name="subsymbolic",
    help="Subsymbolic action planning for mobile robots (Pisokas & Nehmzow).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
    rich_markup_mode="markdown",  # docstrings reflow to the terminal; ``x`` shows as code
)


def _version(value: bool) -> None:
    if value:
        typer.echo(__version__)
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """Subsymbolic action planning for mobile robots (Pisokas & Nehmzow)."""


for _module in (arena, data, model, rbf, experiment, study, planners, benchmark, rosbag):
    _module.register(app)


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    except InputError as e:  # a command outside handle_input_errors
        print_error(e)
        sys.exit(2)
    except KeyboardInterrupt:  # Ctrl-C outside a command (while the command line is read)
        print_error(KeyboardInterrupt("interrupted"))
        sys.exit(130)
