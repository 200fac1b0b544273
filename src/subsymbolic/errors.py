"""Exceptions that carry a message meant for the user.

Every loader and validator raises :class:`InputError` for bad user input; the CLI turns it into one
line on stderr and exit code 2, with no traceback. :func:`os_error_message` is the one place that
turns an ``OSError`` (read-only file system, no space left, is a directory, permission denied, ...)
into the words of that line; :func:`write_error` makes the :class:`InputError` naming the path.
"""

from __future__ import annotations

import errno
import os
import re
from os import PathLike
from pathlib import Path
from typing import Final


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


#: The most digits a whole number read from a file or an argument may have (Python's own limit
#: for ``int()`` is 4,300, with a message of its own); checked by :func:`check_digits`.
MAX_INT_DIGITS: Final = 100

_DIGIT_RUN: Final = re.compile(rf"[0-9]{{{MAX_INT_DIGITS + 1},}}")


def check_digits(
    text: str, what: str, path: str | PathLike[str] | None = None
) -> str:
    """Refuse ``text`` if it holds a run of more than :data:`MAX_INT_DIGITS` digits.

    Call it before ``int()`` (or a parser that calls it) on text from a file or an argument.

    Examples
    --------
    >>> check_digits("ir12", "column")
    'ir12'
    >>> check_digits("ir" + "9" * 200, "column", "log.csv")
    Traceback (most recent call last):
    ...
    subsymbolic.errors.InputError: log.csv: column 'ir99999999999999999999...' has a number with \
too many digits (more than 100)
    """
    if _DIGIT_RUN.search(text):
        shown = text if len(text) <= 24 else text[:22] + "..."
        raise InputError(
            f"{what} {shown!r} has a number with too many digits (more than {MAX_INT_DIGITS})",
            path,
        )
    return text


def check_format_version(
    value: object, expected: int, what: str, path: str | PathLike[str] | None = None
) -> int:
    """``value``, the format version read from a file, if it is exactly ``expected``.

    Strict: a JSON integer only, so neither ``true`` nor ``1.0`` passes for ``1``.

    Raises
    ------
    InputError
        ``unsupported {what} {value!r} (this version reads {expected})``, naming ``path``.

    Examples
    --------
    >>> check_format_version(1, 1, "model format version")
    1
    >>> check_format_version(True, 1, "model format version", "model.json")
    Traceback (most recent call last):
    ...
    subsymbolic.errors.InputError: model.json: unsupported model format version True (this \
version reads 1)
    """
    if type(value) is not int or value != expected:
        raise InputError(f"unsupported {what} {value!r} (this version reads {expected})", path)
    return value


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


#: What an ``errno`` means, in the words of the one-line message.
_ERRNO_WORDS: Final = {
    errno.EROFS: "read-only file system",
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.ENOSPC: "no space left on the device",
    errno.EDQUOT: "disk quota exceeded",
    errno.EFBIG: "file too large for the file system",
    errno.EISDIR: "is a directory",
    errno.ENOTDIR: "a part of the path is not a directory",
    errno.EEXIST: "a file of that name is in the way",
    errno.ENOENT: "no such file or directory",
    errno.ENAMETOOLONG: "file name too long",
    errno.ELOOP: "too many levels of symbolic links",
    errno.EXDEV: "crosses file systems",
    errno.EBUSY: "device or resource busy",
    errno.EIO: "input/output error",
    errno.EMLINK: "too many links",
    errno.ENOTEMPTY: "directory not empty",
    errno.ETXTBSY: "text file busy",
    errno.EMFILE: "too many open files",
    errno.ENFILE: "too many open files in the system",
}


def os_error_message(error: OSError) -> str:
    """The words for ``error``: ``"read-only file system"``, ``"no space left on the device"`` ...

    Examples
    --------
    >>> os_error_message(OSError(errno.ENOSPC, "No space left on device"))
    'no space left on the device'
    >>> os_error_message(IsADirectoryError(errno.EISDIR, "Is a directory"))
    'is a directory'
    """
    if error.errno in _ERRNO_WORDS:
        return _ERRNO_WORDS[error.errno]
    return (error.strerror or str(error) or type(error).__name__).lower()


def _user_path(name: object) -> str | None:
    """The path a user named, for a temporary sibling ``.NAME.xxxx.tmp`` the writer used."""
    if name is None:
        return None
    p = Path(os.fsdecode(name)) if isinstance(name, str | bytes | os.PathLike) else None
    if p is None:
        return str(name)
    base = p.name
    if base.startswith(".") and base.endswith(".tmp") and base.count(".") >= 3:
        return str(p.with_name(base[1:].rsplit(".", 2)[0]))
    return str(p)


def write_error(
    error: OSError, path: str | os.PathLike[str] | None = None, action: str = "cannot write"
) -> InputError:
    """The one-line :class:`InputError` for ``error``, naming ``path`` (else the error's file).

    Examples
    --------
    >>> str(write_error(OSError(errno.EROFS, "Read-only file system"), "out/x.json"))
    'out/x.json: cannot write (read-only file system)'
    """
    where = str(path) if path is not None else _user_path(error.filename)
    return InputError(f"{action} ({os_error_message(error)})", where)
