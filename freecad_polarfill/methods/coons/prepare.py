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
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np
from scipy.linalg import lapack, lstsq

from ...errors import FillError, HoleError, KernelError
from ...nurbs import Curve
from ...nurbs import reparam
from ...nurbs.banded import solve_spd_banded
from ...nurbs.knots import breaks_and_mults
from ...nurbs.lean import row_norms
from ...nurbs.tolerances import MIN_WEIGHT
from . import tangential
from .space import _collocation
from .merge import JOIN_DEG, _flat, _frames, _kinks, flat_flags, join, join_flat
from .merge import needs_join  # noqa: F401 (API)
from .center import ARC_SAMPLES
from .spline4 import Spline, evaluate_many, split_unit
from .splines import _one_sided, angle_deg, c0_knots, field4, h4, hodograph, to3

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
    samples : SideSamples, optional
        Values of ``Cw`` and ``Fw`` that :func:`prepare` evaluated (reused by
        :func:`center.centre`; valid only while ``Cw`` and ``Fw`` are the
        sampled objects, :meth:`SideSamples.of`).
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
    samples: object = field(default=None, repr=False, compare=False)


@dataclass(eq=False)              # compared by identity (its arrays have no truth value)
class SideSamples:
    """A side's ``C^w`` at the ``center.ARC_SAMPLES`` uniform parameters and its
    derivative and field at t = 1/2, as :func:`prepare` evaluated them.

    Attributes
    ----------
    Cw, Fw : Spline
        The curves sampled (the samples hold for these objects only).
    values : ndarray (ARC_SAMPLES, 4)
        ``C^w(t_i)``.
    d1_mid, f_mid : ndarray (4,)
        ``C^w'(1/2)`` and ``F(1/2)``.
    """
    Cw: object
    Fw: object
    values: np.ndarray
    d1_mid: np.ndarray
    f_mid: np.ndarray

    def of(self, side):
        """True if these are the samples of ``side``'s current ``Cw`` and ``Fw``."""
        return self.Cw is side.Cw and self.Fw is side.Fw


def _sub(curve, a, b):
    """The piece of an open or periodic curve on [a, b], reparameterized onto [0, 1].

    An open curve on [0, 1] is cut by Boehm insertion on its homogeneous poles
    (:func:`spline4.split_unit`, exact); others by the kernel's split.
    """
    lo, hi = curve.domain
    if not curve.periodic and (lo, hi) == (0.0, 1.0):
        h = Spline(curve.degree, curve.knots, curve.cpw)
        if b < 1.0:
            h = split_unit(h, b)[0]
        if a > 0.0:
            h = split_unit(h, a / b)[1]
        return Curve.from_homogeneous(h.degree, h.knots, h.points, rational=curve.rational)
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

    Only the boundaries C are smoothed.  A C0 knot of C makes ``lambda H'``
    (§7.1) jump and sends the half to the exact space (:mod:`.bcross`); a knot
    of the cross derivative D lowered within the fit error only takes one pole
    row off the patch where C's knot there is lower too.  Refitting D as well
    (one least-squares solve per side, most of them rejected or changing
    nothing) left G0, G1 (boundary, inner, a step inside), knots inserted and
    weights the same to 4 digits on every bench and robustness hole at epsilon
    1, 0.1, 0.01; it took 3-6 % poles off saddle_hole, bumpy_hole and
    offset_sheet and cost 12 % of the engine time (saddle 16 %, bumpy 12 %).
    """
    tols = [_fit_tol(s) for s in sides]
    curves = [c for s in sides for c in (s.C, s.D)]
    if smooth:
        _smooth_boundaries(sides, curves, tols)
    data = [(curves[2 * i], curves[2 * i + 1], (tol,) if with_tol else ())
            for i, tol in enumerate(tols)]
    n = len(sides)
    if n >= MIN_SIDES:
        return [(C, D, s.name) + extra for s, (C, D, extra) in zip(sides, data)]
    cuts = {1: 3, 2: 2}[n]
    out = []
    t = np.linspace(0.0, 1.0, cuts + 1)
    for s, (C, D, extra) in zip(sides, data):
        for i in range(cuts):
            out.append((_sub(C, t[i], t[i + 1]), _sub(D, t[i], t[i + 1]),
                        f"{s.name} part {i + 1}/{cuts}") + extra)
    return out


def _smooth_boundaries(sides, curves, tols):
    """:func:`smooth_all` of the boundaries ``curves[0::2]`` (in place) of the sides whose
    C's multiplicities are not known to be final (:attr:`.hole.Side.c_knots_final`: C
    fitted on knots of its own along a followed 3D curve, whose multiple knots the test
    keeps); ``curves``: C0, D0, C1, D1, ... (list of Curve), ``tols``: (n,) floats."""
    todo = [i for i, s in enumerate(sides) if not s.c_knots_final]
    if not todo:
        return
    got = smooth_all([curves[2 * i] for i in todo], [tols[i] for i in todo])
    for i, c in zip(todo, got):
        curves[2 * i] = c


def _check(triples):
    """Side count and curve structure (open, on [0, 1], 3D) of the (C, D, name) triples."""
    n = len(triples)
    if n > MAX_SIDES:
        raise FillError(f"the hole has {n} sides; the Coons fill handles {MIN_SIDES} to"
                        f" {MAX_SIDES}: merge sides or use method='polar'")
    for C, D, name in triples:
        for c, what in ((C, "boundary"), (D, "cross derivative")):
            if c.periodic or c.domain != (0.0, 1.0):
                raise HoleError(f"side {name}: its {what} must be an open curve on [0, 1]"
                                f" (got domain {c.domain}); rebuild the hole's jets")
        if C.dim != 3 or D.dim != 3:
            raise HoleError(f"side {name}: boundary and cross derivative must be 3D curves")


def _samples(raw, m=33, fields=False):
    """3D points (n, m, 3) of every side's ``C^w`` (:class:`Spline`) at m uniform parameters.

    With ``fields``, also the fields ``(A, 0)`` there (n, m, 4) (a side's edge and
    field share one evaluation when they share their knots, :func:`evaluate_many`).
    """
    t = np.linspace(0.0, 1.0, m)
    if fields and all(isinstance(c, Spline) for pair in raw for c in pair):
        v = evaluate_many([c for pair in raw for c in pair], t)
        h, f = np.stack(v[0::2]), np.stack(v[1::2])
    else:
        h = np.stack([cw(t) for cw, _ in raw])
        f = np.stack([fw(t) for _, fw in raw]) if fields else None
    pts = h[..., :3] / h[..., 3:]
    return (pts, f) if fields else pts


#: Parameters of :func:`_side_samples`: ``center.ARC_SAMPLES`` uniform ones, of which
#: every ``_EVERY_CHECK``-th is :func:`_samples`' (33) and every other one the tangential
#: measures' (``tangential.MEASURE_SAMPLES``); uniform grids of 2^k + 1 points nest
#: exactly (the parameters are multiples of a power of two).
_ARC_T = np.linspace(0.0, 1.0, ARC_SAMPLES)
_HALF_T = np.ascontiguousarray(_ARC_T[::2])
_EVERY_CHECK = (ARC_SAMPLES - 1) // 32
_NESTED = (np.array_equal(_ARC_T[::_EVERY_CHECK], np.linspace(0.0, 1.0, 33))
           and np.array_equal(_HALF_T, tangential._MEASURE_T))


def _side_samples(raw):
    """Every side's ``C^w`` and field at ``_ARC_T`` and ``C^w'`` at ``_HALF_T``, or None.

    One scipy evaluation (de Boor, NURBS Book A3.1) per knot vector for the
    values (a side's edge and field share one, :func:`evaluate_many`) and one
    for the derivatives, shared by :func:`_samples`' checks (every
    ``_EVERY_CHECK``-th parameter), :func:`tangential.tangential_measures`
    (every other one) and :func:`center.centre` (all): each point's value is
    computed alone, so a subset of the grid gives the numbers of that grid.

    Returns
    -------
    h, f : ndarray (n, ARC_SAMPLES, 4)
    d1 : ndarray (n, (ARC_SAMPLES + 1) // 2, 4)
    """
    if not _NESTED or not all(isinstance(c, Spline) for pair in raw for c in pair):
        return None
    v = evaluate_many([c for pair in raw for c in pair], _ARC_T)
    d1 = evaluate_many([cw for cw, _ in raw], _HALF_T, nu=1)
    return np.stack(v[0::2]), np.stack(v[1::2]), np.stack(d1)


def _check_gaps(triples, pts, size):
    """HoleError where side k-1 does not end where side k starts (relative CORNER_GAP_RTOL)."""
    gap = np.linalg.norm(pts[np.arange(-1, len(pts) - 1), -1] - pts[:, 0], axis=1)
    for k in np.flatnonzero(gap > CORNER_GAP_RTOL * size):
        raise HoleError(f"side {triples[k - 1][2]} ends {gap[k]:.3g} away from where side"
                        f" {triples[k][2]} starts; order the edges into a closed loop")


def _check_points(h, f):
    """:func:`_samples` (with fields) from :func:`_side_samples`' values: every
    ``_EVERY_CHECK``-th parameter, the same points."""
    h, f = h[:, ::_EVERY_CHECK], f[:, ::_EVERY_CHECK]
    return h[..., :3] / h[..., 3:], f


def _flipped_fields(shared, flips):
    """:func:`_side_samples` with the fields of flipped sides negated: ``0 - F`` is
    what de Boor gives for the negated poles, bit for bit (a sum of negated
    products is the negated sum; a zero stays +0)."""
    if not any(flips):
        return shared
    h, f, d1 = shared
    f = f.copy()
    f[np.flatnonzero(flips)] = 0.0 - f[np.flatnonzero(flips)]
    return h, f, d1


def _inward(raw, pts, fields=None):
    """Flip flags: D(1/2) must point towards the centroid of the side midpoints.

    ``raw`` holds each side's ``(C^w, (A, 0))`` and ``pts`` its samples
    (:func:`_samples`, odd count: the middle one is t = 1/2); ``A = w_D D`` is
    a positive multiple of D, so it gives D's cosine.  Only a clearly
    outward D is flipped (cosine below ``-INWARD_COS``): where D is
    perpendicular to the direction to the centroid (the walls of a tube end,
    whose cross derivatives leave the hole's plane), the test says nothing
    and the jets' own orientation (into the hole) is kept.
    """
    mids = pts[:, pts.shape[1] // 2]
    d = np.array([fw(0.5)[0, :3] for _, fw in raw]) if fields is None else \
        fields[:, fields.shape[1] // 2, :3]          # ``fields``: of :func:`_samples`
    to_c = mids.mean(axis=0) - mids
    cos = np.sum(d * to_c, axis=1) / np.maximum(
        np.linalg.norm(d, axis=1) * np.linalg.norm(to_c, axis=1), 1e-300)
    return list(cos < -INWARD_COS)


def _windows(H, spans):
    """Local knots ``U[s-p+1 .. s+p]`` (m, 2p) and poles ``P[s-p .. s]`` (m, p+1, d) of spans."""
    p, s = H.degree, np.asarray(spans)
    return H.knots[s[:, None] + np.arange(1 - p, p + 1)], H.cpw[s[:, None] - p + np.arange(p + 1)]


def _local_derivatives(p, K, Q, v, first=0):
    """Derivatives 0..p-1 at ``v[i]`` of the degree-p polynomial piece given by local data.

    Derivative poles by NURBS Book A3.3 (``P^(k)_i = (p-k+1) (P^(k-1)_{i+1} -
    P^(k-1)_i) / (u_{i+p+1} - u_{i+k})``), each evaluated at ``v`` by de Boor
    (A3.1 triangle), vectorised over the rows; the rows may come from
    different curves of one degree (:func:`_windows` of each).

    Parameters
    ----------
    p : int
    K : ndarray, shape (m, 2p)
        Knots ``u_{s-p+1} .. u_{s+p}`` around each row's span s.
    Q : ndarray, shape (m, p + 1, d)
        Poles ``P_{s-p} .. P_s``.
    v : ndarray, shape (m,)
        May lie outside the span (the piece is extended).
    first : int
        Orders below it are not evaluated (left 0): the knot test
        (:func:`_derivatives_at_knots`) never reads the values (order 0), and each
        order's triangle is its own, so the others are the same numbers.

    Returns
    -------
    ndarray, shape (m, p, d)
    """
    m, dim = v.size, Q.shape[2]
    out = np.empty((m, p, dim))
    out[:, :first] = 0.0
    if first >= p:
        return out
    _, _, den_a, den_b = _TRIANGLES.get(p) or _triangle_indices(p)
    lo, hi, dst, kq = _padded_triangles(p, first)
    Klo = K[:, lo]
    alpha = np.zeros((m, (p - first) * (p - first) * (p - first + 1)))
    alpha[:, dst] = (v[:, None] - Klo) / (K[:, hi] - Klo)
    alpha = alpha.reshape(m, p - first, p - first, p - first + 1, 1)      # (k, r, j)
    den = (K[:, den_a] - K[:, den_b])[:, :, None]                           # every k >= 1
    D = np.zeros((m, p - first, p - first + 1, dim))     # order k's poles at D[:, k - first]
    dt = 0
    for k in range(p):
        q = p - k
        if k:
            Q = (q + 1) * (Q[:, 1:] - Q[:, :-1]) / den[:, dt:dt + q + 1]     # np.diff
            dt += q + 1
        if k >= first:
            D[:, k - first, :q + 1] = Q
    for r in range(1, p - first + 1):    # step r of every order's triangle at once
        prev = D[:, :, r - 1:-1]
        step = D[:, :, r:] - prev
        step *= alpha[:, :, r - 1, r:]
        step += prev
        D[:, :, r:] = step
    out[:, first:] = D[:, kq[0], kq[1]]
    return out


@lru_cache(maxsize=64)
def _padded_triangles(p, first):
    """Index arrays of :func:`_local_derivatives`' joint de Boor steps (do not modify).

    Order k (``q = p - k`` steps) has its factors ``(v - u_lo) / (u_hi - u_lo)`` at step
    r for the positions ``j = r .. q`` (``lo = j + k - 1``, ``hi = j - r + p``: the
    columns of :func:`_triangle_indices`); ``dst`` puts them at ``(k - first, r - 1, j)``
    of a (p - first, p - first, p - first + 1) block, whose other entries stay 0 (the
    positions past an order's last pole, never read back).  ``kq``: ``(k - first, q)``,
    where each order's value ends up.  The triangles of different orders are
    independent, so stepping them together gives each its own numbers.
    """
    n = p - first
    lo, hi, dst = [], [], []
    for k in range(first, p):
        q = p - k
        for r in range(1, q + 1):
            j = np.arange(r, q + 1)
            lo.append(j + k - 1)
            hi.append(j - r + p)
            dst.append(((k - first) * n + (r - 1)) * (n + 1) + j)
    kk = np.arange(first, p)
    return (np.concatenate(lo), np.concatenate(hi), np.concatenate(dst),
            (kk - first, p - kk))


_TRIANGLES = {}


def _triangle_indices(p):
    """Knot columns of :func:`_local_derivatives` for degree p, all steps concatenated.

    ``lo``, ``hi``: of the de Boor factors ``(v - u_lo) / (u_hi - u_lo)`` of every
    derivative order k and step r (``jr = r .. q``, ``q = p - k``: columns
    ``jr + k - 1`` and ``jr - r + p``); ``den_a``, ``den_b``: of the derivative
    poles' denominators ``u_{j+p} - u_{j+k-1}`` (``j = 0 .. q``) of every k >= 1.
    """
    lo, hi, da, db = [], [], [], []
    for k in range(p):
        q = p - k
        if k:
            j = np.arange(q + 1)
            da.append(j + p)
            db.append(j + k - 1)
        for r in range(1, q + 1):
            jr = np.arange(r, q + 1)
            lo.append(jr + k - 1)
            hi.append(jr - r + p)
    cat = lambda x: np.concatenate(x) if x else np.zeros(0, int)   # noqa: E731
    _TRIANGLES[p] = out = (cat(lo), cat(hi), cat(da), cat(db))
    return out


def _piece_derivatives(H, spans, v):
    """Derivatives 0..p-1 at ``v[i]`` of the polynomial piece of H on ``spans[i]``.

    :func:`_local_derivatives` on H's :func:`_windows`.

    Returns
    -------
    ndarray, shape (len(v), p, d)
    """
    K, Q = _windows(H, spans)
    return _local_derivatives(H.degree, K, Q, np.asarray(v, dtype=float))


def _knot_spans(H, vals):
    """Spans (2m,) of the pieces left and right of each knot value, and the values twice."""
    U = H.knots
    m = vals.size
    spans, twice = np.empty(2 * m, np.intp), np.empty(2 * m)
    spans[:m] = U.searchsorted(vals - KNOT_GROUP_TOL, side="left") - 1
    spans[m:] = U.searchsorted(vals + KNOT_GROUP_TOL, side="right") - 1
    twice[:m], twice[m:] = vals, vals
    return spans, twice


def _pieces_at_knots(H, vals):
    """Derivatives (left, right), each (m, p, d), of the two pieces meeting at each knot."""
    both = _piece_derivatives(H, *_knot_spans(H, vals))
    return both[:len(vals)], both[len(vals):]


def _smooth_orders(left, right, rtol):
    """Leading derivative orders (m,) in which the two pieces at each knot agree to rtol.

    ``rtol`` is a float or one value per knot (m,).
    """
    return _orders_within(_jumps(left, right), rtol)


def _jumps(left, right):
    """Jumps ``|left - right|`` (m, p) of the derivatives at each knot and their scales (m, p)."""
    nl, nr = row_norms(left), row_norms(right)
    scale = np.maximum(np.maximum(nl, nr), 1e-12 * nl[:, 1:2])
    d = left - right
    return row_norms(d), scale


def _orders_within(jumps, rtol):
    """:func:`_smooth_orders` from :func:`_jumps`."""
    jump, scale = jumps
    ok = jump <= np.asarray(rtol).reshape(-1, 1) * scale                          # (m, p)
    shifted = np.zeros(ok.shape, bool)                  # ok[:, 1:] and a False column
    shifted[:, :-1] = ok[:, 1:]
    return shifted.argmin(axis=1)


def _refit_samples(H, vals):
    """Parameters of :func:`_refit` (p + 2 per span of H's breaks ``vals``, and the end)
    and H's values there."""
    p, U = H.degree, H.knots
    brk = np.empty(vals.size + 2)
    brk[0], brk[1:-1], brk[-1] = U[p], vals, U[-p - 1]
    f = np.arange(p + 2) / (p + 2.0)
    t = np.empty((brk.size - 1) * (p + 2) + 1)
    t[:-1] = (brk[:-1, None] + (brk[1:] - brk[:-1])[:, None] * f).ravel()
    t[-1] = brk[-1]
    return t, H(t)


def _refit(H, vals, mult, samples=None):
    """Least-squares poles of H (columns may stack several curves) with the new multiplicities.

    Samples: p + 2 per span of H's breaks and the end, so the space's
    collocation is well posed (Schoenberg-Whitney); ``samples`` =
    :func:`_refit_samples` of H if already known.  Returns the knots, the
    poles (n, d) and the largest deviation per column (d,).
    """
    p, U = H.degree, H.knots
    U2 = np.concatenate([U[:p + 1], np.repeat(vals, mult), U[-p - 1:]])
    t, X = samples if samples is not None else _refit_samples(H, vals)
    B = _collocation(t, U2, p)
    P = _banded_fit(B, X, p)
    return U2, P, np.abs(B @ P - X).max(axis=0)


def _banded_fit(B, X, p):
    """Least-squares poles (n, d) of a degree-p collocation ``B`` (m, n) for the values X (m, d).

    The normal equations ``B^T B P = B^T X`` (NURBS Book §9.4.1, eq. 9.66):
    ``B^T B`` is symmetric positive definite (B has full column rank: p + 2
    samples per span, Schoenberg-Whitney) and banded (basis functions more
    than p apart never share a sample), so one banded Cholesky solve (LAPACK
    dpbsv, :func:`nurbs.banded.solve_spd_banded`) replaces the complete
    orthogonal factorisation of the dense m x n matrix (:func:`_gelsy`: 2-3
    times the time at 30-50 poles, 10 times at 130; the poles agree to ~1e-13
    relative).  Where the band is not numerically positive definite, :func:`_gelsy`.
    """
    try:
        return solve_spd_banded(_normal_band(B, p), B.T @ X)[0]
    except np.linalg.LinAlgError:
        return _gelsy(B, X)


#: Above this many poles the normal matrix's band is summed row window by row window
#: (:func:`_normal_band`) instead of taken from the dense product ``B^T B``.
BAND_DIRECT_MIN = 64


def _normal_band(B, p):
    """The upper band (p + 1, n) of ``B^T B`` in LAPACK's storage (``ab[p + i - j, j]``).

    A row of B is non-zero on at most p + 1 consecutive columns (its span's basis
    functions), starting at the first non-zero one (moved left to fit the last
    window); above ``BAND_DIRECT_MIN`` poles each diagonal k is summed from the
    rows' windows (``W[r, a] W[r, a + k]`` into column ``s_r + a``, one bincount),
    O(m p^2) instead of the dense product's O(m n^2).
    """
    m, n = B.shape
    ab = np.zeros((p + 1, n))
    if n <= BAND_DIRECT_MIN:
        dst, src = _band_indices(n, p)
        ab.put(dst, (B.T @ B).take(src))        # ab[p - k, k:] = diagonal k, every k <= p
        return ab
    cols = np.minimum((B != 0).argmax(axis=1), n - p - 1)[:, None] + np.arange(p + 1)
    W = B[np.arange(m)[:, None], cols]                               # (m, p + 1)
    for k in range(p + 1):
        ab[p - k, k:] = np.bincount(cols[:, :p + 1 - k].ravel(),
                                    (W[:, :p + 1 - k] * W[:, k:]).ravel(), n)[:n - k]
    return ab


@lru_cache(maxsize=128)
def _band_indices(n, p):
    """Flat indices ``(dst, src)`` of :func:`_normal_band`'s copy: ``ab[p - k, j]`` of the
    (p + 1, n) band and ``N[j - k, j]`` of the (n, n) normal matrix, ``k <= min(p, n - 1)``,
    ``k <= j < n`` (do not modify)."""
    dst, src = [], []
    for k in range(min(p, n - 1) + 1):
        j = np.arange(k, n)
        dst.append((p - k) * n + j)
        src.append((j - k) * n + j)
    return np.concatenate(dst), np.concatenate(src)


_LWORK = {}


def _gelsy(B, X):
    """``scipy.linalg.lstsq(B, X, lapack_driver="gelsy")[0]`` (complete orthogonal
    factorization with column pivoting, LAPACK dgelsy) without its per-call overhead.

    The same LAPACK call with the same ``cond`` (machine epsilon) and workspace
    (queried once per shape), so the same poles.  B (m, n), m >= n; X (m, d).
    """
    (m, n), d = B.shape, X.shape[1]
    if m < n:
        return lstsq(B, X, lapack_driver="gelsy", check_finite=False)[0]
    eps = np.finfo(float).eps
    lwork = _LWORK.get((m, n, d))
    if lwork is None:
        lwork = _LWORK[(m, n, d)] = int(lapack.dgelsy_lwork(m, n, d, eps)[0])
    x, info = lapack.dgelsy(B, X, np.zeros((n, 1), np.int32), eps, lwork, False, False)[1::3]
    if info < 0:
        raise ValueError(f"illegal value in argument {-info} of LAPACK gelsy")
    return x[:n]


class _Job:
    """One curve whose knot multiplicities may be lowered (:func:`smooth_all`)."""

    def __init__(self, curve, atol, breaks=None):
        p, U = curve.degree, curve.knots
        self.curve, self.atol = curve, atol
        if breaks is None:
            vals, cnt = breaks_and_mults(U[p + 1:-p - 1], KNOT_GROUP_TOL)
            breaks = vals, cnt, (cnt > 1).nonzero()[0]
        # ``multi``: the only knots whose multiplicity may be lowered
        self.vals, self.cnt, self.multi = breaks
        self.H = Spline(p, U, curve.cpw)
        self.tries = []

    @cached_property
    def strict(self):
        """The round-off deviation allowed to every try (``SMOOTH_FIT_RTOL`` relative to the
        largest homogeneous coordinate), computed where a try is made."""
        return SMOOTH_FIT_RTOL * float(np.abs(self.H.points).max())

    def candidates(self, left, right):
        """Multiplicities to try, with the deviation each may cause (loose first).

        ``left``, ``right``: the pieces at the knots ``vals[multi]`` (simple knots
        keep multiplicity 1 whatever their continuity).
        """
        levels = [(0, LOOSE_JUMP_RTOL, self.atol)] if self.atol > 0 else []
        cnt = self.cnt[self.multi]
        jumps = _jumps(left, right)
        for level, rtol, tol in levels + [(1, SMOOTH_JUMP_RTOL, self.strict)]:
            low = _lowest(cnt, self.curve.degree, jumps, rtol)
            if not (low == cnt).all():              # np.array_equal (same shape)
                new = self.cnt.copy()
                new[self.multi] = low
                self.tries.append((level, new, max(tol, self.strict)))


def _lowest(cnt, p, jumps, rtol):
    """The lowest multiplicities (k,) the knots of multiplicities ``cnt`` (k,) of a degree-p
    curve may take: p minus the orders whose :func:`_jumps` stay within ``rtol``
    (:func:`_orders_within`), at least 1, at most ``cnt``."""
    return np.minimum(cnt, np.maximum(p - _orders_within(jumps, rtol), 1))


def _all_candidates(jobs):
    """:meth:`_Job.candidates` of every job, the knot jumps of all in one :func:`_jumps`
    and, per level, one :func:`_orders_within` and one test of all knots' new
    multiplicities (row by row: the same numbers as job by job); a job gets a try
    only where one of its knots changes (:func:`_level_tries`)."""
    if not jobs:
        return
    pieces = _derivatives_at_knots(jobs)
    if len(jobs) == 1 or len({lr[0].shape[1:] for lr in pieces}) > 1:   # one degree, one d
        for job, (left, right) in zip(jobs, pieces):
            job.candidates(left, right)
        return
    jumps = _jumps(np.concatenate([lr[0] for lr in pieces]),
                   np.concatenate([lr[1] for lr in pieces]))
    cnt = np.concatenate([j.cnt[j.multi] for j in jobs])
    bounds = _column_starts([lr[0].shape[0] for lr in pieces])
    loose = [j.atol > 0 for j in jobs]
    for level, rtol in ((0, LOOSE_JUMP_RTOL), (1, SMOOTH_JUMP_RTOL)):
        if level == 0 and not any(loose):
            continue
        low = _lowest(cnt, jobs[0].curve.degree, jumps, rtol)
        _level_tries(jobs, level, low, cnt, bounds, loose if level == 0 else None)


def _level_tries(jobs, level, low, cnt, bounds, only=None):
    """:meth:`_Job.candidates`' try of one level for every job whose knots
    ``bounds[i]:bounds[i + 1]`` of ``low`` differ from ``cnt`` (and ``only[i]``, if
    given), with the deviation allowed at that level."""
    changed = (low != cnt).nonzero()[0]
    if not changed.size:
        return
    hit = set(np.searchsorted(bounds, changed, side="right").tolist())    # job index + 1
    for i in sorted(hit):
        job = jobs[i - 1]
        if only is not None and not only[i - 1]:
            continue
        new = job.cnt.copy()
        new[job.multi] = low[bounds[i - 1]:bounds[i]]
        job.tries.append((level, new, max(job.atol if level == 0 else job.strict, job.strict)))


def _derivatives_at_knots(jobs):
    """:func:`_pieces_at_knots` of every job at its multiple knots (``vals[multi]``), one
    :func:`_local_derivatives` per degree; orders 1..p-1 only (order 0, the values, is
    left 0: :func:`_jumps` reads only the derivatives).

    The pieces of the poles ``H.points`` (n, d): ``H.cpw`` would add a column of
    ones, whose derivatives are 0 and add 0 to :func:`_jumps`' norms.
    """
    by_shape = {}
    for i, j in enumerate(jobs):
        by_shape.setdefault((j.curve.degree, j.H.points.shape[1]), []).append(i)
    out = [None] * len(jobs)
    for (p, _), idx in by_shape.items():
        knot_off, pole_off = _window_offsets(p)
        spans, K, Q, V = {}, [], [], []      # a side's C and D: the same spans and knots
        for i in idx:
            j = jobs[i]
            key = j.curve.knots.tobytes()
            if key not in spans:
                s, v = _knot_spans(j.H, j.vals[j.multi])
                s = s[:, None]
                spans[key] = s, v, j.H.knots[s + knot_off]
            s, v, k = spans[key]
            K.append(k)
            Q.append(j.H.points[s + pole_off])
            V.append(v)
        if len(idx) == 1:
            d = _local_derivatives(p, K[0], Q[0], V[0], first=1)
        else:
            d = _local_derivatives(p, np.concatenate(K), np.concatenate(Q), np.concatenate(V),
                                   first=1)
        a = 0
        for i, v in zip(idx, V):
            m = v.size // 2
            out[i] = d[a:a + m], d[a + m:a + 2 * m]
            a += 2 * m
    return out


@lru_cache(maxsize=16)
def _window_offsets(p):
    """``arange(1 - p, p + 1)``, ``arange(-p, 1)``: the knot and pole columns of
    :func:`_windows` around a span (do not modify)."""
    return np.arange(1 - p, p + 1), np.arange(-p, 1)


def _groups(jobs, results):
    """Jobs to refit together: same degree, knots and new multiplicities (a side's C and D).

    Only curves whose next tries ask for the very same multiplicities share a
    solve, so each gets exactly its own space (as :func:`smooth_knots` one by
    one).  A common space with the larger of two members' multiplicities
    would fit both, but it puts the kept knots of one curve into the other: a
    boundary C that is smooth where its cross derivative D really jumps kept
    D's C0 knots and the patches folded (random 3-hole, seed 0: G1 166 deg).

    Returns
    -------
    list of (list of int, ndarray of int)
        The job indices of each group and the multiplicities (m,) of their breaks.
    """
    groups = {}
    for i, j in enumerate(jobs):
        if results[i] is None and j.tries:
            new = j.tries[0][1]
            key = (j.curve.degree, j.curve.knots.tobytes(), new.tobytes())
            groups.setdefault(key, ([], new))[0].append(i)
    return list(groups.values())


def _refit_round(jobs, results):
    """Each job's next try refitted (:func:`_groups` share one lstsq); False when none is left."""
    groups = _groups(jobs, results)
    samples = _shared_samples(jobs, groups)
    for idx, new in groups:
        j0 = jobs[idx[0]]
        cols = _column_starts([jobs[i].H.points.shape[1] for i in idx])
        t, X = samples[j0.curve.degree, j0.curve.knots.tobytes()]
        if len(idx) == 1:                       # a curve alone: its own poles and samples
            H, Xg = j0.H, X[idx[0]]
        else:
            H = Spline(j0.curve.degree, j0.curve.knots,
                       np.concatenate([jobs[i].H.points for i in idx], axis=1))
            Xg = np.concatenate([X[i] for i in idx], axis=1)
        U2, P, err = _refit(H, j0.vals, new, (t, Xg))
        for i, a, b in zip(idx, cols[:-1], cols[1:]):
            _, _, tol = jobs[i].tries.pop(0)
            if err[a:b].max() <= tol:
                c = jobs[i].curve
                results[i] = _refitted(c, U2, P[:, a:b])
    return bool(groups)


def _shared_samples(jobs, groups):
    """:func:`_refit_samples` of every job of a round, one evaluation per (degree, knots)
    (a side's C and D refitted with different multiplicities share their samples).

    Returns dict (degree, knot bytes) -> (t, {job index: values (m, d)}).
    """
    spaces = {}
    for idx, _ in groups:
        c = jobs[idx[0]].curve
        spaces.setdefault((c.degree, c.knots.tobytes()), []).extend(idx)
    out = {}
    for key, idx in spaces.items():
        j0 = jobs[idx[0]]
        H = j0.H if len(idx) == 1 else Spline(j0.curve.degree, j0.curve.knots,
                                               np.concatenate([jobs[i].H.points for i in idx], 1))
        t, X = _refit_samples(H, j0.vals)
        cols = _column_starts([jobs[i].H.points.shape[1] for i in idx])
        out[key] = t, {i: X[:, a:b] for i, a, b in zip(idx, cols[:-1], cols[1:])}
    return out


def _column_starts(widths):
    """``[0, w0, w0 + w1, ...]``: where each of several side-by-side blocks starts (list of
    int, one more than ``widths``; np.cumsum's, in Python ints)."""
    out = [0]
    for w in widths:
        out.append(out[-1] + w)
    return out


def _refitted(c, knots, cpw):
    """``Curve.from_homogeneous(c.degree, knots, cpw, rational=c.rational)`` without the
    knot checks: ``knots`` are c's own with lower interior multiplicities (clamped,
    non-decreasing, sized for ``cpw``).  The weights are checked as there."""
    if (cpw[:, -1] < MIN_WEIGHT).any() or not np.isfinite(cpw).all():
        raise KernelError("homogeneous weights must be finite and positive")
    out = Curve.__new__(Curve)
    out.degree, out.periodic, out.rational = c.degree, False, bool(c.rational)
    out.knots, out.cpw = knots, np.ascontiguousarray(cpw, dtype=float)
    return out


def smooth_all(curves, atols):
    """:func:`smooth_knots` of several curves, batched.

    The pieces at every knot of every curve come from one vectorised
    evaluation per degree; the refits of curves with the same knots and the
    same new multiplicities (curves fitted on one grid) share one
    collocation matrix and one QR least-squares solve with their poles as the
    columns of the right-hand side; each curve gets the result
    :func:`smooth_knots` gives it alone.

    Parameters
    ----------
    curves : list of Curve
    atols : list of float
        Allowed deviation of each (:func:`smooth_knots`).

    Returns
    -------
    list of Curve
        A curve that is not changed is returned itself.
    """
    jobs, where, known = [], [], {}
    for i, (c, atol) in enumerate(zip(curves, atols)):
        p = c.degree
        if c.periodic or c.knots.size <= 2 * p + 2:
            continue
        key = (p, c.knots.tobytes())                  # a side's C and D share their knots
        job = _Job(c, atol, known.get(key))
        known[key] = job.vals, job.cnt, job.multi
        if job.cnt.max() > 1:                 # simple knots: no multiplicity can be lowered
            jobs.append(job)
            where.append(i)
    _all_candidates(jobs)
    results = [None] * len(jobs)
    if any(j.tries for j in jobs):              # nothing to lower: no refit round at all
        while _refit_round(jobs, results):
            pass
    out = list(curves)
    for i, r in zip(where, results):
        if r is not None:
            out[i] = r
    return out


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
    only C0 inside, so this matters for fitted jets.  (:func:`smooth_all`
    does several curves at once.)

    Parameters
    ----------
    curve : Curve
    atol : float
        Allowed deviation (homogeneous coordinates, model units).
    """
    return smooth_all([curve], [atol])[0]


def _strip(curve):
    """The same control points with every weight set to 1 (Piegl's B-spline hole)."""
    return Curve(curve.degree, curve.knots, curve.points)


def _flip(curve):
    return curve.with_cpw(np.concatenate([-curve.cpw[:, :-1], curve.cpw[:, -1:]], axis=1))


def _unit_end_weights(C, D, Cw=None, Fw=None):
    """Möbius-reparameterized ``C^w`` with end weights 1, and the field of D mapped alike.

    ``Cw``, ``Fw``: ``h4(C)``, ``field4(D)`` if already built.
    """
    w = C.cpw[:, -1]
    if abs(w[0] - 1.0) <= WEIGHT_ONE_TOL and abs(w[-1] - 1.0) <= WEIGHT_ONE_TOL:
        return (h4(C) if Cw is None else Cw), (field4(D) if Fw is None else Fw), 0.5
    alpha = reparam.mobius_alpha_for_end_weights(C, 1.0, 1.0)
    Cm = reparam.mobius(C, alpha)
    Cm = reparam.scale_weights(Cm, 1.0 / Cm.cpw[-1, -1])
    A = Curve(D.degree, D.knots, D.cpw[:, :3])
    Am = reparam.mobius(A, alpha)                   # numerator: mu^p A(phi(s))
    pts = np.concatenate([Am.cpw[:, :3], np.zeros((Am.n_ctrl, 1))], axis=1)
    return h4(Cm), Curve(Am.degree, Am.knots, pts), alpha


def prepare(hole, rational=True, cancel_tangential=True, flags=False):
    """Per-side homogeneous data satisfying Yang's conditions 1-3.

    Parameters
    ----------
    hole : Hole
    rational : bool
        False sets every weight of C and D to 1 first (Piegl's method on the
        B-spline version of the hole, Yang §8 / Fig. 13).
    cancel_tangential : bool
        Replace a field whose tangential part changes fast or is large by ``F + b C^w'``
        (same tangent planes, :func:`tangential.cancel_tangential`), and one whose
        size varies many times along the side by ``s F``, ``s > 0``
        (:func:`tangential.even_size`); either marks the side ``straightened``.
    flags : bool
        Also return :func:`flat_flags` of the result (known from the joins,
        not computed again).

    Returns
    -------
    list of SideData[, ndarray of bool (n,)]
    """
    triples = split_sides(hole.sides, smooth=True)
    if not rational:
        triples = [(_strip(C), _strip(D), name) for C, D, name in triples]
    _check(triples)
    raw = [(h4(C), field4(D)) for C, D, _ in triples]
    shared = _side_samples(raw)
    if shared is None:
        pts, fvals = _samples(raw, fields=True)
    else:
        pts, fvals = _check_points(*shared[:2])
    size = float(np.linalg.norm(np.ptp(pts.reshape(-1, 3), axis=0)))   # Hole.size()'s
    _check_gaps(triples, pts, size)
    data = []
    for (C, D, name), (cw, fw), flip in zip(triples, raw, _inward(raw, pts, fvals)):
        if flip:
            D, fw = _flip(D), Spline(fw.degree, fw.knots, -fw.points)     # (A, 0) -> (-A, 0)
        data.append((name, C, D, flip) + _unit_end_weights(C, D, cw, fw))
    if shared is not None and any(d[-1] != 0.5 for d in data):
        shared = None                             # a Möbius map: other curves than sampled
    if shared is not None:
        shared = _flipped_fields(shared, [d[3] for d in data])
    rates, leans, spreads = tangential.tangential_measures(
        [(Cw, Fw) for *_, Cw, Fw, _ in data],
        samples=None if shared is None else (shared[0][:, ::2], shared[2], shared[1][:, ::2])
    ) if cancel_tangential else (None,) * 3
    out = []
    for i, (name, C, D, flip, Cw, Fw, alpha) in enumerate(data):
        changed = False
        if cancel_tangential:
            Fw, changed = tangential.cancel_tangential(Cw, Fw, measured=rates[i],
                                                       measured_lean=leans[i])
            Fw, resized = tangential.even_size(Cw, Fw, measured=spreads[i])
            changed = changed or resized
        sd = SideData(name, C, D, Cw, Fw, alpha, flip, straightened=changed)
        if shared is not None and not changed:
            h, f, d1 = shared
            sd.samples = SideSamples(Cw, Fw, h[i], d1[i, d1.shape[1] // 2],
                                     f[i, f.shape[1] // 2])
        sd.pieces = [sd]
        out.append(sd)
    frames = _frames(out)                        # merge.needs_join's test, kept
    flat = _flat(*frames)
    if flat.any() or _kinks(*frames, flat=flat).any():
        joined, flat = join_flat(out, frames=frames, with_flags=True)
        out = move_flat_corners(joined, size, flat)
        if flat is None or out is not joined:
            flat = flat_flags(out)
    return (out, flat) if flags else out         # no flat corner, no kink: nothing joined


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


def curvature_jumps(sides, size, flat=None):
    """Flat corners k (sides k-1, k meet at 180 degrees) where the normal curvature jumps.

    At a flat corner the Coons patch is a singular point and its twist
    ``S_uv(0, 0)`` is one vector for both edges, whose normal part must be
    ``lambda_0 n . H''(0)`` for each edge (``H`` the half, ``lambda_0`` the
    §7.1 factor): equal only when both halves have the same normal curvature
    there.  Where they do not (a cylinder meeting a sphere tangentially, a
    closed B-spline edge that is only C1 at its start) no twist keeps the
    patch's tangent planes near the corner (the §7.2 angle does not shrink
    with the span), so such a corner must not be a patch corner.
    ``flat``: :func:`flat_flags` if already known.
    """
    flat = flat_flags(sides) if flat is None else flat
    out = []
    for k in np.flatnonzero(flat):
        a, b = _normal_curvature(sides[k - 1], 1.0), _normal_curvature(sides[k], 0.0)
        if abs(a - b) > CURVATURE_JUMP_RTOL * (abs(a) + abs(b) + 1.0 / size):
            out.append(int(k))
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


def loop_kinks(cw):
    """Parameters of the C0 knots of a 4D curve where its 3D tangent turns by ``JOIN_DEG`` or more.

    The kinks left inside a side by :func:`merge.crease_join` (a joined flat
    corner turns by less).  One-sided derivatives from the hodograph's poles
    (``splines._one_sided``, NURBS Book eq. 3.4); a C0 knot whose copies are not
    exactly equal counts as a kink.

    Returns
    -------
    ndarray (k,)
    """
    ks = c0_knots(cw)
    if not ks.size:
        return ks
    d, out = hodograph(cw), []
    for k in ks:
        ends = _one_sided(cw, d, k)
        if ends is None or float(angle_deg(to3(ends[2], ends[0])[None],
                                           to3(ends[2], ends[1])[None])[0]) >= JOIN_DEG:
            out.append(float(k))
    return np.array(out)


def loop_jumps(loop, size):
    """Parameters of the flat C0 knots of a joined side where the normal curvature jumps.

    The test of :func:`curvature_jumps` at the joins inside a side (earlier
    flat corners between different neighbours, e.g. a cylinder and a surface of
    revolution meeting tangentially): a cut there is a singular patch corner
    whose twist cannot keep both planes.  Kinks (:func:`loop_kinks`) are left out.

    Parameters
    ----------
    loop : SideData
    size : float
        The hole's length scale.

    Returns
    -------
    ndarray (k,)
    """
    kinks = set(loop_kinks(loop.Cw).tolist())
    out = []
    for k in c0_knots(loop.Cw):
        if float(k) in kinks:
            continue
        a = _normal_curvature(_piece(loop, 0.0, float(k), ""), 1.0)
        b = _normal_curvature(_piece(loop, float(k), 1.0, ""), 0.0)
        if abs(a - b) > CURVATURE_JUMP_RTOL * (abs(a) + abs(b) + 1.0 / size):
            out.append(float(k))
    return np.array(out)


def _resplit_loop(sides, bad, size=None):
    """A smooth closed loop cut into three sides away from the corners in ``bad`` and
    from the kinks inside the sides (:func:`loop_kinks`: a cut there would put a
    patch corner, whose tangent plane holds both edge tangents, on a crease), and,
    given the hole's ``size``, from the curvature jumps at the joins inside them
    (:func:`loop_jumps`)."""
    loop, marks = _join_all(sides)
    bad_t = np.r_[marks[bad], loop_kinks(loop.Cw)]
    if size is not None:
        bad_t = np.r_[bad_t, loop_jumps(loop, size)]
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


def move_flat_corners(sides, size, flat=None):
    """Sides with no patch corner where the boundary's normal curvature jumps.

    Only for a smooth closed loop (every corner flat: a 1-sided hole split
    into three, a cut across a tangent junction): it is joined into one curve
    and cut into three sides at points evenly spread along it and as far as
    possible from the jumps and from kinks inside the sides.  A jump at a flat
    corner of a hole that also has real corners is left (moving it there made
    the patches fold on the cylinder / revolution / cone hole; see the report
    of this change).  ``flat``: :func:`flat_flags` of ``sides`` if known.
    Returns ``sides`` itself where nothing moves.
    """
    flat = flat_flags(sides) if flat is None else flat
    if not flat.all():
        return sides
    bad = curvature_jumps(sides, size, flat)
    return _resplit_loop(sides, bad, size) if bad else sides
