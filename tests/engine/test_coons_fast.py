"""The raw-array hot path of the Coons fill against the kernel's own operations."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import prepare, space
from freecad_polarfill.methods.coons.compat import _Planes
from freecad_polarfill.methods.coons.spline4 import (Spline, insert, reversed_unit, spline,
                                                      split_unit)
from freecad_polarfill.methods.coons.splines import angle_deg, at, plane_normals
from freecad_polarfill.nurbs import Curve, basis

T = np.linspace(0.0, 1.0, 67)


def _curve(rng, p, inner, d=4):
    U = np.r_[np.zeros(p + 1), np.sort(inner), np.ones(p + 1)]
    return Curve(p, U, rng.normal(size=(U.size - p - 1, d)))


@pytest.mark.parametrize("seed", [0, 1])
def test_spline_evaluates_like_curve(seed):
    rng = np.random.default_rng(seed)
    c = _curve(rng, 4, [0.2, 0.5, 0.5])
    s = spline(c)
    assert isinstance(s, Spline) and spline(s) is s
    np.testing.assert_allclose(s.evaluate(T, 5), c.evaluate(T, 5), rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.homogeneous_derivatives(T, 2),
                               c.homogeneous_derivatives(T, 2), rtol=0, atol=1e-12)
    np.testing.assert_allclose(at(s, 0.3, 2), c.evaluate([0.3], 2)[0], rtol=0, atol=1e-12)
    assert at(s, 0.3, 2) is at(s, 0.3, 2)                       # kept per (t, n)
    assert s.cpw.shape == (c.n_ctrl, 5) and np.all(s.cpw[:, -1] == 1.0)
    r = s.reverse()                                             # kernel ops still work
    assert np.abs(r(T) - c(1.0 - T)).max() < 1e-12


@pytest.mark.parametrize("t", [0.5, 0.3, 0.2])
def test_split_and_reverse_match_the_kernel(t):
    rng = np.random.default_rng(7)
    c = _curve(rng, 3, [0.2, 0.6])
    left, right = split_unit(c, t)
    assert left.knots[0] == 0 and left.knots[-1] == 1 and right.knots[0] == 0
    assert np.abs(left(T) - c(t * T)).max() < 1e-13
    assert np.abs(right(T) - c(t + (1 - t) * T)).max() < 1e-13
    kl, kr = c.split(t)
    assert left.n_ctrl == kl.n_ctrl and right.n_ctrl == kr.n_ctrl
    rv = reversed_unit(right)
    assert np.abs(rv(T) - right(1 - T)).max() < 1e-13


def test_insert_is_boehm():
    rng = np.random.default_rng(3)
    c = _curve(rng, 5, [0.4])
    U, P = insert(5, c.knots, c.cpw[:, :-1], 0.1)
    assert U.size == c.knots.size + 1 and np.count_nonzero(U == 0.1) == 1
    assert np.abs(Spline(5, U, P)(T) - c(T)).max() < 1e-13
    ref = c.insert_knot(0.1)
    np.testing.assert_allclose(P, ref.cpw[:, :-1], rtol=0, atol=1e-13)


def test_piece_derivatives_match_a23():
    """Both pieces at each knot, orders 0..p-1, against NURBS Book A2.3 (basis.py)."""
    rng = np.random.default_rng(11)
    p = 5
    c = _curve(rng, p, [0.2, 0.2, 0.5, 0.7, 0.7, 0.7])
    spans = np.array([5, 7, 8, 11, 8, 5, 7])
    v = np.array([0.2, 0.2, 0.5, 0.7, 0.55, 0.33, 0.5])
    d = basis.basis_derivatives(c.knots, p, spans, v, p - 1)
    ref = np.einsum("mkj,mjd->mkd", d, c.cpw[spans[:, None] - p + np.arange(p + 1)])
    got = prepare._piece_derivatives(spline(c), spans, v)
    assert np.abs(got - ref).max() <= 1e-12 * np.abs(ref).max()


def test_smooth_knots_skips_simple_knots_and_lowers_fake_ones():
    rng = np.random.default_rng(5)
    c = _curve(rng, 3, [0.25, 0.5, 0.75], d=3)
    assert prepare.smooth_knots(c) is c                         # nothing can be lowered
    fake = c.insert_knot(0.5, 2)                                # multiplicity 3, still C2
    out = prepare.smooth_knots(fake)
    assert out.n_ctrl == c.n_ctrl
    assert np.abs(out(T) - c(T)).max() < 1e-12


def test_deviation_is_the_plane_angle():
    rng = np.random.default_rng(2)
    edge = Curve(3, np.r_[np.zeros(4), np.ones(4)],
                 np.c_[rng.normal(size=(4, 3)), rng.uniform(0.8, 1.2, 4)])
    X = _curve(rng, 4, [0.5])
    Y = X.cpw[:, :-1].copy()
    Y[1] += 0.3 * rng.normal(size=4)
    t = np.linspace(0.01, 0.99, 41)
    got = _Planes(edge).deviation(X.degree, X.knots, np.c_[Y, X.cpw[:, :-1]], t)
    want = angle_deg(plane_normals(edge, Spline(X.degree, X.knots, Y), t),
                     plane_normals(edge, X, t)).max()
    assert got == pytest.approx(want, rel=1e-9, abs=1e-12)
    assert want > 1.0                                            # the check is not vacuous


def test_spaces_are_built_once_per_fill():
    space.clear_caches()
    U = np.r_[np.zeros(4), 0.3, np.ones(4)]
    a = space.space_of(3, U)
    assert space.space_of(3, U.copy()) is a
    rng = np.random.default_rng(1)
    c = _curve(rng, 3, [0.3])
    R = a.matrix_from(2, np.r_[np.zeros(3), np.ones(3)])
    assert a.matrix_from(2, np.r_[np.zeros(3), np.ones(3)]) is R
    assert np.abs(a.curve(c(a.greville))(T) - c(T)).max() < 1e-12
    space.clear_caches()
    assert space.space_of(3, U) is not a
