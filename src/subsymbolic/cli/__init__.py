"""The ``subsymbolic`` command line: a thin layer over the package's public API.

Importing it is cheap: the command modules import NumPy, Numba, SciPy, Matplotlib and the
configuration's pydantic models inside their commands, so ``--help`` and ``--version`` load none of
them (``benchmarks/bench_help.py`` times them).
"""

from __future__ import annotations

import sys
from typing import Any

import typer

from subsymbolic.cli import (
    animate,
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
from subsymbolic.cli._common import EXIT_INTERRUPTED, INTERRUPTED, print_error
from subsymbolic.errors import InputError

#: The root's and every group's ``--help`` is False unless given. Without a default Typer checks
#: the missing flag with a pydantic adapter -- importing pydantic, 0.1-0.2 s -- before it prints
#: a sub-command's help. (The groups' entries are added once they are registered.)
_HELP_DEFAULTS: dict[str, Any] = {"help": False}

app = typer.Typer(
    name="subsymbolic",
    help="Subsymbolic action planning for mobile robots (Pisokas & Nehmzow).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
    rich_markup_mode="markdown",  # docstrings reflow to the terminal; ``x`` shows as code
    context_settings={"default_map": _HELP_DEFAULTS},
)


def _version(value: bool) -> None:
    if value:
        from subsymbolic._version import __version__  # installed metadata: read when asked

        typer.echo(__version__)
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """Subsymbolic action planning for mobile robots (Pisokas & Nehmzow)."""


for _module in (arena, data, model, rbf, experiment, study, animate, planners, benchmark,
                rosbag):
    _module.register(app)
_HELP_DEFAULTS.update({g.name: {"help": False} for g in app.registered_groups if g.name})


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    except SystemExit as e:
        # Typer turns a Ctrl-C outside a command's own handler (while it parses the command
        # line, or imports on the way to the command) into exit 130 with an empty line only
        stopped = e.__context__
        if e.code == EXIT_INTERRUPTED and isinstance(getattr(stopped, "__cause__", None),
                                                     KeyboardInterrupt):
            sys.stderr.write(f"{INTERRUPTED}\n")
            sys.stderr.flush()
        raise
    except InputError as e:  # a command outside handle_input_errors
        print_error(e)
        sys.exit(2)
    except KeyboardInterrupt:  # Ctrl-C outside a command (while the command line is read)
        sys.stderr.write(f"{INTERRUPTED}\n")  # the same line as a command's: nothing was run
        sys.stderr.flush()
        sys.exit(EXIT_INTERRUPTED)
