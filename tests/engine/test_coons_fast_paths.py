"""Faster forms of three Coons steps (issue #5): compat.angles computed component by
component (plane_angles), space.merged_knots_many's per-curve rows in one Python loop,
prepare's refit by banded normal equations (_banded_fit).  The first two give the very
numbers of the forms they replace (written out here); the fit gives the least-squares
poles (gelsy's to round-off)."""
import numpy as np
import pytest
from numpy.core._multiarray_umath import c_einsum

from freecad_polarfill.methods.coons import compat, prepare as prep, space
from freecad_polarfill.methods.coons.spline4 import Spline
from test_coons_onepass import _merged_by_definition
from freecad_polarfill.nurbs.tolerances import PLANE_DEGENERATE_SINE


def _angles_rowwise(e0, e1, f):
    """compat.angles before (main 2b25113): row-major arrays, einsum dot products."""
    x = e0[:, :3] / e0[:, 3:]
    T, B, A = ((v[:, :3] - v[:, 3:] * x).T for v in (e1, f[:, :4], f[:, 4:]))
    det = ((T[1] * A[2] - T[2] * A[1]) * B[0] + (T[2] * A[0] - T[0] * A[2]) * B[1]
           + (T[0] * A[1] - T[1] * A[0]) * B[2])
    tt, ta, tb, ab, aa = (c_einsum("km,km->m", *uv)
                          for uv in ((T, T), (T, A), (T, B), (A, B), (A, A)))
    out = np.degrees(np.arctan2(np.sqrt(tt) * np.abs(det), tt * ab - ta * tb))
    out[tt * aa - ta * ta <= PLANE_DEGENERATE_SINE ** 2 * tt * aa] = 0.0
    return out


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_plane_angles_are_the_rowwise_angles_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    for m in (1, 24, 768, 5000):
        e0 = rng.normal(size=(m, 4))
        e0[:, 3] = rng.uniform(0.2, 3.0, m)
        e1, f = rng.normal(size=(m, 4)), rng.normal(size=(m, 8))
        k = m // 4
        f[:k, :4] = f[:k, 4:] * rng.uniform(0.5, 2.0, (k, 1))      # the same plane: 0
        f[k:2 * k, 4:] = e1[k:2 * k]                                # degenerate exact plane
        f[2 * k:3 * k, :4] = f[2 * k:3 * k, 4:] + 1e-9 * rng.normal(size=(k, 4))   # tiny
        got = compat.angles(e0, e1, f)
        want = _angles_rowwise(e0, e1, f)
        np.testing.assert_array_equal(got, want)
        assert (got[k:2 * k] == 0.0).all() and got.max() > 10.0     # not vacuous


def test_merged_knots_many_with_caps_follows_the_rule():
    rng = np.random.default_rng(11)
    values = (0.1, 0.2, 0.3, 0.3 + 3e-13, 0.5, 0.7, 0.9)
    for trial in range(300):
        groups, caps = [], []
        for _ in range(int(rng.integers(1, 6))):
            g = []
            for _ in range(int(rng.integers(1, 4))):
                p = int(rng.integers(1, 7))
                br = np.sort(rng.choice(values, int(rng.integers(0, 8))))
                U = np.r_[np.zeros(p + 1), np.repeat(br, rng.integers(1, p + 1, br.size)),
                          np.ones(p + 1)]
                g.append(Spline(p, U, rng.standard_normal((U.size - p - 1, 4))))
            groups.append(g)
            caps.append(None if trial % 3 == 0 else
                        [None if rng.random() < 0.5 else int(rng.integers(1, 4)) for _ in g])
        extras = [list(rng.integers(0, 2, len(g))) for g in groups]
        got = space.merged_knots_many(groups, (None, 3)[trial % 2], extras,
                                      None if trial % 3 == 0 else caps)
        for g, e, c, (P, U) in zip(groups, extras, caps, got):
            P0, U0 = _merged_by_definition(g, (None, 3)[trial % 2], e, c)
            assert P == P0
            np.testing.assert_array_equal(U, U0)


def _refit_problem(rng, p, spans):
    """A refit's collocation (p + 2 samples per span and the end, as _refit_samples) in a
    space with multiple knots, and data near that space."""
    vals = np.sort(rng.uniform(0.02, 0.98, spans - 1))
    mult = rng.integers(1, p, vals.size)
    U = np.r_[np.zeros(p + 1), np.repeat(vals, mult), np.ones(p + 1)]
    brk = np.r_[0.0, vals, 1.0]
    f = np.arange(p + 2) / (p + 2.0)
    t = np.r_[(brk[:-1, None] + (brk[1:] - brk[:-1])[:, None] * f).ravel(), 1.0]
    B = space._collocation(t, U, p)
    X = B @ rng.normal(size=(B.shape[1], 8)) + 1e-6 * rng.normal(size=(t.size, 8))
    return B, X


@pytest.mark.parametrize("p", [2, 3, 5, 6])
def test_banded_fit_is_the_least_squares_fit(p):
    rng = np.random.default_rng(p)
    for spans in (1, 3, 12, 30):
        B, X = _refit_problem(rng, p, spans)
        got, ref = prep._banded_fit(B, X, p), prep._gelsy(B, X)
        assert got.shape == ref.shape
        assert np.abs(got - ref).max() <= 1e-11 * np.abs(ref).max()
        # normal equations hold: the residual is orthogonal to the space
        assert np.abs(B.T @ (B @ got - X)).max() <= 1e-12 * np.abs(B.T @ X).max()


def test_banded_fit_falls_back_where_the_band_is_singular():
    rng = np.random.default_rng(5)
    B, X = _refit_problem(rng, 3, 6)
    B[:, 4] = 0.0                                     # a basis function never sampled
    np.testing.assert_array_equal(prep._banded_fit(B, X, 3), prep._gelsy(B, X))


@pytest.mark.parametrize("p", [2, 3, 5])
def test_normal_band_is_the_band_of_the_normal_matrix(p, monkeypatch):
    rng = np.random.default_rng(20 + p)
    for spans in (1, 4, 40, 90):
        B, _ = _refit_problem(rng, p, spans)
        N = B.T @ B
        n = N.shape[0]
        for direct in (0, 10 ** 6):                   # the window sums, the dense product
            monkeypatch.setattr(prep, "BAND_DIRECT_MIN", direct)
            ab = prep._normal_band(B, p)
            for k in range(p + 1):
                want = N.diagonal(k) if k < n else np.zeros(0)
                np.testing.assert_allclose(ab[p - k, k:], want, rtol=1e-13,
                                           atol=1e-15 * N.max())


@pytest.mark.parametrize("shape", [(4, 3), (3, 4), (8, 2, 4, 3), (6, 4, 3), (5, 3, 3)])
def test_pinv_is_numpys_bit_for_bit(shape):
    from freecad_polarfill.methods.coons.spline4 import pinv
    rng = np.random.default_rng(len(shape))
    for i in range(100):
        a = rng.normal(size=shape)
        if i % 3 == 0:
            a[..., -1] = 2.0 * a[..., 0]                      # rank deficient: s dropped
        np.testing.assert_array_equal(pinv(a), np.linalg.pinv(a))


@pytest.mark.parametrize("eps", [0.1, 0.01])
def test_guessing_end_1_less_often_gives_the_same_fill_in_fewer_trials(eps, monkeypatch):
    """compat.GUESS_AFTER_LINEAR only decides which end-1 trials are evaluated early: the
    patches are the same bit for bit; without the guesses after a linear-model knot no
    more (on this hole fewer: 115 -> 110 at 0.1, 121 -> 119 at 0.01) trials are evaluated."""
    from coons_cases import sphere_hole
    from freecad_polarfill.methods.coons import fill as cf
    hole = sphere_hole(5, jitter=0.3, seed=2)
    orig = compat._round_samples
    out = {}
    for flag in (True, False):
        count = []

        def spy(pending, trials=None):
            count.append(len(pending))
            return orig(pending, trials)
        monkeypatch.setattr(compat, "_round_samples", spy)
        monkeypatch.setattr(compat, "GUESS_AFTER_LINEAR", flag)
        surfs, rep = cf.fill(hole, angular_tolerance=eps)
        out[flag] = surfs, rep, sum(count)
    (a, ra, na), (b, rb, nb) = out[True], out[False]
    assert ra["knots_inserted_total"] == rb["knots_inserted_total"] > 0
    for S, T in zip(a, b):
        np.testing.assert_array_equal(S.cpw, T.cpw)
        np.testing.assert_array_equal(S.knots_u, T.knots_u)
        np.testing.assert_array_equal(S.knots_v, T.knots_v)
    assert nb < na
