"""Exceptions that carry a message meant for the user.

Every loader and validator raises :class:`InputError` for bad user input; the CLI turns it into one
line on stderr and exit code 2, with no traceback.
"""

from __future__ import annotations

from os import PathLike


class SubsymbolicError(Exception):
    """Base class of the package's own exceptions."""


class InputError(SubsymbolicError, ValueError):
    """Bad user input: a file, an argument or a configuration value.

    Parameters
    ----------
    message
        What is wrong, in words a user understands.
    path
        The file (or argument name) the problem is in, if any.

    Examples
    --------
    >>> str(InputError("missing key 'walls'", path="arena.toml"))
    "arena.toml: missing key 'walls'"
    """

    def __init__(self, message: str, path: str | PathLike[str] | None = None) -> None:
        self.message = message
        self.path = None if path is None else str(path)
        super().__init__(str(self))

    def __str__(self) -> str:
        return f"{self.path}: {self.message}" if self.path else self.message


def format_validation_error(error: object) -> str:
    """Render a pydantic ``ValidationError`` as short ``location: message`` lines."""
    errors = getattr(error, "errors", None)
    if errors is None:
        return str(error)
    parts = []
    for item in errors():
        loc = ".".join(str(p) for p in item.get("loc", ())) or "(root)"
        parts.append(f"{loc}: {item.get('msg', 'invalid value')}")
    return "; ".join(parts)
