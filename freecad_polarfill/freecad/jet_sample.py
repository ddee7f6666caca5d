"""Sampled jets of a fitted side: the pcurve, the transversal and the chain rule (module jets).

:class:`_PCurve` evaluates the edge's pcurve with its first derivative
(vectorised), :class:`_Sampler` turns pcurve points and surface jets into
C, D, E samples of one side (docstring of :mod:`.jets`), and
:func:`_sample_sides` evaluates all sides on one face in one surface call.
"""
import numpy as np
from scipy.interpolate import BSpline

from ..nurbs.tolerances import KINK_RTOL
from .holes import pcurve
from .jet_arclength import ArcLengthMap
from .jet_eval import _normal_part, _surface_breaks, _surface_evaluator
from .jet_exact import _xy
from .jet_fit import FIRST_SPANS, FIT_DEGREE

#: Sample fitted sides in the arc-length-like parameter of their B-spline pcurve
#: (:mod:`.jet_arclength`).  Off: it fixes the cone and cylinder robustness cases
#: (G0/G1 of the fill) but the Coons fill of the 2-sided cylinder-seam hole and the
#: polar cap of the sphere 4-gon across the seam get worse with it (see the report).
USE_ARCLENGTH = False
#: Finite-difference steps (in x) for the first- and second-derivative jumps.
JUMP_STEPS = (1e-4, 1e-3)


class _PCurve:
    """A pcurve (Geom2d) on [a, b]: points, exact derivatives, low-continuity breaks.

    Lines are evaluated in closed form, B-splines by scipy's de Boor on the
    homogeneous coefficients and the quotient rule (exact, vectorised),
    anything else by 4th-order central differences of ``value``.
    """

    def __init__(self, pc, a, b):
        self.pc, self.a, self.b = pc, a, b
        self.kind = type(pc).__name__
        self.spline = None
        if self.kind == "BSplineCurve2d":
            bc = pc.copy()
            if bc.isPeriodic():
                bc.setNotPeriodic()
            flat = np.repeat(bc.getKnots(), bc.getMultiplicities())
            pts = np.array([_xy(q) for q in bc.getPoles()])
            w = np.array(bc.getWeights(), dtype=float)
            self.rational = bool(np.ptp(w) > 0)
            coef = np.column_stack([pts * w[:, None], w]) if self.rational else pts
            self.spline = BSpline(flat, coef, bc.Degree)
            self.lo, self.hi = flat[0], flat[-1]
        elif self.kind.startswith("Line2d"):
            self.p0 = np.array(_xy(pc.value(a)))
            self.dp = (np.array(_xy(pc.value(b))) - self.p0) / (b - a)

    def evaluate(self, t):
        """Points and first derivatives at edge parameters t, each (m, 2)."""
        t = np.asarray(t, dtype=float)
        if self.spline is not None:
            t = np.minimum(np.maximum(t, self.lo), self.hi)
            h0, h1 = self.spline(t), self.spline(t, 1)
            if not self.rational:
                return h0, h1
            pt = h0[:, :2] / h0[:, 2:]
            return pt, (h1[:, :2] - h1[:, 2:] * pt) / h0[:, 2:]
        if self.kind.startswith("Line2d"):
            return self.p0 + (t - self.a)[:, None] * self.dp, np.tile(self.dp, (t.size, 1))
        h = 1e-4 * (self.b - self.a)

        def val(x):
            return np.array([_xy(self.pc.value(float(y))) for y in x])
        dp = (val(t - 2 * h) - 8 * val(t - h) + 8 * val(t + h) - val(t + 2 * h)) / (12 * h)
        return val(t), dp

    def arclength_map(self, t0, t1):
        """:class:`.jet_arclength.ArcLengthMap` from t0 to t1 if the pcurve is a
        non-rational, non-periodic B-spline with interior knots there, [t0, t1]
        inside its domain (and the map is monotone), else None."""
        if not USE_ARCLENGTH or self.spline is None or self.rational or self.pc.isPeriodic():
            return None
        span = 1e-12 * abs(t1 - t0)
        if min(t0, t1) < self.lo - span or max(t0, t1) > self.hi + span:
            return None
        inner = self.inner_knots(t0, t1)
        if inner.size == 0:
            return None
        amap = ArcLengthMap(self.spline, t0, t1, inner)
        return amap if amap.ok else None

    def inner_knots(self, t0, t1):
        """The B-spline pcurve's distinct knots strictly between t0 and t1, sorted from t0."""
        lo, hi = min(t0, t1), max(t0, t1)
        ks = np.asarray(self.pc.getKnots(), dtype=float)
        ks = ks[(ks > lo + 1e-12 * (hi - lo)) & (ks < hi - 1e-12 * (hi - lo))]
        return ks if t1 > t0 else ks[::-1]

    def breaks(self):
        """Interior knots of a B-spline pcurve and their continuity C^k: [(t, k)]."""
        if self.spline is None:
            return []
        ks, ms = self.pc.getKnots(), self.pc.getMultiplicities()
        p = self.pc.Degree
        return [(k, p - m) for k, m in zip(ks, ms)
                if self.a < k < self.b and p - m < FIT_DEGREE + 1]


class _Sampler:
    """Jets of one side at normalised parameters x in [0, 1] (module docstring).

    ``cache`` (dict) shares the face's evaluator and knot lines between the
    sides on one face; ``pcd`` is the edge's ``pcurve`` triple if known.
    """

    def __init__(self, pair, continuity, cache=None, pcd=None):
        pc, a, b = pcurve(pair.edge, pair.face, pair.name) if pcd is None else pcd
        self.pcurve = _PCurve(pc, a, b)
        self.t0, self.t1 = (a, b) if pair.sense == 1 else (b, a)
        self.amap = self.pcurve.arclength_map(self.t0, self.t1)
        cache = {} if cache is None else cache
        key = ("evaluator", pair.face.hashCode())
        if key not in cache:
            cache[key] = (_surface_evaluator(pair.face), _surface_breaks(pair.face))
        self.surface, self.lines = cache[key]
        self.face, self.continuity = pair.face, continuity
        crossings = self._crossings()
        # A knot line where S is only C^1 (E in C^(k - 2), k - 2 < 0) makes the
        # chain-rule E jump; the jump is tangential where the surface is curvature
        # continuous (OCC's rational sphere / ellipsoid: C^1 arcs at the equator),
        # so such sides take the geodesic E (:func:`_normal_part`), continuous there.
        self.geodesic = continuity >= 2 and any(k < 0 for _, k in crossings)
        self._breaks = [(x, k) for x, k in self._pcurve_breaks() + crossings
                        if 1e-9 < x < 1 - 1e-9 and k < FIT_DEGREE]

    def edge_param(self, x):
        """Edge parameters t(x) and dt/dx, each (m,): affine, or the arc-length-like
        map of :mod:`.jet_arclength` on a B-spline pcurve with knots."""
        x = np.asarray(x, dtype=float)
        if self.amap is not None:
            return self.amap(x)
        return self.t0 + x * (self.t1 - self.t0), np.full(x.shape, self.t1 - self.t0)

    def sigma(self, pair, cache):
        """+1.0 if the sampled D points into the hole, else -1.0.

        With (d_u, d_v) = (-v', u'), C' x D = (S_u x S_v)(u'^2 + v'^2), so D
        points into the hole (``D . (n x C') > 0``) iff the face's outward
        normal n agrees with S_u x S_v: one check per face (cached), at the
        middle of the first side on it."""
        key = ("sigma", pair.face.hashCode(), pair.face.Orientation, pair.flipped)
        if key not in cache:
            x = np.array([0.5, 0.3, 0.7])          # the others if the middle is singular
            uv = self.pcurve.evaluate(self.edge_param(x)[0])[0]
            d = self.surface(uv)
            nrm = np.cross(d[:, 1], d[:, 2])
            size = np.linalg.norm(d[:, 1], axis=1) * np.linalg.norm(d[:, 2], axis=1)
            i = int(np.argmax(np.linalg.norm(nrm, axis=1) > 1e-9 * size))
            n = pair.face.normalAt(float(uv[i, 0]), float(uv[i, 1]))
            dot = float(np.dot(nrm[i], (n.x, n.y, n.z)))
            cache[key] = 1.0 if (dot > 0) != pair.flipped else -1.0
        return cache[key]

    def __call__(self, x):
        """C, D (unsigned), E stacked, shape (m, 9)."""
        uv, duv = self.params(x)
        return self.combine(self.surface(uv), duv)

    def params(self, x):
        """Face parameters (u, v) of the side at x and their x-derivatives, each (m, 2)."""
        t, dt = self.edge_param(x)
        uv, duv = self.pcurve.evaluate(t)
        return uv, duv * dt[:, None]

    def combine(self, d, duv):
        """C, D, E (m, 9) from the surface jets d (m, 6, 3) by the chain rule
        along the transversal (d_u, d_v) = (-v', u') (module docstring)."""
        du, dv = -duv[:, 1], duv[:, 0]
        out = np.zeros((d.shape[0], 9))
        out[:, 0:3] = d[:, 0]
        out[:, 3:6] = d[:, 1] * du[:, None] + d[:, 2] * dv[:, None]
        if self.continuity >= 2:
            e = (d[:, 3] * (du ** 2)[:, None] + 2 * d[:, 4] * (du * dv)[:, None]
                 + d[:, 5] * (dv ** 2)[:, None])
            out[:, 6:9] = _normal_part(e, d[:, 1], d[:, 2]) if self.geodesic else e
        return out

    def breaks(self):
        """Parameters x in (0, 1) where the jets lose smoothness, with C^k of E: [(x, k)].

        (The fit makes every break with k <= 0 a C^0 knot, which also covers
        the geodesic E: it is C^0 where S is C^1.)"""
        return self._breaks

    def _pcurve_breaks(self):
        """The pcurve's breaks [(x, k)] (k: continuity of E).

        Without the arc-length map a C^k knot of the pcurve gives E in
        C^(k - 1).  With it (:mod:`.jet_arclength`), the composed pcurve is C^3
        up to the jumps of the curve's own curvature and its derivative at the
        knot, which are measured (:meth:`_jumps`; a jump J_k of the k-th
        derivative counts if J_k h^k > KINK_RTOL, h the first knot spacing,
        about the error of a fit without the knot): a knot where neither jump
        shows is fitted C^2 (multiplicity FIT_DEGREE - 2), one where only the
        second derivative of the jets jumps C^1, else C^0 as without the map.
        """
        if self.amap is None:
            span = self.t1 - self.t0
            return [((t - self.t0) / span, k - 1) for t, k in self.pcurve.breaks()]
        inner = self.pcurve.inner_knots(self.t0, self.t1)
        where = dict(zip(inner.tolist(), self.amap.xk.tolist()))
        got = [(where[float(t)], k) for t, k in self.pcurve.breaks() if float(t) in where]
        if not got:
            return []
        x = np.array([b[0] for b in got])
        jump1, jump2 = self._jumps(x)
        h = 1.0 / FIRST_SPANS
        out = []
        for (xb, k), j1, j2 in zip(got, jump1, jump2):
            if k < 1 or j1 * h > KINK_RTOL:          # a kink of the jets
                out.append((xb, k - 1 if k < 1 else 0))
            elif j2 * h * h > KINK_RTOL:
                out.append((xb, 1))
            else:
                out.append((xb, 2))
        return out

    def _jumps(self, x):
        """Relative jumps of the first and second x-derivatives of C, D, E at x (k,).

        One-sided finite differences (3 points for the first, 4 for the second
        derivative, steps JUMP_STEPS) of all samples in one call, relative to
        the max norm of each of C, D, E on 17 samples; the max over C, D, E.
        """
        d1, d2 = JUMP_STEPS
        offs = np.array([-2 * d1, -d1, 0.0, d1, 2 * d1, -3 * d2, -2 * d2, -d2, d2, 2 * d2, 3 * d2])
        probe = np.concatenate([(x[:, None] + offs[None, :]).ravel(), np.linspace(0, 1, 17)])
        y = self(np.clip(probe, 0.0, 1.0)).reshape(-1, 3, 3)
        scale = np.maximum(np.linalg.norm(y[-17:], axis=2).max(axis=0), 1e-300)
        y = y[:-17].reshape(x.size, offs.size, 3, 3)
        y0 = y[:, 2]
        left1 = (3 * y0 - 4 * y[:, 1] + y[:, 0]) / (2 * d1)
        right1 = (-3 * y0 + 4 * y[:, 3] - y[:, 4]) / (2 * d1)
        left2 = (2 * y0 - 5 * y[:, 7] + 4 * y[:, 6] - y[:, 5]) / d2 ** 2
        right2 = (2 * y0 - 5 * y[:, 8] + 4 * y[:, 9] - y[:, 10]) / d2 ** 2
        rel = [np.linalg.norm(r - l, axis=2) / scale for l, r in ((left1, right1), (left2, right2))]
        return rel[0].max(axis=1), rel[1].max(axis=1)

    def _crossings(self):
        """Crossings of the face's knot lines, [(x, k)] with E in C^k there."""
        crossings = []
        if self.lines:                        # sign changes of pcurve - line, all lines at once
            axes, values, ks = (np.array(c) for c in zip(*self.lines))
            x = np.linspace(0.0, 1.0, 257)
            uv = self.params(x)[0]
            f = uv[:, axes] - values                                      # (257, lines)
            i, j = np.nonzero(f[:-1] * f[1:] < 0)
            if i.size:
                lo = x[i] - f[i, j] * (x[i + 1] - x[i]) / (f[i + 1, j] - f[i, j])
                roots = self._newton(lo, axes[j], values[j])
                crossings = [(r, k - 2) for r, k in zip(roots.tolist(), ks[j].tolist())
                             if 1e-9 < r < 1 - 1e-9]
        return crossings

    def _newton(self, x, axes, values, steps=6):
        """Newton's method for pcurve(x)[axis] = value, vectorised over the crossings
        (stops when every step is below 1e-13: quadratic convergence from the
        secant start on 256 intervals takes two or three steps)."""
        rows = np.arange(x.size)
        for _ in range(steps):
            uv, duv = self.params(x)
            f, df = uv[rows, axes] - values, duv[rows, axes]
            step = f / np.where(df == 0, 1.0, df)
            x = np.minimum(np.maximum(x - step, 0.0), 1.0)
            if np.abs(step).max() < 1e-13:
                break
        return x


def sample_jets(pair, x, continuity=2):
    """Sampled C, D (unsigned), E at normalised parameters x in [0, 1], shape (m, 9)."""
    return _Sampler(pair, continuity)(np.asarray(x, dtype=float))


def _sample_sides(samplers, xs):
    """The samplers' jets at their parameters xs: list of (m_i, 9).

    The sides on one face are evaluated together: one vectorised surface
    call per face (the pcurves differ, so they are evaluated per side)."""
    params = [sm.params(x) for sm, x in zip(samplers, xs)]
    jets_of = [None] * len(samplers)
    groups = {}
    for i, sm in enumerate(samplers):
        groups.setdefault(id(sm.surface), []).append(i)
    for idx in groups.values():
        d = samplers[idx[0]].surface(np.concatenate([params[i][0] for i in idx]))
        cuts = np.cumsum([params[i][0].shape[0] for i in idx])[:-1]
        for i, di in zip(idx, np.split(d, cuts)):
            jets_of[i] = samplers[i].combine(di, params[i][1])
    return jets_of
