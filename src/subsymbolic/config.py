"""Validated configuration: every number of the paper is a default here.

The configuration is a tree of pydantic models with ``extra="forbid"``, so an unknown key or a wrong
type is reported with its location. ``configs/paper.toml`` spells the same defaults out as a file;
:func:`load_config` reads a user's TOML on top of the defaults and applies ``section.key=value``
overrides from the command line.

Where the paper gives a number, the field's description says "paper"; where the paper is silent,
it says "chosen" and ``docs/`` explains the choice.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from subsymbolic.errors import InputError, format_validation_error


class _Section(BaseModel):
    model_config = ConfigDict(
        extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False
    )


class SonarConfig(_Section):
    """The Magellan Pro's ring of ultrasonic sonars."""

    count: int = Field(16, ge=1, le=360, description="paper: 16 sonars evenly around the body")
    cone_width_deg: float = Field(25.0, gt=0, le=180, description="chosen: Polaroid-like ~25 deg")
    rays_per_cone: int = Field(7, ge=1, le=64, description="chosen: rays sampling each cone")
    min_range_m: float = Field(0.15, ge=0, description="chosen: sonar blanking distance")
    max_range_m: float = Field(5.0, gt=0, description="chosen: largest reported range")
    range_noise_sd_m: float = Field(0.01, ge=0, description="chosen: additive Gaussian noise")
    range_noise_fraction: float = Field(0.01, ge=0, description="chosen: noise SD per metre")
    max_incidence_deg: float = Field(
        60.0, gt=0, le=90, description="chosen: beyond this incidence the echo is lost"
    )

    @model_validator(mode="after")
    def _ranges(self) -> SonarConfig:
        if self.min_range_m >= self.max_range_m:
            raise ValueError("min_range_m must be smaller than max_range_m")
        return self


class MotionConfig(_Section):
    """The four primitive actions, their noise, the obstacle reflex and the time model."""

    forward_m: float = Field(0.5, gt=0, description="paper: move forwards 50 cm")
    backward_m: float = Field(0.5, gt=0, description="paper: move backwards 50 cm")
    turn_deg: float = Field(40.0, gt=0, lt=360, description="paper: turn left/right 40 deg")
    translation_noise_fraction: float = Field(
        0.05, ge=0, description="chosen: SD of travelled distance, as a fraction of it"
    )
    translation_heading_noise_deg: float = Field(
        2.0, ge=0, description="chosen: SD of heading drift during a translation"
    )
    rotation_noise_fraction: float = Field(
        0.05, ge=0, description="chosen: SD of turned angle, as a fraction of it"
    )
    reflex_distance_m: float = Field(
        0.20, ge=0, description="paper: an obstacle closer than 20 cm stops the action"
    )
    reflex_back_m: float = Field(0.10, ge=0, description="paper: then move back 10 cm")
    reflex_back_deg: float = Field(10.0, ge=0, description="paper: or turn back 10 deg")
    linear_speed_m_s: float = Field(0.2, gt=0, description="chosen: translation speed")
    angular_speed_deg_s: float = Field(30.0, gt=0, description="chosen: rotation speed")
    step_overhead_s: float = Field(
        1.0, ge=0, description="chosen: sensing and planning time per step"
    )


class RobotConfig(_Section):
    """A disc robot after the Magellan Pro."""

    radius_m: float = Field(0.2, gt=0, description="chosen: Magellan Pro is ~40 cm across")
    sonar: SonarConfig = SonarConfig()
    motion: MotionConfig = MotionConfig()


class ExplorationConfig(_Section):
    """The exploration phase (paper, section 4.2)."""

    steps: int = Field(2823, ge=1, le=10_000_000, description="paper: 2823 random actions")
    far_from_wall_m: float = Field(
        1.6,
        gt=0,
        description="chosen: farther than this from every wall counts as wandering off",
    )
    reset_min_m: float = Field(0.5, ge=0, description="paper: reset 0.5-1.5 m from a wall")
    reset_max_m: float = Field(1.5, gt=0, description="paper: reset 0.5-1.5 m from a wall")

    @model_validator(mode="after")
    def _reset_band(self) -> ExplorationConfig:
        if self.reset_min_m > self.reset_max_m:
            raise ValueError("reset_min_m must not exceed reset_max_m")
        return self


class SomConfig(_Section):
    """The toroidal self-organising feature map (paper, section 4.2 'Training the SOFM')."""

    rows: int = Field(30, ge=1, le=2000, description="paper: 30x30 toroid")
    cols: int = Field(30, ge=1, le=2000, description="paper: 30x30 toroid")
    epochs: int = Field(50, ge=1, le=100_000, description="paper: 50 presentations")
    learning_rate_start: float = Field(1.0, gt=0, description="paper: alpha starts at 1")
    learning_rate_step: float = Field(
        0.02, ge=0, description="paper: alpha decreases by 1/epochs = 0.02 after each epoch"
    )
    radius_start: float = Field(15.0, ge=0, description="paper: N_c starts at 15")
    radius_end: float = Field(1.0, ge=0, description="paper: N_c decreases to 1")
    neighbourhood: Literal["bubble", "gaussian"] = Field(
        "bubble", description="chosen: bubble on the square (Chebyshev) grid distance, Fig. 2"
    )
    init: Literal["samples", "uniform"] = Field(
        "samples", description="chosen: initial weights drawn from the training perceptions"
    )
    toroidal: bool = Field(True, description="paper: two-dimensional toroid")


class RbfConfig(_Section):
    """The four RBF perception predictors (paper, section 4.2 'Training the RBF ...')."""

    hidden_forward: int = Field(250, ge=1, description="paper: 250 hidden units")
    hidden_backward: int = Field(250, ge=1, description="paper: 250 hidden units")
    hidden_left: int = Field(200, ge=1, description="paper: 200 hidden units")
    hidden_right: int = Field(200, ge=1, description="paper: 200 hidden units")
    validation_fraction: float = Field(0.1, gt=0, lt=1, description="paper: 90 % / 10 %")
    competitive_iterations: int = Field(50, ge=0, description="paper: 50 iterations")
    eta_c_start: float = Field(0.05, ge=0, description="paper: eta_c = 0.05")
    eta_c_step: float = Field(0.001, ge=0, description="paper: lowered by 0.001 per iteration")
    sigma_factor: float = Field(
        0.5, gt=0, description="paper: sigma = half the distance to the nearest other centre"
    )
    weight_init: float = Field(1e-4, ge=0, description="paper: uniform in +-0.0001")
    eta_o: float = Field(0.01, gt=0, description="paper: delta rule rate 0.01")
    stop_rising: int = Field(10, ge=1, description="paper: validation error rose 10 times")
    stop_patience: int = Field(200, ge=1, description="paper: no improvement for 200")
    max_iterations: int = Field(5000, ge=1, description="chosen: hard cap on delta-rule epochs")
    direction: Literal["backward", "forward"] = Field(
        "backward", description="paper, Fig. 3: predict perception at t-1 from perception at t"
    )
    solver: Literal["delta", "lstsq"] = Field(
        "delta", description="paper: delta rule; 'lstsq' is a closed-form alternative (not paper)"
    )
    bias: bool = Field(False, description="chosen: the paper names no bias unit")

    def hidden_units(self) -> tuple[int, int, int, int]:
        """Hidden units per action, in action-id order."""
        return (self.hidden_forward, self.hidden_backward, self.hidden_left, self.hidden_right)


class PlannerConfig(_Section):
    """Planner options the paper leaves open."""

    neighbourhood_max_radius: int | None = Field(
        None, ge=1, description="chosen: None means up to the whole map"
    )
    rbf_only_without_known_path: bool = Field(
        True,
        description="paper, Fig. 3 caption: the RBF networks complete missing links only when "
        "there is no known path from start to goal",
    )


class ExperimentConfig(_Section):
    """The comparison experiment (paper, section 4.1 and 4.3)."""

    tasks: int = Field(5, ge=1, le=10_000, description="paper: five tasks")
    runs: int = Field(22, ge=1, le=100_000, description="paper: 22 runs per planner and task")
    planners: tuple[Literal["original", "neighbourhood", "rbf"], ...] = Field(
        ("original", "neighbourhood", "rbf"), min_length=1, description="paper: three planners"
    )
    time_limit_s: float = Field(300.0, gt=0, description="paper: 5 minutes")
    min_task_separation_m: float = Field(
        0.5, ge=0, description="chosen: start and goal at least this far apart"
    )
    min_task_turn_deg: float = Field(
        20.0, ge=0, le=180, description="chosen: start and goal headings differ at least this"
    )
    far_from_goal_m: float = Field(
        0.5, gt=0, description="chosen: a complete run ending farther than this is aliased"
    )
    task_poses: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] | None = (
        Field(
            None,
            description="optional explicit tasks: [[start x_m, y_m, deg], [goal x_m, y_m, deg]] "
            "each; None draws `tasks` tasks at random inside the arena's task area",
        )
    )


class Config(_Section):
    """The whole configuration of an experiment."""

    seed: int = Field(20031, ge=0, description="chosen: root seed of everything")
    arena: str = Field("lab", min_length=1, description="arena name or path to a TOML file")
    robot: RobotConfig = RobotConfig()
    exploration: ExplorationConfig = ExplorationConfig()
    som: SomConfig = SomConfig()
    rbf: RbfConfig = RbfConfig()
    planner: PlannerConfig = PlannerConfig()
    experiment: ExperimentConfig = ExperimentConfig()

    def fingerprint(self) -> str:
        """A stable hash of the resolved configuration (used to refuse mixing run directories)."""
        text = json.dumps(self.model_dump(mode="json"), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _set_path(tree: dict[str, Any], dotted: str, value: Any) -> None:
    keys = dotted.split(".")
    node = tree
    for key in keys[:-1]:
        child = node.setdefault(key, {})
        if not isinstance(child, dict):
            raise InputError(f"cannot set {dotted!r}: {key!r} is not a section")
        node = child
    node[keys[-1]] = value


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``section.key=value``; the value is read as TOML (``5``, ``0.1``, ``"x"``, ...)."""
    import tomllib

    if "=" not in text:
        raise InputError(f"override {text!r} is not of the form section.key=value")
    key, raw = (s.strip() for s in text.split("=", 1))
    if not key or any(not part.isidentifier() for part in key.split(".")):
        raise InputError(f"override {text!r} has an invalid key {key!r}")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw  # a bare word such as rbf or lab
    return key, value


def config_from_dict(data: dict[str, Any], source: str | os.PathLike[str] | None = None) -> Config:
    """Validate a configuration tree; errors become :class:`InputError` naming ``source``."""
    try:
        return Config.model_validate(data)
    except ValidationError as e:
        raise InputError(f"invalid configuration: {format_validation_error(e)}", source) from None


def load_config(
    path: str | os.PathLike[str] | None = None, overrides: list[str] | None = None
) -> Config:
    """Resolve a configuration: defaults, then a user's TOML file, then ``key=value`` overrides.

    Examples
    --------
    >>> cfg = load_config(overrides=["experiment.runs=3", "som.rows=10"])
    >>> cfg.experiment.runs, cfg.som.rows
    (3, 10)
    """
    from subsymbolic.io import read_toml

    data: dict[str, Any] = {}
    source: str | None = None
    if path is not None:
        data = read_toml(path)
        source = str(path)
    for item in overrides or []:
        key, value = parse_override(item)
        _set_path(data, key, value)
    label = source if not overrides else f"{source or 'configuration'} (with overrides)"
    return config_from_dict(data, label)


def config_to_toml(config: Config) -> str:
    """The resolved configuration as TOML text (``None`` values are left out)."""
    import tomli_w

    def drop_none(obj: Any) -> Any:
        if isinstance(obj, dict):
            return {k: drop_none(v) for k, v in obj.items() if v is not None}
        return obj

    return tomli_w.dumps(drop_none(config.model_dump(mode="json")))


def data_path(*parts: str) -> Path:
    """Path of a file shipped inside the package (``data/arenas/lab.toml``, ...)."""
    return Path(__file__).parent.joinpath("data", *parts)
