"""Where the cap's boundary data need u-knots: breaks placed from the data (DESIGN.md).

The boundary data ``B_o, B_v, B_vv`` of :class:`join.Boundary` are smooth in
u except at known points:

* the corners (singular, joined C2 by the smoothstep): multiplicity 4;
* the ends of the corner blends (the C4 bump of :func:`join.bump_step`
  ends at ``t = d``): multiplicity 2;
* the interior knots of the sides' jets ``C, D, E`` (continuity ``p - m``;
  ``B_vv`` contains ``C''``, ``D'``, ``E``), only for sides with few knots:
  every break costs poles and pole-evaluation accuracy, and the many knots
  of a long fitted side join smooth data almost smoothly; on a fitted side
  a smooth knot where the jets' top derivative barely jumps
  (:func:`knot_jumps`) is no break at all: the data are as smooth there as
  between knots, and the pieces' spans follow the data, not the jets' knot
  density (a C2 break costs 3 poles, a simple one still splits the side into
  pieces of at least one span each: the sphere holes' caps, 4 sides,
  312 -> 180 -> 140 poles); on a side with kinks the smooth knots next to a
  kink that rings (``RING_RTOL``) and the side's end knots stay breaks
  (:func:`_soft_knots`; ellipsoid 393 -> 330 u-poles, saddle 466 -> 414);
* the breaks of the cubic D_v space (corners and thirds of the sides), multiplicity 4 so
  that the cubic space and its products nest in the degree-6 one.

Between two breaks the data are analytic and a few degree-6 spans fit them
to rounding; uniform spans across a kink converge only like ``h^(c + 1)``.

A break list is a pair of arrays ``(u, mult)`` on [0, 1); pieces between
consecutive breaks are subdivided uniformly by :func:`knots_from_pieces`.
"""
import functools

import numpy as np

from ...nurbs.knots import breaks_and_mults
from ...nurbs.tolerances import KNOT_TOL
from .construct import row_norms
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
#: Relative effect of a jet knot (:func:`knot_jumps`) under which a smooth knot of a fitted
#: side is no break (the fit's residual check still sees what it leaves).  The
#: bench's fitted sphere and conic sides: <= 1e-5; the sides near kinks of B-spline
#: neighbours (saddle, bumpy, the 12-gon sheet): 1e-3 to 1e-1 (most of them keep their
#: C2 breaks next to a ringing kink anyway, ``RING_RTOL``).  0 turns the rule off.
JUMP_RTOL = 1e-4
#: Relative top-derivative jump (:func:`knot_jumps`) above which a kink's error rings into
#: the next pieces, so that the smooth knots either side of it stay breaks
#: (:func:`_soft_knots`).  The ellipsoid's kinks (C1 knots of its intersection curves):
#: 3e-5 to 0.11; the saddle's (B-spline neighbours' kinks) up to 5e5: without the rule
#: (and without the side-end rule) the saddle takes a second fit pass.  1e-3 and 0.1 give
#: the same passes and figures on the bench holes (ellipsoid 333 / 326 u-poles, 330 here).
RING_RTOL = 1e-2


def dv_fractions():
    """Breaks of the cubic D_v inside a side (n > 1), as fractions of its u-interval, (DV_SPANS,)."""
    return np.arange(DV_SPANS) / DV_SPANS


#: ``np.finfo(float).tiny``, looked up once.
_TINY = np.finfo(float).tiny

_S_TABLE = np.linspace(0.0, 1.0, 257)
_H_TABLE = smoothstep(_S_TABLE)[0]


def smoothstep_inverse(y):
    """``s`` with ``h(s) = y`` for the quintic smoothstep, vectorised.

    Start from a table (h is monotone), then Newton steps.
    """
    y = np.minimum(np.maximum(np.asarray(y, float), 0.0), 1.0)        # clip to [0, 1]
    s = np.interp(y, _H_TABLE, _S_TABLE)
    for _ in range(3):      # join.smoothstep(s, 1)'s h and h' (its products), unstacked
        c = np.minimum(np.maximum(s, 0.0), 1.0)
        c2 = c * c
        h0, h1 = c2 * c * (10 - 15 * c + 6 * c2), 30 * c2 * (1 - c) ** 2
        s = np.where(h1 > 1e-8, s - (h0 - y) / np.maximum(h1, 1e-8), s)
    return np.minimum(np.maximum(s, 0.0), 1.0)


def _jet_knots(side, need_e):
    """Interior knots t in (0, 1) of a side's jets and the data's continuity there.

    Returns (t, cont): ``cont`` = continuity of (C'', D', E) at ``t`` (the
    smallest over the three jets where their knots coincide).  Jets on one knot
    vector (the usual case) are looked at once, with the largest loss.
    """
    groups = {}
    for curve, loss in ((side.C, 2), (side.D, 1), (side.E if need_e else None, 0)):
        if curve is not None:
            key = (curve.degree, curve.domain, curve.knots.tobytes())
            if key not in groups or loss > groups[key][1]:
                groups[key] = (curve, loss)
    ts, cs = [], []
    for curve, loss in groups.values():
        brk, mlt = breaks_and_mults(curve.knots, KNOT_TOL)
        a, b = curve.domain
        t = (brk - a) / (b - a)
        inner = (t > MERGE_TOL) & (t < 1 - MERGE_TOL)
        ts.append(np.round(t[inner], 12))
        cs.append(curve.degree - mlt[inner] - loss)
    t, c = np.concatenate(ts), np.concatenate(cs)
    if len(groups) == 1 or not t.size:
        return t, c.astype(int)
    order = np.lexsort((c, t))
    t, c = t[order], c[order]
    first = np.concatenate([[True], t[1:] != t[:-1]]).nonzero()[0]
    return t[first], c[first].astype(int)          # smallest continuity first in each group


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
    kink = cont <= KINK_CONT
    soft = np.zeros(t.size, bool)             # all_jet_breaks' rule
    if not side.exact and t.size and JUMP_RTOL > 0:
        soft = _soft_knots(kink, knot_jumps(bnd, np.full(t.size, k), t), np.zeros(t.size, int))
    if t.size > MAX_JET_BREAKS:
        # many knots: keep only the kinks (data at most C0 there), where uniform spans
        # converge slowest; the many knots of a long fitted side join almost smoothly
        keep = kink if kink.sum() <= MAX_JET_BREAKS else np.zeros(t.size, bool)
    else:
        keep = ~soft
    t, mult = t[keep], np.clip(DEGREE - np.maximum(cont[keep], 0), 1, DEGREE)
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


def jet_knot_table(bnd):
    """The distinct interior knots of all the sides' jets and the data's continuity there.

    Curves sharing a degree, domain and knot vector are looked at once, with the
    largest loss (as in :func:`_jet_knots`), in one concatenated pass: breaks where
    the knots of a curve differ by more than ``KNOT_TOL``, the smallest continuity of
    a side's curves at each.  Computed once per boundary (:func:`all_jet_breaks` and
    :func:`jump_breaks` both read it).

    Returns
    -------
    side (r,) int, t (r,) side parameters, cont (r,) int; sorted by side, then t
    """
    tab = getattr(bnd, "_jet_knot_table", None)
    if tab is not None:
        return tab
    curves = {}
    for k, side in enumerate(bnd.hole.sides):
        for curve, loss in ((side.C, 2), (side.D, 1), (side.E if bnd.need_e else None, 0)):
            if curve is not None:
                key = (k, curve.degree, curve.domain, curve.knots.tobytes())
                if key not in curves or loss > curves[key][1]:
                    curves[key] = (curve, loss)
    keys, vals = list(curves), list(curves.values())
    kn = [np.asarray(c.knots, float) for c, _ in vals]
    cid = np.arange(len(kn)).repeat([x.size for x in kn])
    K = np.concatenate(kn)
    new = np.empty(K.size, bool)                          # a distinct knot starts here
    new[:1] = True
    np.logical_or(K[1:] - K[:-1] > KNOT_TOL, cid[1:] != cid[:-1], out=new[1:])
    start = new.nonzero()[0]
    mlt = np.empty(start.size, int)
    mlt[:-1], mlt[-1:] = start[1:] - start[:-1], K.size - start[-1:]
    c = cid[start]
    dom = np.array([x[2] for x in keys], float)                     # (curves, 2)
    t = (K[start] - dom[c, 0]) / (dom[c, 1] - dom[c, 0])
    inner = (t > MERGE_TOL) & (t < 1 - MERGE_TOL)
    c, t = c[inner], t[inner].round(12)
    deg = np.array([x[1] for x in keys])
    loss = np.array([v[1] for v in vals])
    cont = deg[c] - mlt[inner] - loss[c]
    side = np.array([x[0] for x in keys])[c]
    order = np.lexsort((cont, t, side))                   # smallest continuity first
    side, t, cont = side[order], t[order], cont[order]
    first = np.empty(side.size, bool)
    first[:1] = True
    np.logical_or(side[1:] != side[:-1], t[1:] != t[:-1], out=first[1:])
    bnd._jet_knot_table = tab = (side[first], t[first], cont[first])
    return tab


def all_jet_breaks(bnd):
    """The jet knots kept as breaks (:func:`side_breaks`), of every side at once.

    The distinct knots of all the sides' jet curves and the smallest
    continuity there (:func:`jet_knot_table`), then the ``MAX_JET_BREAKS`` rule
    per side, and no break where :func:`knot_jumps` finds the jets joining smoothly
    (:func:`_soft_knots`).

    Returns
    -------
    t (r,) side parameters, mult (r,) multiplicities, side (r,) side indices;
    sorted by side, then t
    """
    side, t, cont = jet_knot_table(bnd)
    # many knots: keep only the kinks (data at most C0 there), where uniform spans
    # converge slowest; the many knots of a long fitted side join almost smoothly
    n = bnd.hole.n
    many = np.bincount(side, minlength=n) > MAX_JET_BREAKS
    kinks = np.bincount(side, weights=cont <= KINK_CONT, minlength=n)
    keep = ~many[side] | ((cont <= KINK_CONT) & (kinks[side] <= MAX_JET_BREAKS))
    mult = np.minimum(np.maximum(DEGREE - np.maximum(cont, 0), 1), DEGREE)   # clip
    # a knot of a fitted side where the jets join almost smoothly: no break there (4 poles
    # fewer than the C2 break; :func:`_soft_knots`)
    fitted = np.array([not s.exact for s in bnd.hole.sides])
    cand = fitted[side]
    if cand.any() and JUMP_RTOL > 0:
        soft = np.zeros(t.size, bool)
        soft[cand] = _soft_knots(cont[cand] <= KINK_CONT,
                                 knot_jumps(bnd, side[cand], t[cand]), side[cand])
        keep &= ~soft
    return t[keep], mult[keep], side[keep]


def _soft_knots(kink, jump, side):
    """The smooth jet knots that are no breaks, (r,) bool.

    A knot (not a kink) whose jets join almost smoothly (``jump``, :func:`knot_jumps`,
    at most ``JUMP_RTOL``), except, on a side with kinks, the knots next to a kink
    that rings (its own jump above ``RING_RTOL``: the fit meets the jets' noise there
    and the multiple knots localise it) and the side's first and last knot (next to
    the corners: without them two sides of the cylinder-revolution-cone hole of the
    robustness table refine to 115 and 109 spans instead of 78 and 72, and its G2 on
    the middle 80 % triples, 7.3e-4 -> 2.3e-3).

    Parameters
    ----------
    kink : ndarray (r,) bool, the knots where the data are at most C0 (``KINK_CONT``)
    jump : ndarray (r,), :func:`knot_jumps` at the knots
    side : ndarray of int (r,), the knots' sides, sorted
    """
    r = side.size
    same = side[1:] == side[:-1]
    ring = kink & (jump > RING_RTOL)
    near = np.zeros(r, bool)                           # next to a ringing kink
    near[1:] |= ring[:-1] & same
    near[:-1] |= ring[1:] & same
    ends = np.ones(r, bool)                            # first or last knot of its side
    ends[1:-1] = ~same[:-1] | ~same[1:]
    kinked = np.zeros(int(side.max()) + 1 if r else 0, bool)
    kinked[side[kink]] = True
    return ~kink & (jump <= JUMP_RTOL) & ~((near | ends) & kinked[side])


@functools.lru_cache(maxsize=None)
def _factorials(p):
    """0!, 1!, ..., p! as floats (np.cumprod of 1, 1, 2, ..., p), shape (p + 1,), cached."""
    fact = np.cumprod(np.concatenate(([1.0], np.arange(1.0, p + 1))))
    fact.flags.writeable = False
    return fact


def knot_jumps(bnd, side, t):
    """Relative effect of the jets' top-derivative jumps at knots of fitted sides, (r,).

    At an interior simple knot of a degree-p jet, the p-th derivative jumps by
    ``J``; the data that carry the jet's l-th derivative (C'' in B_vv: l = 2,
    D' in B_v and B_vv: l = 1, E: l = 0) are ``C^(p - l - 1)`` there, and a
    smooth fit across the knot errs by about ``J w^(p - l) / (p - l)!``, w the
    jet's knot spacing (de Boor ch. XII's local error of a kink in the
    ``(p - l)``-th derivative), relative to the largest of C'', D', E on all
    the sides (the scale of B_vv, whose fit tolerance is relative to the whole
    boundary's data; B_o and B_v lose fewer derivatives).  Read from the jets'
    Taylor tables (:class:`taylor.TaylorSet`: the top coefficient of each span
    is ``J / p!`` apart from the next; homogeneous coordinates, which a fitted,
    non-rational jet's are), the largest over the side's C, D, E.

    Parameters
    ----------
    bnd : join.Boundary
    side : ndarray of int (r,), t : ndarray (r,)
        Side indices and knot parameters in [0, 1] (:func:`all_jet_breaks`).

    Returns
    -------
    ndarray (r,) : relative error estimates (inf where no table knot matches)
    """
    ts, n = bnd.jets.set, bnd.hole.n
    ncur = ts.offset.size - 1
    cur = np.repeat(np.arange(ncur), ts.offset[1:] - ts.offset[:-1])  # curve of every span
    sides = bnd.hole.sides
    deg = np.array([s.C.degree for s in sides] + [s.D.degree for s in sides]
                   + [s.E.degree for s in sides if s.E is not None], int)[:ncur]
    loss = 2 - np.arange(ncur) // n                                # C: 2, D: 1, E: 0
    p, l = deg[cur], loss[cur]
    coef = ts.coef[..., :3]                                        # (S, P + 1, 3)
    fact = _factorials(ts.degree)
    # C'', D', E at the span starts: together the scale of B_vv
    ref = float(np.maximum.reduce(row_norms(coef[np.arange(cur.size), l]) * fact[l]))
    ends = np.empty(ts.starts.size)
    ends[:-1], ends[-1:] = ts.starts[1:], 0.0
    ends[ts.offset[1:] - 1] = (ts.a + ts.span)
    width = ends - ts.starts
    inner = (cur[1:] == cur[:-1]).nonzero()[0] + 1                # spans with a left neighbour
    top = coef[np.arange(cur.size), p]
    J = row_norms(top[inner] - top[inner - 1]) * fact[p[inner]]
    w = 0.5 * (width[inner] + width[inner - 1])
    c = np.maximum(p[inner] - l[inner], 0)
    r = J * w ** c / fact[c] / max(ref, _TINY)
    key = (cur[inner] % n) * 4.0 + (ts.starts[inner] - ts.a[cur[inner]]) / ts.span[cur[inner]]
    order = key.argsort(kind="stable")
    key, r = key[order], r[order]
    out = np.full(np.size(t), np.inf)
    if not key.size:
        return out
    first = np.empty(key.size, bool)
    first[:1] = True
    np.greater(key[1:] - key[:-1], 1e-9, out=first[1:])
    first = first.nonzero()[0]
    key, r = key[first], np.maximum.reduceat(r, first)            # the side's C, D, E together
    q = side * 4.0 + t
    i = np.minimum(key.searchsorted(q - 1e-9), key.size - 1)
    hit = np.abs(key[i] - q) <= 1e-9
    out[hit] = r[i[hit]]
    return out


def all_breaks(bnd):
    """:func:`side_breaks` of every side in one pass, concatenated (u, mult), unsorted.

    The jet knots of all sides (:func:`all_jet_breaks`) go through one
    :func:`smoothstep_inverse`.
    """
    n = bnd.hole.n
    t, mult, ks = all_jet_breaks(bnd)
    j = n - 1 - np.arange(n)
    a, b = bnd.breaks[j], bnd.breaks[j + 1]
    s = 1 - t if n == 1 else smoothstep_inverse(1 - t)
    u = a[ks] + (b - a)[ks] * s
    if n == 1:
        s0, m0 = np.arange(8) / 8, np.full(8, C2_MULT)     # coarse breaks of the cubic D_v
        m0[0] = max(C2_MULT, seam_mult(bnd.hole.sides[0]))
    else:
        d = bnd.blend
        dv = dv_fractions()                                   # corner + D_v breaks
        s0 = np.concatenate([dv, _blend_breaks(d)]) if 0 < d < 0.5 else dv
        m0 = np.where(np.arange(s0.size) < dv.size, C2_MULT, BLEND_MULT)
    u0 = (a[:, None] + (b - a)[:, None] * s0[None]).ravel()
    m = np.empty((n, m0.size), int)
    m[:] = m0
    return np.concatenate([u0, u]), np.concatenate([m.ravel(), mult])


#: Relative jump of a boundary derivative at the seam of a round hole above which the seam
#: is a kink of the parameterisation (fitted jets of a smooth seam differ by ~1e-4 there).
SEAM_RTOL = 1e-2


def seam_mult(side):
    """Multiplicity of the break at the seam u = 0 of a 1-sided hole.

    The side's jets are open curves on [0, 1]; a closed edge's parameter may
    be only C1 at the seam (a periodic profile converted to a clamped curve).
    A jump of C' or C'' there makes the data B_o, B_v, B_vv at most C1 in u
    (B_o'' = C'' t'^2 + ...); the break then gets multiplicity 6 (C0: one pole
    more than C1, and the fitted tube end of the robustness cases needs it),
    otherwise the C2 break of the D_v space (multiplicity 4) is enough.  D and
    E are not looked at: their jumps are a matter of the transversal's
    parameterisation, and a near-zero E of a ruled neighbour jumps by noise.
    """
    c = side.C
    q = min(c.degree, 2)                     # never above the degree (scipy 1.10)
    a, b = c.evaluate(np.array(c.domain), q)                             # (q + 1, d) each
    mag = np.maximum(np.abs(a).max(axis=1), np.abs(b).max(axis=1))
    # relative to the order's size and at least to the loop's (parameter on [0, 1])
    jump = np.abs(a - b).max(axis=1) > SEAM_RTOL * np.maximum(mag, max(mag[0], 1e-300))
    jump[0] = False                          # the loop is closed (checked by the hole)
    return DEGREE if jump.any() else C2_MULT


def merge(u, mult):
    """Sorted unique breaks (closer than MERGE_TOL merged, largest multiplicity kept)."""
    u = np.mod(np.asarray(u, float), 1.0)
    u[u > 1 - MERGE_TOL] = 0.0
    order = u.argsort(kind="stable")
    u, mult = u[order], np.asarray(mult, int)[order]
    new = np.empty(u.size, bool)
    new[:1] = True
    np.greater(u[1:] - u[:-1], MERGE_TOL, out=new[1:])
    # sorted: every group is a run, its largest multiplicity one reduceat
    return u[new], np.maximum.reduceat(mult, new.nonzero()[0])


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
    ends = np.empty(u.size)
    ends[:-1], ends[-1:] = u[1:], 1.0
    first = (pieces.cumsum() - pieces).repeat(pieces)         # (methods: no dispatch)
    local = np.arange(first.size) - first                      # 0..k-1 inside each piece
    i = np.arange(u.size).repeat(pieces)
    brk = u[i] + (ends - u)[i] * local / pieces[i]
    mlt = np.where(local == 0, np.asarray(mult, int)[i], 1)
    return periodic_knots(brk, mlt, DEGREE)


def jump_breaks(bnd):
    """Jet knots of fitted sides where the boundary data B_v or B_vv may jump.

    A jet knot where the continuity of (C'', D', E) is below 0
    (:func:`jet_knot_table`; a C0 knot of a fitted side's C or D, which a kink of a
    B-spline neighbour gives its jets) can make B_v or B_vv discontinuous in
    u; the boundary space is at most C0 there (multiplicity ``DEGREE``).  How
    much they jump is measured by the caller (:func:`fill._jump_pieces`).

    Returns
    -------
    u (r,) in [0, 1), side index (r,) int, side parameter t (r,); computed once per
    boundary (the fit asks twice), read-only arrays
    """
    out = getattr(bnd, "_jump_breaks", None)
    if out is not None:
        return out
    n = bnd.hole.n
    side, t, cont = jet_knot_table(bnd)
    fitted = np.array([not s.exact for s in bnd.hole.sides])
    keep = (cont < 0) & fitted[side]
    k, t = side[keep], t[keep]
    if k.size:
        j = n - 1 - k
        a, b = bnd.breaks[j], bnd.breaks[j + 1]
        u = np.mod(a + (b - a) * (1 - t if n == 1 else smoothstep_inverse(1 - t)), 1.0)
    else:
        u = np.zeros(0)
    out = (u, k, t)
    for x in out:
        x.flags.writeable = False
    bnd._jump_breaks = out
    return out
