"""Maxima over a short axis (a few entries) by chained element-wise ufunc calls.

numpy 1.24's ``ufunc.reduce`` along a short axis of a (k, d) array runs an
inner loop of d entries per output and costs ~60 ns an element for maximum
(k = 900, d = 3: 57 us for ``np.maximum.reduce(a, axis=1)`` against 4-6 us for
``np.maximum(np.maximum(a[:, 0], a[:, 1]), a[:, 2])``; ~25 ns an element for add,
where ``lean.row_norms`` pays it: 26 -> 10 us for 900 x 3 by the chained sum, the
same sums in index order).  The chains here run d - 1 element-wise calls over the
k outputs instead, with the same numbers: a maximum is exact and NaN propagates
alike (tests/engine/test_polar_short.py compares them bit for bit).  For a few
dozen rows the chain costs as much as the reduce: use it on long arrays.

Kernel helpers (they belong in :mod:`freecad_polarfill.nurbs.lean`); the polar
modules use them from here for now.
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
