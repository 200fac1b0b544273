"""Issue 24, cause 1: nothing of the user's is lost inside an output directory, with or without
``--force``.

A model directory is replaced only when it is one this program wrote and holds nothing else:
a ``som.npz`` that is a directory holding a user's file, a directory holding only a user's own
``model.json`` or ``dataset.npz``, a ``som.npz`` that is a symbolic link to a user's file -- each
is refused (exit 2, one line) and left as it was. The same holds where a command writes a model
inside its own output directory (a run directory's ``model/``).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from fuzz_helpers import copy_tree, run_cli
from tally import count

from subsymbolic.config import Config, config_to_toml
from subsymbolic.exploration import explore_arena
from subsymbolic.pipeline import RunDirectory

CAUSE = "1 user files safe inside directories"
MINE = b"my thesis, chapter 3"


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory, tiny_config: Config) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("issue24_out")
    dataset = root / "d.npz"
    explore_arena("lab", 80, seed=4).save(dataset)
    config = root / "tiny.toml"
    config.write_text(config_to_toml(tiny_config), encoding="utf-8")
    return dataset, config


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and not p.is_symlink()}


def _prepare(out: Path, case: str, tiny_model_dir: Path, outside: Path) -> None:
    if case == "som.npz a directory holding a user's file":
        copy_tree(tiny_model_dir, out)
        (out / "som.npz").unlink()
        (out / "som.npz").mkdir()
        (out / "som.npz" / "notes.txt").write_bytes(MINE)
    elif case == "only a user's model.json":
        out.mkdir()
        (out / "model.json").write_bytes(b'{"my": "own settings"}')
    elif case == "only a user's dataset.npz":
        out.mkdir()
        explore_arena("lab", 20, seed=9).save(out / "dataset.npz")
    elif case == "som.npz a link to a user's file":
        copy_tree(tiny_model_dir, out)
        (out / "som.npz").unlink()
        outside.write_bytes(MINE)
        (out / "som.npz").symlink_to(outside)
    else:
        raise AssertionError(case)


CASES = [
    "som.npz a directory holding a user's file", "only a user's model.json",
    "only a user's dataset.npz", "som.npz a link to a user's file",
]


@pytest.mark.parametrize("force", [False, True], ids=["plain", "force"])
@pytest.mark.parametrize("case", CASES)
def test_train_never_replaces_a_directory_holding_a_users_files(
    tmp_path: Path, inputs: tuple[Path, Path], tiny_model_dir: Path, case: str, force: bool
) -> None:
    dataset, config = inputs
    out, outside = tmp_path / "model", tmp_path / "thesis.txt"
    _prepare(out, case, tiny_model_dir, outside)
    before, link_before = _files(out), outside.read_bytes() if outside.exists() else None
    argv = ["train", str(dataset), "--out", str(out), "--config", str(config)]
    code, stdout, err = run_cli(argv + (["--force"] if force else []))
    assert code == 2, (code, stdout, err)
    assert "\n" not in err.strip() and "Traceback" not in err, err
    assert _files(out) == before  # nothing of the user's deleted or replaced
    if link_before is not None:
        assert outside.read_bytes() == link_before and (out / "som.npz").is_symlink()
    count(CAUSE)


def test_a_run_directorys_model_folder_holding_a_users_file_is_kept(
    tmp_path: Path, tiny_config: Config
) -> None:
    run = tmp_path / "run"
    rd = RunDirectory(run, tiny_config)
    rd.explore()
    (run / "model").mkdir()
    (run / "model" / "notes.txt").write_bytes(MINE)
    config = tmp_path / "tiny.toml"
    config.write_text(config_to_toml(tiny_config), encoding="utf-8")
    code, out, err = run_cli(["experiment", str(run), "--config", str(config),
                              "--executor", "serial"])
    assert code == 2, (code, out, err)
    assert "model" in err and "Traceback" not in err
    assert (run / "model" / "notes.txt").read_bytes() == MINE
    shutil.rmtree(run / "model")
    count(CAUSE)
