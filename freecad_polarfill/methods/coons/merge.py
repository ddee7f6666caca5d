"""Joining sides that meet at a flat (180 degree) corner (input handling, Yang §2).

An edge split by a seam of the neighbour (a sphere's meridian, a periodic
surface's seam) gives two sides meeting tangentially.  A Coons patch with a
corner there is singular at that point, so such sides are joined into one
side first (while at least three sides remain).  In 4D, after :mod:`prepare`
(end weights 1, so the join's homogeneous points agree):

* ``C^w``: the pieces on ``[0, a]`` and ``[a, 1]`` (``a`` = arc-length share),
  same degree, knot ``a`` of multiplicity p (C0 in the parameter, G1 in 3D);
* field: ``F_1`` on the first piece and, on the second,
  ``a_0 F_2 + l(s) (b H_2' + e H_2)`` with ``l`` linear from 1 at the join to 0,
  ``F_1(1) = a_0 F_2(0) + b H_2'(0) + e H_2(0)`` (same tangent plane, so exact):
  continuous and in the neighbour's tangent plane everywhere.

A *kink* is a nearly flat corner where the neighbours meet with a crease (a
sphere bite across a cylinder / revolution junction that is only C0: the
boundary turns 5 degrees there, the normals 9 degrees).  A patch corner's
tangent plane contains both edge tangents, and at such a corner that plane is
nearly perpendicular to both neighbours' (103 and 110 degrees there), far
beyond the crease.  Such corners are joined too (:func:`kink_flags`,
:func:`crease_join`): the side then has a C0 kink inside, where its field is
the one direction in both tangent planes (along the crease), so the patch is
G1 to both neighbours there and has a C0 line into its interior.
"""
import numpy as np

from ...nurbs import Curve
from ...nurbs.tolerances import FLAT_CREASE_DEG, KINK_MIN_SINE, KINK_PLANE_DEG, KINK_TURN_DEG
from .spline4 import Spline
from .splines import angle_deg, at, combine, cross3, hodograph, to3

#: Corners within this many degrees of 180, with normals within it too, are joined.
JOIN_DEG = 0.1


def flat_flags(sides):
    """``flags[k]``: sides k-1 and k meet at a flat corner, for all corners at once.

    A corner is flat where the end tangent of side k-1 and the start tangent
    of side k, and the unit normals ``C' x D`` there, agree within ``JOIN_DEG``.

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    return _flat(*_frames(sides))


def _flat(ta, na, tb, nb, turn=None):
    """:func:`flat_flags` from :func:`_frames`; ``turn``: ``angle_deg(ta, tb)`` if known."""
    turn = angle_deg(ta, tb) if turn is None else turn
    return (turn < JOIN_DEG) & (angle_deg(na, nb) < JOIN_DEG)


def _frames(sides):
    """End tangents and normals at every corner k: ``(ta, na)`` of side k-1, ``(tb, nb)`` of k."""
    ends = _pole_ends(sides)
    if ends is None:
        c0 = np.array([at(s.Cw, 0.0, 1) for s in sides])                   # (n, 2, 4)
        c1 = np.roll(np.array([at(s.Cw, 1.0, 1) for s in sides]), 1, axis=0)
        f0 = np.array([at(s.Fw, 0.0)[0] for s in sides])
        f1 = np.roll(np.array([at(s.Fw, 1.0)[0] for s in sides]), 1, axis=0)
    else:
        E, F = ends
        prev = np.arange(-1, len(sides) - 1)                              # np.roll(., 1)
        c0, c1, f0, f1 = E[:, 0], E[prev, 1], F[:, 0], F[prev, 1]
    ta, tb = to3(c1[:, 0], c1[:, 1]), to3(c0[:, 0], c0[:, 1])
    return ta, cross3(ta, to3(c1[:, 0], f1)), tb, cross3(tb, to3(c0[:, 0], f0))


def _pole_ends(sides):
    """Every side's ``[[C^w(0), C^w'(0)], [C^w(1), C^w'(1)]]`` (n, 2, 2, 4) and ``[F(0), F(1)]``
    (n, 2, 4) from the poles (:meth:`spline4.Spline.ends`, NURBS Book eq. 3.7), or None
    unless every curve is a 4D :class:`Spline` clamped on [0, 1]: there ``splines.at`` at
    0 and 1 returns these very numbers (``Spline._end``), here without its per-call work."""
    n = len(sides)
    E, F = np.empty((n, 2, 2, 4)), np.empty((n, 2, 4))
    for i, s in enumerate(sides):
        for c in (s.Cw, s.Fw):
            if not isinstance(c, Spline) or c.dim != 4:
                return None
            U, p = c.knots, c.degree
            if not (U[0] == U[p] == 0.0 and U[-1] == U[-p - 1] == 1.0):
                return None
        E[i] = s.Cw.ends()
        F[i] = s.Fw.ends()[:, 0]
    return E, F


def _unit(v):
    """Rows of v scaled to length 1 (zero rows stay zero)."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0.0, n, 1.0)


def kink_flags(sides):
    """``flags[k]``: sides k-1 and k meet at a kink (see the module docstring), all corners.

    Criterion: the corner is not flat (:func:`flat_flags`) but nearly (its
    tangents turn by less than ``KINK_TURN_DEG``), the plane of its two edge
    tangents makes more than ``KINK_PLANE_DEG`` with either neighbour's tangent
    plane, and the crease direction ``na x nb`` (in both planes) is transversal
    to both tangents (sine above ``KINK_MIN_SINE``), so the join of
    :func:`crease_join` exists.  (A triangle cut off a cube's vertex has corner
    planes 55 degrees off its faces but turns 120 degrees: an ordinary corner.)

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    return _kinks(*_frames(sides))


def needs_join(sides):
    """True if any corner is flat or a kink (:func:`join_flat` has work), one frame pass."""
    frames = _frames(sides)
    return bool(_flat(*frames).any() or _kinks(*frames).any())


def _kinks(ta, na, tb, nb, flat=None):
    """:func:`kink_flags` from :func:`_frames`; ``flat``: :func:`_flat` of them if known.

    Where no corner turns by less than ``KINK_TURN_DEG`` (every ordinary hole) the
    answer is known without the planes and the crease.
    """
    turn = angle_deg(ta, tb)
    near = turn < KINK_TURN_DEG
    if not near.any():
        return near
    flat = _flat(ta, na, tb, nb, turn) if flat is None else flat
    nc = cross3(ta, tb)
    ok = np.linalg.norm(nc, axis=1) > 0.0
    nc[~ok] = na[~ok]
    tilt = np.maximum(*(np.minimum(a, 180.0 - a) for a in (angle_deg(nc, na), angle_deg(nc, nb))))
    d = _unit(cross3(na, nb))
    sines = [np.linalg.norm(cross3(d, _unit(t)), axis=1) for t in (ta, tb)]
    return (~flat & near & ok & (tilt > KINK_PLANE_DEG) & (np.minimum(*sines) > KINK_MIN_SINE))


def is_flat(prev, side):
    """True if side ``prev`` ends where ``side`` starts tangentially, same normal."""
    return bool(flat_flags([prev, side])[1])


def _concat(c1, c2, a):
    """Clamped curves on [0, 1] of one degree joined at parameter a (C0 knot)."""
    p = max(c1.degree, c2.degree)
    c1, c2 = c1.elevate_degree(p - c1.degree), c2.elevate_degree(p - c2.degree)
    k1, k2 = c1.knots * a, a + c2.knots * (1 - a)
    knots = np.r_[k1[:-1], k2[p + 1:]]
    pts = np.concatenate([c1.points, c2.points[1:]])
    return Curve(p, knots, pts)


def _length(cw, m=129):
    x = cw(np.linspace(0, 1, m))
    x = x[:, :3] / x[:, 3:]
    return float(np.linalg.norm(np.diff(x, axis=0), axis=1).sum())


def join(s1, s2):
    """One SideData from two that meet at a flat corner."""
    from .prepare import SideData
    h2 = s2.Cw
    b0 = [at(s2.Fw, 0.0)[0], at(h2, 0.0, 1)[1], at(h2, 0.0)[0]]
    c, *_ = np.linalg.lstsq(np.stack(b0, 1), at(s1.Fw, 1.0)[0], rcond=None)
    f2 = combine([((c[0], c[0]), s2.Fw), ((c[1], 0.0), hodograph(h2)),
                  ((c[2], 0.0), h2)])
    l1, l2 = _length(s1.Cw), _length(s2.Cw)
    a = l1 / (l1 + l2)
    cw = _concat(s1.Cw, s2.Cw, a)
    fw = _concat(s1.Fw, f2, a)
    return SideData(f"{s1.name} + {s2.name}", None, None, cw, fw, 0.5, False,
                    s1.pieces + s2.pieces)


def _joined(sides, k, how):
    merged = how(sides[k - 1], sides[k])
    return [merged] + sides[1:-1] if k == 0 else sides[:k - 1] + [merged] + sides[k + 1:]


def _next_corner(sides):
    """``(k, join function)`` of the next corner to join on a hole with kinks, or None.

    Kinks first (a patch corner there cannot be near either neighbour), then
    creased flat corners (:func:`_flat_and_creased`: at a singular patch corner
    the §7.1 residual of the two planes spreads far along the edges), then
    flat corners where the normal curvature jumps (a patch corner there is
    singular and no twist keeps both planes: :func:`twist.balance_singular`),
    then the other flat corners.  All flags from one frame pass (:func:`_frames`).
    """
    from .prepare import curvature_jumps
    frames = _frames(sides)
    kinks = np.flatnonzero(_kinks(*frames))
    if kinks.size:
        return int(kinks[0]), crease_join
    flat = _flat(*frames)
    if not flat.any():
        return None
    creased = flat & (angle_deg(frames[1], frames[3]) > FLAT_CREASE_DEG)
    if creased.any():
        return int(np.flatnonzero(creased)[0]), join
    pts = np.concatenate([s.Cw.points[:, :3] / s.Cw.points[:, 3:] for s in sides])
    jumps = curvature_jumps(sides, float(np.linalg.norm(np.ptp(pts, axis=0))), flat)
    return (jumps or [int(np.flatnonzero(flat)[0])])[0], join


def _flat_and_creased(sides):
    """:func:`flat_flags` and, of those, the corners whose normals differ by more than
    ``FLAT_CREASE_DEG`` (a crease below ``JOIN_DEG``; fitted jets of one surface at
    a seam agree within 1e-3 degrees)."""
    ta, na, tb, nb = _frames(sides)
    flat = _flat(ta, na, tb, nb)
    return flat, flat & (angle_deg(na, nb) > FLAT_CREASE_DEG)


def join_flat(sides, min_sides=3, frames=None, with_flags=False):
    """Sides with every flat corner joined away (while more than ``min_sides`` remain).

    On a hole with kinks (:func:`kink_flags`) or creased flat corners those are
    joined first, in the order of :func:`_next_corner`; otherwise the first flat
    corner goes first, as before.

    Parameters
    ----------
    sides : list of SideData
    min_sides : int
    frames : tuple, optional
        :func:`_frames` of ``sides`` if already computed.
    with_flags : bool
        Also return :func:`flat_flags` of the result where the last pass
        computed it (else None).

    Returns
    -------
    list of SideData[, ndarray of bool (n,) or None]
    """
    sides = list(sides)
    frames = _frames(sides) if frames is None else frames
    flags = _flat(*frames)
    kinked = bool(_kinks(*frames).any()
                  or (flags & (angle_deg(frames[1], frames[3]) > FLAT_CREASE_DEG)).any())
    while len(sides) > min_sides:
        if kinked:
            nxt = _next_corner(sides)
            if nxt is None:                           # no kink, no flat corner left
                flags = np.zeros(len(sides), bool)
                break
            sides, flags = _joined(sides, *nxt), None
            continue
        flags = flat_flags(sides) if flags is None else flags
        flat = np.flatnonzero(flags)
        if not flat.size:
            break
        sides, flags = _joined(sides, int(flat[0]), join), None   # the first flat corner
    return (sides, flags) if with_flags else sides


def crease_join(s1, s2):
    """One SideData from two that meet at a kink (:func:`kink_flags`).

    The join vector ``d`` is the crease direction ``n_1 x n_2`` (3D, into the
    hole), in both tangent planes: ``d = a_i F_i + b_i H_i' + e_i H`` exactly for
    both pieces (4D least squares, end weights 1 so the pieces share ``H``).
    Each field is then moved within its planes to ``d`` at the join,
    ``F_1 -> (1 + s (a_1 - 1)) F_1 + s (b_1 H_1' + e_1 H_1)`` (s: 0 at the far end,
    1 at the join) and mirrored on the second piece: continuous, in the
    neighbour's tangent planes everywhere (``a_i > 0``, scaled to mean 1).
    """
    from .prepare import SideData
    h1, h2 = at(s1.Cw, 1.0, 1), at(s2.Cw, 0.0, 1)
    f1, f2 = at(s1.Fw, 1.0)[0], at(s2.Fw, 0.0)[0]
    n1 = np.cross(to3(h1[0], h1[1]), to3(h1[0], f1))
    n2 = np.cross(to3(h2[0], h2[1]), to3(h2[0], f2))
    d3 = _unit(np.cross(n1, n2))
    if np.cross(to3(h1[0], h1[1]), d3) @ n1 < 0.0:
        d3 = -d3
    d = np.r_[d3 * h1[0][3], 0.0]
    c1, *_ = np.linalg.lstsq(np.stack([f1, h1[1], h1[0]], 1), d, rcond=None)
    c2, *_ = np.linalg.lstsq(np.stack([f2, h2[1], h2[0]], 1), d, rcond=None)
    g = 2.0 / (c1[0] + c2[0])
    c1, c2 = c1 * g, c2 * g
    fa = combine([((1.0, c1[0]), s1.Fw), ((0.0, c1[1]), hodograph(s1.Cw)), ((0.0, c1[2]), s1.Cw)])
    fb = combine([((c2[0], 1.0), s2.Fw), ((c2[1], 0.0), hodograph(s2.Cw)), ((c2[2], 0.0), s2.Cw)])
    a = _length(s1.Cw) / (_length(s1.Cw) + _length(s2.Cw))
    return SideData(f"{s1.name} + {s2.name}", None, None, _concat(s1.Cw, s2.Cw, a),
                    _concat(fa, fb, a), 0.5, False, s1.pieces + s2.pieces)
