"""The hole edge's own 3D curve, evaluated vectorised (fitted jets follow it).

A boolean or an intersection gives an edge two curves: the 3D curve Gamma(t)
and its pcurve (u(t), v(t)) on the face, both approximations of the exact
intersection, within the edge's tolerance of each other (5e-6 on the
ellipsoid hole) while Gamma lies on the face's surface much more closely
(6e-8).  The fill must meet Gamma (the G0 metric samples it), so the fitted
jets project Gamma's points onto the surface (:mod:`.jet_project`), starting
from the pcurve's uv at the same parameter (OCC's SameParameter property).

:class:`EdgeCurve` evaluates Gamma and Gamma' at arrays of parameters:
lines and circles in closed form, B-splines (rational ones in homogeneous
form, NURBS Book eq. 4.8) by scipy's de Boor and the quotient rule.
"""
import numpy as np

import Part  # noqa: F401

from .jet_arclength import ArcLengthMap
from .jet_fit import FIT_DEGREE
from .jet_spline import FastSpline, float_rows

#: Sample the side in the arc length of its 3D curve (:mod:`.jet_arclength`) where
#: ``jet_sample.USE_ARCLENGTH`` is on.
USE_ARCLENGTH_3D = True
#: Max distance (relative to the edge's length) between this evaluation and
#: ``edge.valueAt`` at the check parameters for the curve to be used.
SAME_CURVE_RTOL = 1e-9


def _vec(p):
    return np.array([p.x, p.y, p.z], dtype=float)


class EdgeCurve:
    """Gamma(t) and Gamma'(t) of an edge, vectorised; build with :meth:`of`.

    Attributes
    ----------
    kind : str
        "line", "circle" or "bspline".
    """

    def __init__(self, kind, data, domain=None):
        self.kind, self.data, self.domain = kind, data, domain
        self.range = None

    @classmethod
    def of(cls, edge, check=True):
        """The edge's curve, or None when its type has no vectorised form here or
        (``check``) the evaluation disagrees with ``edge.valueAt`` (a location not
        applied).  With ``check`` False the caller asks :meth:`agrees` before it
        relies on the curve (three ``valueAt`` calls and the edge's length saved on
        the sides that turn out not to need it)."""
        try:
            crv = edge.Curve
        except Exception:  # noqa: BLE001 - e.g. degenerate edges have no curve
            return None
        name = type(crv).__name__
        if name in ("Line", "LineSegment"):          # affine in t: two values fix it
            p0 = _vec(crv.value(0.0))
            out = cls("line", (p0, _vec(crv.value(1.0)) - p0))
        elif name == "Circle":
            out = cls("circle", (_vec(crv.Center), crv.Radius, _vec(crv.XAxis),
                                 _vec(crv.YAxis)))
        elif name == "BSplineCurve":
            out = cls._bspline(crv)
        else:
            return None
        out.edge, out._agreed = edge, None
        if check and not out.agrees():
            return None
        out.range = edge.ParameterRange
        return out

    def agrees(self, length=None):
        """True if the evaluation matches ``edge.valueAt`` at the ends and the middle
        (within SAME_CURVE_RTOL of the edge's length; ``length``: that length if the
        caller knows it, max(edge.Length, 1e-300), else asked for); computed once."""
        if self._agreed is None:
            self._agreed = self._agrees(self.edge, length)
        return self._agreed

    @classmethod
    def _bspline(cls, crv):
        """The B-spline curve's evaluator: the flat knots and (homogeneous where
        rational) poles of its open form (a copy made non-periodic only if periodic:
        ``crv`` is the edge's own copy of its curve, not modified), with its own
        distinct knots and multiplicities."""
        knots, mults = crv.getKnots(), crv.getMultiplicities()
        distinct = np.array(knots, dtype=float)
        bc = crv
        if crv.isPeriodic():
            bc = crv.copy()
            bc.setNotPeriodic()
            flat = np.array(bc.getKnots(), dtype=float).repeat(bc.getMultiplicities())
        else:
            flat = distinct.repeat(mults)
        pw = float_rows(bc.getPolesAndWeights(), 4)                        # (x, y, z, w)
        w = pw[:, 3]
        rational = bool(w.max() > w.min())                 # np.ptp(w) > 0 without its wrapper
        if rational:                                       # homogeneous (w x, w y, w z, w)
            coef = pw
            coef[:, :3] *= w[:, None]
        else:
            coef = pw[:, :3]
        fast = FastSpline(flat, coef, bc.Degree, checked=False)       # OCC's knots
        out = cls("bspline", (fast, rational, crv), (flat[0], flat[-1]))
        out.fast, out.rational = fast, rational
        out.knots = distinct
        out.mults = list(mults)
        return out

    def _agrees(self, edge, length=None):
        """Max |this evaluation - ``edge.valueAt``| at the ends and the middle <= the
        tolerance, in Python floats (a NaN or infinite point fails)."""
        a, b = edge.ParameterRange
        t = (a, 0.5 * (a + b), b)
        tol = SAME_CURVE_RTOL * (max(edge.Length, 1e-300) if length is None else length)
        for x, (gx, gy, gz) in zip(t, self.points(np.array(t)).tolist()):
            ref = edge.valueAt(x)
            if not (abs(gx - ref.x) <= tol and abs(gy - ref.y) <= tol and abs(gz - ref.z) <= tol):
                return False
        return True

    def evaluate(self, t):
        """Points and first derivatives at parameters t, each (m, 3)."""
        t = np.asarray(t, dtype=float)
        if self.kind == "line":
            p0, d = self.data
            return p0 + t[:, None] * d, np.tile(d, (t.size, 1))
        if self.kind == "circle":
            c, r, xa, ya = self.data
            cs, sn = np.cos(t)[:, None], np.sin(t)[:, None]
            return c + r * (cs * xa + sn * ya), r * (cs * ya - sn * xa)
        rational = self.data[1]
        t = np.minimum(np.maximum(t, self.domain[0]), self.domain[1])
        h0, h1 = self.fast(t), self.fast(t, 1)
        if not rational:
            return h0, h1
        pt = h0[:, :3] / h0[:, 3:]
        return pt, (h1[:, :3] - h1[:, 3:] * pt) / h0[:, 3:]

    def tangents(self, t):
        """First derivatives at parameters t, (m, 3) (:meth:`evaluate`'s second array;
        a non-rational B-spline's without evaluating its points)."""
        if self.kind == "bspline" and not self.data[1]:
            return self.fast(np.minimum(np.maximum(np.asarray(t, dtype=float),
                                                   self.domain[0]), self.domain[1]), 1)
        return self.evaluate(t)[1]

    def points(self, t):
        """Points at parameters t, (m, 3) (:meth:`evaluate` without the derivatives)."""
        t = np.asarray(t, dtype=float)
        if self.kind == "line":
            p0, d = self.data
            return p0 + t[:, None] * d
        if self.kind == "circle":
            c, r, xa, ya = self.data
            return c + r * (np.cos(t)[:, None] * xa + np.sin(t)[:, None] * ya)
        h0 = self.fast(np.minimum(np.maximum(t, self.domain[0]), self.domain[1]))
        return h0[:, :3] / h0[:, 3:] if self.data[1] else h0

    @staticmethod
    def points_stacked(curves, ts):
        """:meth:`points` of several curves at their parameters ts (list of (m_i,)),
        stacked: (sum m_i, 3).  The circles in one vectorised closed form (the same
        operations per point as :meth:`points`), the others one call each."""
        sizes = [t.size for t in ts]
        out = np.empty((sum(sizes), 3))
        offs = np.cumsum([0] + sizes)
        circles = [i for i, c in enumerate(curves) if c.kind == "circle"]
        if len(circles) > 1:
            rows = np.concatenate([np.arange(offs[i], offs[i + 1]) for i in circles])
            t = np.concatenate([ts[i] for i in circles])
            c, r, xa, ya = (np.repeat(np.array([curves[i].data[j] for i in circles]),
                                      [sizes[i] for i in circles], axis=0) for j in range(4))
            out[rows] = c + r[:, None] * (np.cos(t)[:, None] * xa + np.sin(t)[:, None] * ya)
        for i, crv in enumerate(curves):
            if crv.kind != "circle" or len(circles) < 2:
                out[offs[i]:offs[i + 1]] = crv.points(ts[i])
        return out

    @property
    def spline(self):
        """The scipy BSpline of a non-rational B-spline curve, else None."""
        return self.data[0].spline if self.kind == "bspline" and not self.data[1] else None

    def inner_knots(self, t0, t1):
        """The B-spline's distinct knots strictly between t0 and t1, sorted from t0."""
        if self.kind != "bspline":
            return np.zeros(0)
        lo, hi = min(t0, t1), max(t0, t1)
        ks = self.knots
        ks = ks[(ks > lo + 1e-12 * (hi - lo)) & (ks < hi - 1e-12 * (hi - lo))]
        return ks if t1 > t0 else ks[::-1]

    def breaks(self):
        """Interior knots of a B-spline curve inside the edge and its continuity C^k
        there: [(t, k)] (k <= FIT_DEGREE only: smoother knots do not show in a fit)."""
        if self.kind != "bspline":
            return []
        crv = self.data[2]
        a, b = self.range
        lo, hi = min(a, b), max(a, b)
        eps = 1e-12 * (hi - lo)
        return [(k, crv.Degree - m) for k, m in zip(self.knots.tolist(), self.mults)
                if lo + eps < k < hi - eps and crv.Degree - m < FIT_DEGREE + 1]

    def arclength_map(self, t0, t1):
        """:class:`.jet_arclength.ArcLengthMap` of the curve from t0 to t1 (its 3D arc
        length) if it is a non-rational B-spline with interior knots there, else None."""
        spline = self.spline
        if not USE_ARCLENGTH_3D or spline is None or self.data[2].isPeriodic():
            return None
        inner = self.inner_knots(t0, t1)
        if inner.size == 0:
            return None
        amap = ArcLengthMap(spline, t0, t1, inner)
        return amap if amap.ok else None
