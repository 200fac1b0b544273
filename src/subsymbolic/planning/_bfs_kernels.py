"""Numba kernels of the planners' breadth-first searches: scent levels, climbs and meetings.

:func:`bfs_level` expands one level of a breadth-first search over a CSR index; every search of
the planners is built from it: the scent of :func:`spread` (backwards from the goals), both halves
of the bidirectional replan :func:`path`, the stages of :func:`staged_path` (the RBF planner) and
the counted planners' lower bound :func:`lower_bound`. :func:`descend` climbs a scent one level
per link, picking among equally strong links with a SplitMix64 stream (:func:`seed`,
:func:`pick`).

Every kernel is ``@numba.njit(cache=True)``, and every kernel they call is in this file: Numba
checks a cached kernel against its own source file only, so a kernel calling one in another file
would keep running the old code after that file changed. The Python interfaces are in
:mod:`subsymbolic.planning.diffusion` and :mod:`subsymbolic.planning.counted`.
"""

from __future__ import annotations

import numba
import numpy as np

# SplitMix64 constants (Steele, Lea & Flood 2014), as uint64 so Numba keeps the arithmetic exact.
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S11, _S27, _S30, _S31 = np.uint64(11), np.uint64(27), np.uint64(30), np.uint64(31)
_TWO53 = 9007199254740992.0


@numba.njit(cache=True)
def seed(u: float) -> np.uint64:  # pragma: no cover - compiled
    """A SplitMix64 state from a uniform draw in [0, 1)."""
    return np.uint64(u * _TWO53)


@numba.njit(cache=True)
def pick(state: np.uint64, c: int | np.int64) -> tuple[np.uint64, int]:  # pragma: no cover
    """Advance the SplitMix64 ``state``; a uniform index in ``0 .. c-1``.

    Callers count ``c`` from ``np.int64(0)``: from a literal ``0`` Numba would also compile
    this function for the literal type while it types the caller's loop.
    """
    state = state + _GOLDEN
    z = state
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    z = z ^ (z >> _S31)
    k = int(float(z >> _S11) / _TWO53 * c)
    if k >= c:
        k = int(c) - 1
    return state, k


@numba.njit(cache=True)
def bfs_level(
    indptr: np.ndarray,
    neighbour: np.ndarray,
    queue: np.ndarray,
    lo: int,
    hi: int,
    dist: np.ndarray,
    level: int,
    meet: np.ndarray | None,
    whole_level: bool,
) -> tuple[int, bool]:  # pragma: no cover - compiled
    """Expand the frontier ``queue[lo:hi]`` (the units at ``level``) by one level.

    Every neighbour ``v = neighbour[j]`` of a frontier unit ``x`` (``indptr[x] <= j <
    indptr[x + 1]``) with ``dist[v] < 0`` gets ``dist[v] = level + 1`` and is appended to the
    queue at ``hi, hi + 1, ...``. A neighbour with ``meet[v] >= 0`` is a *meeting* (a unit the
    other side of a bidirectional search has reached, or a stop unit); with ``whole_level`` the
    level is finished all the same, otherwise the expansion ends at the first meeting (after
    appending that unit). ``meet`` ``None`` looks for no meeting (Numba drops the test).

    Returns ``(n, met)``: the queue now ends at ``n``; whether a meeting was seen.

    Examples
    --------
    Links 0->1, 0->2, 2->3 as an out-index, from unit 0:

    >>> indptr, target = np.array([0, 2, 2, 3, 3]), np.array([1, 2, 3])
    >>> dist, queue = np.array([0, -1, -1, -1]), np.array([0, 0, 0, 0])
    >>> bfs_level(indptr, target, queue, 0, 1, dist, 0, None, True)
    (3, False)
    >>> dist.tolist(), queue[:3].tolist()
    ([0, 1, 1, -1], [0, 1, 2])
    """
    n = hi
    met = False
    for qi in range(lo, hi):
        x = queue[qi]
        for j in range(indptr[x], indptr[x + 1]):
            v = neighbour[j]
            if dist[v] < 0:
                dist[v] = level + 1
                queue[n] = v
                n += 1
            if meet is not None and meet[v] >= 0:
                met = True
                if not whole_level:
                    return n, True
    return n, met


@numba.njit(cache=True)
def spread(
    in_indptr: np.ndarray,
    in_source: np.ndarray,
    goals: np.ndarray,
    stop_mark: np.ndarray,
    steps: np.ndarray,
    queue: np.ndarray,
) -> tuple[int, int]:  # pragma: no cover - compiled
    """Backward BFS from ``goals``; ``steps`` must be all -1 on entry.

    ``stop_mark[u]`` is 0 on the stop units, -1 elsewhere. Returns ``(n_scented, hit)``: the
    scented units are ``queue[:n_scented]`` in scent order; ``hit`` is the length of the shortest
    path (>= 1 link) from a stop unit to a goal, or -1. The level in which a link out of a stop
    unit is first followed is finished, then the spread stops.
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
        n, found = bfs_level(in_indptr, in_source, queue, head, end, steps, level, stop_mark, True)
        head = end
        if found:
            return n, level + 1
        level += 1
    return n, -1


@numba.njit(cache=True)
def descend(
    steps: np.ndarray,
    out_indptr: np.ndarray,
    out_target: np.ndarray,
    at: int,
    length: int,
    state: np.uint64,
    path: np.ndarray,
    offset: int,
) -> tuple[np.uint64, bool]:  # pragma: no cover - compiled
    """Climb the scent ``length`` links from ``at``, link ids into ``path[offset:]``.

    At each unit the links to units with ``steps == remaining - 1`` are the candidates, in
    out-index order; the SplitMix64 ``state`` picks one. Returns the advanced state and whether
    every unit had a candidate (``length`` matches the scent).
    """
    for i in range(length):
        want = length - i - 1
        lo = out_indptr[at]
        hi = out_indptr[at + 1]
        c = np.int64(0)
        for j in range(lo, hi):
            if steps[out_target[j]] == want:
                c += 1
        if c == 0:
            return state, False
        state, k = pick(state, c)
        for j in range(lo, hi):
            if steps[out_target[j]] == want:
                if k == 0:
                    path[offset + i] = j
                    at = out_target[j]
                    break
                k -= 1
    return state, True


@numba.njit(cache=True)
def climb(
    steps: np.ndarray,
    out_indptr: np.ndarray,
    out_target: np.ndarray,
    start: int,
    length: int,
    u: float,
    path: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """:func:`descend` from ``start`` with the stream seeded by ``u``; the hops, or -1."""
    _, ok = descend(steps, out_indptr, out_target, start, length, seed(u), path, 0)
    return length if ok else -1


@numba.njit(cache=True)
def reset(steps: np.ndarray, queue: np.ndarray, n: int) -> None:  # pragma: no cover - compiled
    """``steps[queue[:n]] = -1``."""
    for i in range(n):
        steps[queue[i]] = -1


@numba.njit(cache=True)
def best_starts(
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


@numba.njit(cache=True)
def path(
    graph: np.ndarray, n: int, m: int, work: np.ndarray, goal: int, start: int, u: float
) -> int:  # pragma: no cover - compiled
    """One replan between two units (``start != goal``) over the packed buffers of a Searcher.

    ``graph`` holds ``in_indptr | out_indptr | in_source | out_target`` (int32), ``work`` holds
    ``steps | fwd | good | back_queue | fwd_queue | path`` (int32, ``n`` each); ``steps`` and
    ``fwd`` are all -1 and ``good`` all 0 on entry and on return. Returns the path length (link
    ids in the path slot) or -1.

    The scent (backward search from the goal) and a forward search from the start expand level
    by level, the smaller frontier first, until they meet. With the backward levels complete up
    to ``kb`` and the forward ones up to ``kf`` at the first meeting, the shortest path has
    ``d = kb + kf + 1`` links. Of the path ``v_0 = start, ..., v_d = goal``, the units past
    ``v_kf`` have ``steps <= kb`` and the climb reads their scent as usual. A forward unit ``t``
    at forward level ``i + 1 <= kf`` is a link of the climb from ``v_i`` exactly when it lies on
    a shortest path (then ``steps[t] == d - i - 1``); ``good`` marks those units, computed from
    the forward frontier (a link into scent level ``kb``) back to the start. The candidates at
    every step, in out-index order, are therefore those of the full scent, and the same stream
    picks the same links as :func:`climb` on the output of :func:`spread`.

    (A unit reached by both searches is a meeting whether the link that shows it is new or
    not; the first time both have reached a unit, :func:`bfs_level` sees it as a new one.)
    """
    in_indptr = graph[0 : n + 1]
    out_indptr = graph[n + 1 : 2 * n + 2]
    in_source = graph[2 * n + 2 : 2 * n + 2 + m]
    out_target = graph[2 * n + 2 + m : 2 * n + 2 + 2 * m]
    steps = work[0:n]
    fwd = work[n : 2 * n]
    good = work[2 * n : 3 * n]
    qb = work[3 * n : 4 * n]
    qf = work[4 * n : 5 * n]
    links = work[5 * n : 6 * n]

    steps[goal] = 0
    qb[0] = goal
    nb = 1
    fwd[start] = 0
    qf[0] = start
    nf = 1
    kb = 0
    kf = 0
    b_lo, b_hi, f_lo, f_hi = 0, 1, 0, 1
    met = False
    while b_hi > b_lo and f_hi > f_lo:
        if b_hi - b_lo <= f_hi - f_lo:
            nb, met = bfs_level(in_indptr, in_source, qb, b_lo, b_hi, steps, kb, fwd, False)
            if met:
                break
            b_lo, b_hi = b_hi, nb
            kb += 1
        else:
            nf, met = bfs_level(out_indptr, out_target, qf, f_lo, f_hi, fwd, kf, steps, False)
            if met:
                break
            f_lo, f_hi = f_hi, nf
            kf += 1

    d = -1
    if met:
        d = kb + kf + 1
        if kf > 0:
            for qi in range(f_lo, f_hi):  # forward frontier: a link into scent level kb
                x = qf[qi]
                for j in range(out_indptr[x], out_indptr[x + 1]):
                    if steps[out_target[j]] == kb:
                        good[x] = 1
                        break
            for qi in range(f_lo - 1, -1, -1):  # earlier levels: a link to a good unit
                x = qf[qi]
                want = fwd[x] + 1
                for j in range(out_indptr[x], out_indptr[x + 1]):
                    t = out_target[j]
                    if fwd[t] == want and good[t] == 1:
                        good[x] = 1
                        break
        state = seed(u)
        at = start
        for i in range(kf):  # forward part: units one level on that lie on a shortest path
            lo = out_indptr[at]
            hi = out_indptr[at + 1]
            c = np.int64(0)
            for j in range(lo, hi):
                t = out_target[j]
                if fwd[t] == i + 1 and good[t] == 1:
                    c += 1
            state, k = pick(state, c)
            for j in range(lo, hi):
                t = out_target[j]
                if fwd[t] == i + 1 and good[t] == 1:
                    if k == 0:
                        links[i] = j
                        at = t
                        break
                    k -= 1
        descend(steps, out_indptr, out_target, at, d - kf, state, links, kf)  # the scented part
    reset(steps, qb, nb)
    for i in range(nf):
        fwd[qf[i]] = -1
        good[qf[i]] = 0
    return d


@numba.njit(cache=True)
def stable_order(values: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """``np.argsort(values, kind="stable")`` of a non-empty array of small non-negative ints.

    A counting sort: the same permutation as NumPy's stable sort (equal values keep their
    order), in time linear in the length plus the value range, and much cheaper to compile
    than Numba's merge sort.
    """
    n = values.shape[0]
    lo = values[0]
    hi = values[0]
    for i in range(1, n):
        v = values[i]
        if v < lo:
            lo = v
        elif v > hi:
            hi = v
    start = np.zeros(hi - lo + 2, dtype=np.int64)  # start[k]: where value lo + k goes first
    for i in range(n):
        start[values[i] - lo + 1] += 1
    for k in range(1, start.shape[0]):
        start[k] += start[k - 1]
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = values[i] - lo
        order[start[k]] = i
        start[k] += 1
    return order


@numba.njit(cache=True)
def staged_path(
    n: int,
    in_indptr: np.ndarray,
    in_source: np.ndarray,
    guess_source: np.ndarray,
    out_indptr: np.ndarray,
    out_target: np.ndarray,
    out_guessed: np.ndarray,
    work: np.ndarray,
    goal: int,
    start: int,
    u: float,
) -> tuple[int, int]:  # pragma: no cover - compiled
    """A staged scent search with guessed links (the RBF planner, see
    :class:`~subsymbolic.planning.diffusion.StagedSearcher`).

    ``in_indptr``/``in_source`` index the known links by target; ``guess_source[w, a]`` is the
    guessed source of the link labelled ``a`` into ``w`` (-1: none); ``out_*`` index the known
    and guessed links together by source, ``out_guessed`` marking the guessed ones. ``work``
    holds ``steps | active | tent | seeds | queue | path`` (int32, ``n`` each); ``steps`` and
    ``tent`` are all -1 and ``active`` all 0 on entry and on return.

    Stage 0 spreads the scent from the goal over the known links. When it stalls, every scented
    unit not yet *active* becomes active: each of its guessed sources that is not scented yet is
    seeded with ``steps`` one more than the unit's. Stage ``k`` spreads from those seeds over the
    known links, level by level (a seed enters at its own level, so ``steps`` stays the length
    of the shortest chain of known and active guessed links to the goal); when it stalls, the
    units it scented become active, and so on, until the start is scented or a stall scents
    nothing new. The plan climbs from the start to units one step nearer, over known links where
    there are any, else over guessed links into active units (one SplitMix64 stream seeded by
    ``u`` picks among equals, in out-index order).

    Returns ``(length, stages)``: the path length (link ids in the path slot) or -1, and how
    many stalls were bridged by guesses.
    """
    steps = work[0:n]
    active = work[n : 2 * n]
    tent = work[2 * n : 3 * n]
    seeds = work[3 * n : 4 * n]
    queue = work[4 * n : 5 * n]
    links = work[5 * n : 6 * n]
    n_actions = guess_source.shape[1]

    nq = 0  # scented units, queue[0:nq]
    n_active = 0  # queue[0:n_active] are active
    seeds[0] = goal
    tent[goal] = 0
    ns = 1
    stage = 0
    found = False
    while ns > 0:
        lv = np.empty(ns, dtype=np.int32)
        for i in range(ns):
            lv[i] = tent[seeds[i]]
        order = stable_order(lv)
        si = 0
        level = lv[order[0]]
        lo = nq
        while True:
            while si < ns and lv[order[si]] == level:
                x = seeds[order[si]]
                si += 1
                tent[x] = -1
                if steps[x] < 0:
                    steps[x] = level
                    queue[nq] = x
                    nq += 1
            hi = nq
            if steps[start] >= 0:
                found = True
                break
            if hi == lo:
                if si >= ns:
                    break
                level = lv[order[si]]
                continue
            nq, _ = bfs_level(in_indptr, in_source, queue, lo, hi, steps, level, None, True)
            lo = hi
            level += 1
        for i in range(si, ns):  # seeds left when the start was found
            tent[seeds[order[i]]] = -1
        if found:
            break
        # the scent stalled: every newly scented unit gets its guessed links
        ns = 0
        for qi in range(n_active, nq):
            w = queue[qi]
            active[w] = 1
            for a in range(n_actions):
                s = guess_source[w, a]
                if s >= 0 and steps[s] < 0:
                    if tent[s] < 0:
                        seeds[ns] = s
                        ns += 1
                        tent[s] = steps[w] + 1
                    elif steps[w] + 1 < tent[s]:
                        tent[s] = steps[w] + 1
        n_active = nq
        if ns > 0:
            stage += 1

    d = -1
    if found:
        d = steps[start]
        state = seed(u)
        at = start
        for i in range(d):
            want = d - i - 1
            lo = out_indptr[at]
            hi = out_indptr[at + 1]
            c = np.int64(0)
            for j in range(lo, hi):
                if out_guessed[j] == 0 and steps[out_target[j]] == want:
                    c += 1
            pick_guess = c == 0
            if pick_guess:
                for j in range(lo, hi):
                    t = out_target[j]
                    if out_guessed[j] != 0 and active[t] == 1 and steps[t] == want:
                        c += 1
            if c == 0:  # cannot happen: every scented unit has a link one step nearer
                d = -1
                break
            state, k = pick(state, c)
            for j in range(lo, hi):
                t = out_target[j]
                ok = steps[t] == want
                if pick_guess:
                    ok = ok and out_guessed[j] != 0 and active[t] == 1
                else:
                    ok = ok and out_guessed[j] == 0
                if ok:
                    if k == 0:
                        links[i] = j
                        at = t
                        break
                    k -= 1
    for i in range(nq):
        x = queue[i]
        steps[x] = -1
        active[x] = 0
    return d, stage


@numba.njit(cache=True)
def lower_bound(
    goal: int,
    rev_indptr: np.ndarray,
    rev_src: np.ndarray,
    order: np.ndarray,
    dist: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """Breadth-first search backwards from ``goal`` (the counted planners' lower bound).

    Fills ``dist`` (links on the shortest chain to ``goal``, -1 where unreached) and ``order``
    (the reached units, nearest first); returns how many units were reached.
    """
    dist[:] = -1
    dist[goal] = 0
    order[0] = goal
    lo, hi, level = 0, 1, 0
    while hi > lo:
        n, _ = bfs_level(rev_indptr, rev_src, order, lo, hi, dist, level, None, True)
        lo, hi = hi, n
        level += 1
    return hi
