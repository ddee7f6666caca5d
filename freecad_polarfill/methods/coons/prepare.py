"""Input handling of the rational Coons fill (Yang 2006 §2).

Turns a :class:`~freecad_polarfill.hole.Hole` into per-side homogeneous data
that satisfy Yang's three conditions:

1. consistent homogeneous parameterization around the loop,
   ``C_k^w(1) = C_{k+1}^w(0)`` (eq. 1): every side gets end weights 1 by a
   Möbius reparameterization times a constant (:func:`nurbs.reparam.mobius`),
   which keeps the geometry;
2. boundary and cross derivative in one homogeneous space: the cross
   derivative is carried as the 4D field ``(A, 0)`` with ``A = w_D D`` (a
   positive multiple of ``D``, so the same tangent planes), reparameterized by
   the same Möbius map; the spaces are merged later by symbolic products;
3. cross derivatives point into the hole (flipped otherwise).

A hole with 1 or 2 sides is split into 3 or 4 sides first.
"""
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import lstsq

from ...errors import FillError, HoleError
from ...nurbs import Curve
from ...nurbs import reparam
from ...nurbs.knots import breaks_and_mults
from . import tangential
from .merge import is_flat, join, join_flat
from .spline4 import Spline, split_unit
from .splines import field4, h4

#: Sides a Coons fill accepts (after splitting 1- and 2-sided holes).
MIN_SIDES, MAX_SIDES = 3, 12
#: Relative gap (to the hole size) above which consecutive sides do not meet.
CORNER_GAP_RTOL = 1e-6
#: End weights within this of 1 need no Möbius reparameterization.
WEIGHT_ONE_TOL = 1e-13
#: Relative derivative jump under which a knot is smoother than its multiplicity says.
SMOOTH_JUMP_RTOL = 1e-9
#: Knots closer than this are one knot (fitted jets store repeated knots inexactly).
KNOT_GROUP_TOL = 1e-10
#: Looser jump tolerance tried for fitted jets (accepted only within their fit error).
LOOSE_JUMP_RTOL = 1e-4
#: Relative error allowed when re-representing a curve with fewer knots.
SMOOTH_FIT_RTOL = 1e-11
#: Cosine (D, direction to the midpoints' centroid) below -this flips D (condition 3).
INWARD_COS = 1e-3
#: Relative jump of the boundary's normal curvature above which a flat corner is moved.
CURVATURE_JUMP_RTOL = 1e-4
#: Offsets tried for the cuts of a smooth closed loop (per third of the loop).
LOOP_OFFSETS = 60


@dataclass
class SideData:
    """One side in homogeneous form, end weights 1.

    Attributes
    ----------
    name : str
    C, D : Curve
        The side's (possibly weight-stripped) 3D boundary and cross derivative.
    Cw, Fw : Curve
        4D non-rational: ``C^w`` after the Möbius map and the field ``(A, 0)``.
    alpha : float
        Möbius parameter used (1/2 = identity); ``C_new(s) = C(mobius_parameter(alpha, s))``.
    flipped : bool
        Whether D was flipped to point into the hole.
    pieces : list of SideData
        The prepared sides this one was joined from at flat corners
        (:mod:`merge`); ``[self]`` otherwise.
    straightened : bool
        Whether a fast-changing tangential part of the field was cancelled
        (:mod:`tangential`).
    """
    name: str
    C: Curve
    D: Curve
    Cw: Curve
    Fw: Curve
    alpha: float
    flipped: bool
    pieces: list = None
    straightened: bool = False


def _sub(curve, a, b):
    """The piece of an open or periodic curve on [a, b], reparameterized onto [0, 1]."""
    lo, hi = curve.domain
    piece = curve
    if a > lo:
        piece = piece.split(a)[1]
    if b < hi:
        piece = piece.split(b)[0]
    return piece.reparameterize(0.0, 1.0)


def _fit_tol(side):
    return 0.0 if side.exact else 0.5 * float(np.max(side.fit_error[:2]))


def split_sides(sides, with_tol=False, smooth=False):
    """(C, D, name) triples of a hole, with 1- or 2-sided holes split into 3 or 4.

    With ``with_tol`` each triple gets a fourth item: the side's allowed
    smoothing deviation (half its fit error; 0 for exact jets).  With
    ``smooth`` the knots are lowered (:func:`smooth_knots`) *before* the
    split: the pieces of one side then stay pieces of one curve, so they meet
    with the same tangent, curvature and field at the split points (refitting
    each piece on its own moved them apart within the fit tolerance, and the
    flat corner's two twists then disagreed off the tangent plane).
    """
    def data(s):
        tol = _fit_tol(s)
        C, D = (smooth_knots(s.C, tol), smooth_knots(s.D, tol)) if smooth else (s.C, s.D)
        return C, D, (tol,) if with_tol else ()

    n = len(sides)
    if n >= MIN_SIDES:
        return [(C, D, s.name) + extra for s in sides for C, D, extra in [data(s)]]
    cuts = {1: 3, 2: 2}[n]
    out = []
    t = np.linspace(0.0, 1.0, cuts + 1)
    for s in sides:
        C, D, extra = data(s)
        for i in range(cuts):
            out.append((_sub(C, t[i], t[i + 1]), _sub(D, t[i], t[i + 1]),
                        f"{s.name} part {i + 1}/{cuts}") + extra)
    return out


def _check(triples, size):
    n = len(triples)
    if n > MAX_SIDES:
        raise FillError(f"the hole has {n} sides; the Coons fill handles {MIN_SIDES} to"
                        f" {MAX_SIDES}: merge sides or use method='polar'")
    one = np.array([1.0])
    for k, (C, D, name) in enumerate(triples):
        for c, what in ((C, "boundary"), (D, "cross derivative")):
            if c.periodic or c.domain != (0.0, 1.0):
                raise HoleError(f"side {name}: its {what} must be an open curve on [0, 1]"
                                f" (got domain {c.domain}); rebuild the hole's jets")
        if C.dim != 3 or D.dim != 3:
            raise HoleError(f"side {name}: boundary and cross derivative must be 3D curves")
        prev = triples[k - 1]
        gap = float(np.linalg.norm(prev[0](one)[0] - C(np.array([0.0]))[0]))
        if gap > CORNER_GAP_RTOL * size:
            raise HoleError(f"side {prev[2]} ends {gap:.3g} away from where side {name}"
                            " starts; order the edges into a closed loop")


def _inward(triples):
    """Flip flags: D(1/2) must point towards the centroid of the side midpoints.

    Only a clearly outward D is flipped (cosine below ``-INWARD_COS``): where
    D is perpendicular to the direction to the centroid (the walls of a tube
    end, whose cross derivatives leave the hole's plane), the test says
    nothing and the jets' own orientation (into the hole) is kept.
    """
    half = np.array([0.5])
    mids = np.array([C(half)[0] for C, _, _ in triples])
    d = np.array([D(half)[0] for _, D, _ in triples])
    to_c = mids.mean(axis=0) - mids
    cos = np.sum(d * to_c, axis=1) / np.maximum(
        np.linalg.norm(d, axis=1) * np.linalg.norm(to_c, axis=1), 1e-300)
    return list(cos < -INWARD_COS)


def _collocation(U, p, n, t):
    """Dense collocation matrix ``N_j,p(t_i)`` (len(t), n): the identity's spline at t."""
    return BSpline.construct_fast(U, np.eye(n), p)(t)


def _piece_derivatives(H, spans, v):
    """Derivatives 0..p-1 at ``v[i]`` of the polynomial piece of H on ``spans[i]``.

    Derivative poles by NURBS Book A3.3 (``P^(k)_i = (p-k+1) (P^(k-1)_{i+1} -
    P^(k-1)_i) / (u_{i+p+1} - u_{i+k})``), each evaluated at ``v`` by de Boor
    (A3.1 triangle) on the given span, vectorised over the parameters; ``v``
    may lie outside the span (the piece is extended).

    Returns
    -------
    ndarray, shape (len(v), p, d)
    """
    p, U = H.degree, H.knots
    s = np.asarray(spans)
    Q = H.cpw[s[:, None] - p + np.arange(p + 1)]                      # (m, p + 1, d)
    out = np.empty((s.size, p, Q.shape[2]))
    for k in range(p):
        q = p - k
        if k:
            g = s[:, None] - p + np.arange(q + 1)
            Q = (q + 1) * np.diff(Q, axis=1) / (U[g + p + 1] - U[g + k])[:, :, None]
        d = Q.copy()
        for r in range(1, q + 1):
            jr = np.arange(r, q + 1)
            lo, hi = U[s[:, None] - q + jr], U[s[:, None] + 1 - r + jr]
            a = ((v[:, None] - lo) / (hi - lo))[:, :, None]
            d[:, r:] = d[:, r - 1:q] + a * (d[:, r:] - d[:, r - 1:q])     # RHS built first
        out[:, k] = d[:, q]
    return out


def _pieces_at_knots(H, vals):
    """Derivatives (left, right), each (m, p, d), of the two pieces meeting at each knot."""
    U, m = H.knots, len(vals)
    first = np.searchsorted(U, vals - KNOT_GROUP_TOL, side="left")
    last = np.searchsorted(U, vals + KNOT_GROUP_TOL, side="right") - 1
    both = _piece_derivatives(H, np.r_[first - 1, last], np.r_[vals, vals])
    return both[:m], both[m:]


def _true_multiplicities(H, vals, mult, rtol, pieces=None):
    """Multiplicities the homogeneous curve H needs at its knots (derivative jumps).

    Both polynomial pieces meeting at each knot are evaluated exactly there
    (``pieces`` = :func:`_pieces_at_knots`, computed if not given); the
    continuity is the number of leading derivative orders that agree to
    ``rtol``.
    """
    p = H.degree
    left, right = _pieces_at_knots(H, vals) if pieces is None else pieces
    nl, nr = np.linalg.norm(left, axis=2), np.linalg.norm(right, axis=2)
    scale = np.maximum(np.maximum(nl, nr), 1e-12 * nl[:, 1:2])
    ok = np.linalg.norm(left - right, axis=2) <= rtol * scale                # (m, p)
    r = np.argmin(np.c_[ok[:, 1:], np.zeros(len(vals), bool)], axis=1)      # smooth orders
    return np.minimum(mult, np.maximum(p - r, 1))


def _refit(H, vals, mult):
    p, U = H.degree, H.knots
    U2 = np.r_[U[:p + 1], np.repeat(vals, mult), U[-p - 1:]]
    brk = np.r_[U[p], vals, U[-p - 1]]
    t = np.concatenate([np.linspace(a, b, p + 3)[:-1] for a, b in zip(brk[:-1], brk[1:])]
                       + [brk[-1:]])
    X = H(t)
    B = _collocation(U2, p, U2.size - p - 1, t)
    P = lstsq(B, X, lapack_driver="gelsy", check_finite=False)[0]     # QR: fast, banded B
    return U2, P, float(np.abs(B @ P - X).max())


def smooth_knots(curve, atol=0.0):
    """The same curve with interior knot multiplicities lowered to its true continuity.

    Fitted jets often come as piecewise Béziers (multiplicity p) although the
    curve is smooth there up to the fit tolerance.  Where the homogeneous
    derivatives do not jump (relative ``SMOOTH_JUMP_RTOL``, or
    ``LOOSE_JUMP_RTOL`` when ``atol > 0``), the multiplicity is lowered and the
    poles are recomputed by least squares in the smaller spline space; the
    result is kept only if it stays within ``atol`` (fitted jets: their own fit
    error) or ``SMOOTH_FIT_RTOL`` relative (exact jets: round-off only).
    C0 knots make the tangential term of §7.1 discontinuous and the patches
    only C0 inside, so this matters for fitted jets.

    Parameters
    ----------
    curve : Curve
    atol : float
        Allowed deviation (homogeneous coordinates, model units).
    """
    p, U = curve.degree, curve.knots
    inner = U[p + 1:-p - 1]
    if curve.periodic or inner.size == 0:
        return curve
    vals, cnt = breaks_and_mults(inner, KNOT_GROUP_TOL)
    if cnt.max() <= 1:
        return curve                     # simple knots: no multiplicity can be lowered
    H = Spline(p, U, curve.cpw)
    scale = np.abs(curve.cpw).max()
    tries = [(LOOSE_JUMP_RTOL, atol)] if atol > 0 else []
    pieces = _pieces_at_knots(H, vals)
    for rtol, tol in tries + [(SMOOTH_JUMP_RTOL, SMOOTH_FIT_RTOL * scale)]:
        new = _true_multiplicities(H, vals, cnt, rtol, pieces)
        if np.array_equal(new, cnt):
            continue
        U2, P, err = _refit(H, vals, new)
        if err <= max(tol, SMOOTH_FIT_RTOL * scale):
            return Curve.from_homogeneous(p, U2, P, rational=curve.rational)
    return curve


def _strip(curve):
    """The same control points with every weight set to 1 (Piegl's B-spline hole)."""
    return Curve(curve.degree, curve.knots, curve.points)


def _flip(curve):
    return curve.with_cpw(np.concatenate([-curve.cpw[:, :-1], curve.cpw[:, -1:]], axis=1))


def _unit_end_weights(C, D):
    """Möbius-reparameterized ``C^w`` with end weights 1, and the field of D mapped alike."""
    w = C.cpw[:, -1]
    Cw, Fw = h4(C), field4(D)
    if abs(w[0] - 1.0) <= WEIGHT_ONE_TOL and abs(w[-1] - 1.0) <= WEIGHT_ONE_TOL:
        return Cw, Fw, 0.5
    alpha = reparam.mobius_alpha_for_end_weights(C, 1.0, 1.0)
    Cm = reparam.mobius(C, alpha)
    Cm = reparam.scale_weights(Cm, 1.0 / Cm.cpw[-1, -1])
    A = Curve(D.degree, D.knots, D.cpw[:, :3])
    Am = reparam.mobius(A, alpha)                   # numerator: mu^p A(phi(s))
    pts = np.concatenate([Am.cpw[:, :3], np.zeros((Am.n_ctrl, 1))], axis=1)
    return h4(Cm), Curve(Am.degree, Am.knots, pts), alpha


def prepare(hole, rational=True, cancel_tangential=True):
    """Per-side homogeneous data satisfying Yang's conditions 1-3.

    Parameters
    ----------
    hole : Hole
    rational : bool
        False sets every weight of C and D to 1 first (Piegl's method on the
        B-spline version of the hole, Yang §8 / Fig. 13).
    cancel_tangential : bool
        Replace a field whose tangential part changes fast by ``F + b C^w'``
        (same tangent planes, :func:`tangential.cancel_tangential`).

    Returns
    -------
    list of SideData
    """
    triples = split_sides(hole.sides, smooth=True)
    if not rational:
        triples = [(_strip(C), _strip(D), name) for C, D, name in triples]
    _check(triples, hole.size())
    out = []
    for (C, D, name), flip in zip(triples, _inward(triples)):
        if flip:
            D = _flip(D)
        Cw, Fw, alpha = _unit_end_weights(C, D)
        changed = False
        if cancel_tangential:
            Fw, changed = tangential.cancel_tangential(Cw, Fw)
        sd = SideData(name, C, D, Cw, Fw, alpha, flip, straightened=changed)
        sd.pieces = [sd]
        out.append(sd)
    return move_flat_corners(join_flat(out), hole.size())


# -- flat corners where the boundary's normal curvature jumps ---------------------------
def _normal_curvature(side, t):
    """Normal curvature ``n . x'' / |x'|^2`` of the side's boundary at t (3D, float).

    ``x = X / w`` of ``C^w = (X, w)``: ``x' = (X' - w' x) / w``,
    ``x'' = (X'' - 2 w' x' - w'' x) / w``; ``n`` the unit normal ``x' x D``.
    """
    h = Spline(side.Cw.degree, side.Cw.knots, side.Cw.cpw[:, :-1]).evaluate([t], 2)[0]
    f = side.Fw(np.array([t]))[0]
    w = h[:, 3]
    x = h[0, :3] / w[0]
    x1 = (h[1, :3] - w[1] * x) / w[0]
    x2 = (h[2, :3] - 2.0 * w[1] * x1 - w[2] * x) / w[0]
    n = np.cross(x1, (f[:3] - f[3] * x) / w[0])
    return float(n @ x2 / (np.linalg.norm(n) * (x1 @ x1)))


def curvature_jumps(sides, size):
    """Flat corners k (sides k-1, k meet at 180 degrees) where the normal curvature jumps.

    At a flat corner the Coons patch is a singular point and its twist
    ``S_uv(0, 0)`` is one vector for both edges, whose normal part must be
    ``lambda_0 n . H''(0)`` for each edge (``H`` the half, ``lambda_0`` the
    §7.1 factor): equal only when both halves have the same normal curvature
    there.  Where they do not (a cylinder meeting a sphere tangentially, a
    closed B-spline edge that is only C1 at its start) no twist keeps the
    patch's tangent planes near the corner (the §7.2 angle does not shrink
    with the span), so such a corner must not be a patch corner.
    """
    out = []
    for k, s in enumerate(sides):
        prev = sides[k - 1]
        if not is_flat(prev, s):
            continue
        a, b = _normal_curvature(prev, 1.0), _normal_curvature(s, 0.0)
        if abs(a - b) > CURVATURE_JUMP_RTOL * (abs(a) + abs(b) + 1.0 / size):
            out.append(k)
    return out


def _piece(side, a, b, name):
    """The part of a side on [a, b] (0 <= a < b <= 1) as a new SideData on [0, 1]."""
    cw, fw = side.Cw, side.Fw
    if b < 1.0:
        cw, fw = split_unit(cw, b)[0], split_unit(fw, b)[0]
    if a > 0.0:
        cw, fw = split_unit(cw, a / b)[1], split_unit(fw, a / b)[1]
    sd = SideData(name, None, None, cw, fw, 0.5, False, straightened=side.straightened)
    sd.pieces = [sd]
    return sd


def _join_all(sides):
    """One SideData of consecutive sides (:func:`merge.join`) and its corner parameters."""
    loop, marks = sides[0], [0.0]
    for s in sides[1:]:
        l0 = arc_length_of(loop.Cw)
        a = l0 / (l0 + arc_length_of(s.Cw))
        marks = [m * a for m in marks] + [a]
        loop = join(loop, s)
    return loop, np.array(marks)


def arc_length_of(cw, m=129):
    """Arc length of a 4D homogeneous curve's projection (polygon of m samples)."""
    x = cw(np.linspace(0.0, 1.0, m))
    x = x[:, :3] / x[:, 3:]
    return float(np.linalg.norm(np.diff(x, axis=0), axis=1).sum())


def _resplit_loop(sides, bad):
    """A smooth closed loop cut into three sides away from the corners in ``bad``."""
    loop, marks = _join_all(sides)
    bad_t = marks[bad]
    offs = np.linspace(0.0, 1.0 / 3.0, LOOP_OFFSETS, endpoint=False)
    cuts = offs[:, None] + np.array([0.0, 1.0, 2.0]) / 3.0                  # (o, 3)
    dist = np.abs(cuts[:, :, None] - bad_t[None, None, :])
    dist = np.minimum(dist, 1.0 - dist).min(axis=(1, 2))
    c = cuts[int(np.argmax(dist))]
    bases = [s.name.split(" part ")[0] for s in sides]
    name = " + ".join(dict.fromkeys(bases))          # "Edge3 part 1/3 + ..." -> "Edge3"
    parts = [_piece(loop, c[i], c[i + 1], f"{name} part {i + 1}/3") for i in range(2)]
    last = _piece(loop, c[2], 1.0, f"{name} part 3/3")
    if c[0] > 0.0:
        last = join(last, _piece(loop, 0.0, c[0], f"{name} part 3/3"))
        last.name = f"{name} part 3/3"
        last.pieces = [last]
    return parts + [last]


def move_flat_corners(sides, size):
    """Sides with no patch corner where the boundary's normal curvature jumps.

    Only for a smooth closed loop (every corner flat: a 1-sided hole split
    into three, a cut across a tangent junction): it is joined into one curve
    and cut into three sides at points evenly spread along it and as far as
    possible from the jumps.  A jump at a flat corner of a hole that also has
    real corners is left (moving it there made the patches fold on the
    cylinder / revolution / cone hole; see the report of this change).
    """
    if not all(is_flat(sides[k - 1], sides[k]) for k in range(len(sides))):
        return sides                                  # stops at the first real corner
    bad = curvature_jumps(sides, size)
    return _resplit_loop(sides, bad) if bad else sides
