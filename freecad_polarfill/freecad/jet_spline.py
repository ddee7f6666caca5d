"""Vectorised B-spline evaluation with one compiled call per derivative (module jets).

scipy's ``BSpline.__call__`` spends most of its time, for the few dozen
samples of a jet round, in Python-level argument handling before its compiled
de Boor routine (NURBS Book A2.2/A2.3).  :class:`FastSpline` keeps the
contiguous knots and coefficients of a ``BSpline`` and calls that routine
(``scipy.interpolate._bspl.evaluate_spline``, private) directly, with the
same arguments ``BSpline`` passes, so the numbers are the same bit for bit;
where the private routine does not exist (other scipy versions) it falls
back to ``BSpline.__call__``.  A derivative order above the degree returns
zeros without calling scipy (scipy 1.10 corrupts the heap there).
:func:`float_rows` reads Part's rows of poles and weights into an array.
"""
import itertools

import numpy as np
from scipy.interpolate import BSpline

from ..nurbs import deboor

#: scipy's compiled de Boor, its float specialization (nurbs.deboor), or None
_EVALUATE = deboor.evaluate_spline


_FLOAT = np.dtype(float)


class FastSpline:
    """A non-periodic (extrapolating) B-spline evaluated with one compiled call.

    Parameters
    ----------
    knots : (n + k + 1,) array
    coef : (n, ...) array
        Coefficients; the trailing shape is kept in the output.
    degree : int
    checked : bool
        Check that the knots are sorted and finite and the domain not empty (scipy's
        compiled routine does not, and reads out of bounds on bad knots).  False only
        for the flat knots of an OCC B-spline (Geom_BSplineCurve / Geom2d's invariants:
        increasing finite knots, interior multiplicities <= degree, more poles than the
        degree), where the three array checks cost a few percent of a side's setup.
    """

    def __init__(self, knots, coef, degree, checked=True):
        coef = np.asarray(coef, dtype=float)
        t = self.t = np.ascontiguousarray(knots, dtype=float)
        self.k = k = int(degree)
        n = t.size - k - 1
        # sorted (a NaN fails the comparison) with finite ends: all knots finite
        if t.ndim != 1 or n < k + 1 or coef.shape[0] < n or checked and (
                not t[k] < t[n] or not (t[1:] >= t[:-1]).all()
                or not np.isfinite(t[0] + t[-1])):
            BSpline(t, coef, k)                  # raises scipy's ValueError, naming the fault
        self.c = coef
        self.tail = coef.shape[1:]
        self.c2d = coef if coef.ndim == 2 and coef.flags.c_contiguous else \
            np.ascontiguousarray(coef.reshape(coef.shape[0], -1))
        self._spline = None

    @property
    def spline(self):
        """The equivalent ``scipy.interpolate.BSpline`` (built on first use: its
        constructor costs more than a jet round's evaluations of a pcurve)."""
        if self._spline is None:
            self._spline = BSpline(self.t, self.c, self.k)
        return self._spline

    def __call__(self, x, nu=0):
        """Values of the nu-th derivative at the points x (m,): shape (m,) + coef tail."""
        if type(x) is not np.ndarray or x.ndim != 1 or x.dtype != _FLOAT \
                or not x.flags.c_contiguous:              # else already what scipy takes
            x = np.ascontiguousarray(x, dtype=float).ravel()
        if nu > self.k:
            return np.zeros((x.size,) + self.tail)
        if _EVALUATE is None:  # pragma: no cover - other scipy versions
            return self.spline(x, nu)
        out = np.empty((x.size, self.c2d.shape[1]))
        _EVALUATE(self.t, self.c2d, self.k, x, nu, True, out)
        return out if len(self.tail) == 1 else out.reshape((x.size,) + self.tail)


def float_rows(rows, width):
    """The rows of floats that Part returns (``getPolesAndWeights``: a list of tuples of
    ``width`` floats) as an array (len(rows), width): the same numbers as
    ``np.array(rows, dtype=float)``, read by one ``np.fromiter`` over the chained tuples
    (2-3x faster than ``np.array`` on a list of tuples: ~40 us saved on a 45-pole curve)."""
    return np.fromiter(itertools.chain.from_iterable(rows), float,
                       count=width * len(rows)).reshape(len(rows), width)
