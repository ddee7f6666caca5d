"""Where the cap's boundary data need u-knots: breaks placed from the data (DESIGN.md).

The boundary data ``B_o, B_v, B_vv`` of :class:`join.Boundary` are smooth in
u except at known points:

* the corners (singular, joined C2 by the smoothstep): multiplicity 4;
* the ends of the corner blends (the C4 bump of :func:`join.bump_step`
  ends at ``t = d``): multiplicity 2;
* the interior knots of the sides' jets ``C, D, E`` (continuity ``p - m``;
  ``B_vv`` contains ``C''``, ``D'``, ``E``), only for sides with few knots:
  every break costs poles and pole-evaluation accuracy, and the many knots
  of a long fitted side join smooth data almost smoothly;
* the breaks of the cubic D_v space (corners and thirds of the sides), multiplicity 4 so
  that the cubic space and its products nest in the degree-6 one.

Between two breaks the data are analytic and a few degree-6 spans fit them
to rounding; uniform spans across a kink converge only like ``h^(c + 1)``.

A break list is a pair of arrays ``(u, mult)`` on [0, 1); pieces between
consecutive breaks are subdivided uniformly by :func:`knots_from_pieces`.
"""
import functools
import weakref

import numpy as np

from ...nurbs.knots import breaks_and_mults
from ...nurbs.tolerances import KNOT_TOL
from .join import smoothstep
from .space import periodic_knots

#: Degree of the boundary fit in u.
DEGREE = 6
#: Spans of the cubic D_v per side of an n > 1 hole (uniform in u; its breaks
#: are C2 breaks of the boundary space).
DV_SPANS = 3
#: Multiplicity (C2 in degree 6) of the corner, blend and coarse breaks.
C2_MULT = 4
#: Sides with more interior jet knots than this get no breaks there.
MAX_JET_BREAKS = 16
#: Continuity of the data at a jet knot up to which it is a break even on a side with
#: more than MAX_JET_BREAKS knots.
KINK_CONT = 0
#: Multiplicity of a blend end (the C4 bump of :func:`join.bump_step`: C4 in degree 6).
BLEND_MULT = 2
#: Two breaks closer than this (in u) are merged.
MERGE_TOL = 1e-9


def dv_fractions():
    """Breaks of the cubic D_v inside a side (n > 1), as fractions of its u-interval, (DV_SPANS,)."""
    return np.arange(DV_SPANS) / DV_SPANS


_S_TABLE = np.linspace(0.0, 1.0, 257)
_H_TABLE = smoothstep(_S_TABLE)[0]


def smoothstep_inverse(y):
    """``s`` with ``h(s) = y`` for the quintic smoothstep, vectorised.

    Start from a table (h is monotone), then Newton steps.
    """
    y = np.clip(np.asarray(y, float), 0.0, 1.0)
    s = np.interp(y, _H_TABLE, _S_TABLE)
    for _ in range(3):
        h = smoothstep(s, 1)
        s = np.where(h[1] > 1e-8, s - (h[0] - y) / np.maximum(h[1], 1e-8), s)
    return np.clip(s, 0.0, 1.0)


_JET_KNOTS = weakref.WeakKeyDictionary()


def _jet_knots(side, need_e):
    """Interior knots t in (0, 1) of a side's jets and the data's continuity there
    (cached per jet curve C: a hole is filled from the same Side objects again).

    Returns (t, cont): ``cont`` = continuity of (C'', D', E) at ``t``.
    """
    key = (side.D, side.E if need_e else None)
    hit = _JET_KNOTS.get(side.C)
    if hit is not None and hit[0][0] is key[0] and hit[0][1] is key[1]:
        return hit[1]
    res = _jet_knots_uncached(side, need_e)
    _JET_KNOTS[side.C] = (key, res)
    return res


def _jet_knots_uncached(side, need_e):
    out = {}
    for curve, loss in ((side.C, 2), (side.D, 1), (side.E if need_e else None, 0)):
        if curve is None:
            continue
        brk, mlt = breaks_and_mults(curve.knots, KNOT_TOL)
        a, b = curve.domain
        for t, m in zip(brk, mlt):
            t = float((t - a) / (b - a))
            if MERGE_TOL < t < 1 - MERGE_TOL:
                c = curve.degree - int(m) - loss
                key = round(t, 12)
                out[key] = min(out.get(key, c), c)
    t = np.array(sorted(out), float)
    return t, np.array([out[k] for k in sorted(out)], int)


@functools.lru_cache(maxsize=16)
def _blend_breaks(d):
    """s of the blend ends t = d and t = 1 - d (t = 1 - h(s))."""
    return smoothstep_inverse(np.array([d, 1 - d]))


def side_breaks(bnd, k):
    """Breaks of side ``k`` in its own u-interval, as ``(u, mult)`` arrays.

    Parameters
    ----------
    bnd : join.Boundary
    k : int, side index

    Returns
    -------
    (ndarray (r,), ndarray of int (r,)) : u in ``[u_j, u_{j+1})`` (the corner
    ``u_j`` first for n > 1) and multiplicities.
    """
    n = bnd.hole.n
    j = n - 1 - k
    a, b = bnd.breaks[j], bnd.breaks[j + 1]
    side = bnd.hole.sides[k]
    t, cont = _jet_knots(side, bnd.need_e)
    if t.size > MAX_JET_BREAKS:
        # many knots: keep only the kinks (data at most C0 there), where uniform spans
        # converge slowest; the many knots of a long fitted side join almost smoothly
        kink = cont <= KINK_CONT
        t, cont = (t[kink], cont[kink]) if kink.sum() <= MAX_JET_BREAKS else \
            (np.zeros(0), np.zeros(0, int))
    mult = np.clip(DEGREE - np.maximum(cont, 0), 1, DEGREE)
    if n == 1:                                # t = 1 - u, no corners
        s = 1 - t
        s0 = np.arange(8) / 8                  # coarse breaks of the cubic D_v
        m0 = np.full(8, C2_MULT)
    else:                                     # t = 1 - h(s)
        s = smoothstep_inverse(1 - t)
        d = bnd.blend
        dv = dv_fractions()                                   # corner + D_v breaks
        s0 = np.concatenate([dv, _blend_breaks(d)]) if 0 < d < 0.5 else dv
        m0 = np.where(np.arange(s0.size) < dv.size, C2_MULT, BLEND_MULT)
    return a + (b - a) * np.concatenate([s0, s]), np.concatenate([m0, mult])


def merge(u, mult):
    """Sorted unique breaks (closer than MERGE_TOL merged, largest multiplicity kept)."""
    u = np.mod(np.asarray(u, float), 1.0)
    u[u > 1 - MERGE_TOL] = 0.0
    order = np.argsort(u, kind="stable")
    u, mult = u[order], np.asarray(mult, int)[order]
    new = np.r_[True, np.diff(u) > MERGE_TOL]
    grp = np.cumsum(new) - 1
    mm = np.zeros(grp[-1] + 1, int)
    np.maximum.at(mm, grp, mult)
    return u[new], mm


def knots_from_pieces(u, mult, pieces):
    """Degree-6 periodic knots: breaks ``u`` (mult), piece i cut into ``pieces[i]`` spans.

    Parameters
    ----------
    u : ndarray (r,), sorted breaks in [0, 1), u[0] == 0
    mult : ndarray of int (r,)
    pieces : ndarray of int (r,), spans of the piece ``[u_i, u_{i+1}]``

    Returns
    -------
    ndarray : unwrapped periodic knots
    """
    pieces = np.asarray(pieces, int)
    ends = np.append(u[1:], 1.0)
    first = np.repeat(np.cumsum(pieces) - pieces, pieces)
    local = np.arange(first.size) - first                      # 0..k-1 inside each piece
    i = np.repeat(np.arange(u.size), pieces)
    brk = u[i] + (ends - u)[i] * local / pieces[i]
    mlt = np.where(local == 0, np.asarray(mult, int)[i], 1)
    return periodic_knots(brk, mlt, DEGREE)
