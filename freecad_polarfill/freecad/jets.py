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
    knot lines make the data less smooth; both ends interpolated), splitting
    the knot intervals that miss it until the max error on the midpoints between the fitting
    samples is below ``fit_rtol`` times the data's scale (C: its bounding-box
    diagonal, D: max |D|, E: max |E| + max |D|^2 / size); the measured error
    is stored in ``Side.fit_error``.

``sigma = +-1`` makes D point into the hole: ``D . (n x C') > 0`` with ``n`` the
face's outward normal, so ``C' x D`` is along ``+n``.
"""
import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import solve_banded

import Part  # noqa: F401

from ..errors import HoleError, PolarFillError
from ..hole import Hole, Side
from ..nurbs import Curve
from ..nurbs import basis
from ..nurbs.tolerances import FIT_RTOL, POINT_TOL
from .holes import order_hole, pcurve

#: Degree of the least-squares jet fits.
FIT_DEGREE = 5
#: Largest number of knot intervals tried by the fit before giving up.
MAX_SPANS = 512
#: Uniform spans of the first fit (refined locally where the error is too big).
FIRST_SPANS = 8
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

    hom : dict (k, l) -> (m, 4) for k + l <= 2.  Returns (m, 6, 3):
    S, S_u, S_v, S_uu, S_uv, S_vv.
    """
    w = {key: val[:, 3:] for key, val in hom.items()}
    a = {key: val[:, :3] for key, val in hom.items()}
    s = a[0, 0] / w[0, 0]
    su = (a[1, 0] - w[1, 0] * s) / w[0, 0]
    sv = (a[0, 1] - w[0, 1] * s) / w[0, 0]
    suu = (a[2, 0] - 2 * w[1, 0] * su - w[2, 0] * s) / w[0, 0]
    suv = (a[1, 1] - w[1, 0] * sv - w[0, 1] * su - w[1, 1] * s) / w[0, 0]
    svv = (a[0, 2] - 2 * w[0, 1] * sv - w[0, 2] * s) / w[0, 0]
    return np.stack([s, su, sv, suu, suv, svv], axis=1)


class _NetEvaluator:
    """S and its derivatives to order 2 on a Part.BSplineSurface, vectorised.

    uv (m, 2) -> (m, 6, 3) (S, S_u, S_v, S_uu, S_uv, S_vv): basis rows of
    both directions (:func:`_basis_rows`) contracted with the homogeneous
    net, then the quotient rule.  Periodic directions are wrapped into the
    open copy's domain.
    """

    def __init__(self, bs):
        self.bounds = bs.bounds()
        self.periodic = (bs.isUPeriodic(), bs.isVPeriodic())
        self.pu, self.pv, self.ku, self.kv, self.pw = _net(_open_copy(bs))

    def __call__(self, uv):
        uv = np.array(uv, dtype=float)
        for axis in (0, 1):
            if self.periodic[axis]:
                lo, hi = self.bounds[2 * axis], self.bounds[2 * axis + 1]
                uv[:, axis] = lo + np.mod(uv[:, axis] - lo, hi - lo)
        ru = _basis_rows(self.ku, self.pu, self.pw.shape[0], uv[:, 0], 2)
        rv = _basis_rows(self.kv, self.pv, self.pw.shape[1], uv[:, 1], 2)
        hom = {(k, l): np.einsum("mi,ijd,mj->md", ru[:, k], self.pw, rv[:, l], optimize=True)
               for k in range(3) for l in range(3 - k)}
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


# -- analytic surfaces -------------------------------------------------------------------
#: Per direction, "lin" (S affine in that parameter) or "trig" (in span{1, cos, sin}).
_ANALYTIC_KINDS = {"Plane": ("lin", "lin"), "Cylinder": ("trig", "lin"), "Cone": ("trig", "lin"),
                   "Sphere": ("trig", "trig"), "Toroid": ("trig", "trig")}
#: Interpolation nodes of the two kinds and the inverse of their basis matrix.
_NODES = {"lin": (np.array([0.0, 1.0]), np.array([[1.0, 0.0], [-1.0, 1.0]])),
          "trig": (np.array([0.0, 0.5 * np.pi, np.pi]),
                   np.array([[0.5, 0.0, 0.5], [0.5, 0.0, -0.5], [-0.5, 1.0, -0.5]]))}


def _basis_1d(kind, x, k):
    """k-th derivative of the basis (1, x) or (1, cos x, sin x) at x, shape (m, 2 or 3)."""
    x = np.asarray(x, dtype=float)
    one = np.full(x.size, 1.0 if k == 0 else 0.0)
    if kind == "lin":
        return np.column_stack([one, x if k == 0 else np.full(x.size, 1.0 if k == 1 else 0.0)])
    return np.column_stack([one, np.cos(x + 0.5 * k * np.pi), np.sin(x + 0.5 * k * np.pi)])


class _Analytic:
    """Plane, cylinder, cone, sphere or torus as a tensor sum S = sum c_ij f_i(u) g_j(v).

    OCC's parameterisations of these surfaces are affine or trigonometric
    (span{1, cos, sin}) in each parameter, so the coefficients c_ij follow
    exactly from S at 2 or 3 nodes per direction (a few ``value`` calls),
    and every derivative is then a vectorised closed form.
    """

    def __init__(self, surface, kinds):
        self.kinds = kinds
        (nu, iu), (nv, iv) = _NODES[kinds[0]], _NODES[kinds[1]]
        vals = np.array([[tuple(surface.value(float(u), float(v))) for v in nv] for u in nu])
        self.coef = np.einsum("ai,ijd,bj->abd", iu, vals, iv)

    @classmethod
    def of(cls, surface):
        kinds = _ANALYTIC_KINDS.get(type(surface).__name__)
        return None if kinds is None else cls(surface, kinds)

    def derivative(self, u, v, k, l):
        """d^(k+l) S / du^k dv^l at (u, v), shape (m, 3)."""
        fu, gv = _basis_1d(self.kinds[0], u, k), _basis_1d(self.kinds[1], v, l)
        return np.einsum("ma,abd,mb->md", fu, self.coef, gv)

    def jets(self, uv):
        """(m, 6, 3): S, S_u, S_v, S_uu, S_uv, S_vv (the :func:`_surface_evaluator` form)."""
        fu = [_basis_1d(self.kinds[0], uv[:, 0], k) for k in range(3)]
        gv = [_basis_1d(self.kinds[1], uv[:, 1], k) for k in range(3)]
        rows = [(fu[k] @ self.coef.reshape(self.coef.shape[0], -1)).reshape(uv.shape[0], -1, 3)
                for k in range(3)]
        return np.stack([np.einsum("mbd,mb->md", rows[k], gv[l])
                         for k, l in ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))], axis=1)

    def iso_jets(self, direction, c0, xa, xb, continuity=2):
        """Exact C, D = S_x, E = S_xx along the iso-line ``direction = c0``, x from xa to xb.

        Each is affine or trigonometric in the along parameter, hence exactly a
        line (degree 1) or a chain of rational quadratic arcs of at most 90
        degrees with the common weights (1, cos phi, 1) and the middle point
        f(a) + tan(phi) f'(a) (NURBS Book A7.1's construction, which holds for
        every f in span{1, cos, sin}).  Returns Curves on [0, 1].
        """
        fix = 0 if direction == "u" else 1
        kind = self.kinds[1 - fix]
        orders = range(3 if continuity >= 2 else 2)

        def f(x, j, n_along):
            k = (j, n_along) if fix == 0 else (n_along, j)     # (u order, v order)
            uu = np.full(x.size, c0) if fix == 0 else x
            vv = x if fix == 0 else np.full(x.size, c0)
            return self.derivative(uu, vv, *k)

        if kind == "lin":
            x = np.array([xa, xb])
            return [Curve(1, [0.0, 0.0, 1.0, 1.0], f(x, j, 0)) for j in orders]
        n_seg = max(1, int(np.ceil(abs(xb - xa) / (0.5 * np.pi) - 1e-9)))
        x = np.linspace(xa, xb, n_seg + 1)
        phi = 0.5 * (xb - xa) / n_seg
        knots = np.r_[0.0, 0.0, 0.0, np.repeat(np.arange(1, n_seg) / n_seg, 2), 1.0, 1.0, 1.0]
        weights = np.r_[np.tile([1.0, np.cos(phi)], n_seg), 1.0]
        curves = []
        for j in orders:
            ends, slope = f(x, j, 0), f(x[:-1], j, 1)
            pts = np.empty((2 * n_seg + 1, 3))
            pts[0::2] = ends
            pts[1::2] = ends[:-1] + np.tan(phi) * slope
            curves.append(Curve(2, knots, pts, weights))
        return curves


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
    """True if C starts and ends at the side's edge end points."""
    ea, eb = pair.edge.ParameterRange
    ref = np.array([tuple(pair.edge.valueAt(t)) for t in ((ea, eb) if pair.sense == 1 else (eb, ea))])
    return np.abs(c(np.array([0.0, 1.0])) - ref).max() <= 1e3 * POINT_TOL * max(pair.edge.Length, 1.0)


def _signed(pair, pc, a, b, c, d):
    """D made to point into the hole (flip the Cartesian part of its homogeneous points)."""
    if _sigma(pair, pc, 0.5 * (a + b), c, d) < 0:
        d = d.with_cpw(d.cpw * np.r_[-np.ones(3), 1.0])
    return d


def _analytic_exact(pair, continuity, pc, a, b, direction, cache):
    """Exact jets of an iso-line edge of an analytic face (:meth:`_Analytic.iso_jets`)."""
    key = ("analytic", pair.face.hashCode())
    if key not in cache:
        cache[key] = _Analytic.of(pair.face.Surface)
    ta, tb = (a, b) if pair.sense == 1 else (b, a)
    pa, pb, pm = (_xy(pc.value(t)) for t in (ta, tb, 0.5 * (a + b)))
    fix = 0 if direction == "u" else 1
    jets3 = cache[key].iso_jets(direction, pm[fix], pa[1 - fix], pb[1 - fix], continuity)
    c, d = jets3[0], jets3[1]
    if not _check_ends(pair, c):
        return None
    return c, _signed(pair, pc, a, b, c, d), (jets3[2] if continuity >= 2 else None)


def _try_exact(pair, continuity, cache):
    """Exact jets of an iso-line edge, or None (then the caller fits)."""
    pc, a, b = pcurve(pair.edge, pair.face, pair.name)
    direction = _iso_direction(pc, a, b)
    if direction is None:                     # iso on S <=> iso on its NURBS form
        return None
    if type(pair.face.Surface).__name__ in _ANALYTIC_KINDS:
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
            self.spline = BSpline(flat, np.column_stack([pts * w[:, None], w]), bc.Degree)
            self.lo, self.hi = flat[0], flat[-1]
        elif self.kind.startswith("Line2d"):
            self.p0 = np.array(_xy(pc.value(a)))
            self.dp = (np.array(_xy(pc.value(b))) - self.p0) / (b - a)

    def evaluate(self, t):
        """Points and first derivatives at edge parameters t, each (m, 2)."""
        t = np.asarray(t, dtype=float)
        if self.spline is not None:
            h0 = self.spline(np.clip(t, self.lo, self.hi))
            h1 = self.spline(np.clip(t, self.lo, self.hi), 1)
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
        return [(k, p - m) for k, m in zip(ks, ms) if self.a < k < self.b and p - m < FIT_DEGREE + 1]


def _surface_evaluator(face):
    """Function uv (m, 2) -> S, S_u, S_v, S_uu, S_uv, S_vv, shape (m, 6, 3).

    B-spline faces: :class:`_NetEvaluator`; planes, cylinders, cones, spheres
    and tori: :class:`_Analytic` (both exact and vectorised); others: Part
    getDN point by point.
    """
    s = face.Surface
    if isinstance(s, Part.BSplineSurface):
        return _NetEvaluator(s)
    analytic = _Analytic.of(s)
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


def _refine_knots(knots, xc, ratio):
    """Split the knot intervals whose check error exceeds the tolerance.

    ``ratio`` (m,) is error / tolerance at the check parameters ``xc``.  An
    interval with worst ratio r > 1 gets ``ceil(1.5 r^(1/(p+1)))`` equal
    pieces (at least 2): the error of a degree-p least-squares fit falls like
    h^(p+1), so one or two rounds meet the tolerance.
    """
    br = np.unique(knots)
    cell = np.clip(np.searchsorted(br, xc, side="right") - 1, 0, br.size - 2)
    worst = np.zeros(br.size - 1)
    np.maximum.at(worst, cell, ratio)
    bad = np.nonzero(worst > 1.0)[0]
    pieces = np.maximum(2, np.ceil(1.5 * worst[bad] ** (1.0 / (FIT_DEGREE + 1)))).astype(int)
    new = [np.linspace(br[i], br[i + 1], n + 1)[1:-1] for i, n in zip(bad, pieces)]
    return np.sort(np.concatenate([knots] + new))


def _samples(knots):
    """Fitting and check parameters: 2 (FIT_DEGREE + 1) sub-steps per knot interval
    (enough fitting samples even where the knot has multiplicity FIT_DEGREE)."""
    br = np.unique(knots)
    m = 2 * (FIT_DEGREE + 1)
    x = (br[:-1, None] + np.arange(m)[None, :] / m * np.diff(br)[:, None]).ravel()
    x = np.r_[x, 1.0]
    return x[0::2], x[1::2]


def _lsq_fit(x, y, knots, k):
    """Least-squares B-spline interpolating both ends (banded normal equations).

    The clamped ends make ``c_0 = y(0)`` and ``c_{n-1} = y(1)``, so the corners
    of the hole are kept exactly; the inner coefficients solve the reduced
    least-squares problem through its normal equations, banded of half
    bandwidth k (:func:`banded_solve`; the B-spline basis is well conditioned
    and every knot interval holds k + 1 samples).
    """
    a = BSpline.design_matrix(x, knots, k).toarray()
    c = np.zeros((a.shape[1], y.shape[1]))
    c[0], c[-1] = y[0], y[-1]
    inner = a[:, 1:-1]
    rhs = y - a[:, :1] @ c[:1] - a[:, -1:] @ c[-1:]
    c[1:-1] = banded_solve(inner.T @ inner, inner.T @ rhs)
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
    knots = _fit_knots(FIRST_SPANS, sampler.breaks())
    tol = None
    while True:
        xf, xc = _samples(knots)
        y = sampler(np.concatenate([xf, xc]))
        yf, yc = y[:xf.size], y[xf.size:]
        spl = _lsq_fit(xf, yf, knots, k)
        errs = np.linalg.norm((spl(xc) - yc).reshape(-1, 3, 3), axis=2)   # (m, 3)
        tol = _tolerances(y, fit_rtol) if tol is None else tol
        err = errs.max(axis=0)
        if np.all(err <= tol):
            break
        knots = _refine_knots(knots, xc, (errs / tol).max(axis=1))
        if np.unique(knots).size - 1 > MAX_SPANS:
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
