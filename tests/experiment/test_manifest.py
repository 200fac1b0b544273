"""The run directory's manifest: a file written but not yet recorded when its phase was killed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from subsymbolic.errors import InputError
from subsymbolic.experiment.layout import DATASET_FILE, TASKS_FILE, TIMINGS_FILE
from subsymbolic.experiment.manifest import RunManifest


def test_a_file_announced_then_written_is_accepted_until_recorded(tmp_path: Path) -> None:
    m = RunManifest(tmp_path)
    (tmp_path / TASKS_FILE).write_text("[]")
    m.record(TASKS_FILE)
    m.begin(TIMINGS_FILE, TASKS_FILE)
    # killed here: the phase wrote its files (atomically) but never recorded them
    (tmp_path / TIMINGS_FILE).write_text("{}")
    (tmp_path / TASKS_FILE).write_text("[1]")
    m.verify(TIMINGS_FILE)  # not in the manifest yet, but announced: the phase's own
    m.verify(TASKS_FILE)  # other contents than recorded, but announced
    assert m.writing() == {TIMINGS_FILE, TASKS_FILE}
    m.record(TIMINGS_FILE)
    assert m.writing() == {TASKS_FILE}
    m.record(TASKS_FILE)
    assert m.writing() == frozenset()
    assert "writing" not in json.loads(m.path.read_text())  # nothing pending: as before
    (tmp_path / TASKS_FILE).write_text("[2]")
    with pytest.raises(InputError, match="changed after"):
        m.verify(TASKS_FILE)  # recorded, not announced again: an edit is refused as ever


def test_a_file_never_announced_is_refused(tmp_path: Path) -> None:
    m = RunManifest(tmp_path)
    m.begin(TIMINGS_FILE)
    (tmp_path / DATASET_FILE).write_bytes(b"not ours")
    with pytest.raises(InputError, match="not in this run directory's manifest"):
        m.verify(DATASET_FILE)


def test_a_malformed_writing_list_is_refused(tmp_path: Path) -> None:
    m = RunManifest(tmp_path)
    m.begin(TIMINGS_FILE)
    data = json.loads(m.path.read_text())
    data["writing"] = ["../elsewhere"]
    m.path.write_text(json.dumps(data))
    with pytest.raises(InputError, match="not a run-directory manifest"):
        m.writing()
    with pytest.raises(ValueError, match="not a file the manifest records"):
        m.begin("secrets.txt")
