"""The pole side's third round of fewer calls (issue #4), bit for bit against numpy/scipy.

The pole-side modules call the compiled routines behind numpy's and scipy's public
wrappers directly (:mod:`construct`'s ``lstsq``, ``svd_values``, ``svd_thin``,
``cholesky``, ``inv``, ``row_norms``, ``norm``, ``einsum``; :func:`pole_height._triangular`)
and fill preallocated arrays instead of stacking tiny ones.  Every replacement must give
the very same bits as the call it replaces (seeded random data, exact ``==``), and raise
where the original raises.
"""
import numpy as np
import pytest
from scipy.linalg import solve_triangular

from freecad_polarfill.methods.polar import construct, hermite, pole_height, quartic, taylor
from freecad_polarfill.nurbs import lean
from freecad_polarfill.nurbs.knots import breaks_and_mults
from freecad_polarfill.nurbs.tolerances import KNOT_TOL


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype
    assert np.array_equal(a, b), np.abs(a - b).max()


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("shape", [(40, 5), (10, 5), (5, 5), (3, 7), (24, 10)])
def test_lstsq_and_svd_match_numpy(seed, shape):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=shape)
    b1, b2 = rng.normal(size=shape[0]), rng.normal(size=(shape[0], 6))
    _same(construct.lstsq(a, b1), np.linalg.lstsq(a, b1, rcond=None)[0])
    _same(construct.lstsq(a, b2), np.linalg.lstsq(a, b2, rcond=None)[0])
    _same(construct.svd_values(a), np.linalg.svd(a, compute_uv=False))
    for x, y in zip(construct.svd_thin(a), np.linalg.svd(a, full_matrices=False)):
        _same(x, y)
    g = a.T @ a
    assert construct.svd_values(g).max() == np.linalg.norm(g, 2)


@pytest.mark.parametrize("seed", range(6))
def test_cholesky_inv_norms_einsum_match_numpy(seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(30, 6))
    g = a.T @ a
    _same(construct.cholesky(g), np.linalg.cholesky(g))
    _same(construct.inv(g[:3, :3]), np.linalg.inv(g[:3, :3]))
    _same(construct.row_norms(a), np.linalg.norm(a, axis=1))
    assert construct.norm(a[0]) == np.linalg.norm(a[0])
    x, y = rng.normal(size=(8, 3, 5)), rng.normal(size=(8, 3, 5))
    _same(construct.einsum("kdv,kdv->kv", x, y), np.einsum("kdv,kdv->kv", x, y))
    with pytest.raises(np.linalg.LinAlgError):
        construct.cholesky(-g)
    with pytest.raises(np.linalg.LinAlgError):
        construct.inv(np.ones((3, 3)))


@pytest.mark.parametrize("seed", range(6))
def test_triangular_solves_match_scipy(seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(40, 9))
    L = np.linalg.cholesky(a.T @ a)
    r = rng.normal(size=9)
    _same(pole_height._forward(L, r), solve_triangular(L, r, lower=True, check_finite=False))
    _same(pole_height._back(L.T, r), solve_triangular(L.T, r, lower=False, check_finite=False))
    U = np.ascontiguousarray(L.T)                               # C-ordered upper factor
    _same(pole_height._back(U, r), solve_triangular(U, r, lower=False, check_finite=False))
    S = L.copy()
    S[4, 4] = 0.0
    with pytest.raises(np.linalg.LinAlgError):
        pole_height._forward(S, r)
    # and the whole corrected semi-normal solve against the numpy one (cond ~ 1e2)
    b = rng.normal(size=40)
    assert np.abs(pole_height._lstsq(a, b) - np.linalg.lstsq(a, b, rcond=None)[0]).max() < 1e-12


@pytest.mark.parametrize("seed", range(4))
def test_array_builders_match_numpy(seed):
    rng = np.random.default_rng(seed)
    rows = [rng.normal(size=(11, 4)) for _ in range(6)]
    _same(hermite._stack_rows(rows), np.stack(rows, axis=1))
    _same(pole_height._stack0(rows), np.stack(rows))
    q = rng.normal(size=(7, 5, 2))
    _same(pole_height._last_first(q), np.moveaxis(q, -1, 0))
    A, p = rng.normal(size=(4, 4)), rng.normal(size=(4, 2, 13, 5))[:, 1]
    _same(pole_height._dot0(A, p), np.tensordot(A, p, axes=(0, 0)))
    q1 = rng.normal(size=(17, 2))
    a, b = q1[:, 0], q1[:, 1]
    a2, b2 = a * a, b * b
    _same(quartic._form_basis(q1),
          np.stack([a2 * a2, a2 * a * b, a2 * b2, a * b2 * b, b2 * b2], axis=1))
    for q in (3, 5, 6, 8):
        _same(hermite.bezier_knots(q), np.repeat([0.0, 1.0], q + 1))


@pytest.mark.parametrize("seed", range(6))
def test_span_starts_match_breaks_and_mults(seed):
    rng = np.random.default_rng(seed)
    brk = np.sort(rng.uniform(0, 1, 12))
    brk[3] = brk[2] + 0.3 * KNOT_TOL                            # two knots closer than KNOT_TOL
    k = np.sort(np.r_[[0.0] * 4, brk, brk[::3], [1.0] * 4])
    a, b = 0.0, 1.0
    ref = breaks_and_mults(k, KNOT_TOL)[0]
    ref = ref[(ref >= a - KNOT_TOL) & (ref < b - KNOT_TOL)]
    _same(taylor._span_starts(k, a, b), ref)
    assert taylor._span_starts(k, a, b).size == np.unique(k).size - 2   # merged pair, end knot


@pytest.mark.parametrize("seed", range(4))
def test_cross_matches_kernel_cross(seed):
    from freecad_polarfill.nurbs.differential import cross
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(9, 7, 3)), rng.normal(size=(9, 7, 3))
    _same(construct.cross(a, b), cross(a, b))
    _same(construct.cross(a, b[:, :1]), cross(a, b[:, :1]))       # broadcasting
    _same(construct.cross(a[0], b[0]), np.cross(a[0], b[0]))


def test_public_fallback_gives_the_same(monkeypatch):
    """Without numpy's private routines (another numpy) the helpers use the public ones."""
    rng = np.random.default_rng(7)
    a = rng.normal(size=(12, 5))
    g, b = a.T @ a, rng.normal(size=12)
    fast = (construct.lstsq(a, b), construct.svd_values(a), construct.cholesky(g), construct.inv(g))
    monkeypatch.setattr(lean, "_umath_linalg", None)
    slow = (construct.lstsq(a, b), construct.svd_values(a), construct.cholesky(g), construct.inv(g))
    for x, y in zip(fast, slow):
        _same(x, y)
