"""Scent diffusion over the action-links and plan extraction by climbing the scent (paper, 2.2).

An imaginary *scent* is placed on the goal unit(s). In every iteration it spreads backwards along
every link that points to a scented unit, so after ``k`` iterations exactly the units from which
the goal can be reached with ``k`` actions or fewer are scented. The scent decays by one with
every step it travels; this module stores it as ``steps[u]``, the iteration at which unit ``u``
was first scented (``0`` on the goals, ``-1`` where it never arrived). A smaller ``steps`` is a
stronger scent, and ``steps[u]`` is the length of the shortest chain of links from ``u`` to a goal.
One iteration is one frontier of a breadth-first search run backwards from the goals.

The spread stops after the iteration in which it first follows a link out of a *stop* unit (the
start unit(s)): then a complete path from a start to a goal is known, and the iteration is
finished so that every start with a path of that length is found. A stop unit that is itself a
goal does not stop the spread at once (a plan needs at least one action); it counts as reached
when a link leads from it into the scented set. Without stop units the scent spreads until it
stops spreading.

The plan is read off by *climbing* the scent from the start: at each unit take a link to a unit
with the strongest scent, i.e. one with ``steps == steps[current] - 1``, choosing uniformly among
such links with one uniform draw of the run's :class:`numpy.random.Generator` per step, until a
goal (``steps == 0``) is reached.

The kernels are Numba functions over plain arrays (the CSR indexes of
:class:`~subsymbolic.planning.links.ActionLinks`); :func:`scent` and :func:`climb` are the
allocating conveniences, :class:`Searcher` keeps its work buffers across the replans of a run.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from subsymbolic.errors import InputError
from subsymbolic.planning.links import ActionLinks

__all__ = ["Searcher", "climb", "scent", "scent_steps"]

_UNSCENTED = np.int32(-1)


# ---------------------------------------------------------------------------------- kernels


@numba.njit(cache=True)
def _spread(
    in_indptr: np.ndarray,
    in_source: np.ndarray,
    goals: np.ndarray,
    stop_mask: np.ndarray,
    steps: np.ndarray,
    queue: np.ndarray,
) -> tuple[int, int]:  # pragma: no cover - compiled
    """Backward BFS from ``goals``; ``steps`` must be all -1 on entry.

    Returns ``(n_scented, hit)``: the scented units are ``queue[:n_scented]`` in scent order;
    ``hit`` is the length of the shortest path (>= 1 link) from a stop unit to a goal, or -1.
    """
    n = 0
    for g in goals:
        if steps[g] < 0:
            steps[g] = 0
            queue[n] = g
            n += 1
    head = 0
    level = 0
    while head < n:
        end = n
        found = False
        while head < end:
            u = queue[head]
            head += 1
            for j in range(in_indptr[u], in_indptr[u + 1]):
                s = in_source[j]
                if stop_mask[s]:
                    found = True
                if steps[s] < 0:
                    steps[s] = level + 1
                    queue[n] = s
                    n += 1
        if found:
            return n, level + 1
        level += 1
    return n, -1


@numba.njit(cache=True)
def _spread_pair(
    in_indptr: np.ndarray,
    in_source: np.ndarray,
    goal: int,
    start: int,
    steps: np.ndarray,
    queue: np.ndarray,
) -> tuple[int, int]:  # pragma: no cover - compiled
    """:func:`_spread` for one goal and one start unit (``start != goal``), exiting at the start.

    Once the start is scented the path length is known and nothing else of the iteration matters
    for a single start, so the search returns at once.
    """
    steps[goal] = 0
    queue[0] = goal
    n = 1
    head = 0
    while head < n:
        u = queue[head]
        head += 1
        d = steps[u] + 1
        for j in range(in_indptr[u], in_indptr[u + 1]):
            s = in_source[j]
            if steps[s] < 0:
                steps[s] = d
                queue[n] = s
                n += 1
                if s == start:
                    return n, d
    return n, -1


@numba.njit(cache=True)
def _climb(
    steps: np.ndarray,
    out_indptr: np.ndarray,
    out_target: np.ndarray,
    start: int,
    length: int,
    draws: np.ndarray,
    path: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """Climb the scent ``length`` steps from ``start``; link ids into ``path``. Returns the hops.

    Hop ``i`` uses ``draws[i]`` (uniform in [0, 1)) to choose among the links to units with
    ``steps == remaining - 1``. Returns -1 if some unit has no such link (not a valid scent).
    """
    u = start
    remaining = length
    for i in range(length):
        want = remaining - 1
        lo = out_indptr[u]
        hi = out_indptr[u + 1]
        c = 0
        for j in range(lo, hi):
            if steps[out_target[j]] == want:
                c += 1
        if c == 0:
            return -1
        k = int(draws[i] * c)
        if k >= c:
            k = c - 1
        for j in range(lo, hi):
            if steps[out_target[j]] == want:
                if k == 0:
                    path[i] = j
                    u = out_target[j]
                    break
                k -= 1
        remaining = want
    return length


@numba.njit(cache=True)
def _reset(steps: np.ndarray, queue: np.ndarray, n: int) -> None:  # pragma: no cover - compiled
    for i in range(n):
        steps[queue[i]] = -1


@numba.njit(cache=True)
def _best_starts(
    steps: np.ndarray,
    out_indptr: np.ndarray,
    out_target: np.ndarray,
    stops: np.ndarray,
    hit: int,
    out: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """Stop units with a path of exactly ``hit`` (>= 1) links to a goal, into ``out``."""
    n = 0
    for s in stops:
        ok = steps[s] == hit
        if not ok and steps[s] == 0:
            for j in range(out_indptr[s], out_indptr[s + 1]):
                if steps[out_target[j]] == hit - 1:
                    ok = True
                    break
        if ok:
            out[n] = s
            n += 1
    return n


# ---------------------------------------------------------------------------------- helpers


def _index_array(values: ArrayLike, name: str, dtype: type, n_units: int | None) -> np.ndarray:
    arr = np.ascontiguousarray(np.asarray(values).reshape(-1))
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        raise InputError(f"{name} must hold integers, got dtype {arr.dtype}")
    arr = arr.astype(dtype, copy=False)
    if n_units is not None and arr.size and (arr.min() < 0 or arr.max() >= n_units):
        raise InputError(f"{name} holds a unit outside 0..{n_units - 1}")
    return arr


def _check_csr(indptr: np.ndarray, indices: np.ndarray, n_units: int, name: str) -> None:
    if indptr.size != n_units + 1:
        raise InputError(f"{name}_indptr must have n_units + 1 = {n_units + 1} entries")
    if indptr[0] != 0 or indptr[-1] != indices.size or np.any(np.diff(indptr) < 0):
        raise InputError(f"{name}_indptr is not a valid CSR row pointer for {indices.size} links")


# ---------------------------------------------------------------------------------- public API


def scent(
    in_indptr: ArrayLike,
    in_source: ArrayLike,
    n_units: int,
    goal_units: ArrayLike,
    stop_units: ArrayLike | None = None,
) -> NDArray[np.int32]:
    """Spread the scent backwards from the goal unit(s) and return its step count per unit.

    Parameters
    ----------
    in_indptr, in_source
        CSR index of the links by target: the sources of the links into unit ``u`` are
        ``in_source[in_indptr[u]:in_indptr[u + 1]]`` (see
        :attr:`~subsymbolic.planning.links.ActionLinks.in_indptr`).
    n_units
        Number of map units.
    goal_units
        One goal unit or several (multi-source spread; all get ``steps == 0``).
    stop_units
        Start unit(s). The spread stops after the first iteration that follows a link out of any
        of them; ``None`` spreads until the scent stops spreading.

    Returns
    -------
    ndarray of int32, shape (n_units,)
        ``steps[u]``: the iteration at which ``u`` was scented (the length of its shortest path
        to a goal), ``0`` on the goals, ``-1`` where the scent did not arrive. Scent strength
        decays by one per step, so the smallest ``steps`` is the strongest scent.

    Examples
    --------
    Links 0->1, 1->2, 3->2 (so the in-index of unit 2 holds sources 1 and 3):

    >>> in_indptr = [0, 0, 1, 3, 3]
    >>> in_source = [0, 1, 3]
    >>> scent(in_indptr, in_source, 4, goal_units=2).tolist()
    [2, 1, 0, 1]
    >>> scent(in_indptr, in_source, 4, goal_units=2, stop_units=3).tolist()
    [-1, 1, 0, 1]
    """
    n_units = int(n_units)
    indptr = _index_array(in_indptr, "in_indptr", np.int64, None)
    source = _index_array(in_source, "in_source", np.int32, n_units)
    _check_csr(indptr, source, n_units, "in")
    goals = _index_array(goal_units, "goal_units", np.int32, n_units)
    stop_mask = np.zeros(n_units, dtype=np.bool_)
    if stop_units is not None:
        stop_mask[_index_array(stop_units, "stop_units", np.int32, n_units)] = True
    steps = np.full(n_units, _UNSCENTED, dtype=np.int32)
    queue = np.empty(n_units, dtype=np.int32)
    _spread(indptr, source, goals, stop_mask, steps, queue)
    return steps


#: The name used in ``docs/architecture.md``.
scent_steps = scent


def climb(
    steps: ArrayLike,
    out_indptr: ArrayLike,
    out_target: ArrayLike,
    out_action: ArrayLike,
    start: int,
    rng: np.random.Generator,
    length: int | None = None,
) -> list[tuple[int, int, int]] | None:
    """Read the plan off the scent: follow the strongest scent from ``start`` to a goal.

    Parameters
    ----------
    steps
        Scent steps from :func:`scent`.
    out_indptr, out_target, out_action
        CSR index of the links by source (see
        :attr:`~subsymbolic.planning.links.ActionLinks.out_indptr`).
    start
        The unit to climb from.
    rng
        The run's Generator; one uniform draw per step picks among equally strong links.
    length
        Number of links to climb; default ``steps[start]``. Give it to leave a start that is
        itself a goal (``steps == 0``) through a path of that length.

    Returns
    -------
    list of (source, action, target) or None
        The action-links from ``start`` to a goal unit (empty if ``start`` is a goal and no
        ``length`` is given); ``None`` if the scent never reached ``start``.

    Examples
    --------
    >>> import numpy as np
    >>> out_indptr, out_target, out_action = [0, 1, 2, 2, 3], [1, 2, 2], [0, 3, 1]
    >>> steps = scent([0, 0, 1, 3, 3], [0, 1, 3], 4, goal_units=2)
    >>> climb(steps, out_indptr, out_target, out_action, 0, np.random.default_rng(0))
    [(0, 0, 1), (1, 3, 2)]
    """
    st = np.ascontiguousarray(np.asarray(steps), dtype=np.int32)
    n_units = st.size
    indptr = _index_array(out_indptr, "out_indptr", np.int64, None)
    target = _index_array(out_target, "out_target", np.int32, n_units)
    action = _index_array(out_action, "out_action", np.int32, None)
    _check_csr(indptr, target, n_units, "out")
    if action.size != target.size:
        raise InputError("out_action and out_target differ in length")
    start = int(start)
    if not 0 <= start < n_units:
        raise InputError(f"start unit {start} is outside 0..{n_units - 1}")
    if length is None:
        length = int(st[start])
        if length < 0:
            return None
    length = int(length)
    if length < 0:
        raise InputError(f"length must not be negative, got {length}")
    draws = rng.random(length)
    path = np.empty(length, dtype=np.int64)
    if _climb(st, indptr, target, start, length, draws, path) < 0:
        return None
    out = []
    u = start
    for j in path.tolist():
        t = int(target[j])
        out.append((u, int(action[j]), t))
        u = t
    return out


class Searcher:
    """Scent search with work buffers reused across replans (one per link set).

    The scent array is kept at ``-1`` between searches and only the scented entries are reset
    afterwards, so a search costs time in proportion to the part of the graph it scents, not to
    the number of units.

    Parameters
    ----------
    n_units
        Number of map units.
    in_indptr, in_source
        CSR index of the links by target.
    out_indptr, out_target
        CSR index of the links by source.

    Examples
    --------
    >>> import numpy as np
    >>> from subsymbolic.planning.links import ActionLinks
    >>> links = ActionLinks.from_units([0, 1, 3], [0, 3, 1], [1, 2, 2], n_units=4)
    >>> s = Searcher.from_links(links)
    >>> s.path(0, 2, np.random.default_rng(0)).tolist()  # link ids; links 0->1 and 1->2
    [0, 1]
    """

    def __init__(
        self,
        n_units: int,
        in_indptr: ArrayLike,
        in_source: ArrayLike,
        out_indptr: ArrayLike,
        out_target: ArrayLike,
    ) -> None:
        self.n_units = int(n_units)
        self.in_indptr = _index_array(in_indptr, "in_indptr", np.int64, None)
        self.in_source = _index_array(in_source, "in_source", np.int32, self.n_units)
        self.out_indptr = _index_array(out_indptr, "out_indptr", np.int64, None)
        self.out_target = _index_array(out_target, "out_target", np.int32, self.n_units)
        _check_csr(self.in_indptr, self.in_source, self.n_units, "in")
        _check_csr(self.out_indptr, self.out_target, self.n_units, "out")
        self.steps = np.full(self.n_units, _UNSCENTED, dtype=np.int32)
        self._queue = np.empty(self.n_units, dtype=np.int32)
        self._stop_mask = np.zeros(self.n_units, dtype=np.bool_)
        self._path = np.empty(self.n_units, dtype=np.int64)
        self._n_scented = 0

    @classmethod
    def from_links(cls, links: ActionLinks) -> Searcher:
        """A searcher over an :class:`~subsymbolic.planning.links.ActionLinks`."""
        return cls(
            links.n_units, links.in_indptr, links.in_source, links.out_indptr, links.out_target
        )

    def clear(self) -> None:
        """Reset the scent of the last search (all ``steps`` back to -1)."""
        _reset(self.steps, self._queue, self._n_scented)
        self._n_scented = 0

    def path(self, start: int, goal: int, rng: np.random.Generator) -> NDArray[np.int64] | None:
        """Shortest path from ``start`` to ``goal`` as out-index link ids, or ``None``.

        One replan: the scent spreads from ``goal`` until it reaches ``start`` (early exit), the
        plan is climbed with one draw of ``rng`` per step, and the scent is cleared. Draws and
        result are those of :func:`scent` followed by :func:`climb`.

        Parameters
        ----------
        start, goal
            Units (``0 <= unit < n_units``; not checked here, for speed).
        rng
            The run's Generator.

        Returns
        -------
        ndarray of int64 or None
            Link ids ``j`` (``out_target[j]``, ... of the link set), empty if ``start == goal``.
        """
        if start == goal:
            return np.zeros(0, dtype=np.int64)
        self.clear()
        n, hit = _spread_pair(
            self.in_indptr, self.in_source, goal, start, self.steps, self._queue
        )
        self._n_scented = n
        if hit < 0:
            self.clear()
            return None
        draws = rng.random(hit)
        _climb(self.steps, self.out_indptr, self.out_target, start, hit, draws, self._path)
        self.clear()
        return self._path[:hit].copy()

    def spread(self, goal_units: ArrayLike, stop_units: ArrayLike | None = None) -> int:
        """Spread the scent from several goals towards several starts; keep it in :attr:`steps`.

        Parameters
        ----------
        goal_units
            Goal unit(s).
        stop_units
            Start unit(s); ``None`` for a full spread.

        Returns
        -------
        int
            The length (>= 1) of the shortest path from any stop unit to a goal, or -1. The
            scent stays in :attr:`steps` until :meth:`clear` or the next search.
        """
        self.clear()
        goals = _index_array(goal_units, "goal_units", np.int32, self.n_units)
        stops = (
            np.zeros(0, dtype=np.int32)
            if stop_units is None
            else _index_array(stop_units, "stop_units", np.int32, self.n_units)
        )
        self._stop_mask[stops] = True
        try:
            n, hit = _spread(
                self.in_indptr, self.in_source, goals, self._stop_mask, self.steps, self._queue
            )
        finally:
            self._stop_mask[stops] = False
        self._n_scented = n
        return int(hit)

    def best_starts(self, stop_units: ArrayLike, length: int) -> NDArray[np.int32]:
        """Those of ``stop_units`` with a path of ``length`` links to a goal (after :meth:`spread`).

        Returns them sorted, without repeats.
        A stop unit that is itself a goal qualifies through a link into a unit with
        ``steps == length - 1``.
        """
        stops = np.unique(_index_array(stop_units, "stop_units", np.int32, self.n_units))
        out = np.empty(stops.size, dtype=np.int32)
        n = _best_starts(self.steps, self.out_indptr, self.out_target, stops, int(length), out)
        return out[:n]

    def climb(
        self, start: int, length: int, rng: np.random.Generator
    ) -> NDArray[np.int64] | None:
        """Climb the current scent ``length`` links from ``start``; link ids, or ``None``."""
        draws = rng.random(int(length))
        if _climb(
            self.steps, self.out_indptr, self.out_target, int(start), int(length), draws,
            self._path,
        ) < 0:
            return None
        return self._path[: int(length)].copy()
