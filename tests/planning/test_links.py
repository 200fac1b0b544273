"""ActionLinks: deduplication, counts, self-links, CSR indexes, (de)serialisation, validation."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from planning_helpers import grid_som

from subsymbolic.errors import InputError
from subsymbolic.io import atomic_save_npz, load_npz
from subsymbolic.planning import ActionLinks


@st.composite
def triples(draw: st.DrawFn) -> tuple[int, list[int], list[int], list[int]]:
    n_units = draw(st.integers(1, 12))
    n = draw(st.integers(0, 60))
    unit = st.integers(0, n_units - 1)
    before = draw(st.lists(unit, min_size=n, max_size=n))
    actions = draw(st.lists(st.integers(0, 3), min_size=n, max_size=n))
    after = draw(st.lists(unit, min_size=n, max_size=n))
    return n_units, before, actions, after


@settings(max_examples=150, deadline=None)
@given(triples())
def test_links_are_the_unique_triples_with_their_counts(
    data: tuple[int, list[int], list[int], list[int]],
) -> None:
    n_units, before, actions, after = data
    links = ActionLinks.from_units(before, actions, after, n_units)
    expected = Counter(
        (b, a, f) for b, a, f in zip(before, actions, after, strict=True) if b != f
    )
    expected_self = Counter(
        (b, a) for b, a, f in zip(before, actions, after, strict=True) if b == f
    )
    got = list(
        zip(links.source.tolist(), links.action.tolist(), links.target.tolist(), strict=True)
    )
    assert got == sorted(expected)  # unique and sorted by (source, action, target)
    assert dict(zip(got, links.count.tolist(), strict=True)) == expected
    got_self = list(zip(links.self_unit.tolist(), links.self_action.tolist(), strict=True))
    assert got_self == sorted(expected_self)
    assert dict(zip(got_self, links.self_count.tolist(), strict=True)) == expected_self
    assert links.n_links == len(expected) and links.n_self_links == len(expected_self)
    assert links.n_observations == len(before)
    assert not links.guessed.any()

    # CSR by target: the links into u, with their sources and actions.
    for u in range(n_units):
        lo, hi = links.in_indptr[u], links.in_indptr[u + 1]
        ids = links.in_link[lo:hi]
        assert sorted(ids.tolist()) == np.flatnonzero(links.target == u).tolist()
        assert links.in_source[lo:hi].tolist() == links.source[ids].tolist()
        assert links.in_action[lo:hi].tolist() == links.action[ids].tolist()
        # CSR by source: positions are link ids.
        lo, hi = links.out_indptr[u], links.out_indptr[u + 1]
        assert np.all(links.source[lo:hi] == u)
        assert links.out_target[lo:hi].tolist() == links.target[lo:hi].tolist()
        assert links.out_action[lo:hi].tolist() == links.action[lo:hi].tolist()
    assert links.out_indptr[-1] == links.in_indptr[-1] == links.n_links
    assert links.in_degree.tolist() == [
        sum(t == u for (_, _, t) in expected) for u in range(n_units)
    ]
    assert links.out_degree.tolist() == [
        sum(s == u for (s, _, _) in expected) for u in range(n_units)
    ]
    assert links.units_without_incoming().tolist() == [
        u for u in range(n_units) if not any(t == u for (_, _, t) in expected)
    ]


def test_self_links_stay_out_of_the_search() -> None:
    links = ActionLinks.from_units([2, 2, 2, 0], [1, 1, 3, 0], [2, 2, 2, 2], n_units=3)
    assert links.n_links == 1 and links.source.tolist() == [0]
    assert links.self_unit.tolist() == [2, 2] and links.self_action.tolist() == [1, 3]
    assert links.self_count.tolist() == [2, 1]
    assert links.in_degree.tolist() == [0, 0, 1]
    assert links.out_degree.tolist() == [1, 0, 0]
    # unit 2 only has self-links pointing to itself: for the search it has no incoming links
    only_self = ActionLinks.from_units([1, 0], [0, 0], [1, 0], n_units=2)
    assert only_self.units_without_incoming().tolist() == [0, 1]


def test_arrays_are_read_only_and_typed() -> None:
    links = ActionLinks.from_units([0, 1], [0, 2], [1, 0], n_units=2)
    for name in ("source", "action", "target", "in_source", "in_action", "out_target"):
        assert getattr(links, name).dtype == np.int32
    for name in ("count", "self_count", "in_indptr", "out_indptr"):
        assert getattr(links, name).dtype == np.int64
    with pytest.raises(ValueError):
        links.source[0] = 1


def test_from_experience_uses_the_map() -> None:
    som = grid_som(2, 2)  # unit u has weights (u, ..., u)
    before = np.array([[0.1] * 16, [0.9] * 16, [2.2] * 16, [3.0] * 16])
    after = np.array([[1.2] * 16, [1.1] * 16, [2.4] * 16, [0.0] * 16])
    links = ActionLinks.from_experience(before, [3, 3, 1, 0], after, som)
    assert list(zip(links.source.tolist(), links.target.tolist(), strict=True)) == [(0, 1), (3, 0)]
    assert links.count.tolist() == [1, 1]
    assert links.self_unit.tolist() == [1, 2] and links.self_count.tolist() == [1, 1]
    empty = ActionLinks.from_experience(np.zeros((0, 16)), [], np.zeros((0, 16)), som)
    assert empty.n_links == 0 and empty.n_units == 4
    with pytest.raises(InputError, match="same shape"):
        ActionLinks.from_experience(before, [0] * 4, after[:3], som)
    with pytest.raises(InputError, match="entries"):
        ActionLinks.from_experience(before, [0] * 3, after, som)


def test_round_trip_through_npz(tmp_path) -> None:  # type: ignore[no-untyped-def]
    links = ActionLinks.from_units([0, 0, 1, 2, 3], [0, 0, 1, 2, 3], [1, 1, 2, 2, 0], 5)
    links = links.with_extra([[4, 1, 0]])
    path = atomic_save_npz(tmp_path / "links.npz", links.to_arrays())
    back = ActionLinks.from_arrays(load_npz(path), n_units=5, path=path)
    for key, value in links.to_arrays().items():
        np.testing.assert_array_equal(getattr(back, key), value)
        assert getattr(back, key).dtype == value.dtype
    np.testing.assert_array_equal(back.in_indptr, links.in_indptr)
    assert back.n_guessed == 1


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"source": np.array([0, 7])}, "outside the range"),
        ({"target": np.array([-1, 0])}, "outside the range"),
        ({"action": np.array([0, 4])}, "outside the range"),
        ({"count": np.array([1, -2])}, "negative"),
        ({"count": np.array([1, 1, 1])}, "differ in length"),
        ({"guessed": np.array([True])}, "differ in length"),
        ({"guessed": np.array([1, 0])}, "bool"),
        ({"source": np.array([0.5, 1.0])}, "integers"),
        ({"source": np.zeros((2, 1), dtype=np.int64)}, "1-D"),
        ({"source": np.array([0, 0]), "target": np.array([1, 1]), "action": np.array([2, 2])},
         "duplicates"),
        ({"target": np.array([0, 0])}, "self-links"),
        ({"self_count": np.array([-1])}, "negative"),
        ({"self_unit": np.array([9])}, "outside the range"),
        ({"self_unit": np.array([1, 1]), "self_action": np.array([0, 0]),
          "self_count": np.array([1, 1])}, "duplicates"),
    ],
)
def test_from_arrays_rejects_bad_arrays(change: dict[str, np.ndarray], message: str) -> None:
    good = ActionLinks.from_units([0, 1, 2], [0, 1, 0], [1, 0, 2], n_units=3).to_arrays()
    good.update(change)
    with pytest.raises(InputError, match=message) as info:
        ActionLinks.from_arrays(good, n_units=3, path="model/links.npz")
    assert info.value.path == "model/links.npz"


def test_from_arrays_rejects_missing_arrays() -> None:
    d = ActionLinks.from_units([0], [0], [1], n_units=2).to_arrays()
    del d["count"]
    with pytest.raises(InputError, match="missing link arrays: count"):
        ActionLinks.from_arrays(d, n_units=2)
    d = ActionLinks.from_units([0], [0], [1], n_units=2).to_arrays()
    del d["self_count"]
    with pytest.raises(InputError, match="come together"):
        ActionLinks.from_arrays(d, n_units=2)
    # guessed and the self-link arrays are optional
    minimal = {k: d[k] for k in ("source", "action", "target", "count")}
    assert ActionLinks.from_arrays(minimal, n_units=2).n_links == 1
    with pytest.raises(InputError, match="outside the range"):
        ActionLinks.from_arrays(minimal, n_units=1)


def test_from_units_validation() -> None:
    with pytest.raises(InputError, match="differ in length"):
        ActionLinks.from_units([0, 1], [0], [1, 0], n_units=2)
    with pytest.raises(InputError, match="after_units holds 5"):
        ActionLinks.from_units([0], [0], [5], n_units=2)
    with pytest.raises(InputError, match="actions holds 4"):
        ActionLinks.from_units([0], [4], [1], n_units=2)
    assert ActionLinks.from_units([0], [4], [1], n_units=2, n_actions=5).n_links == 1
    with pytest.raises(InputError, match="at least 1"):
        ActionLinks.from_units([], [], [], n_units=0)


def test_with_extra_flags_guesses_and_keeps_observed_links() -> None:
    links = ActionLinks.from_units([0, 0, 1], [0, 0, 1], [1, 1, 1], n_units=3)
    more = links.with_extra(np.array([[2, 3, 0], [0, 0, 1], [2, 3, 0], [1, 2, 1], [1, 0, 2]]))
    rows = list(
        zip(more.source.tolist(), more.action.tolist(), more.target.tolist(), strict=True)
    )
    assert rows == [(0, 0, 1), (1, 0, 2), (2, 3, 0)]
    assert more.guessed.tolist() == [False, True, True]
    assert more.count.tolist() == [2, 0, 0]
    assert more.self_unit.tolist() == [1] and more.self_count.tolist() == [1]
    assert more.n_guessed == 2 and links.n_guessed == 0  # the original is untouched
    assert more.units_without_incoming().tolist() == []
    assert links.with_extra(np.zeros((0, 3), dtype=np.int64)).n_links == 1
    with pytest.raises(InputError, match=r"shape \(K, 3\)"):
        links.with_extra([[0, 1]])
    with pytest.raises(InputError, match="outside the range"):
        links.with_extra([[0, 1, 3]])
