"""The output policy (``subsymbolic.outputs``) and the errors of the atomic writers."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import numpy as np
import pytest

from subsymbolic.errors import InputError, os_error_message, write_error
from subsymbolic.experiment.store import acquire_lock
from subsymbolic.io import (
    WriteError,
    atomic_directory,
    atomic_write_bytes,
    atomic_write_text,
    save_npz_with_metadata,
    write_group,
)
from subsymbolic.outputs import check_output, check_run_directory, run_directory_in_use


def test_a_new_path_and_missing_folders_are_fine(tmp_path: Path) -> None:
    assert check_output(tmp_path / "a" / "b" / "x.json", "json") == tmp_path / "a" / "b" / "x.json"
    assert check_output(tmp_path / "model", "model").name == "model"


@pytest.mark.parametrize(
    ("kind", "name", "ours", "foreign"),
    [
        ("json", "x.json", b'{"a": 1}', b"an essay, not JSON"),
        ("csv", "x.csv", b"task,planner\n1,rbf\n", b"\x00\x01 binary"),
        ("parquet", "x.parquet", b"PAR1....PAR1", b"PAR1 but cut"),
        ("figure", "x.png", b"\x89PNG\r\n\x1a\n....", b"\xff\xd8\xff JPEG"),
        ("figure", "x.pdf", b"%PDF-1.4 ...", b"<html>"),
    ],
)
def test_files_of_the_same_kind_are_replaced_others_refused(
    tmp_path: Path, kind: str, name: str, ours: bytes, foreign: bytes
) -> None:
    target = tmp_path / name
    target.write_bytes(ours)
    check_output(target, kind)  # type: ignore[arg-type]
    target.write_bytes(foreign)
    with pytest.raises(InputError, match="--force"):
        check_output(target, kind)  # type: ignore[arg-type]
    check_output(target, kind, force=True)  # type: ignore[arg-type]
    target.write_bytes(b"")
    check_output(target, kind)  # type: ignore[arg-type]  # an empty file holds nothing


def test_a_dataset_is_recognised_by_its_metadata_member(tmp_path: Path) -> None:
    data = tmp_path / "d.npz"
    save_npz_with_metadata(data, {"x": np.zeros(3)}, {"format": "x"})
    check_output(data, "dataset")
    plain = tmp_path / "plain.npz"
    np.savez(plain, x=np.zeros(3))
    with pytest.raises(InputError, match="not a dataset"):
        check_output(plain, "dataset")


def test_a_figure_checks_the_files_beside_it(tmp_path: Path) -> None:
    (tmp_path / "f.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    (tmp_path / "f.pdf").write_text("my notes", encoding="utf-8")
    with pytest.raises(InputError, match=r"f\.pdf"):
        check_output(tmp_path / "f.png", "figure", beside=(".png", ".pdf"))


def test_model_directories(tmp_path: Path) -> None:
    model = tmp_path / "model"
    model.mkdir()
    check_output(model, "model")  # empty
    (model / "model.json").write_text('{"format": "subsymbolic-model"}', encoding="utf-8")
    (model / "som.npz").write_bytes(b"")
    check_output(model, "model")
    (model / "model.json").write_text('{"format": "other"}', encoding="utf-8")
    with pytest.raises(InputError, match="not a model directory"):
        check_output(model, "model")
    with pytest.raises(InputError, match="never replaced"):  # not ours: not even with --force
        check_output(model, "model", force=True)
    (model / "model.json").write_text('{"format": "subsymbolic-model"}', encoding="utf-8")
    (model / "som.npz").unlink()
    (model / "som.npz").mkdir()  # a model file that is a directory: never replaced
    with pytest.raises(InputError, match=r"som\.npz \(a directory\)"):
        check_output(model, "model", force=True)
    (model / "som.npz").rmdir()
    (model / "thesis.tex").write_text("x", encoding="utf-8")
    with pytest.raises(InputError, match=r"thesis\.tex"):
        check_output(model, "model", force=True)


def test_never_the_working_directory_a_device_or_a_path_under_a_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    for path in (Path("."), tmp_path, tmp_path.parent):
        with pytest.raises(InputError, match="working directory"):
            check_output(path, "model", force=True)
    with pytest.raises(InputError, match="not a regular file"):
        check_output("/dev/null", "json", force=True)
    (tmp_path / "file").write_text("x", encoding="utf-8")
    with pytest.raises(InputError, match="not a directory"):
        check_output(tmp_path / "file" / "deeper" / "x.json", "json")


def test_paths_inside_a_run_directory_in_use(tmp_path: Path) -> None:
    run = tmp_path / "run"
    with acquire_lock(run):
        assert run_directory_in_use(run / "model" / "som.npz") == run.absolute()
        with pytest.raises(InputError, match="running experiment"):
            check_output(run / "model", "model", force=True)
        check_output(run / "results.csv", "csv", busy_ok=True)
    assert run_directory_in_use(run / "model") is None
    check_output(run / "model", "model")


def test_run_directories(tmp_path: Path) -> None:
    check_run_directory(tmp_path / "new")
    (tmp_path / "empty").mkdir()
    check_run_directory(tmp_path / "empty")
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "config.toml").write_text("", encoding="utf-8")
    check_run_directory(tmp_path / "run")
    (tmp_path / "home").mkdir()
    (tmp_path / "home" / "thesis.tex").write_text("x", encoding="utf-8")
    with pytest.raises(InputError, match="not a run directory"):
        check_run_directory(tmp_path / "home")


def test_os_errors_in_words() -> None:
    assert os_error_message(OSError(errno.EROFS, "x")) == "read-only file system"
    assert os_error_message(OSError(errno.ENOSPC, "x")) == "no space left on the device"
    assert os_error_message(OSError(errno.ENOTDIR, "x")) == "a part of the path is not a directory"
    err = OSError(errno.EACCES, "Permission denied", "/x/.out.json.k2j3.tmp")
    assert str(write_error(err)) == "/x/out.json: cannot write (permission denied)"


def test_atomic_writes_raise_write_errors_naming_the_target(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "x.txt"
    target.write_text("old", encoding="utf-8")

    def full(fd: int) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(WriteError) as info:
        atomic_write_text(target, "new")
    assert str(info.value) == f"{target}: cannot write (no space left on the device)"
    with pytest.raises(WriteError):
        with atomic_directory(tmp_path / "d") as tmp:
            atomic_write_bytes(tmp / "a", b"a")
    monkeypatch.undo()
    assert target.read_text(encoding="utf-8") == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.txt"]
    (tmp_path / "f").write_text("", encoding="utf-8")
    with pytest.raises(WriteError, match="not a directory"):
        atomic_write_text(tmp_path / "f" / "y.txt", "y")


def test_a_write_group_replaces_all_or_nothing(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    a.write_text("old a", encoding="utf-8")
    with pytest.raises(RuntimeError):
        with write_group():
            atomic_write_text(a, "new a")
            assert a.read_text(encoding="utf-8") == "old a"  # not renamed yet
            raise RuntimeError("the second file failed")
    assert a.read_text(encoding="utf-8") == "old a" and not b.exists()
    with write_group():
        atomic_write_text(a, "new a")
        atomic_write_text(b, "new b")
    assert (a.read_text(encoding="utf-8"), b.read_text(encoding="utf-8")) == ("new a", "new b")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b"]
