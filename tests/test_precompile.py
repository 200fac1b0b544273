"""The kernel-compiling helper process: its stages, its waits, and where the pipeline waits."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from subsymbolic import _precompile
from subsymbolic.config import Config
from subsymbolic.pipeline import RunDirectory


def _helper(code: str) -> _precompile.Precompiler:
    """A Precompiler around a stand-in helper running ``code``."""
    process = subprocess.Popen(
        [sys.executable, "-c", code], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE
    )
    return _precompile.Precompiler(process)


def test_wait_returns_at_each_announced_stage() -> None:
    helper = _helper(
        "import time\nprint('rbf', flush=True)\ntime.sleep(0.5)\nprint('done', flush=True)\n"
    )
    assert helper.wait(_precompile.RBF_STAGE, timeout_s=60)
    assert helper.wait(timeout_s=60)
    helper.process.wait(timeout=60)
    assert helper.process.returncode == 0


def test_wait_ends_when_the_helper_fails_or_is_late() -> None:
    failed = _helper("import sys; sys.exit(3)")
    assert not failed.wait(_precompile.RBF_STAGE, timeout_s=60)  # ended without the stage
    assert not failed.wait(timeout_s=60)
    late = _helper("import time; time.sleep(60)")
    t0 = time.monotonic()
    assert not late.wait(_precompile.RBF_STAGE, timeout_s=0.2)
    assert not late.wait(timeout_s=0.2)  # waiting for the end of a late helper stops it
    assert late.process.wait(timeout=30) != 0
    assert time.monotonic() - t0 < 30


def test_compile_now_announces_its_stages_in_order() -> None:
    told: list[str] = []
    _precompile.compile_now(told.append)  # the suite has compiled the kernels: loads, tiny runs
    assert told == [_precompile.MAP_STAGE, _precompile.RBF_STAGE, _precompile.DONE_STAGE]
    assert _precompile.kernels_cached()


def test_the_helper_announces_its_stages_on_stdout() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "subsymbolic._precompile"],
        capture_output=True,
        text=True,
        timeout=600,
        check=True,
    )
    stages = [_precompile.MAP_STAGE, _precompile.RBF_STAGE, _precompile.DONE_STAGE]
    assert out.stdout.split() == stages


class _Recorder:
    """Stands in for a Precompiler: records the waits and what had happened before each."""

    def __init__(self, rd: RunDirectory) -> None:
        self.rd = rd
        self.waits: list[tuple[str | None, bool, bool]] = []

    def wait(self, stage: str | None = None, timeout_s: float = 0.0) -> bool:
        self.waits.append((stage, self.rd.tasks_path.exists(), self.rd.model_dir.exists()))
        return True


def test_training_waits_for_the_map_and_rbf_stages_and_the_tasks_for_the_end(
    tmp_path: Path, tiny_config: Config, monkeypatch: pytest.MonkeyPatch
) -> None:
    rd = RunDirectory(tmp_path / "run", tiny_config)
    recorder = _Recorder(rd)
    monkeypatch.setattr(_precompile, "start", lambda: recorder)
    rd.explore()
    told: list[str] = []
    rd.train(told.append)
    # as the map's and as the RBF networks' training start, before the model is saved
    assert recorder.waits == [
        (_precompile.MAP_STAGE, False, False),
        (_precompile.RBF_STAGE, False, False),
    ]
    assert told == [_precompile.MAP_STAGE, _precompile.RBF_STAGE]
    rd.tasks()
    assert recorder.waits[2:] == [(None, False, True)]  # before the tasks are drawn
    rd.tasks()
    assert len(recorder.waits) == 3  # finished: not waited for again


def test_the_pipeline_makes_the_same_files_with_or_without_the_helper(
    tmp_path: Path, tiny_config: Config, monkeypatch: pytest.MonkeyPatch
) -> None:
    made: dict[str, dict[str, bytes]] = {}
    for name, helper in (("with", True), ("without", False)):
        monkeypatch.setattr(_precompile, "kernels_cached", lambda h=helper: not h)
        rd = RunDirectory(tmp_path / name, tiny_config)
        rd.explore()
        started: Any = rd._precompiler
        assert (started is not None) == helper
        rd.train()
        rd.tasks()
        files = [rd.dataset_path, rd.tasks_path, *sorted(rd.model_dir.glob("*.npz"))]
        made[name] = {f.name: f.read_bytes() for f in files}
    assert made["with"] == made["without"]
