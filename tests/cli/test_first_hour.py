"""The first hour: resumed phases shown as done, tidy run directories, plain CLI output."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from cli_helpers import invoke_bad, invoke_ok, runner
from subsymbolic import _precompile
from subsymbolic.cli import _common, app
from subsymbolic.config import load_config
from subsymbolic.experiment.executors import Execution
from subsymbolic.experiment.store import acquire_lock
from subsymbolic.pipeline import RunDirectory
from tiny_setup import TINY_OVERRIDES


def test_kept_phases_report_themselves_done(tmp_path: Path) -> None:
    config = load_config(overrides=[*TINY_OVERRIDES, "experiment.tasks=1", "experiment.runs=1"])
    rd = RunDirectory(tmp_path / "run", config)
    rd.explore()
    rd.sweep((3,))
    rd.experiment(execution=Execution("serial"))
    seen: dict[str, tuple[int, int]] = {}
    again = RunDirectory(tmp_path / "run", config)
    again.explore(lambda d, t: seen.__setitem__("explore", (d, t)))
    again.sweep((3,), lambda d, t: seen.__setitem__("sweep", (d, t)))
    again.experiment(
        execution=Execution("serial"), progress=lambda d, t: seen.__setitem__("exp", (d, t))
    )
    assert seen["explore"] == (config.exploration.steps, config.exploration.steps)
    assert seen["sweep"] == (4, 4)
    assert seen["exp"] == (3, 3)  # 1 task x 1 run x 3 planners, none left to run


def test_a_finished_run_leaves_no_lock_guard_or_log_files(tmp_path: Path) -> None:
    config = load_config(overrides=[*TINY_OVERRIDES, "experiment.tasks=1", "experiment.runs=1"])
    rd = RunDirectory(tmp_path / "run", config)
    rd.experiment(execution=Execution("serial"))
    left = {p.name for p in rd.path.iterdir()}
    assert "results.sqlite" in left
    assert not left & {".experiment.lock.guard", "experiment.lock", "results.sqlite-wal",
                       "results.sqlite-shm"}
    with acquire_lock(rd.path):  # the guard is made again when needed
        assert (rd.path / "experiment.lock").exists()
    assert not (rd.path / ".experiment.lock.guard").exists()


def test_output_is_not_hard_wrapped_without_a_terminal() -> None:
    assert _common.console.soft_wrap and _common.err_console.soft_wrap
    long = "x" * 300
    code = ("from subsymbolic.cli._common import console; "
            f"console.print('{long} tail')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "COLUMNS": "80"}, check=True).stdout
    assert out == f"{long} tail\n"


def test_help_shows_no_internal_type_names() -> None:
    for args in (["--help"], ["reproduce", "--help"], ["map", "show", "--help"]):
        text = runner.invoke(app, args).output
        assert "<bool>" not in text and "list[" not in text, text
    usage = runner.invoke(app, ["map", "show", "--help"]).output
    assert "MODEL_DIR" in usage and "{model_dir}" not in usage
    assert "KEY=VALUE" in runner.invoke(app, ["reproduce", "--help"]).output


def test_every_command_summary_is_one_unbroken_paragraph() -> None:
    import click
    import typer.main

    def walk(group: click.Group, prefix: str) -> list[tuple[str, click.Command]]:
        found: list[tuple[str, click.Command]] = []
        for name, cmd in group.commands.items():
            found.append((prefix + name, cmd))
            if isinstance(cmd, click.Group):
                found += walk(cmd, f"{prefix}{name} ")
        return found

    commands = walk(typer.main.get_command(app), "")  # type: ignore[arg-type]
    assert len(commands) > 15
    for name, cmd in commands:
        summary = (cmd.help or "").strip().split("\n\n")[0]
        # a line break inside the summary shows as a broken line in the command list
        assert summary and "\n" not in summary, (name, summary)


def test_help_reflows_descriptions_and_shows_no_rst_markup() -> None:
    # the docstrings' own line breaks and ``literals`` must not reach the terminal: each
    # paragraph of a command's description is one line on a terminal wide enough for it
    import click
    import typer.main

    def walk(group: click.Group, prefix: list[str]) -> list[list[str]]:
        found: list[list[str]] = []
        for name, cmd in group.commands.items():
            found.append([*prefix, name])
            if isinstance(cmd, click.Group):
                found += walk(cmd, [*prefix, name])
        return found

    commands = walk(typer.main.get_command(app), [])  # type: ignore[arg-type]
    reflowed = 0
    for args in commands:
        text = runner.invoke(app, [*args, "--help"], env={"COLUMNS": "400"}).output
        assert "``" not in text, (args, text)
        lines = [line.strip() for line in text.splitlines()]
        description = text.split("Usage:", 1)[1].split("╭", 1)[0]
        blocks = re.split(r"\n\s*\n", description.strip())
        paragraphs = [b.split() for b in blocks[2:] if b.strip()]  # after usage and summary
        for words in paragraphs:
            assert " ".join(words) in lines, (args, " ".join(words), text)
            reflowed += len(words) > 20
    assert reflowed >= 5  # long paragraphs were checked, not only one-liners
    show = runner.invoke(app, ["map", "show", "--help"], env={"COLUMNS": "400"}).output
    assert "<stem>_links.png" in show  # not taken for an HTML tag and dropped


def test_set_typo_gets_a_suggestion() -> None:
    invoke_bad(["config", "show", "--set", "experiment.run=10"],
               "did you mean 'experiment.runs'?")


def test_plan_on_a_run_directory_points_at_its_model(tmp_path: Path, tiny_model_dir: Path
                                                     ) -> None:
    run = tmp_path / "paper"
    (run / "model").mkdir(parents=True)
    for f in tiny_model_dir.iterdir():
        (run / "model" / f.name).write_bytes(f.read_bytes())
    invoke_bad(["plan", str(run), "--start", "3.0,1.0,90", "--goal", "3.8,1.5,0"],
               f"its model is {run / 'model'}")


def test_explore_says_which_folders_it_made(tmp_path: Path) -> None:
    out = tmp_path / "new" / "deep" / "d.npz"
    text = invoke_ok(["explore", "--steps", "20", "--seed", "1", "--out", str(out)])
    assert f"created 2 new folders for it: {out.parent}" in " ".join(text.split())
    again = invoke_ok(["explore", "--steps", "20", "--seed", "1", "--out", str(out)])
    assert "created" not in again


def test_precompile_starts_nothing_when_cached_or_turned_off(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(_precompile, "kernels_cached", lambda: True)
    assert _precompile.start() is None
    monkeypatch.setattr(_precompile, "kernels_cached", lambda: False)
    monkeypatch.setenv("SUBSYMBOLIC_PRECOMPILE", "0")
    assert _precompile.start() is None
    monkeypatch.undo()
    assert isinstance(_precompile.kernels_cached(), bool)


def test_precompile_runs_the_training_and_planning_kernels() -> None:
    _precompile.compile_now()  # the kernels are cached by the suite: a load, then tiny runs
    assert _precompile.kernels_cached()


def test_a_ctrl_c_while_the_command_line_loads_says_interrupted_without_a_traceback() -> None:
    # the console script and python -m subsymbolic start in subsymbolic._entry, which imports
    # nothing heavy: a KeyboardInterrupt from loading the CLI ends as one line and exit 130
    from importlib.metadata import entry_points

    scripts = {e.name: e.value for e in entry_points(group="console_scripts")}
    assert scripts["subsymbolic"] == "subsymbolic._entry:main"
    script = (
        "import sys\n"
        "class Interrupting:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'subsymbolic.cli':\n"
        "            raise KeyboardInterrupt\n"
        "sys.meta_path.insert(0, Interrupting())\n"
        "from subsymbolic._entry import main\n"
        "main()\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 130
    assert done.stderr == "interrupted; nothing was written\n"  # the line of a command's Ctrl-C
    assert done.stdout == ""
    entry = subprocess.run([sys.executable, "-c", "import sys, subsymbolic._entry; "
                            "print(sorted(m for m in ('numpy', 'scipy', 'numba', 'typer') "
                            "if m in sys.modules))"], capture_output=True, text=True, timeout=60)
    assert entry.stdout.strip() == "[]"  # only `import subsymbolic` itself comes first


def test_a_ctrl_c_during_the_loading_arrives_once_it_is_loaded() -> None:
    # a real SIGINT sent while the command line loads (SIGINT blocked): delivered at the unblock
    script = (
        "import os, signal, sys\n"
        "class Interrupting:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'subsymbolic.cli':\n"
        "            os.kill(os.getpid(), signal.SIGINT)  # during the import: held\n"
        "            print('sent', flush=True)\n"
        "sys.meta_path.insert(0, Interrupting())\n"
        "from subsymbolic._entry import main\n"
        "main()\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120, preexec_fn=lambda: signal.signal(signal.SIGINT,
                                                                        signal.SIG_DFL))
    assert done.stdout == "sent\n"  # the import went on after the signal
    assert done.returncode == 130, done.stderr
    assert done.stderr == "interrupted; nothing was written\n"


@pytest.mark.parametrize(("code", "reaped"), [(0, True), (None, True), (2, False), (1, False)])
def test_the_fork_server_is_reaped_after_a_command_that_succeeded(
        monkeypatch: pytest.MonkeyPatch, code: int | None, reaped: bool) -> None:
    import subsymbolic.cli
    import subsymbolic.processes
    from subsymbolic import _entry

    calls: list[str] = []

    def command() -> None:
        raise SystemExit(code)

    monkeypatch.setattr(subsymbolic.cli, "main", command)
    monkeypatch.setattr(subsymbolic.processes, "stop_forkserver", lambda: calls.append("stop"))
    previous = signal.getsignal(signal.SIGINT)
    try:
        with pytest.raises(SystemExit) as end:
            _entry.main()
    finally:
        signal.signal(signal.SIGINT, previous)  # main() ignores SIGINT once a command ended
    assert end.value.code == code
    assert calls == (["stop"] if reaped else [])


def test_a_command_using_worker_processes_leaves_no_fork_server_behind() -> None:
    # the fork server is a child of the command: ended and waited for before the exit (at exit,
    # waitpid finds no such child of ours), so its CPU reaches whoever waits for the command
    script = (
        "import atexit, os\n"
        "from multiprocessing import forkserver\n"
        "import subsymbolic.cli\n"
        "from subsymbolic.processes import start_forkserver, worker_context\n"
        "def command():\n"
        "    start_forkserver(worker_context(), ['json'])\n"
        "    pid = forkserver._forkserver._forkserver_pid\n"
        "    def check():\n"
        "        try:\n"
        "            os.waitpid(pid, os.WNOHANG)\n"
        "            print('not reaped', flush=True)\n"
        "        except ChildProcessError:\n"
        "            print('reaped', flush=True)\n"
        "    atexit.register(check)\n"
        "    raise SystemExit(0)\n"
        "subsymbolic.cli.main = command\n"
        "from subsymbolic._entry import main\n"
        "main()\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "reaped\n"
