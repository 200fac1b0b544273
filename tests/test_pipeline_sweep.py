"""The run directory's Fig. 6 sweep: the model's networks reused, an interrupted sweep resumed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from subsymbolic.config import Config
from subsymbolic.pipeline import RunDirectory

SIZES = (6, 10, 14)  # tiny_setup's networks have 10 (forward, backward) and 8 (turns) units


def _run_dir(path: Path, config: Config) -> RunDirectory:
    rd = RunDirectory(path, config)
    rd.train()
    return rd


@pytest.fixture(scope="module")
def whole(tmp_path_factory: pytest.TempPathFactory, tiny_config: Config) -> bytes:
    rd = _run_dir(tmp_path_factory.mktemp("whole") / "run", tiny_config)
    rd.sweep(SIZES)
    assert not rd.sweep_partial_path.exists()  # removed once the table is written
    return rd.sweep_path.read_bytes()


def test_a_killed_sweep_keeps_its_networks_and_resumes_to_the_same_table(
    tmp_path: Path, tiny_config: Config, whole: bytes, monkeypatch: pytest.MonkeyPatch
) -> None:
    rd = _run_dir(tmp_path / "run", tiny_config)
    original = RunDirectory.write_sweep_partial
    calls = [0]

    def killed_after_three(self: RunDirectory, identity: object, rows: object) -> None:
        original(self, identity, rows)  # type: ignore[arg-type]
        calls[0] += 1
        if calls[0] == 3:
            raise KeyboardInterrupt

    monkeypatch.setattr(RunDirectory, "write_sweep_partial", killed_after_three)
    with pytest.raises(KeyboardInterrupt):
        rd.sweep(SIZES)
    monkeypatch.undo()
    assert not rd.sweep_path.exists()
    saved = json.loads(rd.sweep_partial_path.read_text())
    assert len(saved["rows"]) == 3
    trained: list[int] = []
    monkeypatch.setattr(
        RunDirectory, "write_sweep_partial",
        lambda self, identity, rows: (trained.append(len(rows)), original(self, identity, rows)),
    )
    rd.sweep(SIZES)
    assert rd.sweep_path.read_bytes() == whole
    assert not rd.sweep_partial_path.exists()
    # 12 cells, 2 of them (the configured 10 units of forward and backward) are the model's own:
    # 10 trained in all, 3 before the kill, so 7 after it
    assert trained == list(range(4, 11))


@pytest.mark.parametrize("damage", ["other-seed", "not-json", "directory"])
def test_a_partial_record_of_another_sweep_or_damaged_is_not_used(
    tmp_path: Path, tiny_config: Config, whole: bytes, damage: str
) -> None:
    rd = _run_dir(tmp_path / "run", tiny_config)
    identity = rd.sweep_identity(tiny_config, SIZES)
    if damage == "other-seed":
        bogus = {"val_rms": 9.0, "train_rms": 9.0, "iterations": 5, "best_iteration": 1}
        rd.write_sweep_partial({**identity, "seed": 1}, [{"action": 0, "n_hidden": 6, **bogus}])
    elif damage == "not-json":
        rd.sweep_partial_path.write_bytes(b"\x00{not json")
    else:
        rd.sweep_partial_path.mkdir()
    if damage != "directory":
        assert rd.read_sweep_partial(identity) == {}
        rd.sweep(SIZES)
        assert rd.sweep_path.read_bytes() == whole
        assert not rd.sweep_partial_path.exists()
    else:
        assert rd.read_sweep_partial(identity) == {}
