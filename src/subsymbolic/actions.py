"""The robot's behavioural repertoire: four primitive motor actions (paper, section 4.1)."""

from __future__ import annotations

from enum import IntEnum


class Action(IntEnum):
    """Action ids as stored in datasets, links and run records."""

    FORWARD = 0
    BACKWARD = 1
    LEFT = 2
    RIGHT = 3


#: Action names in id order; used for CSV logs, figures and config keys.
ACTION_NAMES: tuple[str, ...] = ("forward", "backward", "left", "right")
N_ACTIONS = len(ACTION_NAMES)
