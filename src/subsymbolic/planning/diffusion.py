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
with the strongest scent, i.e. one with ``steps == steps[current] - 1``, until a goal
(``steps == 0``) is reached. Ties are broken uniformly at random: one uniform draw of the run's
:class:`numpy.random.Generator` per climb seeds a SplitMix64 stream inside the kernel, whose next
value picks among the equally strong links at each step (so every climb costs the Generator
exactly one ``random()`` draw, whatever its length or outcome).

The kernels are Numba functions over plain arrays (the CSR indexes of
:class:`~subsymbolic.planning.links.ActionLinks`), in :mod:`subsymbolic.planning._bfs_kernels`
(one breadth-first level expansion, shared with the counted planners); :func:`scent` and
:func:`climb` are the
allocating conveniences. :class:`Searcher` keeps packed work buffers across the replans of a run,
and its :meth:`Searcher.path` computes the same plan as :func:`scent` followed by :func:`climb`
while scenting only what the climb reads (see there).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from subsymbolic.errors import InputError
from subsymbolic.planning import _bfs_kernels as kernels
from subsymbolic.planning.links import ActionLinks

__all__ = ["Searcher", "StagedSearcher", "climb", "scent"]

_UNSCENTED = np.int32(-1)
_INT32_MAX = np.iinfo(np.int32).max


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
    stop_mark = np.full(n_units, -1, dtype=np.int8)
    if stop_units is not None:
        stop_mark[_index_array(stop_units, "stop_units", np.int32, n_units)] = 0
    steps = np.full(n_units, _UNSCENTED, dtype=np.int32)
    queue = np.empty(n_units, dtype=np.int32)
    kernels.spread(indptr, source, goals, stop_mark, steps, queue)
    return steps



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
        The run's Generator; exactly one ``random()`` draw per call seeds the choices among
        equally strong links.
    length
        Number of links to climb; default ``steps[start]``. Give it to leave a start that is
        itself a goal (``steps == 0``) through a path of that length.

    Returns
    -------
    list of (source, action, target) or None
        The action-links from ``start`` to a goal unit (empty if ``start`` is a goal and no
        ``length`` is given); ``None`` if the scent never reached ``start`` (or gives no path of
        the requested ``length``).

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
    u = rng.random()  # exactly one draw per climb, whatever the outcome
    if length is None:
        length = int(st[start])
        if length < 0:
            return None
    length = int(length)
    if length < 0:
        raise InputError(f"length must not be negative, got {length}")
    path = np.empty(length, dtype=np.int64)
    if kernels.climb(st, indptr, target, start, length, u, path) < 0:
        return None
    out = []
    u = start
    for j in path.tolist():
        t = int(target[j])
        out.append((u, int(action[j]), t))
        u = t
    return out


def _replan_draw(rng: np.random.Generator, start: int, goal: int, n_units: int) -> float:
    """A replan's one ``random()`` draw (taken first, whatever follows), then the unit check."""
    u = rng.random()
    if not (0 <= start < n_units and 0 <= goal < n_units):
        raise InputError(f"start {start} or goal {goal} is outside 0..{n_units - 1}")
    return float(u)


class Searcher:
    """Scent search with work buffers reused across replans (one per link set).

    The graph and the work arrays are packed into two int32 buffers, so a replan is one Numba
    call with few arguments; the scent is kept at ``-1`` between searches and only the entries
    a search touched are reset, so a search costs time in proportion to what it scents, not to
    the number of units.

    Parameters
    ----------
    n_units
        Number of map units.
    in_indptr, in_source
        CSR index of the links by target.
    out_indptr, out_target
        CSR index of the links by source (link ids are positions in it).

    Attributes
    ----------
    steps : ndarray of int32, shape (n_units,)
        The scent of the last :meth:`spread` (all -1 after :meth:`clear` and :meth:`path`).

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
        n = self.n_units = int(n_units)
        if n < 1:
            raise InputError(f"n_units must be at least 1, got {n}")
        in_ptr = _index_array(in_indptr, "in_indptr", np.int64, None)
        in_src = _index_array(in_source, "in_source", np.int32, n)
        out_ptr = _index_array(out_indptr, "out_indptr", np.int64, None)
        out_tgt = _index_array(out_target, "out_target", np.int32, n)
        _check_csr(in_ptr, in_src, n, "in")
        _check_csr(out_ptr, out_tgt, n, "out")
        if in_src.size != out_tgt.size:
            raise InputError("the in- and out-indexes hold different numbers of links")
        m = self.n_links = int(in_src.size)
        if m > _INT32_MAX or 6 * n > _INT32_MAX:
            raise InputError(f"too large for the int32 search buffers ({n} units, {m} links)")
        self._graph = np.concatenate([in_ptr, out_ptr, in_src, out_tgt]).astype(np.int32)
        self._work = np.zeros(6 * n, dtype=np.int32)
        self._work[: 2 * n] = -1
        self.in_indptr = self._graph[0 : n + 1]
        self.out_indptr = self._graph[n + 1 : 2 * n + 2]
        self.in_source = self._graph[2 * n + 2 : 2 * n + 2 + m]
        self.out_target = self._graph[2 * n + 2 + m :]
        self.steps = self._work[0:n]
        self._queue = self._work[3 * n : 4 * n]
        self._path = self._work[5 * n : 6 * n]
        self._stop_mark = np.full(n, -1, dtype=np.int8)  # 0 on the stop units of a spread
        self._n_scented = 0

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle (and copy) as the constructor's arguments plus the work buffers' contents.

        The index and work arrays are views into two packed buffers that the kernels write
        through; pickled attribute by attribute, each view would come back as an array of its
        own, and the copy's kernels would write where its views do not read (stale paths).
        """
        graph = (self.in_indptr.copy(), self.in_source.copy(), self.out_indptr.copy(),
                 self.out_target.copy())
        state = {"work": self._work.copy(), "stop_mark": self._stop_mark.copy(),
                 "n_scented": self._n_scented}
        return (type(self), (self.n_units, *graph), state)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self._work[:] = state["work"]
        self._stop_mark[:] = state["stop_mark"]
        self._n_scented = int(state["n_scented"])

    @classmethod
    def from_links(cls, links: ActionLinks) -> Searcher:
        """A searcher over an :class:`~subsymbolic.planning.links.ActionLinks`."""
        return cls(
            links.n_units, links.in_indptr, links.in_source, links.out_indptr, links.out_target
        )

    def clear(self) -> None:
        """Reset the scent of the last :meth:`spread` (all ``steps`` back to -1)."""
        if self._n_scented:
            kernels.reset(self.steps, self._queue, self._n_scented)
            self._n_scented = 0

    def path(self, start: int, goal: int, rng: np.random.Generator) -> NDArray[np.int32] | None:
        """One replan: a shortest path from ``start`` to ``goal`` as link ids, or ``None``.

        The result is exactly that of :func:`scent` from ``goal`` (stopping at ``start``)
        followed by :func:`climb` from ``start`` with the same Generator state. To get there with
        less work, the scent meets a forward search from the start in the middle (each side
        expanding a whole level, the smaller frontier first), and only the scent the climb reads
        is computed (the proof is in the kernel's docstring; the tests compare both on random
        graphs).

        Parameters
        ----------
        start, goal
            Units, ``0 <= unit < n_units``.
        rng
            The run's Generator; every call takes exactly one ``random()`` draw.

        Returns
        -------
        ndarray of int32 or None
            Link ids (positions in the out-index), empty if ``start == goal``.
        """
        u = _replan_draw(rng, start, goal, self.n_units)
        if start == goal:
            return np.zeros(0, dtype=np.int32)
        if self._n_scented:
            self.clear()
        d = kernels.path(self._graph, self.n_units, self.n_links, self._work, goal, start, u)
        if d < 0:
            return None
        return self._path[:d].copy()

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

        Examples
        --------
        Links 0->2, 1->2, 2->3, 4->3; goals {3, 4}, starts {0, 1}:

        >>> import numpy as np
        >>> from subsymbolic.planning.links import ActionLinks
        >>> links = ActionLinks.from_units([0, 1, 2, 4], [0, 0, 1, 2], [2, 2, 3, 3], n_units=5)
        >>> s = Searcher.from_links(links)
        >>> length = s.spread([3, 4], [0, 1])
        >>> length, s.steps.tolist(), s.best_starts([0, 1], length).tolist()
        (2, [2, 2, 1, 0, 0], [0, 1])
        >>> s.climb(1, length, np.random.default_rng(0)).tolist()  # link ids: 1->2, 2->3
        [1, 2]
        >>> s.clear()
        """
        self.clear()
        goals = _index_array(goal_units, "goal_units", np.int32, self.n_units)
        stops = (
            np.zeros(0, dtype=np.int32)
            if stop_units is None
            else _index_array(stop_units, "stop_units", np.int32, self.n_units)
        )
        self._stop_mark[stops] = 0
        try:
            n, hit = kernels.spread(
                self.in_indptr, self.in_source, goals, self._stop_mark, self.steps, self._queue
            )
        finally:
            self._stop_mark[stops] = -1
        self._n_scented = n
        return int(hit)

    def best_starts(self, stop_units: ArrayLike, length: int) -> NDArray[np.int32]:
        """Those of ``stop_units`` with a path of ``length`` links to a goal (after :meth:`spread`).

        Returns them sorted, without repeats. A stop unit that is itself a goal qualifies through
        a link into a unit with ``steps == length - 1``.
        """
        stops = np.unique(_index_array(stop_units, "stop_units", np.int32, self.n_units))
        out = np.empty(stops.size, dtype=np.int32)
        n = kernels.best_starts(
            self.steps, self.out_indptr, self.out_target, stops, int(length), out
        )
        return out[:n]

    def climb(
        self, start: int, length: int, rng: np.random.Generator
    ) -> NDArray[np.int32] | None:
        """Climb the scent of the last :meth:`spread` ``length`` links from ``start``.

        Returns link ids, or ``None`` if the scent has no such path (as :func:`climb`).
        """
        length = int(length)
        path = np.empty(length, dtype=np.int32)
        if kernels.climb(
            self.steps, self.out_indptr, self.out_target, int(start), length, rng.random(), path
        ) < 0:
            return None
        return path


class StagedSearcher:
    """The RBF planner's search: known links first, guessed links stage by stage where it stalls.

    The scent spreads from the goal over the known links. When it stalls without reaching the
    start, every unit it has reached gets its guessed incoming links (one per action, made once
    by the caller: ``guess_source``), and the scent spreads on from their sources over the
    known links; when it stalls again, the units it reached in that stage get theirs, and so on,
    until the start is scented or a stall brings nothing new. So a plan uses a guessed link only
    where the known links give no way on, and ``steps`` of every unit is its distance to the
    goal over the known links and the guessed links of the units active at that stage. The
    plan climbs the scent from the start, over a known link where one leads a step nearer,
    else over a guessed one (ties: one Generator draw per search, as :class:`Searcher`).

    Parameters
    ----------
    links
        The known and the guessed links together (``links.guessed`` marks the guessed ones);
        link ids are positions in its out-index.
    guess_source
        ``(n_units, n_actions)`` ints: the source of the guessed link labelled ``a`` into unit
        ``w``, or -1 for none. Every entry ``>= 0`` must be a guessed link of ``links`` (or a
        known one with the same source, action and target).

    Attributes
    ----------
    last_stages : int
        How many stalls the last :meth:`path` bridged with guesses (0: known links only).

    Examples
    --------
    Known links 0->1 and 2->3; unit 2 is guessed to lead to unit 1 with action 1:

    >>> import numpy as np
    >>> from subsymbolic.planning.links import ActionLinks
    >>> known = ActionLinks.from_units([0, 2], [0, 0], [1, 3], n_units=4)
    >>> links = known.with_extra([[2, 1, 1]])
    >>> guess = np.full((4, 4), -1)
    >>> guess[1, 1] = 2
    >>> s = StagedSearcher(links, guess)
    >>> ids = s.path(2, 1, np.random.default_rng(0))
    >>> [(int(links.source[j]), int(links.target[j]), bool(links.guessed[j])) for j in ids]
    [(2, 1, True)]
    >>> s.last_stages
    1
    >>> s.path(0, 3, np.random.default_rng(0)) is None
    True
    """

    def __init__(self, links: ActionLinks, guess_source: ArrayLike) -> None:
        n = self.n_units = int(links.n_units)
        guess = np.asarray(guess_source)
        if guess.ndim != 2 or guess.shape[0] != n:
            raise InputError(
                f"guess_source must have shape (n_units={n}, n_actions), got {guess.shape}"
            )
        if guess.size and not np.issubdtype(guess.dtype, np.integer):
            raise InputError(f"guess_source must hold integers, got dtype {guess.dtype}")
        if guess.size and (guess.min() < -1 or guess.max() >= n):
            raise InputError(f"guess_source holds a unit outside -1..{n - 1}")
        if 6 * n > _INT32_MAX or links.n_links > _INT32_MAX:
            raise InputError(f"too large for the int32 search buffers ({n} units)")
        known = ~np.asarray(links.guessed, dtype=np.bool_)
        in_ptr = np.zeros(n + 1, dtype=np.int64)
        order = np.lexsort((links.source[known], links.target[known]))
        tgt_known = np.asarray(links.target[known], dtype=np.int64)[order]
        in_src = np.asarray(links.source[known], dtype=np.int32)[order]
        np.cumsum(np.bincount(tgt_known, minlength=n), out=in_ptr[1:])
        self._in_indptr = np.ascontiguousarray(in_ptr.astype(np.int32))
        self._in_source = np.ascontiguousarray(in_src)
        self._guess = np.ascontiguousarray(guess.astype(np.int32))
        self._out_indptr = np.ascontiguousarray(np.asarray(links.out_indptr).astype(np.int32))
        self._out_target = np.ascontiguousarray(np.asarray(links.out_target).astype(np.int32))
        self._out_guessed = np.ascontiguousarray(np.asarray(links.guessed).astype(np.int8))
        self._work = np.zeros(6 * n, dtype=np.int32)
        self._work[0:n] = -1
        self._work[2 * n : 3 * n] = -1
        self.last_stages = 0

    def path(self, start: int, goal: int, rng: np.random.Generator) -> NDArray[np.int32] | None:
        """A plan from ``start`` to ``goal`` as link ids of ``links``, or ``None``.

        Parameters, the one ``random()`` draw per call and the result are those of
        :meth:`Searcher.path`.
        """
        n = self.n_units
        u = _replan_draw(rng, start, goal, n)
        self.last_stages = 0
        if start == goal:
            return np.zeros(0, dtype=np.int32)
        d, stages = kernels.staged_path(
            n,
            self._in_indptr,
            self._in_source,
            self._guess,
            self._out_indptr,
            self._out_target,
            self._out_guessed,
            self._work,
            int(goal),
            int(start),
            u,
        )
        self.last_stages = int(stages)
        if d < 0:
            return None
        return self._work[5 * n : 5 * n + d].copy()
