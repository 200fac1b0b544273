"""The action space layer: action-links between perceptual clusters (paper, 2.1-2.2, Fig. 1).

Every perception-action-perception triple of the exploration enters the action space layer as a
directed *action-link* ``(unit_before, action, unit_after)`` between two units of the
self-organising map. Duplicates are removed "to avoid searching a path more than once"; how often
each link was observed is kept as data (``count``) but plays no part in the search.

A triple whose two perceptions fall on the same unit is a *self-link*. It carries no plan (the
scent never spreads from a unit to itself), so self-links are kept apart, in ``self_unit``,
``self_action`` and ``self_count``, and are not part of the search graph.

The links are stored as flat sorted arrays plus two compressed sparse row (CSR) indexes, so the
scent diffusion of :mod:`subsymbolic.planning.diffusion` runs over plain integer arrays:

* by target (``in_indptr``, ``in_source``, ``in_action``, ``in_link``): the links *into* a unit,
  followed backwards by the scent;
* by source (``out_indptr``, ``out_target``, ``out_action``): the links *out of* a unit, followed
  forwards when the plan is read off the scent. Because the link arrays are sorted by
  ``(source, action, target)``, position ``j`` of the out-index is link ``j`` itself.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from subsymbolic.actions import N_ACTIONS
from subsymbolic.errors import InputError
from subsymbolic.protocols import PerceptionMap

__all__ = ["ActionLinks"]

IntArray = NDArray[np.int32]
CountArray = NDArray[np.int64]

_LINK_KEYS = ("source", "action", "target", "count")
_SELF_KEYS = ("self_unit", "self_action", "self_count")


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _as_index_array(
    values: ArrayLike, name: str, path: str | os.PathLike[str] | None
) -> NDArray[np.int64]:
    """A 1-D int64 copy of ``values``; non-integer or non-1-D input raises InputError."""
    arr = np.asarray(values)
    if arr.ndim != 1:
        raise InputError(f"{name} must be a 1-D array, got shape {arr.shape}", path)
    if arr.size == 0:
        return np.zeros(0, dtype=np.int64)
    if arr.dtype.kind not in "iu":  # (timedelta64 counts as an integer to np.issubdtype)
        if (
            arr.dtype.kind == "f"
            and np.all(np.isfinite(arr))
            and np.all(arr == np.round(arr))
            and np.all(np.abs(arr) < 2.0**63)
        ):
            return arr.astype(np.int64)
        raise InputError(f"{name} must hold integers, got dtype {arr.dtype}", path)
    return arr.astype(np.int64)


def _check_range(
    arr: NDArray[np.int64], upper: int, name: str, path: str | os.PathLike[str] | None
) -> None:
    if arr.size and (arr.min() < 0 or arr.max() >= upper):
        bad = int(arr[(arr < 0) | (arr >= upper)][0])
        raise InputError(f"{name} holds {bad}, outside the range 0..{upper - 1}", path)


def _csr(keys: NDArray[np.int64], n: int) -> NDArray[np.int64]:
    """Row pointer of a CSR index over ``n`` rows for the (not necessarily sorted) row ``keys``."""
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(keys, minlength=n), out=indptr[1:])
    return indptr


class ActionLinks:
    """The deduplicated set of action-links ``(unit_before, action, unit_after)``.

    Build it with :meth:`from_units`, :meth:`from_experience` or :meth:`from_arrays`; the
    constructor expects already unique links and is meant for those.

    Parameters
    ----------
    source, action, target
        Unique links, one per position (any order; they are sorted by ``(source, action, target)``).
    count
        How often each link was observed (``>= 0``; guessed links have count 0).
    n_units
        Number of map units; unit ids are ``0 .. n_units - 1``.
    n_actions
        Number of actions; action ids are ``0 .. n_actions - 1``.
    guessed
        Which links were guessed rather than observed (default: none).
    self_unit, self_action, self_count
        Unique self-links ``(unit, action, unit)`` and their counts (default: none).
    path
        File the arrays came from, named in error messages.

    Attributes
    ----------
    source, action, target : ndarray of int32
        The links, sorted by ``(source, action, target)``; self-links excluded.
    count : ndarray of int64
        Observations per link.
    guessed : ndarray of bool
        ``True`` for links added by :meth:`with_extra` (e.g. by the RBF planner).
    in_indptr, in_source, in_action, in_link : ndarray
        CSR index by target: the links into unit ``u`` are ``in_link[in_indptr[u]:in_indptr[u+1]]``
        with sources ``in_source[...]`` and actions ``in_action[...]``.
    out_indptr, out_target, out_action : ndarray
        CSR index by source: the links out of unit ``u`` are positions
        ``out_indptr[u]:out_indptr[u+1]`` of ``out_target`` / ``out_action`` (which are ``target``
        / ``action`` themselves, as the links are sorted by source).
    self_unit, self_action : ndarray of int32
        Unique self-links, sorted by ``(unit, action)``.
    self_count : ndarray of int64
        Observations per self-link.

    Examples
    --------
    >>> links = ActionLinks.from_units([0, 0, 1, 2, 2], [0, 0, 2, 1, 3], [1, 1, 2, 2, 0], n_units=3)
    >>> links.n_links, links.n_self_links, links.count.tolist()
    (3, 1, [2, 1, 1])
    >>> links.units_without_incoming().tolist()
    []
    """

    def __init__(
        self,
        source: ArrayLike,
        action: ArrayLike,
        target: ArrayLike,
        count: ArrayLike,
        n_units: int,
        *,
        n_actions: int = N_ACTIONS,
        guessed: ArrayLike | None = None,
        self_unit: ArrayLike | None = None,
        self_action: ArrayLike | None = None,
        self_count: ArrayLike | None = None,
        path: str | os.PathLike[str] | None = None,
    ) -> None:
        n_units = int(n_units)
        n_actions = int(n_actions)
        if n_units < 1:
            raise InputError(f"n_units must be at least 1, got {n_units}", path)
        if n_actions < 1:
            raise InputError(f"n_actions must be at least 1, got {n_actions}", path)
        src = _as_index_array(source, "source", path)
        act = _as_index_array(action, "action", path)
        tgt = _as_index_array(target, "target", path)
        cnt = _as_index_array(count, "count", path)
        if guessed is None:
            gss = np.zeros(src.size, dtype=np.bool_)
        else:
            gss = np.asarray(guessed)
            if gss.ndim != 1 or gss.dtype != np.bool_:
                raise InputError(
                    f"guessed must be a 1-D bool array, got {gss.dtype} of shape {gss.shape}", path
                )
        lengths = {"source": src.size, "action": act.size, "target": tgt.size}
        lengths.update(count=cnt.size, guessed=gss.size)
        if len(set(lengths.values())) != 1:
            raise InputError(f"link arrays differ in length: {lengths}", path)
        _check_range(src, n_units, "source", path)
        _check_range(tgt, n_units, "target", path)
        _check_range(act, n_actions, "action", path)
        if cnt.size and cnt.min() < 0:
            raise InputError("count holds a negative value", path)
        if np.any(src == tgt):
            raise InputError("self-links belong in self_unit/self_action, not in the links", path)

        s_unit = _as_index_array(np.zeros(0) if self_unit is None else self_unit, "self_unit", path)
        s_act = _as_index_array(
            np.zeros(0) if self_action is None else self_action, "self_action", path
        )
        s_cnt = _as_index_array(
            np.zeros(0) if self_count is None else self_count, "self_count", path
        )
        self_lengths = {"self_unit": s_unit.size, "self_action": s_act.size}
        self_lengths["self_count"] = s_cnt.size
        if len(set(self_lengths.values())) != 1:
            raise InputError(f"self-link arrays differ in length: {self_lengths}", path)
        _check_range(s_unit, n_units, "self_unit", path)
        _check_range(s_act, n_actions, "self_action", path)
        if s_cnt.size and s_cnt.min() < 0:
            raise InputError("self_count holds a negative value", path)

        key = (src * n_actions + act) * n_units + tgt
        order = np.argsort(key, kind="stable")
        if key.size > 1 and np.any(np.diff(key[order]) == 0):
            raise InputError("the links hold duplicates", path)
        self_key = s_unit * n_actions + s_act
        self_order = np.argsort(self_key, kind="stable")
        if self_key.size > 1 and np.any(np.diff(self_key[self_order]) == 0):
            raise InputError("the self-links hold duplicates", path)

        self.n_units = n_units
        self.n_actions = n_actions
        self.source: IntArray = _readonly(src[order].astype(np.int32))
        self.action: IntArray = _readonly(act[order].astype(np.int32))
        self.target: IntArray = _readonly(tgt[order].astype(np.int32))
        self.count: CountArray = _readonly(cnt[order])
        self.guessed: NDArray[np.bool_] = _readonly(gss[order].copy())
        self.self_unit: IntArray = _readonly(s_unit[self_order].astype(np.int32))
        self.self_action: IntArray = _readonly(s_act[self_order].astype(np.int32))
        self.self_count: CountArray = _readonly(s_cnt[self_order])

        self.out_indptr: NDArray[np.int64] = _readonly(_csr(src, n_units))
        self.out_target: IntArray = self.target
        self.out_action: IntArray = self.action
        by_target = np.argsort(self.target, kind="stable")
        self.in_indptr: NDArray[np.int64] = _readonly(_csr(tgt, n_units))
        self.in_source: IntArray = _readonly(self.source[by_target])
        self.in_action: IntArray = _readonly(self.action[by_target])
        self.in_link: NDArray[np.int64] = _readonly(by_target.astype(np.int64))

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_units(
        cls,
        before_units: ArrayLike,
        actions: ArrayLike,
        after_units: ArrayLike,
        n_units: int,
        n_actions: int = N_ACTIONS,
    ) -> ActionLinks:
        """Links from the units of each triple's two perceptions.

        Parameters
        ----------
        before_units, actions, after_units
            One entry per perception-action-perception triple: the unit of the perception before
            the action, the action id, the unit of the perception after it.
        n_units
            Number of map units.
        n_actions
            Number of actions (4 in the paper).

        Returns
        -------
        ActionLinks
            Unique links with their counts; triples with ``before == after`` become self-links.

        Examples
        --------
        >>> links = ActionLinks.from_units([3, 3, 1], [1, 1, 0], [1, 1, 1], n_units=4)
        >>> links.source.tolist(), links.target.tolist(), links.count.tolist()
        ([3], [1], [2])
        >>> links.self_unit.tolist(), links.self_count.tolist()
        ([1], [1])
        """
        before = _as_index_array(before_units, "before_units", None)
        act = _as_index_array(actions, "actions", None)
        after = _as_index_array(after_units, "after_units", None)
        if not before.size == act.size == after.size:
            raise InputError(
                f"before_units, actions and after_units differ in length "
                f"({before.size}, {act.size}, {after.size})"
            )
        n_units = int(n_units)
        n_actions = int(n_actions)
        if n_units < 1 or n_actions < 1:
            raise InputError(f"n_units and n_actions must be at least 1 ({n_units}, {n_actions})")
        _check_range(before, n_units, "before_units", None)
        _check_range(after, n_units, "after_units", None)
        _check_range(act, n_actions, "actions", None)

        is_self = before == after
        key = (before[~is_self] * n_actions + act[~is_self]) * n_units + after[~is_self]
        ukey, cnt = np.unique(key, return_counts=True)
        tgt = ukey % n_units
        rest = ukey // n_units
        skey, scnt = np.unique(before[is_self] * n_actions + act[is_self], return_counts=True)
        return cls(
            rest // n_actions,
            rest % n_actions,
            tgt,
            cnt,
            n_units,
            n_actions=n_actions,
            self_unit=skey // n_actions,
            self_action=skey % n_actions,
            self_count=scnt,
        )

    @classmethod
    def from_experience(
        cls,
        before: ArrayLike,
        action: ArrayLike,
        after: ArrayLike,
        som: PerceptionMap,
        n_actions: int = N_ACTIONS,
    ) -> ActionLinks:
        """Links from raw perception-action-perception triples and a trained map.

        Parameters
        ----------
        before, after
            Perceptions before and after each action, shape ``(N, n_features)``.
        action
            Action ids, shape ``(N,)``.
        som
            A trained self-organising map (``rows``, ``cols``, ``bmu``).
        n_actions
            Number of actions.

        Returns
        -------
        ActionLinks

        Examples
        --------
        >>> import numpy as np
        >>> from subsymbolic.perception.som import SelfOrganisingMap
        >>> weights = [[0.0], [1.0], [2.0]]  # a 1x3 map whose units are the values 0, 1, 2
        >>> line = SelfOrganisingMap.from_arrays({"weights": weights, "grid_shape": [1, 3]})
        >>> b = np.array([[0.0], [1.1]]); a = np.array([0, 0]); f = np.array([[1.0], [1.9]])
        >>> links = ActionLinks.from_experience(b, a, f, line)
        >>> list(zip(links.source.tolist(), links.target.tolist()))
        [(0, 1), (1, 2)]
        """
        b = np.asarray(before, dtype=np.float64)
        f = np.asarray(after, dtype=np.float64)
        act = _as_index_array(action, "action", None)
        if b.ndim != 2 or f.shape != b.shape:
            raise InputError(
                "before and after must be 2-D arrays of the same shape, "
                f"got {b.shape} and {f.shape}"
            )
        if act.size != b.shape[0]:
            raise InputError(f"action has {act.size} entries for {b.shape[0]} triples")
        n_units = int(som.rows) * int(som.cols)
        if b.shape[0] == 0:
            empty = np.zeros(0, dtype=np.int64)
            return cls.from_units(empty, empty, empty, n_units, n_actions)
        both = np.asarray(som.bmu(np.concatenate([b, f])), dtype=np.int64).reshape(-1)
        n = b.shape[0]
        return cls.from_units(both[:n], act, both[n:], n_units, n_actions)

    @classmethod
    def from_arrays(
        cls,
        d: Mapping[str, np.ndarray],
        n_units: int,
        path: str | os.PathLike[str] | None = None,
        *,
        n_actions: int = N_ACTIONS,
    ) -> ActionLinks:
        """Rebuild links saved with :meth:`to_arrays`, validating everything.

        Parameters
        ----------
        d
            Arrays ``source``, ``action``, ``target``, ``count`` and optionally ``guessed``,
            ``self_unit``, ``self_action``, ``self_count``.
        n_units
            Number of map units the links must fit.
        path
            File the arrays came from, named in error messages.
        n_actions
            Number of actions.

        Returns
        -------
        ActionLinks

        Raises
        ------
        InputError
            A missing array, indices out of range, negative counts, arrays of different lengths,
            duplicate links or self-links among the links.

        Examples
        --------
        >>> links = ActionLinks.from_units([0, 1], [0, 1], [1, 0], n_units=2)
        >>> ActionLinks.from_arrays(links.to_arrays(), n_units=2).n_links
        2
        """
        missing = [k for k in _LINK_KEYS if k not in d]
        if missing:
            raise InputError(f"missing link arrays: {', '.join(missing)}", path)
        present_self = [k for k in _SELF_KEYS if k in d]
        if present_self and len(present_self) != len(_SELF_KEYS):
            raise InputError(
                f"self-link arrays must come together: {', '.join(_SELF_KEYS)}", path
            )
        return cls(
            d["source"],
            d["action"],
            d["target"],
            d["count"],
            n_units,
            n_actions=n_actions,
            guessed=d.get("guessed"),
            self_unit=d.get("self_unit"),
            self_action=d.get("self_action"),
            self_count=d.get("self_count"),
            path=path,
        )

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The links as plain arrays (for :func:`subsymbolic.io.atomic_save_npz`).

        Examples
        --------
        >>> sorted(ActionLinks.from_units([0], [0], [1], n_units=2).to_arrays())
        ['action', 'count', 'guessed', 'self_action', 'self_count', 'self_unit', 'source', 'target']
        """
        return {
            "source": np.array(self.source),
            "action": np.array(self.action),
            "target": np.array(self.target),
            "count": np.array(self.count),
            "guessed": np.array(self.guessed),
            "self_unit": np.array(self.self_unit),
            "self_action": np.array(self.self_action),
            "self_count": np.array(self.self_count),
        }

    def with_extra(self, links: ArrayLike) -> ActionLinks:
        """A new link set with additional, guessed links.

        Parameters
        ----------
        links
            Rows ``(source, action, target)``, shape ``(K, 3)``. Self-links among them are dropped
            (they carry no plan); so are links already present (an observed link stays observed)
            and repeats.

        Returns
        -------
        ActionLinks
            The same observed links and self-links, plus the new links with ``guessed = True`` and
            ``count = 0``.

        Examples
        --------
        >>> links = ActionLinks.from_units([0], [0], [1], n_units=3)
        >>> more = links.with_extra([[2, 1, 0], [0, 0, 1], [2, 2, 2]])
        >>> more.n_links, more.guessed.tolist()
        (2, [False, True])
        """
        extra = np.asarray(links)
        if extra.size == 0:
            extra = extra.reshape(0, 3)
        if extra.ndim != 2 or extra.shape[1] != 3:
            raise InputError(f"extra links must have shape (K, 3), got {extra.shape}")
        src = _as_index_array(extra[:, 0], "extra source", None)
        act = _as_index_array(extra[:, 1], "extra action", None)
        tgt = _as_index_array(extra[:, 2], "extra target", None)
        _check_range(src, self.n_units, "extra source", None)
        _check_range(tgt, self.n_units, "extra target", None)
        _check_range(act, self.n_actions, "extra action", None)
        keep = src != tgt
        n_u, n_a = self.n_units, self.n_actions
        new_key = np.unique((src[keep] * n_a + act[keep]) * n_u + tgt[keep])
        old_key = (self.source.astype(np.int64) * n_a + self.action) * n_u + self.target
        new_key = new_key[~np.isin(new_key, old_key)]
        return ActionLinks(
            np.concatenate([self.source, new_key // n_u // n_a]),
            np.concatenate([self.action, new_key // n_u % n_a]),
            np.concatenate([self.target, new_key % n_u]),
            np.concatenate([self.count, np.zeros(new_key.size, dtype=np.int64)]),
            n_u,
            n_actions=n_a,
            guessed=np.concatenate([self.guessed, np.ones(new_key.size, dtype=np.bool_)]),
            self_unit=self.self_unit,
            self_action=self.self_action,
            self_count=self.self_count,
        )

    # ------------------------------------------------------------------ views

    @property
    def n_links(self) -> int:
        """Number of unique links in the search (observed and guessed; self-links excluded)."""
        return int(self.source.size)

    @property
    def n_guessed(self) -> int:
        """Number of guessed links."""
        return int(np.count_nonzero(self.guessed))

    @property
    def n_self_links(self) -> int:
        """Number of unique self-links ``(unit, action, unit)``, kept out of the search."""
        return int(self.self_unit.size)

    @property
    def n_observations(self) -> int:
        """Number of triples the links were built from (self-links included)."""
        return int(self.count.sum() + self.self_count.sum())

    @property
    def in_degree(self) -> NDArray[np.int64]:
        """Links into each unit, shape ``(n_units,)`` (self-links excluded)."""
        return np.diff(self.in_indptr)

    @property
    def out_degree(self) -> NDArray[np.int64]:
        """Links out of each unit, shape ``(n_units,)`` (self-links excluded)."""
        return np.diff(self.out_indptr)

    def units_without_incoming(self) -> NDArray[np.int64]:
        """Sorted units that no link of the search points to (the RBF planner's gaps).

        Examples
        --------
        >>> ActionLinks.from_units([0, 1], [0, 0], [1, 1], n_units=3).units_without_incoming()
        array([0, 2])
        """
        return np.flatnonzero(self.in_degree == 0)

    def __repr__(self) -> str:
        return (
            f"ActionLinks(n_units={self.n_units}, n_links={self.n_links}, "
            f"n_guessed={self.n_guessed}, n_self_links={self.n_self_links})"
        )
