"""Kernel -> Part conversion from nested lists (convert._part_poles): the same OCC splines,
bit for bit, as the plain recipe (Cartesian poles by division, np.roll of the arrays, one
tolist each) on rolled periodic storage, exact and near-1 weights, planar poles."""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import os  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))
import _random_splines as rs  # noqa: E402

from freecad_polarfill.freecad import convert  # noqa: E402
from freecad_polarfill.nurbs import Curve, Surface  # noqa: E402


def _reference_surface(s):
    """The plain recipe: (w x) / w, np.roll by OCC's roll, tolist of both."""
    points, w = s.cpw[..., :-1] / s.cpw[..., -1:], s.cpw[..., -1]
    points = convert._xyz(points, "surface")
    ku, mu, ru = convert._occ_knots(s.knots_u, s.degree_u, s.periodic_u, s.cpw.shape[0], "u")
    kv, mv, rv = convert._occ_knots(s.knots_v, s.degree_v, s.periodic_v, s.cpw.shape[1], "v")
    points = np.roll(points, (-ru, -rv), axis=(0, 1))
    w = np.roll(w, (-ru, -rv), axis=(0, 1))
    bs = Part.BSplineSurface()
    bs.buildFromPolesMultsKnots(points.tolist(), mu, mv, ku, kv, s.periodic_u, s.periodic_v,
                                s.degree_u, s.degree_v, w.tolist() if s.rational else None)
    return bs, (ru, rv)


def _same_surface(a, b):
    return (a.getPoles() == b.getPoles() and a.getWeights() == b.getWeights()
            and (a.getUKnots(), a.getVKnots()) == (b.getUKnots(), b.getVKnots())
            and (a.getUMultiplicities(), a.getVMultiplicities())
            == (b.getUMultiplicities(), b.getVMultiplicities())
            and (a.isUPeriodic(), a.isVPeriodic(), a.isURational(), a.isVRational())
            == (b.isUPeriodic(), b.isVPeriodic(), b.isURational(), b.isVRational()))


def _shifted(s, axis):
    """The same periodic surface stored one knot later along ``axis`` (t'_p == t'_{p+1}:
    OCC's form needs the poles rolled back by one)."""
    knots = s.knots_u if axis == 0 else s.knots_v
    n, period = s.cpw.shape[axis], knots[-1] - knots[0]
    p = s.degree_u if axis == 0 else s.degree_v
    period = knots[p + n] - knots[p]
    moved = np.concatenate([[knots[n - 1] - period], knots[:-1]])
    ku, kv = (moved, s.knots_v) if axis == 0 else (s.knots_u, moved)
    return Surface.from_homogeneous(s.degree_u, s.degree_v, ku, kv, np.roll(s.cpw, 1, axis=axis),
                                    s.rational, s.periodic_u, s.periodic_v)


def _periodic_surface(rng, per_u, per_v, rational):
    """A Part surface whose periodic directions start with a knot of multiplicity 3
    (shifting its kernel storage by one then empties the first span)."""
    knots, mults = [0.4, 1.0, 2.2, 3.1, 4.0], [3, 1, 2, 1, 3]
    ku, mu = (knots, mults) if per_u else ([0.0, 0.5, 1.0], [4, 1, 4])
    kv, mv = (knots, mults) if per_v else ([0.0, 1.0], [3, 3])
    nu = sum(mu) - 3 if per_u else sum(mu) - 4
    nv = sum(mv) - 3 if per_v else sum(mv) - 3
    bs = Part.BSplineSurface()
    bs.buildFromPolesMultsKnots(rng.normal(size=(nu, nv, 3)).tolist(), mu, mv, ku, kv, per_u,
                                per_v, 3, 2 if not per_v else 3,
                                rng.uniform(0.5, 2, (nu, nv)).tolist() if rational else None)
    return bs


@pytest.mark.parametrize("per_u,per_v,rational,shift", [
    (False, False, False, None), (False, False, True, None), (True, False, False, 0),
    (True, False, True, 0), (False, True, False, 1), (True, True, True, 1), (True, True, False, 0)])
def test_surface_to_part_is_the_plain_recipe_bit_for_bit(per_u, per_v, rational, shift):
    rng = np.random.default_rng(700 + 8 * per_u + 4 * per_v + 2 * rational + (shift or 0))
    if shift is None:
        s = convert.surface_from_part(rs.random_surface(rng, 3, 2, per_u, per_v, rational))
    else:
        s = _shifted(convert.surface_from_part(_periodic_surface(rng, per_u, per_v, rational)),
                     shift)
    ref, rolls = _reference_surface(s)
    if shift is not None:
        assert rolls[shift] == 1                          # the roll path is exercised
    got = convert.surface_to_part(s)
    assert _same_surface(got, ref)
    u0, u1, v0, v1 = got.bounds()
    for u, v in rng.uniform([u0, v0], [u1, v1], (5, 2)).tolist():
        assert got.value(u, v) == ref.value(u, v)


def test_weights_near_one_are_divided_like_the_plain_recipe():
    """A 'non-rational' kernel surface whose weights are 1 only to 1e-16 (Surface's
    rational test has atol 1e-15): its poles still go through the division."""
    rng = np.random.default_rng(71)
    s = convert.surface_from_part(rs.random_surface(rng, 2, 3, False, False, False))
    cpw = s.cpw.copy()
    cpw[0, 0, 3] = np.nextafter(1.0, 2.0)
    cpw[0, 0, :3] *= 3.0                                  # (w x) / w is not x here
    near = Surface.from_homogeneous(s.degree_u, s.degree_v, s.knots_u, s.knots_v, cpw)
    assert not near.rational
    ref, _ = _reference_surface(near)
    assert _same_surface(convert.surface_to_part(near), ref)
    assert convert.surface_to_part(near).getPole(1, 1).x == cpw[0, 0, 0] / cpw[0, 0, 3]


@pytest.mark.parametrize("rational", [False, True])
def test_curve_to_part_with_rolled_storage_and_planar_poles(rational):
    rng = np.random.default_rng(72 + rational)
    bc = Part.BSplineCurve()
    knots, mults, p = [0.4, 1.0, 2.2, 3.1, 4.0], [3, 1, 2, 1, 3], 3
    n = sum(mults) - 3
    bc.buildFromPolesMultsKnots(rng.normal(size=(n, 3)).tolist(), mults, knots, True, p,
                                rng.uniform(0.5, 2, n).tolist() if rational else None)
    c = convert.curve_from_part(bc)
    shifted = Curve.from_homogeneous(p, np.concatenate([[c.knots[c.n_ctrl - 1] - c.period],
                                                        c.knots[:-1]]),
                                     np.roll(c.cpw, 1, axis=0), rational, True)
    for crv in (shifted, Curve.from_homogeneous(p, c.knots, c.cpw[:, [0, 1, 3]], rational,
                                                True)):           # planar: z = 0
        points = convert._xyz(crv.cpw[:, :-1] / crv.cpw[:, -1:], "curve")
        ks, ms, roll = convert._occ_knots(crv.knots, p, True, crv.n_ctrl, "curve")
        ref = Part.BSplineCurve()
        ref.buildFromPolesMultsKnots(np.roll(points, -roll, axis=0).tolist(), ms, ks, True, p,
                                     np.roll(crv.cpw[:, -1], -roll).tolist() if rational
                                     else None)
        got = convert.curve_to_part(crv)
        assert got.getPoles() == ref.getPoles() and got.getWeights() == ref.getWeights()
        assert got.getKnots() == ref.getKnots()
        assert got.getMultiplicities() == ref.getMultiplicities()
    assert convert._occ_knots(shifted.knots, p, True, shifted.n_ctrl, "curve")[2] == 1
