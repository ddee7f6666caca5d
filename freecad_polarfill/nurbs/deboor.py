"""scipy's compiled de Boor routines (private), as float64 specializations, checked once.

``scipy.interpolate._bspl.evaluate_spline`` (NURBS Book A2.2/A2.3 per point, what
``BSpline.__call__`` runs) and ``_make_design_matrix`` (what ``BSpline.design_matrix``
runs) are Cython fused functions: every call matches its arguments' types against
the signatures before it runs the compiled code (~6000 of the ~45000 instructions of a
24-point evaluation).  Indexing ``__signatures__`` gives the specialization directly:
the same compiled code, the same numbers.  Each is compared once, at import, with the
public ``BSpline``; where a routine is missing (another scipy) or differs, its name
here is None and the callers use the public API (they catch the ``TypeError`` of
calling None with the other errors of a failed private call).

``evaluate_spline(t, c, k, x, nu, extrapolate, out)``: t (n + k + 1,) float64, c (n, d)
C-contiguous float64, x (m,) float64, out (m, d) float64 (written).
``make_design_matrix(x, t, k, extrapolate, indices)``: x (m,), t float64, indices
(m (k + 1),) int32; returns the (m (k + 1),) values and indices of the sparse rows.
``evaluate_all_bspl(t, k, x, span, nu)``: the k + 1 nonzero basis functions' nu-th
derivatives at one float x (2k + 2,) (not fused; unchecked, None where missing).
:func:`design_rows` is ``make_design_matrix`` with the public fallback, for any x.
"""
import numpy as np
from scipy.interpolate import BSpline

try:
    from scipy.interpolate import _bspl
except ImportError:  # pragma: no cover - every scipy of the platform has it
    _bspl = None


def _specialized(name, signature):
    """``_bspl.<name>`` for one signature of the fused function (itself if not fused)."""
    f = getattr(_bspl, name, None)
    return None if f is None else getattr(f, "__signatures__", {}).get(signature, f)


def _checked_evaluate(f):
    t, c, x = np.r_[0.0, 0, 0, 0.4, 1, 1, 1], np.arange(8.0).reshape(4, 2), np.r_[0.1, 0.7]
    try:
        out = np.empty((2, 2))
        f(t, c, 2, x, 1, True, out)
        return f if np.array_equal(out, BSpline.construct_fast(t, c, 2)(x, nu=1)) else None
    except Exception:  # noqa: BLE001  # pragma: no cover - another signature
        return None


def _checked_design(f):
    t, x = np.r_[0.0, 0, 0, 0.4, 1, 1, 1], np.r_[0.1, 0.7]
    try:
        data, idx = f(x, t, 2, False, np.empty(6, dtype=np.int32))
        ref = BSpline.design_matrix(x, t, 2)
        return f if (np.array_equal(data, ref.data) and np.array_equal(idx, ref.indices)) \
            else None
    except Exception:  # noqa: BLE001  # pragma: no cover - another signature
        return None


evaluate_spline = _checked_evaluate(_specialized("evaluate_spline", "double")) \
    if _bspl is not None else None
make_design_matrix = _checked_design(_specialized("_make_design_matrix", "npy_int32")) \
    if _bspl is not None else None
evaluate_all_bspl = getattr(_bspl, "evaluate_all_bspl", None)


def design_rows(x, t, k, extrapolate):
    """Non-zero basis values at x and their pole indices, both flat (m (k + 1),), point
    by point: :data:`make_design_matrix` where it exists (x and t made contiguous
    float64 first: a no-op for such arrays), else ``BSpline.design_matrix``'s data and
    indices (the same numbers)."""
    x = np.ascontiguousarray(x, dtype=float)
    try:
        return make_design_matrix(x, np.ascontiguousarray(t, dtype=float), k, extrapolate,
                                  np.empty(x.size * (k + 1), dtype=np.int32))
    except (TypeError, ValueError):          # None (no such routine) or refused arguments
        D = BSpline.design_matrix(x, t, k, extrapolate=extrapolate)
        return D.data, D.indices
