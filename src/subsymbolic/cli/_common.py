"""Helpers shared by the CLI modules: error handling, consoles, pose parsing."""

from __future__ import annotations

import contextlib
import functools
import re
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TypeVar

import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    SpinnerColumn,
    Task,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

from subsymbolic.errors import InputError, SubsymbolicError

if TYPE_CHECKING:
    from subsymbolic.experiment.executors import Execution

# soft_wrap: a long line stays one line when the output is a file or a pipe (logs, grep)
console = Console(soft_wrap=True)
err_console = Console(stderr=True, soft_wrap=True)

F = TypeVar("F", bound=Callable[..., Any])

#: ``--config FILE``: a user's TOML on top of the paper's defaults.
ConfigOpt = Annotated[
    Path | None,
    typer.Option("--config", "-c", help="A TOML configuration (defaults: the paper's)."),
]
#: ``--set section.key=value``, repeatable: overrides applied last.
SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", metavar="KEY=VALUE",
                 help="Override a configuration value: section.key=value (repeatable)."),
]


def _plain_help() -> None:
    """Show ``--help`` in click's plain style: no type beside a flag (Typer prints ``<bool>``
    beside ``--help``), ``<str>...`` for a repeatable option (not ``<list[str]>``), and an
    argument as ``MODEL_DIR`` / ``[FILE]`` in the usage line (not ``{model_dir}``).

    Typer's help renderer is patched in place, once; a Typer without these hooks is left as it is.
    """
    from typer import core

    option = getattr(core, "TyperOption", None)
    shown = getattr(option, "display_type_rich", None)
    if option is not None and callable(shown) and not getattr(shown, "_plain", False):

        def display_type_rich(self: Any, ctx: Any) -> str | None:
            if getattr(self, "is_flag", False) or getattr(self, "count", False):
                return None
            text = shown(self, ctx)
            match = re.fullmatch(r"<list\[(.+)\]>", text or "")
            return f"<{match.group(1)}>..." if match else text

        display_type_rich._plain = True  # type: ignore[attr-defined]
        option.display_type_rich = display_type_rich
    argument = getattr(core, "TyperArgument", None)
    if argument is not None and hasattr(argument, "_usage_display_name"):

        def usage_name(self: Any) -> str:
            name = str(self.metavar or (self.name or "arg").upper())
            name = name if self.required else f"[{name}]"
            return name + ("..." if self.nargs != 1 else "")

        argument._usage_display_name = usage_name
    if argument is not None and hasattr(argument, "_rich_display_name"):

        def rich_name(self: Any) -> str:
            name = str(self.metavar or (self.name or "arg").upper())
            return name + ("..." if self.metavar is None and self.nargs != 1 else "")

        argument._rich_display_name = rich_name


_plain_help()


#: Characters that would break the one-line error or act on the terminal (all but tab).
_CONTROL = re.compile("[\x00-\x08\x0a-\x1f\x7f-\x9f\u2028\u2029]")


def print_error(error: BaseException) -> None:
    """Print one clear line for the user, no traceback.

    The message is printed literally: brackets in it (a file name ``[/x].toml``) are not read as
    markup, and line breaks and other control characters in it (a TOML key ``"a\\nb"``, an
    escape sequence in a file name) are shown escaped, as ``\\n`` or ``\\x1b``.
    """
    message = printable(error)
    line = Text.assemble(("error:", "bold red"), " ", message)
    err_console.print(line, highlight=False, soft_wrap=True)


#: ``--force``: replace an existing output of another kind (see :mod:`subsymbolic.outputs`).
ForceOpt = Annotated[
    bool,
    typer.Option(
        "--force",
        help="Replace an existing output even if it is not one this program wrote (never a "
        "directory holding other files, a device or the working directory).",
    ),
]
#: ``--out`` of the commands that draw one figure (written as a group: PNG, PDF and CSV).
FigureOutOpt = Annotated[
    Path, typer.Option("--out", "-o", help="Figure (PNG; PDF and CSV beside).")
]
#: ``--out`` of the commands that write a dataset.
DatasetOutOpt = Annotated[
    Path, typer.Option("--out", "-o", help="Dataset file to write (.npz).")
]

#: The one line printed when Ctrl-C stops a resumable command.
INTERRUPTED_RESUME = "interrupted; run again to resume"
#: The one line printed when Ctrl-C stops any other command.
INTERRUPTED = "interrupted; nothing was written"
#: Exit code after Ctrl-C (128 + SIGINT), as shells report it.
EXIT_INTERRUPTED = 130


def handle_input_errors(fn: F, interrupted: str = INTERRUPTED) -> F:
    """Decorate a command so that its failures end it with one line and no traceback.

    :class:`InputError` and any ``OSError`` (read-only file system, disk full, a path in the way:
    :func:`subsymbolic.errors.write_error` words it, naming the path) give exit code 2; another
    :class:`SubsymbolicError` exit code 1; Ctrl-C prints ``interrupted`` and gives exit code 130.
    """

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from subsymbolic.errors import write_error

        with _watch_interrupts() as interrupts, warnings.catch_warnings():
            warnings.showwarning = show_warning
            try:
                result = fn(*args, **kwargs)
            except KeyboardInterrupt:
                _stop(interrupted)
            except typer.Exit:
                raise
            except BaseException as e:
                if interrupts:  # the failure followed a Ctrl-C that a library swallowed
                    _stop(interrupted)
                if isinstance(e, InputError):
                    print_error(e)
                    raise typer.Exit(2) from None
                if isinstance(e, SubsymbolicError):  # not the user's input (e.g. a run)
                    print_error(e)
                    raise typer.Exit(1) from None
                if isinstance(e, OSError):
                    print_error(write_error(e, action="file-system error"))
                    raise typer.Exit(2) from None
                raise
            if interrupts:  # a Ctrl-C that a library swallowed: stop as if it had not been
                _stop(interrupted)
            return result

    return wrapper  # type: ignore[return-value]


#: ANSI colour sequences some libraries put in their warnings (Gymnasium's are yellow).
_ANSI_SGR = re.compile(r"\x1b\[[0-9;]*m")


def show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    """Show a library's warning as one line ``warning: ...``, its control characters escaped.

    Installed as :func:`warnings.showwarning` while a command runs (:func:`handle_input_errors`):
    a warning's colour codes are dropped, any other control character (an ``ESC``, a line
    break from a mistyped id echoed back) is shown escaped, never sent to the terminal.
    """
    text = _ANSI_SGR.sub("", str(message)).strip()
    err_console.print(f"warning: {printable(text)}", highlight=False, markup=False,
                      soft_wrap=True)


def _stop(message: str) -> None:
    """End the command after Ctrl-C: ``message`` on stderr, exit code 130."""
    err_console.print(message, highlight=False, markup=False, soft_wrap=True)
    raise typer.Exit(EXIT_INTERRUPTED) from None


@contextlib.contextmanager
def _watch_interrupts() -> Iterator[list[int]]:
    """Count the Ctrl-Cs of the block, and keep them from printing tracebacks.

    A Ctrl-C that arrives while Python runs a callback whose exceptions it only reports (an
    ``os.fork`` hook, a finaliser) is printed as "Exception ignored in ..." with a traceback and
    otherwise lost; here it is counted instead (the command then ends as interrupted), and such
    reports of a ``KeyboardInterrupt`` are dropped.
    """
    seen: list[int] = []
    previous = signal.getsignal(signal.SIGINT)
    if (
        threading.current_thread() is not threading.main_thread()
        or previous is not signal.default_int_handler  # ignored, or handled by the caller
    ):
        yield seen
        return

    def on_sigint(signum: int, frame: Any) -> None:
        seen.append(signum)
        raise KeyboardInterrupt

    previous_hook = sys.unraisablehook

    def unraisable(info: Any) -> None:
        if not isinstance(info.exc_value, KeyboardInterrupt):
            previous_hook(info)

    signal.signal(signal.SIGINT, on_sigint)
    sys.unraisablehook = unraisable
    try:
        yield seen
    finally:
        signal.signal(signal.SIGINT, previous)
        sys.unraisablehook = previous_hook


def command(
    app: typer.Typer, name: str | None = None, *, resumable: bool = False, **kwargs: Any
) -> Callable[[F], F]:
    """Register ``fn`` as a command of ``app`` with :func:`handle_input_errors` applied.

    ``resumable`` commands say "interrupted; run again to resume" after Ctrl-C.
    """

    def deco(fn: F) -> F:
        message = INTERRUPTED_RESUME if resumable else INTERRUPTED
        app.command(name, **kwargs)(handle_input_errors(fn, message))
        return fn

    return deco


def printable(text: object) -> str:
    """``text`` with line breaks, escape sequences and other control characters shown escaped.

    For values read from a user's files (dataset metadata, names) before they reach the
    terminal: an ``ESC`` in a file cannot move the cursor or recolour the screen.

    Examples
    --------
    >>> print(printable("lab\x1b[2J"))
    lab\\x1b[2J
    """
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], str(text))


def say(text: object) -> None:
    """Print one line of ordinary output literally (no markup), control characters escaped."""
    console.print(printable(text), highlight=False, markup=False, soft_wrap=True)


def parse_pose(text: str, what: str) -> tuple[float, float, float]:
    """Parse ``x,y,deg`` (metres, metres, degrees) into ``(x, y, heading_rad)``.

    ``what`` names the pose's option (``"goal"`` for ``--goal``): a malformed pose is refused
    naming its own option, whichever other option is also wrong or missing.

    Examples
    --------
    >>> parse_pose("3, 1, 90", "goal")
    (3.0, 1.0, 1.5707963267948966)
    >>> try:
    ...     parse_pose("3,1", "goal")
    ... except InputError as e:
    ...     print(e)
    --goal: goal pose '3,1' must be x,y,deg (metres, metres, degrees)
    """
    import math

    option = f"--{what}"
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 3:
        raise InputError(f"{what} pose {text!r} must be x,y,deg (metres, metres, degrees)",
                         option)
    try:
        x, y, deg = (float(p) for p in parts)
    except ValueError:
        raise InputError(f"{what} pose {text!r} has a part that is not a number", option) from None
    if not all(math.isfinite(v) for v in (x, y, deg)):
        raise InputError(f"{what} pose {text!r} must be finite numbers", option)
    return x, y, math.radians(deg)


def smoke_note(config: Any, command: str) -> str | None:
    """The terminal summary's banner for a run smaller than the paper's, else None: the line a
    ``--quick`` page's banner says (:func:`subsymbolic.report.sections.front.scale_banner`).

    Examples
    --------
    >>> from subsymbolic.config import Config
    >>> smoke_note(Config(), "reproduce") is None
    True
    """
    from subsymbolic.presets import smoke_run_kind

    kind = smoke_run_kind(config)
    if kind == "quick":
        return (f"smoke run ({command} --quick), not a result: it checks that every phase works;"
                f" run 'subsymbolic {command}' without --quick for the experiment")
    if kind == "reduced":
        return ("reduced-scale run: fewer tasks, runs, exploration steps or map units than the "
                "paper's; compare with the paper's values with care")
    return None


def print_smoke_note(config: Any, command: str) -> None:
    """Print :func:`smoke_note`'s line (in bold yellow), if there is one."""
    note = smoke_note(config, command)
    if note is not None:
        console.print(Text(note, style="bold yellow"), highlight=False)


#: Largest root seed accepted on the command line (NumPy seeds are unbounded; 128 bits is plenty).
MAX_SEED = 2**128 - 1


#: ``--seed`` of the commands that take the root seed (checked with :func:`check_seed`).
RootSeedOpt = Annotated[
    int | None, typer.Option(help="Root seed, non-negative (default: the config's).")
]


def check_seed(value: int | None, option: str = "--seed") -> int | None:
    """Refuse a negative or absurdly large seed with one line naming ``option``.

    Examples
    --------
    >>> check_seed(7)
    7
    """
    if value is not None and not 0 <= value <= MAX_SEED:
        raise InputError(f"must be a non-negative integer below 2**128 (got {value})", option)
    return value


#: The largest count any option takes unless it names its own (workers, seeds, episodes, ...):
#: ``--episodes 10**30`` is refused at once instead of running for ever.
MAX_COUNT = 1_000_000


def check_count(
    value: int | None, option: str, maximum: int | None = MAX_COUNT, minimum: int = 1
) -> int | None:
    """Refuse an integer option outside ``minimum..maximum`` with one line naming ``option``.

    Examples
    --------
    >>> check_count(5, "--steps", 10)
    5
    >>> check_count(None, "--workers")  # not given
    """
    if value is not None and value < minimum:
        raise InputError(f"must be at least {minimum} (got {value})", option)
    if value is not None and maximum is not None and value > maximum:
        raise InputError(f"must be at most {maximum} (got {value})", option)
    return value


#: ``--executor``, ``--workers`` and ``--scheduler`` of the commands that run experiments.
ExecutorOpt = Annotated[
    str | None,
    typer.Option(help="serial | processes | dask (default: processes, or dask with --scheduler)."),
]
#: (checked by the command with :func:`check_count`, for a one-line error)
WorkersOpt = Annotated[
    int | None, typer.Option(help="Local worker processes (default: one per free core).")
]
#: The model directory argument of the commands that read one.
ModelDirArg = Annotated[Path, typer.Argument(help="Model directory from `subsymbolic train`.")]
#: The run directory argument of the commands that read an experiment's.
RunDirArg = Annotated[Path, typer.Argument(help="Run directory of an experiment.")]
SchedulerOpt = Annotated[
    str | None,
    typer.Option(help="Dask scheduler address (tcp://host:8786), or 'local' for a LocalCluster."),
]


def execution_options(
    executor: str | None, workers: int | None, scheduler: str | None = None
) -> Execution:
    """The :class:`~subsymbolic.experiment.executors.Execution` of ``--executor``,
    ``--workers`` and ``--scheduler``, built before any work: a bad value is one line and exit
    code 2 at once (``--workers`` also within :func:`check_count`'s bounds).

    Examples
    --------
    >>> execution_options("serial", 2).name
    'serial'
    """
    from subsymbolic.experiment.executors import Execution

    check_count(workers, "--workers")
    return Execution(executor, workers, scheduler)  # type: ignore[arg-type]  # checked there


class _PhaseLines(Progress):
    """Progress for a console that is not a terminal (a file, a pipe): no bars, but one line
    per phase as it finishes, with its count and the time since it was first shown (a phase
    left unfinished gets its line when the block ends).

    Bars drawn into a file show only their last frame, all at the end, with a time-remaining
    column that reads ``0:00:00`` however long the phase took.
    """

    def __init__(self, console: Console) -> None:
        super().__init__(console=console, disable=True)
        self._told: set[TaskID] = set()
        self._began: dict[TaskID, float] = {}  # when each phase was first shown

    def add_task(self, description: str, *args: Any, **kwargs: Any) -> TaskID:
        task_id = super().add_task(description, *args, **kwargs)
        self._note(task_id)
        return task_id

    def update(self, task_id: TaskID, **kwargs: Any) -> None:
        super().update(task_id, **kwargs)
        self._note(task_id)

    def advance(self, task_id: TaskID, advance: float = 1) -> None:
        super().advance(task_id, advance)
        self._note(task_id)

    def _note(self, task_id: TaskID) -> None:
        """Start a phase's clock when it is first shown (a phase's bar is made hidden at the
        start and shown from its first progress); tell of it once it has finished."""
        task = self._tasks.get(task_id)
        if task is None or not task.visible:
            return
        self._began.setdefault(task_id, self.get_time())
        if task.finished and task_id not in self._told:
            self._tell(task, "")

    def _tell(self, task: Task, state: str) -> None:
        from subsymbolic.fmt import duration_s

        self._told.add(task.id)
        seconds = self.get_time() - self._began.get(task.id, self.get_time())
        count = (f"{task.completed:g}/{task.total:g}" if task.total is not None
                 else f"{task.completed:g}")
        self.console.print(f"  [bold]{task.description:<12}[/] {count} {state}in "
                           f"{duration_s(seconds)}", highlight=False)

    def stop(self) -> None:
        for task in list(self._tasks.values()):
            if task.visible and task.id not in self._told:
                self._tell(task, "(unfinished) ")
        super().stop()


@contextlib.contextmanager
def progress_bars() -> Iterator[Progress]:
    """Rich progress bars on the console (one per phase: :func:`progress_bar`).

    On a terminal the bars are live; piped to a file, each phase prints one line as it
    finishes instead, ending with its elapsed time (:class:`_PhaseLines`).
    """
    if not console.is_terminal:
        with _PhaseLines(console) as lines:
            yield lines
        return
    with Progress(
        SpinnerColumn(),
        TextColumn("[bold]{task.description:<12}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("[dim]eta"),
        TimeRemainingColumn(),
        console=console,
        transient=False,
    ) as progress:
        yield progress


def progress_bar(
    progress: Progress, name: str, total: int | None = None
) -> Callable[[int, int], None]:
    """A new bar ``name`` on ``progress``, as a ``callback(done, total)``."""
    task = progress.add_task(name, total=total)

    def update(done: int, total_now: int) -> None:
        progress.update(task, completed=done, total=total_now)

    return update
