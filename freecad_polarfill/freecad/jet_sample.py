"""Sampled jets of a fitted side: the pcurve, the transversal and the chain rule (module jets).

:class:`_PCurve` evaluates the edge's pcurve with its first derivative
(vectorised), :class:`_Sampler` turns the side's face parameters and surface
jets into C, D, E samples of one side (docstring of :mod:`.jets`), and
:func:`sample_stacked` evaluates all sides on one face in one surface call
(two with the foot points) and one chain rule, stacked in one array (the
fit's rows; :func:`_sample_sides` splits it per side).  Where the edge's 3D
curve Gamma can be evaluated (:mod:`.jet_edge`) the face parameters are the
foot points of Gamma on the surface (:mod:`.jet_project`, from the pcurve's
uv), so that C lies on the surface and on the edge; the side's breaks are
then Gamma's knots.
"""
import itertools

import numpy as np

from ..nurbs.lean import dot3_cm
from ..nurbs.tolerances import EDGE_FOLLOW_RTOL, KINK_RTOL
from .holes import pcurve
from .jet_arclength import ArcLengthMap
from .jet_edge import EdgeCurve
from .jet_eval import _surface_breaks, _surface_evaluator
from .jet_exact import _xy, poles_weights_2d
from .jet_fit import FIRST_SPANS, FIT_DEGREE, _pieces
from .jet_project import (_norms_cm, cm_evaluator, foot_points_cm, foot_velocity_cm,
                          solve_tangent_floats)
from .jet_spline import FastSpline

#: Sample fitted sides in the arc-length-like parameter of their B-spline pcurve
#: (:mod:`.jet_arclength`).  It fixes the cone and cylinder 1-edge loops (G0/G1 of
#: the fill).  With the pcurve alone it made the Coons fill of the 2-sided
#: cylinder-seam hole and the polar cap of the sphere 4-gon worse; following the
#: 3D curve, and mapping only where the pcurve's knots are the 3D curve's (so the
#: map removes the speed kinks of both; the sphere's circle edges have none), both
#: are met.
USE_ARCLENGTH = True
#: Only on closed edges (1-edge loops, no corners): on the 4-sided ellipsoid hole the
#: map leaves the jets' fit as good but the polar cap's pole spread at v = 1e-3 rises
#: from 8.4e-6 to 2.9e-5 and its G2 from 3.7e-5 to 2.7e-4 (the methods' corner and pole
#: data react to the parameter speed).
ARCLENGTH_CLOSED_ONLY = True
#: The curve whose arc length the map follows: "pcurve" or "base" (:attr:`_Sampler.base`).
ARCLENGTH_OF = "pcurve"
#: Take the fitted jets at the foot points of the edge's 3D curve (module docstring).
USE_EDGE_CURVE = True
#: The transversal of a side that follows its 3D curve: from the curve's derivative
#: (True), or from the pcurve's (False).
TRANSVERSAL_FROM_EDGE = True
#: Samples of the check that decides whether a side follows its 3D curve (spaced
#: irregularly: a reparameterised pcurve may agree with the 3D curve at regular points).
FOOT_PROBES = 65
#: A side follows its 3D curve when the foot points of the probes are within this
#: many edge tolerances of the curve (and converged); else the pcurve.
FOOT_TOL_FACTOR = 2.0
#: ... and their last Gauss-Newton step is below this (relative to the edge's length;
#: Part's derivatives of an offset surface are approximate, so its iteration stalls
#: at ~1e-11 instead of converging to PROJECT_RTOL).
FOOT_STEP_RTOL = 1e-9
#: Finite-difference steps (in x) for the first- and second-derivative jumps.
JUMP_STEPS = (1e-4, 1e-3)
#: A G1 side's breaks at the face's knot lines carry D's continuity (one order above E's,
#: :meth:`_Sampler.breaks`), so its fit has the knots D needs: multiplicity FIT_DEGREE - 1
#: where a bicubic neighbour's knot line is crossed, not FIT_DEGREE (G2 sides unchanged).
G1_BREAKS_OF_D = True
#: Newton's method on a side's pcurve crossings in Python floats (:func:`_newton_roots`;
#: the same numbers as the array steps, a few numpy calls fewer per step and side).
FLOAT_NEWTON = True
#: The foot points' length scale (:attr:`_Sampler.scale`) from the follow check's probes,
#: not OCC's edge length.
PROBE_SCALE = True


class _PCurve:
    """A pcurve (Geom2d) on [a, b]: points, exact derivatives, low-continuity breaks.

    Lines are evaluated in closed form, B-splines by scipy's de Boor on the
    homogeneous coefficients and the quotient rule (exact, vectorised),
    anything else by 4th-order central differences of ``value``.
    """

    def __init__(self, pc, a, b, cache=None):
        self.pc, self.a, self.b = pc, a, b
        self.kind = type(pc).__name__
        self.fast = None
        if self.kind == "BSplineCurve2d":
            #: the pcurve's own (possibly periodic) distinct knots and multiplicities
            knots, self.mults = pc.getKnots(), pc.getMultiplicities()
            self.knots = np.array(knots, dtype=float)
            bc, self.periodic = pc, pc.isPeriodic()
            if self.periodic:
                bc = pc.copy()
                bc.setNotPeriodic()
                knots, mults = bc.getKnots(), bc.getMultiplicities()
            else:
                mults = self.mults
            flat = (self.knots if bc is pc else np.array(knots, dtype=float)).repeat(mults)
            pw = poles_weights_2d(bc, cache if bc is pc else None)
            w = pw[:, 2]
            self._poles = pw[:, :2] if w.min() > 0 else None      # for :meth:`pole_box`
            self.rational = bool(w.max() > w.min())
            if self.rational:                    # homogeneous (w x, w y, w)
                coef = pw.copy()
                coef[:, :2] *= w[:, None]
            else:
                coef = pw[:, :2]
            self.degree = bc.Degree
            self.fast = FastSpline(flat, coef, self.degree, checked=False)   # OCC's knots
            self.lo, self.hi = flat[0], flat[-1]
        elif self.kind.startswith("Line2d"):
            self.p0 = np.array(_xy(pc.value(a)))
            self.dp = (np.array(_xy(pc.value(b))) - self.p0) / (b - a)

    def pole_box(self):
        """(lo, hi) (2,) each: a box holding the pcurve's points on [a, b] (a B-spline's
        poles' box, convex hull property with positive weights; a line segment's ends),
        None for other curves; computed once."""
        box = getattr(self, "_box", False)
        if box is False:
            box = None
            if self.fast is not None and self._poles is not None:
                box = (self._poles.min(axis=0), self._poles.max(axis=0))
            elif self.kind.startswith("Line2d"):
                ends = np.array([self.p0, self.p0 + (self.b - self.a) * self.dp])
                box = (ends.min(axis=0), ends.max(axis=0))
            self._box = box
        return box

    @property
    def spline(self):
        """The scipy BSpline of a B-spline pcurve (homogeneous if rational), else None."""
        return None if self.fast is None else self.fast.spline

    def evaluate(self, t):
        """Points and first derivatives at edge parameters t, each (m, 2)."""
        t = np.asarray(t, dtype=float)
        if self.fast is not None:
            t = np.minimum(np.maximum(t, self.lo), self.hi)
            h0, h1 = self.fast(t), self.fast(t, 1)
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

    def points(self, t):
        """Points at edge parameters t, (m, 2) (:meth:`evaluate` without the derivative)."""
        if self.fast is None:
            return self.evaluate(t)[0]
        h0 = self.fast(np.minimum(np.maximum(np.asarray(t, dtype=float), self.lo), self.hi))
        return h0[:, :2] / h0[:, 2:] if self.rational else h0

    def arclength_map(self, t0, t1):
        """:class:`.jet_arclength.ArcLengthMap` from t0 to t1 if the pcurve is a
        non-rational, non-periodic B-spline with interior knots there, [t0, t1]
        inside its domain (and the map is monotone), else None."""
        if self.fast is None or self.rational or self.periodic:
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
        ks = self.knots
        ks = ks[(ks > lo + 1e-12 * (hi - lo)) & (ks < hi - 1e-12 * (hi - lo))]
        return ks if t1 > t0 else ks[::-1]

    def breaks(self):
        """Interior knots of a B-spline pcurve and their continuity C^k: [(t, k)] (built
        once: the follow check and the breaks read it; not to be modified)."""
        got = getattr(self, "_breaks", None)
        if got is None:
            got = []
            if self.fast is not None:
                ks, ms = self.knots.tolist(), self.mults
                p = self.degree
                got = [(k, p - m) for k, m in zip(ks, ms)
                       if self.a < k < self.b and p - m < FIT_DEGREE + 1]
            self._breaks = got
        return got


class _Sampler:
    """Jets of one side at normalised parameters x in [0, 1] (module docstring).

    ``cache`` (dict) shares the face's evaluator and knot lines between the
    sides on one face; ``pcd`` is the edge's ``pcurve`` triple if known.
    """

    def __init__(self, pair, continuity, cache=None, pcd=None, setup=True):
        pc, a, b = pcurve(pair.edge, pair.face, pair.name) if pcd is None else pcd
        cache = {} if cache is None else cache
        self.pcurve = _PCurve(pc, a, b, cache)
        self.t0, self.t1 = (a, b) if pair.sense == 1 else (b, a)
        key = ("evaluator", pair.face.hashCode())
        if key not in cache:
            surface = pair.face.Surface
            cache[key] = (_surface_evaluator(pair.face, surface),
                          _surface_breaks(pair.face, surface))
        self.surface, self.lines = cache[key]
        if self.lines:                       # axes, values, continuity (lines,): per face
            lkey = ("line arrays", key[1])
            if lkey not in cache:
                cache[lkey] = tuple(np.array(c) for c in zip(*self.lines))
            self._line_arrays = cache[lkey]
        self.face, self.continuity = pair.face, continuity
        self.edge, self._scale = pair.edge, None
        self.size = pair.hole_size if getattr(pair, "hole_size", None) else \
            pair.edge.BoundBox.DiagonalLength
        self.closed = pair.edge.isClosed()
        self.follow_tol = FOOT_TOL_FACTOR * max(pair.edge.Tolerance, 1e-300)
        self.amap = None
        #: knot-line crossings found on the pcurve during the follow check, and the foot
        #: points there (:func:`_crossing_starts`, :func:`_crossings`)
        self._found_early, self._pcurve_found, self._crossing_feet = False, None, None
        #: the 3D curve while a candidate (:func:`setup_samplers` decides), None if not followed
        self.edge3d = EdgeCurve.of(pair.edge, check=False) if self._may_follow() else None
        if setup:
            setup_samplers([self])

    def _may_follow(self):
        """False if the follow check (:func:`_decide_follow`) cannot keep the 3D curve
        whatever the curves are: it needs a pcurve that misses the curve by more than
        EDGE_FOLLOW_RTOL x the size but by no more than :attr:`follow_tol`, or a C^0
        knot of the pcurve; with follow_tol below the first and no such knot (the
        default edge tolerance 1e-7 on a hole of a few units: the bench's spheres) the
        curve is neither built nor checked."""
        return USE_EDGE_CURVE and (self.follow_tol > EDGE_FOLLOW_RTOL * self.size
                                   or any(c <= 0 for _, c in self.pcurve.breaks()))

    @property
    def scale(self):
        """The length scale of the side's foot points: the length of the polyline through
        the follow check's probes on the 3D curve (:func:`_probe_lengths`, 1-2 % under the
        edge's length: OCC's ``edge.Length`` integrates the curve, ~30 us an edge),
        else the edge's length, asked for once."""
        if self._scale is None:
            self._scale = max(self.edge.Length, 1e-300)
        return self._scale

    def _finish(self, crossings):
        """Geodesic E and breaks, once :attr:`edge3d` and the arc-length map are
        decided and the knot-line crossings known (:func:`setup_samplers`).

        ``crossings``: [(x, k)] with E in C^k at the crossing (S in C^(k + 2)).  A
        G1 side (no E fitted) gets D's continuity there, C^(k + 1) (:meth:`breaks`)."""
        # A knot line where S is only C^1 (E in C^(k - 2), k - 2 < 0) makes the
        # chain-rule E jump; the jump is tangential where the surface is curvature
        # continuous (OCC's rational sphere / ellipsoid: C^1 arcs at the equator),
        # so such sides take the geodesic E (:func:`.jet_eval._normal_part`), continuous there.
        self.geodesic = self.continuity >= 2 and any(k < 0 for _, k in crossings)
        if self.continuity < 2 and G1_BREAKS_OF_D:
            crossings = [(x, k + 1) for x, k in crossings]
        own = self._pcurve_breaks()
        self._breaks = [(x, k) for x, k in own + crossings
                        if 1e-9 < x < 1 - 1e-9 and k < FIT_DEGREE]

    @property
    def base(self):
        """The curve whose parameter the side follows: the 3D curve, or the pcurve."""
        return self.pcurve if self.edge3d is None else self.edge3d

    def start(self, x, pcurve_derivative=True):
        """Pcurve uv and its x-derivative (m, 2), and the 3D curve's points and
        x-derivatives (m, 3) (None without :attr:`edge3d`) at x.

        ``pcurve_derivative`` False: the pcurve's derivative is None where the side
        follows its 3D curve (its transversal then comes from the 3D curve's)."""
        t, dt = self._param_speed(x)
        if self.edge3d is None:
            uv, duv = self.pcurve.evaluate(t)
            return uv, duv * dt, None, None
        if pcurve_derivative:
            uv, duv = self.pcurve.evaluate(t)
            duv = duv * dt
        else:
            uv, duv = self.pcurve.points(t), None
        pts, tangent = self.edge3d.evaluate(t)
        return uv, duv, pts, tangent * dt

    def _param_speed(self, x):
        """:meth:`edge_param` with dt/dx as a float where the map is affine, else (m, 1)
        (a factor of (m, k) derivatives; the same products as with dt per row)."""
        if self.amap is not None:
            t, dt = self.amap(np.asarray(x, dtype=float))
            return t, dt[:, None]
        span = self.t1 - self.t0
        return self.t0 + np.asarray(x, dtype=float) * span, span

    def _arclength_map(self):
        """The arc-length-like map of :mod:`.jet_arclength` (None where it does not apply):
        of the pcurve (ARCLENGTH_OF "pcurve", also for a side that follows its 3D
        curve when both curves have the same interior knots) or of :attr:`base`."""
        if ARCLENGTH_OF == "pcurve":
            if self.pcurve.fast is None:
                return None
            inner = self.pcurve.inner_knots(self.t0, self.t1)
            if self.edge3d is not None and not np.array_equal(
                    inner, self.edge3d.inner_knots(self.t0, self.t1)):
                return None
            return self.pcurve.arclength_map(self.t0, self.t1)
        return self.base.arclength_map(self.t0, self.t1)

    def edge_param(self, x):
        """Edge parameters t(x) and dt/dx, each (m,): affine, or the arc-length-like
        map of :mod:`.jet_arclength` on a B-spline pcurve with knots."""
        x = np.asarray(x, dtype=float)
        if self.amap is not None:
            return self.amap(x)
        return self.t0 + x * (self.t1 - self.t0), np.full(x.shape, self.t1 - self.t0)

    def __call__(self, x):
        """C, D (unsigned), E stacked, shape (m, 9)."""
        return _sample_sides([self], [np.asarray(x, dtype=float)])[0]

    def params(self, x):
        """Face parameters (u, v) of the side at x and their x-derivatives, each (m, 2)
        (the foot points of the 3D curve where the side follows it, else the pcurve)."""
        uv, duv, _ = _surface_samples([self], [np.asarray(x, dtype=float)])[0]
        return uv, duv

    def combine(self, d, duv):
        """C, D, E (m, 9) from the surface jets d (m, 6, 3) by the chain rule
        along the transversal (d_u, d_v) = (-v', u') (module docstring)."""
        return _combine(d, duv, self.continuity, self.geodesic)

    def breaks(self):
        """Parameters x in (0, 1) where the fitted jets lose smoothness: [(x, k)], k the
        continuity C^k of the least smooth column fitted: E on a G2 side, D on a G1 side
        (continuity 1: only C and D are fitted, :func:`.jets._fit_columns`).

        Where S is C^m across a knot line it crosses, C = S(u, v) is C^m, D = S_u d_u +
        S_v d_v is C^(m - 1) (S_u, S_v are C^(m - 1); the transversal (d_u, d_v) is as
        smooth as the pcurve, or, following the 3D curve, comes from the foot points'
        velocity, a function of S_u, S_v and the curve's smooth tangent) and E (S_uu ..)
        C^(m - 2): a G1 side's break there is one order smoother than a G2 side's
        (bicubic neighbour, simple knot: C^1, multiplicity FIT_DEGREE - 1 = 4, not C^0).
        At a knot of the side's own curve (pcurve or 3D curve, C^m) C is C^m and both D
        and E are C^(m - 1) (the transversal is the curve's derivative), so there D's
        continuity is E's; with the arc-length map the jumps measured are those of the
        columns sampled (C, D on a G1 side).

        (The fit makes every break with k <= 0 a C^0 knot, which also covers
        the geodesic E: it is C^0 where S is C^1.)"""
        return self._breaks

    def _pcurve_breaks(self):
        """The breaks [(x, k)] (k: continuity of E) of the side's curve :attr:`base`
        (the 3D curve, else the pcurve).

        Without the arc-length map a C^k knot of the curve gives E in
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
            return [((t - self.t0) / span, k - 1) for t, k in self.base.breaks()]
        inner = self.base.inner_knots(self.t0, self.t1)
        where = dict(zip(inner.tolist(), self.amap.xk.tolist()))
        got = [(where[float(t)], k) for t, k in self.base.breaks() if float(t) in where]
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

    def _line_gaps(self):
        """pcurve - line at the 257 samples of the crossing search, all lines of the face at
        once: (257, lines), and the lines' axes, values and continuity (lines,) each.  The
        gaps are None (no sample evaluated) where every line lies outside the box of the
        pcurve's poles (:meth:`_PCurve.pole_box`, convex hull property) by more than
        1e-9 of its size: no gap changes sign there."""
        axes, values, ks = self._line_arrays
        box = self.pcurve.pole_box()
        if box is not None:                  # in Python floats: the same numbers, no arrays
            (lo0, lo1), (hi0, hi1) = box[0].tolist(), box[1].tolist()
            margin = 1e-9 * (max(abs(lo0), abs(lo1), abs(hi0), abs(hi1))
                             + max(hi0 - lo0, hi1 - lo1))
            lo, hi = (lo0 - margin, lo1 - margin), (hi0 + margin, hi1 + margin)
            if not any(lo[a] <= v <= hi[a] for a, v, _ in self.lines):
                return None, axes, values, ks
        t = self._param_speed(_CROSSING_GRID)[0]
        return self.pcurve.points(t)[:, axes] - values, axes, values, ks

    def _pcurve_uv(self, x):
        """The pcurve's uv and its x-derivative at x, each (m, 2) (:meth:`start`
        without the 3D curve)."""
        t, dt = self._param_speed(x)
        uv, duv = self.pcurve.evaluate(t)
        return uv, duv * dt


def _brackets_of(samplers):
    """Secant starts of the crossings of the face's knot lines on the pcurve, for several
    samplers (with knot lines): the sign changes of pcurve - line between neighbouring
    samples of each side's crossing search (:meth:`_Sampler._line_gaps`) and their secant
    roots, found for all sides in one pass over the gaps stacked side by side (padded
    with zeros, which change no sign); the same numbers as side by side.  Returns a list
    (per sampler) of (x, axes, values, continuity of S), each (k,), or None where a side
    crosses no line."""
    gaps = [sm._line_gaps() for sm in samplers]
    width = max(g[1].size for g in gaps)
    f = np.zeros((len(gaps), _CROSSING_GRID.size, width))
    for k, g in enumerate(gaps):
        if g[0] is not None:                     # None: no crossing possible, zeros
            f[k, :, :g[0].shape[1]] = g[0]
    side, i, j = np.nonzero(f[:, :-1] * f[:, 1:] < 0)
    x = _CROSSING_GRID
    lo = x[i] - f[side, i, j] * (x[i + 1] - x[i]) / (f[side, i + 1, j] - f[side, i, j])
    cuts = np.searchsorted(side, np.arange(len(gaps) + 1)).tolist()
    out = []
    for k, (_, axes, values, ks) in enumerate(gaps):
        a, b = cuts[k], cuts[k + 1]
        jj = j[a:b]
        out.append((lo[a:b], axes[jj], values[jj], ks[jj]) if b > a else None)
    return out


def _pcurve_crossings_of(samplers, steps=6):
    """Crossings of the face's knot lines located on the pcurve, for several samplers (with
    knot lines): the secant starts (:func:`_brackets_of`), then Newton's method for
    pcurve(x)[axis] = value on each side's crossings (:func:`_newton_roots`: one
    vectorised pcurve evaluation per step, :func:`_newton_step`'s arithmetic).  A side
    stops after the step in which all its steps are below 1e-13 (quadratic convergence
    from the secant start on 256 intervals takes two or three), so its roots are those of
    the side alone, bit for bit.  Returns a list (per sampler) of (x, axes, values,
    continuity), each (k,), or None."""
    found = _brackets_of(samplers) if samplers else []
    return [None if f is None else (_newton_roots(sm, f[0], f[1], f[2], steps),) + f[1:]
            for sm, f in zip(samplers, found)]


def _newton_roots(sm, x, axes, values, steps):
    """Newton's method for pcurve(x)[axes] = values from x (k,) on one side, at most
    ``steps`` steps, until all of them are below 1e-13 (NaN: not): the roots (k,).

    Where the side's parameter is affine and its pcurve a B-spline (every side located
    early) the step is taken in Python floats on the pcurve's points and derivatives
    (one evaluation of each per step): the operations of :meth:`_Sampler._pcurve_uv`
    (the clamp to the domain, the quotient rule of a rational pcurve, the speed) and of
    :func:`_newton_step` per root, in their order, so the same numbers; otherwise
    :func:`_newton_step` on :meth:`_Sampler._pcurve_uv`."""
    pc = sm.pcurve
    if sm.amap is not None or pc.fast is None or not FLOAT_NEWTON:
        rows = np.arange(x.size)
        for _ in range(steps):
            uv, duv = sm._pcurve_uv(x)
            x, step = _newton_step(x, uv, duv, rows, axes, values)
            if np.abs(step).max() < 1e-13:             # NaN: not
                break
        return x
    t0, span, lo, hi, rational = sm.t0, sm.t1 - sm.t0, pc.lo, pc.hi, pc.rational
    xs, todo = x.tolist(), list(zip(axes.tolist(), values.tolist()))
    for _ in range(steps):
        t = np.array([min(max(t0 + v * span, lo), hi) for v in xs])
        h0, h1 = pc.fast(t).tolist(), pc.fast(t, 1).tolist()
        done, new = True, []
        for v, (a, value), p, d in zip(xs, todo, h0, h1):
            if rational:
                pa = p[a] / p[2]
                da = (d[a] - d[2] * pa) / p[2] * span
            else:
                pa, da = p[a], d[a] * span
            step = (pa - value) / (1.0 if da == 0 else da)
            new.append(min(max(v - step, 0.0), 1.0))
            done = done and abs(step) < 1e-13
        xs = new
        if done:
            break
    return np.array(xs)


def _combine(d, duv, continuity, geodesic):
    """C, D, E (m, 9) from surface jets d (m, 6, 3) and parameter velocities duv (m, 2)
    by the chain rule along the transversal (d_u, d_v) = (-v', u') (module docstring
    of :mod:`.jets`); ``geodesic`` (bool, or (m,) bool per sample): E's normal part
    only (:func:`.jet_eval._normal_part`).  Row by row, so the samples of several
    sides can be combined in one call (:func:`_combine_cm` on the transposed jets)."""
    return _combine_cm(np.ascontiguousarray(d.transpose(1, 2, 0)), duv, continuity,
                       geodesic).T


def _combine_cm(d, duv, continuity, geodesic):
    """:func:`_combine` in component-major layout: d (jets, 3, m) -> (9, m), the same
    operations per element (on contiguous rows)."""
    du, dv = -duv[:, 1], duv[:, 0]
    out = np.zeros((9, d.shape[2]))
    out[0:3] = d[0]
    out[3:6] = d[1] * du + d[2] * dv
    if continuity >= 2:
        e = d[3] * (du ** 2) + 2 * d[4] * (du * dv) + d[5] * (dv ** 2)
        if np.all(geodesic):
            e = _normal_part_cm(e, d[1], d[2])
        elif np.any(geodesic):
            g = d[:, :, geodesic]
            e[:, geodesic] = _normal_part_cm(e[:, geodesic], g[1], g[2])
        out[6:9] = e
    return out


def _normal_part_cm(e, su, sv):
    """:func:`.jet_eval._normal_part` in component-major layout, all (3, m): the same
    products, sums and quotients (the normal's norm in :func:`.jet_project.row_norms`'
    order, the dot product in einsum's, :func:`.nurbs.lean.dot3_cm`)."""
    n = np.empty(su.shape)
    n[0] = su[1] * sv[2] - su[2] * sv[1]
    n[1] = su[2] * sv[0] - su[0] * sv[2]
    n[2] = su[0] * sv[1] - su[1] * sv[0]
    n /= _norms_cm(n)
    return dot3_cm(e, n) * n


def _newton_step(x, uv, duv, rows, axes, values):
    """One Newton step for uv(x)[axis] = value from uv, duv (m, 2) at x, clipped to
    [0, 1]: the new x and the step, each (m,)."""
    f, df = uv[rows, axes] - values, duv[rows, axes]
    step = f / np.where(df == 0, 1.0, df)
    return np.minimum(np.maximum(x - step, 0.0), 1.0), step


def _probe_parameters():
    """The FOOT_PROBES parameters (FOOT_PROBES,) of the follow check (irregular; computed
    once per value of FOOT_PROBES, read-only)."""
    got = _PROBES.get(FOOT_PROBES)
    if got is None:
        i = np.arange(FOOT_PROBES)
        got = _PROBES[FOOT_PROBES] = (i + 0.5 + 0.1 * np.sin(i)) / FOOT_PROBES
        got.flags.writeable = False
    return got


#: FOOT_PROBES -> its probe parameters (:func:`_probe_parameters`).
_PROBES = {}
#: The samples of the search for knot-line crossings on the pcurve (read-only).
_CROSSING_GRID = np.linspace(0.0, 1.0, 257)
_CROSSING_GRID.flags.writeable = False


def _decide_follow(samplers):
    """Keep :attr:`_Sampler.edge3d` only on the sides that follow their 3D curve.

    A side follows it when, at FOOT_PROBES samples, the pcurve's image is within
    FOOT_TOL_FACTOR edge tolerances of the 3D curve at the same parameter (OCC's
    SameParameter: the bench's sphere_round circle breaks it by 0.6, a
    reparameterised pcurve) and the foot points converge (FOOT_STEP_RTOL) as
    close; and only where the pcurve's image misses it by more than
    EDGE_FOLLOW_RTOL times the hole's size (the G0 it would cost), or where the
    pcurve has C^0 knots (its derivative, hence D, jumps there;
    transformGeometry leaves them): elsewhere the pcurve's jets are as good for
    G0, and the fill methods' figures (polar's G2 and truth) move by more than
    the change of the data when the jets move by 1e-8 of the size.

    The probes of all sides on one face are evaluated in one surface call, the
    foot points of those that need them in one more (both pointwise, so the
    decisions are those of one side at a time).  A side that cannot pass whatever its
    curves (:meth:`_Sampler._may_follow`: the tests below with follow_tol under
    EDGE_FOLLOW_RTOL x the size) has no 3D curve to check (keep the two in step)."""
    x, groups = _probe_parameters(), {}
    for sm in samplers:
        if sm.edge3d is not None:
            groups.setdefault(id(sm.surface), []).append(sm)
    for group in groups.values():
        ts = [sm._param_speed(x)[0] for sm in group]
        uv0 = np.concatenate([sm.pcurve.points(t) for sm, t in zip(group, ts)])
        pts = EdgeCurve.points_stacked([sm.edge3d for sm in group], ts)
        surface = cm_evaluator(group[0].surface)
        gap0 = _norms_cm(surface(uv0, 0)[0] - pts.T).reshape(len(group), -1)
        if PROBE_SCALE:
            for sm, length in zip(group, _probe_lengths(pts, len(group)).tolist()):
                if sm._scale is None:
                    sm._scale = max(length, 1e-300)
        worst = gap0.max(axis=1).tolist()
        # a side whose pcurve misses the 3D curve by more than follow_tol is not followed
        # whatever its foot points do (the last test of ``keep``): none computed for it
        need = [k for k, sm in enumerate(group)
                if (worst[k] > EDGE_FOLLOW_RTOL * sm.size
                    or any(c <= 0 for _, c in sm.pcurve.breaks()))
                and worst[k] <= sm.follow_tol and sm.edge3d.agrees(sm.scale)]
        keep = np.zeros(len(group), dtype=bool)
        if need:
            rows = (np.array(need)[:, None] * x.size + np.arange(x.size)).ravel()
            scale = np.repeat([group[k].scale for k in need], x.size)
            extra = _crossing_starts([group[k] for k in need])
            target = np.concatenate([pts[rows]] + [e[2] for e in extra]).T.copy()
            uv_all, jets, moved, _ = foot_points_cm(
                surface, np.concatenate([uv0[rows]] + [e[1] for e in extra]), target,
                np.concatenate([scale] + [np.full(e[1].shape[0], e[0].scale) for e in extra]),
                order=1)                  # positions, and S_u, S_v for the crossings' velocity
            at = rows.size
            for sm, uv_c, _ in extra:         # foot points at the crossings, jets (3, 3, k)
                sm._crossing_feet = (uv_all[at:at + uv_c.shape[0]],
                                     jets[:, :, at:at + uv_c.shape[0]])
                at += uv_c.shape[0]
            moved = moved[:rows.size]
            gap = _norms_cm(jets[0, :, :rows.size] - target[:, :rows.size]).reshape(len(need), -1)
            moved = moved.reshape(len(need), -1)
            for r, k in enumerate(need):
                sm = group[k]
                keep[k] = bool(np.all(moved[r] <= FOOT_STEP_RTOL * sm.scale)
                               and gap[r].max() <= sm.follow_tol)      # worst: in ``need``
        for sm, kept in zip(group, keep):
            if not kept:
                sm.edge3d = None


def _probe_lengths(pts, n):
    """Lengths (n,) of the polylines through the probes' points pts (n * FOOT_PROBES, 3),
    stacked per side."""
    seg = np.zeros(pts.shape[0])
    seg[:-1] = _norms_cm((pts[1:] - pts[:-1]).T)
    return seg.reshape(n, -1)[:, :-1].sum(axis=1)          # the last: to the next side


def _early_crossings(sm):
    """True if the side's knot-line crossings can be located before :func:`_decide_follow`:
    it has knot lines and its parameter stays affine (no arc-length map)."""
    return bool(sm.lines) and not (USE_ARCLENGTH and (sm.closed or not ARCLENGTH_CLOSED_ONLY))


def _locate_early(samplers):
    """The pcurve crossings (:func:`_pcurve_crossings_of`, one batch) of the samplers whose
    crossings can be located before the follow check (:func:`_early_crossings`) and are
    not yet, stored as ``_pcurve_found`` (each side's roots are its own, bit for bit,
    whatever the batch: one batch for the follow check's sides and the others)."""
    early = [sm for sm in samplers if not sm._found_early and _early_crossings(sm)]
    if not early:
        return
    for sm, found in zip(early, _pcurve_crossings_of(early)):
        sm._pcurve_found, sm._found_early = found, True


def _crossing_starts(samplers):
    """For the samplers whose crossings are located early (:func:`_early_crossings`):
    [(sampler, pcurve uv (k, 2), 3D curve points (k, 3))] at the crossings found on
    the pcurve (stored as ``_pcurve_found`` by :func:`_locate_early`, which
    :func:`setup_samplers` calls first), for their foot points to be computed with the
    follow check's (the same start and target as :func:`_surface_samples`)."""
    out = []
    for sm in samplers:
        found = sm._pcurve_found
        if not sm._found_early or found is None:
            continue
        t = sm.edge_param(found[0])[0]
        out.append((sm, sm.pcurve.points(t), sm.edge3d.points(t)))
    return out


def _crossings(samplers):
    """Crossings of the face's knot lines per sampler, [(x, k)] with E in C^k there.

    Located on the pcurve (:func:`_pcurve_crossings_of`), then, where the
    side follows its 3D curve, one Newton step on the foot points (they are a
    few 1e-6 away, so the root moves by ~1e-6 and one step leaves ~1e-12), for
    all such sides in one :func:`_surface_samples` call."""
    late = [i for i, sm in enumerate(samplers) if sm.lines and not sm._found_early]
    found = [sm._pcurve_found for sm in samplers]
    for i, f in zip(late, _pcurve_crossings_of([samplers[i] for i in late])):
        found[i] = f
    feet = [i for i, (sm, f) in enumerate(zip(samplers, found))
            if f is not None and sm.edge3d is not None]
    known = [i for i in feet if samplers[i]._crossing_feet is not None]
    for i in known:                         # foot points from the follow check
        x, axes, values, ks = found[i]
        found[i] = (_foot_newton(samplers[i], x, axes, values), axes, values, ks)
    feet = [i for i in feet if i not in known]
    if feet:
        got = _surface_samples([samplers[i] for i in feet], [found[i][0] for i in feet])
        for i, (uv, duv, _) in zip(feet, got):
            x, axes, values, ks = found[i]
            found[i] = (_newton_step(x, uv, duv, np.arange(x.size), axes, values)[0],
                        axes, values, ks)
    return [[] if f is None else [(r, k - 2) for r, k in zip(f[0].tolist(), f[3].tolist())
                                  if 1e-9 < r < 1 - 1e-9] for f in found]


def _foot_newton(sm, x, axes, values):
    """One Newton step (k,) on the crossings x (k,) of a side that follows its 3D curve,
    from the foot points there (:attr:`_Sampler._crossing_feet`: uv (k, 2), jets (3, 3,
    k)) and their velocity uv*' = (J^T J)^-1 J^T Gamma' (:func:`.jet_project.foot_velocity_cm`)
    in Python floats (:func:`.jet_project.solve_tangent_floats`, :func:`_newton_step`'s
    arithmetic per crossing: the same numbers, a few crossings)."""
    uv, jets = sm._crossing_feet
    t, dt = sm.edge_param(x)
    tangent = sm.edge3d.tangents(t).tolist()
    out = []
    for xk, a, value, p, su, sv, tg, s in zip(x.tolist(), axes.tolist(), values.tolist(),
                                            uv.tolist(), jets[1].T.tolist(),
                                            jets[2].T.tolist(), tangent, dt.tolist()):
        df = solve_tangent_floats(su, sv, [c * s for c in tg])[a]
        step = (p[a] - value) / (1.0 if df == 0 else df)
        out.append(min(max(xk - step, 0.0), 1.0))
    return np.array(out)


def setup_samplers(samplers):
    """Finish samplers made with ``setup=False``, all sides of a hole together: which
    sides follow their 3D curve (:func:`_decide_follow`), the arc-length maps, the
    knot-line crossings (:func:`_crossings`) and the breaks.  Returns ``samplers``."""
    _locate_early(samplers)               # all sides' early crossings in one batch
    _decide_follow(samplers)
    for sm in samplers:
        if USE_ARCLENGTH and (sm.closed or not ARCLENGTH_CLOSED_ONLY):
            sm.amap = sm._arclength_map()
    for sm, crossings in zip(samplers, _crossings(samplers)):
        sm._finish(crossings)
    return samplers


def sample_jets(pair, x, continuity=2):
    """Sampled C, D (unsigned), E at normalised parameters x in [0, 1], shape (m, 9)."""
    return _Sampler(pair, continuity)(np.asarray(x, dtype=float))


def _face_groups(samplers, xs, pcurve_derivative=True):
    """The samplers' face parameters, their x-derivatives and the surface jets at
    their parameters xs, stacked per face: list of (indices of the samplers, uv (k, 2),
    duv (k, 2), jets (6, 3, k) in component-major layout; (3, 3, k) where all are
    continuity 1), the samples in the order of those samplers (per face, those that
    follow their 3D curve first).

    One vectorised surface call per face, two where sides follow their 3D curve
    (:func:`.jet_project.foot_points_cm`: a first step on S, S_u, S_v, then the jets,
    with those of the face's other sides in the same call, more steps only where
    needed); the foot points' velocities from the 3D curve's
    tangents in one call per face (TRANSVERSAL_FROM_EDGE), where the pcurve's
    derivative is then not evaluated (``pcurve_derivative`` False)."""
    skip = not pcurve_derivative and TRANSVERSAL_FROM_EDGE
    starts = [sm.start(x, not skip) for sm, x in zip(samplers, xs)]
    groups = {}
    for i, sm in enumerate(samplers):
        groups.setdefault(id(sm.surface), []).append(i)
    for idx in groups.values():           # per face the sides that follow their 3D curve
        idx.sort(key=lambda i: samplers[i].edge3d is None)     # first (stable): slices
    return [_face_group(samplers, starts, idx, skip) for idx in groups.values()]


def _face_group(samplers, starts, idx, skip):
    """One face's entry of :func:`_face_groups`: the samplers ``idx`` on it, ``starts``
    (:meth:`_Sampler.start` of every sampler), ``skip``: no pcurve derivative where
    the transversal comes from the 3D curve."""
    surface = cm_evaluator(samplers[idx[0]].surface)
    uv = np.concatenate([starts[i][0] for i in idx])
    feet = [i for i in idx if starts[i][2] is not None]
    if len(feet) < len(idx) or not skip:
        duv = np.concatenate([starts[i][1] if starts[i][1] is not None
                              else np.empty((starts[i][0].shape[0], 2)) for i in idx])
    else:
        duv = np.empty(uv.shape)
    order = 2 if any(samplers[i].continuity >= 2 for i in idx) else 1   # G1: no E
    if not feet:
        return idx, uv, duv, surface(uv, order)
    pts = np.concatenate([starts[i][2] for i in feet]).T.copy()     # feet: a prefix of idx
    k = pts.shape[1]
    scale = np.concatenate([np.full(starts[i][0].shape[0], samplers[i].scale)
                            for i in feet])
    # the others' jets in the same call as the foot points' (after them)
    uv[:k], jets, _, _ = foot_points_cm(surface, uv[:k], pts, scale, order,
                                        extra=uv[k:] if k < uv.shape[0] else None)
    if TRANSVERSAL_FROM_EDGE:
        tangent = np.concatenate([starts[i][3] for i in feet]).T.copy()
        duv[:k] = foot_velocity_cm(jets[:, :, :k], tangent).T
    return idx, uv, duv, jets


def _surface_samples(samplers, xs):
    """Face parameters, their x-derivatives and the surface jets of the samplers
    at their parameters xs: list of (uv (m_i, 2), duv (m_i, 2), jets (m_i, 6, 3))
    (:func:`_face_groups`, split per sampler)."""
    out = [None] * len(samplers)
    for idx, uv, duv, jets in _face_groups(samplers, xs):
        offs = list(itertools.accumulate((xs[i].size for i in idx), initial=0))
        rows = np.ascontiguousarray(jets.transpose(2, 0, 1))
        for i, a, b, c in zip(idx, _pieces(uv, offs), _pieces(duv, offs), _pieces(rows, offs)):
            out[i] = (a, b, c)
    return out


def sample_stacked(samplers, xs):
    """The samplers' jets C, D (unsigned), E at their parameters xs, stacked in the
    samplers' order: (sum m_i, 9) (:func:`_face_groups`, then :func:`_combine` once
    per face)."""
    sizes = [x.size for x in xs]
    offs = list(itertools.accumulate(sizes, initial=0))       # plain ints
    out = np.empty((offs[-1], 9))
    for idx, uv, duv, jets in _face_groups(samplers, xs, pcurve_derivative=False):
        continuity = {samplers[i].continuity for i in idx}
        flags = {samplers[i].geodesic for i in idx}
        geo = flags.pop() if len(flags) == 1 else np.concatenate(
            [np.full(sizes[i], samplers[i].geodesic) for i in idx])
        if idx == list(range(idx[0], idx[-1] + 1)):     # consecutive sides: one block
            rows = slice(int(offs[idx[0]]), int(offs[idx[-1] + 1]))
        else:
            rows = np.concatenate([np.arange(offs[i], offs[i + 1]) for i in idx])
        if len(continuity) > 1:                  # not from one hole: side by side
            done = 0
            for i in idx:
                sl = slice(done, done + sizes[i])
                out[offs[i]:offs[i + 1]] = _combine_cm(jets[:, :, sl], duv[sl],
                                                       samplers[i].continuity,
                                                       samplers[i].geodesic).T
                done += sizes[i]
            continue
        out[rows] = _combine_cm(jets, duv, continuity.pop(), geo).T
    return out


def _sample_sides(samplers, xs):
    """The samplers' jets at their parameters xs: list of (m_i, 9) (:func:`sample_stacked`)."""
    return _pieces(sample_stacked(samplers, xs),
                   list(itertools.accumulate((x.size for x in xs), initial=0)))
