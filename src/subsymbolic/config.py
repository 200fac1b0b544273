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

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from subsymbolic.errors import InputError, check_digits, format_validation_error
from subsymbolic.plugins import BUILTIN_PLANNER_NAMES, planner_names


def _tuples(value: Any) -> Any:
    """Lists (as TOML and JSON give them), nested too, as tuples."""
    if isinstance(value, list):
        return tuple(_tuples(v) for v in value)
    return value


class _Section(BaseModel):
    # strict: "4.5" is not a number, true is not 1, "3" is not 3 (no silent coercion)
    model_config = ConfigDict(
        extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False, strict=True
    )

    @model_validator(mode="before")
    @classmethod
    def _lists_as_tuples(cls, data: Any) -> Any:
        if isinstance(data, dict):
            return {k: _tuples(v) for k, v in data.items()}
        return data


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


class InfraredConfig(_Section):
    """The ring of short-range infrared distance sensors (intensity model, docs/robot-model.md)."""

    count: int = Field(16, ge=1, le=360, description="paper, Fig. 4: 16 IR sensors")
    beam_width_deg: float = Field(6.0, gt=0, le=90, description="chosen: narrow IR beam")
    rays_per_beam: int = Field(3, ge=1, le=64, description="chosen: rays sampling each beam")
    min_range_m: float = Field(0.05, ge=0, description="chosen: nearest reported distance")
    max_range_m: float = Field(0.8, gt=0, description="chosen: farthest reported distance")
    range_noise_sd_m: float = Field(0.005, ge=0, description="chosen: additive Gaussian noise")
    range_noise_fraction: float = Field(0.03, ge=0, description="chosen: noise SD per metre")
    scale: float = Field(
        6.25, gt=0, description="chosen: map units per metre (0.8 m span -> the sonar's 5)"
    )

    @model_validator(mode="after")
    def _ranges(self) -> InfraredConfig:
        if self.min_range_m >= self.max_range_m:
            raise ValueError("min_range_m must be smaller than max_range_m")
        return self


class CameraConfig(_Section):
    """The forward colour camera: one RGB value per column of its field of view."""

    fov_deg: float = Field(60.0, gt=0, lt=360, description="chosen: horizontal field of view")
    columns: int = Field(8, ge=1, le=256, description="chosen: columns across the field")
    max_range_m: float = Field(10.0, gt=0, description="chosen: farther surfaces are not seen")
    shading_m: float = Field(
        2.0, gt=0, description="chosen: brightness 1 / (1 + d / shading_m) at distance d"
    )
    noise_sd: float = Field(0.02, ge=0, description="chosen: Gaussian noise per channel (0-1)")
    scale: float = Field(5.0, gt=0, description="chosen: map units per full channel (the 5 m)")


#: The modalities a suite may contain, in the order their readings are concatenated.
MODALITIES: tuple[str, ...] = ("sonar", "ir", "camera")


class SensorsConfig(_Section):
    """Which sensors make up a perception, concatenated in :data:`MODALITIES` order."""

    modalities: tuple[Literal["sonar", "ir", "camera"], ...] = Field(
        ("sonar",), min_length=1, description="paper: the sonar ring alone"
    )
    ir: InfraredConfig = InfraredConfig()
    camera: CameraConfig = CameraConfig()

    @field_validator("modalities")
    @classmethod
    def _canonical(cls, value: tuple[str, ...]) -> tuple[str, ...]:
        if len(set(value)) != len(value):
            raise ValueError("a modality is listed twice")
        return tuple(m for m in MODALITIES if m in value)


class RobotConfig(_Section):
    """A disc robot after the Magellan Pro."""

    radius_m: float = Field(0.2, gt=0, description="chosen: Magellan Pro is ~40 cm across")
    sonar: SonarConfig = SonarConfig()
    motion: MotionConfig = MotionConfig()
    sensors: SensorsConfig = SensorsConfig()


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

    def hidden_units(self, n_actions: int = 4) -> tuple[int, ...]:
        """Hidden units per action, in action-id order.

        The sonar robot's four actions have the four named sizes (forward, backward, left,
        right); data with any other number of actions (a Gymnasium environment's) give every
        action's network ``hidden_forward`` units.

        Examples
        --------
        >>> RbfConfig().hidden_units(), RbfConfig(hidden_forward=30).hidden_units(3)
        ((250, 250, 200, 200), (30, 30, 30))
        """
        n = int(n_actions)
        if n < 1:
            raise ValueError(f"n_actions must be at least 1, got {n_actions}")
        if n == 4:
            return (self.hidden_forward, self.hidden_backward, self.hidden_left, self.hidden_right)
        return (self.hidden_forward,) * n


class NeighbourhoodPlannerConfig(_Section):
    """The neighbourhood planner (paper, section 3.1).

    The fields are the parameters of
    :class:`~subsymbolic.planning.planners.NeighbourhoodPlanner`, by the same names, so
    ``NeighbourhoodPlanner(som, links, **config.planner.neighbourhood.model_dump())`` builds the
    configured planner.
    """

    max_radius: int | None = Field(
        None, ge=1, description="chosen: None means up to the whole map"
    )


class RbfPlannerConfig(_Section):
    """The RBF planner (paper, section 3.2).

    The fields are the parameters of :class:`~subsymbolic.planning.planners.RbfPlanner`, by the
    same names.
    """

    only_without_known_path: bool = Field(
        True,
        description="paper, Fig. 3 caption: the RBF networks complete missing links only when "
        "there is no known path from start to goal",
    )
    guess_units: Literal["scented", "no-incoming"] = Field(
        "scented",
        description="chosen reading of section 3.2 (docs/paper-reading.md): 'scented' guesses "
        "four links into every unit the scent has reached once it stalls, stage by stage; "
        "'no-incoming' guesses only into units no link points to (the literal reading, whose "
        "guesses the scent can use only when the goal is such a unit)",
    )


class CountedPlannerConfig(_Section):
    """The counted planners beyond the paper (``counted``, ``counted_known``, ``uncounted``).

    The fields are the parameters of :class:`~subsymbolic.planning.counted.CountedPlanner`
    (and its two variants), by the same names.
    """

    prior: float = Field(
        1.0,
        ge=0,
        description="chosen (not paper): Dirichlet pseudo-count of the 'no progress' outcome of "
        "every (unit, action) pair of the counted planners (docs/planners.md)",
    )
    unobserved: Literal["rbf", "omit"] = Field(
        "rbf",
        description="chosen (not paper): (unit, action) pairs never observed are filled from the "
        "RBF predictors ('rbf') or left out ('omit'); the counted_known planner always omits",
    )
    guess_weight: float = Field(
        1.0, gt=0, description="chosen (not paper): observations one RBF-guessed outcome is worth"
    )
    dead_end_cost: float = Field(
        100.0,
        gt=0,
        description="chosen (not paper): expected actions charged for a unit from which the "
        "model knows no way to the goal (about the actions of the 5-minute limit)",
    )
    tolerance: float = Field(
        1e-6, gt=0, description="chosen: value iteration stops when no value moves by more"
    )
    max_sweeps: int = Field(
        10_000, ge=1, description="chosen: cap on value-iteration sweeps per goal"
    )


class PlannerConfig(_Section):
    """Planner options the paper leaves open, one section per planner family.

    Each section's field names are its planner class's constructor parameters
    (``[planner.counted] prior = 2`` is ``CountedPlanner(..., prior=2)``).

    Examples
    --------
    >>> load_config(overrides=["planner.counted.prior=2.0"]).planner.counted.prior
    2.0
    """

    neighbourhood: NeighbourhoodPlannerConfig = NeighbourhoodPlannerConfig()
    rbf: RbfPlannerConfig = RbfPlannerConfig()
    counted: CountedPlannerConfig = CountedPlannerConfig()


class ExperimentConfig(_Section):
    """The comparison experiment (paper, section 4.1 and 4.3)."""

    tasks: int = Field(5, ge=1, le=10_000, description="paper: five tasks")
    runs: int = Field(22, ge=1, le=100_000, description="paper: 22 runs per planner and task")
    planners: tuple[str, ...] = Field(
        ("original", "neighbourhood", "rbf"),
        min_length=1,
        description="paper: three planners; any name `subsymbolic planners` lists (built-in or "
        "plug-in) may be added",
    )
    time_limit_s: float = Field(300.0, gt=0, description="paper: 5 minutes")
    min_task_separation_m: float = Field(
        0.5, ge=0, description="chosen: start and goal at least this far apart"
    )
    min_task_turn_deg: float = Field(
        20.0,
        ge=0,
        lt=180,  # headings are drawn at random: exactly opposite ones never come up
        description="chosen: start and goal headings differ at least this",
    )
    far_from_goal_m: float = Field(
        0.5, gt=0, description="chosen: a complete run ending farther than this is aliased"
    )
    arrival_heading_deg: float = Field(
        45.0,
        gt=0,
        le=180,
        description="chosen: a run arrived (what the experimenter saw) when it ended within "
        "far_from_goal_m and this heading of the goal pose (docs/paper-reading.md)",
    )
    task_poses: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] | None = (
        Field(
            None,
            description="optional explicit tasks: [[start x_m, y_m, deg], [goal x_m, y_m, deg]] "
            "each; None draws `tasks` tasks at random inside the arena's task area",
        )
    )

    @field_validator("planners")
    @classmethod
    def _registered_planners(cls, names: tuple[str, ...]) -> tuple[str, ...]:
        if set(names) <= set(BUILTIN_PLANNER_NAMES):
            return names  # built-ins: no need to look for plug-ins
        known = planner_names()
        unknown = [n for n in names if n not in known]
        if unknown:
            raise ValueError(
                f"unknown planner(s) {', '.join(map(repr, unknown))}; choose from "
                f"{', '.join(known)} (`subsymbolic planners` lists built-ins and plug-ins)"
            )
        return names

    @field_validator("planners")
    @classmethod
    def _distinct_planners(cls, names: tuple[str, ...]) -> tuple[str, ...]:
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"a planner is listed twice: {', '.join(twice)}")
        return names


class Config(_Section):
    """The whole configuration of an experiment."""

    seed: int = Field(
        20031, ge=0, le=2**128 - 1, description="chosen: root seed of everything"
    )
    arena: str = Field("lab", min_length=1, description="arena name or path to a TOML file")
    robot: RobotConfig = RobotConfig()
    exploration: ExplorationConfig = ExplorationConfig()
    som: SomConfig = SomConfig()
    rbf: RbfConfig = RbfConfig()
    planner: PlannerConfig = PlannerConfig()
    experiment: ExperimentConfig = ExperimentConfig()

    def fingerprint(self) -> str:
        """A stable hash of the resolved configuration (used to refuse mixing run directories).

        The default sensor suite (``robot.sensors``) is left out of the hash, so a configuration
        that does not use the wider suite keeps the fingerprint it had before the suite existed
        (and run directories made then stay usable).

        Examples
        --------
        >>> wide = load_config(overrides=['robot.sensors.modalities=["sonar", "ir"]'])
        >>> Config().fingerprint() == wide.fingerprint()
        False
        """
        data = self.model_dump(mode="json")
        if self.robot.sensors == SensorsConfig():
            del data["robot"]["sensors"]
        text = json.dumps(data, sort_keys=True)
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
    check_digits(raw, f"override {key!r}: the value", "--set")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw  # a bare word such as rbf or lab
    except (ValueError, RecursionError) as e:  # an integer of more than 4300 digits, deep nesting
        why = "a number with too many digits" if "digits" in str(e) else "nested too deeply"
        raise InputError(f"override {key!r}: the value cannot be read ({why})", "--set") from None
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
        check_key(key, f"--set {item}")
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


def check_key(dotted: str, what: str | None = None) -> None:
    """Refuse a dotted key that names no configuration field, suggesting the nearest one.

    Raises
    ------
    InputError
        ``unknown key 'experiment.run' (did you mean 'experiment.runs'?)``, naming ``what``.

    Examples
    --------
    >>> check_key("experiment.runs")
    >>> check_key("experiment.run")
    Traceback (most recent call last):
    ...
    subsymbolic.errors.InputError: unknown configuration key 'experiment.run' (did you mean 'experiment.runs'?)
    """  # noqa: E501
    import difflib

    model: type[BaseModel] = Config
    parts = dotted.split(".")
    for depth, part in enumerate(parts):
        fields = model.model_fields
        here = ".".join(parts[:depth])
        if part not in fields:
            names = [f"{here}.{name}" if here else name for name in fields]
            close = difflib.get_close_matches(dotted, _all_keys(model, here), n=1, cutoff=0.6)
            close = close or difflib.get_close_matches(
                ".".join(parts[: depth + 1]), names, n=1, cutoff=0.6
            )
            hint = f" (did you mean {close[0]!r}?)" if close else (
                f" ({here or 'the top level'} has: {', '.join(sorted(fields))})"
            )
            raise InputError(f"unknown configuration key {dotted!r}{hint}", what)
        annotation = fields[part].annotation
        is_section = isinstance(annotation, type) and issubclass(annotation, BaseModel)
        if depth < len(parts) - 1:
            if not is_section:
                raise InputError(
                    f"unknown configuration key {dotted!r} "
                    f"({'.'.join(parts[: depth + 1])!r} is a value, not a section)",
                    what,
                )
            model = annotation  # type: ignore[assignment]
        elif is_section:
            raise InputError(
                f"{dotted!r} is a section, not a value; set one of its keys "
                f"({', '.join(sorted(annotation.model_fields))})",  # type: ignore[union-attr]
                what,
            )


def _all_keys(model: type[BaseModel], prefix: str = "") -> list[str]:
    """Every dotted value key below ``model`` (sections expanded)."""
    keys: list[str] = []
    for name, field in model.model_fields.items():
        dotted = f"{prefix}.{name}" if prefix else name
        annotation = field.annotation
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            keys.extend(_all_keys(annotation, dotted))
        else:
            keys.append(dotted)
    return keys


def config_differences(old: Config, new: Config) -> list[tuple[str, Any, Any]]:
    """The value keys whose values differ, as ``(dotted key, old value, new value)``, sorted.

    Examples
    --------
    >>> a = Config(); b = load_config(overrides=["experiment.runs=10"])
    >>> config_differences(a, b)
    [('experiment.runs', 22, 10)]
    """

    def flatten(tree: Any, prefix: str, out: dict[str, Any]) -> dict[str, Any]:
        if isinstance(tree, dict):
            for key, value in tree.items():
                flatten(value, f"{prefix}.{key}" if prefix else str(key), out)
        else:
            out[prefix] = tree
        return out

    a = flatten(old.model_dump(mode="json"), "", {})
    b = flatten(new.model_dump(mode="json"), "", {})
    return [(k, a.get(k), b.get(k)) for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
