"""What counts as a successful run: the two readings of the paper's section 4.1.

The paper counts a run complete when the robot's own criterion is met (its perception falls in
the goal's map unit). Its experimenter, though, could see where the robot really was: the task
area was chosen so that "areas of the environment that give the same sensory perception
(aliasing) can be easily identified by the experimenter" (section 4.1). Two readings follow:

* :data:`GOAL_UNIT` -- "goal unit reached (the robot's own criterion)": the stored ``complete``;
* :func:`arrival_reading` -- "arrived (what the experimenter saw)": the robot stopped at the
  goal (the run is complete) and the experimenter saw it there: it ended within
  ``experiment.far_from_goal_m`` of the goal position and within
  ``experiment.arrival_heading_deg`` of its heading (:func:`arrived`, the one owner of the rule).

``arrived`` is derived from the stored ``complete``, ``final_distance_m`` and
``final_heading_error_deg``; it needs no stored column of its own. The experimenter checks the
robot's own claim of arrival (the paper's §4.1: aliasing "can be easily identified by the
experimenter"), so a complete run that stopped at an aliased place did not arrive, and an
incomplete run did not arrive wherever it ended: it stopped for want of a plan or ran out of
time, both failures by the paper's definition, and ending near the goal then is chance (15 of
the 330 runs of the paper-default run end so). docs/paper-reading.md explains which reading the
tables lead with.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from subsymbolic.config import ExperimentConfig

__all__ = ["GOAL_UNIT", "Reading", "arrival_reading", "arrived", "readings"]


def _field(row: Any, name: str) -> Any:
    if type(row) is dict or isinstance(row, Mapping):  # a dict first: the claims ask often
        return row[name]
    return getattr(row, name)


def arrived(row: Any, config: ExperimentConfig) -> bool:
    """Whether a run arrived: the robot stopped at the goal and the experimenter saw it there.

    Parameters
    ----------
    row
        A stored result (a mapping) or a :class:`~subsymbolic.agent.RunRecord`, with
        ``complete``, ``final_distance_m`` (metres) and ``final_heading_error_deg`` (degrees).
    config
        The experiment section: ``far_from_goal_m`` and ``arrival_heading_deg``.

    Returns
    -------
    bool
        ``complete``, ``final_distance_m <= far_from_goal_m`` and ``|final_heading_error_deg| <=
        arrival_heading_deg``; False where the distance or heading is NaN (not measured).

    Examples
    --------
    >>> cfg = ExperimentConfig()
    >>> done = {"complete": True, "final_distance_m": 0.3, "final_heading_error_deg": 20.0}
    >>> arrived(done, cfg)
    True
    >>> arrived({**done, "final_heading_error_deg": 79.0}, cfg)
    False
    >>> arrived({**done, "final_distance_m": 1.68}, cfg)  # an aliased place
    False
    >>> arrived({**done, "complete": False}, cfg)  # gave up (or timed out) near the goal
    False
    """
    if not _field(row, "complete"):
        return False
    distance = float(_field(row, "final_distance_m"))
    heading = abs(float(_field(row, "final_heading_error_deg")))
    if math.isnan(distance) or math.isnan(heading):
        return False
    return distance <= config.far_from_goal_m and heading <= config.arrival_heading_deg


@dataclass(frozen=True)
class Reading:
    """One reading of success: the statistics and claims take it as a parameter.

    ``config`` is None for the robot's own criterion (``complete``); otherwise success is
    :func:`arrived` under that experiment section.
    """

    key: str
    label: str
    config: ExperimentConfig | None = None

    def success(self, row: Any) -> bool:
        """Whether ``row`` (a stored result or a run record) succeeded under this reading.

        Examples
        --------
        >>> GOAL_UNIT.success({"complete": True, "final_distance_m": 2.0,
        ...                    "final_heading_error_deg": 90.0})
        True
        """
        if self.config is None:
            return bool(_field(row, "complete"))
        return arrived(row, self.config)


#: The paper's criterion: the robot's perception reached the goal's map unit.
GOAL_UNIT = Reading("goal-unit", "goal unit reached (the robot's own criterion)")


def arrival_reading(config: ExperimentConfig) -> Reading:
    """The experimenter's reading under ``config``'s distance and heading tolerances.

    Examples
    --------
    >>> arrival_reading(ExperimentConfig()).label
    'arrived (what the experimenter saw: within 0.5 m and 45 deg of the goal pose)'
    """
    return Reading(
        "arrived",
        f"arrived (what the experimenter saw: within {config.far_from_goal_m:g} m and "
        f"{config.arrival_heading_deg:g} deg of the goal pose)",
        config,
    )


def readings(config: ExperimentConfig) -> tuple[Reading, Reading]:
    """Both readings, the paper's first: ``(GOAL_UNIT, arrival_reading(config))``."""
    return GOAL_UNIT, arrival_reading(config)
