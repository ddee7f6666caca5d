"""Kernel evaluation against OCC (value/getDN) and scipy, to 1e-12 relative.

Relative means: divided by the largest magnitude of that derivative over the
samples.  Random curves and surfaces (seeded) of degrees 1..7, non-uniform
knots with repeated knots, first knot not at 0, random weights, open and
periodic.  At a knot of multiplicity m only derivatives of order <= p - m are
compared (higher ones jump; left and right limits differ).
"""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import os  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from scipy.interpolate import BSpline  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

sys.path.insert(0, os.path.dirname(__file__))
import _random_splines as rs  # noqa: E402

from freecad_polarfill.freecad import convert  # noqa: E402

RTOL = 1e-12
CURVE_KINDS = [(p, per, rat) for p in range(1, 8) for per in (False, True) for rat in (False, True)]


def _occ_curve_ders(bc, t, n):
    """OCC point and derivatives, shape (m, n + 1, 3)."""
    out = np.empty((len(t), n + 1, 3))
    for i, x in enumerate(t.tolist()):
        out[i, 0] = tuple(bc.value(x))
        for k in range(1, n + 1):
            out[i, k] = tuple(bc.getDN(x, k))
    return out


def _max_rel_error(got, ref, valid):
    """Per order: max |got - ref| / max |ref| over the samples where valid.

    got, ref : shape (m, K, 3); valid : bool, shape (m, K).
    """
    err = np.linalg.norm(got - ref, axis=-1)
    scale = np.linalg.norm(ref, axis=-1)
    out = []
    for k in range(ref.shape[1]):
        ok = valid[:, k]
        s = max(scale[ok, k].max(), 1e-300) if ok.any() else 1.0
        out.append(err[ok, k].max() / s if ok.any() else 0.0)
    return np.array(out)


@pytest.mark.parametrize("degree,periodic,rational", CURVE_KINDS)
def test_curve_points_and_derivatives_match_occ(degree, periodic, rational):
    rng = np.random.default_rng(3000 + 4 * degree + 2 * periodic + rational)
    for _ in range(2):
        bc = rs.random_curve(rng, degree, periodic, rational)
        c = convert.curve_from_part(bc)
        a, b = bc.FirstParameter, bc.LastParameter
        t = rs.sample_params(rng, a, b, bc.getKnots(), 40)
        cont = rs.continuity_order(bc.getKnots(), bc.getMultiplicities(), degree, t, a, b,
                                   periodic)
        valid = np.arange(4)[None, :] <= cont[:, None]
        err = _max_rel_error(c.evaluate(t, 3), _occ_curve_ders(bc, t, 3), valid)
        assert err.max() < RTOL, f"relative errors per order {err}"


@pytest.mark.parametrize("degree", range(1, 8))
@pytest.mark.parametrize("periodic", [False, True])
def test_non_rational_curve_matches_scipy(degree, periodic):
    rng = np.random.default_rng(4000 + 2 * degree + periodic)
    bc = rs.random_curve(rng, degree, periodic, False)
    c = convert.curve_from_part(bc)
    a, b = c.domain
    t = rng.uniform(a, b, 60)                   # inside spans: scipy picks [t_i, t_i+1)
    spl = BSpline(c.knots, c.unwrapped_cpw()[:, :3], degree, extrapolate=False)
    # scipy 1.10 corrupts the heap when nu > degree: ask only up to the degree
    top = min(3, degree)
    ref = np.stack([spl(t, nu=k) for k in range(top + 1)], axis=1)
    got = c.evaluate(t, 3)
    err = _max_rel_error(got[:, :top + 1], ref, np.ones((t.size, top + 1), bool))
    assert err.max() < RTOL, f"relative errors per order {err}"
    assert np.all(got[:, top + 1:] == 0.0)      # derivatives above the degree vanish


def _occ_surface_ders(bs, u, v):
    """OCC point and all partials up to order 2, shape (m, 3, 3, 3) ([k, l] = d^k/du^k d^l/dv^l)."""
    out = np.zeros((len(u), 3, 3, 3))
    for i, (x, y) in enumerate(zip(u.tolist(), v.tolist())):
        out[i, 0, 0] = tuple(bs.value(x, y))
        for k, l in ((1, 0), (0, 1), (2, 0), (1, 1), (0, 2)):
            out[i, k, l] = tuple(bs.getDN(x, y, k, l))
    return out


SURFACE_KINDS = [
    (1, 1, False, False, False), (2, 3, False, False, True), (3, 3, True, False, True),
    (4, 2, False, True, False), (5, 5, True, True, True), (7, 6, False, False, True),
    (6, 7, True, False, False), (3, 5, False, True, True), (2, 2, True, True, False),
]


@pytest.mark.parametrize("pu,pv,per_u,per_v,rational", SURFACE_KINDS)
def test_surface_partials_match_occ(pu, pv, per_u, per_v, rational):
    rng = np.random.default_rng(5000 + 100 * pu + 10 * pv + 4 * per_u + 2 * per_v + rational)
    bs = rs.random_surface(rng, pu, pv, per_u, per_v, rational)
    s = convert.surface_from_part(bs)
    u0, u1, v0, v1 = bs.bounds()
    tu = rs.sample_params(rng, u0, u1, bs.getUKnots(), 25)
    tv = rs.sample_params(rng, v0, v1, bs.getVKnots(), 25)
    m = min(tu.size, tv.size)
    u, v = rng.permutation(tu)[:m], rng.permutation(tv)[:m]
    cu = rs.continuity_order(bs.getUKnots(), bs.getUMultiplicities(), pu, u, u0, u1, per_u)
    cv = rs.continuity_order(bs.getVKnots(), bs.getVMultiplicities(), pv, v, v0, v1, per_v)
    got = s.derivatives(u, v, 2)
    ref = _occ_surface_ders(bs, u, v)
    for k, l in ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)):
        ok = (k <= cu) & (l <= cv)
        err = _max_rel_error(got[:, k, l][:, None], ref[:, k, l][:, None], ok[:, None])[0]
        assert err < RTOL, f"d^{k + l}/du^{k} dv^{l}: relative error {err}"
