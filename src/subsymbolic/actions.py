"""The robot's behavioural repertoire: four primitive motor actions (paper, section 4.1).

The sonar robot has these four; data from elsewhere (a Gymnasium environment) may have any number
of discrete actions, ids ``0 .. n_actions - 1``, with names of their own
(:func:`default_action_names` where none are known).
"""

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
#: The sonar robot's number of actions (a dataset that does not say how many it has has these).
N_ACTIONS = len(ACTION_NAMES)


def default_action_names(n_actions: int) -> tuple[str, ...]:
    """Names of action ids ``0 .. n_actions - 1`` where the data name none: the sonar robot's
    four for four actions, else ``"action <id>"``.

    Examples
    --------
    >>> default_action_names(4)
    ('forward', 'backward', 'left', 'right')
    >>> default_action_names(3)
    ('action 0', 'action 1', 'action 2')
    """
    n = int(n_actions)
    if n < 1:
        raise ValueError(f"n_actions must be at least 1, got {n_actions}")
    return ACTION_NAMES if n == N_ACTIONS else tuple(f"action {i}" for i in range(n))
