"""Boundary jets of a hole from its neighbour faces (FreeCAD -> engine Hole).

For a hole edge ``e`` on neighbour face ``f`` with surface ``S(u, v)`` we
choose a *transversal parameterisation* ``X(t, s)`` of the neighbour near the
edge and return ``C = X(t, 0)``, ``D = X_s(t, 0)``, ``E = X_ss(t, 0)`` on
``t in [0, 1]`` running in the hole direction (see
:mod:`freecad_polarfill.hole` and :mod:`.holes`).  Two cases:

Exact (iso-line of the face's NURBS form ``B(u, v)``)
    If the pcurve is ``u = u0`` (or ``v = v0``), take ``X(t, s) =
    B(u0 + sigma s, v(t))`` with ``v(t)`` affine, so ``C = B(u0, v(t))``,
    ``D = sigma B_u(u0, v(t))``, ``E = B_uu(u0, v(t))``.  With the homogeneous
    iso-curves ``A = (a, w)``, ``A_u``, ``A_uu`` (rows of the net times the
    u-basis derivatives at ``u0``: NURBS Book eq. 4.9, linear in the net) the
    quotient rule gives the exact rational curves

        C = a / w,
        D = sigma (a_u w - a w_u) / w^2,
        E = (a_uu w^2 - 2 a_u w_u w - a w_uu w + 2 a w_u^2) / w^3,

    i.e. homogeneous curves of degree p, 2p, 3p whose numerators and weights
    are products of B-splines (Piegl & Tiller's symbolic product).  Each
    product lies in the spline space of that degree on the iso-curve's knots
    (an interior knot of multiplicity m gets multiplicity m + (q - p)); we
    obtain its coefficients by interpolation at the Greville abscissae of that
    space, which is exact (up to rounding) because the function is in the
    space.  Non-rational nets give C, D, E of degree p directly.
Fitted (any other edge)
    Along the pcurve ``(u(t), v(t))`` on the face's own surface take the
    straight transversal ``d(t) = (-v'(t), u'(t))`` in the parameter plane,
    ``X(t, s) = S(u + s d_u, v + s d_v)``, hence by the chain rule
    ``D = sigma (S_u d_u + S_v d_v)`` and
    ``E = S_uu d_u^2 + 2 S_uv d_u d_v + S_vv d_v^2``.  Samples (Part's
    ``getDN``, or the kernel surface for B-spline faces) are fitted by least
    squares (degree 5, uniform knots plus knots where the pcurve or the face's
    knot lines make the data less smooth; both ends interpolated), doubling
    the spans until the max error on the midpoints between the fitting
    samples is below ``fit_rtol`` times the data's scale (C: its bounding-box
    diagonal, D: max |D|, E: max |E| + max |D|^2 / size); the measured error
    is stored in ``Side.fit_error``.

``sigma = +-1`` makes D point into the hole: ``D . (n x C') > 0`` with ``n`` the
face's outward normal, so ``C' x D`` is along ``+n``.
"""
import numpy as np
from scipy.interpolate import BSpline

import Part  # noqa: F401

from ..errors import HoleError, PolarFillError
from ..hole import Hole, Side
from ..nurbs import Curve
from ..nurbs import basis
from ..nurbs.tolerances import FIT_RTOL, POINT_TOL
from .holes import order_hole, pcurve

#: Degree of the least-squares jet fits.
FIT_DEGREE = 5
#: Largest number of spans tried by the fit before giving up.
MAX_SPANS = 512
#: Relative spread of a pcurve coordinate under which it is an iso-line.
ISO_RTOL = 1e-12


# -- the face's NURBS form -----------------------------------------------------------
def _open_copy(bs):
    """Non-periodic copy of a Part.BSplineSurface (exact knot insertion by OCC)."""
    bs = bs.copy()
    if bs.isUPeriodic():
        bs.setUNotPeriodic()
    if bs.isVPeriodic():
        bs.setVNotPeriodic()
    return bs


def nurbs_surface(face):
    """The face's NURBS form: ``(open Part.BSplineSurface, face on it, periods)``.

    B-spline faces keep their surface and parameterisation; analytic faces go
    through ``face.toNurbs()`` (exact rational form, same topology; angular
    parameters change, iso-lines stay iso-lines).  ``periods`` = (Tu, Tv) of
    a periodic direction, else None.  None when OCC cannot convert the face.
    """
    s = face.Surface
    try:
        nface = face if isinstance(s, Part.BSplineSurface) else face.toNurbs().Faces[0]
    except Exception:  # noqa: BLE001 - OCC failures: the fit path still works
        return None
    bs = nface.Surface
    if not isinstance(bs, Part.BSplineSurface):
        return None
    u0, u1, v0, v1 = bs.bounds()
    periods = (u1 - u0 if bs.isUPeriodic() else None, v1 - v0 if bs.isVPeriodic() else None)
    return _open_copy(bs), nface, periods


def _net(bs):
    """Degrees, flat knots and homogeneous net (nu, nv, 4) of an open Part spline."""
    ku = np.repeat(bs.getUKnots(), bs.getUMultiplicities())
    kv = np.repeat(bs.getVKnots(), bs.getVMultiplicities())
    pts = np.array([[tuple(p) for p in row] for row in bs.getPoles()])
    w = np.array(bs.getWeights(), dtype=float)
    pw = np.concatenate([pts * w[..., None], w[..., None]], axis=-1)
    return bs.UDegree, bs.VDegree, ku, kv, pw


def _basis_rows(knots, p, n_ctrl, t, n):
    """Basis derivatives (NURBS Book A2.3) at t as dense rows, shape (m, n+1, n_ctrl)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    span = basis.find_span(knots, p, t, n_ctrl)
    ders = basis.basis_derivatives(knots, p, span, t, n)
    out = np.zeros((t.size, n + 1, n_ctrl))
    idx = span[:, None] - p + np.arange(p + 1)
    rows = np.arange(t.size)[:, None]
    for k in range(n + 1):
        out[rows, k, idx] = ders[:, k]
    return out


def _iso_rows(bs, direction, c0):
    """Homogeneous iso-curve nets of B, B_x, B_xx across ``direction``.

    direction "u": u = c0 fixed, curves in v; returns (p, knots, R) with
    R of shape (3, n_along, 4), R[k] = sum_i N_i^(k)(c0) Pw[i, :].
    """
    pu, pv, ku, kv, pw = _net(bs)
    if direction == "v":
        pu, pv, ku, kv, pw = pv, pu, kv, ku, pw.transpose(1, 0, 2)
    rows = _basis_rows(ku, pu, pw.shape[0], [c0], 2)[0]
    return pv, kv, np.einsum("ki,ijd->kjd", rows, pw)


# -- exact interpolation in a spline space ----------------------------------------------
def _space(p, knots, a, b, q):
    """Clamped flat knots on [0, 1] of degree q for the image of [a, b] under
    t = (x - a) / (b - a), interior multiplicities raised by q - p."""
    lo, hi = min(a, b), max(a, b)
    span = hi - lo
    inner = knots[(knots > lo + 1e-12 * span) & (knots < hi - 1e-12 * span)]
    vals, mult = np.unique(inner, return_counts=True)
    t = (vals - a) / (b - a)
    order = np.argsort(t)
    inner_t = np.repeat(t[order], mult[order] + (q - p))
    return np.concatenate([np.zeros(q + 1), inner_t, np.ones(q + 1)])


def _interpolate(flat, q, fn):
    """Coefficients of the spline of degree q on ``flat`` equal to fn (a function
    known to lie in that space) by interpolation at the Greville abscissae."""
    n = flat.size - q - 1
    g = np.array([flat[i + 1:i + q + 1].mean() for i in range(n)])
    mat = BSpline.design_matrix(g, flat, q).toarray()
    return np.linalg.solve(mat, fn(g))


def exact_jets(bs, direction, c0, a, b, sigma, continuity=2):
    """Exact C, D, E of the iso-line ``direction = c0`` of B from x = a to x = b.

    Parameters
    ----------
    bs : Part.BSplineSurface (open)
    direction : "u" or "v"
        The fixed parameter; the transversal parameter is the same one.
    c0, a, b : float
        Fixed value; start and end of the edge along the other parameter
        (b < a runs backwards).
    sigma : +1 or -1
        Sign of D (into the hole).

    Returns
    -------
    C, D, E : Curve on [0, 1] (E None if continuity < 2)
    """
    p, knots, rows = _iso_rows(bs, direction, c0)
    n_along = rows.shape[1]
    w = rows[0, :, 3]
    wmax = np.abs(w).max()
    rational = np.ptp(w) > 1e-15 * wmax or np.abs(rows[1:, :, 3]).max() > 1e-15 * wmax

    def values(tg):
        x = a + tg * (b - a)
        r = _basis_rows(knots, p, n_along, x, 0)[:, 0]
        return np.einsum("mj,kjd->kmd", r, rows)       # (3, m, 4): A, A_u, A_uu

    def make(q, fn, rat):
        flat = _space(p, knots, a, b, q)
        cpw = _interpolate(flat, q, fn)
        if rat:
            return Curve.from_homogeneous(q, flat, cpw, rational=True)
        return Curve(q, flat, cpw)

    if not rational:
        c = make(p, lambda g: values(g)[0][:, :3] / w[0], False)
        d = make(p, lambda g: sigma * values(g)[1][:, :3] / w[0], False)
        e = make(p, lambda g: values(g)[2][:, :3] / w[0], False) if continuity >= 2 else None
        return c, d, e

    def d_fn(g):
        A, Au, _ = values(g)
        num = sigma * (Au[:, :3] * A[:, 3:] - A[:, :3] * Au[:, 3:])
        return np.concatenate([num, A[:, 3:] ** 2], axis=1)

    def e_fn(g):
        A, Au, Auu = values(g)
        a3, w0, au, wu, auu, wuu = A[:, :3], A[:, 3:], Au[:, :3], Au[:, 3:], Auu[:, :3], Auu[:, 3:]
        num = auu * w0 ** 2 - 2 * au * wu * w0 - a3 * wuu * w0 + 2 * a3 * wu ** 2
        return np.concatenate([num, w0 ** 3], axis=1)

    c = make(p, lambda g: values(g)[0], True)
    d = make(2 * p, d_fn, True)
    e = make(3 * p, e_fn, True) if continuity >= 2 else None
    return c, d, e


# -- iso-line detection ----------------------------------------------------------------
def _xy(p):
    return (p.x, p.y)


def _iso_direction(pc, a, b):
    """"u" if the pcurve on [a, b] is u = const, "v" if v = const, else None."""
    kind = type(pc).__name__
    if kind.startswith("Line2d"):
        pts = np.array([_xy(pc.value(a)), _xy(pc.value(b))])
    elif kind == "BSplineCurve2d":
        pts = np.array([(q.x, q.y) for q in pc.getPoles()])
    else:
        return None
    spread = np.ptp(pts, axis=0)
    scale = max(np.abs(pts).max(), np.max(spread), 1e-300)
    if spread[0] <= ISO_RTOL * scale:
        return "u"
    if spread[1] <= ISO_RTOL * scale:
        return "v"
    return None


def _snap(x, knots, lo, hi):
    near = knots[np.argmin(np.abs(knots - x))]
    return float(near) if abs(near - x) <= 1e-9 * (hi - lo) else float(x)


def _nurbs_pcurve(pair, nface):
    """The edge's pcurve on the NURBS face, ``(pc, first, last)`` in hole order, or None.

    ``toNurbs`` keeps the topology, so the edge has the same index in
    ``nface.Edges``; the match is checked by the end points.
    """
    edge = pair.edge
    if nface is pair.face:
        pc, a, b = pcurve(edge, pair.face, pair.name)
        return (pc, a, b) if pair.sense == 1 else (pc, b, a)
    idx = [k for k, e in enumerate(pair.face.Edges) if e.isSame(edge)]
    if not idx or idx[0] >= len(nface.Edges):
        return None
    ne = nface.Edges[idx[0]]
    pc, a, b = nface.curveOnSurface(ne)
    ea, eb = edge.ParameterRange
    tol = 1e3 * POINT_TOL * max(edge.Length, 1e-300)
    same = (ne.valueAt(a) - edge.valueAt(ea)).Length <= tol and \
        (ne.valueAt(b) - edge.valueAt(eb)).Length <= tol
    rev = (ne.valueAt(a) - edge.valueAt(eb)).Length <= tol and \
        (ne.valueAt(b) - edge.valueAt(ea)).Length <= tol
    if not (same or rev):
        return None
    forward = same if pair.sense == 1 else not same
    return (pc, a, b) if forward else (pc, b, a)


def _iso_params(bs, periods, direction, pc, ta, tb):
    """Fixed value c0 and along-values (x_a, x_b) of an iso pcurve on B, or None.

    Values of a periodic direction are shifted by whole periods into B's
    domain; an edge crossing B's seam is refused (fitted instead).
    """
    fix, along = (0, 1) if direction == "u" else (1, 0)
    b = bs.bounds()
    pa, pb = _xy(pc.value(ta)), _xy(pc.value(tb))
    pm = _xy(pc.value(0.5 * (ta + tb)))
    out = []
    for axis, vals in ((fix, [pm[fix]]), (along, [pa[along], pb[along]])):
        lo, hi = b[2 * axis], b[2 * axis + 1]
        per = periods[axis]
        if per is not None:
            shift = per * np.floor((min(vals) - lo) / per + 1e-12)
            vals = [v - shift for v in vals]
        ks = np.asarray((bs.getUKnots(), bs.getVKnots())[axis])
        vals = [_snap(v, ks, lo, hi) for v in vals]
        tol = 1e-9 * (hi - lo)
        if min(vals) < lo - tol or max(vals) > hi + tol:
            return None
        out.append([min(max(v, lo), hi) for v in vals])
    (c0,), (xa, xb) = out
    return (c0, (xa, xb)) if abs(xb - xa) > 1e-12 * (b[2 * along + 1] - b[2 * along]) else None


def _try_exact(pair, continuity, cache):
    """Exact jets of an iso-line edge, or None (then the caller fits)."""
    pc, a, b = pcurve(pair.edge, pair.face, pair.name)
    if _iso_direction(pc, a, b) is None:      # iso on S <=> iso on its NURBS form
        return None
    key = pair.face.hashCode()
    if key not in cache:
        cache[key] = nurbs_surface(pair.face)
    if cache[key] is None:
        return None
    bs, nface, periods = cache[key]
    got = _nurbs_pcurve(pair, nface)
    if got is None:
        return None
    pcn, ta, tb = got
    direction = _iso_direction(pcn, min(ta, tb), max(ta, tb))
    if direction is None:
        return None
    got = _iso_params(bs, periods, direction, pcn, ta, tb)
    if got is None:
        return None
    c0, (xa, xb) = got
    c, d, e = exact_jets(bs, direction, c0, xa, xb, 1.0, continuity)
    ea, eb = pair.edge.ParameterRange
    ref = np.array([tuple(pair.edge.valueAt(t)) for t in ((ea, eb) if pair.sense == 1 else (eb, ea))])
    if np.abs(c(np.array([0.0, 1.0])) - ref).max() > 1e3 * POINT_TOL * max(pair.edge.Length, 1.0):
        return None
    if _sigma(pair, pc, 0.5 * (a + b), c, d) < 0:
        d = d.with_cpw(d.cpw * np.r_[-np.ones(3), 1.0])
    return c, d, e


def _normal(pair, pc, t):
    uv = pc.value(t)
    n = np.array(tuple(pair.face.normalAt(uv.x, uv.y)))
    return -n if pair.flipped else n


def _sigma(pair, pc, t_mid, c, d):
    """+1 if D already points into the hole at the middle of the side, else -1."""
    jet_c = c.evaluate([0.5], 1)[0, 1]
    n = _normal(pair, pc, t_mid)
    return 1.0 if np.dot(d([0.5])[0], np.cross(n, jet_c)) > 0 else -1.0


# -- fitted jets -----------------------------------------------------------------------
class _PCurve:
    """A pcurve (Geom2d) on [a, b]: points, exact derivatives, low-continuity breaks.

    Lines are evaluated in closed form, B-splines through the kernel (exact,
    vectorised), anything else by 4th-order central differences of ``value``.
    """

    def __init__(self, pc, a, b):
        self.pc, self.a, self.b = pc, a, b
        self.kind = type(pc).__name__
        self.curve = None
        if self.kind == "BSplineCurve2d":
            bc = pc.copy()
            if bc.isPeriodic():
                bc.setNotPeriodic()
            flat = np.repeat(bc.getKnots(), bc.getMultiplicities())
            pts = np.array([_xy(q) for q in bc.getPoles()])
            w = np.array(bc.getWeights(), dtype=float)
            self.curve = Curve(bc.Degree, flat, pts, w if bc.isRational() else None)

    def evaluate(self, t):
        """Points and first derivatives at edge parameters t, each (m, 2)."""
        if self.curve is not None:
            jet = self.curve.evaluate(t, 1)
            return jet[:, 0], jet[:, 1]
        if self.kind.startswith("Line2d"):
            p0, p1 = np.array(_xy(self.pc.value(self.a))), np.array(_xy(self.pc.value(self.b)))
            d = (p1 - p0) / (self.b - self.a)
            return p0 + (t - self.a)[:, None] * d, np.tile(d, (t.size, 1))
        h = 1e-4 * (self.b - self.a)

        def val(x):
            return np.array([_xy(self.pc.value(float(y))) for y in x])
        dp = (val(t - 2 * h) - 8 * val(t - h) + 8 * val(t + h) - val(t + 2 * h)) / (12 * h)
        return val(t), dp

    def breaks(self):
        """Interior knots of a B-spline pcurve and their continuity C^k: [(t, k)]."""
        if self.curve is None:
            return []
        ks, ms = self.pc.getKnots(), self.pc.getMultiplicities()
        p = self.pc.Degree
        return [(k, p - m) for k, m in zip(ks, ms) if self.a < k < self.b and p - m < FIT_DEGREE + 1]


def _surface_evaluator(face):
    """Function uv (m, 2) -> S, S_u, S_v, S_uu, S_uv, S_vv, shape (m, 6, 3).

    B-spline faces: the kernel surface (exact, vectorised); others: Part getDN.
    """
    s = face.Surface
    if isinstance(s, Part.BSplineSurface):
        from .convert import surface_from_part
        surf = surface_from_part(s)

        def ders(uv):
            d = surf.derivatives(uv[:, 0], uv[:, 1], 2)
            return np.stack([d[:, 0, 0], d[:, 1, 0], d[:, 0, 1], d[:, 2, 0], d[:, 1, 1],
                             d[:, 0, 2]], axis=1)
        return ders

    def ders_part(uv):
        out = np.empty((uv.shape[0], 6, 3))
        for i, (u, v) in enumerate(uv):
            out[i] = (tuple(s.value(u, v)), tuple(s.getDN(u, v, 1, 0)), tuple(s.getDN(u, v, 0, 1)),
                      tuple(s.getDN(u, v, 2, 0)), tuple(s.getDN(u, v, 1, 1)),
                      tuple(s.getDN(u, v, 0, 2)))
        return out
    return ders_part


def _surface_breaks(face):
    """Knot lines of a B-spline face: [(axis, value, continuity of S)]."""
    s = face.Surface
    if not isinstance(s, Part.BSplineSurface):
        return []
    out = []
    for axis, ks, ms, p in ((0, s.getUKnots(), s.getUMultiplicities(), s.UDegree),
                            (1, s.getVKnots(), s.getVMultiplicities(), s.VDegree)):
        out += [(axis, k, p - m) for k, m in zip(ks[1:-1], ms[1:-1])]
    return out


class _Sampler:
    """Jets of one side at normalised parameters x in [0, 1] (module docstring)."""

    def __init__(self, pair, continuity):
        pc, a, b = pcurve(pair.edge, pair.face, pair.name)
        self.pcurve = _PCurve(pc, a, b)
        self.t0, self.t1 = (a, b) if pair.sense == 1 else (b, a)
        self.surface = _surface_evaluator(pair.face)
        self.face, self.continuity = pair.face, continuity

    def edge_param(self, x):
        return self.t0 + np.asarray(x, dtype=float) * (self.t1 - self.t0)

    def __call__(self, x):
        """C, D (unsigned), E stacked, shape (m, 9)."""
        uv, duv = self.pcurve.evaluate(self.edge_param(x))
        duv = duv * (self.t1 - self.t0)                   # d/dx
        du, dv = -duv[:, 1], duv[:, 0]
        d = self.surface(uv)
        out = np.zeros((uv.shape[0], 9))
        out[:, 0:3] = d[:, 0]
        out[:, 3:6] = d[:, 1] * du[:, None] + d[:, 2] * dv[:, None]
        if self.continuity >= 2:
            out[:, 6:9] = (d[:, 3] * (du ** 2)[:, None] + 2 * d[:, 4] * (du * dv)[:, None]
                           + d[:, 5] * (dv ** 2)[:, None])
        return out

    def breaks(self):
        """Parameters x in (0, 1) where the jets lose smoothness, with C^k of E: [(x, k)]."""
        span = self.t1 - self.t0
        out = [((t - self.t0) / span, k - 1) for t, k in self.pcurve.breaks()]
        lines = _surface_breaks(self.face)
        if lines:
            x = np.linspace(0.0, 1.0, 257)
            uv = self.pcurve.evaluate(self.edge_param(x))[0]
            lo, axes, values, ks = [], [], [], []
            for axis, value, k in lines:
                f = uv[:, axis] - value
                hit = np.nonzero(f[:-1] * f[1:] < 0)[0]
                lo += list(x[hit] - f[hit] * (x[hit + 1] - x[hit]) / (f[hit + 1] - f[hit]))
                axes += [axis] * hit.size
                values += [value] * hit.size
                ks += [k - 2] * hit.size
            if lo:
                roots = self._newton(np.array(lo), np.array(axes), np.array(values))
                out += list(zip(roots, ks))
        return [(x, k) for x, k in out if 1e-9 < x < 1 - 1e-9 and k < FIT_DEGREE]

    def _newton(self, x, axes, values, steps=6):
        """Newton's method for pcurve(x)[axis] = value, vectorised over the crossings."""
        rows = np.arange(x.size)
        span = self.t1 - self.t0
        for _ in range(steps):
            uv, duv = self.pcurve.evaluate(self.edge_param(x))
            f, df = uv[rows, axes] - values, duv[rows, axes] * span
            x = np.clip(x - f / np.where(df == 0, 1.0, df), 0.0, 1.0)
        return x


def _fit_knots(spans, breaks):
    """Clamped degree-FIT_DEGREE knots on [0, 1]: uniform spans plus the breaks.

    A break where E is C^k gets multiplicity FIT_DEGREE - max(k, 0) (C^k fit)."""
    k = FIT_DEGREE
    uni = np.linspace(0.0, 1.0, spans + 1)[1:-1]
    bx = np.array([b for b, _ in breaks])
    if bx.size:
        uni = uni[np.min(np.abs(uni[:, None] - bx[None, :]), axis=1) > 0.25 / spans]
    inner = list(uni) + [b for b, c in breaks for _ in range(k - max(c, 0))]
    return np.r_[np.zeros(k + 1), np.sort(inner), np.ones(k + 1)]


def _samples(knots):
    """Fitting and check parameters: 2 (FIT_DEGREE + 1) sub-steps per knot interval
    (enough fitting samples even where the knot has multiplicity FIT_DEGREE)."""
    br = np.unique(knots)
    m = 2 * (FIT_DEGREE + 1)
    x = np.concatenate([np.linspace(a, b, m + 1)[:-1] for a, b in zip(br[:-1], br[1:])] + [[1.0]])
    return x[0::2], x[1::2]


def _lsq_fit(x, y, knots, k):
    """Least-squares B-spline (QR, ``numpy.linalg.lstsq``) interpolating both ends.

    The clamped ends make ``c_0 = y(0)`` and ``c_{n-1} = y(1)``, so the corners
    of the hole are kept exactly; the inner coefficients solve the reduced
    least-squares problem.
    """
    a = BSpline.design_matrix(x, knots, k).toarray()
    c = np.zeros((a.shape[1], y.shape[1]))
    c[0], c[-1] = y[0], y[-1]
    rhs = y - a[:, :1] @ c[:1] - a[:, -1:] @ c[-1:]
    c[1:-1] = np.linalg.lstsq(a[:, 1:-1], rhs, rcond=None)[0]
    return BSpline(knots, c, k)


def _tolerances(y, fit_rtol):
    size = max(np.linalg.norm(np.ptp(y[:, 0:3], axis=0)), 1e-300)
    dmax = np.linalg.norm(y[:, 3:6], axis=1).max()
    emax = np.linalg.norm(y[:, 6:9], axis=1).max()
    return fit_rtol * np.array([size, dmax, emax + dmax ** 2 / size])


def sample_jets(pair, x, continuity=2):
    """Sampled C, D (unsigned), E at normalised parameters x in [0, 1], shape (m, 9)."""
    return _Sampler(pair, continuity)(np.asarray(x, dtype=float))


def fit_jets(pair, continuity=2, fit_rtol=FIT_RTOL):
    """Least-squares jets of a side, refined until the fit tolerance is met.

    Returns
    -------
    C, D, E : Curve on [0, 1] (E None if continuity < 2)
    errors : ndarray, shape (3,)
        Max errors of C, D, E on the check samples (model units).
    """
    k = FIT_DEGREE
    sampler = _Sampler(pair, continuity)
    breaks = sampler.breaks()
    spans = 4
    while spans <= MAX_SPANS:
        knots = _fit_knots(spans, breaks)
        xf, xc = _samples(knots)
        y = sampler(np.concatenate([xf, xc]))
        yf, yc = y[:xf.size], y[xf.size:]
        spl = _lsq_fit(xf, yf, knots, k)
        err = np.linalg.norm((spl(xc) - yc).reshape(-1, 3, 3), axis=2).max(axis=0)
        tol = _tolerances(y, fit_rtol)
        if np.all(err <= tol):
            break
        spans *= 2
    else:
        raise HoleError(f"the jets of {pair.name} could not be fitted to the tolerance"
                        f" (errors {err.tolist()} > {tol.tolist()}); raise fit_rtol")
    c = Curve(k, spl.t, spl.c[:, 0:3])
    d = Curve(k, spl.t, spl.c[:, 3:6])
    e = Curve(k, spl.t, spl.c[:, 6:9]) if continuity >= 2 else None
    pc, a, b = pcurve(pair.edge, pair.face, pair.name)
    if _sigma(pair, pc, 0.5 * (a + b), c, d) < 0:
        d = Curve(k, spl.t, -spl.c[:, 3:6])
    return c, d, e, err


# -- the hole -----------------------------------------------------------------------
def side_jets(pair, continuity=2, fit_rtol=FIT_RTOL, cache=None):
    """The engine Side of one oriented HolePair (exact where possible)."""
    cache = {} if cache is None else cache
    got = _try_exact(pair, continuity, cache)
    if got is not None:
        return Side(*got, name=pair.name, exact=True, fit_error=np.zeros(3))
    c, d, e, err = fit_jets(pair, continuity, fit_rtol)
    return Side(c, d, e, name=pair.name, exact=False, fit_error=err)


def engine_hole(pairs, continuity=2, fit_rtol=FIT_RTOL):
    """Engine :class:`~freecad_polarfill.hole.Hole` from (Part.Edge, Part.Face) pairs.

    Parameters
    ----------
    pairs : sequence of (Part.Edge, Part.Face)
        In any order and orientation (ordered by :func:`.holes.order_hole`).
    continuity : 1 or 2
        2 also extracts the second derivatives E.
    fit_rtol : float
        Tolerance of fitted jets relative to the data's scale.
    """
    if continuity not in (1, 2):
        raise PolarFillError(f"continuity must be 1 or 2, got {continuity!r}")
    if not fit_rtol > 0:
        raise PolarFillError(f"fit_rtol must be positive, got {fit_rtol!r}")
    cache = {}
    sides = [side_jets(p, continuity, fit_rtol, cache) for p in order_hole(pairs)]
    return Hole(sides)


def corner_report(hole):
    """Corner figures: normals' angles (degrees) and gaps, one per corner."""
    corners = hole.corners() if hole.n > 1 else []
    angles = [c.angle_deg for c in corners]
    return {
        "corner_angles_deg": angles,
        "corner_angle_max_deg": max(angles, default=0.0),
        "corner_gaps": [c.gap for c in corners],
        "jets_exact": [s.exact for s in hole.sides],
        "jets_fit_error": max((float(np.max(s.fit_error)) for s in hole.sides), default=0.0),
    }
