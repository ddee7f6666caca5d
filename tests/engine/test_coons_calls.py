"""The Coons engine's fewer Python calls per fill (issue #5), bit for bit against numpy.

The Coons hot paths fill preallocated arrays instead of concatenating tiny ones, slice
instead of np.diff, call the arrays' own methods instead of the dispatched np.*
functions and numpy's compiled einsum directly.  Each replacement must give the very
same bits (and dtype) as the numpy expression it replaces: seeded random data, exact
``==``.
"""
import numpy as np
import pytest
from scipy.interpolate import BSpline

from freecad_polarfill.methods.coons import bcross, prepare, space, spline4, splines
from freecad_polarfill.nurbs.knots import breaks_and_mults
from freecad_polarfill.nurbs.tolerances import KNOT_TOL


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype
    assert np.array_equal(a, b), np.abs(a - b).max()


def _knots(rng, p, n_inner, close=True):
    """Clamped knots on [0, 1] with repeated and near-repeated interior knots."""
    inner = np.sort(rng.uniform(0.05, 0.95, n_inner))
    extra = [inner[1], inner[1]] + ([inner[3] + 0.3 * KNOT_TOL] if close else [])
    return np.sort(np.r_[[0.0] * (p + 1), inner, extra, [1.0] * (p + 1)])


def _breaks_reference(knots, tol):
    """breaks_and_mults as it was written with np.diff / np.concatenate / np.flatnonzero."""
    k = np.asarray(knots, dtype=float).ravel()
    if k.size == 0:
        return np.zeros(0), np.zeros(0, dtype=int)
    starts = np.flatnonzero(np.concatenate([[True], np.diff(k) > tol]))
    return k[starts].copy(), np.diff(np.append(starts, k.size))


@pytest.mark.parametrize("seed", range(6))
def test_breaks_and_mults_match_the_numpy_expression(seed):
    rng = np.random.default_rng(seed)
    U = _knots(rng, 3, 9)
    for tol in (KNOT_TOL, 1e-9, 0.05):
        for inner in (U[4:-4], U, U[4:5], U[:0]):
            got, ref = breaks_and_mults(inner, tol), _breaks_reference(inner, tol)
            _same(got[0], ref[0])
            _same(got[1], ref[1])
    assert breaks_and_mults(U[4:-4], KNOT_TOL)[1].max() == 3          # the tripled knot


@pytest.mark.parametrize("seed", range(4))
def test_knot_helpers_match_numpy(seed):
    rng = np.random.default_rng(seed)
    U = _knots(rng, 3, 8, close=False)
    fr = bcross.CHECK_FRACTIONS
    br = np.unique(U)
    _same(bcross._check_points(U), (br[:-1, None] + np.diff(br)[:, None] * fr[None]).ravel())
    c = spline4.Spline(3, U, rng.normal(size=(U.size - 4, 4)))
    inner = U[4:-4]
    start = np.r_[True, np.diff(inner) > 1e-12]
    _same(splines._c0_knots(c, 1e-12), inner[start][np.bincount(np.cumsum(start) - 1) >= 3])
    _same(space.greville(3, U), np.clip((np.cumsum(U)[3:3 + U.size - 4]
                                         - np.cumsum(U)[:U.size - 4]) / 3, U[3], U[-4]))
    assert prepare._column_starts([4, 8, 4]) == [0, 4, 12, 16]
    assert prepare._column_starts([]) == [0]


@pytest.mark.parametrize("seed", range(4))
def test_insertion_and_evaluation_match(seed):
    """insert_times against r single insertions; evaluate_bs / Spline against BSpline."""
    rng = np.random.default_rng(seed)
    U = _knots(rng, 3, 6, close=False)
    P = rng.normal(size=(U.size - 4, 4))
    u = float(rng.uniform(0.1, 0.9))
    for r in (1, 2, 3):
        U1, P1 = U, P
        for _ in range(r):
            U1, P1 = spline4.insert(3, U1, P1, u)
        U2, P2 = spline4.insert_times(3, U, P, u, r)
        _same(U2, U1)
        _same(P2, P1)
    x = rng.uniform(0, 1, 7)
    for nu in (0, 1, 2):
        ref = BSpline.construct_fast(U, P, 3)(x, nu=nu)
        _same(spline4.evaluate_bs(U, P, 3, x, nu), ref)
        _same(spline4.evaluate_bs(list(U), P.T.copy().T, np.int64(3), x.reshape(7, 1), nu), ref)
        _same(spline4.evaluate_many([spline4.Spline(3, U, P)] * 2, x, nu)[1], ref)
    s = spline4.Spline(3, list(U), P[:, 0])                      # list knots, 1-D poles
    assert s.knots.dtype == float and s.points.shape == (P.shape[0], 1)
    _same(s(0.3), BSpline.construct_fast(U, P[:, :1], 3)([0.3]))
    _same(s.cpw, np.concatenate([P[:, :1], np.ones((P.shape[0], 1))], axis=1))
    left, right = spline4.split_unit(spline4.Spline(3, U, P), u)      # same curve, in pieces
    y = np.array([0.0, 0.3, 0.5, 1.0])
    full = BSpline.construct_fast(U, P, 3)
    assert np.abs(left(y) - full(u * y)).max() < 1e-14
    assert np.abs(right(y) - full(u + (1 - u) * y)).max() < 1e-14
    assert left.knots.size - left.points.shape[0] == right.knots.size - right.points.shape[0] == 4


@pytest.mark.parametrize("seed", range(4))
def test_norms_and_einsum_match_numpy(seed):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(9, 3)), rng.normal(size=(9, 3))
    _same(splines.angle_deg(a, b), np.degrees(np.arctan2(
        np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))))
    T, A = rng.normal(size=(3, 11)), rng.normal(size=(3, 11))
    _same(spline4.einsum("km,km->m", T, A), np.einsum("km,km->m", T, A))
    M, X = rng.normal(size=(5, 2, 3, 3)), rng.normal(size=(5, 2, 3))
    _same(spline4.einsum("mekj,mej->mek", M, X), np.einsum("mekj,mej->mek", M, X))
    left, right = rng.normal(size=(6, 4, 3)), rng.normal(size=(6, 4, 3))
    jump, scale = prepare._jumps(left, right)
    nl, nr = np.linalg.norm(left, axis=2), np.linalg.norm(right, axis=2)
    _same(jump, np.linalg.norm(left - right, axis=2))
    _same(scale, np.maximum(np.maximum(nl, nr), 1e-12 * nl[:, 1:2]))
    ok = jump <= np.reshape(0.7, (-1, 1)) * scale
    _same(prepare._orders_within((jump, scale), 0.7),
          np.argmin(np.concatenate([ok[:, 1:], np.zeros((len(ok), 1), bool)], axis=1), axis=1))


def test_refit_samples_match_numpy():
    rng = np.random.default_rng(3)
    U = _knots(rng, 3, 5, close=False)
    H = spline4.Spline(3, U, rng.normal(size=(U.size - 4, 4)))
    vals = np.unique(U[4:-4])
    brk = np.concatenate([U[3:4], vals, U[-4:-3]])
    ref = np.append((brk[:-1, None] + np.diff(brk)[:, None] * (np.arange(5) / 5.0)).ravel(),
                    brk[-1])
    t, X = prepare._refit_samples(H, vals)
    _same(t, ref)
    _same(X, H(ref))
    spans, twice = prepare._knot_spans(H, vals)
    _same(spans, np.concatenate([np.searchsorted(U, vals - prepare.KNOT_GROUP_TOL) - 1,
                                 np.searchsorted(U, vals + prepare.KNOT_GROUP_TOL, "right") - 1]))
    _same(twice, np.concatenate([vals, vals]))


def test_bernstein_matches_numpy():
    from freecad_polarfill.methods.coons.patch import _bernstein
    sp = space.space_of(3, np.r_[[0.0] * 4, 0.3, 0.6, [1.0] * 4])
    g = sp.greville
    s = (g - g[0]) / (g[-1] - g[0])
    _same(_bernstein(sp), np.stack([(1 - s) ** 3, 3 * s * (1 - s) ** 2,
                                    3 * s * s * (1 - s), s ** 3], 1))
