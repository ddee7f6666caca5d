"""Reductions over a short axis (2-8 entries) by chained element-wise ufunc calls.

numpy 1.24's ``ufunc.reduce`` along a short axis of a (k, d) array runs an
inner loop of d entries per output and costs ~60 ns an element for maximum
and ~25 ns for add (k = 900, d = 3: 57 us for ``np.maximum.reduce(a, axis=1)``
against 4 us for ``np.maximum(np.maximum(a[:, 0], a[:, 1]), a[:, 2])``).  The
chains here run d - 1 element-wise calls over the k outputs instead, with the
same numbers: a maximum is exact (NaN propagates alike), and a sum of d < 8
entries adds them in index order, as numpy's reduce does for such an axis
(tests/engine/test_polar_short.py compares them bit for bit).

These are kernel helpers (they belong in :mod:`freecad_polarfill.nurbs.lean`
beside ``row_norms``); the polar modules use them from here for now.
"""
import numpy as np


def max_last(a):
    """``np.maximum.reduce(a, axis=-1)`` of a (..., d), d >= 1: a new array (...,)."""
    out = a[..., 0].copy()
    for j in range(1, a.shape[-1]):
        np.maximum(out, a[..., j], out=out)
    return out


def max_first(a):
    """``np.maximum.reduce(a, axis=0)`` of a (d, ...), d >= 1: a new array (...)."""
    out = a[0].copy()
    for j in range(1, a.shape[0]):
        np.maximum(out, a[j], out=out)
    return out


def sum_last(a):
    """``np.add.reduce(a, axis=-1)`` of a (..., d), d < 8: the entries added in order."""
    if a.shape[-1] >= 8:
        return np.add.reduce(a, axis=-1)
    out = a[..., 0].copy()
    for j in range(1, a.shape[-1]):
        out += a[..., j]
    return out


def rdot(a, b):
    """Row-wise dot products ``np.add.reduce(a * b, -1)`` of (..., d) arrays, d < 8, (...,)."""
    return sum_last(a * b)


def row_norms(a):
    """``np.linalg.norm(a, axis=-1)`` of real a (..., d), d < 8: ``sqrt`` of :func:`rdot`."""
    return np.sqrt(sum_last(a * a))
