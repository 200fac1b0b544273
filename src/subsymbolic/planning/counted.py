"""Plans that know how imprecise they are: the counted planners (beyond the paper).

The paper's planners treat every de-duplicated action-link as certain. But the exploration saw
most ``(unit, action)`` pairs lead to several units (and often back to the same unit), and kept
the counts (:attr:`ActionLinks.count`, :attr:`ActionLinks.self_count`). The counted planners turn
those counts into a transition model and choose the action that minimises the *expected* number
of actions to the goal unit: a stochastic shortest path (SSP) problem over the map's units,
solved by value iteration (docs/planners.md has the method and its relation to the paper).

The model of a pair ``(u, a)`` observed ``N`` times, ``n_v`` of them ending in unit ``v``::

    P(v | u, a) = n_v / (N + alpha)            for v != u
    P(u | u, a) = (n_u + alpha) / (N + alpha)  ("no progress", self-links included)

the posterior mean of a Dirichlet whose prior puts the pseudo-count ``alpha``
(``planner.counted.prior``) on "no progress": a link seen once is worth ``(1 + alpha) / 1``
expected actions, one seen ten times out of ten ``(10 + alpha) / 10``. Pairs never observed are
filled from the RBF predictors (each guessed outcome counts ``planner.counted.guess_weight``
observations; the same backward networks the RBF planner uses) or left out. A unit from which the
model knows no way to the goal costs ``planner.counted.dead_end_cost`` actions (a finite dead-end
penalty, Kolobov, Mausam & Weld 2012), so a single observation into a dead end penalises an
action rather than forbidding it.

The value function depends only on the goal unit, so it is solved once per goal (a Numba
Gauss-Seidel value iteration, started from the breadth-first lower bound and swept in order of
it) and kept; a replan after every action is then a lookup over the actions.

Three planners are built on :class:`CountedPlanner`:

* ``counted`` — counts, prior, unobserved pairs filled from the RBF predictors;
* ``counted_known`` — the same without the fill (observed pairs only);
* ``uncounted`` — count-free: every distinct link counts once and self-links are ignored, i.e.
  exactly what the paper's de-duplicated links know, with the same prior and fill.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Literal

import numba
import numpy as np
from numpy.typing import NDArray

from subsymbolic.config import CountedPlannerConfig
from subsymbolic.errors import InputError
from subsymbolic.planning._bfs_kernels import lower_bound
from subsymbolic.planning.links import ActionLinks
from subsymbolic.planning.planners import Plan, Planner, PlanStep
from subsymbolic.protocols import PerceptionMap, PerceptionPredictorLike

__all__ = [
    "CountedKnownPlanner",
    "CountedPlanner",
    "TransitionModel",
    "UncountedPlanner",
    "solve_values",
]

Unobserved = Literal["rbf", "omit"]

#: The defaults of the counted planners' options: the configuration is their only owner.
_COUNTED = CountedPlannerConfig()

# ---------------------------------------------------------------------------------- kernels


@numba.njit(cache=True)
def _sweep_values(
    goal: int,
    n_actions: int,
    indptr: NDArray[np.int64],
    out_target: NDArray[np.int32],
    out_prob: NDArray[np.float64],
    step_cost: NDArray[np.float64],
    order: NDArray[np.int64],
    n_reached: int,
    dead_end: float,
    tol: float,
    max_sweeps: int,
    values: NDArray[np.float64],
) -> int:  # pragma: no cover - compiled
    """Gauss-Seidel value iteration over the reached units; returns the sweeps made.

    ``values`` holds the start (a lower bound, ``dead_end`` on unreached units) and receives the
    result. For pair ``k = u * n_actions + a``, ``step_cost[k]`` is the expected number of
    actions until the pair leaves ``u`` (``1 / (1 - P(u|u,a))``) and ``out_prob`` the outcome
    probabilities given that it does, so
    ``Q(u, a) = step_cost[k] + sum_v out_prob[k, v] * V(v)`` (the self-loop solved exactly).
    """
    q = np.empty(n_actions)
    sweeps = 0
    for _ in range(max_sweeps):
        sweeps += 1
        delta = 0.0
        for i in range(1, n_reached):
            u = order[i]
            _q_row(u, n_actions, indptr, out_target, out_prob, step_cost, values, q)
            best = dead_end
            for a in range(n_actions):
                if q[a] < best:
                    best = q[a]
            d = abs(best - values[u])
            if d > delta:
                delta = d
            values[u] = best
        if delta <= tol:
            break
    return sweeps


@numba.njit(cache=True)
def _q_row(
    unit: int,
    n_actions: int,
    indptr: NDArray[np.int64],
    out_target: NDArray[np.int32],
    out_prob: NDArray[np.float64],
    step_cost: NDArray[np.float64],
    values: NDArray[np.float64],
    q: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """``q[a]`` = expected actions to the goal of action ``a`` at ``unit`` (``inf``: none)."""
    for a in range(n_actions):
        k = unit * n_actions + a
        lo = indptr[k]
        hi = indptr[k + 1]
        if lo == hi:
            q[a] = np.inf
            continue
        acc = step_cost[k]
        for j in range(lo, hi):
            acc += out_prob[j] * values[out_target[j]]
        q[a] = acc


@numba.njit(cache=True)
def _best_actions(q: NDArray[np.float64], ties: NDArray[np.int64]) -> int:  # pragma: no cover
    """Write the actions of smallest finite ``q`` into ``ties``; return how many."""
    best = np.inf
    for a in range(q.size):
        if q[a] < best:
            best = q[a]
    if best == np.inf:
        return 0
    slack = 1e-9 * max(1.0, abs(best))
    n = 0
    for a in range(q.size):
        if q[a] <= best + slack:
            ties[n] = a
            n += 1
    return n


@numba.njit(cache=True)
def _follow(
    start: int,
    action: int,
    goal: int,
    n_actions: int,
    indptr: NDArray[np.int64],
    out_target: NDArray[np.int32],
    out_prob: NDArray[np.float64],
    step_cost: NDArray[np.float64],
    values: NDArray[np.float64],
    reached: NDArray[np.bool_],
    steps: NDArray[np.int64],
) -> int:  # pragma: no cover - compiled
    """The plan's chain: ``action`` at ``start``, then the policy (lowest action on ties), each
    step to its most probable outcome (ties: lower value, then lower unit), until the goal, a
    revisit or a unit that cannot reach the goal. Rows ``(source, action, target)`` go into
    ``steps``; returns how many."""
    n_units = values.size
    seen = np.zeros(n_units, dtype=np.bool_)
    q = np.empty(n_actions)
    ties = np.empty(n_actions, dtype=np.int64)
    unit = start
    seen[unit] = True
    n = 0
    while n < steps.shape[0]:
        k = unit * n_actions + action
        best_j = -1
        for j in range(indptr[k], indptr[k + 1]):
            if best_j < 0:
                best_j = j
                continue
            p, bp = out_prob[j], out_prob[best_j]
            if p > bp + 1e-12 or (
                abs(p - bp) <= 1e-12 and values[out_target[j]] < values[out_target[best_j]]
            ):
                best_j = j
        nxt = out_target[best_j]
        steps[n, 0] = unit
        steps[n, 1] = action
        steps[n, 2] = nxt
        n += 1
        if nxt == goal or seen[nxt] or not reached[nxt]:
            break
        seen[nxt] = True
        unit = nxt
        _q_row(unit, n_actions, indptr, out_target, out_prob, step_cost, values, q)
        if _best_actions(q, ties) == 0:
            break
        action = ties[0]
    return n


# ---------------------------------------------------------------------------------- the model


class TransitionModel:
    """Sparse ``P(next unit | unit, action)`` from link counts, a prior and optional guesses.

    Parameters
    ----------
    links
        The action-links with their counts (observed; links marked ``guessed`` count as guesses).
    prior
        Dirichlet pseudo-count of the "no progress" outcome of every pair.
    use_counts
        ``False``: every distinct non-self link counts once and self-links are ignored (what the
        de-duplicated links know).
    guesses
        Rows ``(source, action, target)`` of guessed outcomes; only those of pairs without any
        observation are used, each worth ``guess_weight`` observations.
    guess_weight
        Observations one guessed outcome is worth.

    Attributes
    ----------
    indptr : ndarray of shape (n_units * n_actions + 1,)
        CSR index of the pairs ``k = unit * n_actions + action`` into ``target``/``prob``.
    target, prob : ndarray
        Outcomes other than "no progress" and their probabilities given that the pair leaves its
        unit (each pair's sum is 1).
    step_cost : ndarray of shape (n_units * n_actions,)
        Expected actions until the pair leaves its unit, ``1 / (1 - P(u | u, a))``; ``inf`` for a
        pair with no outcome (left out).
    stay : ndarray of shape (n_units * n_actions,)
        ``P(u | u, a)``.
    guessed : ndarray of shape (n_units * n_actions,), bool
        Pairs whose outcomes are all guesses.

    Examples
    --------
    >>> links = ActionLinks.from_units([0, 0, 0], [0, 0, 0], [1, 1, 0], n_units=2)
    >>> m = TransitionModel(links, prior=1.0)
    >>> float(m.stay[0]), float(m.step_cost[0]), m.probabilities(0, 0)
    (0.5, 2.0, {0: 0.5, 1: 0.5})
    """

    def __init__(
        self,
        links: ActionLinks,
        prior: float = 1.0,
        *,
        use_counts: bool = True,
        guesses: NDArray[np.integer] | None = None,
        guess_weight: float = 1.0,
    ) -> None:
        if not (np.isfinite(prior) and prior >= 0):
            raise InputError(f"the prior must be a non-negative number, got {prior!r}")
        if not (np.isfinite(guess_weight) and guess_weight > 0):
            raise InputError(f"guess_weight must be a positive number, got {guess_weight!r}")
        n_u, n_a = int(links.n_units), int(links.n_actions)
        self.n_units, self.n_actions = n_u, n_a
        n_pairs = n_u * n_a
        src = links.source.astype(np.int64)
        act = links.action.astype(np.int64)
        tgt = links.target.astype(np.int64)
        observed_link = ~links.guessed
        if use_counts:
            weight = np.where(observed_link, links.count, 0).astype(np.float64)
            weight[~observed_link] = guess_weight
            self_w = np.zeros(n_pairs)
            np.add.at(
                self_w,
                links.self_unit.astype(np.int64) * n_a + links.self_action,
                links.self_count.astype(np.float64),
            )
        else:
            weight = np.where(observed_link, 1.0, guess_weight)
            self_w = np.zeros(n_pairs)
        key = src * n_a + act
        observed = np.zeros(n_pairs, dtype=np.bool_)
        observed[key[observed_link]] = True
        observed |= self_w > 0
        link_guessed = ~observed_link

        if guesses is not None and len(guesses):
            g = np.asarray(guesses, dtype=np.int64).reshape(-1, 3)
            gkey = g[:, 0] * n_a + g[:, 1]
            keep = (g[:, 0] != g[:, 2]) & ~observed[gkey]
            g, gkey = g[keep], gkey[keep]
            uniq = np.unique(gkey * n_u + g[:, 2])
            gkey, gtgt = uniq // n_u, uniq % n_u
            # a guessed link already among the links (guessed) is not counted twice
            old = key * n_u + tgt
            fresh = ~np.isin(gkey * n_u + gtgt, old)
            key = np.concatenate([key, gkey[fresh]])
            tgt = np.concatenate([tgt, gtgt[fresh]])
            weight = np.concatenate([weight, np.full(int(fresh.sum()), float(guess_weight))])
            link_guessed = np.concatenate([link_guessed, np.ones(int(fresh.sum()), np.bool_)])

        keep = weight > 0
        key, tgt, weight, link_guessed = key[keep], tgt[keep], weight[keep], link_guessed[keep]
        order = np.lexsort((tgt, key))
        key, tgt, weight, link_guessed = key[order], tgt[order], weight[order], link_guessed[order]
        moved = np.bincount(key, weights=weight, minlength=n_pairs)
        total = moved + self_w + float(prior)
        with np.errstate(divide="ignore", invalid="ignore"):
            self.stay: NDArray[np.float64] = np.where(total > 0, (self_w + prior) / total, 1.0)
            self.step_cost: NDArray[np.float64] = np.where(moved > 0, total / moved, np.inf)
        counts = np.bincount(key, minlength=n_pairs)
        self.indptr: NDArray[np.int64] = np.zeros(n_pairs + 1, dtype=np.int64)
        np.cumsum(counts, out=self.indptr[1:])
        self.target: NDArray[np.int32] = tgt.astype(np.int32)
        self.prob: NDArray[np.float64] = weight / moved[key] if key.size else np.zeros(0)
        guessed_w = np.bincount(key, weights=link_guessed.astype(np.float64), minlength=n_pairs)
        self.guessed: NDArray[np.bool_] = (counts > 0) & (guessed_w == counts)
        # reverse support (unit -> the units with an action that can lead into it), for the BFS
        pred = key // n_a
        by_target = np.lexsort((pred, tgt))
        pair = np.unique(tgt[by_target] * n_u + pred[by_target])
        self.rev_indptr: NDArray[np.int64] = np.zeros(n_u + 1, dtype=np.int64)
        np.cumsum(np.bincount(pair // n_u, minlength=n_u), out=self.rev_indptr[1:])
        self.rev_source: NDArray[np.int32] = (pair % n_u).astype(np.int32)
        for arr in (self.stay, self.step_cost, self.indptr, self.target, self.prob, self.guessed):
            arr.setflags(write=False)

    @property
    def n_outcomes(self) -> int:
        """Stored outcomes (``(unit, action, next unit)`` with ``next != unit``)."""
        return int(self.target.size)

    def available(self, unit: int) -> NDArray[np.int64]:
        """Actions of ``unit`` with at least one outcome that leaves it."""
        k = int(unit) * self.n_actions + np.arange(self.n_actions)
        return np.flatnonzero(self.indptr[k + 1] > self.indptr[k])

    def probabilities(self, unit: int, action: int) -> dict[int, float]:
        """``P(next | unit, action)`` as a dict, "no progress" (``unit``) included."""
        k = int(unit) * self.n_actions + int(action)
        lo, hi = int(self.indptr[k]), int(self.indptr[k + 1])
        leave = 1.0 - float(self.stay[k])
        out = {int(unit): float(self.stay[k])} if self.stay[k] > 0 else {}
        for t, p in zip(self.target[lo:hi].tolist(), self.prob[lo:hi].tolist(), strict=True):
            out[int(t)] = float(p) * leave
        return out

    def q_values(self, values: NDArray[np.float64], unit: int) -> NDArray[np.float64]:
        """Expected actions to the goal of each action at ``unit`` (``inf``: left out).

        ``values`` is the value function of the goal (:func:`solve_values`), one per unit.

        Examples
        --------
        >>> links = ActionLinks.from_units([0, 0, 1], [0, 0, 0], [1, 0, 2], n_units=3)
        >>> model = TransitionModel(links, prior=0.0)
        >>> values, _, _ = solve_values(model, 2)
        >>> model.q_values(values, 0).round(6).tolist()
        [3.0, inf, inf, inf]
        """
        unit = int(unit)
        if not 0 <= unit < self.n_units:
            raise InputError(f"unit {unit} is outside 0..{self.n_units - 1}")
        v = np.asarray(values, dtype=np.float64)
        if v.shape != (self.n_units,):
            raise InputError(f"values must have shape ({self.n_units},), got {v.shape}")
        q = np.empty(self.n_actions)
        _q_row(unit, self.n_actions, self.indptr, self.target, self.prob, self.step_cost, v, q)
        return q


def solve_values(
    model: TransitionModel,
    goal: int,
    *,
    dead_end_cost: float = 100.0,
    tol: float = 1e-6,
    max_sweeps: int = 10_000,
) -> tuple[NDArray[np.float64], NDArray[np.bool_], int]:
    """Expected actions from every unit to ``goal`` (stochastic shortest path).

    ``V(goal) = 0`` and, elsewhere, ``V(u) = min(D, min_a [1 + sum_v P(v|u,a) V(v)])`` with the
    dead-end cost ``D`` (giving up costs ``D``).

    Returns
    -------
    values : ndarray of shape (n_units,)
    reached : ndarray of shape (n_units,), bool
        Units from which some chain of possible outcomes leads to the goal.
    sweeps : int
        Value-iteration sweeps made.

    Examples
    --------
    >>> links = ActionLinks.from_units([0, 0, 1], [0, 0, 0], [1, 0, 2], n_units=3)
    >>> values, reached, _ = solve_values(TransitionModel(links, prior=0.0), 2)
    >>> values.round(6).tolist(), reached.tolist()
    ([3.0, 1.0, 0.0], [True, True, True])
    """
    n = model.n_units
    goal = int(goal)
    if not 0 <= goal < n:
        raise InputError(f"goal unit {goal} is outside 0..{n - 1}")
    order = np.empty(n, dtype=np.int64)
    dist = np.empty(n, dtype=np.int64)
    n_reached = int(lower_bound(goal, model.rev_indptr, model.rev_source, order, dist))
    values = np.full(n, float(dead_end_cost))
    reached = dist >= 0
    values[reached] = np.minimum(dist[reached].astype(np.float64), float(dead_end_cost))
    sweeps = int(
        _sweep_values(
            goal,
            model.n_actions,
            model.indptr,
            model.target,
            model.prob,
            model.step_cost,
            order,
            n_reached,
            float(dead_end_cost),
            float(tol),
            int(max_sweeps),
            values,
        )
    )
    return values, reached, sweeps


# ---------------------------------------------------------------------------------- planners


def rbf_guesses(som: PerceptionMap, predictor: PerceptionPredictorLike, n_actions: int) -> NDArray[
    np.int64
]:
    """Rows ``(source, action, target)`` the RBF predictors guess for every unit and action.

    With the paper's backward networks (perception after -> before), unit ``v``'s weights give a
    predicted predecessor whose best matching unit ``s`` yields the guess ``(s, a, v)``, the RBF
    planner's guessed link; with forward networks ``(u, a, bmu(predict(w_u)))``.
    """
    weights = np.asarray(som.weights_, dtype=np.float64)
    units = np.arange(weights.shape[0], dtype=np.int64)
    cfg = getattr(predictor, "config", None)
    forward = getattr(cfg, "direction", "backward") == "forward"
    rows = []
    for action in range(n_actions):
        pred = np.asarray(predictor.predict(action, weights), dtype=np.float64)
        if pred.shape != weights.shape:
            raise InputError(
                f"the predictor returned shape {pred.shape} for {weights.shape} perceptions "
                f"(action {action})"
            )
        other = np.asarray(som.bmu(pred), dtype=np.int64).reshape(-1)
        a = np.full(units.size, action)
        rows.append(
            np.column_stack([units, a, other]) if forward else np.column_stack([other, a, units])
        )
    out = np.concatenate(rows)
    return out[out[:, 0] != out[:, 2]]


class CountedPlanner(Planner):
    """Minimise the expected number of actions to the goal unit over the counted links.

    The defaults of ``prior`` to ``max_sweeps`` are ``[planner.counted]``'s
    (:class:`~subsymbolic.config.CountedPlannerConfig`), whose fields have these names:
    ``CountedPlanner(som, links, predictor, **config.planner.counted.model_dump())``.

    Parameters
    ----------
    som
        The trained self-organising map.
    links
        The observed action-links with their counts.
    predictor
        The perception predictor; with ``unobserved="rbf"`` it fills the pairs never observed
        (``None``: nothing is filled).
    prior
        Dirichlet pseudo-count of "no progress" (see the module docstring).
    unobserved
        ``"rbf"``: fill unobserved pairs from the predictor; ``"omit"``: leave them out
        (``counted_known`` always omits).
    use_counts
        ``False`` for the count-free model (each distinct link once, self-links ignored);
        ``None``: the class's (``uncounted``: ``False``).
    guess_weight
        Observations a guessed outcome is worth.
    dead_end_cost
        Expected actions charged for a unit with no known way to the goal.
    tolerance, max_sweeps
        Value-iteration stopping rule.
    cache_goals
        How many goals' value functions are kept (the goal of a run never changes).

    Notes
    -----
    A plan is the greedy policy's first action (ties broken by the run's Generator) followed by
    the most probable outcome of each policy action, up to the goal: the agent executes the first
    action and replans. The first step is ``guessed`` when its pair was filled by the predictor.
    No plan (``None``) when the model knows no chain of outcomes from the start to the goal.

    Examples
    --------
    >>> import numpy as np
    >>> from subsymbolic.perception.som import SelfOrganisingMap
    >>> ring = SelfOrganisingMap(rows=1, cols=4)  # the grid is all it reads
    >>> # action 1 reaches unit 2 directly but once only; action 0 has been reliable
    >>> links = ActionLinks.from_units(
    ...     [0, 0, 0, 1, 1, 1, 0, 0], [0, 0, 0, 0, 0, 0, 1, 1], [1, 1, 1, 2, 2, 2, 2, 3], n_units=4)
    >>> planner = CountedPlanner(ring, links)
    >>> plan = planner.plan_units(0, 2, np.random.default_rng(0))
    >>> plan.actions, [s.target for s in plan.steps]
    ((0, 0), [1, 2])
    """

    name = "counted"
    use_counts_default = True
    unobserved_default: Unobserved | None = None

    def __init__(
        self,
        som: PerceptionMap,
        links: ActionLinks,
        predictor: PerceptionPredictorLike | None = None,
        *,
        prior: float = _COUNTED.prior,
        unobserved: Unobserved = _COUNTED.unobserved,
        use_counts: bool | None = None,
        guess_weight: float = _COUNTED.guess_weight,
        dead_end_cost: float = _COUNTED.dead_end_cost,
        tolerance: float = _COUNTED.tolerance,
        max_sweeps: int = _COUNTED.max_sweeps,
        cache_goals: int = 32,
    ) -> None:
        super().__init__(som, links)
        if self.unobserved_default is not None:
            unobserved = self.unobserved_default
        if unobserved not in ("rbf", "omit"):
            raise InputError(f"unobserved must be 'rbf' or 'omit', got {unobserved!r}")
        if not (np.isfinite(dead_end_cost) and dead_end_cost > 0):
            raise InputError(f"dead_end_cost must be a positive number, got {dead_end_cost!r}")
        self.predictor = predictor
        self.prior = prior
        self.unobserved: Unobserved = unobserved
        self.use_counts = self.use_counts_default if use_counts is None else bool(use_counts)
        self.guess_weight = guess_weight
        self.dead_end_cost = float(dead_end_cost)
        self.tolerance = float(tolerance)
        self.max_sweeps = int(max_sweeps)
        self.cache_goals = max(1, int(cache_goals))
        guesses = None
        if unobserved == "rbf" and predictor is not None:
            guesses = rbf_guesses(som, predictor, links.n_actions)
        self.model = TransitionModel(
            links,
            prior,
            use_counts=self.use_counts,
            guesses=guesses,
            guess_weight=guess_weight,
        )
        self._cache: OrderedDict[int, tuple[NDArray[np.float64], NDArray[np.bool_]]] = (
            OrderedDict()
        )
        self.last_sweeps = 0
        self._buf = np.empty((self.n_units, 3), dtype=np.int64)

    def values(self, goal: int) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Expected actions to ``goal`` from every unit, and which units reach it (cached)."""
        goal = int(goal)
        hit = self._cache.get(goal)
        if hit is not None:
            self._cache.move_to_end(goal)
            return hit
        values, reached, self.last_sweeps = solve_values(
            self.model,
            goal,
            dead_end_cost=self.dead_end_cost,
            tol=self.tolerance,
            max_sweeps=self.max_sweeps,
        )
        values.setflags(write=False)
        reached.setflags(write=False)
        self._cache[goal] = (values, reached)
        if len(self._cache) > self.cache_goals:
            self._cache.popitem(last=False)
        return values, reached

    def q_values(self, goal: int, unit: int) -> NDArray[np.float64]:
        """Expected actions to ``goal`` of each action at ``unit`` (``inf``: no outcome)."""
        values, _ = self.values(goal)
        return self.model.q_values(values, unit)

    def _plan_units(self, start: int, goal: int, rng: np.random.Generator) -> Plan | None:
        values, reached = self.values(goal)
        if not reached[start]:
            return None
        m = self.model
        q = m.q_values(values, start)
        ties = np.empty(m.n_actions, dtype=np.int64)
        n_ties = int(_best_actions(q, ties))
        if n_ties == 0:
            return None
        action = int(ties[rng.integers(n_ties)]) if n_ties > 1 else int(ties[0])
        buf = self._buf
        n = int(
            _follow(
                start, action, goal, m.n_actions, m.indptr, m.target, m.prob, m.step_cost,
                values, reached, buf,
            )
        )
        guessed = m.guessed
        n_a = m.n_actions
        steps = tuple(
            PlanStep(s, a, t, bool(guessed[s * n_a + a])) for s, a, t in buf[:n].tolist()
        )
        return Plan(steps, start, goal, 0)


class CountedKnownPlanner(CountedPlanner):
    """:class:`CountedPlanner` over the observed pairs only (unobserved pairs left out)."""

    name = "counted_known"
    unobserved_default = "omit"


class UncountedPlanner(CountedPlanner):
    """:class:`CountedPlanner` without the counts: each distinct link once, self-links ignored.

    What the paper's de-duplicated links know, with the same prior, fill and objective: the
    difference to ``counted`` is what the counts are worth.
    """

    name = "uncounted"
    use_counts_default = False
