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
import functools
import itertools
import math

import numpy as np
from scipy.interpolate import BSpline
from ...nurbs import basis, deboor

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

def _derivative_tables(coef):
    """Taylor coefficients of derivatives 0..NMAX from those of the curve.

    ``coef`` (r, p + 1, d): coefficients c_j of x^j; returns (r, NMAX + 1, p + 1, d)
    with the d-th derivative's c_j j! / (j - d)! at x^(j - d).
    """
    r, q, dim = coef.shape
    p = q - 1
    fact = _factorials(p)
    out = np.zeros((r, NMAX + 1, p + 1, dim))
    for d in range(min(NMAX, p) + 1):
        j = np.arange(d, p + 1)
        out[:, d, :p + 1 - d] = coef[:, j] * (fact[j] / fact[j - d])[None, :, None]
    return out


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
        self.dcoef = _derivative_tables(der / _factorials(p)[None, :, None])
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


def _shared_knot_tables(curves):
    """Taylor tables of curves with one degree, knot vector and periodicity.

    Their homogeneous poles are stacked side by side into one spline
    (scipy's compiled de Boor, :func:`_spline_derivatives`), evaluated with
    derivatives 0..p at the span starts -- as :class:`PiecewiseTaylor` does
    curve by curve.

    Returns
    -------
    starts (r,), coef (r, p + 1, d + 1, len(curves)): the Taylor coefficients of the
    curves themselves (:meth:`TaylorSet._build` keeps no derivative tables: its Horner
    scheme carries the derivatives along)
    """
    c0 = curves[0]
    p = c0.degree
    a, b = c0.domain
    brk = _span_starts(c0.knots, a, b)
    q0 = c0.unwrapped_cpw()
    q = np.empty(q0.shape + (len(curves),))                        # (n, d + 1, g)
    q[:, :, 0] = q0
    for j in range(1, len(curves)):
        q[:, :, j] = curves[j].unwrapped_cpw()
    t = a + np.mod(brk - a, b - a) if c0.periodic else brk          # c0.wrap(brk)
    coef = _spline_derivatives(c0.knots, q.reshape(q.shape[0], -1), p, t)
    coef /= _factorials(p)[None, :, None]
    return brk, coef.reshape(brk.size, p + 1, q.shape[1], q.shape[2])   # (r, p + 1, d + 1, g)


def _span_starts(knots, a, b):
    """The breaks of ``knots`` (:func:`nurbs.knots.breaks_and_mults` with ``KNOT_TOL``: the
    first knot of every run closer than it) that start a span of [a, b), shape (r,)."""
    brk = breaks_and_mults(knots, KNOT_TOL)[0]
    return brk[(brk >= a - KNOT_TOL) & (brk < b - KNOT_TOL)]


@functools.lru_cache(maxsize=None)
def _factorials(p):
    """0!, 1!, ..., p! as floats, shape (p + 1,) (cached, read-only)."""
    out = np.array([math.factorial(k) for k in range(p + 1)], float)
    out.flags.writeable = False
    return out


def _spline_derivatives(knots, c, p, t):
    """Derivatives 0..p of the spline (knots, poles c (n, e), degree p) at t (r,): (r, p + 1, e).

    scipy's compiled de Boor (NURBS Book A3.2), called once per order: its private
    ``evaluate_spline`` where it exists (building a ``BSpline`` and its ``__call__``
    check and reshape around the same call: 1.7x the cost for p = 5 at a few dozen
    points), the public ``BSpline`` otherwise.  Orders never exceed p (scipy 1.10
    corrupts memory above).
    """
    knots = np.ascontiguousarray(knots, float)
    c = np.ascontiguousarray(c, float)
    t = np.ascontiguousarray(t, float)
    out = np.empty((t.size, p + 1, c.shape[1]))
    try:
        evaluate = deboor.evaluate_spline
        if evaluate is None:
            raise ImportError("scipy.interpolate._bspl.evaluate_spline")
        buf = np.empty((t.size, c.shape[1]))
        for k in range(p + 1):
            evaluate(knots, c, p, t, k, True, buf)
            out[:, k] = buf
    except (ImportError, AttributeError, TypeError, ValueError):
        spline = BSpline(knots, c, p, extrapolate=True)
        for k in range(p + 1):
            out[:, k] = spline(t, nu=k)
    return out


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
        self._build([(t.starts, t.dcoef, t.degree, t.a, t.b, t.periodic) for t in tays])
        self.tays = tays
        self.rational = any(t.rational for t in tays)

    @classmethod
    def from_curves(cls, curves):
        """The set of ``curves`` (nurbs.Curve), built without per-curve objects.

        Same tables as ``TaylorSet([PiecewiseTaylor(c) for c in curves])``, from
        one compiled de Boor evaluation per derivative order for all curves that
        share a knot vector (:func:`_shared_knot_tables`; a hole's C, D, E mostly do).
        (Knot vectors shifted end to end into one evaluation were measured: the
        shift rounds nearly equal knots of fitted jets together and moves their
        high Taylor coefficients by up to 1e-6.)
        """
        self = cls.__new__(cls)
        parts = [None] * len(curves)
        groups = {}
        for i, c in enumerate(curves):
            groups.setdefault((c.degree, c.periodic, c.knots.tobytes()), []).append(i)
        for idx in groups.values():
            group = [curves[i] for i in idx]
            st, coef = _shared_knot_tables(group)
            for g, (i, c) in enumerate(zip(idx, group)):
                parts[i] = (st, coef[..., g], c.degree) + c.domain + (c.periodic,)
        self._build(parts, derivatives=False)
        self.tays = None
        self.rational = any(c.rational for c in curves)
        return self

    def _build(self, parts, derivatives=True):
        """Stack per-curve tables ``(starts, dcoef, degree, a, b, periodic)``.

        ``dcoef`` (r, NMAX + 1, p + 1, d) as :class:`PiecewiseTaylor` keeps it, or, without
        ``derivatives``, the curve's own coefficients (r, p + 1, d) (all that is used).
        """
        P = max(x[2] for x in parts)
        d = parts[0][1].shape[-1]
        self.degree = P
        self.offset = np.array(list(itertools.accumulate([0] + [x[0].size for x in parts])))
        coef = np.zeros((self.offset[-1], P + 1, d))
        for x, o in zip(parts, self.offset):
            coef[o:o + x[0].size, :x[2] + 1] = x[1][:, 0] if derivatives else x[1]
        #: Taylor coefficients of every span, (spans, P + 1, d)
        self.coef = coef
        #: the same tables as rows (spans, (P + 1) d) and, without the weight column,
        #: (spans, (P + 1) (d - 1)): :meth:`_gather` takes whole rows of them (a
        #: non-rational set's Cartesian rows: 3/4 of the data)
        self._rows_all = coef.reshape(coef.shape[0], -1)
        self._rows_cart = np.ascontiguousarray(coef[:, :, :-1]).reshape(coef.shape[0], -1)
        self.a = np.array([x[3] for x in parts])
        self.span = np.array([x[4] - x[3] for x in parts])
        self.starts = np.concatenate([x[0] for x in parts])
        self.periodic = np.array([x[5] for x in parts])
        self.any_periodic = any([x[5] for x in parts])
        #: keys curve index * 4 + local start (local parameters mapped to [0, 1]), all
        #: curves' spans in one expression (the same operations span by span)
        sizes = self.offset[1:] - self.offset[:-1]
        curve = np.repeat(np.arange(len(parts)), sizes)
        self.keys = 4.0 * curve + (self.starts - self.a[curve]) / self.span[curve]

    def homogeneous(self, k, t, n=0):
        """Homogeneous derivatives 0..n (n <= 2) of curve k[i] at t[i] in [0, 1], (n + 1, m, d + 1).

        One gather of the spans' Taylor coefficients and a Horner scheme that
        carries the first n derivatives along (synthetic division).
        """
        k = np.asarray(k, int)
        loc = np.asarray(t, float)
        if self.any_periodic:
            loc = np.where(self.periodic[k], np.mod(loc, 1.0), loc)
        i = np.searchsorted(self.keys, 4.0 * k + loc, side="right") - 1
        i = np.minimum(np.maximum(i, self.offset[k]), self.offset[k + 1] - 1)
        x = (self.a[k] + self.span[k] * loc - self.starts[i])[:, None]
        c = self.coef[i]                                        # (m, P + 1, d)
        out = np.zeros((n + 1, c.shape[0], c.shape[2]))
        out[0] = c[:, -1]
        for j in range(self.degree - 1, -1, -1):
            for d in range(min(n, self.degree - j), 0, -1):
                out[d] *= x
                out[d] += out[d - 1]
            out[0] *= x
            out[0] += c[:, j]
        if n >= 2:
            out[2] *= 2.0
        return out

    def __call__(self, k, t, n=0):
        """Cartesian derivatives 0..n (n <= 2) of curve k[i] at t[i] in [0, 1], (n + 1, m, d)."""
        return _project(self.homogeneous(k, t, n))

    def columns(self, k, t, n=0):
        """Cartesian derivatives 0..n (n <= 2) component-major, shape (n + 1, d, m).

        Same values as :meth:`__call__`; the Horner scheme runs on contiguous
        (d, m) rows (about twice as fast as on (m, d)), and the quotient rule
        (NURBS Book eq. 4.8, up to the second derivative) is skipped when no
        curve of the set is rational.
        """
        k = np.asarray(k, int)
        i, x = self._locate(k, t)
        d = self.coef.shape[2]
        nd = d if self.rational else d - 1
        c = self._gather(i, nd)                                     # (P + 1, nd, m)
        out = _synthetic_division(c, x, n)
        if n >= 2:
            out[2] *= 2.0
        if not self.rational:
            return out
        w = out[:, -1]
        res = np.empty((n + 1, d - 1, k.size))
        res[0] = out[0, :-1] / w[0]
        if n >= 1:
            res[1] = (out[1, :-1] - w[1] * res[0]) / w[0]
        if n >= 2:
            res[2] = (out[2, :-1] - 2 * w[1] * res[1] - w[2] * res[0]) / w[0]
        return res

    def columns_prefix(self, k, t, sizes):
        """Cartesian derivatives of curve k[i] at t[i], derivative r only at the first sizes[r]
        points: list of (d, sizes[r]) arrays, r = 0 .. len(sizes) - 1 (<= 2).

        The values of :meth:`columns` (the same operations point by point), for
        points ordered by how many derivatives they need (a hole's C to the
        second, D to the first, E none): the Horner rows of derivative r run on
        that prefix only (:func:`_synthetic_division_prefix`).
        """
        k = np.asarray(k, int)
        i, x = self._locate(k, t)
        d = self.coef.shape[2]
        nd = d if self.rational else d - 1
        out = _synthetic_division_prefix(self._gather(i, nd), x, sizes)
        if len(sizes) > 2:
            out[2] *= 2.0
        if not self.rational:
            return out
        w = [o[-1] for o in out]
        res = [out[0][:-1] / w[0]]
        if len(sizes) > 1:
            s1 = sizes[1]
            res.append((out[1][:-1] - w[1] * res[0][:, :s1]) / w[0][:s1])
        if len(sizes) > 2:
            s2 = sizes[2]
            res.append((out[2][:-1] - 2 * w[1][:s2] * res[1][:, :s2] - w[2] * res[0][:, :s2])
                       / w[0][:s2])
        return res

    @property
    def coef_cm(self):
        """The coefficients component-major, (P + 1, d, spans): a copy (what :meth:`_gather`
        returns the columns of)."""
        return np.ascontiguousarray(self.coef.transpose(1, 2, 0))

    def _gather(self, i, nd):
        """``coef_cm[:, :nd, i]`` (P + 1, nd, m) for spans i (m,), the same values: whole rows
        of the span-major table (all rows, or a non-rational set's Cartesian rows alone:
        3/4 of the data), taken (``ndarray.take``: one contiguous copy a point) and returned
        transposed, a strided view (gathering along the component-major table's last axis
        copied one scalar at a time: 64 -> 23 us at 2961 points; the Horner scheme of
        :func:`_synthetic_division` reads the view as fast)."""
        P1, d = self.coef.shape[1:]
        rows = self._rows_all if nd == d else self._rows_cart
        return rows.take(i, axis=0).T.reshape(P1, nd, -1)

    def _locate(self, k, t):
        """Piece index i (m,) and offset x (m,) of curve k[i] at local t[i] in [0, 1]."""
        loc = np.asarray(t, float)
        if self.any_periodic:
            loc = np.where(self.periodic[k], np.mod(loc, 1.0), loc)
        i = self.keys.searchsorted(4.0 * k + loc, side="right") - 1
        i = np.minimum(np.maximum(i, self.offset[k]), self.offset[k + 1] - 1)
        return i, self.a[k] + self.span[k] * loc - self.starts[i]

    def taylor(self, k, t, n, cartesian=False):
        """Homogeneous Taylor coefficients 0..n of curve k[i] at local t[i] in [0, 1].

        ``f^(r)(t) / r!`` with respect to the local parameter (the curve's
        domain mapped to [0, 1]; zero above the degree), by the synthetic
        division of :meth:`columns`.  Shape (n + 1, d + 1, m); with ``cartesian``
        and a non-rational set the d Cartesian rows only, (n + 1, d, m), the same
        values (the weight row, 1, 0, ... up to the tables' rounding, is not formed).
        """
        k = np.asarray(k, int)
        i, x = self._locate(k, t)
        nd = self.coef.shape[2] - (1 if cartesian and not self.rational else 0)
        out = _synthetic_division(self._gather(i, nd), x, n)            # (n + 1, nd, m)
        return out * (self.span[k] ** np.arange(n + 1)[:, None])[:, None, :]


def _synthetic_division(c, x, n):
    """Taylor coefficients 0..n at offsets x (m,) of the power-basis pieces c (P + 1, d, m)
    (coefficient j of x^j in c[j]): Horner's synthetic division, shape (n + 1, d, m)."""
    P = c.shape[0] - 1
    out = np.zeros((n + 1,) + c.shape[1:])
    out[0] = c[-1]
    for j in range(P - 1, -1, -1):
        for r in range(min(n, P - j), 0, -1):
            out[r] *= x
            out[r] += out[r - 1]
        out[0] *= x
        out[0] += c[j]
    return out


def _synthetic_division_prefix(c, x, sizes):
    """:func:`_synthetic_division` with Taylor coefficient r at the first ``sizes[r]`` offsets
    only (sizes non-increasing, sizes[0] = m): list of (d, sizes[r]) arrays."""
    P = c.shape[0] - 1
    n = len(sizes) - 1
    out = [np.zeros(c.shape[1:2] + (s,)) for s in sizes]
    xs = [x[:s] for s in sizes]
    out[0][...] = c[-1]
    for j in range(P - 1, -1, -1):
        for r in range(min(n, P - j), 0, -1):
            out[r] *= xs[r]
            out[r] += out[r - 1][:, :sizes[r]]
        out[0] *= x
        out[0] += c[j]
    return out
