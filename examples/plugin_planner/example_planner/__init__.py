"""An example plug-in planner: the shortest chain of links, the most-seen link first."""

from collections import deque

import numpy as np

from subsymbolic.planning import Plan, Planner, PlanStep
from subsymbolic.planning.registry import PlannerInputs


class MostSeenPlanner(Planner):
    """Breadth-first search back from the goal; into each unit, the most-seen link first."""

    name = "most_seen"

    def __init__(self, inputs: PlannerInputs) -> None:
        super().__init__(inputs.som, inputs.links)
        links = inputs.links
        self.into: dict[int, list[tuple[int, int]]] = {}  # unit -> [(source, action)]
        for j in np.lexsort((-links.count, links.target)).tolist():
            pair = (int(links.source[j]), int(links.action[j]))
            self.into.setdefault(int(links.target[j]), []).append(pair)

    def _plan_units(self, start: int, goal: int, rng: np.random.Generator) -> Plan | None:
        way = {goal: (-1, -1)}  # unit -> (action, next unit) on a shortest chain to the goal
        queue = deque([goal])
        while queue and start not in way:
            unit = queue.popleft()
            for source, action in self.into.get(unit, []):
                if source not in way:
                    way[source] = (action, unit)
                    queue.append(source)
        if start == goal or start not in way:
            return None
        steps, unit = [], start
        while unit != goal:
            action, nxt = way[unit]
            steps.append(PlanStep(unit, action, nxt, guessed=False))
            unit = nxt
        return Plan(tuple(steps), start, goal)


def make(inputs: PlannerInputs) -> Planner:
    """Shortest chain of links, the most-seen link first (the example plug-in)."""
    return MostSeenPlanner(inputs)
