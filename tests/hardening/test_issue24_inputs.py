"""Issue 24, causes 6-9: inputs checked before they cost anything, and values what they claim.

* 6: ``study`` with 20 ``--vary`` factors is refused from the grid's size, before 2^20
  conditions are built;
* 7: whole numbers of thousands of digits (a CSV header ``ir999...``, a ``--vary`` value, a
  ``--set`` value) are refused in one line before ``int()`` sees them;
* 8: an arena's ``colour`` and ``ir_reflectance`` are numbers (no booleans, no strings), as
  coordinates are; ``train`` refuses readings its model's readers would refuse;
* 9: a hand-edited ``study.json`` (an override nested 500 deep, version 99, bad seeds, 20,000
  seeds, no conditions) is refused in one line naming the file.
"""

from __future__ import annotations

import copy
import json
import time
from pathlib import Path

import numpy as np
import pytest
from fuzz_helpers import run_cli
from tally import count

from subsymbolic.config import Config, config_to_toml, data_path

HUGE = "9" * 5000


def _one_line(argv: list[str], *fragments: str) -> str:
    code, out, err = run_cli(argv)
    assert code == 2, (argv[:3], code, out[-500:], err[-500:])
    line = err.strip()
    assert "\n" not in line and "Traceback" not in line, line[:500]
    for fragment in fragments:
        assert fragment in line, line[:500]
    return line


# -- 6. the grid's size before the grid -------------------------------------------------------


def test_twenty_factors_are_refused_before_the_grid_is_built(tmp_path: Path) -> None:
    vary = [a for k in range(20) for a in ("--vary", f"extra.k{k}=1,2")]
    t0 = time.perf_counter()
    _one_line(["study", str(tmp_path / "study"), *vary], "1048576 conditions")
    assert time.perf_counter() - t0 < 5.0
    assert not (tmp_path / "study").exists()
    count("6 the study grid's size first")


# -- 7. digits before int() ------------------------------------------------------------------


def test_a_csv_header_with_a_huge_number_is_one_line(tmp_path: Path) -> None:
    log = tmp_path / "log.csv"
    header = ",".join([*(f"r{i}" for i in range(16)), "action", f"ir{HUGE}"])
    row = ",".join(["1.0"] * 16 + ["0", "0.5"])
    log.write_text(f"{header}\n{row}\n{row}\n", encoding="utf-8")
    _one_line(["import-log", str(log), "--out", str(tmp_path / "o.npz")], "log.csv", "digits")
    count("7 integers bounded in digits")


@pytest.mark.parametrize("option", ["--vary", "--set"])
def test_a_huge_number_in_an_argument_is_one_line(tmp_path: Path, option: str) -> None:
    if option == "--vary":
        argv = ["study", str(tmp_path / "s"), "--vary", f"som.rows={HUGE},5"]
    else:
        argv = ["config", "show", "--set", f"som.rows={HUGE}"]
    _one_line(argv, option, "digits")
    count("7 integers bounded in digits")


# -- 8. values that are what they claim --------------------------------------------------------


@pytest.mark.parametrize(
    "line",
    ["ir_reflectance = true", 'ir_reflectance = "0.5"', 'colour = ["0.1", 0.2, 0.3]',
     "colour = [true, 0.2, 0.3]"],
)
def test_colour_and_reflectance_are_strict_numbers(tmp_path: Path, line: str) -> None:
    text = data_path("arenas", "lab.toml").read_text(encoding="utf-8")
    arena = tmp_path / "arena.toml"
    arena.write_text(text.replace('name = "bin"\n', f'name = "bin"\n{line}\n', 1), "utf-8")
    _one_line(["arena", "show", str(arena), "--out", str(tmp_path / "a.png")], "arena.toml",
              "valid number")
    count("8 values what they claim")


def test_train_refuses_readings_its_model_could_not_be_read_with(
    tmp_path: Path, tiny_config: Config
) -> None:
    from subsymbolic.exploration import explore_arena

    dataset = tmp_path / "d.npz"
    explore_arena("lab", 60, seed=2).save(dataset)
    with np.load(dataset, allow_pickle=False) as npz:
        arrays = {k: npz[k].copy() for k in npz.files}
    arrays["before"][5, 3] = 1e308
    np.savez(dataset, **arrays)
    config = tmp_path / "tiny.toml"
    config.write_text(config_to_toml(tiny_config), encoding="utf-8")
    out = tmp_path / "model"
    _one_line(["train", str(dataset), "--out", str(out), "--config", str(config)], "readings")
    assert not out.exists()
    count("8 values what they claim")


# -- 9. study.json is validated like every file ----------------------------------------------


def _deep(n: int) -> object:
    value: object = 5
    for _ in range(n):
        value = [value]
    return value


EDITS = {
    "an override nested 500 deep": lambda d: d["design"]["conditions"][0]["overrides"][0]
    .__setitem__(1, _deep(500)),
    "version 99": lambda d: d.__setitem__("version", 99),
    "bad seeds": lambda d: d["design"].__setitem__("seeds", [-1, "x"]),
    "20,000 seeds": lambda d: d["design"].__setitem__("seeds", list(range(20_000))),
    "no conditions": lambda d: d["design"].__setitem__("conditions", []),
}


@pytest.mark.parametrize("edit", sorted(EDITS))
def test_a_hand_edited_study_index_is_one_line_naming_it(
    tmp_path: Path, tiny_config: Config, edit: str
) -> None:
    good = {
        "format": "subsymbolic-study", "version": 1,
        "design": {
            "base": tiny_config.model_dump(mode="json"),
            "conditions": [{"name": "som.rows=5", "overrides": [["som.rows", 5]],
                            "levels": [["som.rows", "5"]]}],
            "seeds": [1, 2],
        },
        "arenas": [], "cells": {},
    }
    data = copy.deepcopy(good)
    EDITS[edit](data)
    study = tmp_path / "study"
    study.mkdir()
    (study / "study.json").write_text(json.dumps(data), encoding="utf-8")
    line = _one_line(["study", str(study)], "study.json")
    assert "--seeds" not in line  # no option was given: the file is to blame
    count("9 study.json validated")


def test_a_full_disk_during_train_names_the_users_path(
    tmp_path: Path, tiny_config: Config, monkeypatch: pytest.MonkeyPatch
) -> None:
    from fs_faults import inject

    from subsymbolic.exploration import explore_arena

    dataset = tmp_path / "d.npz"
    explore_arena("lab", 60, seed=2).save(dataset)
    config = tmp_path / "tiny.toml"
    config.write_text(config_to_toml(tiny_config), encoding="utf-8")
    disk = tmp_path / "disk"
    disk.mkdir()
    out = disk / "model"
    with inject("full", disk, monkeypatch):
        code, _out, err = run_cli(["train", str(dataset), "--out", str(out), "--config",
                                   str(config), "--no-rbf"])
    line = err.strip()
    assert code == 2 and "\n" not in line, err
    assert line.startswith(f"error: {out}: cannot write") and ".tmp" not in line, line
    assert not out.exists() and list(disk.iterdir()) == []
    count("8 values what they claim")
