"""The setup's leaner conversions leave the same numbers: FastSpline(checked=False) on
OCC's flat knots evaluates as the checked one (and still rejects too few coefficients),
the pcurves, edge curves and surface nets are built unchecked, and the crossing search's
pole-box test in Python floats gives the decisions of the array form on the bench's
holes with knot lines (sides skipped exactly where no line meets the margin box)."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import holes, jet_sample  # noqa: E402
from freecad_polarfill.freecad.jet_spline import FastSpline  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = hs.jet_holes("bspline", "ellipsoid", "saddle", "bumpy")


def _samplers(name):
    cache = {}
    return [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False)
            for p in holes.order_hole(HOLES[name]())]


def test_unchecked_fast_spline_is_the_checked_one():
    rng = np.random.default_rng(11)
    knots = np.r_[np.zeros(6), np.sort(rng.uniform(0, 1, 9)), np.ones(6)]
    coef = rng.normal(size=(knots.size - 6, 2))
    x = np.linspace(-0.05, 1.05, 57)
    a, b = FastSpline(knots, coef, 5), FastSpline(knots, coef, 5, checked=False)
    for nu in range(6):
        assert np.array_equal(a(x, nu), b(x, nu))
    with pytest.raises(ValueError):
        FastSpline(knots, coef[:4], 5, checked=False)        # the shape checks stay
    with pytest.raises(ValueError):
        FastSpline(knots[::-1], coef, 5)                     # checked: scipy's error


def _array_skip(sm):
    """The array form of the pole-box test (mt 8f08c6b's _line_gaps): True = skip."""
    axes, values, _ = (np.array(c) for c in zip(*sm.lines))
    lo, hi = box = sm.pcurve.pole_box()
    margin = 1e-9 * (float(np.abs(box).max()) + float((hi - lo).max()))
    return not ((values >= lo[axes] - margin) & (values <= hi[axes] + margin)).any()


@pytest.mark.parametrize("name", sorted(HOLES))
def test_pole_box_test_in_floats_decides_as_the_array_form(name):
    sms = [sm for sm in _samplers(name) if sm.lines]
    assert sms
    for sm in sms:
        axes, values, ks = sm._line_arrays
        assert [tuple(r) for r in zip(axes.tolist(), values.tolist(), ks.tolist())] == \
            [tuple(r) for r in sm.lines]
        assert (sm._line_gaps()[0] is None) == _array_skip(sm)
    # the face's arrays are built once and shared by its sides
    by_face = {}
    for sm in sms:
        by_face.setdefault(id(sm.lines), set()).add(id(sm._line_arrays))
    assert all(len(v) == 1 for v in by_face.values())
    assert sum(sm._line_gaps()[0] is None for sm in sms) == \
        {"ellipsoid": 2, "bspline": 0, "saddle": 0, "bumpy": 0}[name]


def test_pole_box_test_on_margins():
    """A line just inside / outside the margin box of a side's poles: crossing search
    kept / skipped as the array form decides."""
    sm = [sm for sm in _samplers("ellipsoid") if sm.lines][0]
    lo, hi = sm.pcurve.pole_box()
    margin = 1e-9 * (float(np.abs(np.array([lo, hi])).max()) + float((hi - lo).max()))
    for axis in (0, 1):
        for value, skip in ((hi[axis] + 0.5 * margin, False), (hi[axis] + 2 * margin, True),
                            (lo[axis] - 0.5 * margin, False), (lo[axis] - 2 * margin, True)):
            sm.lines = [(axis, float(value), 1)]
            sm._line_arrays = tuple(np.array(c) for c in zip(*sm.lines))
            assert (sm._line_gaps()[0] is None) == _array_skip(sm) == skip
