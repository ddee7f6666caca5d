"""Pole data from a height polynomial fitted to the boundary jets (polar.pole_height) and
a cap that follows it: holes cut from exact polynomial graphs that are no quadric."""
import numpy as np
import pytest

from freecad_polarfill.analysis_pole import pole_spread
from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods import get
from freecad_polarfill.methods.polar import fill as polar_fill
from freecad_polarfill.methods.polar import pole_height, quadric
from freecad_polarfill.methods.polar.construct import frame
from freecad_polarfill.methods.polar.join import HoleJets

from polar_cases import edge_metrics, interp

#: z = G(x, y): a bump field of degree 4 (no quadric), and its coefficients' exponents.
TERMS = {(0, 0): 0.4, (1, 0): 0.15, (0, 1): -0.1, (2, 0): -0.06, (1, 1): 0.02, (0, 2): -0.04,
         (3, 0): 0.012, (1, 2): -0.01, (2, 1): 0.006, (4, 0): -0.002, (2, 2): 0.0015}


def G(x, y, dx=0, dy=0):
    """Partial d^(dx+dy) G / dx^dx dy^dy at (x, y)."""
    out = np.zeros_like(np.asarray(x, float))
    for (i, j), c in TERMS.items():
        if i < dx or j < dy:
            continue
        ci = np.prod(np.arange(i - dx + 1, i + 1)) if dx else 1
        cj = np.prod(np.arange(j - dy + 1, j + 1)) if dy else 1
        out = out + c * ci * cj * x ** (i - dx) * y ** (j - dy)
    return out


def graph_hole(n=5, radius=3.0, phase=0.3):
    """n-gon hole in the graph z = G(x, y): straight sides in the plane, neighbour
    ``S(t, s) = (p(t) + s w, G(p(t) + s w))`` with w the inward plane normal of the side
    (sides counter-clockwise, so ``C' x D`` points up): D = S_s, E = S_ss exact."""
    phi = phase + 2 * np.pi * np.arange(n) / n
    V = radius * np.c_[np.cos(phi), np.sin(phi)]
    sides = []
    for k in range(n):
        A, B = V[k], V[(k + 1) % n]
        e = (B - A) / np.linalg.norm(B - A)
        w = np.array([-e[1], e[0]])

        def C(t, A=A, B=B):
            p = A + t[:, None] * (B - A)
            return np.c_[p, G(p[:, 0], p[:, 1])]

        def D(t, A=A, B=B, w=w):
            p = A + t[:, None] * (B - A)
            slope = G(p[:, 0], p[:, 1], 1, 0) * w[0] + G(p[:, 0], p[:, 1], 0, 1) * w[1]
            return np.c_[np.tile(w, (len(t), 1)), slope]

        def E(t, A=A, B=B, w=w):
            p = A + t[:, None] * (B - A)
            x, y = p[:, 0], p[:, 1]
            h = G(x, y, 2, 0) * w[0] ** 2 + 2 * G(x, y, 1, 1) * w[0] * w[1] + G(x, y, 0, 2) * w[1] ** 2
            return np.c_[np.zeros((len(t), 2)), h]
        sides.append(Side(interp(C), interp(D), interp(E), name=f"line{k}"))
    return Hole(sides)


def _samples(hole):
    jets = HoleJets(hole)
    pts, nrm = polar_fill._samples(hole, jets=jets)
    return pts, nrm, pole_height.second_order(jets, *polar_fill._sample_at(hole)), hole.size()


def _graph_pole(x, y):
    """Point, unit normal and (L, M, R) in ``frame(normal)`` of the graph over (x, y)."""
    gx, gy = G(x, y, 1, 0), G(x, y, 0, 1)
    N = np.array([-gx, -gy, 1.0]) / np.sqrt(1 + gx * gx + gy * gy)
    X, Y, N = frame(N)
    Hs = np.array([[G(x, y, 2, 0), G(x, y, 1, 1)], [G(x, y, 1, 1), G(x, y, 0, 2)]])
    # tangent vector a = (a_x, a_y, grad G . a_xy): II(a, b) = a_xy^T Hess b_xy N_z
    P = np.stack([X[:2], Y[:2]])
    H = P @ Hs @ P.T * N[2]
    return np.array([x, y, G(x, y)]), N, (H[0, 0], H[0, 1], H[1, 1])


@pytest.mark.parametrize("n", [4, 5, 6])
def test_height_field_pole_on_a_polynomial_graph(n):
    """Boundary data of a degree-4 graph seen over the (tilted) mean plane, where it is
    no polynomial: the degree-6 field's pole lies on the graph, with its normal and
    L, M, R, ten times closer than the degree-4 points-and-slopes fit of
    :func:`fill.estimate_pole` (measured: 3e-4 / 5e-3 in height, 4e-4 / 8e-3 rad)."""
    hole = graph_hole(n)
    pts, nrm, second, size = _samples(hole)
    field = pole_height.fit_height(pts, nrm, size, second=second)
    assert field is not None and field.residual[0] < 1e-5 * 3 and field.residual[1] < 1e-3
    O, N, lmr = field.pole()
    q = (O - field.c) @ np.stack([field.X0, field.Y0, field.N0], axis=1)
    assert np.hypot(q[0], q[1]) < 1e-12 * size               # over the centroid
    P, Ng, lmr_g = _graph_pole(O[0], O[1])
    O4, N4, _ = polar_fill.estimate_pole(hole)
    P4, Ng4, _ = _graph_pole(O4[0], O4[1])
    dz, dz4 = abs(O[2] - P[2]), abs(O4[2] - P4[2])
    ang, ang4 = np.linalg.norm(np.cross(N, Ng)), np.linalg.norm(np.cross(N4, Ng4))
    print(n, "height", dz, dz4, "angle", ang, ang4)
    assert dz < 1e-4 * size and dz < dz4 / 5
    assert ang < 1e-3 and ang < ang4 / 5
    assert np.abs(np.subtract(lmr, lmr_g)).max() < 1e-2 * np.abs(lmr_g).max()
    # the field's signed distance from points of the true graph inside the hole
    rng = np.random.default_rng(4)
    xy = rng.uniform(-1.5, 1.5, (200, 2))
    d, _ = field.distance(np.c_[xy, G(xy[:, 0], xy[:, 1])])
    print("field distance inside", np.abs(d).max())
    assert np.abs(d).max() < 1e-4 * size


def test_height_fallback_needs_second_order_and_no_quadric():
    """No quadric through a graph with cubic terms; without second-order data no
    fallback (a degree-6 field is poorly determined inside from points and normals)."""
    hole = graph_hole(5)
    pts, nrm, second, size = _samples(hole)
    O, N, _ = polar_fill.estimate_pole(hole)
    assert quadric._fit_quadric(pts, nrm, O, N, size) is None
    assert quadric.fit_pole(pts, nrm, O, N, size) is None
    called = []
    out = quadric.fit_pole(pts, nrm, O, N, size, second=lambda: called.append(1) or second)
    assert called == [1] and isinstance(out[4], pole_height.HeightField)
    # a steep boundary (a neighbour normal 70 deg off the mean) is no graph: no field
    tilt = nrm.copy()
    tilt[0] = np.array([np.sin(1.2), 0.0, np.cos(1.2)])
    assert pole_height.fit_height(pts, tilt, size, second=second) is None


def test_match_pole_puts_radial_curves_on_the_field():
    """After :func:`pole_height.match_pole` the radial curves' distance from the field
    is O(v^5): it falls by ~2^5 per halving of v (before: ~2^3, the cubic term)."""
    hole = graph_hole(5)
    pts, nrm, second, size = _samples(hole)
    field = pole_height.fit_height(pts, nrm, size, second=second)
    O, N, (L, M, R) = field.pole()
    X, Y, N = frame(N)
    m = 24
    ang = 2 * np.pi * np.arange(m) / m
    a, b = np.cos(ang), np.sin(ang)
    d1 = np.outer(a, X) + np.outer(b, Y)
    d2 = np.outer(L * a * a + 2 * M * a * b + R * b * b, N)
    rows = np.zeros((m, 9, 4))
    rows[..., 3] = 1.0
    q = 8
    rows[:, 0, :3] = O
    rows[:, 1, :3] = O + d1 / q
    rows[:, 2, :3] = 2 * rows[:, 1, :3] - O + d2 / (q * (q - 1))
    rows[:, 3:, :3] = rows[:, 2:3, :3] + 0.05 * np.arange(1, 7)[None, :, None] * d1[:, None]
    from math import comb

    def dist(rw, v):
        B = np.array([comb(q, i) * v ** i * (1 - v) ** (q - i) for i in range(q + 1)])
        return np.abs(field.distance(np.einsum("i,mid->md", B, rw[..., :3]))[0]).max()
    out = pole_height.match_pole(rows, field, N)
    assert np.array_equal(out[:, [0, 1, 2, 5, 6, 7, 8]], rows[:, [0, 1, 2, 5, 6, 7, 8]])
    r0 = dist(rows, 0.02) / dist(rows, 0.01)
    r1 = dist(out, 0.02) / dist(out, 0.01)
    print("ratios before/after", r0, r1)
    assert 6 < r0 < 10 and 24 < r1 < 40


def _graph_distance(S, m=(161, 41)):
    u, v = np.meshgrid(np.linspace(0, 1, m[0]), np.linspace(0, 1, m[1]))
    P = S.evaluate(u.ravel(), v.ravel())
    return np.abs(P[:, 2] - G(P[:, 0], P[:, 1])).max()


@pytest.mark.parametrize("n", [5, 6])
def test_cap_follows_the_graph(n, monkeypatch):
    hole = graph_hole(n)
    (S,), rep = get("polar")(hole)                   # fill passes the second-order data
    fit = quadric.fit_pole
    monkeypatch.setattr(quadric, "fit_pole",          # the degree-4 pole of before
                        lambda pts, nrm, O, N, size, second=None: fit(pts, nrm, O, N, size))
    (S0,), rep0 = get("polar")(hole)
    assert rep["pole_model"] == "height" and rep0["pole_model"] is None
    d, d0 = _graph_distance(S), _graph_distance(S0)
    size = hole.size()
    print(n, "distance from the graph: height field", d, "before", d0, rep["quadric_distance"])
    assert rep["degrees"] == (6, 8) and d < d0 / 5 and d < 1e-3 * size
    g0, g1, _ = edge_metrics(S, hole, rep["pole"], trim=0.01)
    assert g0 <= 1e-7 * size and g1 <= 2e-3
    assert edge_metrics(S, hole, rep["pole"], trim=0.1)[2] <= 1e-3
    sp = pole_spread(S, "v0")["spread_rel"]
    print("pole spread", sp)
    assert sp[1e-4] <= 1e-3 and sp[1e-4] < sp[1e-3] < sp[1e-2]
    assert S.weights.min() > 0


def test_height_field_partials_equal_the_monomial_sums():
    """HeightField.partials (power tables and a coefficient matrix) equals the sum
    over the monomials' own partials, to rounding, up to second order."""
    rng = np.random.default_rng(3)
    ex = pole_height._exponents(6)
    coef = rng.normal(size=len(ex))
    e = np.eye(3)
    H = pole_height.HeightField(np.zeros(3), e[0], e[1], e[2], 1.0, coef, (0.0, 0.0), 1.0)
    x, y = rng.uniform(-1, 1, (2, 500))
    got = H.partials(x, y, 2)
    want = [pole_height._monomials(x, y, ex, o - dy, dy) @ coef
            for o in range(3) for dy in range(o + 1)]
    for a, b in zip(got, want):
        assert np.abs(a - b).max() <= 1e-13 * max(1.0, np.abs(b).max())


def test_second_order_from_the_component_major_jets_equals_the_row_jets():
    """second_order takes C', C'', D, D', E from HoleJets.jets_cm; the same figures as from
    HoleJets.jets (the row-major evaluation with the general quotient rule) to rounding
    (second derivatives of degree-5 pieces at their far ends: 6e-12 relative here)."""
    hole = graph_hole(5)
    jets = HoleJets(hole)
    k, t = polar_fill._sample_at(hole)
    got = pole_height.second_order(jets, k, t)
    (_, C1, C2), (D, D1), E = jets.jets(k, t)
    n = np.cross(C1, D)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    want = (C1, D, np.sum(C2 * n, axis=1), np.sum(D1 * n, axis=1), np.sum(E * n, axis=1))
    for g, w in zip(got, want):
        assert g.shape == w.shape
        assert np.abs(g - w).max() <= 1e-10 * max(np.abs(w).max(), 1.0)


def test_height_least_squares_equal_the_svd_solution_and_fall_back_when_ill_conditioned():
    """pole_height._lstsq (corrected semi-normal equations) against numpy's SVD solution:
    the same coefficients to 1e-12 on a well-conditioned height fit (the graph hole's own
    system), and the SVD solution itself on a system of condition 1e8."""
    hole = graph_hole(5)
    pts, nrm = polar_fill._samples(hole)
    jets = HoleJets(hole)
    second = pole_height.second_order(jets, *polar_fill._sample_at(hole))
    got = {}
    real = pole_height._lstsq
    pole_height._lstsq = lambda A, b: got.update(A=A, b=b) or real(A, b)
    try:
        assert pole_height.fit_height(pts, nrm, hole.size(), second=second) is not None
    finally:
        pole_height._lstsq = real
    A, b = got["A"], got["b"]
    ref = np.linalg.lstsq(A, b, rcond=None)[0]
    print("cond", np.linalg.cond(A))
    assert np.abs(real(A, b) - ref).max() <= 1e-12 * np.abs(ref).max()
    rng = np.random.default_rng(4)
    U, _ = np.linalg.qr(rng.normal(size=(300, 12)))
    V, _ = np.linalg.qr(rng.normal(size=(12, 12)))
    B = U @ np.diag(np.logspace(0, -8, 12)) @ V.T
    y = rng.normal(size=300)
    assert np.array_equal(real(B, y), np.linalg.lstsq(B, y, rcond=None)[0])
