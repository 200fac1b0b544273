"""The configuration's bounds and shape (``subsymbolic.config``)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from subsymbolic.config import (
    Config,
    RbfPlannerConfig,
    config_from_dict,
    config_to_toml,
    load_config,
)
from subsymbolic.errors import InputError


def test_min_task_turn_below_180_is_accepted() -> None:
    cfg = config_from_dict({"experiment": {"min_task_turn_deg": 179.0}})
    assert cfg.experiment.min_task_turn_deg == 179.0
    assert Config().experiment.min_task_turn_deg == 20.0


def test_min_task_turn_of_180_is_refused_naming_the_field() -> None:
    """Random headings are never exactly opposite: 180 could never draw a task."""
    with pytest.raises(InputError, match=r"min_task_turn_deg.*less than 180"):
        config_from_dict({"experiment": {"min_task_turn_deg": 180}})


def test_planner_options_are_one_section_per_planner_family() -> None:
    cfg = load_config(overrides=["planner.counted.prior=2", "planner.neighbourhood.max_radius=3"])
    assert cfg.planner.counted.prior == 2.0 and cfg.planner.neighbourhood.max_radius == 3
    assert cfg.planner.rbf == RbfPlannerConfig() and cfg.planner.counted.tolerance == 1e-6
    assert set(Config().planner.model_dump()) == {"neighbourhood", "rbf", "counted"}
    again = config_from_dict(tomllib.loads(config_to_toml(cfg)))  # None left out, read back
    assert again == cfg and again.planner.counted == cfg.planner.counted


@pytest.mark.parametrize(
    "old",
    [
        "neighbourhood_max_radius", "rbf_only_without_known_path", "rbf_guess_units",
        "counted_prior", "counted_unobserved", "counted_guess_weight", "counted_dead_end_cost",
        "counted_tolerance", "counted_max_sweeps",
    ],
)
def test_the_old_flat_planner_keys_are_refused(old: str, tmp_path: Path) -> None:
    path = tmp_path / "old.toml"
    path.write_text(f"[planner]\n{old} = 1\n")
    with pytest.raises(InputError) as caught:
        load_config(path)
    assert str(caught.value) == (
        f"{path}: invalid configuration: planner.{old}: Extra inputs are not permitted"
    )
    with pytest.raises(InputError, match=rf"unknown configuration key 'planner\.{old}'"):
        load_config(overrides=[f"planner.{old}=1"])


def test_an_old_key_on_the_command_line_points_to_its_section() -> None:
    with pytest.raises(InputError, match=r"did you mean 'planner\.counted\.prior'\?"):
        load_config(overrides=["planner.counted_prior=2"])
    with pytest.raises(InputError, match=r"did you mean 'planner\.counted\.tolerance'\?"):
        load_config(overrides=["planner.counted.tol=1e-3"])
