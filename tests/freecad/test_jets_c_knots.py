"""A G1 side's boundary C fitted on knots of its own (freecad/jets.py _c_mults, jet_fit.py
lowered / fit_round): one order smoother than D at the side's breaks, D as before, every
tolerance met, and the Coons preparation refits no boundary."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from scipy.interpolate import BSpline  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import jet_fit, jet_sample, jets  # noqa: E402
from freecad_polarfill.methods.coons import prepare  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = hs.jet_holes("sphere", "bspline", "ellipsoid")


def _mults(knots):
    vals, cnt = np.unique(knots, return_counts=True)
    return vals, cnt


def test_lowered_multiplicities():
    """lowered: only the named values lose copies, down to the given multiplicity; absent
    or already lower values are kept; nothing to lower returns the array itself."""
    kn = np.array([0.0] * 6 + [0.25] * 5 + [0.5] + [0.75] * 5 + [1.0] * 6)
    got = jet_fit.lowered(kn, [(0.25, 4), (0.5, 1), (0.75, 1), (0.6, 2)])
    vals, cnt = _mults(got)
    assert vals.tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert cnt.tolist() == [6, 4, 1, 1, 6]
    assert jet_fit.lowered(kn, [(0.25, 5), (0.5, 3)]) is kn
    assert jet_fit.lowered(kn, []) is kn


@pytest.mark.parametrize("name", sorted(HOLES))
def test_own_c_knots_keep_d_and_meet_the_tolerance(name, monkeypatch):
    """continuity 1: C's knots are D's distinct values with multiplicities at most D's (lower
    at the ellipsoid's and the B-spline hexagon's C^1 curve knots), D is the fit on D's
    knots alone to 1e-12 (the columns are independent), C's fit error is below the fit
    tolerance, and C differs from the C fitted on D's knots by less than both fit errors
    on 2001 parameters."""
    pairs = HOLES[name]()
    got = jets.engine_hole(pairs, continuity=1)
    monkeypatch.setattr(jets, "C_OWN_KNOTS", False)
    ref = jets.engine_hole(pairs, continuity=1)
    x = np.linspace(0.0, 1.0, 2001)
    lowered = 0
    for a, b in zip(got.sides, ref.sides):
        if a.exact:
            continue
        va, ca = _mults(a.C.knots)
        vd, cd = _mults(a.D.knots)
        assert np.array_equal(va, vd) and (ca <= cd).all()
        lowered += int((ca < cd).sum())
        assert np.array_equal(a.D.knots, b.D.knots) and np.array_equal(b.C.knots, b.D.knots)
        scale = np.abs(b.D.cpw).max()
        assert np.abs(a.D.cpw - b.D.cpw).max() <= 1e-12 * scale
        size = np.ptp(b.C(x), axis=0)
        tol = jets.FIT_RTOL * float(np.sqrt((size ** 2).sum()))
        assert a.fit_error[0] < tol and a.fit_error[2] == 0.0
        gap = np.sqrt(((a.C(x) - b.C(x)) ** 2).sum(axis=1)).max()
        assert gap <= 1.3 * (a.fit_error[0] + b.fit_error[0]), (a.name, gap)
    if name in ("ellipsoid", "bspline"):
        assert lowered >= 10


def test_own_c_knots_check_error_is_the_dense_error(monkeypatch):
    """The ellipsoid's G1 sides: C's check error (on its own knots) is within 1 .. 1.3 of
    its max error over 4001 parameters, and D's as before."""
    got = hs.record_fit_sides(monkeypatch, jets)
    jets.engine_hole(HOLES["ellipsoid"](), continuity=1)
    x = np.linspace(0.0, 1.0, 4001)
    assert all(len(f) == 5 for f in got["fits"])
    for sm, (kn, coef, err, kc, cc) in zip(got["samplers"], got["fits"]):
        y = jet_sample._sample_sides([sm], [x])[0]
        dense_c = np.sqrt(((BSpline(kc, cc, jets.FIT_DEGREE)(x) - y[:, :3]) ** 2)
                          .sum(axis=1)).max()
        dense_d = np.sqrt(((BSpline(kn, coef, jets.FIT_DEGREE)(x) - y[:, 3:6]) ** 2)
                          .sum(axis=1)).max()
        assert dense_c / 1.3 <= err[0] <= dense_c * (1 + 1e-9), (err, dense_c)
        assert dense_d / 1.3 <= err[1] <= dense_d * (1 + 1e-9), (err, dense_d)
        assert coef.shape == (kn.size - jets.FIT_DEGREE - 1, 3)


def test_coons_preparation_refits_no_boundary():
    """The ellipsoid's G1 jets: prepare.split_sides(smooth=True) returns every side's C
    itself (its multiplicities are already C's continuity), and the polar cap's G2 jets
    keep C on D's knots (jets._c_mults is None for every G2 side)."""
    pairs = HOLES["ellipsoid"]()
    hole = jets.engine_hole(pairs, continuity=1)
    triples = prepare.split_sides(hole.sides, smooth=True)
    assert all(C is s.C for s, (C, _, _) in zip(hole.sides, triples))
    g2 = jets.engine_hole(pairs, continuity=2)
    for s in g2.sides:
        assert np.array_equal(s.C.knots, s.D.knots) and np.array_equal(s.C.knots, s.E.knots)
