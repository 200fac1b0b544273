"""Every command that writes, onto every file-system fault: one line, exit 2, nothing damaged.

For each command that writes (``explore``, ``import-log``, ``train``, ``plan --json``, ``plan
--plot``, ``map show``, ``arena show``, ``rbf sweep``, ``rbf curves``, ``export`` to CSV and to
Parquet, ``report``, ``experiment``, ``reproduce``) and each fault -- a read-only file system, a
full one, an existing directory in the output's place, an output path under a regular file --
the command must end with exit code 2 and one line on stderr naming a path, print no traceback,
leave no temporary file behind, and leave every byte that was there before as it was (each
output's previous version is put in place first).

Read-only and full file systems are injected (:func:`fs_faults.inject`: the tests run as root,
which writes through ``chmod``), and, where the machine allows mounting, also made real with a
small ``tmpfs`` remounted read-only or filled to the last byte.
"""

from __future__ import annotations

import hashlib
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest
from fs_faults import fill, inject, remount_readonly, tmpfs
from fuzz_helpers import copy_tree, record
from typer.testing import CliRunner

from subsymbolic.cli import app
from subsymbolic.config import Config
from subsymbolic.experiment.store import ResultsStore
from subsymbolic.report.saver import save_figure
from subsymbolic.world import load_arena
from subsymbolic.world.drawing import arena_figure

runner = CliRunner()

START, GOAL = "3.0,1.0,90", "3.8,1.5,0"
#: Entries of a run directory that exist once any experiment or report looked at it (not data):
#: the lock guard, and SQLite's side files of a WAL database, which SQLite (C code, which the
#: injected faults do not reach) makes even for a reader; on a real read-only file system it
#: cannot (see test_command_on_real_tmpfs).
_NOT_DATA = {".experiment.lock.guard", "results.sqlite-wal", "results.sqlite-shm"}


@dataclass(frozen=True)
class Inputs:
    """Read-only inputs (outside the faulty folder) and previous versions of each output."""

    dataset: Path
    log: Path
    model: Path
    store_dir: Path
    run: Path
    config: Path
    prev_json: Path
    prev_png: Path
    prev_pdf: Path
    prev_csv: Path
    prev_parquet: Path


@pytest.fixture(scope="session")
def inputs(
    tmp_path_factory: pytest.TempPathFactory, targets: dict, tiny_model_dir: Path,
    tiny_config: Config,
) -> Inputs:
    base = tmp_path_factory.mktemp("write_faults")
    dataset = base / "dataset.npz"
    shutil.copyfile(targets["dataset.npz"].path, dataset)
    log = base / "log.csv"
    shutil.copyfile(targets["log.csv"].path, log)
    run = copy_tree(targets["run/config.toml"].path.parent, base / "run")
    store_dir = base / "store"
    store_dir.mkdir()
    shutil.copyfile(targets["run/results.sqlite"].path, store_dir / "results.sqlite")
    fig = arena_figure(load_arena("lab"))
    prev_png, prev_pdf = save_figure(fig, base / "previous.png")
    prev_csv = base / "previous.csv"
    prev_csv.write_text("a,b\n1,2\n", encoding="utf-8")
    with ResultsStore.open_readonly(store_dir / "results.sqlite") as store:
        prev_parquet = store.to_parquet(base / "previous.parquet", Config().experiment)
    prev_json = base / "previous.json"
    prev_json.write_text('{"previous": true}\n', encoding="utf-8")
    return Inputs(
        dataset, log, tiny_model_dir, store_dir, run, run / "config.toml", prev_json, prev_png,
        prev_pdf, prev_csv, prev_parquet,
    )


@dataclass(frozen=True)
class Command:
    """One command that writes: its output's name and kind, its arguments for a target."""

    name: str
    output: str
    kind: str  # dataset | model | json | figure | csv | parquet | run
    argv: Callable[[Inputs, Path], list[str]]


def _tiny(i: Inputs) -> list[str]:
    return ["--config", str(i.config)]


COMMANDS = [
    Command("explore", "data.npz", "dataset",
            lambda i, t: ["explore", "--steps", "5", "--seed", "1", "--out", str(t)]),
    Command("import-log", "data.npz", "dataset",
            lambda i, t: ["import-log", str(i.log), "--out", str(t)]),
    Command("train", "model", "model",
            lambda i, t: ["train", str(i.dataset), "--out", str(t), "--no-rbf", *_tiny(i)]),
    Command("plan --json", "run.json", "json",
            lambda i, t: ["plan", str(i.model), "--start", START, "--goal", GOAL,
                          "--time-limit-s", "15", "--json", str(t)]),
    Command("plan --plot", "run.png", "figure",
            lambda i, t: ["plan", str(i.model), "--start", START, "--goal", GOAL,
                          "--time-limit-s", "15", "--plot", str(t)]),
    Command("map show", "map.png", "figure",
            lambda i, t: ["map", "show", str(i.model), "--out", str(t)]),
    Command("arena show", "arena.png", "figure",
            lambda i, t: ["arena", "show", "lab", "--out", str(t)]),
    Command("rbf sweep", "sweep.png", "figure",
            lambda i, t: ["rbf", "sweep", str(i.model), "--sizes", "3,4", "--out", str(t)]),
    Command("rbf curves", "curves.png", "figure",
            lambda i, t: ["rbf", "curves", str(i.model), "--out", str(t)]),
    Command("export csv", "results.csv", "csv",
            lambda i, t: ["export", str(i.store_dir), "--out", str(t)]),
    Command("export parquet", "results.parquet", "parquet",
            lambda i, t: ["export", str(i.store_dir), "--format", "parquet", "--out", str(t)]),
    Command("report", "run", "run", lambda i, t: ["report", str(t)]),
    Command("experiment", "run", "run",
            lambda i, t: ["experiment", str(t), "--executor", "serial", *_tiny(i)]),
    Command("reproduce", "run", "run",
            lambda i, t: ["reproduce", "--out", str(t), "--no-sweep", "--executor", "serial",
                          *_tiny(i)]),
]
FAULTS = ("readonly", "full", "existing-directory", "under-a-file")


def place_previous(cmd: Command, inputs: Inputs, target: Path) -> None:
    """Put the previous version of ``cmd``'s output at ``target``."""
    if cmd.kind == "dataset":
        shutil.copyfile(inputs.dataset, target)
    elif cmd.kind == "model":
        copy_tree(inputs.model, target)
    elif cmd.kind == "run":
        copy_tree(inputs.run, target)
    elif cmd.kind == "json":
        shutil.copyfile(inputs.prev_json, target)
    elif cmd.kind == "csv":
        shutil.copyfile(inputs.prev_csv, target)
    elif cmd.kind == "parquet":
        shutil.copyfile(inputs.prev_parquet, target)
    else:  # a figure: PNG, PDF and CSV beside
        shutil.copyfile(inputs.prev_png, target.with_suffix(".png"))
        shutil.copyfile(inputs.prev_pdf, target.with_suffix(".pdf"))
        shutil.copyfile(inputs.prev_csv, target.with_suffix(".csv"))


def snapshot(root: Path) -> dict[str, str]:
    """Every entry under ``root``: a file's SHA-256, ``"dir"`` or ``"other"``."""
    out: dict[str, str] = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root).as_posix()
        if p.name in _NOT_DATA:
            continue
        if p.is_symlink() or not (p.is_file() or p.is_dir()):
            out[rel] = "other"
        elif p.is_dir():
            out[rel] = "dir"
        else:
            out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def assert_refused(args: list[str], root: Path, before: dict[str, str], what: str) -> str:
    """Run ``subsymbolic ARGS``: exit 2, one line naming a path under ``root``, root unchanged."""
    result = runner.invoke(app, args)
    text = result.output
    record(f"hostile: write faults ({what.split('/')[1]})", "refused" if result.exit_code == 2
           else "accepted")
    assert result.exit_code == 2, f"{what}: exit {result.exit_code}\n{text}\n{result.exception!r}"
    assert "Traceback" not in text, text
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, f"{what}: {result.stderr}"
    assert lines[0].startswith("error:") and str(root) in lines[0], lines[0]
    after = snapshot(root)
    assert after == before, f"{what}: the folder changed\n{before}\n{after}"
    assert not [p for p in root.rglob("*") if p.name.endswith(".tmp")]
    return lines[0]


@pytest.mark.parametrize("fault", FAULTS)
@pytest.mark.parametrize("cmd", COMMANDS, ids=[c.name for c in COMMANDS])
def test_command_on_fault(
    cmd: Command, fault: str, inputs: Inputs, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    root = tmp_path / "out"
    root.mkdir()
    target = root / cmd.output
    if fault in ("readonly", "full"):
        place_previous(cmd, inputs, target)
    elif fault == "existing-directory":
        target.mkdir()
        (target / "thesis.txt").write_text("four years of work", encoding="utf-8")
        (target / "chapter").mkdir()
        (target / "chapter" / "one.tex").write_text("\\chapter{One}", encoding="utf-8")
    else:
        (root / "notes").write_text("a regular file, not a folder", encoding="utf-8")
        target = root / "notes" / cmd.output
    before = snapshot(root)
    args = cmd.argv(inputs, target)
    if fault in ("readonly", "full"):
        with inject(fault, root, monkeypatch):  # type: ignore[arg-type]
            line = assert_refused(args, root, before, f"{cmd.name}/{fault}")
        words = "read-only file system" if fault == "readonly" else "no space left"
        assert words in line, line
    else:
        line = assert_refused(args, root, before, f"{cmd.name}/{fault}")
        if fault == "under-a-file" and cmd.kind != "run":
            assert "not a directory" in line, line


#: The commands tried on a real tmpfs (one of each kind of output).
REAL = [c for c in COMMANDS if c.name in ("explore", "train", "plan --json", "map show",
                                          "export csv", "experiment")]


@pytest.mark.parametrize("fault", ("readonly", "full"))
@pytest.mark.parametrize("cmd", REAL, ids=[c.name for c in REAL])
def test_command_on_real_tmpfs(cmd: Command, fault: str, inputs: Inputs, tmp_path: Path) -> None:
    with tmpfs(tmp_path / "mnt", size="4m") as root:
        if root is None:
            pytest.skip("this machine does not allow mounting a tmpfs")
        target = root / cmd.output
        place_previous(cmd, inputs, target)
        if fault == "readonly":
            assert remount_readonly(root)
        else:
            fill(root)
        before = snapshot(root)
        line = assert_refused(cmd.argv(inputs, target), root, before, f"{cmd.name}/real-{fault}")
        words = "read-only file system" if fault == "readonly" else "no space left"
        assert words in line, line
