"""The neighbour face's surface, evaluated with derivatives to order 2, vectorised.

The face's NURBS form (:func:`nurbs_surface`, used by the exact iso-line jets),
its homogeneous net, and the evaluators behind the fitted jets: B-spline faces
from the power form of each patch (degrees <= 3) or by scipy's compiled de Boor on
the net, and the quotient rule (:class:`_NetEvaluator`), analytic faces in closed form
(:class:`.analytic.Analytic`), offset surfaces from their basis
(:mod:`.jet_offset`; OCC's ``getDN`` is wrong there), anything else through Part's ``getDN``.
"""
import itertools

import numpy as np
from scipy.interpolate import BSpline

import Part  # noqa: F401

from ..nurbs.differential import cross
from ..nurbs.lean import einsum
from .analytic import JET_GROUPS, JET_ORDERS, Analytic
from .jet_offset import offset_partials
from .jet_project import row_norms
from .jet_spline import FastSpline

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
    """Degrees, flat knots and homogeneous net (nu, nv, 4) of an open Part spline.

    The poles and weights come from one ``getPolesAndWeights`` call (rows of
    (x, y, z, w) tuples of floats), read by one ``np.fromiter`` (unpacking
    ``getPoles``' FreeCAD.Vector objects costs ~1 us a pole: 60 us on an 8 x 8 net);
    the same floats as ``getPoles`` and ``getWeights``."""
    ku = np.repeat(bs.getUKnots(), bs.getUMultiplicities())
    kv = np.repeat(bs.getVKnots(), bs.getVMultiplicities())
    rows = bs.getPolesAndWeights()
    raw = np.fromiter(_flatten(_flatten(rows)), float, count=4 * len(rows) * len(rows[0]))
    raw = raw.reshape(len(rows), len(rows[0]), 4)
    w = raw[..., 3]
    pw = np.concatenate([raw[..., :3] * w[..., None], w[..., None]], axis=-1)
    return bs.UDegree, bs.VDegree, ku, kv, pw


#: One level of nesting removed (lazily): rows of tuples -> tuples -> floats.
_flatten = itertools.chain.from_iterable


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

    hom : (m, 6, 4), the homogeneous S, S_u, S_v, S_uu, S_uv, S_vv, or (m, 3, 4)
    (S, S_u, S_v only), or (m, 1, 4) (S only).
    Returns (m, 6, 3), (m, 3, 3) or (m, 1, 3): the same for the rational surface
    (:func:`_quotient2_cm` on a (jets, 4, m) copy).
    """
    out = _quotient2_cm(np.ascontiguousarray(hom.transpose(1, 2, 0)))
    return np.ascontiguousarray(out.transpose(2, 0, 1))


def _quotient2_cm(h):
    """:func:`_quotient2` in component-major layout: h (jets, 4, m) -> (jets, 3, m).

    Every component is a contiguous row (the same operations per element in the same
    order, twice as fast as on the strided (m, jets) columns for a few hundred points).
    """
    a, w = h[:, :3], h[:, 3]
    iw = 1.0 / w[0]
    out = np.empty(a.shape)
    s = np.multiply(a[0], iw, out=out[0])
    if h.shape[0] > 1:                  # (a' - w' s) / w, the terms in that order, in place
        su = _less(a[1], (w[1] * s,), iw, out[1])
        sv = _less(a[2], (w[2] * s,), iw, out[2])
    if h.shape[0] > 3:
        _less(a[3], ((2 * w[1]) * su, w[3] * s), iw, out[3])
        _less(a[4], (w[1] * sv, w[2] * su, w[4] * s), iw, out[4])
        _less(a[5], ((2 * w[2]) * sv, w[5] * s), iw, out[5])
    return out


def _less(a, terms, iw, out):
    """(a - t_1 - t_2 ...) * iw into ``out`` (subtracted left to right, then the product:
    the operations of the written-out expression, without its temporaries)."""
    np.subtract(a, terms[0], out=out)
    for t in terms[1:]:
        out -= t
    out *= iw
    return out


#: Highest degree (in both directions) of a B-spline face evaluated from the power form
#: of its patches (:func:`_patch_coefficients`); higher degrees take scipy's de Boor on the net
#: (the power basis's rounding grows with the degree: ~2^p eps of the net here).
PATCH_MAX_DEGREE = 3
#: (k, l) -> row of d^(k+l) / du^k dv^l in JET_ORDERS.
_JET_INDEX = {kl: i for i, kl in enumerate(JET_ORDERS)}


def _span_taylor(t, p, n):
    """Taylor coefficients of the B-spline basis on each nonempty knot span.

    On span s, [a_s, a_s+1), N_i(a_s + x) = sum_k c[s, k, i] x^k (NURBS Book eq. 2.5,
    P2.2: a polynomial of degree p there), c[s, k, i] = N^(k)_i(a_s) / k! from scipy's
    right-sided de Boor derivatives (A2.3; orders <= p only), zero but for the p + 1
    functions nonzero on the span.

    Parameters
    ----------
    t : (n + p + 1,) flat knots
    p : int, degree
    n : int, number of poles

    Returns
    -------
    starts : (s,) the spans' left knots a_s, increasing
    c : (s, p + 1, n) the coefficients [span, power k, basis i]
    """
    spans = np.arange(p, n)
    starts = t[spans[t[spans] < t[spans + 1]]]
    basis = FastSpline(t, np.eye(n), p, checked=False)
    c = np.empty((starts.size, p + 1, n))
    fact = 1.0
    for k in range(p + 1):
        c[:, k] = basis(starts, k)
        c[:, k] /= fact
        fact *= k + 1
    return starts, c


def _patch_coefficients(tu, pu, tv, pv, pw):
    """The power form of the net on every patch (knot span pair): Q (patches, (pv + 1) *
    (pu + 1) * width) with Pw(a_s + x, b_t + y) = sum_(a, b) Q[s * nsv + t, (b, a, c)]
    x^a y^b (component c fastest, then a, then b).

    The patch is sum_(i,j) N_i(u) N_j(v) Pw_ij (NURBS Book eq. 3.17) with the bases'
    Taylor forms (:func:`_span_taylor`) put in: two matrix products over the dense
    basis rows (zeros where a basis function vanishes on the span: exact).

    Returns
    -------
    (u starts (su,), v starts (sv,), Q (su * sv, (pv + 1) * (pu + 1) * width))
    """
    (nu, nv, w), ku, kv = pw.shape, pu + 1, pv + 1
    su, cu = _span_taylor(tu, pu, nu)
    sv, cv = _span_taylor(tv, pv, nv)
    a = cu.reshape(-1, nu).dot(pw.reshape(nu, nv * w))                 # (su * ku, nv * w)
    a = a.reshape(-1, nv, w).transpose(0, 2, 1).reshape(-1, nv)        # (su ku w, nv)
    q = a.dot(cv.reshape(-1, nv).T).reshape(su.size, ku, w, sv.size, kv)   # Q[s, a, c, t, b]
    q = np.ascontiguousarray(q.transpose(0, 3, 4, 1, 2))
    return su, sv, q.reshape(su.size * sv.size, kv * ku * w)


def _horner(c, x, n):
    """A polynomial and its first n - 1 derivatives at x, elementwise: Horner's scheme
    with derivatives (Knuth, TAOCP 4.6.4; the j-th accumulator is f^(j) / j!).

    Parameters
    ----------
    c : (p + 1, ..., m) coefficients of x^0 .. x^p (rows of any shape, m points last)
    x : (m,)
    n : int, 1 .. 3

    Returns
    -------
    list of n arrays c.shape[1:]: f, f', f'' (None above the degree: zero).

    Each step is d_j <- d_j x + d_(j-1) (two roundings, the product first), in place on
    the accumulators this call made (:func:`_mul_add`: the same numbers as new arrays,
    without a temporary per operation); an accumulator that starts as a copy of its
    neighbour takes that array over, the neighbour's next step making a new one.
    """
    p = c.shape[0] - 1
    d = [c[p]] + [None] * (n - 1)
    own = [False] * n                 # d[j] made by this call (updated in place)
    for b in range(p - 1, -1, -1):
        for j in range(min(n - 1, p - b), 0, -1):
            if d[j] is None:
                d[j], own[j], own[j - 1] = d[j - 1], own[j - 1], False
            else:
                d[j], own[j] = _mul_add(d[j], x, d[j - 1], own[j]), True
        d[0], own[0] = _mul_add(d[0], x, c[b], own[0]), True
    if n > 2 and d[2] is not None:
        if own[2]:
            d[2] *= 2.0
        else:
            d[2] = d[2] * 2.0
    return d


def _mul_add(a, x, b, in_place):
    """a x + b (a and b of one shape, x (m,) along the last axis; the product rounded
    first, as ``a * x + b``), in a itself where ``in_place``."""
    if in_place:
        a *= x
    else:
        a = a * x
    a += b
    return a


class _NetEvaluator:
    """S and its derivatives to order 2 on a Part.BSplineSurface, vectorised.

    uv (m, 2) -> (m, 6, 3) (S, S_u, S_v, S_uu, S_uv, S_vv); :meth:`cm` gives them in
    component-major layout (6, 3, m).  Degrees <= PATCH_MAX_DEGREE: the homogeneous net
    Pw (NURBS Book eq. 3.17, 4.17) is, on each patch (knot span pair), a polynomial in
    the local coordinates (:func:`_patch_coefficients`, built once); each point gathers
    its patch's coefficients and takes its partials by Horner's scheme with derivatives,
    in v then in u (:func:`_horner`; elementwise, so a point's numbers do not depend on
    the other points of the call).  Higher degrees: the net is a spline in u whose
    coefficients are its rows (nv * 4 numbers; nv * 3, the points, where every weight
    is 1), so scipy's compiled de Boor gives A_k(u) = sum_i N_i^(k)(u) Pw[i]
    (m, nv, 4 or 3) for k <= 2 in one call each, contracted with the v-basis rows
    (eq. 3.17 / A3.6, one einsum per u-order, tests/freecad/test_jets_cm.py).  Then the
    quotient rule (eq. 4.20).  Periodic directions are wrapped into the open copy's
    domain.  ``bs`` is read, not modified.
    """

    def __init__(self, bs):
        self.bounds = bs.bounds()
        self.periodic = (bs.isUPeriodic(), bs.isVPeriodic())
        # only read: a copy only where a periodic direction must be opened (~4 us a face)
        pu, self.pv, ku, self.kv, pw = _net(_open_copy(bs) if any(self.periodic) else bs)
        self.nv = pw.shape[1]
        self.rational = bool(pw[..., 3].max() > pw[..., 3].min())     # np.ptp(...) > 0
        if not self.rational:                       # weights 1: the points only
            pw = np.ascontiguousarray(pw[..., :3])
        self.width = pw.shape[2]
        self.degrees = (pu, self.pv)
        self.patches = None
        if max(pu, self.pv) <= PATCH_MAX_DEGREE:
            self.patches = _patch_coefficients(ku, pu, self.kv, self.pv, pw)
        self.rows_u = FastSpline(ku, pw.reshape(pw.shape[0], -1), pu, checked=False)  # OCC
        self.basis_v = FastSpline(self.kv, np.eye(self.nv), self.pv, checked=False)

    def __call__(self, uv, order=2):
        """S and its partial derivatives at uv (m, 2): (m, 6, 3) in the order of
        JET_ORDERS, or (m, 3, 3) (S, S_u, S_v) for ``order`` 1, (m, 1, 3) for 0."""
        return np.ascontiguousarray(self.cm(uv, order).transpose(2, 0, 1))

    def _uv_rows(self, uv):
        """u and v (m,) each, contiguous, periodic directions wrapped into the domain."""
        uv = np.array(uv, dtype=float)
        for axis in (0, 1):
            if self.periodic[axis]:
                lo, hi = self.bounds[2 * axis], self.bounds[2 * axis + 1]
                uv[:, axis] = lo + np.mod(uv[:, axis] - lo, hi - lo)
        return np.ascontiguousarray(uv[:, 0]), np.ascontiguousarray(uv[:, 1])

    def cm(self, uv, order=2):
        """:meth:`__call__` in component-major layout: (6, 3, m), (3, 3, m) or (1, 3, m)
        (each component of each partial a contiguous row)."""
        u, v = self._uv_rows(uv)
        jets = (1, 3, 6)[min(order, 2)]
        hom = self._hom_deboor(u, v, order, jets) if self.patches is None else \
            self._hom_patches(u, v, order, jets)
        if not self.rational:                                  # weights 1: no quotient
            return hom
        return _quotient2_cm(hom)

    def _hom_patches(self, u, v, order, jets):
        """The homogeneous jets (jets, width, m) from the patches' power forms: the span
        of each point the last start <= it (the end spans extrapolate, as de Boor's)."""
        (su, sv, q), (pu, pv), w, m = self.patches, self.degrees, self.width, u.size
        iu = su[1:].searchsorted(u, "right")
        iv = sv[1:].searchsorted(v, "right")
        g = np.ascontiguousarray(q.take(iu * sv.size + iv, axis=0).T)      # (K w, m) rows
        g = g.reshape(pv + 1, pu + 1, w, m)
        hom = np.empty((jets, w, m))
        along_v = _horner(g, v - sv.take(iv), min(order, 2) + 1)   # d^l/dv^l: (pu + 1, w, m)
        x = u - su.take(iu)
        for l, rows in enumerate(along_v):
            for k, d in enumerate(_horner(rows, x, min(order, 2) + 1 - l) if rows is not None
                                  else [None] * (min(order, 2) + 1 - l)):
                hom[_JET_INDEX[k, l]] = 0.0 if d is None else d
        return hom

    def _hom_deboor(self, u, v, order, jets):
        """The homogeneous jets (jets, width, m) by scipy's de Boor: A_k(u) contracted
        with the v-basis rows (m the inner loop, the sum over j outside it: from +0)."""
        m, n, nv, width = u.size, order + 1, self.nv, self.width
        rv = np.empty((n, nv, m))                       # N_j^(l)(v), row j contiguous
        for k in range(n):
            rv[k] = self.basis_v(v, k).T
        hom = np.empty((jets, width, m))
        for k, count, rows in JET_GROUPS[jets]:        # FastSpline: zeros above the degree
            au = np.ascontiguousarray(self.rows_u(u, k).T).reshape(nv, width, m)   # A_k(u)
            hom[rows] = einsum("ljm,jcm->lcm", rv[:count], au)
        return hom


def _surface_evaluator(face, surface=None):
    """Function (uv (m, 2), order=2) -> S, S_u, S_v, S_uu, S_uv, S_vv, shape (m, 6, 3)
    (order 1: S, S_u, S_v, (m, 3, 3); order 0: S first, (m, k, 3) with k >= 1).

    B-spline faces: :class:`_NetEvaluator`; planes, cylinders, cones, spheres
    and tori: :class:`Analytic` (both exact and vectorised); offset surfaces:
    :func:`.jet_offset.offset_partials`; others: Part getDN point by point.
    ``surface``: ``face.Surface`` if the caller has it (each access copies the
    geometry: 10-20 us for a B-spline face).
    """
    s = face.Surface if surface is None else surface
    if isinstance(s, Part.BSplineSurface):
        return _NetEvaluator(s)
    analytic = Analytic.of(s)
    if analytic is not None:
        return analytic                      # callable: its jets; .cm component-major
    if isinstance(s, Part.OffsetSurface):    # OCC's getDN is wrong in u (jet_offset)
        return lambda uv, order=2: offset_partials(s, uv)[:, :6 if order >= 2 else 3]

    def ders_part(uv, order=2):
        jets = 6 if order >= 2 else 3
        out = np.empty((uv.shape[0], jets, 3))
        for i, (u, v) in enumerate(uv):
            out[i] = [tuple(s.value(u, v))] + [tuple(s.getDN(u, v, k, l))
                                               for k, l in JET_ORDERS[1:jets]]
        return out
    return ders_part


def _normal_part(e, su, sv):
    """(e . n) n with n = S_u x S_v / |S_u x S_v|, all shapes (m, 3).

    The second derivative of the geodesic transversal X(t, s) = exp_C(t)(s D(t))
    (its acceleration is normal to the surface): E . n = II(D, D) is kept,
    the tangential part, which is free for G2 (DESIGN), is dropped.
    """
    n = cross(su, sv)                        # np.cross's products and differences
    n /= row_norms(n)[:, None]               # np.linalg.norm's sums, in order of the axis
    return einsum("md,md->m", e, n)[:, None] * n


def _surface_breaks(face, surface=None):
    """Knot lines of a B-spline face: [(axis, value, continuity of S)] (``surface``:
    ``face.Surface`` if the caller has it).

    An offset of a B-spline surface (``Part.OffsetSurface``) has its basis's
    knot lines, one order less smooth (the offset adds the normal, made of
    first derivatives): there E jumps where the basis is only C^2 (a cubic with
    simple knots), tangentially (its curvature is continuous), so those sides
    take the geodesic E (:class:`.jet_sample._Sampler`)."""
    s, loss = (face.Surface if surface is None else surface), 0
    if isinstance(s, Part.OffsetSurface):
        s, loss = s.BasisSurface, 1
    if not isinstance(s, Part.BSplineSurface):
        return []
    out = []
    for axis, ks, ms, p in ((0, s.getUKnots(), s.getUMultiplicities(), s.UDegree),
                            (1, s.getVKnots(), s.getVMultiplicities(), s.VDegree)):
        out += [(axis, k, p - m - loss) for k, m in zip(ks[1:-1], ms[1:-1])]
    return out
