"""Affine and Möbius reparameterizations keep the geometry (Yang 2006 eq. 4)."""
import numpy as np
import pytest

from freecad_polarfill.errors import KernelError
from freecad_polarfill.nurbs import Curve
from freecad_polarfill.nurbs import reparam

TOL = 1e-12


def random_curve(rng, degree, n, a=-1.0, b=2.0, rational=True):
    inner = np.sort(rng.uniform(a, b, n - degree - 1))
    if inner.size >= 3:
        inner[2] = inner[1]
    knots = np.r_[[a] * (degree + 1), inner, [b] * (degree + 1)]
    w = rng.uniform(0.3, 3.0, n) if rational else None
    return Curve(degree, knots, rng.normal(size=(n, 3)), w)


def distinct_mults(knots):
    return np.unique(np.round(knots, 9), return_counts=True)[1]


@pytest.mark.parametrize("degree", [1, 2, 3, 5])
@pytest.mark.parametrize("alpha", [0.15, 0.5, 0.8])
@pytest.mark.parametrize("rational", [False, True])
def test_mobius_keeps_geometry(degree, alpha, rational):
    rng = np.random.default_rng(degree * 100 + int(alpha * 100) + rational)
    c = random_curve(rng, degree, degree + 6, rational=rational)
    m = c.mobius(alpha)
    a, b = c.domain
    assert m.domain == (a, b)
    assert m.degree == degree and m.n_ctrl == c.n_ctrl
    assert np.array_equal(distinct_mults(m.knots), distinct_mults(c.knots))
    # control points unchanged, weights positive
    assert np.allclose(m.points, c.points, rtol=0, atol=1e-12)
    assert np.all(m.weights > 0)
    s = np.linspace(a, b, 201)
    t = reparam.mobius_parameter(alpha, s, a, b)
    size = np.abs(c.points).max()
    assert np.abs(m(s) - c(t)).max() < TOL * size
    # the new knots are the images of the old ones: u(s_i) = u_i
    assert np.allclose(reparam.mobius_parameter(alpha, m.knots, a, b), c.knots,
                       rtol=0, atol=1e-12)
    # chain rule for the first derivative: C_new'(s) = C'(t) dt/ds
    y = (s - a) / (b - a)
    dxdy = alpha * (1 - alpha) / (alpha * y + (1 - alpha) * (1 - y)) ** 2
    d1 = c.evaluate(t, 1)[:, 1] * dxdy[:, None]
    assert np.abs(m.evaluate(s, 1)[:, 1] - d1).max() < 1e-10 * np.abs(d1).max()


def test_mobius_end_weights_follow_formula():
    rng = np.random.default_rng(1)
    c = random_curve(rng, 3, 8)
    alpha = 0.3
    m = c.mobius(alpha)
    w, wn = c.weights, m.weights
    ratio = (wn[-1] / wn[0]) / (w[-1] / w[0])
    assert ratio == pytest.approx((alpha / (1 - alpha)) ** 3, rel=1e-12)


def test_mobius_map_general_interval():
    """s = (2u + 1) / (0.5 u + 1) maps [-1, 2] onto [-2, 2.5]."""
    rng = np.random.default_rng(2)
    c = random_curve(rng, 4, 9)
    coef = (2.0, 1.0, 0.5, 1.0)
    m = reparam.mobius_map(c, *coef)
    u = np.linspace(-1, 2, 101)
    s = (2 * u + 1) / (0.5 * u + 1)
    assert m.domain == pytest.approx((-2.0, 2.5), rel=1e-14)
    assert np.abs(m(s) - c(u)).max() < TOL * np.abs(c.points).max()


@pytest.mark.parametrize("w0,w1", [(2.0, 5.0), (0.5, 0.5), (3.0, None)])
def test_mobius_for_end_weights(w0, w1):
    rng = np.random.default_rng(3)
    c = random_curve(rng, 3, 7)
    m = reparam.mobius_for_end_weights(c, w0, w1)
    assert m.weights[0] == pytest.approx(w0, rel=1e-13)
    if w1 is not None:
        assert m.weights[-1] == pytest.approx(w1, rel=1e-12)
        alpha = reparam.mobius_alpha_for_end_weights(c, w0, w1)
    else:
        alpha = 0.5
        assert np.allclose(m.weights / c.weights, w0 / c.weights[0], rtol=1e-13)
    a, b = c.domain
    s = np.linspace(a, b, 101)
    assert np.abs(m(s) - c(reparam.mobius_parameter(alpha, s, a, b))).max() < 1e-12 * 10
    assert m.domain == c.domain


def test_affine():
    rng = np.random.default_rng(4)
    c = random_curve(rng, 3, 7)
    r = c.reparameterize(0.0, 1.0)
    assert r.domain == (0.0, 1.0)
    s = np.linspace(0, 1, 51)
    assert np.abs(r.evaluate(s, 1)[:, 0] - c(-1 + 3 * s)).max() < TOL
    assert np.abs(r.evaluate(s, 1)[:, 1] - 3 * c.evaluate(-1 + 3 * s, 1)[:, 1]).max() \
        < 1e-11 * np.abs(c.evaluate(s, 1)).max() * 3
    per = Curve(2, np.arange(10.0), rng.normal(size=(5, 2)), periodic=True)
    rp = per.reparameterize(0.0, 1.0)
    assert rp.periodic and rp.domain == (0.0, 1.0)
    assert np.abs(rp(s) - per(2 + 5 * s)).max() < TOL * 10


def test_errors():
    rng = np.random.default_rng(5)
    c = random_curve(rng, 2, 5)
    with pytest.raises(KernelError, match="alpha"):
        c.mobius(1.2)
    with pytest.raises(KernelError, match="increasing"):
        reparam.mobius_map(c, -1.0, 0.0, 0.0, 1.0)
    with pytest.raises(KernelError, match="vanishes"):
        reparam.mobius_map(c, 0.0, 1.0, -1.0, 0.5)
    with pytest.raises(KernelError, match="empty"):
        c.reparameterize(1.0, 1.0)
    per = Curve(2, np.arange(10.0), rng.normal(size=(5, 2)), periodic=True)
    with pytest.raises(KernelError, match="to_open"):
        per.mobius(0.3)
    with pytest.raises(KernelError, match="w_end"):
        reparam.mobius_for_end_weights(c, 1.0, -2.0)
