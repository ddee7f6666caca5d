"""The vectorised kernels of the polar engine against their definitions written out with
Python loops (monomial by monomial, series term by series term): the same numbers to
rounding, or exactly where the arithmetic is the same."""
from math import comb, factorial

import numpy as np
import pytest

from freecad_polarfill.methods.polar import breaks, hermite, pole_height, quadric, space
from freecad_polarfill.methods.polar import fill as polar_fill
from freecad_polarfill.methods.polar.join import cross
from freecad_polarfill.methods.polar.taylor import _synthetic_division


def _mul_loops(a, b):
    """Truncated Cauchy product, term by term."""
    K = a.shape[-1]
    out = np.zeros(np.broadcast(a, b).shape)
    for i in range(K):
        for j in range(K - i):
            out[..., i + j] += a[..., i] * b[..., j]
    return out


def _random_field(rng, deg=6):
    ex = pole_height._exponents(deg)
    X0, Y0, N0 = np.linalg.qr(rng.normal(size=(3, 3)))[0].T
    return pole_height.HeightField(rng.normal(size=3), X0, Y0, N0, 1.7,
                                   rng.normal(size=len(ex)), (0.0, 0.0), 5.0)


@pytest.mark.parametrize("K", [1, 2, 4, 5])
def test_series_product_and_powers_equal_the_term_by_term_sums(K):
    rng = np.random.default_rng(K)
    a, b = rng.normal(size=(2, 3, 40, K))
    assert np.abs(pole_height._mul(a, b) - _mul_loops(a, b)).max() <= 1e-14 * np.abs(a).max() ** 2
    for deg in (0, 1, 2, 5, 6, 7):
        p = pole_height._series_powers(a, deg)
        want = np.zeros((deg + 1,) + a.shape)
        want[0, ..., 0] = 1.0
        for i in range(deg):
            want[i + 1] = _mul_loops(want[i], a)
        assert p.shape == want.shape
        assert np.abs(p - want).max() <= 1e-13 * max(1.0, np.abs(want).max())


@pytest.mark.parametrize("shared", [False, True])
def test_implicit_series_equals_the_monomial_sum(shared):
    """z - F along radial curves, F summed monomial by monomial with loop products; with
    ``shared`` all curves start at one point (a cap's pole: the top coefficient then comes
    from the polynomial re-expanded there, pole_height._implicit_top_at_pole)."""
    rng = np.random.default_rng(7)
    field = _random_field(rng)
    taylor = rng.normal(size=(30, 5, 3)) + field.c
    if shared:
        taylor[:, 0] = taylor[0, 0]
        taylor[:, 1:] *= 0.3                     # curves of a cap: short series terms
    got = pole_height._implicit_series(field, taylor)
    q = taylor.copy()
    q[:, 0] -= field.c
    q = q @ np.stack([field.X0, field.Y0, field.N0], axis=1) / field.rho
    F = np.zeros(q.shape[:2])
    for (i, j), c in zip(field.ex, field.coef):
        term = np.zeros(q.shape[:2])
        term[:, 0] = 1.0
        for _ in range(i):
            term = _mul_loops(term, q[..., 0])
        for _ in range(j):
            term = _mul_loops(term, q[..., 1])
        F += c * term
    want = q[..., 2] - F
    assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()
    for K in (1, 3, 5):                 # the top coefficient alone, as match_pole takes it
        top = pole_height._implicit_top(field, taylor[:, :K])
        assert np.abs(top - want[:, K - 1]).max() <= 1e-12 * np.abs(want).max()
    if shared:                          # the shifted form is the one that ran
        K = 4
        top = pole_height._implicit_top_at_pole(field, pole_height._frame_series(
            field, taylor[:, :K]))
        assert np.abs(top - want[:, K - 1]).max() <= 1e-12 * np.abs(want).max()
        assert np.abs(want[:, K - 1]).max() > 1e-3 * np.abs(want).max()   # not a trivial 0


def test_taylor_of_bezier_rows_equals_the_iterated_differences():
    """pole_height._taylor (one product with the differences to the pole row) against
    C(q, k) Delta^k R_0 by repeated differences, rows far from the origin."""
    rng = np.random.default_rng(3)
    rows = rng.normal(size=(40, 9, 3)) * 0.2 + np.array([30.0, -12.0, 7.0])
    got = pole_height._taylor(rows, 4)
    want, d = [rows[:, 0]], rows[:, :5]
    for k in range(1, 5):
        d = d[:, 1:] - d[:, :-1]
        want.append(comb(8, k) * d[:, 0])
    want = np.stack(want, axis=1)
    assert np.array_equal(got[:, 0], want[:, 0])
    assert np.abs(got[:, 1:] - want[:, 1:]).max() <= 1e-13 * np.abs(want[:, 1:]).max()


@pytest.mark.parametrize("order", [0, 1, 2, 3])
def test_partials_and_origin_equal_the_monomial_partials(order):
    rng = np.random.default_rng(10 + order)
    field = _random_field(rng)
    x, y = rng.uniform(-1.2, 1.2, (2, 300))
    got = field.partials(x, y, order)
    want = [pole_height._monomials(x, y, field.ex, o - dy, dy) @ field.coef
            for o in range(order + 1) for dy in range(o + 1)]
    assert got.shape == (len(want), x.size)
    for a, b in zip(got, want):
        assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max())
    o = np.zeros(1)
    assert np.array_equal(np.array(field.origin()), field.partials(o, o, 2)[:, 0])


def test_monomial_design_equals_powers_of_the_exponents():
    rng = np.random.default_rng(3)
    ex = pole_height._exponents(6)
    x, y = rng.uniform(-1, 1, (2, 50))
    for dx, dy in ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)):
        i, j = ex[:, 0], ex[:, 1]
        ci = np.array([factorial(a) / factorial(a - dx) if a >= dx else 0.0 for a in i])
        cj = np.array([factorial(b) / factorial(b - dy) if b >= dy else 0.0 for b in j])
        want = ci * cj * x[:, None] ** np.maximum(i - dx, 0) * y[:, None] ** np.maximum(j - dy, 0)
        assert np.abs(pole_height._monomials(x, y, ex, dx, dy) - want).max() <= 1e-14 * 30


def test_distance_is_the_graph_offset_over_the_slope_factor():
    rng = np.random.default_rng(5)
    field = _random_field(rng)
    P = field.c + rng.normal(size=(7, 4, 3))
    d, n = field.distance(P)
    q = field.local(P).reshape(-1, 3)
    F, Fx, Fy = (pole_height._monomials(q[:, 0], q[:, 1], field.ex, *e) @ field.coef
                 for e in ((0, 0), (1, 0), (0, 1)))
    g = np.sqrt(1 + Fx ** 2 + Fy ** 2)
    want_n = (np.outer(-Fx, field.X0) + np.outer(-Fy, field.Y0) + field.N0) / g[:, None]
    assert d.shape == (7, 4) and n.shape == (7, 4, 3)
    assert np.abs(d.ravel() - field.rho * (q[:, 2] - F) / g).max() <= 1e-12 * np.abs(d).max()
    assert np.abs(n.reshape(-1, 3) - want_n).max() <= 1e-13
    d2, none = field.distance(P, normals=False)
    assert none is None and np.array_equal(d2, d)


@pytest.mark.parametrize("P, n", [(0, 0), (1, 2), (3, 1), (5, 2), (7, 2), (4, 4)])
def test_synthetic_division_gives_the_taylor_coefficients(P, n):
    rng = np.random.default_rng(P * 10 + n)
    c = rng.normal(size=(P + 1, 2, 60))
    x = rng.uniform(-1, 1, 60)
    got = _synthetic_division(c, x, n)
    for r in range(n + 1):
        want = sum(comb(j, r) * c[j] * x ** (j - r) for j in range(r, P + 1)) if r <= P \
            else np.zeros_like(c[0])
        assert np.abs(got[r] - want).max() <= 1e-13 * 2 ** P


def test_degree_elevation_keeps_the_curve_and_its_end_rows():
    rng = np.random.default_rng(2)
    rows = rng.normal(size=(9, 7, 4))
    up = hermite.elevate_v(rows, 9)
    v = np.linspace(0, 1, 11)

    def bez(r):
        q = r.shape[1] - 1
        B = np.array([comb(q, i) * v ** i * (1 - v) ** (q - i) for i in range(q + 1)]).T
        return np.einsum("vi,mid->mvd", B, r)
    assert up.shape == (9, 10, 4)
    assert np.abs(bez(up) - bez(rows)).max() <= 1e-13 * np.abs(rows).max()
    assert np.array_equal(up[:, 0], rows[:, 0]) and np.array_equal(up[:, -1], rows[:, -1])
    assert hermite.elevate_v(rows, 6) is rows


def test_quadric_rows_are_the_tangential_gradients():
    rng = np.random.default_rng(4)
    q = rng.normal(size=(40, 3))
    nrm = rng.normal(size=(40, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    R = quadric._rows(q, nrm)
    t1 = cross(nrm, np.eye(3)[np.argmin(np.abs(nrm), axis=1)])
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = cross(nrm, t1)
    for k in range(0, 40, 7):          # grad Q . t of every coefficient by finite formula
        x, y, z = q[k]
        grad = np.array([[2 * x, 0, 0, 2 * y, 2 * z, 0, 1, 0, 0, 0],
                         [0, 2 * y, 0, 2 * x, 0, 2 * z, 0, 1, 0, 0],
                         [0, 0, 2 * z, 0, 2 * x, 2 * y, 0, 0, 1, 0]])
        assert np.abs(R[40 + k] - t1[k] @ grad).max() <= 1e-14 * 10
        assert np.abs(R[80 + k] - t2[k] @ grad).max() <= 1e-14 * 10
        assert np.allclose(R[k], [x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z,
                                  x, y, z, 1.0], rtol=0, atol=1e-15 * 10)


def test_merge_keeps_the_largest_multiplicity_of_close_breaks():
    u = np.array([0.5, 0.2, 0.2 + 1e-13, 0.9, 1 - 1e-14, 0.5, 0.7])
    mult = np.array([2, 1, 4, 3, 5, 1, 2])
    got_u, got_m = breaks.merge(u, mult)
    assert np.allclose(got_u, [0.0, 0.2, 0.5, 0.7, 0.9], atol=1e-12)
    assert got_m.tolist() == [5, 4, 2, 2, 3]


def test_dense_least_squares_adds_the_wrapped_columns():
    knots = space.periodic_knots(np.arange(5) / 5, np.ones(5, int), 3)
    t = space.sample_params(knots, 3, 6)
    rng = np.random.default_rng(8)
    poles = rng.normal(size=(5, 2))
    vals = space.values(knots, 3, poles, t)
    assert np.abs(space.lsq_dense(knots, 3, t, vals) - poles).max() <= 1e-12


def test_height_pole_of_fill_on_an_exact_quartic_graph():
    """fill._height_pole (degree 4, power tables) recovers a quartic graph's point and normal
    over the centroid exactly (the graph lies in its space)."""
    rng = np.random.default_rng(6)
    ex = pole_height._exponents(4)
    coef = rng.normal(size=len(ex)) * 0.1
    th = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    x, y = np.cos(th) * (1 + 0.1 * np.sin(3 * th)), np.sin(th)
    x, y = x - x.mean(), y - y.mean()

    def F(dx, dy):
        return pole_height._monomials(x, y, ex, dx, dy) @ coef
    q = np.column_stack([x, y, F(0, 0)])
    e = np.eye(3)
    O, N = polar_fill._height_pole(q, F(1, 0), F(0, 1), np.zeros(3), e[0], e[1], e[2], 1.0)
    gx, gy = coef[5], coef[1]                  # exponents (1, 0) and (0, 1)
    assert np.abs(O - [0, 0, coef[0]]).max() <= 1e-12
    assert np.abs(N - np.array([-gx, -gy, 1]) / np.sqrt(1 + gx * gx + gy * gy)).max() <= 1e-12


@pytest.mark.parametrize("x", [np.zeros(0), np.array([0.3]),
                               np.array([0.0, 0.0, 0.5, 0.5, 0.5, 1.0]),
                               np.sort(np.random.default_rng(1).integers(0, 9, 40) / 8.0)])
def test_sorted_unique_is_numpy_unique_on_sorted_knots(x):
    u, c = np.unique(x, return_counts=True)
    got_u, got_c = space.sorted_unique(x, return_counts=True)
    assert np.array_equal(got_u, u) and np.array_equal(got_c, c)
    assert np.array_equal(space.sorted_unique(x), u)
