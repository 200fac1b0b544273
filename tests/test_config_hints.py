"""Configuration hints: did-you-mean for ``--set`` keys, and a mismatch naming the keys."""

from __future__ import annotations

from pathlib import Path

import pytest

from subsymbolic.config import Config, check_key, config_differences, load_config
from subsymbolic.errors import InputError
from subsymbolic.pipeline import RunDirectory, mismatch_message


@pytest.mark.parametrize(
    ("key", "suggestion"),
    [("experiment.run", "experiment.runs"), ("experimnt.runs", "experiment.runs"),
     ("sed", "seed"), ("som.row", "som.rows")],
)
def test_a_misspelt_key_gets_the_nearest_real_one(key: str, suggestion: str) -> None:
    with pytest.raises(InputError, match=rf"did you mean '{suggestion}'\?"):
        check_key(key)


def test_sections_and_values_are_told_apart() -> None:
    with pytest.raises(InputError, match=r"is a section, not a value.*rows"):
        check_key("som")
    with pytest.raises(InputError, match=r"'som\.rows' is a value, not a section"):
        check_key("som.rows.x")
    check_key("experiment.runs")  # a real key passes


def test_load_config_names_the_override() -> None:
    with pytest.raises(InputError) as info:
        load_config(overrides=["experiment.run=10"])
    assert "--set experiment.run=10" in str(info.value)
    assert "did you mean 'experiment.runs'" in str(info.value)


def test_differences_list_each_changed_key_old_and_new() -> None:
    old = load_config(overrides=["experiment.runs=10", "som.rows=12"])
    assert config_differences(old, Config()) == [
        ("experiment.runs", 10, 22), ("som.rows", 12, 30)
    ]
    assert config_differences(Config(), Config()) == []


def test_a_mismatched_run_directory_names_keys_and_ways_on(tmp_path: Path) -> None:
    made = load_config(overrides=["experiment.runs=10"])
    RunDirectory(tmp_path / "run", made)
    with pytest.raises(InputError) as info:
        RunDirectory(tmp_path / "run", Config())
    text = str(info.value)
    assert "experiment.runs 10 (directory) -> 22 (now)" in text
    assert "use a new run directory" in text
    assert f"--config {tmp_path / 'run' / 'config.toml'}" in text
    # the way on it names works: the directory's own config.toml is accepted
    again = load_config(tmp_path / "run" / "config.toml")
    assert RunDirectory(tmp_path / "run", again).config.experiment.runs == 10


def test_many_differences_are_summarised() -> None:
    old = load_config(overrides=[f"som.{k}=3" for k in ("rows", "cols", "epochs")]
                      + ["experiment.runs=2", "experiment.tasks=1"])
    text = mismatch_message(old, Config(), shown=2)
    assert "and 3 more" in text
