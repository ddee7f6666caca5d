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
    ``E = S_uu d_u^2 + 2 S_uv d_u d_v + S_vv d_v^2``.  Where the pcurve
    crosses a knot line of a B-spline face on which S is only C^1 (OCC's
    rational sphere and ellipsoid at the equator: two 90-degree arcs) this E
    jumps; the jump is tangential where the surface is curvature continuous,
    so such a side takes the *geodesic* transversal instead, whose E is the
    normal part ``(E . n) n = II(D, D) n`` (the tangential part of E is free
    for G2).  Samples (closed forms for analytic faces, scipy's de Boor on the
    net for B-spline faces, Part's ``getDN`` otherwise; one vectorised call
    per face and round for all its sides) are fitted by least squares
    (degree 5, uniform knots plus knots where the pcurve or the face's knot
    lines make the data less smooth; both ends interpolated), refining the
    knots where the fit misses (equidistributed knot density from the h^6
    error law) until the max error on the midpoints between the fitting
    samples is below ``fit_rtol`` times the data's scale (C: its bounding-box
    diagonal, D: max |D|, E: max |E| + max |D|^2 / size); the measured error
    is stored in ``Side.fit_error``.

``sigma = +-1`` makes D point into the hole: ``D . (n x C') > 0`` with ``n`` the
face's outward normal, so ``C' x D`` is along ``+n``.
"""
import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import solve_banded, solveh_banded
from scipy.sparse import csr_matrix

try:  # scipy's compiled design-matrix routine (private; see _design_rows)
    from scipy.interpolate import _bspl
except ImportError:  # pragma: no cover - other scipy versions
    _bspl = None

import Part  # noqa: F401

from ..errors import HoleError, PolarFillError
from ..hole import Hole, Side
from ..nurbs import Curve
from ..nurbs.tolerances import FIT_RTOL, POINT_TOL
from .analytic import ANALYTIC_KINDS, JET_K, JET_L, Analytic
from .holes import order_hole, pcurve

#: Degree of the least-squares jet fits.
FIT_DEGREE = 5
#: Largest number of knot intervals tried by the fit before giving up.
MAX_SPANS = 512
#: Uniform spans of the first fit (refined locally where the error is too big).
FIRST_SPANS = 12
#: Knot density factor on top of the h^(p+1) error law when refining a fit.
REFINE_SAFETY = 1.5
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
    """Basis derivatives N_i^(k)(t), k <= n, as dense rows, shape (m, n+1, n_ctrl).

    Evaluated by scipy's compiled de Boor recursion (a B-spline with the
    identity as coefficients), which for high degrees is much faster than a
    Python-level A2.3; the result is the same (NURBS Book eq. 2.9).
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    spl = BSpline(np.asarray(knots, dtype=float), np.eye(n_ctrl), p)
    return np.stack([spl(t, k) if k <= p else np.zeros((t.size, n_ctrl))
                     for k in range(n + 1)], axis=1)




def _quotient2(hom):
    """Derivatives of x = a / w from those of (a, w) in two variables (NURBS Book eq. 4.20).

    hom : (m, 6, 4), the homogeneous S, S_u, S_v, S_uu, S_uv, S_vv.
    Returns (m, 6, 3): the same for the rational surface.
    """
    a, w = hom[:, :, :3], hom[:, :, 3:]
    iw = 1.0 / w[:, 0]
    out = np.empty(a.shape)
    s = out[:, 0] = a[:, 0] * iw
    su = out[:, 1] = (a[:, 1] - w[:, 1] * s) * iw
    sv = out[:, 2] = (a[:, 2] - w[:, 2] * s) * iw
    out[:, 3] = (a[:, 3] - 2 * w[:, 1] * su - w[:, 3] * s) * iw
    out[:, 4] = (a[:, 4] - w[:, 1] * sv - w[:, 2] * su - w[:, 4] * s) * iw
    out[:, 5] = (a[:, 5] - 2 * w[:, 2] * sv - w[:, 5] * s) * iw
    return out


class _NetEvaluator:
    """S and its derivatives to order 2 on a Part.BSplineSurface, vectorised.

    uv (m, 2) -> (m, 6, 3) (S, S_u, S_v, S_uu, S_uv, S_vv).  The homogeneous
    net is a spline in u whose coefficients are its rows (nv * 4 numbers), so
    scipy's compiled de Boor gives A_k(u) = sum_i N_i^(k)(u) Pw[i] (m, nv, 4)
    for k <= 2 in one call each; these are contracted with the v-basis rows
    (:func:`_basis_rows`, NURBS Book eq. 3.17 / A3.6 by matmul), then the
    quotient rule (eq. 4.20).  Periodic directions are wrapped into the open
    copy's domain.  The scipy splines are built once.
    """

    def __init__(self, bs):
        self.bounds = bs.bounds()
        self.periodic = (bs.isUPeriodic(), bs.isVPeriodic())
        pu, self.pv, ku, self.kv, pw = _net(_open_copy(bs))
        self.nv = pw.shape[1]
        self.rational = bool(np.ptp(pw[..., 3]) > 0)
        self.rows_u = BSpline(ku, pw.reshape(pw.shape[0], -1), pu)
        self.basis_v = BSpline(self.kv, np.eye(self.nv), self.pv)

    def __call__(self, uv):
        uv = np.array(uv, dtype=float)
        for axis in (0, 1):
            if self.periodic[axis]:
                lo, hi = self.bounds[2 * axis], self.bounds[2 * axis + 1]
                uv[:, axis] = lo + np.mod(uv[:, axis] - lo, hi - lo)
        m = uv.shape[0]
        zero = np.zeros((m, self.nv))
        rv = np.stack([self.basis_v(uv[:, 1], l) if l <= self.pv else zero for l in range(3)],
                      axis=1)                                             # (m, 3, nv)
        au = np.empty((m, self.nv, 3, 4))                                 # A_k(u), k <= 2
        for k in range(3):
            au[:, :, k] = (self.rows_u(uv[:, 0], k) if k <= self.rows_u.k
                           else np.zeros((m, self.nv * 4))).reshape(m, self.nv, 4)
        both = np.matmul(rv, au.reshape(m, self.nv, 12)).reshape(m, 3, 3, 4)   # [m, l, k]
        hom = both[:, JET_L, JET_K]                                     # (m, 6, 4)
        if not self.rational:                                  # weights 1: no quotient
            return hom[:, :, :3]
        return _quotient2(hom)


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


def banded_solve(mat, rhs):
    """Solve ``mat x = rhs`` for a banded square ``mat`` (dense storage), shape (n, n).

    LAPACK's banded LU (``gbsv`` through :func:`scipy.linalg.solve_banded`).
    Besides being O(n) for the B-spline systems here, it avoids OpenBLAS's
    threaded dense LU, which costs milliseconds even for a 2 x 2 system when
    the cores are busy.
    """
    n = mat.shape[0]
    i, j = np.nonzero(mat)
    lo, up = max(int((i - j).max(initial=0)), 0), max(int((j - i).max(initial=0)), 0)
    ab = np.zeros((lo + up + 1, n))
    ab[up + i - j, j] = mat[i, j]
    return solve_banded((lo, up), ab, rhs, check_finite=False)


def _interpolate(flat, q, fn):
    """Coefficients of the spline of degree q on ``flat`` equal to fn (a function
    known to lie in that space) by interpolation at the Greville abscissae
    (the collocation matrix is banded: :func:`banded_solve`)."""
    n = flat.size - q - 1
    g = np.lib.stride_tricks.sliding_window_view(flat[1:n + q], q).mean(axis=1)
    mat = BSpline.design_matrix(g, flat, q).toarray()
    return banded_solve(mat, fn(g))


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


def _check_ends(pair, c):
    """True if C starts and ends at the side's edge end points.

    C is clamped on [0, 1], so its ends are its first and last control points."""
    ref = pair.endpoints()
    ends = c.cpw[[0, -1], :3] / c.cpw[[0, -1], 3:]
    return np.abs(ends - ref).max() <= 1e3 * POINT_TOL * max(pair.edge.Length, 1.0)


def _into_hole(pair, uv, tangent, d):
    """+1.0 if the vector d points into the hole at the face point uv, else -1.0.

    tangent: the boundary's tangent in hole order there; into the hole means
    d . (n x tangent) > 0 with n the face's outward normal (pure float
    arithmetic: this runs once per side)."""
    n = pair.face.normalAt(float(uv[0]), float(uv[1]))
    s = -1.0 if pair.flipped else 1.0
    t0, t1, t2 = (float(x) for x in tangent)
    cross = (n.y * t2 - n.z * t1, n.z * t0 - n.x * t2, n.x * t1 - n.y * t0)
    return 1.0 if s * sum(a * float(b) for a, b in zip(cross, d)) > 0 else -1.0


def _signed(pair, pc, a, b, c, d):
    """D made to point into the hole (flip the Cartesian part of its homogeneous points)."""
    if _sigma(pair, pc, 0.5 * (a + b), c, d) < 0:
        d = d.with_cpw(d.cpw * np.r_[-np.ones(3), 1.0])
    return d


def _analytic_exact(pair, continuity, pc, a, b, direction, cache):
    """Exact jets of an iso-line edge of an analytic face (:meth:`Analytic.iso_jets`)."""
    key = ("analytic", pair.face.hashCode())
    if key not in cache:
        cache[key] = Analytic.of(pair.face.Surface)
    surf = cache[key]
    ta, tb = (a, b) if pair.sense == 1 else (b, a)
    pa, pb, pm = (_xy(pc.value(t)) for t in (ta, tb, 0.5 * (a + b)))
    fix = 0 if direction == "u" else 1
    uu, vv = np.array([pm[0]]), np.array([pm[1]])
    s_fix = surf.derivative(uu, vv, 1 - fix, fix)[0]          # d S / d(fixed parameter)
    s_along = surf.derivative(uu, vv, fix, 1 - fix)[0]
    tangent = s_along * np.sign(pb[1 - fix] - pa[1 - fix])
    sigma = _into_hole(pair, pm, tangent, s_fix)
    jets3 = surf.iso_jets(direction, pm[fix], pa[1 - fix], pb[1 - fix], continuity, sigma)
    if not _check_ends(pair, jets3[0]):
        return None
    return jets3[0], jets3[1], (jets3[2] if continuity >= 2 else None)


def _try_exact(pair, continuity, cache, pcd=None):
    """Exact jets of an iso-line edge, or None (then the caller fits).

    pcd: the edge's ``pcurve`` triple, if already known."""
    pc, a, b = pcurve(pair.edge, pair.face, pair.name) if pcd is None else pcd
    direction = _iso_direction(pc, a, b)
    if direction is None:                     # iso on S <=> iso on its NURBS form
        return None
    if type(pair.face.Surface).__name__ in ANALYTIC_KINDS:
        return _analytic_exact(pair, continuity, pc, a, b, direction, cache)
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
    if not _check_ends(pair, c):
        return None
    return c, _signed(pair, pc, a, b, c, d), e


def _sigma(pair, pc, t_mid, c, d):
    """+1 if D already points into the hole at the middle of the side, else -1."""
    jet_c = c.evaluate([0.5], 1)[0, 1]
    return _into_hole(pair, _xy(pc.value(t_mid)), jet_c, d([0.5])[0])


# -- fitted jets -----------------------------------------------------------------------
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

    def breaks(self):
        """Interior knots of a B-spline pcurve and their continuity C^k: [(t, k)]."""
        if self.spline is None:
            return []
        ks, ms = self.pc.getKnots(), self.pc.getMultiplicities()
        p = self.pc.Degree
        return [(k, p - m) for k, m in zip(ks, ms)
                if self.a < k < self.b and p - m < FIT_DEGREE + 1]


def _surface_evaluator(face):
    """Function uv (m, 2) -> S, S_u, S_v, S_uu, S_uv, S_vv, shape (m, 6, 3).

    B-spline faces: :class:`_NetEvaluator`; planes, cylinders, cones, spheres
    and tori: :class:`Analytic` (both exact and vectorised); others: Part
    getDN point by point.
    """
    s = face.Surface
    if isinstance(s, Part.BSplineSurface):
        return _NetEvaluator(s)
    analytic = Analytic.of(s)
    if analytic is not None:
        return analytic.jets

    def ders_part(uv):
        out = np.empty((uv.shape[0], 6, 3))
        for i, (u, v) in enumerate(uv):
            out[i] = (tuple(s.value(u, v)), tuple(s.getDN(u, v, 1, 0)), tuple(s.getDN(u, v, 0, 1)),
                      tuple(s.getDN(u, v, 2, 0)), tuple(s.getDN(u, v, 1, 1)),
                      tuple(s.getDN(u, v, 0, 2)))
        return out
    return ders_part


def _normal_part(e, su, sv):
    """(e . n) n with n = S_u x S_v / |S_u x S_v|, all shapes (m, 3).

    The second derivative of the geodesic transversal X(t, s) = exp_C(t)(s D(t))
    (its acceleration is normal to the surface): E . n = II(D, D) is kept,
    the tangential part, which is free for G2 (DESIGN), is dropped.
    """
    n = np.cross(su, sv)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return np.einsum("md,md->m", e, n)[:, None] * n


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
    """Jets of one side at normalised parameters x in [0, 1] (module docstring).

    ``cache`` (dict) shares the face's evaluator and knot lines between the
    sides on one face; ``pcd`` is the edge's ``pcurve`` triple if known.
    """

    def __init__(self, pair, continuity, cache=None, pcd=None):
        pc, a, b = pcurve(pair.edge, pair.face, pair.name) if pcd is None else pcd
        self.pcurve = _PCurve(pc, a, b)
        self.t0, self.t1 = (a, b) if pair.sense == 1 else (b, a)
        cache = {} if cache is None else cache
        key = ("evaluator", pair.face.hashCode())
        if key not in cache:
            cache[key] = (_surface_evaluator(pair.face), _surface_breaks(pair.face))
        self.surface, self.lines = cache[key]
        self.face, self.continuity = pair.face, continuity
        self._breaks, crossings = self._find_breaks()
        # A knot line where S is only C^1 (E in C^(k - 2), k - 2 < 0) makes the
        # chain-rule E jump; the jump is tangential where the surface is curvature
        # continuous (OCC's rational sphere / ellipsoid: C^1 arcs at the equator),
        # so such sides take the geodesic E (:func:`_normal_part`), continuous there.
        self.geodesic = continuity >= 2 and any(k < 0 for _, k in crossings)

    def edge_param(self, x):
        return self.t0 + np.asarray(x, dtype=float) * (self.t1 - self.t0)

    def sigma(self, pair, cache):
        """+1.0 if the sampled D points into the hole, else -1.0.

        With (d_u, d_v) = (-v', u'), C' x D = (S_u x S_v)(u'^2 + v'^2), so D
        points into the hole (``D . (n x C') > 0``) iff the face's outward
        normal n agrees with S_u x S_v: one check per face (cached), at the
        middle of the first side on it."""
        key = ("sigma", pair.face.hashCode(), pair.face.Orientation, pair.flipped)
        if key not in cache:
            x = np.array([0.5, 0.3, 0.7])          # the others if the middle is singular
            uv = self.pcurve.evaluate(self.edge_param(x))[0]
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
        uv, duv = self.pcurve.evaluate(self.edge_param(x))
        return uv, duv * (self.t1 - self.t0)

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

    def _find_breaks(self):
        """Breaks of the pcurve and crossings of the face's knot lines: two [(x, k)]."""
        span = self.t1 - self.t0
        out = [((t - self.t0) / span, k - 1) for t, k in self.pcurve.breaks()]
        crossings = []
        if self.lines:                        # sign changes of pcurve - line, all lines at once
            axes, values, ks = (np.array(c) for c in zip(*self.lines))
            x = np.linspace(0.0, 1.0, 257)
            uv = self.pcurve.evaluate(self.edge_param(x))[0]
            f = uv[:, axes] - values                                      # (257, lines)
            i, j = np.nonzero(f[:-1] * f[1:] < 0)
            if i.size:
                lo = x[i] - f[i, j] * (x[i + 1] - x[i]) / (f[i + 1, j] - f[i, j])
                roots = self._newton(lo, axes[j], values[j])
                crossings = [(r, k - 2) for r, k in zip(roots.tolist(), ks[j].tolist())
                             if 1e-9 < r < 1 - 1e-9]
        out += crossings
        return [(x, k) for x, k in out if 1e-9 < x < 1 - 1e-9 and k < FIT_DEGREE], crossings

    def _newton(self, x, axes, values, steps=6):
        """Newton's method for pcurve(x)[axis] = value, vectorised over the crossings
        (stops when every step is below 1e-13: quadratic convergence from the
        secant start on 256 intervals takes two or three steps)."""
        rows = np.arange(x.size)
        span = self.t1 - self.t0
        for _ in range(steps):
            uv, duv = self.pcurve.evaluate(self.edge_param(x))
            f, df = uv[rows, axes] - values, duv[rows, axes] * span
            step = f / np.where(df == 0, 1.0, df)
            x = np.minimum(np.maximum(x - step, 0.0), 1.0)
            if np.abs(step).max() < 1e-13:
                break
        return x


def _with_breaks(simple, breaks):
    """Clamped degree-FIT_DEGREE knots on [0, 1]: the simple knots ``simple``
    (sorted, in (0, 1)) plus the breaks.

    A break where E is C^k gets multiplicity FIT_DEGREE - max(k, 0) (C^k fit);
    simple knots closer to a break than a quarter of their spacing are dropped."""
    k = FIT_DEGREE
    if breaks:
        bx = np.array([b for b, _ in breaks])
        spacing = np.diff(np.concatenate([[0.0], simple, [1.0]]))
        gap = 0.25 * np.minimum(spacing[:-1], spacing[1:])
        simple = simple[np.min(np.abs(simple[:, None] - bx[None, :]), axis=1) > gap]
        simple = np.sort(np.concatenate([simple, np.repeat(bx, [k - max(c, 0)
                                                                for _, c in breaks])]))
    return np.concatenate([np.zeros(k + 1), simple, np.ones(k + 1)])


def _fit_knots(spans, breaks):
    """First knots: ``spans`` uniform spans plus the breaks (:func:`_with_breaks`)."""
    return _with_breaks(np.linspace(0.0, 1.0, spans + 1)[1:-1], breaks)


def _refine_knots(knots, xc, ratio, breaks=()):
    """New knots where the check error exceeds the tolerance (de Boor's
    equidistribution of the knot density).

    ``ratio`` (m,) is error / tolerance at the check parameters ``xc``.  The
    error of a degree-p least-squares fit falls like h^(p+1), so an interval
    with worst ratio r > 1 needs f = REFINE_SAFETY r^(1/(p+1)) times as many knots
    (f = 1 elsewhere).  The new simple knots equidistribute that density (the
    inverse of its piecewise linear integral at integer levels), so the
    refinement is not restricted to whole subdivisions (8 uniform spans that
    need 12 get 12, not 16); the breaks are added back (:func:`_with_breaks`).
    """
    br = np.unique(knots)
    cell = np.minimum(np.maximum(np.searchsorted(br, xc, side="right") - 1, 0), br.size - 2)
    worst = np.zeros(br.size - 1)
    used, start = np.unique(cell, return_index=True)          # cell is sorted (xc is)
    worst[used] = np.maximum.reduceat(ratio, start)
    density = np.where(worst > 1.0, REFINE_SAFETY * worst ** (1.0 / (FIT_DEGREE + 1)), 1.0)
    cum = np.concatenate([[0.0], np.cumsum(density)])
    total = max(int(np.ceil(cum[-1] - 1e-9)), br.size)          # at least one more span
    simple = np.interp(np.arange(1, total) * (cum[-1] / total), cum, br)
    return _with_breaks(simple, breaks)


def _grid(knots):
    """Sample parameters, 2 (FIT_DEGREE + 1) sub-steps per knot interval and 1.0:
    the even ones are fitted, the odd ones check the fit (enough fitting
    samples even where the knot has multiplicity FIT_DEGREE)."""
    br = np.unique(knots)
    m = 2 * (FIT_DEGREE + 1)
    x = (br[:-1, None] + (np.arange(m) / m)[None, :] * np.diff(br)[:, None]).ravel()
    return np.append(x, 1.0)


def _design_rows(z, knots):
    """Non-zero basis values of degree FIT_DEGREE at z: values (m, k + 1) and the
    index of the first of them (m,) (NURBS Book A2.1 + A2.2 in scipy's compiled
    de Boor).

    scipy's ``BSpline.design_matrix`` runs a Python ``min``/``max`` over z before
    its compiled routine; that routine is called directly where it exists, the
    public function otherwise (same numbers)."""
    k = FIT_DEGREE
    z = np.ascontiguousarray(z, dtype=float)
    try:
        data, idx = _bspl._make_design_matrix(z, knots, k, False,
                                              np.empty(z.size * (k + 1), dtype=np.int32))
    except (AttributeError, TypeError, ValueError):
        mat = BSpline.design_matrix(z, knots, k)
        data, idx = mat.data, mat.indices
    return np.asarray(data).reshape(-1, k + 1), np.asarray(idx).reshape(-1, k + 1)[:, 0]


class _Batch:
    """The fits of several sides as one least-squares problem.

    Side i's coefficients get the indices ``off[i] .. off[i + 1] - 1`` of one
    unknown vector; no basis function is shared between sides, so the normal
    equations are block diagonal, banded of half bandwidth FIT_DEGREE, and one
    banded Cholesky solves all sides.  (Each side keeps its own knots on
    [0, 1]: shifting them into one joined knot vector would round nearly
    equal knots together.)
    """

    def __init__(self, knots):
        self.knots = knots
        self.n = np.array([kn.size - FIT_DEGREE - 1 for kn in knots])
        self.off = np.concatenate([[0], np.cumsum(self.n)])

    def _rows(self, zs):
        """Basis values (m, k + 1) and global index of the first (m,) at the
        parameters zs (one array per side), stacked (:func:`_design_rows`)."""
        rows = [_design_rows(z, kn) for z, kn in zip(zs, self.knots)]
        return (np.concatenate([r[0] for r in rows]),
                np.concatenate([r[1] + o for r, o in zip(rows, self.off)]))

    def _normal_band(self, data, base):
        """Upper band (k + 1, N) of A^T A from the rows' basis values (bincount per diagonal)."""
        k, size = FIT_DEGREE, int(self.off[-1])
        ab = np.empty((k + 1, size))
        for d in range(k + 1):
            cols = base[:, None] + np.arange(d, k + 1)
            ab[k - d] = np.bincount(cols.ravel(), (data[:, :k + 1 - d] * data[:, d:]).ravel(),
                                    size)
        return ab

    def fit(self, xs, ys):
        """Least squares on the even samples, both ends interpolated; errors on the odd ones.

        Parameters
        ----------
        xs, ys : lists of (m_i,) and (m_i, 9)
            Per side: parameters from :func:`_grid` (0 and 1 at the ends) and samples.

        Returns
        -------
        coefs : list of (n_i, 9)
        errors : list of (m_i // 2, 3), the check errors of C, D, E.
        """
        k, size = FIT_DEGREE, int(self.off[-1])
        yf = np.concatenate([y[2:-1:2] for y in ys])
        first, last = self.off[:-1], self.off[1:] - 1
        c_first, c_last = np.array([y[0] for y in ys]), np.array([y[-1] for y in ys])
        data, base = self._rows([x[2:-1:2] for x in xs])
        ab = self._normal_band(data, base)
        a = csr_matrix((data.ravel(), (base[:, None] + np.arange(k + 1)).ravel(),
                        np.arange(0, data.size + 1, k + 1)), shape=(yf.shape[0], size))
        rhs = a.T @ yf
        # the end coefficients are known: move their columns to the right-hand side
        fixed = np.zeros(size, dtype=bool)
        fixed[first] = fixed[last] = True
        for d in range(1, k + 1):
            rhs[first + d] -= ab[k - d, first + d][:, None] * c_first
            rhs[last - d] -= ab[k - d, last][:, None] * c_last
            ab[k - d, :d] = 0.0
            ab[k - d, d:][fixed[d:] | fixed[:-d]] = 0.0
        ab[k, fixed] = 1.0
        rhs[first], rhs[last] = c_first, c_last
        coef = solveh_banded(ab, rhs, check_finite=False)
        return self._split(coef, xs, ys)

    def _split(self, coef, xs, ys):
        """Per-side coefficients and check errors (:meth:`fit`)."""
        k = FIT_DEGREE
        res = -np.concatenate([y[1::2] for y in ys])
        data, base = self._rows([x[1::2] for x in xs])
        for j in range(k + 1):
            res += data[:, j:j + 1] * coef[base + j]
        r = res.reshape(-1, 3, 3)
        err = np.sqrt(np.einsum("mij,mij->mi", r, r))
        cuts = np.cumsum([x.size // 2 for x in xs])[:-1]
        return np.split(coef, self.off[1:-1]), np.split(err, cuts)


def _batch_tolerances(ys, fit_rtol):
    """Fit tolerances of C, D, E per side, shape (sides, 3): ``fit_rtol`` times C's
    bounding-box diagonal, max |D| and max |E| + max |D|^2 / size."""
    y = np.concatenate(ys)
    starts = np.concatenate([[0], np.cumsum([v.shape[0] for v in ys])[:-1]])
    box = np.maximum.reduceat(y[:, 0:3], starts) - np.minimum.reduceat(y[:, 0:3], starts)
    size = np.maximum(np.linalg.norm(box, axis=1), 1e-300)
    r = y.reshape(-1, 3, 3)
    top = np.sqrt(np.maximum.reduceat(np.einsum("mij,mij->mi", r, r),
                                      starts))
    dmax, emax = top[:, 1], top[:, 2]
    return fit_rtol * np.column_stack([size, dmax, emax + dmax ** 2 / size])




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


def _fit_sides(samplers, names, fit_rtol):
    """Least-squares jets of several sides in lockstep rounds, one :class:`_Batch` per round.

    Each side starts from FIRST_SPANS uniform spans plus its breaks and is
    refined (:func:`_refine_knots`) until the max check errors of C, D, E are
    below the tolerances (:func:`_batch_tolerances` of its first samples).

    Returns
    -------
    list of (knots, coefficients (n, 9), errors (3,))
    """
    knots = [_fit_knots(FIRST_SPANS, sm.breaks()) for sm in samplers]
    tols, out = None, [None] * len(samplers)
    todo = list(range(len(samplers)))
    while todo:
        xs = [_grid(knots[i]) for i in todo]
        ys = _sample_sides([samplers[i] for i in todo], xs)
        tols = _batch_tolerances(ys, fit_rtol) if tols is None else tols
        try:
            coefs, errs = _Batch([knots[i] for i in todo]).fit(xs, ys)
        except np.linalg.LinAlgError:
            raise HoleError(f"the jets of {', '.join(names[i] for i in todo)} could not be"
                            " fitted (singular least-squares system after refining the"
                            " knots); raise fit_rtol or use continuity=1") from None
        later = []
        for i, x, coef, errs_i in zip(todo, xs, coefs, errs):
            err = errs_i.max(axis=0)
            if np.all(err <= tols[i]):
                out[i] = (knots[i], coef, err)
                continue
            knots[i] = _refine_knots(knots[i], x[1::2], (errs_i / tols[i]).max(axis=1),
                                     samplers[i].breaks())
            if np.unique(knots[i]).size - 1 > MAX_SPANS:
                raise HoleError(f"the jets of {names[i]} could not be fitted to the tolerance"
                                f" (errors {err.tolist()} > {tols[i].tolist()}); raise fit_rtol"
                                " or use continuity=1 if the neighbour's curvature jumps")
            later.append(i)
        todo = later
    return out


def _fit_curve(knots, points):
    """Non-rational degree-FIT_DEGREE Curve on valid arrays, without Curve's checks.

    The fit's knots (clamped, sorted, multiplicities <= FIT_DEGREE inside) and
    finite points are valid by construction, and the checks of
    ``Curve.__init__`` cost more than the fit of a side; this sets the same
    attributes as ``Curve._init`` (a test compares the two)."""
    c = Curve.__new__(Curve)
    c.degree, c.periodic, c.rational, c.knots = FIT_DEGREE, False, False, knots
    c.cpw = np.concatenate([points, np.ones((points.shape[0], 1))], axis=1)
    return c


def _fitted_curves(pair, sampler, fitted, continuity, cache):
    """C, D (into the hole), E Curves from one :func:`_fit_sides` result."""
    knots, coef, _ = fitted
    sigma = sampler.sigma(pair, cache)
    c = _fit_curve(knots, coef[:, 0:3])
    d = _fit_curve(knots, sigma * coef[:, 3:6])
    e = _fit_curve(knots, coef[:, 6:9]) if continuity >= 2 else None
    return c, d, e


def fit_jets(pair, continuity=2, fit_rtol=FIT_RTOL, cache=None, pcd=None):
    """Least-squares jets of a side, refined until the fit tolerance is met.

    ``cache`` and ``pcd``: see :class:`_Sampler` (optional).

    Returns
    -------
    C, D, E : Curve on [0, 1] (E None if continuity < 2)
    errors : ndarray, shape (3,)
        Max errors of C, D, E on the check samples (model units).
    """
    cache = {} if cache is None else cache
    sampler = _Sampler(pair, continuity, cache, pcd)
    fitted = _fit_sides([sampler], [pair.name], fit_rtol)[0]
    return (*_fitted_curves(pair, sampler, fitted, continuity, cache), fitted[2])


# -- the hole -----------------------------------------------------------------------
def side_jets(pair, continuity=2, fit_rtol=FIT_RTOL, cache=None):
    """The engine Side of one oriented HolePair (exact where possible)."""
    cache = {} if cache is None else cache
    pcd = pcurve(pair.edge, pair.face, pair.name)
    got = _try_exact(pair, continuity, cache, pcd)
    if got is not None:
        return Side(*got, name=pair.name, exact=True, fit_error=np.zeros(3))
    c, d, e, err = fit_jets(pair, continuity, fit_rtol, cache, pcd)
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
    cache, ordered = {}, order_hole(pairs)
    sides, pending = [None] * len(ordered), []
    for i, pair in enumerate(ordered):
        pcd = pair.pcurve()
        got = _try_exact(pair, continuity, cache, pcd)
        if got is not None:
            sides[i] = Side(*got, name=pair.name, exact=True, fit_error=np.zeros(3))
        else:
            pending.append((i, pair, _Sampler(pair, continuity, cache, pcd)))
    fits = _fit_sides([sm for _, _, sm in pending], [p.name for _, p, _ in pending], fit_rtol)
    for (i, pair, sampler), fitted in zip(pending, fits):
        curves = _fitted_curves(pair, sampler, fitted, continuity, cache)
        sides[i] = Side(*curves, name=pair.name, exact=False, fit_error=fitted[2])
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
