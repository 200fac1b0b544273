"""Helpers shared by the CLI modules: error handling, consoles, pose parsing."""

from __future__ import annotations

import functools
import re
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console
from rich.text import Text

from subsymbolic.errors import InputError, SubsymbolicError

console = Console()
err_console = Console(stderr=True)

F = TypeVar("F", bound=Callable[..., Any])

#: ``--config FILE``: a user's TOML on top of the paper's defaults.
ConfigOpt = Annotated[
    Path | None,
    typer.Option("--config", "-c", help="A TOML configuration (defaults: the paper's)."),
]
#: ``--set section.key=value``, repeatable: overrides applied last.
SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", help="Override a configuration value: section.key=value (repeatable)."),
]


#: Characters that would break the one-line error or act on the terminal (all but tab).
_CONTROL = re.compile("[\x00-\x08\x0a-\x1f\x7f-\x9f\u2028\u2029]")


def print_error(error: BaseException) -> None:
    """Print one clear line for the user, no traceback.

    The message is printed literally: brackets in it (a file name ``[/x].toml``) are not read as
    markup, and line breaks and other control characters in it (a TOML key ``"a\\nb"``, an
    escape sequence in a file name) are shown escaped, as ``\\n`` or ``\\x1b``.
    """
    message = _CONTROL.sub(lambda m: repr(m.group())[1:-1], str(error))
    line = Text.assemble(("error:", "bold red"), " ", message)
    err_console.print(line, highlight=False, soft_wrap=True)


def handle_input_errors(fn: F) -> F:
    """Decorate a command so that :class:`InputError` ends it with one line and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except InputError as e:
            print_error(e)
            raise typer.Exit(2) from None
        except SubsymbolicError as e:  # a failure that is not the user's input (e.g. a run)
            print_error(e)
            raise typer.Exit(1) from None

    return wrapper  # type: ignore[return-value]


def command(app: typer.Typer, name: str | None = None, **kwargs: Any) -> Callable[[F], F]:
    """Register ``fn`` as a command of ``app`` with :func:`handle_input_errors` applied."""

    def deco(fn: F) -> F:
        app.command(name, **kwargs)(handle_input_errors(fn))
        return fn

    return deco


def parse_pose(text: str, what: str = "pose") -> tuple[float, float, float]:
    """Parse ``x,y,deg`` (metres, metres, degrees) into ``(x, y, heading_rad)``."""
    import math

    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 3:
        raise InputError(f"{what} {text!r} must be x,y,deg (metres, metres, degrees)", f"--{what}")
    try:
        x, y, deg = (float(p) for p in parts)
    except ValueError:
        raise InputError(f"{what} {text!r} has a part that is not a number", f"--{what}") from None
    if not all(math.isfinite(v) for v in (x, y, deg)):
        raise InputError(f"{what} {text!r} must be finite numbers", f"--{what}")
    return x, y, math.radians(deg)
