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
"""
import numpy as np

from ...nurbs import Curve
from .splines import angle_deg, at, combine, hodograph, to3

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
    c0 = np.array([at(s.Cw, 0.0, 1) for s in sides])                   # (n, 2, 4)
    c1 = np.array([at(s.Cw, 1.0, 1) for s in sides])
    f0 = np.array([at(s.Fw, 0.0)[0] for s in sides])
    f1 = np.array([at(s.Fw, 1.0)[0] for s in sides])

    def frame(c, f):
        tan = to3(c[:, 0], c[:, 1])
        return tan, np.cross(tan, to3(c[:, 0], f))

    (ta, na), (tb, nb) = frame(np.roll(c1, 1, axis=0), np.roll(f1, 1, axis=0)), frame(c0, f0)
    return (angle_deg(ta, tb) < JOIN_DEG) & (angle_deg(na, nb) < JOIN_DEG)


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


def join_flat(sides, min_sides=3):
    """Sides with every flat corner joined away (while more than ``min_sides`` remain)."""
    sides = list(sides)
    while len(sides) > min_sides:
        flat = np.flatnonzero(flat_flags(sides))
        if not flat.size:
            break
        k = int(flat[0])                       # the first flat corner, as before
        merged = join(sides[k - 1], sides[k])
        sides = [merged] + sides[1:-1] if k == 0 else sides[:k - 1] + [merged] + sides[k + 1:]
    return sides
