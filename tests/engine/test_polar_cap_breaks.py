"""The cap's u-space on fitted jets: no breaks where the jets join smoothly (seeded).

A fitted side's jet knots used to be C2 breaks of the degree-6 boundary space
(multiplicity 4: three poles more each), then simple breaks; where the jets'
top derivative barely jumps (:func:`breaks.knot_jumps`) and no ringing kink
is next to them they are now no breaks at all.  Checked: the jump estimate against its
definition, which knots are dropped, that the per-side and all-sides break
lists still agree, and that the fill keeps its figures with fewer poles.  Also the banded solver
of the cyclic least squares (:func:`space.solve_spd_banded`) against a dense one.
"""
import math

import numpy as np
import pytest

from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods.polar import breaks, fill, space
from freecad_polarfill.methods.polar.join import Boundary
from freecad_polarfill.nurbs.knots import breaks_and_mults
from polar_cases import edge_metrics, sphere_ngon
from scipy.interpolate import make_lsq_spline

from freecad_polarfill.nurbs.curve import Curve


def _lsq(f, spans=12, k=5, samples=241):
    """Degree-k least-squares B-spline of f on ``spans`` uniform spans of [0, 1] (as the
    adapter fits a neighbour's jets: a few simple knots, the data smooth)."""
    x = np.linspace(0, 1, samples)
    t = np.r_[np.zeros(k + 1), np.arange(1, spans) / spans, np.ones(k + 1)]
    return Curve(k, t, make_lsq_spline(x, f(x), t, k=k).c)


def _fitted_hole(n=4, exact=False, kink_side=None):
    """sphere_ngon with every jet refitted on 12 spans (11 simple knots a side),
    flagged fitted (``exact=False``); ``kink_side``: that side's jets get a knot of
    multiplicity 5 (C0 in degree 5, the same curves) at t = 0.37."""
    base = sphere_ngon(n, phase=0.3)
    sides = []
    for k, sd in enumerate(base.sides):
        cv = [_lsq(lambda t, c=c: c.evaluate(t, 0)[:, 0]) for c in (sd.C, sd.D, sd.E)]
        if k == kink_side:
            cv = [c.insert_knot(0.37, 5) for c in cv]
        sides.append(Side(*cv, name=sd.name, exact=exact))
    return Hole(sides)


def _boundary(hole):
    O = fill.estimate_pole(hole)[0]
    return Boundary(hole, O)


def _ref_jumps(bnd, k, t):
    """knot_jumps by its definition, curve by curve: the degree-th derivative on the
    spans either side of the knot (Curve.evaluate at the span midpoints)."""
    side = bnd.hole.sides[k]
    curves = [side.C, side.D, side.E]
    ref = 0.0                                    # largest C'', D', E over all sides
    for s in bnd.hole.sides:
        for c, loss in zip((s.C, s.D, s.E), (2, 1, 0)):
            b = breaks_and_mults(c.knots, 1e-12)[0]
            ref = max(ref, np.linalg.norm(c.evaluate(b[:-1], loss)[:, loss], axis=1).max())
    out = 0.0
    for c, loss in zip(curves, (2, 1, 0)):
        b = breaks_and_mults(c.knots, 1e-12)[0]
        i = int(np.argmin(np.abs(b - t)))
        p = c.degree
        mid = np.array([0.5 * (b[i - 1] + b[i]), 0.5 * (b[i] + b[i + 1])])
        top = c.evaluate(mid, p)[:, p]
        w = 0.5 * (b[i + 1] - b[i - 1])
        cc = p - loss
        out = max(out, np.linalg.norm(top[1] - top[0]) * w ** cc / math.factorial(cc) / ref)
    return out


def _all_jet_knots(bnd):
    """(t, side) of every interior jet knot (:func:`breaks.jet_knot_table`)."""
    side, t, _ = breaks.jet_knot_table(bnd)
    return t, side


def test_knot_jumps_match_their_definition():
    hole = _fitted_hole()
    bnd = _boundary(hole)
    t, side = _all_jet_knots(bnd)
    got = breaks.knot_jumps(bnd, side, t)
    ref = np.array([_ref_jumps(bnd, int(k), float(x)) for k, x in zip(side, t)])
    assert t.size >= 4 * 5 and np.all(np.isfinite(got))
    assert np.allclose(got, ref, rtol=1e-6, atol=0)
    # interpolants of smooth data: far under the threshold
    assert got.max() < 0.1 * breaks.JUMP_RTOL


def test_fitted_smooth_sides_get_no_breaks_exact_ones_keep_c2():
    bnd = _boundary(_fitted_hole())
    fitted = breaks.all_jet_breaks(bnd)
    exact = breaks.all_jet_breaks(_boundary(_fitted_hole(exact=True)))
    assert fitted[0].size == 0 and exact[0].size == 4 * 11
    t, side = _all_jet_knots(bnd)
    assert np.array_equal(np.sort(t), np.sort(exact[0])) and np.array_equal(side, exact[2])
    assert np.all(exact[1] == breaks.C2_MULT)      # C'' of a degree-5 jet: C2 at a simple knot


def test_a_kink_that_does_not_ring_keeps_only_its_own_break():
    """A C0 knot of smooth curves (the same curves, knot inserted: its top derivative does
    not jump, under ``RING_RTOL``): the kink keeps its C0 break (multiplicity 6) and the
    side its first and last knot as C2 breaks; its other smooth knots go like those of
    the smooth sides (a ringing kink keeps its neighbours: test_polar_jump_pieces)."""
    bnd = _boundary(_fitted_hole(kink_side=2))
    side, t, cont = breaks.jet_knot_table(bnd)
    kink = cont <= breaks.KINK_CONT
    assert kink.sum() == 1 and breaks.knot_jumps(bnd, side[kink], t[kink])[0] < 1e-9
    ends = t[side == 2][[0, -1]]
    got_t, mult, got_side = breaks.all_jet_breaks(bnd)
    assert got_side.tolist() == [2, 2, 2]
    assert got_t == pytest.approx([ends[0], 0.37, ends[1]], abs=1e-12)
    assert mult.tolist() == [breaks.C2_MULT, breaks.DEGREE, breaks.C2_MULT]


@pytest.mark.parametrize("kink_side", [None, 1])
def test_all_breaks_equal_the_per_side_breaks_on_fitted_sides(kink_side):
    bnd = _boundary(_fitted_hole(kink_side=kink_side))
    u, mult = breaks.merge(*breaks.all_breaks(bnd))
    per = [breaks.side_breaks(bnd, k) for k in range(bnd.hole.n)]
    ru, rm = breaks.merge(np.concatenate([p[0] for p in per]), np.concatenate([p[1] for p in per]))
    assert np.allclose(u, ru, rtol=0, atol=1e-12) and np.array_equal(mult, rm)


def test_fill_on_fitted_jets_has_fewer_poles_and_the_same_figures():
    """The cap on the fitted-flagged hole carries at least 3 poles fewer per jet knot than
    on the same jets flagged exact (312 -> 148 poles), and its G0, G1 and G2 (along the
    whole edges, corners included) are as good."""
    out = {}
    for exact in (True, False):
        hole = _fitted_hole(exact=exact)
        (S,), rep = fill.fill(hole)
        g0, g1, g2 = edge_metrics(S, hole, rep["pole"])[:3]
        out[exact] = (S.shape[0], rep["fit_passes"], g0, g1, g2)
    n_exact, n_fit = out[True][0], out[False][0]
    knots = _all_jet_knots(_boundary(_fitted_hole()))[0].size
    assert n_fit <= n_exact - 3 * knots, out
    assert out[False][1] <= out[True][1], out
    (_, _, g0, g1, g2), (_, _, e0, e1, e2) = out[False], out[True]
    assert g0 < 1e-7 * 4.0 and g1 < 2e-3, out
    assert g0 <= 2 * e0 and g1 <= 1.2 * e1 and g2 <= 1.2 * e2, out


# -- the banded solver of space.cyclic_lsq ---------------------------------------------------
def _cyclic_case(seed, pieces=12):
    rng = np.random.default_rng(seed)
    u = np.sort(rng.random(pieces))
    u[0] = 0.0
    kn = breaks.knots_from_pieces(u, np.full(pieces, 4), rng.integers(1, 4, pieces))
    t = space.sample_params(kn, 6, 7)
    B, cols = space.design_rows(kn, 6, t)
    return rng, kn, B, cols, space.n_ctrl(kn, 6)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cyclic_lsq_equals_dense_least_squares(seed):
    rng, kn, B, cols, m = _cyclic_case(seed)
    r = rng.standard_normal((B.shape[0], 3))
    extra = (B[:3] * 2.0, cols[:3], rng.standard_normal((3, 3)))
    A = np.zeros((B.shape[0], m))
    np.add.at(A, (np.arange(B.shape[0])[:, None], cols), B)
    Ae = np.zeros((3, m))
    np.add.at(Ae, (np.arange(3)[:, None], extra[1]), extra[0])
    for ex, M, rhs in ((None, A, r), (extra, np.vstack([A, Ae]), np.vstack([r, extra[2]]))):
        ref = np.linalg.lstsq(M, rhs, rcond=None)[0]
        got = space.cyclic_lsq(B, cols, r, m, 0.0, ex)
        assert np.abs(got - ref).max() < 1e-9 * np.abs(ref).max()


def test_solve_spd_banded_solves_and_rejects_an_indefinite_matrix():
    rng = np.random.default_rng(5)
    m, u = 40, 3
    A = np.zeros((m, m))
    for d in range(u + 1):
        v = rng.standard_normal(m - d) * 0.1
        A += np.diag(v, d) + (np.diag(v, -d) if d else 0)
    A += np.eye(m) * 2.0
    ab = np.zeros((u + 1, m))
    for d in range(u + 1):
        ab[u - d, d:] = np.diag(A, d)
    b = rng.standard_normal((m, 2))
    x, factor = space.solve_spd_banded(ab.copy(), b.copy())
    assert np.abs(A @ x - b).max() < 1e-12
    from scipy.linalg import cho_solve_banded
    assert np.abs(cho_solve_banded((factor, False), b) - x).max() < 1e-13
    ab[u, 7] = -5.0
    with pytest.raises(np.linalg.LinAlgError):
        space.solve_spd_banded(ab, b.copy())


def test_banded_fit_solves_twice_with_its_factor():
    rng, kn, B, cols, m = _cyclic_case(3)
    t = space.sample_params(kn, 6, 7)
    fixed = space.corner_poles(kn, 6, [0.0]).ravel()        # cut the period at u = 0
    fit = space.BandedFit(kn, 6, t, fixed)
    assert fit.ok
    v1, v2 = rng.standard_normal((t.size, 2)), rng.standard_normal((t.size, 2))
    fv = rng.standard_normal((3, 2))
    x1, _ = fit.solve(v1, fv)
    x2, _ = fit.solve(v2, fv)
    # the second solve (kept factor) gives what a fresh factorisation gives
    assert np.abs(space.BandedFit(kn, 6, t, fixed).solve(v2, fv)[0] - x2).max() \
        < 1e-12 * np.abs(x2).max()
    assert np.abs(space.BandedFit(kn, 6, t, fixed).solve(v1, fv)[0] - x1).max() \
        < 1e-12 * np.abs(x1).max()
