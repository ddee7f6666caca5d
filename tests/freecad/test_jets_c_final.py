"""hole.Side.c_knots_final from freecad/jets.py: set on the fitted G1 sides that follow
their 3D curve with C on knots of its own, where the Coons preparation's jump test would
lower no multiplicity (so skipping it changes no pole), and nowhere the test lowers one."""
import dataclasses
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import jets  # noqa: E402
from freecad_polarfill.hole import Hole  # noqa: E402
from freecad_polarfill.methods.coons import fill as coons_fill, prepare  # noqa: E402

import _hole_shapes as hs  # noqa: E402


@pytest.fixture(scope="module")
def ellipsoid():
    return jets.engine_hole(hs.bench_hole("ellipsoid_hole"), continuity=1)


def test_flag_on_followed_sides_only(ellipsoid):
    flags = [s.c_knots_final for s in ellipsoid.sides]
    assert sum(flags) == 3 and len(flags) == 4
    polar = jets.engine_hole(hs.bench_hole("ellipsoid_hole"), continuity=2)
    assert not any(s.c_knots_final for s in polar.sides)          # G2: C on D's knots


def test_flagged_boundaries_the_test_keeps(ellipsoid):
    """The promise: the jump test, run anyway, returns every flagged C itself, although
    each has multiple knots (multiplicity p - 1, the 3D curve's C1 knots)."""
    for s in ellipsoid.sides:
        if not s.c_knots_final:
            continue
        p = s.C.degree
        assert np.unique(s.C.knots[p + 1:-p - 1], return_counts=True)[1].max() == p - 1
        assert prepare.smooth_all([s.C], [prepare._fit_tol(s)])[0] is s.C


@pytest.mark.parametrize("eps", [1.0, 0.1])
def test_fill_is_the_tested_fill(ellipsoid, eps):
    cleared = Hole([dataclasses.replace(s, c_knots_final=False) for s in ellipsoid.sides])
    got, rep = coons_fill.fill(ellipsoid, angular_tolerance=eps)
    ref, _ = coons_fill.fill(cleared, angular_tolerance=eps)
    assert len(got) == len(ref)
    for a, b in zip(got, ref):
        assert np.array_equal(a.cpw, b.cpw)
        assert np.array_equal(a.knots_u, b.knots_u) and np.array_equal(a.knots_v, b.knots_v)


def test_no_flag_where_the_test_lowers():
    """bumpy_hole: no side follows its 3D curve, and the loose jump test lowers a knot of
    two boundaries: those stay tested."""
    hole = jets.engine_hole(hs.bench_hole("bumpy_hole"), continuity=1)
    assert not any(s.c_knots_final for s in hole.sides)
    got = prepare.smooth_all([s.C for s in hole.sides],
                             [prepare._fit_tol(s) for s in hole.sides])
    assert sum(g is not s.C for g, s in zip(got, hole.sides)) == 2
