"""Lean numpy entry points for the engines' many tiny arrays (both methods).

The compiled routines numpy's public wrappers end in (numpy 1.x), called with the same
arguments, so the results are bit for bit those of the wrappers
(tests/engine/test_polar_pole_calls.py, test_coons_calls.py); the wrappers' type checks
and ``__array_function__`` dispatch are skipped (float64 input only).  Where those
private routines are missing (another numpy), the public functions are used.
"""
import math

import numpy as np

try:
    from numpy.core._multiarray_umath import c_einsum as einsum  # np.einsum, optimize=False
    from numpy.linalg import _umath_linalg, linalg as _linalg
    _EXT = {k: _linalg.get_linalg_error_extobj(getattr(_linalg, "_raise_linalgerror_" + k))
            for k in ("lstsq", "svd_nonconvergence", "nonposdef", "singular",
                      "eigenvalues_nonconvergence")}
except (ImportError, AttributeError):             # pragma: no cover - numpy >= 2
    einsum, _umath_linalg = np.einsum, None
_EPS = float(np.finfo(float).eps)


def lstsq(a, b):
    """``np.linalg.lstsq(a, b, rcond=None)[0]`` for float64 a (m, n), b (m,) or (m, k):
    the same LAPACK gelsd gufunc with the same rcond ``eps max(m, n)``."""
    if _umath_linalg is None:
        return np.linalg.lstsq(a, b, rcond=None)[0]
    m, n = a.shape
    gufunc = _umath_linalg.lstsq_m if m <= n else _umath_linalg.lstsq_n
    x = gufunc(a, b[:, None] if b.ndim == 1 else b, _EPS * max(n, m),
               signature="ddd->ddid", extobj=_EXT["lstsq"])[0]
    return x[:, 0] if b.ndim == 1 else x


def svd_values(a):
    """``np.linalg.svd(a, compute_uv=False)`` (k,) for float64 a (m, n)."""
    if _umath_linalg is None:
        return np.linalg.svd(a, compute_uv=False)
    gufunc = _umath_linalg.svd_m if a.shape[0] < a.shape[1] else _umath_linalg.svd_n
    return gufunc(a, signature="d->d", extobj=_EXT["svd_nonconvergence"])


def svd_thin(a):
    """``np.linalg.svd(a, full_matrices=False)`` (u, s, vh) for float64 a (m, n)."""
    if _umath_linalg is None:
        return np.linalg.svd(a, full_matrices=False)
    gufunc = _umath_linalg.svd_m_s if a.shape[0] < a.shape[1] else _umath_linalg.svd_n_s
    return gufunc(a, signature="d->ddd", extobj=_EXT["svd_nonconvergence"])


def cholesky(a):
    """``np.linalg.cholesky(a)`` (n, n) of float64 a (n, n) (LinAlgError if not SPD)."""
    if _umath_linalg is None:
        return np.linalg.cholesky(a)
    return _umath_linalg.cholesky_lo(a, signature="d->d", extobj=_EXT["nonposdef"])


def inv(a):
    """``np.linalg.inv(a)`` (n, n) of float64 a (n, n) (LinAlgError if singular)."""
    if _umath_linalg is None:
        return np.linalg.inv(a)
    return _umath_linalg.inv(a, signature="d->d", extobj=_EXT["singular"])


def row_norms(a, keepdims=False):
    """``np.linalg.norm(a, axis=-1)`` of real a (..., d): shape (...,), or (..., 1) with
    ``keepdims``; ``sqrt(add.reduce(a a, -1))``, the same sums in the same order."""
    return np.sqrt(np.add.reduce(a * a, axis=-1, keepdims=keepdims))



def dot3_cm(a, b):
    """a . b over the first axis of a, b (3, ...): shape (...), summed in the order
    ``einsum("md,md->m")`` adds a contiguous row of three, ``(a_0 b_0 + a_2 b_2) + a_1 b_1``
    (its two-lane loop): the numbers of the row-major einsum on component-major data."""
    p = a * b
    return (p[0] + p[2]) + p[1]

def norm(x):
    """``np.linalg.norm(x)`` of a real vector x (d,): ``sqrt(x . x)``."""
    return math.sqrt(x.dot(x))


def solve(a, b):
    """``np.linalg.solve(a, b)`` for float64 a (..., n, n), b (..., n, k): the same LAPACK
    gesv gufunc (LinAlgError if singular); other shapes go to np.linalg.solve."""
    if _umath_linalg is None or a.shape[-1] != a.shape[-2] or b.ndim != a.ndim:
        return np.linalg.solve(a, b)             # (its checks and messages where they bite)
    return _umath_linalg.solve(a, b, signature="dd->d", extobj=_EXT["singular"])


def eigvalsh(a):
    """``np.linalg.eigvalsh(a)`` (n,) ascending for a symmetric float64 a (n, n) (lower
    triangle read): the same LAPACK syevd gufunc."""
    if _umath_linalg is None:
        return np.linalg.eigvalsh(a)
    return _umath_linalg.eigvalsh_lo(a, signature="d->d", extobj=_EXT["eigenvalues_nonconvergence"])


def pinv(a):
    """``np.linalg.pinv(a)`` (rcond 1e-15) of real float64 ``a`` (..., m, n), bit for bit.

    The steps of numpy's pinv (thin SVD gufunc, singular values below
    ``1e-15 max(s)`` dropped, ``V diag(1/s) U^T``) with the compiled SVD called
    directly, for stacked matrices: no conjugate copy of the real input.
    """
    if _umath_linalg is None:
        return np.linalg.pinv(a)
    m, n = a.shape[-2:]
    gufunc = _umath_linalg.svd_m_s if m < n else _umath_linalg.svd_n_s
    u, s, vt = gufunc(a, signature="d->ddd", extobj=_EXT["svd_nonconvergence"])
    large = s > _RCOND * s.max(axis=-1, keepdims=True)
    s = np.divide(1, s, where=large, out=s)
    s[~large] = 0
    return np.matmul(vt.swapaxes(-1, -2), np.multiply(s[..., None], u.swapaxes(-1, -2)))


_RCOND = np.asarray(1e-15)[..., None]      # np.linalg.pinv's default rcond, as it broadcasts it


def max_last(a):
    """``np.maximum.reduce(a, axis=-1)`` of a (..., d), d >= 1: a new array (...,).

    Chained element-wise maxima, d - 1 calls over all outputs: numpy 1.24's reduce
    along a short axis runs an inner loop of d entries per output (~60 ns an element:
    57 us against 4-6 us for 900 x 3).  A maximum is exact and NaN propagates alike, so
    the numbers are the reduce's; for a few dozen rows the two cost the same."""
    out = a[..., 0].copy()
    for j in range(1, a.shape[-1]):
        np.maximum(out, a[..., j], out=out)
    return out


def max_first(a):
    """``np.maximum.reduce(a, axis=0)`` of a (d, ...), d >= 1: a new array (...)
    (:func:`max_last` over the first axis)."""
    out = a[0].copy()
    for j in range(1, a.shape[0]):
        np.maximum(out, a[j], out=out)
    return out
