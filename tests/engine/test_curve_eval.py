"""Curve evaluation against scipy's BSpline (non-rational and homogeneous)."""
from math import comb

import numpy as np
import pytest
from scipy.interpolate import BSpline

from freecad_polarfill.errors import KernelError
from freecad_polarfill.nurbs import Curve

RTOL = 1e-12


def random_knots(rng, degree, n):
    """Clamped knots on [a, b] with a repeated interior knot where possible."""
    a, b = rng.uniform(-2, 0), rng.uniform(1, 3)
    inner = np.sort(rng.uniform(a, b, n - degree - 1))
    if inner.size >= 2 and degree >= 2:
        inner[1] = inner[0]
    return np.r_[[a] * (degree + 1), inner, [b] * (degree + 1)]


def rel_err(x, y):
    return np.abs(x - y).max() / max(np.abs(y).max(), 1e-300)


@pytest.mark.parametrize("degree", range(1, 8))
@pytest.mark.parametrize("dim", [1, 3])
def test_nonrational_matches_scipy(degree, dim):
    rng = np.random.default_rng(100 * degree + dim)
    n = degree + 5
    knots = random_knots(rng, degree, n)
    pts = rng.normal(size=(n, dim))
    c = Curve(degree, knots, pts)
    t = np.linspace(knots[0], knots[-1], 97)
    ders = c.evaluate(t, 3)
    ref = BSpline(knots, pts, degree)
    for k in range(min(3, degree) + 1):
        assert rel_err(ders[:, k], ref(t, nu=k)) < RTOL, k
    assert ders.shape == (97, 4, dim)


@pytest.mark.parametrize("degree", range(1, 8))
def test_rational_derivatives_by_quotient_rule(degree):
    """x = A / w with A, w computed by scipy; derivatives by Leibniz' rule."""
    rng = np.random.default_rng(7 + degree)
    n = degree + 4
    knots = random_knots(rng, degree, n)
    pts = rng.normal(size=(n, 3))
    w = rng.uniform(0.2, 3.0, n)
    c = Curve(degree, knots, pts, w)
    t = np.linspace(knots[0], knots[-1], 61)
    nd = 4
    A = BSpline(knots, pts * w[:, None], degree)
    W = BSpline(knots, w, degree)
    # scipy 1.10 corrupts memory for nu > k: derivatives above the degree are 0
    a = [A(t, nu=k) if k <= degree else np.zeros((t.size, 3)) for k in range(nd + 1)]
    ws = [W(t, nu=k) if k <= degree else np.zeros(t.size) for k in range(nd + 1)]
    ref = []
    for k in range(nd + 1):
        v = a[k].copy()
        for i in range(1, k + 1):
            v -= comb(k, i) * ws[i][:, None] * ref[k - i]
        ref.append(v / ws[0][:, None])
    ders = c.evaluate(t, nd)
    for k in range(nd + 1):
        assert rel_err(ders[:, k], ref[k]) < 1e-11, k


def test_rational_circle_is_exact():
    """Quadratic rational quarter circles: on the circle, speed as derived."""
    s = np.sqrt(0.5)
    knots = [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4]
    pts = [[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]]
    w = [1, s, 1, s, 1, s, 1, s, 1]
    c = Curve(2, knots, pts, w)
    t = np.linspace(0, 4, 401)
    d = c.evaluate(t, 2)
    r = np.linalg.norm(d[:, 0], axis=1)
    assert np.abs(r - 1).max() < 1e-15 * 10
    # tangent orthogonal to radius, curvature 1
    assert np.abs(np.einsum("ij,ij->i", d[:, 0], d[:, 1])).max() < 1e-14
    cross = d[:, 1, 0] * d[:, 2, 1] - d[:, 1, 1] * d[:, 2, 0]
    kappa = cross / np.linalg.norm(d[:, 1], axis=1) ** 3
    assert np.abs(kappa - 1).max() < 1e-12


def test_periodic_wraps_and_matches_unwrapped():
    rng = np.random.default_rng(3)
    p, m = 3, 7
    base = np.sort(rng.uniform(0, 1, m))
    base[0] = 0.0
    period = 1.0
    ext = np.concatenate([base[-p:] - period, base, base[:p + 1] + period])
    pts = rng.normal(size=(m, 3))
    c = Curve(p, ext, pts, periodic=True)
    a, b = c.domain
    assert np.isclose(b - a, period)
    q = np.vstack([pts, pts[:p]])
    ref = BSpline(ext, q, p)
    t = np.linspace(a, b, 50)
    assert rel_err(c.evaluate(t, 2)[:, 2], ref(t, nu=2)) < RTOL
    # wrapping: values one period away agree
    assert rel_err(c(t + period), c(t)) < RTOL
    # closed and C^2 at the seam
    e0, e1 = c.evaluate([a], 2)[0], c.evaluate([b - 1e-15], 2)[0]
    assert rel_err(e0, e1) < 1e-9


@pytest.mark.parametrize("bad", [
    dict(degree=2, knots=[0, 0, 0, 1, 1], points=np.zeros((3, 3))),          # too few knots
    dict(degree=2, knots=[0, 0, 0, 1, 0.5, 1], points=np.zeros((3, 3))),      # decreasing
    dict(degree=2, knots=[0, 0, 0, np.nan, 1, 1, 1], points=np.zeros((4, 3))),
    dict(degree=2, knots=[0, 0, 0, 1, 1, 1], points=np.zeros((3, 3)), weights=[1, 0, 1]),
    dict(degree=2, knots=[0, 0, 0, 1, 1, 1], points=np.zeros((3, 3)), weights=[1, -1, 1]),
    dict(degree=2, knots=[0, 0, 0, 1, 1, 1], points=[[0, 0], [np.nan, 0], [1, 1]]),
    dict(degree=0, knots=[0, 1], points=[[0, 0]]),
    dict(degree=2, knots=[1, 1, 1, 1, 1, 1], points=np.zeros((3, 3))),       # empty domain
])
def test_bad_input_raises_kernel_error(bad):
    with pytest.raises(KernelError):
        Curve(**bad)
