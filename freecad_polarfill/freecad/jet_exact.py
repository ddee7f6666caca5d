"""Exact jets of an edge that is an iso-parametric line of its face (module jets).

Analytic faces: lines and rational quadratic arcs in closed form
(:meth:`.analytic.Analytic.iso_jets`).  B-spline faces and the NURBS form of
others: the rational C, D, E of the iso-line by the quotient rule, each
interpolated exactly in its spline space (degree p, 2p, 3p) at the Greville
abscissae (see :func:`exact_jets` and the docstring of :mod:`.jets`).
"""
import math

import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import solve_banded

from ..nurbs import Curve
from ..nurbs.tolerances import POINT_TOL
from .analytic import ANALYTIC_KINDS, Analytic
from .holes import pcurve
from .jet_eval import _basis_rows, _net, nurbs_surface
from .jet_spline import float_rows

#: Relative spread of a pcurve coordinate under which it is an iso-line.
ISO_RTOL = 1e-12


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


def poles_2d(pc, cache=None):
    """The poles of a Geom2d B-spline, (n, 2) (:func:`poles_weights_2d`)."""
    return poles_weights_2d(pc, cache)[:, :2]


def poles_weights_2d(pc, cache=None):
    """The poles and weights of a Geom2d B-spline, (n, 3) with (x, y, w) per row (one
    ``getPolesAndWeights`` call: plain poles, not homogeneous), read once per curve
    object with ``cache`` (a dict living while ``pc`` does: the iso-line test and the
    fitted side's pcurve share them)."""
    key = ("poles2d", id(pc))
    if cache is not None and key in cache and cache[key][0] is pc:
        return cache[key][1]
    pw = float_rows(pc.getPolesAndWeights(), 3)
    if cache is not None:
        cache[key] = (pc, pw)
    return pw


def _iso_direction(pc, a, b, cache=None, ends=None):
    """"u" if the pcurve on [a, b] is u = const, "v" if v = const, else None.

    A line's two finite end points are compared as Python floats (:func:`_iso_of_points`:
    the numbers of the array test), a B-spline's poles as an array (:func:`_iso_of_array`).
    ``ends``: a line's points at a and b (:func:`_line_ends`), if known."""
    kind = type(pc).__name__
    if kind.startswith("Line2d"):
        p, q = _line_ends(pc, a, b) if ends is None else ends
        if all(map(math.isfinite, p + q)):
            return _iso_of_points(p, q)
        return _iso_of_array(np.array([p, q]))
    if kind == "BSplineCurve2d":
        return _iso_of_array(poles_2d(pc, cache))
    return None


def _line_ends(pc, a, b):
    """The points (x, y) of a Geom2d line at a and b, or None for any other curve (read once
    per side: the iso-line test and the analytic jets share them)."""
    if not type(pc).__name__.startswith("Line2d"):
        return None
    return _xy(pc.value(a)), _xy(pc.value(b))


def _iso_of_array(pts):
    """"u", "v" or None for the points (m, 2): the spread of a coordinate at most ISO_RTOL
    times the largest |coordinate| and spread.

    Two reductions (the columns' least and largest values); the largest |coordinate| is
    the largest of their magnitudes, and the rest is Python floats (:func:`_iso_of_points`'
    arithmetic: the same numbers as the array test); a non-finite value takes the array
    test."""
    lo, hi = pts.min(axis=0).tolist(), pts.max(axis=0).tolist()
    if all(map(math.isfinite, lo + hi)):
        return _iso_of_points(lo, hi)
    return _iso_by_arrays(pts)


def _iso_by_arrays(pts):
    """:func:`_iso_of_array`'s test in array arithmetic (pts (k, 2), any values)."""
    spread = pts.max(axis=0) - pts.min(axis=0)             # np.ptp without its wrapper
    scale = max(np.abs(pts).max(), spread.max(), 1e-300)
    if spread[0] <= ISO_RTOL * scale:
        return "u"
    if spread[1] <= ISO_RTOL * scale:
        return "v"
    return None


def _iso_of_points(p, q):
    """:func:`_iso_of_array` of two finite points p, q ((x, y) floats each) in Python floats:
    the spread of two values is |difference| (max - min: the same subtraction)."""
    du, dv = abs(q[0] - p[0]), abs(q[1] - p[1])
    scale = max(abs(p[0]), abs(p[1]), abs(q[0]), abs(q[1]), du, dv, 1e-300)
    if du <= ISO_RTOL * scale:
        return "u"
    if dv <= ISO_RTOL * scale:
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

    C is clamped on [0, 1], so its ends are its first and last control points (compared as
    Python floats: the numbers of the array test; a NaN fails, as there)."""
    (r0, r1) = pair.endpoints().tolist()
    f, l = c.cpw[0].tolist(), c.cpw[-1].tolist()
    tol = 1e3 * POINT_TOL * max(pair.edge.Length, 1.0)
    return all(g <= tol for g in (abs(f[0] / f[3] - r0[0]), abs(f[1] / f[3] - r0[1]),
                                  abs(f[2] / f[3] - r0[2]), abs(l[0] / l[3] - r1[0]),
                                  abs(l[1] / l[3] - r1[1]), abs(l[2] / l[3] - r1[2])))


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
        d = d.with_cpw(d.cpw * _FLIP)
    return d


#: The factors that flip the Cartesian part of homogeneous points (:func:`_signed`).
_FLIP = np.array([-1.0, -1.0, -1.0, 1.0])


def _iso_sigma(pair, fix, step):
    """+1.0 if D = S_x (x the fixed parameter, ``fix`` 0 for u, 1 for v) points into the
    hole on an iso-line edge whose along-parameter grows by ``step`` in hole order, else
    -1.0: no evaluation.

    With T = sign(step) S_y the tangent in hole order (y the along-parameter) and the face's
    outward normal n = o (S_u x S_v) / |S_u x S_v| (o = -1 on a reversed face:
    ``Face.normalAt``), D . (n x T) = o sign(step) S_x . ((S_u x S_v) x S_y) / |S_u x S_v|,
    and by (a x b) x c = b (a . c) - a (b . c) that triple product is -|S_u x S_v|^2 for
    x = u and +|S_u x S_v|^2 for x = v; so the test ``flipped`` D . (n x T) > 0 of
    :func:`_into_hole` is the sign of s o sign(step) (-1 for x = u), s = -1 on a flipped
    pair.  (The same answer as :func:`_into_hole` wherever S_u x S_v != 0 at the edge's
    middle, tests/freecad/test_jets_exact_sigma.py; a step of 0 gives -1.0 as there.)"""
    sign = -1.0 if fix == 0 else 1.0
    if pair.flipped:
        sign = -sign
    if pair.face.Orientation == "Reversed":
        sign = -sign
    return 1.0 if sign * step > 0 else -1.0


def _analytic_exact(pair, continuity, pc, a, b, direction, cache, surface, ends=None):
    """Exact jets of an iso-line edge of an analytic face (:meth:`Analytic.iso_jets`), D into
    the hole (:func:`_iso_sigma`); ``ends``: the pcurve's points at a and b if known
    (:func:`_line_ends`)."""
    key = ("analytic", pair.face.hashCode())
    if key not in cache:
        cache[key] = Analytic.of(surface)
    surf = cache[key]
    if ends is None:
        ends = _xy(pc.value(a)), _xy(pc.value(b))
    pa, pb = ends if pair.sense == 1 else ends[::-1]
    pm = _xy(pc.value(0.5 * (a + b)))
    fix = 0 if direction == "u" else 1
    sigma = _iso_sigma(pair, fix, pb[1 - fix] - pa[1 - fix])
    jets3 = surf.iso_jets(direction, pm[fix], pa[1 - fix], pb[1 - fix], continuity, sigma)
    if not _check_ends(pair, jets3[0]):
        return None
    return jets3[0], jets3[1], (jets3[2] if continuity >= 2 else None)


def _try_exact(pair, continuity, cache, pcd=None):
    """Exact jets of an iso-line edge, or None (then the caller fits).

    pcd: the edge's ``pcurve`` triple, if already known."""
    pc, a, b = pcurve(pair.edge, pair.face, pair.name) if pcd is None else pcd
    ends = _line_ends(pc, a, b)
    direction = _iso_direction(pc, a, b, cache, ends)
    if direction is None:                     # iso on S <=> iso on its NURBS form
        return None
    surface = pair.face.Surface
    if type(surface).__name__ in ANALYTIC_KINDS:
        return _analytic_exact(pair, continuity, pc, a, b, direction, cache, surface, ends)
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
