"""Issue 24, causes 5 and 11: ``--scheduler`` and Ctrl-C.

* 5: a ``--scheduler`` that is not a Dask address is refused in one line before any work or
  connection (``study``, ``hypothesis``, ``experiment``), not after a 20-second hang and a
  ``Client.__del__`` traceback;
* 11: Ctrl-C gives the one line that says how to go on and exit 130 -- ``study`` interrupted
  after its first cells says ``run again to resume`` (not "nothing was written"), leaves no lock
  or guard, and resumes; a Ctrl-C in the first tenths of a second of a command (while the
  program loads) is that line too, never a traceback; under Dask (``--scheduler local``) as well.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fault_helpers import run_count
from fuzz_helpers import run_cli
from tally import count
from test_interrupts import check_interrupted, interrupt

from subsymbolic.config import Config, config_to_toml

INTERRUPTED = "interrupted; run again to resume"


@pytest.fixture(scope="module")
def tiny_toml(tmp_path_factory: pytest.TempPathFactory, tiny_config: Config) -> Path:
    path = tmp_path_factory.mktemp("issue24_runs") / "tiny.toml"
    path.write_text(config_to_toml(tiny_config), encoding="utf-8")
    return path


def _as_from_a_terminal() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(argv: list[str], **kw: object) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "COLUMNS": "120"}
    return subprocess.Popen(  # type: ignore[call-overload]
        argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True, env=env,
        preexec_fn=_as_from_a_terminal, **kw,
    )


# -- 5. the scheduler's address before any connection ------------------------------------------


@pytest.mark.parametrize("address", ["bogus://x", "tcp://", "tcp://host:99999", "host"])
@pytest.mark.parametrize("command", ["study", "hypothesis", "experiment"])
def test_a_bad_scheduler_is_refused_before_any_work(
    tmp_path: Path, tiny_toml: Path, command: str, address: str
) -> None:
    out = tmp_path / "out"
    argv = [command, str(out), "--config", str(tiny_toml), "--scheduler", address]
    if command == "study":
        argv += ["--vary", "som.rows=4,5"]
    t0 = time.perf_counter()
    code, stdout, err = run_cli(argv)
    assert code == 2, (code, stdout, err)
    line = err.strip()
    assert "\n" not in line and "--scheduler" in line and "Traceback" not in line, line
    assert time.perf_counter() - t0 < 10
    assert not out.exists() or not any(out.rglob("*.sqlite"))
    count("5 --scheduler checked first")


# -- 11. interrupts ---------------------------------------------------------------------------


def _locks(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*")
                  if p.name in ("experiment.lock", ".experiment.lock.guard"))


def test_study_interrupted_says_how_to_resume_and_leaves_no_lock(
    tmp_path: Path, tiny_toml: Path
) -> None:
    study = tmp_path / "study"
    argv = [sys.executable, "-m", "subsymbolic", "study", str(study), "--config",
            str(tiny_toml), "--vary", "som.rows=4,5,6", "--seeds", "1", "--executor", "serial"]
    proc = _start(argv)

    def first_cell_done() -> bool:
        return any(run_count(p) > 0 for p in study.rglob("results.sqlite"))

    code, stderr, seen = interrupt(proc, 0.0, first_cell_done)
    assert check_interrupted(code, stderr, seen), "the study finished before the Ctrl-C"
    assert stderr.strip() == INTERRUPTED
    assert (study / "study.json").is_file()  # kept: the line says to run again, not "nothing"
    assert _locks(study) == []
    count("11 interrupts: truthful line, nothing left")


def _early_sigint(delay_s: float) -> tuple[int, str]:
    """``config show`` started the way the console script starts it, SIGINT ``delay_s`` after
    the interpreter is up (its own start-up, before any of our code, is not ours to handle)."""
    code = ("import sys; sys.stdout.write('up\\n'); sys.stdout.flush(); "
            "sys.argv = ['subsymbolic', 'config', 'show']; "
            "from subsymbolic._entry import main; main()")
    proc = _start([sys.executable, "-c", code])
    assert proc.stdout is not None
    proc.stdout.readline()
    time.sleep(delay_s)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    return proc.returncode, err.decode("utf-8", "replace")


@pytest.mark.parametrize("delay_s", [0.02, 0.05, 0.08, 0.12, 0.2, 0.3])
def test_ctrl_c_while_the_program_loads_is_one_line(delay_s: float) -> None:
    code, err = _early_sigint(delay_s)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    if code != 0:  # else it had finished
        assert code == 130 and len(err.strip().splitlines()) == 1, (code, err)
    count("11 interrupts: truthful line, nothing left")


def test_ctrl_c_after_the_command_finished_leaves_its_exit_code() -> None:
    """A Ctrl-C while the interpreter exits, the command's output all written: exit code 0,
    nothing on stderr (not an end by SIGINT, with no line, that the timed cases above hit
    when the machine is slow)."""
    code = ("import atexit, os, signal, sys; "
            "atexit.register(lambda: os.kill(os.getpid(), signal.SIGINT)); "
            "sys.argv = ['subsymbolic', 'config', 'show']; "
            "from subsymbolic._entry import main; main()")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=60)
    assert proc.returncode == 0, (proc.returncode, proc.stderr)
    assert proc.stderr == b""
    assert b"[som]" in proc.stdout


def test_the_line_before_a_command_is_the_commands_line() -> None:
    from subsymbolic._entry import INTERRUPTED as before_loading
    from subsymbolic.cli._common import INTERRUPTED as of_a_command

    assert before_loading == of_a_command


@pytest.mark.slow
def test_ctrl_c_under_dask_local(tmp_path: Path, tiny_toml: Path) -> None:
    pytest.importorskip("distributed")
    run = tmp_path / "run"
    argv = [sys.executable, "-m", "subsymbolic", "experiment", str(run), "--config",
            str(tiny_toml), "--scheduler", "local", "--workers", "2"]
    proc = _start(argv)
    store = run / "results.sqlite"
    code, stderr, seen = interrupt(proc, 0.0, lambda: store.exists() and run_count(store) > 0)
    assert check_interrupted(code, stderr, seen), "the experiment finished before the Ctrl-C"
    assert _locks(run) == []
    resumed = subprocess.run(argv, capture_output=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr.decode()
    count("11 interrupts: truthful line, nothing left")
