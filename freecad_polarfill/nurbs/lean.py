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
            for k in ("lstsq", "svd_nonconvergence", "nonposdef", "singular")}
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


def norm(x):
    """``np.linalg.norm(x)`` of a real vector x (d,): ``sqrt(x . x)``."""
    return math.sqrt(x.dot(x))
