"""Boundary splitting at midpoints (Yang 2006 §3).

Each side ``C_k^w`` (end weights 1 after :mod:`prepare`) is split at its
parametric midpoint into ``CL_k`` and ``CR_k`` (SPLIT(C, 0.5)); ``CR_k`` and
its field are reversed, so that every half runs *from a corner to a midpoint*
on [0, 1].  Corner k then owns two halves: ``out`` = ``CL_k`` (the patch's
``v = 0`` edge, parameter u) and ``inn`` = reversed ``CR_{k-1}`` (the patch's
``u = 0`` edge, parameter v).  Both halves of one side share the midpoint
weight ``w_k(1/2)`` and have opposite homogeneous end derivatives there, so
condition (1) holds at corners and midpoints.

Yang's Möbius step that enforces condition (2) (eq. 3) is reported here as a
margin (:func:`weight_margins`) and checked against the final weights.
"""
from dataclasses import dataclass

import numpy as np

from ...nurbs import Curve
from .spline4 import Spline, einsum, knot_groups, reversed_unit, side_by_side, split_unit, spline
from .splines import at, to3


@dataclass
class Half:
    """Half of a side, from a corner (t = 0) to the side's midpoint (t = 1).

    Attributes
    ----------
    edge : Curve
        4D non-rational ``C^w`` of the half on [0, 1].
    field : Curve
        4D cross-derivative field ``(A, 0)`` along it (into the hole).
    side : int
        Index of the side it belongs to.
    """
    edge: Curve
    field: Curve
    side: int


#: A knot this close to the midpoint parameter is the split point (no sliver span).
SPLIT_SNAP = 1e-8
#: Largest pole move (relative to the hole size) allowed to make the two
#: tangents at a flat corner collinear (a tenth of the 1e-7 G0 promise).
FLAT_ALIGN_RTOL = 1e-8
#: Tangents within this angle (radians) of 180 degrees count as a flat corner here.
FLAT_ALIGN_RAD = 1e-4


def _halves(c):
    left, right = split_unit(c, _split_point(c)[0])
    return left, reversed_unit(right)


def _all_halves(curves):
    """:func:`_halves` of several curves; those with the same degree and knots (a side's
    edge and field, the sides of a symmetric hole) in one split of their poles side by side
    (Boehm's insertion combines every column alike: the same halves as one at a time), and
    the groups with different knots but the same degree, dimension and insertion count in
    one stacked insertion (:func:`_split_stacked`)."""
    curves = [spline(c) for c in curves]
    out = [None] * len(curves)
    single, stacks = [], {}
    for idx in knot_groups(curves):
        c0 = curves[idx[0]]
        if len(idx) == 1:
            single.append(idx[0])
            continue
        points, cols = side_by_side(curves, idx)
        both = _halves(Spline(c0.degree, c0.knots, points))
        for i, c in zip(idx, cols):
            out[i] = tuple(Spline(h.degree, h.knots, h.points[:, c]) for h in both)
    for i in single:
        c = curves[i]
        t, k, r = _split_point(c)
        if r > 0 and c.degree <= k < c.knots.size - c.degree - 1:
            stacks.setdefault((c.degree, r, c.dim), []).append((i, t, k))
        else:
            out[i] = _halves(c)
    for (p, r, _), items in stacks.items():
        if len(items) == 1:
            out[items[0][0]] = _halves(curves[items[0][0]])
            continue
        for (i, _, _), h in zip(items, _split_stacked([curves[i] for i, _, _ in items], p, r,
                                                       [t for _, t, _ in items],
                                                       [k for _, _, k in items])):
            out[i] = h
    return out


def _split_point(c):
    """Where :func:`_halves` splits ``c`` (the knot nearest 1/2 within ``SPLIT_SNAP``, else
    1/2), its span ``k`` (last knot <= t) and how often :func:`spline4.split_unit` inserts it."""
    U = c.knots
    k = U[np.abs(U - 0.5).argmin()]
    t = float(k) if 0.0 < abs(k - 0.5) <= SPLIT_SNAP else 0.5
    return t, int(U.searchsorted(t, side="right")) - 1, c.degree - int((U == t).sum())


def _split_stacked(curves, p, r, ts, ks):
    """:func:`_halves` of curves of one degree p that each need t inserted r times, their
    Boehm windows stacked: the numbers of :func:`spline4.split_unit` (NURBS Book A5.1
    repeated; the same factors ``(t - u_lo) / (u_hi - u_lo)`` and the same new poles
    ``a P_i + (1 - a) P_(i-1)``, element by element) in one pass for all of them.

    Parameters
    ----------
    curves : list of Spline
        Open, on [0, 1], the same dimension d.
    p, r : int
    ts : list of float
        Split parameters, inside (0, 1), not knots of full multiplicity.
    ks : list of int
        Spans of ts (last knot index <= t), p <= k < n.

    Returns
    -------
    list of (Spline, Spline)
        ``(left, reversed right)`` per curve, as :func:`_halves`.
    """
    c = len(curves)
    t = np.array(ts)
    kk = np.array(ks)
    # knots U2[k - p + 1 .. k + r + p] of the repeated insertion: U[k-p+1..k], t x r, U[k+1..k+p]
    Uw = np.empty((c, 2 * p + r))
    for j, (cv, k) in enumerate(zip(curves, ks)):
        Uw[j, :p] = cv.knots[k - p + 1:k + 1]
        Uw[j, p + r:] = cv.knots[k + 1:k + p + 1]
    Uw[:, p:p + r] = t[:, None]
    hi = Uw[:, p + r:]                                            # (c, p)
    lo = Uw[:, np.arange(r)[:, None] + np.arange(p)]              # (c, r, p): step j
    a = ((t[:, None, None] - lo) / (hi[:, None, :] - lo))[..., None]
    b = 1.0 - a
    W = np.empty((c, p + r + 1, curves[0].dim))
    for j, (cv, k) in enumerate(zip(curves, ks)):
        W[j, :p + 1] = cv.points[k - p:k + 1]
    for j in range(1, r + 1):
        W[:, p + j] = W[:, p + j - 1]
        W[:, j:p + j] = a[:, j - 1] * W[:, j:p + j] + b[:, j - 1] * W[:, j - 1:p + j - 1]
    return [_cut(cv, p, r, float(tj), k, W[j]) for j, (cv, tj, k) in enumerate(zip(curves, t, kk))]


def _cut(cv, p, r, t, k, W):
    """The two halves of :func:`_split_stacked` for one curve from its window W (p + r + 1, d):
    :func:`spline4.split_unit`'s knots and poles, the right half reversed (:func:`_halves`)."""
    U, P = cv.knots, cv.points
    k = int(k)
    ul = np.empty(k + r + 2)                 # U2[:k + r + 1] and t, mapped onto [0, 1]
    ul[:k + 1], ul[k + 1:] = U[:k + 1], t
    ur = np.empty(U.size - k + p)            # t and U2[k + r - p + 1:]: t p + 1 times, U[k + 1:]
    ur[:p + 1], ur[p + 1:] = t, U[k + 1:]
    ul = (ul - U[0]) / (t - U[0])
    ur = (ur - t) / (U[-1] - t)
    for v in (ul, ur):
        v[:p + 1], v[-p - 1:] = 0.0, 1.0
    left = np.empty((k - p + r + 1, P.shape[1]))
    left[:k - p], left[k - p:] = P[:k - p], W[:r + 1]
    right = np.empty((P.shape[0] - k + p, P.shape[1]))   # W[r:] and P[k + 1:]
    right[:p + 1], right[p + 1:] = W[r:], P[k + 1:]
    return Spline(p, ul, left), reversed_unit(Spline(p, ur, right))


def split_halves(sides):
    """The two halves at every corner.

    Parameters
    ----------
    sides : list of SideData

    Returns
    -------
    out, inn : list of Half
        ``out[k]`` = first half of side k; ``inn[k]`` = second half of side
        k - 1, reversed (both start at corner k).
    """
    first, second = [], []
    halves = _all_halves([c for s in sides for c in (s.Cw, s.Fw)])
    for k in range(len(sides)):
        (cl, cr), (fl, fr) = halves[2 * k], halves[2 * k + 1]
        first.append(Half(cl, fl, k))
        second.append(Half(cr, fr, k))
    n = len(sides)
    return first, [second[k - 1] for k in range(n)]


def weight_margins(halves):
    """Yang's condition (2): ``E4(CL(1)) - E4(CL'(1)) / 3`` and its corner analogue.

    Returns
    -------
    ndarray, shape (len(halves), 2)
        ``w - |w'| / 3`` at the corner end and the midpoint end of each half
        (the weights of the cubic Hermite control points next to the ends);
        positive means no negative weight from the boundary data.
    """
    out = []
    for h in halves:
        d0, d1 = at(h.edge, 0.0, 1), at(h.edge, 1.0, 1)
        out.append([d0[0, 3] - abs(d0[1, 3]) / 3.0, d1[0, 3] - abs(d1[1, 3]) / 3.0])
    return np.array(out)


def _tangent(edge):
    """Corner point (4,), 4D end derivative (4,) and 3D tangent (3,) at t = 0."""
    d = at(edge, 0.0, 1)
    return d[0], d[1], to3(d[0], d[1])


def _with_tangent(edge, c0, t3):
    """The half with its 3D tangent at t = 0 set to ``t3`` by moving pole 1 (3D part).

    ``C'(0) = p / (u_{p+1} - u_0) (P_1 - P_0)`` (NURBS Book eq. 3.7 on the
    homogeneous poles) and ``to3(C, C') = (C'_xyz - C'_w x) / w``, so the
    3D tangent changes by ``delta`` when ``P_1``'s first three coordinates
    change by ``w delta (u_{p+1} - u_0) / p``; ``P_1``'s weight stays.
    Returns (new edge, 3D displacement of pole 1).
    """
    s = spline(edge)
    p, U = s.degree, s.knots
    P = s.points.copy()
    step = c0[3] * (t3 - to3(c0, at(edge, 0.0, 1)[1])) * (U[p + 1] - U[0]) / p
    P[1, :3] += step
    return Spline(p, U, P), float(np.linalg.norm(step) / P[1, 3])


def _flat_candidates(out, inn, slack=2.0):
    """Corners whose two unit tangents nearly cancel (``|u_a + u_b| <= slack *
    FLAT_ALIGN_RAD``), all corners at once; :func:`align_flat_corners` decides on these."""
    d = np.array([at(h.edge, 0.0, 1) for h in out + inn])                 # (2n, 2, 4)
    t = to3(d[:, 0], d[:, 1])
    u = t / np.sqrt(einsum("ij,ij->i", t, t))[:, None]
    n = len(out)
    s = u[:n] + u[n:]
    return np.flatnonzero(np.sqrt(einsum("ij,ij->i", s, s)) <= slack * FLAT_ALIGN_RAD)


def align_flat_corners(out, inn, size):
    """Make the two halves' tangents at every flat corner exactly collinear.

    At a flat (180 degree) corner the patch is singular and its normal next to
    the corner is ``H'(0) x S_v`` with ``S_v -> G'(0)``, the other half's
    tangent: a fit error of the jets that tilts ``G'(0)`` out of ``H``'s tangent
    plane (1e-7 rad on a revolved sheet's seam) becomes the residual of
    :func:`compat.boundary_cross` and tilts the patch's tangent plane over a
    stretch where the cross derivative's transversal part is still smaller than
    it (0.45 deg measured there).  Turning both tangents onto their bisector
    (pole 1 of each half moves by at most ``FLAT_ALIGN_RTOL * size``; the
    midpoint ends keep their derivatives when a half has >= 4 poles) makes
    ``G'(0)`` a combination of ``H'(0)`` and ``H(0)``: no residual, the
    tangent planes are kept up to the corner.

    Parameters
    ----------
    out, inn : list of Half
        From :func:`split_halves` (changed in place).
    size : float
        Hole size (bounding-box diagonal).

    Returns
    -------
    list of int
        Corners aligned.
    """
    done = []
    for k in map(int, _flat_candidates(out, inn)):
        a, b = out[k], inn[k]
        if min(spline(a.edge).n_ctrl, spline(b.edge).n_ctrl) < 4:
            continue
        (pa, _, ta), (pb, _, tb) = _tangent(a.edge), _tangent(b.edge)
        ua, ub = ta / np.linalg.norm(ta), tb / np.linalg.norm(tb)
        if not np.linalg.norm(ua + ub) <= FLAT_ALIGN_RAD:
            continue
        d = (ua - ub) / np.linalg.norm(ua - ub)
        ea, ma = _with_tangent(a.edge, pa, np.linalg.norm(ta) * d)
        eb, mb = _with_tangent(b.edge, pb, -np.linalg.norm(tb) * d)
        if max(ma, mb) > FLAT_ALIGN_RTOL * size:
            continue
        out[k] = Half(ea, a.field, a.side)
        inn[k] = Half(eb, b.field, b.side)
        done.append(k)
    return done
