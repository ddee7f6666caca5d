"""Symbolic B-spline product: values, derivatives, knots (multiplicity rule)."""
from math import comb

import numpy as np
import pytest

from freecad_polarfill.errors import KernelError
from freecad_polarfill.nurbs import Curve, product
from freecad_polarfill.nurbs.product import product_knots

RTOL = 1e-12


def random_knots(rng, degree, n, a=0.0, b=1.0, shared=()):
    """Clamped knots on [a, b] with a double and, for degree >= 3, a triple
    interior knot; ``shared`` values included."""
    inner = np.sort(np.r_[rng.uniform(a, b, n - degree - 1 - len(shared)), shared])
    if inner.size >= 3:
        inner[2] = inner[1]                      # a double knot
    if inner.size >= 5 and degree >= 3:
        inner[4] = inner[3] = inner[2]           # and a knot of multiplicity 3
    return np.r_[[a] * (degree + 1), inner, [b] * (degree + 1)]


def random_pair(rng, pa, pb, lo, hi, min_gap=0.04):
    """A scalar and a 3D spline sharing a break; all breaks of both at least
    ``min_gap (hi - lo)`` apart (tiny spans make any degree-p representation
    ill-conditioned in its high derivatives, whatever algorithm built it)."""
    na, nb = pa + 6, pb + 7
    while True:
        shared = [rng.uniform(lo, hi)]
        ka = random_knots(rng, pa, na, lo, hi, shared)
        kb = random_knots(rng, pb, nb, lo, hi, shared)
        if np.diff(np.unique(np.r_[ka, kb])).min() >= min_gap * (hi - lo):
            break
    return (Curve(pa, ka, rng.normal(size=(na, 1))), Curve(pb, kb, rng.normal(size=(nb, 3))))


def periodic_knots(rng, degree, m, a, T, seam=1):
    base = np.r_[[0.0] * seam, np.sort(rng.uniform(0, T, m - seam))]
    i = np.arange(m + 2 * degree + 1) - degree
    return a + base[i % m] + np.floor_divide(i, m) * T


def leibniz(da, db, k):
    """k-th derivative of a * b from derivative arrays (m, n+1, d)."""
    return sum(comb(k, i) * da[:, i] * db[:, k - i] for i in range(k + 1))


def rel_err(x, y):
    return np.abs(x - y).max() / max(np.abs(y).max(), 1e-300)


def expected_mults(a, b):
    """Breaks and multiplicities from the rule, counted independently."""
    out = {}
    ia = a.knots[a.degree + 1:-a.degree - 1]
    ib = b.knots[b.degree + 1:-b.degree - 1]
    for x in np.union1d(ia, ib):
        ma, mb = np.sum(ia == x), np.sum(ib == x)
        out[x] = a.degree + b.degree - min(a.degree - ma, b.degree - mb)
    return out


@pytest.mark.parametrize("pa", range(1, 6))
@pytest.mark.parametrize("pb", range(1, 6))
def test_product_pointwise_and_knots(pa, pb):
    rng = np.random.default_rng(10 * pa + pb)
    lo, hi = -0.5, 2.0
    a, b = random_pair(rng, pa, pb, lo, hi)
    h = product(a, b)
    assert h.degree == pa + pb and h.dim == 3 and not h.rational
    assert h.domain == pytest.approx((lo, hi), abs=0)
    t = np.r_[np.linspace(lo, hi, 301), a.knots, b.knots]
    nd = 3
    ea, eb, eh = a.evaluate(t, nd), b.evaluate(t, nd), h.evaluate(t, nd)
    for k in range(min(nd, pa + pb) + 1):
        assert rel_err(eh[:, k], leibniz(ea, eb, k)) < RTOL, k
    # knots: clamped ends and the interior multiplicity rule
    p = pa + pb
    assert np.all(h.knots[:p + 1] == lo) and np.all(h.knots[-p - 1:] == hi)
    inner = h.knots[p + 1:-p - 1]
    want = expected_mults(a, b)
    got_x, got_m = np.unique(inner, return_counts=True)
    assert np.array_equal(got_x, np.array(sorted(want)))
    assert np.array_equal(got_m, np.array([want[x] for x in sorted(want)]))


def test_scalar_times_scalar_and_order():
    rng = np.random.default_rng(5)
    a = Curve(2, random_knots(rng, 2, 7), rng.normal(size=7))
    b = Curve(3, random_knots(rng, 3, 8), rng.normal(size=8))
    t = np.linspace(0, 1, 101)
    ab, ba = product(a, b), product(b, a)
    assert ab.dim == 1 and np.array_equal(ab.knots, ba.knots)
    assert rel_err(ab(t), a(t) * b(t)) < RTOL
    assert rel_err(ab.points, ba.points) < RTOL


def test_product_of_bernstein_polynomials():
    """(1 - t)(t) as a degree-2 Bezier: ordinates 0, 1/2, 0 (exact coefficients)."""
    a = Curve(1, [0, 0, 1, 1], [1.0, 0.0])
    b = Curve(1, [0, 0, 1, 1], [0.0, 1.0])
    h = product(a, b)
    assert np.allclose(h.points[:, 0], [0.0, 0.5, 0.0], rtol=0, atol=1e-15)
    assert np.array_equal(h.knots, [0, 0, 0, 1, 1, 1])


@pytest.mark.parametrize("pa,pb,seam_a,seam_b", [(1, 1, 1, 1), (2, 3, 1, 2),
                                                 (3, 3, 2, 1), (5, 4, 1, 3)])
def test_periodic_product(pa, pb, seam_a, seam_b):
    rng = np.random.default_rng(100 + 10 * pa + pb)
    a0, T = 0.25, 2.0
    ma, mb = pa + 5, pb + 4
    a = Curve(pa, periodic_knots(rng, pa, ma, a0, T, seam_a), rng.normal(size=(ma, 1)),
              periodic=True)
    b = Curve(pb, periodic_knots(rng, pb, mb, a0, T, seam_b), rng.normal(size=(mb, 3)),
              periodic=True)
    h = product(a, b)
    assert h.periodic and h.degree == pa + pb
    assert h.domain == pytest.approx((a0, a0 + T), abs=1e-14)
    t = np.linspace(a0 - 1.0, a0 + 2 * T, 257)                 # across the seam, wrapped
    ea, eb, eh = a.evaluate(t, 2), b.evaluate(t, 2), h.evaluate(t, 2)
    for k in range(3):
        assert rel_err(eh[:, k], leibniz(ea, eb, k)) < 1e-11, k
    # one period of knots follows the rule, seam included
    p = pa + pb
    per = h.knots[p:p + h.n_ctrl]
    x, cnt = np.unique(np.round(a0 + np.mod(per - a0, T), 12) % (a0 + T), return_counts=True)
    assert cnt.sum() == h.n_ctrl
    seam = cnt[np.argmin(np.abs(x - a0))]
    assert seam == p - min(pa - seam_a, pb - seam_b)


def test_product_knots_function_matches_result():
    rng = np.random.default_rng(8)
    a = Curve(2, random_knots(rng, 2, 6), rng.normal(size=6))
    b = Curve(1, random_knots(rng, 1, 5), rng.normal(size=(5, 2)))
    assert np.array_equal(product_knots(a, b), product(a, b).knots)


def test_product_errors():
    rng = np.random.default_rng(9)
    k = random_knots(rng, 2, 5)
    a = Curve(2, k, rng.normal(size=5))
    v = Curve(2, k, rng.normal(size=(5, 3)))
    r = Curve(2, k, rng.normal(size=(5, 3)), rng.uniform(0.5, 2, 5))
    other = Curve(2, k * 2.0, rng.normal(size=5))
    with pytest.raises(KernelError, match="homogeneous"):
        product(a, r)
    with pytest.raises(KernelError, match="scalar"):
        product(v, v)
    with pytest.raises(KernelError, match="domain"):
        product(a, other)
    per = Curve(2, np.arange(10.0) - 2, rng.normal(size=5), periodic=True)
    with pytest.raises(KernelError, match="periodic"):
        product(a.reparameterize(*per.domain), per)
