"""A priori spans of the boundary fit (predict.py) and the fit points per span (issue #4)."""
import numpy as np
import pytest

from freecad_polarfill.methods.polar import breaks, fill, predict, space
from freecad_polarfill.methods.polar.join import Boundary

from polar_cases import sphere_ngon


def test_power_tops_is_the_x7_coefficient_of_the_composition():
    """Faa di Bruno in closed form = numpy's polynomial composition, random quintic y."""
    rng = np.random.default_rng(3)
    y = np.zeros((8, 6))
    y[1:6] = rng.normal(size=(5, 6))
    F = rng.normal(size=(8, 3, 6))
    got = predict.compose_top(F, y)
    for m in range(6):
        Y = np.polynomial.Polynomial(y[:, m])
        for d in range(3):
            c = sum(F[k, d, m] * Y ** k for k in range(8)).coef
            assert got[d, m] == pytest.approx(c[7], rel=1e-12, abs=1e-12 * np.abs(c).max())


def test_smoothstep_series_matches_the_shifted_quintic():
    s, L = np.array([0.0, 0.13, 0.5, 0.91]), np.array([0.2, 0.3, 0.25, 0.4])
    y = predict.smoothstep_series(s, L)
    h = np.polynomial.Polynomial([0, 0, 0, 10, -15, 6])
    for i in range(s.size):
        ref = -(h(np.polynomial.Polynomial([s[i], 1 / L[i]])) - h(s[i])).coef
        assert np.allclose(y[:6, i], ref[:6], rtol=1e-12, atol=1e-9)
        assert not y[0, i] and not y[6:, i].any()


@pytest.mark.parametrize("n", [3, 6])
def test_bo_top_is_the_seventh_derivative_of_the_boundary(n):
    """|B_o^(7)| / 7! from the jets' Taylor tables and the smoothstep = the leading
    coefficient of a degree-7 interpolant of B_o on a short interval inside a side."""
    hole = sphere_ngon(n, phase=0.3)
    O, _, _ = fill.estimate_pole(hole)
    bnd = Boundary(hole, O)
    a, b = bnd.breaks[0], bnd.breaks[1]
    for f in (0.06, 0.2, 0.5, 0.8):
        u0, d = a + f * (b - a), 0.05 * (b - a)
        x = u0 + d / 2 * np.cos(np.pi * (np.arange(8) + 0.5) / 8)
        lead = np.polyfit(x - u0, bnd.points(x), 7)[0]
        assert predict.bo_top(bnd, np.array([u0]))[0] == pytest.approx(np.linalg.norm(lead),
                                                                      rel=0.03)


def test_corner_pieces_get_the_most_spans():
    """The smoothstep's third and fourth derivatives at a corner: the predicted spans are
    densest (per unit u) on the pieces that start at a corner, and grow like tol^(-1/7)."""
    hole = sphere_ngon(5, phase=0.3)
    O, _, _ = fill.estimate_pole(hole)
    bnd = Boundary(hole, O)
    u, _ = fill.data_breaks(bnd)
    ones = np.ones(u.size, int)
    need = predict.spans_needed(bnd, u, np.full(u.size, 1e-11 * bnd.size), ones, const=0.03)
    corner = np.isin(np.round(u, 12), np.round(bnd.breaks[:-1], 12))
    density = need / np.diff(np.append(u, 1.0))
    assert density[corner].min() > density[~corner & np.roll(~corner, -1)].max()
    finer = predict.spans_needed(bnd, u, np.full(u.size, 1e-13 * bnd.size), ones, const=0.03)
    ratio = finer[corner] / need[corner]
    assert np.all(ratio > 100 ** (1 / 7) * 0.8) and np.all(ratio < 100 ** (1 / 7) * 1.3)
    only = predict.spans_needed(bnd, u, np.full(u.size, 1e-11 * bnd.size), ones * 5,
                                const=0.03, corners_only=True)
    at = corner | np.roll(corner, -1)
    assert np.array_equal(only[at], need[at]) and np.all(only[~at] == 5)


@pytest.mark.parametrize("n", [3, 5, 8])
def test_predicted_spans_fit_in_one_pass(n):
    """With the a priori spans the fit meets its tolerance in one pass, on the
    data-placed pieces of a sphere n-gon (two passes before: the corner pieces failed)."""
    hole = sphere_ngon(n, phase=0.3)
    O, _, _ = fill.estimate_pole(hole)
    bnd = Boundary(hole, O)
    knots, _, per_side, err, _ = fill.fit_boundary(bnd)
    assert bnd.fit_passes == 1 and np.all(err <= np.array(fill.FIT_TOL))
    pieces, ratio = bnd.fit_trace[0]
    assert ratio.max() < 1.0 and pieces.sum() == sum(per_side)


def test_corner_gap_floors_the_corner_tolerance():
    """A gap between two sides' jets at a corner (the corner pole takes one side's
    point) raises B_o's tolerance of the two pieces at that corner, nowhere else."""
    hole = sphere_ngon(4, phase=0.3)
    O, _, _ = fill.estimate_pole(hole)
    bnd = Boundary(hole, O)
    u, _ = fill.data_breaks(bnd)
    _, _, tol0 = fill._first_pieces(bnd, u, 8)
    bnd.corner_gap = bnd.corner_gap.copy()
    bnd.corner_gap[1] = 1e-6 * bnd.size              # corner 1: at u = breaks[n - 1]
    _, _, tol1 = fill._first_pieces(bnd, u, 8)
    changed = np.flatnonzero(tol1[0] != tol0[0])
    j = np.searchsorted(np.round(u, 12), np.round(bnd.breaks[hole.n - 1], 12))
    assert list(changed) == [j - 1, j]
    assert np.allclose(tol1[0, changed], fill.GAP_FLOOR * 1e-6)
    assert np.array_equal(tol1[1:], tol0[1:])


def test_gauss_points_per_span_and_the_padded_banded_fit():
    """space.gauss_points with different counts per span; BandedFit over spans of
    unequal point counts (zero-padded) = the sparse fixed-pole fit at the same points."""
    u = np.array([0.0, 0.1, 0.3, 0.5, 0.7])
    kn = breaks.knots_from_pieces(u, np.full(5, 4), np.array([3, 2, 4, 1, 5]))
    left, width, mult = space.span_table(kn, 6)
    assert left.size == 15 and np.array_equal(mult[[0, 3, 5, 9, 10]], [4] * 5)
    assert np.all(mult[np.setdiff1d(np.arange(15), [0, 3, 5, 9, 10])] == 1)
    counts = np.clip(mult + 2, 4, 7)
    t = space.gauss_points(left, width, counts)
    assert t.size == counts.sum() and np.all(np.diff(t) > 0)
    span = np.searchsorted(left, t, side="right") - 1
    assert np.array_equal(np.bincount(span, minlength=15), counts)
    vals = np.c_[np.sin(7 * t), np.cos(3 * t), t ** 2]
    idx = space.corner_poles(kn, 6, np.array([0.0, 0.3, 0.7]))
    fixed = np.random.default_rng(2).normal(size=(idx.size, 3))
    ref = space.fit_fixed(kn, 6, t, vals, idx.ravel(), fixed)
    fit = space.BandedFit(kn, 6, t, idx.ravel())
    assert fit.ok and fit.valid is not None
    got, at_t = fit.solve(vals, fixed)
    assert np.abs(got - ref).max() < 1e-10
    assert np.abs(at_t - space.collocation(kn, 6, t)[0] @ got).max() < 1e-12


def test_basis_at_matches_the_kernel_basis():
    """space.basis_at (scipy's compiled routine) = basis.basis_derivatives (NURBS Book A2.3)."""
    from freecad_polarfill.nurbs import basis
    u = np.array([0.0, 0.25, 0.6])
    kn = breaks.knots_from_pieces(u, np.array([4, 4, 4]), np.array([3, 4, 5]))
    cu = np.array([0.0, 0.25, 0.6, 0.41])
    cols, ders = space.basis_at(kn, 6, cu, 2)
    m = space.n_ctrl(kn, 6)
    span = basis.find_span(kn, 6, cu, m + 6)
    ref = basis.basis_derivatives(kn, 6, span, cu, 2)
    scale = np.abs(ref).max(axis=(0, 2))
    assert np.all(np.abs(ders - ref).max(axis=(0, 2)) < 1e-12 * scale)
    assert np.array_equal(cols, (span[:, None] - 6 + np.arange(7)) % m)


def _few_knot_hole(n=3, m=12):
    """sphere_ngon with every jet re-interpolated at m points: a few knots per side,
    each of them a break of the boundary space."""
    from freecad_polarfill.hole import Hole, Side
    from polar_cases import interp
    base = sphere_ngon(n, phase=0.3)
    return Hole([Side(*(interp(lambda t, c=c: c.evaluate(t, 0)[:, 0], m=m)
                        for c in (sd.C, sd.D, sd.E)), name=sd.name) for sd in base.sides])


@pytest.mark.parametrize("few", [False, True])
def test_all_breaks_equal_the_per_side_breaks(few):
    """breaks.all_breaks (all sides' jet knots in one concatenated pass) = the union of
    breaks.side_breaks side by side, with many jet knots (no breaks there) and few
    (a break at every one)."""
    hole = _few_knot_hole() if few else sphere_ngon(4, phase=0.3)
    O, _, _ = fill.estimate_pole(hole)
    bnd = Boundary(hole, O)
    t, _, side = breaks.all_jet_breaks(bnd)
    assert (t.size > 0) == few and np.all(np.diff(side) >= 0)
    u, mult = breaks.merge(*breaks.all_breaks(bnd))
    per = [breaks.side_breaks(bnd, k) for k in range(hole.n)]
    ru, rm = breaks.merge(np.concatenate([p[0] for p in per]), np.concatenate([p[1] for p in per]))
    assert np.allclose(u, ru, rtol=0, atol=1e-12) and np.array_equal(mult, rm)
