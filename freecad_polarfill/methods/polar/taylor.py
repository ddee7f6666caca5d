"""Piecewise Taylor form of a (rational) curve, for fast repeated evaluation.

The boundary fit evaluates every side's jets C, D, E (with derivatives) at
a few thousand parameters several times; the general B-spline evaluator
(NURBS Book A2.3) costs O(p^2) numpy calls per call.  Here the homogeneous
curve is converted once into its Taylor coefficients at the start of every
non-empty span (NURBS Book A3.2 derivatives at the span's left end, divided
by k!): exact, since each span is a polynomial of degree p.  Evaluation is
then a Horner scheme over all parameters at once, and the Cartesian
derivatives follow from the quotient rule (NURBS Book eq. 4.8).
"""
import math

import numpy as np

from ...nurbs import basis

from ...nurbs.knots import breaks_and_mults
from ...nurbs.tolerances import KNOT_TOL


#: Highest derivative evaluated.
NMAX = 2



def _project(h):
    """Cartesian derivatives from homogeneous ones, both of shape (n + 1, m, .).

    The quotient rule of NURBS Book A4.2 (``basis.rational_derivatives``),
    with the derivative order first as in this module's tables.
    """
    return np.moveaxis(basis.rational_derivatives(np.moveaxis(h, 0, 1)), 1, 0)

class PiecewiseTaylor:
    """Taylor form of ``curve`` on its domain.

    Parameters
    ----------
    curve : nurbs.Curve (open or periodic)
    """

    def __init__(self, curve):
        a, b = curve.domain
        brk = breaks_and_mults(curve.knots, KNOT_TOL)[0]
        brk = brk[(brk >= a - KNOT_TOL) & (brk < b - KNOT_TOL)]
        self.starts = brk
        p = curve.degree
        der = curve.homogeneous_derivatives(brk, p)              # (r, p + 1, d + 1)
        fact = np.array([math.factorial(k) for k in range(p + 1)], float)
        coef = der / fact[None, :, None]                          # Taylor coefficients
        # coefficients of the d-th derivative (d <= NMAX): c_j j! / (j - d)! at x^(j - d)
        self.dcoef = np.zeros((brk.size, NMAX + 1, p + 1, der.shape[2]))
        for d in range(min(NMAX, p) + 1):
            j = np.arange(d, p + 1)
            self.dcoef[:, d, :p + 1 - d] = coef[:, j] * (fact[j] / fact[j - d])[None, :, None]
        self.degree, self.rational = p, curve.rational
        self.a, self.b, self.periodic = a, b, curve.periodic

    def homogeneous(self, t, n=0):
        """Homogeneous derivatives 0..n (n <= 2) at t, shape (n + 1, k, d + 1)."""
        t = np.asarray(t, float)
        if self.periodic:
            t = self.a + np.mod(t - self.a, self.b - self.a)
        i = np.maximum(np.searchsorted(self.starts, t, side="right") - 1, 0)
        x = (t - self.starts[i])[:, None] ** np.arange(self.degree + 1)
        return np.einsum("kj,knjd->nkd", x, self.dcoef[i, :n + 1])

    def __call__(self, t, n=0):
        """Cartesian derivatives 0..n (n <= 2) at t, shape (n + 1, k, d)."""
        h = self.homogeneous(t, n)
        if not self.rational:
            return h[..., :-1]
        return _project(h)


class TaylorSet:
    """Several curves' Taylor forms evaluated together: curve ``k[i]`` at ``t[i]``.

    The coefficient tables are padded to the highest degree (zero
    coefficients) and stacked, so one evaluation serves every side of a
    hole whatever their degrees, knots or rationality (a non-rational curve
    has weight 1 and zero weight derivatives, the quotient rule is the identity).

    Parameters
    ----------
    tays : sequence of PiecewiseTaylor, all of the same dimension
    """

    def __init__(self, tays):
        P = max(t.degree for t in tays)
        d = tays[0].dcoef.shape[3]
        self.tays, self.degree = tays, P
        self.offset = np.cumsum([0] + [t.starts.size for t in tays])
        coef = np.zeros((self.offset[-1], NMAX + 1, P + 1, d))
        for tay, o in zip(tays, self.offset):
            coef[o:o + tay.starts.size, :, :tay.degree + 1] = tay.dcoef
        self.dcoef = coef
        #: keys curve index * 4 + local start (local parameters mapped to [0, 1])
        self.keys = np.concatenate([4.0 * i + (t.starts - t.a) / (t.b - t.a)
                                    for i, t in enumerate(tays)])
        self.a = np.array([t.a for t in tays])
        self.span = np.array([t.b - t.a for t in tays])
        self.starts = np.concatenate([t.starts for t in tays])
        self.periodic = np.array([t.periodic for t in tays])

    def __call__(self, k, t, n=0):
        """Cartesian derivatives 0..n (n <= 2) of curve k[i] at t[i] in [0, 1], (n + 1, m, d)."""
        k = np.asarray(k, int)
        loc = np.asarray(t, float)
        loc = np.where(self.periodic[k], np.mod(loc, 1.0), loc)
        i = np.searchsorted(self.keys, 4.0 * k + loc, side="right") - 1
        i = np.minimum(np.maximum(i, self.offset[k]), self.offset[k + 1] - 1)
        x = (self.a[k] + self.span[k] * loc - self.starts[i])[:, None] \
            ** np.arange(self.degree + 1)
        h = np.einsum("kj,knjd->nkd", x, self.dcoef[i, :n + 1])
        return _project(h)
