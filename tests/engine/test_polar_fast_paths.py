"""Fast paths of the polar engine against their definitions, bit for bit (seeded).

Each fast path computes the same floating-point operations as the plain
formula it replaces, only on fewer elements or with less array overhead, so the
results must be *equal*, not close: the pole's first two rings are placed to a
fraction of an ulp (pole_ring), where any rounding change would show.  One
exception: :func:`pole_ring.second_ring_moves` projects before it evaluates, to
a stated tolerance (its test says why).
"""
import numpy as np
import pytest

from freecad_polarfill.methods.polar import pole_ring, quartic, space
from freecad_polarfill.methods.polar.conditions import fit_lmr
from freecad_polarfill.methods.polar.space import periodic_knots
from freecad_polarfill.methods.polar.taylor import TaylorSet
from freecad_polarfill.nurbs import Curve


# -- pole_ring: the reference algorithms (the definitions in the module docstring) ----------
def _ref_normal(N):
    """representable_normal as array code: tiny components 0, near-equal magnitudes equal."""
    N = np.array(N, float) / np.linalg.norm(N)
    small = np.abs(N) < pole_ring.TILT_MAX
    small[np.argmax(np.abs(N))] = False
    N[small] = 0.0
    a = np.abs(N)
    order = np.argsort(a, kind="stable")
    groups = np.cumsum(np.r_[0, np.diff(a[order]) > pole_ring.EQUAL_RTOL * a.max()])
    for g in np.unique(groups):
        idx = order[groups == g]
        if a[idx[0]] > 0 and idx.size > 1:
            N[idx] = np.sign(N[idx]) * a[idx].mean()
    return N / np.linalg.norm(N)


def _ref_snap(rows, N, reach, slide):
    """Steps 1-3 on every pole (3 on those above the grid floor), a move kept where it
    lowers the exact height."""
    out = np.array(rows, float)
    O = out[0, 0, :3]
    d = out[:, 1, :3] - O
    before = float(np.abs(pole_ring.exact_heights(out[:, 1, :3], O, N)).max())
    R1 = O + (d - np.outer(d @ N, N))
    radius = float(np.linalg.norm(d, axis=1).max())
    a = int(np.argmax(np.abs(N)))

    def axis(R, h):
        ulp = np.spacing(np.abs(R[:, a]))
        moved = R.copy()
        moved[:, a] += np.rint(-h / (ulp * N[a])) * ulp
        return moved

    def grid(R, h):
        ulp = np.spacing(np.abs(R))
        r = np.arange(-reach, reach + 1)
        g = np.stack(np.meshgrid(r, r, r, indexing="ij"), axis=-1).reshape(-1, 3)
        g = g[np.argsort(np.abs(g).sum(axis=1), kind="stable")]
        est = h[:, None] + (ulp * N) @ g.T
        return R + g[np.argmin(np.abs(est), axis=1)] * ulp
    steps = [axis] + ([lambda R, h: pole_ring._slide(R, h, O, N, radius)] if slide else []) \
        + [grid]
    h = pole_ring.exact_heights(R1, O, N)
    for step in steps:
        moved = step(R1, h)
        hm = pole_ring.exact_heights(moved, O, N)
        better = np.abs(hm) < np.abs(h)
        if step is grid:          # heights at the floor are final: no grid search there
            better &= np.abs(h) > pole_ring.GRID_FLOOR_RTOL * radius
        R1, h = np.where(better[:, None], moved, R1), np.where(better, hm, h)
    out[:, 1, :3] = R1
    return out, before, float(np.abs(h).max())


def _normals(rng, count):
    """Unit-ish normals with the awkward cases: nearly on an axis, near-equal magnitudes."""
    out = []
    for _ in range(count):
        N = rng.normal(size=3)
        kind = rng.integers(5)
        if kind == 1:
            N[rng.integers(3)] = rng.choice([1e-10, -3e-11, 5e-9, 0.0])
        elif kind == 2:
            N = np.sign(N) * (1 + rng.normal(size=3) * 1e-14)
        elif kind == 3:
            N[:2] = np.sign(N[:2]) * abs(N[0]) * (1 + rng.normal(size=2) * 1e-14)
        elif kind == 4:
            N = np.eye(3)[rng.integers(3)] * rng.choice([1, -1]) + rng.normal(size=3) * 1e-10
        out.append(N)
    return out


def test_representable_normal_and_frame_match_the_array_definitions():
    rng = np.random.default_rng(11)
    for N in _normals(rng, 3000):
        got, ref = pole_ring.representable_normal(N), _ref_normal(N)
        assert np.array_equal(got, ref) and np.array_equal(np.signbit(got), np.signbit(ref))
        X, Y = pole_ring._frame(got)
        Xr = np.eye(3)[int(np.argmin(np.abs(got)))]
        Xr = Xr - (Xr @ got) * got
        Xr /= np.linalg.norm(Xr)
        assert np.array_equal(X, Xr) and np.array_equal(Y, np.cross(got, Xr))
    # the documented cases: an axis normal 3e-11 off keeps the axis, (1, 1, 1) stays equal
    assert np.array_equal(pole_ring.representable_normal([3e-11, -2e-11, 1.0]), [0, 0, 1.0])
    e = pole_ring.representable_normal([1, 1 + 4e-14, -1])
    assert abs(e[0]) == abs(e[1]) == abs(e[2])


def _rows(rng, m, N, radius, far):
    """Radial rows (m, 4, 4) of a cap pole far from the origin: ring 1 near the plane of N."""
    O = far + rng.normal(size=3) * 0.1
    X, Y = pole_ring._frame(N)
    ang = np.sort(rng.uniform(0, 2 * np.pi, m))
    rows = np.ones((m, 4, 4))
    rows[:, 0, :3] = O
    for j in range(1, 4):
        r = radius * j * (1 + 0.1 * rng.normal(size=m))
        rows[:, j, :3] = O + np.outer(r * np.cos(ang), X) + np.outer(r * np.sin(ang), Y) \
            + np.outer(rng.normal(size=m) * 1e-14 * j ** 2, N)
    return rows


@pytest.mark.parametrize("slide", [False, True])
def test_snap_on_the_poles_that_need_it_equals_the_full_array_snap(slide):
    rng = np.random.default_rng(5 + slide)
    moved = 0
    for N0 in _normals(rng, 120):
        N = pole_ring.representable_normal(N0)
        rows = _rows(rng, int(rng.integers(20, 90)), N, 10 ** rng.uniform(-2, 0),
                     rng.normal(size=3) * 10 ** rng.uniform(0, 1.5))
        got = pole_ring._snap(rows, N, pole_ring.REACH, slide)
        ref = _ref_snap(rows, N, pole_ring.REACH, slide)
        assert np.array_equal(got[0], ref[0]) and got[1:] == ref[1:]
        assert got[2] <= got[1]
        moved += int(np.count_nonzero(got[0] != rows))
    assert moved > 1000                      # the moves happened (the test sees them)


def test_second_ring_moves_equal_the_per_column_definition():
    """second_ring_moves projects the poles onto X, Y, N before evaluating (6 spline
    columns, not 12 and six (k, 3) products): the same linear maps in another order, so
    equal to rounding, not bit for bit.  The moves are themselves rounding-sized (here
    ~2e-13 of the ring radius: eq. 8's residual of the refitted L, M, R), so the stated
    tolerance is absolute, against the ring radius: 1e-16 of it, under a tenth of an ulp
    of the coordinates the moves are added to (|O| ~ 11, ulp 1.8e-15; measured 5e-18);
    a relative one (1e-3 of the largest move, measured 2e-5) shows it is the same
    function and not a zero."""
    rng = np.random.default_rng(8)
    knots = periodic_knots(np.linspace(0, 1, 31), np.ones(31, int), 6)
    m = space.n_ctrl(knots, 6)
    N = pole_ring.representable_normal([0.01, -0.02, 1.0])
    old = _rows(rng, m, N, 0.3, np.array([3.0, -4.0, 9.0]))
    new = old.copy()
    new[:, 1, :3] += rng.normal(size=(m, 3)) * 1e-14
    new[:, 2, :3] += 2 * (new[:, 1, :3] - old[:, 1, :3])
    got = pole_ring.second_ring_moves(old, new, N, knots, 6)
    # the definition: every spline column evaluated on its own (einsum), eq. 8 refitted
    q = old.shape[1] - 1
    t = space.sample_params(knots, 6, 8)
    B, cols = space.design_rows(knots, 6, t)
    O, X, Y = old[0, 0, :3], *pole_ring._frame(N)

    def at(P):
        return np.einsum("kj,kjd->kd", B, P[cols])
    dv0, dv1 = q * at(old[:, 1, :3] - O), q * at(new[:, 1, :3] - O)
    s0 = q * (q - 1) * at(old[:, 2, :3] - 2 * old[:, 1, :3] + O) @ N
    s1 = q * (q - 1) * at(new[:, 2, :3] - 2 * new[:, 1, :3] + O) @ N
    (L, M, R), _ = fit_lmr(dv0 @ X, dv0 @ Y, s0)
    a, b = dv1 @ X, dv1 @ Y
    res = L * a * a + 2 * M * a * b + R * b * b - s1
    ref = space.cyclic_lsq(B, cols, res, m).reshape(-1) / (q * (q - 1))
    radius = np.linalg.norm(old[:, 1, :3] - O, axis=1).max()
    assert np.abs(got - ref).max() <= 1e-16 * radius
    assert np.abs(got - ref).max() <= 1e-3 * np.abs(ref).max() and np.abs(ref).max() > 0


# -- space / quartic: per-span products against einsum ----------------------------------
@pytest.mark.parametrize("per_span", [3, 4, 8])
def test_spline_values_and_pair_products_equal_einsum(per_span):
    rng = np.random.default_rng(per_span)
    brk = np.r_[0, np.sort(rng.uniform(0, 1, 40)), 1]
    knots = periodic_knots(brk, np.r_[1, rng.integers(1, 3, 40), 1], 6)
    m = space.n_ctrl(knots, 6)
    t = space.sample_params(knots, 6, per_span)
    B, cols = space.design_rows(knots, 6, t)
    P = rng.normal(size=(m, 7))
    assert np.array_equal(space.spline_values(B, cols, P),
                          np.einsum("kj,kjd->kd", B, P[cols]))
    a, g = rng.normal(size=(t.size, 2)), rng.normal(size=(m, 2))
    assert np.array_equal(quartic._pair_products(B, cols, a, g),
                          np.einsum("kd,kjd->kj", a, g[cols]))
    # points not grouped by span (one point moved out of its run): the einsum path
    t2 = np.sort(np.r_[t[:-1], 0.5 * (t[0] + t[1])])
    B2, c2 = space.design_rows(knots, 6, t2)
    assert np.array_equal(space.spline_values(B2, c2, P), np.einsum("kj,kjd->kd", B2, P[c2]))


# -- taylor: derivative rows on prefixes --------------------------------------------------
@pytest.mark.parametrize("rational", [False, True])
def test_columns_prefix_equals_columns(rational):
    rng = np.random.default_rng(21 + rational)
    curves = []
    for deg, nc in [(3, 9), (5, 12), (2, 7)]:
        kn = np.r_[np.zeros(deg), np.linspace(0, 1, nc - deg + 1), np.ones(deg)]
        w = rng.uniform(0.5, 2.0, nc) if rational else None
        curves.append(Curve(deg, kn, rng.normal(size=(nc, 3)), weights=w))
    ts = TaylorSet.from_curves(curves)
    m = 200
    k = np.concatenate([np.zeros(m, int), np.ones(m, int), np.full(m, 2)])
    t = np.tile(rng.uniform(0, 1, m), 3)
    full = ts.columns(k, t, 2)
    h0, h1, h2 = ts.columns_prefix(k, t, (3 * m, 2 * m, m))
    assert np.array_equal(h0, full[0]) and np.array_equal(h1, full[1][:, :2 * m])
    assert np.array_equal(h2, full[2][:, :m])
    g0, g1 = ts.columns_prefix(k, t, (3 * m, m))
    ref1 = ts.columns(k, t, 1)
    assert np.array_equal(g0, ref1[0]) and np.array_equal(g1, ref1[1][:, :m])
