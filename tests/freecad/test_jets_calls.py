"""Fewer Python calls in the jets (issue #3), each path against its plain reference: the
cached row layout of the batched fit, the hole pairs' cached edge boxes and vertex
tolerances, the orientation set in place on the ordering's own pairs."""
import random
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import holes, jet_fit, jets  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = {
    "sphere": lambda: holes.find_holes(hs.sphere_ngon_shell(6))[0],
    "bspline": hs.bspline_hexagon_hole,
    "fillet": lambda: holes.find_holes(hs.fillet_corner_shell())[0],
}


def _plain_layout(sizes):
    """The row layout of :meth:`jet_fit._Batch.fit` written out: fitting rows at the even
    positions but the ends, check rows at the sub-steps CHECK_SUBSTEPS of each interval of
    12, their count per side."""
    sizes = np.array(sizes)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    pos = np.arange(int(sizes.sum())) - np.repeat(starts, sizes)
    fitting = pos % 2 == 0
    fitting[starts] = False
    fitting[starts + sizes - 1] = False
    checks = np.zeros(pos.size, dtype=bool)
    for s in jet_fit.CHECK_SUBSTEPS:                    # (the last row, 12 s_i, is an end)
        checks |= pos % 12 == s
    return sizes, starts, checks, fitting, (sizes // 12) * len(jet_fit.CHECK_SUBSTEPS)


@pytest.mark.parametrize("seed", range(5))
def test_row_masks_are_the_inline_layout(seed):
    """Random odd side sizes: the cached layout equals the inline one (values and dtypes),
    is read-only, and a second call returns the same cached arrays."""
    rnd = random.Random(seed)
    sizes = tuple(12 * rnd.randint(1, 40) + 1 for _ in range(rnd.randint(1, 8)))
    got, want = jet_fit._row_masks(sizes), _plain_layout(sizes)
    for a, b in zip(got, want):
        assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
        assert not a.flags.writeable
    assert all(a is b for a, b in zip(jet_fit._row_masks(sizes), got))
    n_check = sum(s // 12 * len(jet_fit.CHECK_SUBSTEPS) for s in sizes)
    assert int(got[2].sum()) == n_check == int(got[4].sum())
    assert int(got[3].sum()) == sum(s // 2 for s in sizes) - len(sizes)
    assert not (got[2] & got[3]).any()
    for size in sizes:                                  # sampled: fitting, checks, ends
        one = jet_fit._row_masks((size,))
        want = one[2] | one[3]
        want[[0, -1]] = True
        assert np.array_equal(jet_fit.sampled_rows(size), want)


def test_fit_on_the_same_sizes_twice_is_the_same_fit():
    """Two fits of the same sizes (the second on the cached layout) give the same numbers,
    and the fit's check errors sit on the odd rows: a sample moved there changes only the
    errors, not the coefficients."""
    rng = np.random.default_rng(7)
    knots = [jet_fit._fit_knots(jet_fit.FIRST_SPANS, []) for _ in range(3)]
    xs = [jet_fit._grid(kn) for kn in knots]
    ys = [np.sin(3.0 * x[:, None] + rng.normal(size=9)[None, :]) for x in xs]
    first = jet_fit._Batch(knots).fit(xs, ys)
    second = jet_fit._Batch(knots).fit(xs, [y.copy() for y in ys])
    for c1, c2 in zip(first[0], second[0]):
        assert np.array_equal(c1, c2)
    moved = [y.copy() for y in ys]
    moved[1][5] += 1.0                                  # a check row of side 1 (sub-step 5)
    third = jet_fit._Batch(knots).fit(xs, moved)
    for c1, c3 in zip(first[0], third[0]):
        assert np.array_equal(c1, c3)
    assert np.abs(third[1][1] - first[1][1]).max() > 0.5
    skipped = [y.copy() for y in ys]
    skipped[1][3] = np.nan                              # sub-step 3: not sampled, not read
    fourth = jet_fit._Batch(knots).fit(xs, skipped)
    assert all(np.array_equal(a, b) for a, b in zip(first[0] + first[1], fourth[0] + fourth[1]))


@pytest.mark.parametrize("name", sorted(HOLES))
def test_pair_caches_are_the_edge_reads(name):
    """A hole's cached edge boxes and vertex tolerances are the edges' own, the union box
    and tolerance those of fresh reads, and the union leaves the cached boxes as they were."""
    hole = HOLES[name]()
    for p in hole:
        box, fresh = p.edge_box(), p.edge.BoundBox
        assert (box.XMin, box.YMin, box.ZMin, box.XMax, box.YMax, box.ZMax) == \
            (fresh.XMin, fresh.YMin, fresh.ZMin, fresh.XMax, fresh.YMax, fresh.ZMax)
        assert p.vertex_tolerance() == max(v.Tolerance for v in p.edge.Vertexes)
    before = [p.edge_box().DiagonalLength for p in hole]
    union = holes._union_box(hole)
    plain = hole[0].edge.BoundBox
    for p in hole[1:]:
        plain.add(p.edge.BoundBox)
    assert union.DiagonalLength == plain.DiagonalLength
    assert [p.edge_box().DiagonalLength for p in hole] == before
    vtol = max(v.Tolerance for p in hole for v in p.edge.Vertexes)
    assert holes._tolerance(hole) == max(holes.VERTEX_RTOL * plain.DiagonalLength, 2.0 * vtol)


@pytest.mark.parametrize("name", sorted(HOLES))
def test_ordering_keeps_the_callers_pairs_and_shares_the_reads(name):
    """order_hole on a found hole, shuffled and partly reversed: the caller's pairs keep
    their sense and flip, the returned pairs are new objects with the same order, senses
    and hole size as ordering plain (edge, face) tuples, sharing the found pairs' boxes."""
    hole = HOLES[name]()
    rnd = random.Random(len(hole))
    given = [p.reversed() if rnd.random() < 0.4 else p for p in hole]
    rnd.shuffle(given)
    state = [(p.sense, p.flipped) for p in given]
    ordered = holes.order_hole(given)
    assert [(p.sense, p.flipped) for p in given] == state
    assert not any(q is p for q in ordered for p in given)
    plain = holes.order_hole([(p.edge, p.face) for p in given])
    assert [(p.edge.hashCode(), p.sense, p.flipped, p.hole_size) for p in ordered] == \
        [(p.edge.hashCode(), p.sense, p.flipped, p.hole_size) for p in plain]
    boxes = {id(p.edge_box()) for p in hole}
    assert all(id(p._box) in boxes for p in ordered)


def test_jets_of_a_found_hole_are_those_of_plain_pairs():
    """engine_hole on the found pairs (cached reads) and on plain tuples: the same curves."""
    hole = HOLES["bspline"]()
    a = jets.engine_hole(hole)
    b = jets.engine_hole([(p.edge, p.face) for p in hole])
    for sa, sb in zip(a.sides, b.sides):
        for ca, cb in ((sa.C, sb.C), (sa.D, sb.D), (sa.E, sb.E)):
            assert np.array_equal(ca.cpw, cb.cpw) and np.array_equal(ca.knots, cb.knots)
