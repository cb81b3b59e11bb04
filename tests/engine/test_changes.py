"""Changes: which rows of a value changed (all, none, an index array, or a span)."""

from __future__ import annotations

import numpy as np
import pytest

from nodegraph_morph.changes import Changes


def test_rows_are_sorted_unique_and_read_only():
    c = Changes.rows([5, 1, 5, 3])
    assert c.indices.tolist() == [1, 3, 5]
    assert not c.indices.flags.writeable
    assert c.count(10) == 3 and not c.is_all and not c.is_none


def test_rows_copy_what_they_are_given_unless_it_is_handed_over():
    given = np.array([1, 2, 3])
    kept = Changes.rows(given, assume_unique=True)
    assert kept.indices is not given and given.flags.writeable
    fresh = np.arange(4) + 1
    owned = Changes.rows(fresh, assume_unique=True, owned=True)
    assert owned.indices is fresh and not fresh.flags.writeable
    view = np.arange(10)[2:5]  # a view is never adopted: its base may change
    assert Changes.rows(view, assume_unique=True, owned=True).indices is not view


def test_empty_rows_and_empty_spans_are_none():
    assert Changes.rows([]).is_none
    assert Changes.span(4, 4).is_none and Changes.span(5, 2).is_none
    assert Changes.none().count(7) == 0


def test_a_span_is_its_rows_made_only_when_asked_for():
    c = Changes.span(3, 7)
    assert c.bounds == (3, 7) and c.count(100) == 4
    assert not c.is_all and not c.is_none
    assert c.indices.tolist() == [3, 4, 5, 6]
    assert c.indices is c.indices and not c.indices.flags.writeable
    assert c.resolve(100).tolist() == [3, 4, 5, 6]
    assert c == Changes.rows([3, 4, 5, 6]) and repr(c) == "Changes.span(3, 7)"
    assert Changes.rows([3, 4]).bounds is None and Changes.all().bounds is None


def test_all_resolves_to_every_row_and_has_no_index_array():
    c = Changes.all()
    assert c.is_all and c.resolve(3).tolist() == [0, 1, 2] and c.count(9) == 9
    with pytest.raises(ValueError, match="resolve"):
        c.indices  # noqa: B018


@pytest.mark.parametrize("a, b, union", [
    (Changes.span(0, 3), Changes.span(3, 5), [0, 1, 2, 3, 4]),     # touching: one span
    (Changes.span(0, 3), Changes.span(1, 2), [0, 1, 2]),           # inside
    (Changes.span(0, 2), Changes.span(4, 6), [0, 1, 4, 5]),        # apart: rows
    (Changes.span(2, 4), Changes.rows([0, 3, 9]), [0, 2, 3, 9]),
    (Changes.none(), Changes.span(1, 3), [1, 2]),
    (Changes.rows([4]), Changes.none(), [4]),
])
def test_a_union_holds_the_rows_of_both(a, b, union):
    for c in (a | b, b | a):
        assert c.indices.tolist() == union
    if a.bounds and b.bounds and a.bounds[0] <= b.bounds[1] and b.bounds[0] <= a.bounds[1]:
        assert (a | b).bounds is not None


def test_a_union_with_all_is_all():
    assert (Changes.span(0, 2) | Changes.all()).is_all
    assert (Changes.all() | Changes.rows([1])).is_all
