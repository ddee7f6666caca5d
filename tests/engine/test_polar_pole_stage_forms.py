"""The pole stages' products in fewer, larger calls, against the forms they replace (seeded).

Each rewrite keeps the operations and their order, so the results must be equal bit for
bit, not only close (the bench caps are: tools' ident hash unchanged):

* :func:`pole_ring._projected_differences`: old and new rows stacked, one 2-D product
  each (was a batched (m, 2, 3) x (3, 2) product);
* :func:`pole_ring._snap`: the exact heights of the ring as given and as projected in one
  :func:`pole_ring.exact_heights` call;
* :func:`quartic._grid_poles`: one 2-D product of the (3 m, 7) rows (was batched);
* :func:`quartic._turn`: the dot products with the correction by einsum (was matmuls);
* :func:`quartic._derivatives`: forward differences on a contiguous copy of the rows.
"""
import numpy as np
import pytest

from freecad_polarfill.methods.polar import pole_ring, quartic


def _rows(rng, m, q=8, scale=10.0):
    """Radial rows (m, q + 1, 4) around a pole far from the origin (weights 1)."""
    rows = rng.normal(size=(m, q + 1, 4))
    rows[:, :, :3] += rng.uniform(-scale, scale, 3)
    rows[:, 0, :3] = rows[0, 0, :3]
    rows[..., 3] = 1.0
    return rows


@pytest.mark.parametrize("seed", range(4))
def test_projected_differences_equal_the_batched_product(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(10, 500))
    old = _rows(rng, m)
    new = old.copy()
    new[:, 1:3, :3] += rng.normal(scale=1e-12, size=(m, 2, 3))
    N = rng.normal(size=3)
    N /= np.linalg.norm(N)
    X, Y = pole_ring._frame(N)
    O = old[0, 0, :3]
    R1 = np.stack([old[:, 1, :3], new[:, 1, :3]], axis=1)             # (m, 2, 3)
    R2 = np.stack([old[:, 2, :3], new[:, 2, :3]], axis=1)
    ref = np.empty((m, 6))
    ref[:, :4] = np.matmul(R1 - O, np.stack([X, Y], axis=1)).reshape(-1, 4)
    ref[:, 4:] = (R2 - 2 * R1 + O) @ N
    got = pole_ring._projected_differences(old, new, O, X, Y, N)
    assert got.shape == (m, 6) and np.array_equal(got, ref)


@pytest.mark.parametrize("seed", range(4))
def test_snap_heights_of_the_given_ring_equal_their_own_call(seed):
    """The 'before' height of :func:`pole_ring._snap` (one call on the stacked rings) is the
    largest exact height of the given ring; 'after' is the snapped ring's, under an ulp of
    the pole's coordinates (a generic normal: the slide's own rounding, ~1e-17 here)."""
    rng = np.random.default_rng(20 + seed)
    m = int(rng.integers(10, 400))
    rows = _rows(rng, m)
    N = pole_ring.representable_normal(rng.normal(size=3))
    before_ref = float(np.abs(pole_ring.exact_heights(rows[:, 1, :3], rows[0, 0, :3], N)).max())
    out, before, after = pole_ring._snap(rows, N, pole_ring.REACH, slide=True)
    assert before == before_ref and before > 1e-3          # the random ring is far off the plane
    h = pole_ring.exact_heights(out[:, 1, :3], out[0, 0, :3], N)
    assert float(np.abs(h).max()) == after and after < np.spacing(np.abs(rows[0, 0, :3]).max())


@pytest.mark.parametrize("seed", range(4))
def test_grid_poles_and_turn_equal_the_batched_products(seed):
    rng = np.random.default_rng(40 + seed)
    m = int(rng.integers(10, 400))
    rows = _rows(rng, m, q=6)
    more = rng.normal(size=(m, 3))
    v = quartic.SCREEN_V
    pv, pu, nv, b3, c5 = quartic._grid_poles(rows, v, more)
    P = np.matmul(rows[:, :, :3].transpose(0, 2, 1), quartic._radial_weights(tuple(v)))
    assert np.array_equal(pv[:, :3 * nv], P[:, :, :nv].reshape(m, -1))
    assert np.array_equal(pu[:, :3 * nv], P[:, :, nv:].reshape(m, -1))
    k = int(rng.integers(5, 300))
    grid = dict(su=rng.normal(size=(k, 3, nv)), sv=rng.normal(size=(k, 3, nv)), b3=b3, c5=c5)
    dr, dr1 = rng.normal(size=(k, 3)), rng.normal(size=(k, 3))
    su, sv = grid["su"], grid["sv"]
    uu, vv, uv = (np.einsum("kdv,kdv->kv", a, b) for a, b in ((su, su), (sv, sv), (su, sv)))
    u1, v1 = np.matmul(dr1[:, None], su)[:, 0], np.matmul(dr1[:, None], sv)[:, 0]
    u0, v0 = np.matmul(dr[:, None], su)[:, 0], np.matmul(dr[:, None], sv)[:, 0]
    J2 = np.maximum(uu * vv - uv * uv, 1e-300)
    lin = (b3 * (vv * u1 - uv * v1) + c5 * (uu * v0 - uv * u0)) / J2
    quad = b3 * c5 * (u1 * v0 - u0 * v1) / J2
    got_lin, got_quad = quartic._turn(grid, dr, dr1, parts=True)
    assert np.array_equal(got_lin, lin) and np.array_equal(got_quad, quad)
    assert np.array_equal(quartic._turn(grid, dr, dr1), 1 + lin + quad)


def test_derivatives_equal_the_strided_differences():
    rng = np.random.default_rng(60)
    rows = _rows(rng, 137, q=6)
    R = rows[:, :5, :3]
    ref = (6 * (R[:, 1] - R[:, 0]), 30 * (R[:, 2] - 2 * R[:, 1] + R[:, 0]),
           120 * (R[:, 3] - 3 * R[:, 2] + 3 * R[:, 1] - R[:, 0]),
           360 * (R[:, 4] - 4 * R[:, 3] + 6 * R[:, 2] - 4 * R[:, 1] + R[:, 0]))
    got = quartic._derivatives(rows)
    assert all(g.shape == (137, 3) and g.flags.c_contiguous and np.array_equal(g, r)
               for g, r in zip(got, ref))


def _eq8_rows(rng, m, N, lmr, O):
    """Radial rows (m, 7, 4) whose D_vv . N poles are eq. (8) of the D_v poles with the
    form lmr = (L, M, R) in pole_ring._frame(N) (so eq. (8) holds at the poles, not of the
    splines: alpha^2 is no spline of the space)."""
    X, Y = pole_ring._frame(N)
    th = 2 * np.pi * (np.arange(m) + 0.5) / m
    a, b = 0.3 * np.cos(th), 0.2 * np.sin(th)
    q = 6
    L, M, R = lmr
    old = np.ones((m, 7, 4))
    old[:, 0, :3] = O
    old[:, 1, :3] = O + (np.outer(a, X) + np.outer(b, Y)) / q
    old[:, 2, :3] = np.outer(L * a * a + 2 * M * a * b + R * b * b, N) / (q * (q - 1)) \
        + 2 * old[:, 1, :3] - O
    old[:, 3:, :3] = old[:, 2:3, :3]
    return old


def _turned(H, X, Y, angle):
    """The form H (2, 2) of the frame X, Y given in the frame turned by angle: (H0, X0, Y0)."""
    c, s = np.cos(angle), np.sin(angle)
    X0, Y0 = c * X + s * Y, -s * X + c * Y
    T = np.array([[X @ X0, Y @ X0], [X @ Y0, Y @ Y0]])            # (X, Y) coordinates -> (X0, Y0)
    Ti = np.linalg.inv(T)
    return Ti.T @ np.asarray(H, float) @ Ti, X0, Y0


def test_form_in_frame_keeps_the_form():
    """pole_ring._form_in_frame: the same quadratic form on every tangent vector, read in
    another orthonormal frame of the plane."""
    rng = np.random.default_rng(90)
    N = pole_ring.representable_normal(rng.normal(size=3))
    X, Y = pole_ring._frame(N)
    H0, X0, Y0 = _turned([[0.7, 0.1], [0.1, -0.4]], X, Y, 0.7)
    L, M, R = pole_ring._form_in_frame(H0, X0, Y0, X, Y)
    assert np.allclose([L, M, R], [0.7, 0.1, -0.4], rtol=0, atol=1e-15)
    for w in rng.normal(size=(5, 2)):
        v = w[0] * X + w[1] * Y                                   # a tangent vector
        v0 = np.array([v @ X0, v @ Y0])
        assert abs(v0 @ H0 @ v0 - (L * w[0] ** 2 + 2 * M * w[0] * w[1] + R * w[1] ** 2)) < 1e-15


def test_second_ring_moves_with_the_given_pole_form():
    """second_ring_moves with the pole form given (in a turned frame) instead of refitted:
    given the refitted form itself, the same moves to rounding; given the form the rows'
    poles were built with, eq. (8) against it is restored for the slid rows (their own
    residual against it included: the old rows hold it at the poles only), which the
    refit leaves."""
    from freecad_polarfill.methods.polar import space
    from freecad_polarfill.methods.polar.conditions import fit_lmr
    from freecad_polarfill.methods.polar.space import periodic_knots
    rng = np.random.default_rng(91)
    knots = periodic_knots(np.linspace(0, 1, 41), np.ones(41, int), 6)
    m = space.n_ctrl(knots, 6)
    N = pole_ring.representable_normal([0.02, -0.01, 1.0])
    X, Y = pole_ring._frame(N)
    lmr = (0.7, 0.1, -0.4)
    O = np.array([2.0, -3.0, 7.0])
    old = _eq8_rows(rng, m, N, lmr, O)
    move = (rng.normal(size=(m, 2)) * 1e-9 * 0.3) @ np.stack([X, Y])
    new = old.copy()
    new[:, 1, :3] += move
    new[:, 2, :3] += 2 * move
    q = 6
    t = space.sample_params(knots, 6, 8)
    B, cols = space.design_rows(knots, 6, t)

    def eq8(rows, form):                 # eq. (8)'s residual at the fit points
        dv = q * space.spline_values(B, cols, rows[:, 1, :3] - O)
        sv = q * (q - 1) * space.spline_values(B, cols, rows[:, 2, :3] - 2 * rows[:, 1, :3] + O)
        al, be = dv @ X, dv @ Y
        res = form[0] * al * al + 2 * form[1] * al * be + form[2] * be * be - sv @ N
        return res, (al, be, sv @ N)
    refit_form = fit_lmr(*eq8(old, lmr)[1])[0]
    refit = pole_ring.second_ring_moves(old, new, N, knots, 6)
    H = np.array([[refit_form[0], refit_form[1]], [refit_form[1], refit_form[2]]])
    same = pole_ring.second_ring_moves(old, new, N, knots, 6, _turned(H, X, Y, 1.1))
    assert np.abs(same - refit).max() <= 1e-6 * np.abs(refit).max() and np.abs(refit).max() > 0

    def fixed(moves):
        out = new.copy()
        out[:, 2, :3] += np.outer(moves, N)
        return out
    true = _turned([[lmr[0], lmr[1]], [lmr[1], lmr[2]]], X, Y, 1.1)
    given = pole_ring.second_ring_moves(old, new, N, knots, 6, true)
    before = np.abs(eq8(new, lmr)[0]).max()
    after, after_refit = (np.abs(eq8(fixed(x), lmr)[0]).max() for x in (given, refit))
    print("eq. 8 residual against the rows' form: slid", before, "given form", after,
          "refitted", after_refit)
    assert after <= 0.1 * before and after <= 0.1 * after_refit
    # g2_first_ring hands the form over to second_ring_moves; the first ring is its own snap
    out = pole_ring.g2_first_ring(old, N, knots, 6, pole_form=true)[0]
    ref = pole_ring.g2_first_ring(old, N, knots, 6)[0]
    assert np.array_equal(out[:, 1], ref[:, 1]) and not np.array_equal(out[:, 2], ref[:, 2])
