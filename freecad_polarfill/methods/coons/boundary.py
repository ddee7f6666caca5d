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
    k = c.knots[np.abs(c.knots - 0.5).argmin()]
    left, right = split_unit(c, float(k) if 0.0 < abs(k - 0.5) <= SPLIT_SNAP else 0.5)
    return left, reversed_unit(right)


def _all_halves(curves):
    """:func:`_halves` of several curves; those with the same degree and knots (a side's
    edge and field, the sides of a symmetric hole) in one split of their poles side by side
    (Boehm's insertion combines every column alike: the same halves as one at a time)."""
    curves = [spline(c) for c in curves]
    out = [None] * len(curves)
    for idx in knot_groups(curves):
        c0 = curves[idx[0]]
        if len(idx) == 1:
            out[idx[0]] = _halves(c0)
            continue
        points, cols = side_by_side(curves, idx)
        both = _halves(Spline(c0.degree, c0.knots, points))
        for i, c in zip(idx, cols):
            out[i] = tuple(Spline(h.degree, h.knots, h.points[:, c]) for h in both)
    return out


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
