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
from .spline4 import reversed_unit, split_unit
from .splines import at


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


def _halves(c):
    k = c.knots[np.argmin(np.abs(c.knots - 0.5))]
    left, right = split_unit(c, float(k) if 0.0 < abs(k - 0.5) <= SPLIT_SNAP else 0.5)
    return left, reversed_unit(right)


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
    for k, s in enumerate(sides):
        (cl, cr), (fl, fr) = _halves(s.Cw), _halves(s.Fw)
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
