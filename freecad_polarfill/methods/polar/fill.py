"""Hole filling with one G2 polar cap (Shi 2013 §7 with SYSP11, DESIGN.md).

Steps: estimate the pole O and normal N; join the sides' jets into periodic
B_o, B_v, B_vv (:mod:`join`); D_v = least-squares cubic periodic fit of
eq. (10) (projection of B_o - O into the pole's tangent plane, knots at the
corners and thirds of the sides, so that it follows the boundary's slowing at
the corners and the radial curves do not twist; its control polygon made to turn
one way, :mod:`star`, so the cap does not fold at the pole); alpha, beta its
coordinates; L, M, R by the
least-squares fit of §7 (or given); fit B_o, B_v, B_vv in a periodic
degree-6 space whose breaks sit where the data need them (:mod:`breaks`),
with the corner poles fixed and, in the same banded solve, the exact
representation of alpha^2, alpha beta, beta^2 and D_v (so D_vv by eq. (5)
is exact); radial Hermite of degree >= 5 (:mod:`hermite`), the pole's
fourth-order term made a quartic form without folding the cap at its corners
(:mod:`quartic`).  Where the boundary
lies on one implicit quadric (sphere, ellipsoid, cylinder), the pole, normal and
L, M, R come from it and a free radial row makes the cap follow it (:mod:`quadric`).
"""
import functools
import time

import numpy as np

from ...errors import FillError
from ...nurbs import lean
from ...nurbs.surface import Surface
from . import breaks, hermite, pole_height, pole_ring, predict, quadric, quartic, space, star
from .conditions import fit_lmr
from .construct import eigvalsh, frame, solve
from .join import Boundary, HoleJets, _cross_cm, _dot, arc_scale

#: Relative fit tolerances of B_o (x hole size), B_v (x max |B_v|), B_vv (x max |B_vv|).
FIT_TOL = (1e-9, 1e-8, 1e-6)
#: Tolerance factor on the pieces that end at a blended corner: the cap's curvature
#: there divides fit errors by |S_u|^2 -> 0, and the data carry the C4 bump of the
#: blend composed with the smoothstep, which degree 6 resolves slowly.  1e-2 gave the
#: same G0, G1, G2 and pole figures on the bench holes (bumpy G2 2.0e-5 instead of 6.7e-5)
#: with 3-10 % more u-poles; 1 lets the ellipsoid's G2 at a corner grow to 5.8e-4.
CORNER_TOL = 1e-1
#: Fraction of the jets' own relative fit error that the boundary fit may add.
JET_FRACTION = 0.25
#: Tolerance factor of a round hole: no corners amplify its fit errors, and every
#: u-span more raises the float noise of the curvature near the pole (~ (p / h)^2 eps).
ROUND_RELAX = 30.0
#: Initial spans: ``spans`` per this many u-periods (a box corner side's pieces).
PIECE_U = 15.0
#: Gauss-Newton steps of the pole and normal (:func:`_arc_pole`).
POLE_STEPS = 8
#: Degree of the height polynomial of :func:`_height_pole` (the pole off a sphere).
HEIGHT_DEGREE = 4
#: RMS circle-arc residual (x hole size) under which the boundary counts as spherical
#: and the arc pole (:func:`_arc_pole`, exact there) is kept.
ARC_RTOL = 1e-6
#: Smallest gap between two D_v breaks, as a fraction of the mean gap.
DV_MIN_GAP = 0.25
#: Fit points per span (Gauss-Legendre); the fit's residual there is the check: at most
#: FIT_POINTS, at least FIT_MIN, and FIT_EXTRA more than the multiplicity of the span's
#: left break (the basis functions that start there: the fit stays regular and overdetermined).
#: Measured with FIT_MIN 4-5: the same figures on smooth jets, but the fits of fitted
#: (noisy) jets follow their noise more and need another pass; the cost of a pass is
#: mostly per call, not per point, so 7 everywhere.  (FIT_MIN 5 with the first pass
#: refining above RETRY: the same spans and passes on every bench hole, but G2 on the
#: middle 80 % of the cylinder-revolution-cone and 12-gon B-spline sheet holes of the
#: robustness tables 1.05e-3 and 1.3e-3, over the 1e-3 promise.)
FIT_POINTS, FIT_MIN, FIT_EXTRA = 7, 7, 2
#: Maximum number of spans per piece between two data breaks.
MAX_SPANS = 64
#: First spans of a piece from the a priori error of B_o (:mod:`predict`): the least-squares
#: constant K of ``K |a_7| w^7`` (measured on the benchmark holes: 0.007-0.036, median 0.03)
#: and the error ratio aimed at (the refinement below ends at 0.1-0.9 of the tolerance;
#: 0.1 gives 5-20 % more u-spans, and the float noise of the curvature next to the pole
#: of a 12-gon then exceeds 1e-9).
PREDICT_CONST, PREDICT_TARGET = 0.03, 0.25
#: Samples per piece of the a priori error (:func:`predict.spans_needed`).  4 gives the same
#: passes and figures on the bench holes (~0.3 ms less) but other spans on the extrusion
#: sheet of the robustness table, whose fold then comes and goes with them.
PREDICT_SAMPLES = 8
#: B_o's tolerance at a corner piece is at least this times the gap between the two
#: sides' jets at the corner (relative to the hole size).
GAP_FLOOR = 2.0
#: Assumed convergence order of the degree-6 fit and safety factor of the span prediction.
RATE, SAFETY = 6.0, 1.2
#: A piece of an n > 1 hole is refined only above RETRY x the tolerance (a whole fit pass
#: for a span or two; the tolerances are 100x under the G0-G2 bars): the conic and
#: cylinder holes' middle pieces end their first pass at 1.1 x; a round hole's first pass
#: refines above 1 x (at 2 x its G1 doubles).
RETRY = 2.0
#: A refined piece whose error fell by less than this factor is not refined again.
STALL = 0.25
#: One-sided offset (side parameter) at which the jump of the data at a jet knot is read
#: (the knots are known to 1e-12), the factor by which a piece's error ratio may exceed
#: the half jump's and still be the jump's, and the fall per piece of a jump's
#: least-squares error up to which a piece is that error's ringing (:func:`_jump_pieces`;
#: measured 0.1-0.2 on the saddle hole, 0.1-0.45 on a synthetic kink).
JUMP_DT, JUMP_SLACK, RING = 1e-11, 4.0, 0.5


def _once(f):
    """``f()`` computed at the first call of the returned function and kept
    (``functools.lru_cache`` of a function without arguments, without building one)."""
    kept = []

    def once():
        if not kept:
            kept.append(f())
        return kept[0]
    return once


def _samples(hole, m=33, jets=None):
    """Boundary points and neighbour normals, each (n m, 3).

    m points per side, both ends included (every corner twice, symmetrically);
    a round hole leaves its end out -- the seam point twice would bias the fit.
    ``jets``: the hole's :class:`join.HoleJets`, if built.
    """
    return (HoleJets(hole) if jets is None else jets).normals(*_sample_at(hole, m))


@functools.lru_cache(maxsize=None)
def _unit_grid(m, closed):
    """``linspace(0, 1, m)`` (closed) or ``arange(m) / m``, read-only, cached."""
    t = np.linspace(0, 1, m) if closed else np.arange(m) / m
    t.flags.writeable = False
    return t


def _sample_at(hole, m=33):
    """Side indices and side parameters of :func:`_samples`, each (n m,)."""
    t1 = _unit_grid(m, hole.n > 1)
    t = np.empty((hole.n, m))
    t[:] = t1
    return np.repeat(np.arange(hole.n), m), t.reshape(-1)


class _SampledJets:
    """The jets of :func:`_sample_at`'s points, evaluated once (:meth:`HoleJets.jets_cm`).

    ``jets_cm`` and ``has_e`` are what :func:`pole_height.second_order` reads of a
    :class:`HoleJets`; it is called at these very points, so it gets them from here
    instead of a second evaluation.  ``samples``: the ``(pts, nrm)`` of :func:`_samples`
    (points C and unit normals C' x D, the same numbers: :meth:`HoleJets.normals`).
    """

    def __init__(self, jets, hole):
        self.has_e = jets.has_e
        self.kt = _sample_at(hole)
        self.cm = jets.jets_cm(*self.kt)           # (C, C', C''), (D, D'), E, each (3, s)
        (C, C1, _), (D, _), _ = self.cm
        nrm = _cross_cm(C1, D)
        self.samples = C.T, (nrm / np.sqrt(_dot(nrm, nrm))).T

    def jets_cm(self, k, t):
        """The jets at the sample points (``k, t`` must be :func:`_sample_at`'s)."""
        return self.cm


def estimate_pole(hole, samples=None, size=None):
    """Pole O, normal N and (L, M, R) in the frame ``frame(N)``.

    ``samples``: the ``(pts, nrm)`` of :func:`_samples`, if known; ``size``: the
    hole size, if known.

    (L, M, R) come from a quadric fit (in the frame of its normal); O and N from
    the circle-arc condition (:func:`_arc_pole`), started at the quadric's normal,
    or, where that condition fails (boundary not on a sphere, RMS residual above
    ``ARC_RTOL`` x size), from a degree-``HEIGHT_DEGREE`` height fit (:func:`_height_pole`).

    Fits ``z = h0 + g.x + x^T H x / 2`` (local frame at the boundary centroid,
    z along the mean neighbour normal) to the boundary points and, through
    the slopes, to the neighbours' normals, by linear least squares.
    """
    pts, nrm = _samples(hole) if samples is None else samples
    size = HoleJets(hole).size() if size is None else size
    N0 = nrm.sum(axis=0)
    c = pts.mean(axis=0)
    if np.linalg.norm(N0) < 1e-9 * len(nrm) or np.any(nrm @ (N0 / np.linalg.norm(N0)) <= 0.05):
        # the neighbours' normals give no hole normal (a tube end: they sum to ~0)
        return _plane_pole(hole, pts, nrm, c, size)
    X0, Y0, N0 = frame(N0)
    q = (pts - c) @ np.stack([X0, Y0, N0], axis=1)
    x, y, z = q.T
    nz = nrm @ N0
    sx, sy = -(nrm @ X0) / nz, -(nrm @ Y0) / nz
    k = x.size
    A = np.zeros((3, k, 6))         # heights (scaled by size), then the two slopes
    A[0] = np.stack([np.ones(k), x, y, x * x / 2, x * y, y * y / 2], axis=1) / size
    A[1, :, 1], A[1, :, 3], A[1, :, 4] = 1.0, x, y
    A[2, :, 2], A[2, :, 4], A[2, :, 5] = 1.0, x, y
    A = A.reshape(3 * k, 6)
    b = np.concatenate([z / size, sx, sy])
    h0, g1, g2, a, bb, cc = np.linalg.lstsq(A, b, rcond=None)[0]
    N = N0 - g1 * X0 - g2 * Y0
    N /= np.linalg.norm(N)
    # height of O on the line c + h N: a circle arc from O (tangent to the pole
    # plane) to C_i (tangent to the neighbour) makes equal angles with both
    # tangents: (C_i - O) . (N + n_i) = 0, linear least squares in h
    ai = (pts - c) @ N + np.sum((pts - c) * nrm, axis=1)
    bi = 1 + nrm @ N
    O = c + (ai @ bi) / (bi @ bi) * N
    Nq = N
    O, N = _arc_pole(pts, nrm, c, O, N, size)
    arc = _arc_resid(pts, nrm, O, N)
    if np.sqrt(arc @ arc / arc.size) > ARC_RTOL * size:     # not on a sphere
        O, N = _height_pole(q / size, sx, sy, c, X0, Y0, N0, size)
    X, Y, _ = frame(Nq, X0)
    Q = np.array([[X @ X0, X @ Y0], [Y @ X0, Y @ Y0]])
    H = Q @ np.array([[a, bb], [bb, cc]]) @ Q.T / np.sqrt(1 + g1 * g1 + g2 * g2)
    return O, N, (float(H[0, 0]), float(H[0, 1]), float(H[1, 1]))


def _plane_pole(hole, pts, nrm, c, size):
    """Pole, normal and (L, M, R) where the neighbours' normals give no hole normal.

    N is the normal of the least-squares plane of the boundary points (smallest
    singular vector), oriented away from the material: along the mean
    cross-boundary derivative D, which points from the neighbours into the
    hole.  O is on the line ``c + h N`` at the height where circle arcs leave the
    boundary along the cross-boundary directions and arrive tangent to the pole
    plane (linear least squares; N is kept), and (L, M, R) from
    the circles through O tangent to the pole plane, ``k = 2 (C - O).N / |C - O|^2``
    averaged (umbilic): a tube end gets a dome.

    Raises FillError when the boundary is no plane-like loop either (the plane
    normal is nearly perpendicular to the cross-boundary directions everywhere).
    """
    N = np.linalg.svd(pts - c, full_matrices=False)[2][-1]
    (_, C1, _), (D, _), _ = HoleJets(hole).jets(*_sample_at(hole, pts.shape[0] // hole.n))
    T = C1 / np.linalg.norm(C1, axis=1, keepdims=True)
    d = D - np.sum(D * T, axis=1, keepdims=True) * T        # cross-boundary unit direction
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    dn = d @ N
    if abs(dn.mean()) < 0.05:
        raise FillError("the neighbours' normals give no hole normal (they cancel out or"
                        " lie nearly in the hole's plane) and the boundary's plane does not"
                        " either; give the pole position and normal")
    N = N * np.sign(dn.mean())
    # circle arc from C_i (tangent d_i) to O = c + h N (tangent to the pole plane): the
    # chord makes equal angles with both tangents, (O - C_i).d_i = |P_N(O - C_i)|,
    # linear in h (least squares); unlike (C_i - O).(N + n_i) = 0 it does not need the
    # neighbours' normals oriented like N
    g = c - pts
    a = np.sum(g * d, axis=1) - np.linalg.norm(g - np.outer(g @ N, N), axis=1)
    O = c - (a @ (d @ N)) / ((d @ N) @ (d @ N)) * N
    g = pts - O
    kap = float(np.mean(2 * (g @ N) / np.sum(g * g, axis=1)))
    return O, N, (kap, 0.0, kap)


def _arc_resid(pts, nrm, O, N):
    """Circle-arc residuals ``(C_i - O) . (N + n_i)``, shape (k,) (:func:`_arc_pole`)."""
    g = pts - O
    return g @ N + np.add.reduce(g * nrm, axis=1)


def _height_pole(q, sx, sy, c, X0, Y0, N0, size, deg=HEIGHT_DEGREE):
    """Pole and normal of a height polynomial fitted to the boundary: off a sphere.

    Fits ``z = sum c_ij x^i y^j`` (i + j <= ``deg``) in the frame (X0, Y0, N0)
    at the centroid c to the boundary heights and, through the slopes
    ``(sx, sy)``, to the neighbours' normals (linear least squares, coordinates
    scaled by ``size``); the pole is the graph's point over c and N its normal
    there.  On a bumpy surface the circle-arc pole sits off the surface by
    ~1 % of the hole and tilts N by degrees: the cap then bulges away from it.

    Parameters
    ----------
    q : ndarray (k, 3), boundary points in the frame, divided by ``size``
    sx, sy : ndarray (k,), slopes dz/dx, dz/dy of the neighbours' tangent planes
    c, X0, Y0, N0 : ndarray (3,), centroid and frame; size : float

    Returns
    -------
    O (3,), N (3,) unit
    """
    x, y, z = q.T
    ex = pole_height._exponents(deg)
    Xp, Yp = pole_height._powers(x, deg), pole_height._powers(y, deg)   # power tables
    V, Vx, Vy = (pole_height._design(Xp, Yp, ex, *d) for d in ((0, 0), (1, 0), (0, 1)))
    co = np.linalg.lstsq(np.vstack([V, Vx, Vy]), np.concatenate([z, sx, sy]), rcond=None)[0]
    h0, g1, g2 = co[0], co[deg + 1], co[1]     # (0, 0), (1, 0), (0, 1)
    N = N0 - g1 * X0 - g2 * Y0
    return c + h0 * size * N0, N / np.linalg.norm(N)


def _arc_pole(pts, nrm, c, O, N, size, steps=POLE_STEPS):
    """Pole and normal from the circle-arc condition in both: Gauss-Newton on (h, N).

    ``f_i = (C_i - O) . (N + n_i) = 0`` with ``O = c + h N`` (c the boundary
    centroid): exact for a hole cut from a sphere whatever the shape of the
    loop (the quadric fit of :func:`estimate_pole` tilts N on a sphere when
    the loop is not symmetric).  N moves by ``a X + b Y``; a step is kept only
    if it lowers the residual, so the quadric estimate is the fallback.

    Parameters
    ----------
    pts, nrm : ndarray (k, 3), boundary points and neighbour normals
    c : ndarray (3,), centroid; O, N : start (N unit)
    size : float, hole size (the residual's scale)

    Returns
    -------
    O (3,), N (3,)
    """
    g = pts - c
    h = (O - c) @ N

    def resid(h, N):
        return (g - h * N) @ N + np.add.reduce((g - h * N) * nrm, axis=1)

    r = resid(h, N)
    J = np.empty((g.shape[0], 3))                   # columns d f / d (h, a, b)
    for _ in range(steps):
        X, Y, _ = frame(N)
        J[:, 0], J[:, 1], J[:, 2] = -(1 + nrm @ N), g @ X - h * (nrm @ X), g @ Y - h * (nrm @ Y)
        dx = np.linalg.lstsq(J, -r, rcond=None)[0]
        N1 = N + dx[1] * X + dx[2] * Y
        N1 /= np.sqrt(N1.dot(N1))                   # np.linalg.norm of a vector
        r1 = resid(h + dx[0], N1)
        if not r1 @ r1 < r @ r:
            break
        h, N, r = h + dx[0], N1, r1
        if np.abs(dx[1:]).max() < 1e-13 and abs(dx[0]) < 1e-13 * size:
            break
    return c + h * N, N


def _coarse_knots(bnd):
    """Cubic D_v space: simple knots at the corners and ``breaks.DV_SPANS`` - 1 points
    per side (n > 1), or 8 uniform (round hole); all C2 breaks of the boundary space,
    so the cubic space and its products nest in it.

    Not at the blend ends: there D_v would follow the smoothstep corners (the
    direction of ``B_o - O`` turns like h), and rings near the pole would get
    nearly singular parameterizations.
    """
    if bnd.hole.n == 1:
        brk = np.arange(8) / 8
    else:
        lo, hi = bnd.breaks[:-1], bnd.breaks[1:]
        f = breaks.dv_fractions()
        brk = (lo[:, None] + (hi - lo)[:, None] * f[None]).ravel()
        brk.sort()                                       # a fresh array: np.sort in place
        brk = _thin(brk, DV_MIN_GAP / (bnd.hole.n * f.size))
    return space.periodic_knots(brk, np.ones(brk.size, int), 3)


def _thin(brk, gap):
    """Sorted periodic breaks on [0, 1) with none closer than ``gap`` to the previous kept one.

    A very short side would otherwise put spans of a thousandth of the period
    beside spans of a fifth: the least-squares cubic D_v then overshoots and
    turns backwards, and the cap folds.
    """
    keep = [brk[0]]
    for b in brk[1:]:
        if b - keep[-1] >= gap and 1.0 + keep[0] - b >= gap:
            keep.append(b)
    return np.array(keep)


def data_breaks(bnd):
    """Breaks (u, mult) of the boundary space (:mod:`breaks`), for all sides."""
    return breaks.merge(*breaks.all_breaks(bnd))


def _dv_products(k3, ab3, X, Y, cu):
    """alpha^2, alpha beta, beta^2 and D_v = alpha X + beta Y of the cubic (alpha, beta).

    Returns (values at u -> (k, 6), derivatives 0..2 at the corners cu (r, 3, 6)),
    the ``extra`` of :func:`fit_boundary`.
    """
    def columns(f):                 # f (3, k, 2): derivatives 0..2 of alpha, beta
        (a, b), (a1, b1), (a2, b2) = f[0].T, f[1].T, f[2].T
        out = np.empty((a.size, 3, 6))                       # (k, 3, 6)
        out[:, 0, 0], out[:, 0, 1], out[:, 0, 2] = a * a, a * b, b * b
        out[:, 1, 0], out[:, 1, 1], out[:, 1, 2] = 2 * a * a1, a1 * b + a * b1, 2 * b * b1
        out[:, 2, 0] = 2 * (a1 * a1 + a * a2)
        out[:, 2, 1] = a2 * b + 2 * a1 * b1 + a * b2
        out[:, 2, 2] = 2 * (b1 * b1 + b * b2)
        for d, (x, y) in enumerate(((a, b), (a1, b1), (a2, b2))):
            out[:, d, 3:] = x[:, None] * X + y[:, None] * Y     # np.outer's products
        return out

    def values(u):
        a, b = space.values(k3, 3, ab3, u).T
        out = np.empty((a.size, 6))
        out[:, 0], out[:, 1], out[:, 2] = a * a, a * b, b * b
        out[:, 3:] = a[:, None] * X + b[:, None] * Y
        return out

    if not cu.size:
        return values, np.zeros((0, 3, 6))
    f = np.array([space.values(k3, 3, ab3, cu, nu) for nu in range(3)])
    return values, columns(f)


def _tolerances(bnd, scale):
    """Relative fit tolerances: ``FIT_TOL``, or ``JET_FRACTION`` of the jets' own fit error.

    Fitting the boundary data much closer than the neighbours' jets were
    fitted (``Side.fit_error``, model units) only reproduces the jets' noise.
    """
    err = np.maximum.reduce(np.array([s.fit_error for s in bnd.hole.sides], float),
                            axis=0)                                 # C, D, E
    if not err.any():
        return np.array(FIT_TOL)
    n, jets = bnd.hole.n, bnd.jets
    sets = 3 if jets.has_e else 2
    sj = bnd.sample_jets
    if sj is not None:          # linspace(0, 1, 9) is every 4th of the 33 samples a side
        vals = np.array([sj[0][0], sj[1][0], sj[2]][:sets])         # (sets, 3, 33 n)
        vals = vals.reshape(sets, 3, n, 33)[..., ::4].transpose(0, 2, 1, 3)
    else:
        kk = np.repeat(np.arange(sets * n), 9)
        vals = jets.set.columns(kk, np.tile(np.linspace(0, 1, 9), sets * n))[0].T  # (k, 3)
    mag = np.full(3, np.inf)        # C, D, E over the sides (np.inf for a missing E)
    mag[:sets] = np.minimum.reduce(np.maximum.reduce(np.abs(vals).reshape(sets, n, -1),
                                                     axis=2), axis=1)
    rel = JET_FRACTION * err / np.maximum(mag, 1e-300) * np.array([mag[0] / scale[0], 1, 1])
    return np.maximum(np.array(FIT_TOL), rel)


def _corner_fixed(knots, cu, ders):
    """Poles fixed at the corners, from value, first and second u-derivative there.

    Parameters
    ----------
    knots : the degree-6 space (corners of multiplicity 4)
    cu : ndarray (r,), corner parameters
    ders : ndarray (r, 3, d), derivatives 0, 1, 2 of every column at the corners

    Returns
    -------
    idx (r * 3,), values (r * 3, d) : the 3 poles of each corner solve the 3x3
    system of value and derivatives (for ``(V, 0, 0)`` all three are V).
    """
    # basis derivatives 0..2 at the corners (NURBS Book A2.3; C2 there: either side's span)
    cols, loc = space.basis_at(knots, 6, cu, 2)                    # (r, 7), (r, 3, 7)
    # the poles whose basis functions do not vanish there (space.corner_poles)
    a0 = np.abs(loc[:, 0])
    q = int(np.maximum.reduce(np.add.reduce(a0 > 1e-13, axis=1)))
    order = (-a0).argsort(axis=1, kind="stable")[:, :q]
    r = np.arange(order.shape[0])[:, None]                         # take_along_axis
    idx = cols[r, order]
    loc = loc[r[:, :, None], np.arange(3)[None, :, None], order[:, None, :]]
    return idx.ravel(), solve(loc, ders).reshape(-1, ders.shape[2])   # np.linalg.solve's gesv


def fit_params(knots):
    """Fit points of the degree-6 boundary space: Gauss points per span, shape (k,).

    A span gets ``FIT_EXTRA`` more points than the multiplicity of its left
    break, within ``[FIT_MIN, FIT_POINTS]`` (:func:`space.span_table`).
    """
    left, width, mult = space.span_table(knots, 6)
    return space.gauss_points(left, width,
                              np.minimum(np.maximum(mult + FIT_EXTRA, FIT_MIN), FIT_POINTS))


def _pass_data(bnd, t, new, kept, extra):
    """Right-hand sides of a fit pass, (k, 9 + e): B_o, B_v, B_vv (and the extra columns).

    Only the points ``t[new]`` (the pieces refined since the last pass) are
    evaluated; the others are the rows ``kept`` of the last pass, in order (a
    piece that keeps its spans keeps its sample points).
    """
    ne = 0 if extra is None else extra[1].shape[2]
    out = np.empty((t.size, 9 + ne))
    if kept is None:          # the first pass: every point, slices (no boolean-mask copies)
        out[:, :9] = bnd.rows(t)
        if ne:
            out[:, 9:] = extra[0](t)
        return out
    tn = t[new]
    out[new, :9] = bnd.rows(tn)
    if ne:
        out[new, 9:] = extra[0](tn)
    out[~new] = kept
    return out


def _first_pieces(bnd, u, spans0):
    """First spans of every piece, the error ratio that refines it after the first pass,
    and the per-piece tolerances.

    ``spans0`` spans per 1/15 of u (a round hole's pieces are smooth: 1/16 of
    that; too many u-spans cost time and accuracy at the pole), raised to the
    spans B_o needs by its a priori error (:func:`predict.spans_needed`, n > 1).
    A piece is refined above ``RETRY`` x its tolerance (n > 1) or above it
    (n = 1).  Tolerances (:func:`_tolerances`, relative, depending on the hole
    size only):
    ``CORNER_TOL`` x on the pieces at a blended corner, and B_o's there not
    under ``GAP_FLOOR`` x the gap between the two sides' jets at the corner
    (the corner pole takes one side's point: no span removes that error).

    Returns
    -------
    pieces (r,) int, thresh (r,), tolp (3, r) relative tolerances of B_o, B_v, B_vv
    """
    n = bnd.hole.n
    length = np.empty(u.size)
    length[:-1], length[-1:] = u[1:] - u[:-1], 1.0 - u[-1:]
    # (ceil of a value a rounding above an integer would add a span at some scales only)
    pieces = np.maximum(1, np.ceil(spans0 * PIECE_U * length * (1 if n > 1 else 1 / 16)
                                   - 1e-6)).astype(int)
    tol = _tolerances(bnd, [bnd.size, 1.0, 1.0]) * (1.0 if n > 1 else ROUND_RELAX)
    tolp = np.empty((tol.size, u.size))
    tolp[:] = tol[:, None]                                     # np.repeat along the pieces
    if n == 1:
        return pieces, np.ones(u.size), tolp
    # corner j at u = cu[j] is corner (n - j) % n; pieces starting / ending there
    j = np.arange(n)
    corner = (n - j) % n
    start = u.round(12).searchsorted(bnd.breaks[:-1].round(12))
    end = (start - 1) % u.size
    blended = np.array([bnd.corners[c]["blended"] for c in corner])
    at_corner = np.zeros(u.size, bool)
    at_corner[start[blended]] = at_corner[end[blended]] = True
    tolp[:, at_corner] *= CORNER_TOL
    floor = np.zeros(u.size)
    gap = GAP_FLOOR * bnd.corner_gap[corner] / bnd.size
    np.maximum.at(floor, start, gap)
    np.maximum.at(floor, end, gap)
    tolp[0] = np.maximum(tolp[0], floor)
    need = np.minimum(predict.spans_needed(bnd, u, bnd.size * tolp[0] * PREDICT_TARGET, pieces,
                                           const=PREDICT_CONST, samples=PREDICT_SAMPLES), MAX_SPANS)
    return np.maximum(pieces, need), np.full(u.size, RETRY), tolp


def _jump_pieces(bnd, u, piece_ratio, tolp, scale):
    """Pieces (r,) bool whose error is a jump of the data or that jump's ringing.

    At a jet knot of a fitted side where B_v or B_vv jump
    (:func:`breaks.jump_breaks`), a fit that is at most C0 there errs by about
    half the jump ``J`` (one-sided values ``JUMP_DT`` apart) on both pieces at
    the break, whatever their spans; the least-squares error decays away from
    it, piece by piece (saddle hole: 77.8, 8.1, 1.8 x the tolerance on the
    pieces 0, 1, 2 away; a synthetic kink, :mod:`tests`: 0.1-0.45 a piece).
    Such a piece calls for no refinement pass (:func:`fit_boundary`): a piece
    at the break where ``J / 2`` exceeds its tolerance and its error ratio is
    at most ``JUMP_SLACK`` x that of ``J / 2``, and, outwards from those, every
    next piece whose error ratio is at most ``RING`` x its marked neighbour's
    (its error adds nothing that refining it could remove to the largest error
    next to it, the jump's).  (Refined, the pieces at the break keep their
    error: saddle 256 -> 343, 223 -> 337, 608 -> 666; their neighbours refined
    alone too: 8.1 -> 6.9, 7.0 -> 6.0, 2.3 -> 2.9.)

    Parameters
    ----------
    bnd : join.Boundary
    u : ndarray (r,), sorted breaks in [0, 1) (piece i is ``[u_i, u_(i+1))``)
    piece_ratio : ndarray (r,), the pieces' error ratios after the first pass
    tolp : ndarray (3, r), relative tolerances; scale : (3,), the ratio's scales

    Returns
    -------
    ndarray (r,) bool
    """
    frozen = np.zeros(u.size, bool)
    ju, jk, jt = breaks.jump_breaks(bnd)
    if not ju.size:
        return frozen
    r = ju.size
    try:
        d = bnd.data_cm(np.concatenate([jk, jk]), np.concatenate([jt - JUMP_DT, jt + JUMP_DT]))
    except FillError:          # a mu <= 0 right at a knot: leave the refinement to the passes
        return frozen
    J = np.abs(d[:, r:] - d[:, :r]).reshape(3, 3, r).max(axis=1) / np.asarray(scale)[:, None]
    i, ok = _break_index(u, ju)
    for at in (i[ok], (i[ok] - 1) % u.size):       # the pieces starting and ending there
        jr = (0.5 * J[:, ok] / tolp[:, at]).max(axis=0)
        hit = (jr > 1) & (piece_ratio[at] <= JUMP_SLACK * jr)
        frozen[at[hit]] = True
    return _ringing(frozen, piece_ratio)


def _break_index(u, ju):
    """Index (j,) of the break ``u`` (r,) at every ``ju`` (j,), and whether there is one."""
    i = np.minimum(u.searchsorted(ju - breaks.MERGE_TOL), u.size - 1)
    i = np.where(np.abs(ju - 1.0) <= breaks.MERGE_TOL, 0, i)
    return i, np.abs(u[i] - np.where(ju > 1 - breaks.MERGE_TOL, 0.0, ju)) <= breaks.MERGE_TOL


def _ringing(frozen, piece_ratio):
    """``frozen`` (r,) bool grown outwards, piece by piece, while the error ratio
    (r,) falls by ``RING`` a piece (:func:`_jump_pieces`); a new array.

    A piece joins from a frozen neighbour i when its ratio is at most ``RING`` x
    ratio[i]; a piece reached going right has its left neighbour frozen (and the
    other way round), so the closure is the seeds and what each reaches by a run
    of such steps to the right or to the left (cyclically): two prefix-maximum
    scans (:func:`_reach`) instead of a loop over the growth steps.
    """
    out = frozen.copy()
    if not frozen.any():
        return out
    for pr, fr, back in ((piece_ratio, frozen, False), (piece_ratio[::-1], frozen[::-1], True)):
        nxt = np.concatenate((pr[1:], pr[:1]))                   # np.roll(pr, -1)
        reach = _reach(fr, nxt <= RING * pr)                      # step i -> i + 1 allowed
        out |= reach[::-1] if back else reach
    return out


def _reach(seed, step):
    """Pieces (r,) bool reached from a ``seed`` (r,) bool by runs of allowed steps
    ``step[i]``: i -> i + 1 (cyclic), the seeds included.

    On the period laid out twice, piece p is reached when the last seed at or
    before p comes after the last blocked step before p (prefix maxima).
    """
    r = seed.size
    # rows: the seeds and the blocked steps, each laid out twice; one where, one scan
    mark = np.empty((2, 2 * r), bool)
    mark[0, :r] = mark[0, r:] = seed
    mark[1, :r] = mark[1, r:] = ~step
    last = np.maximum.accumulate(np.where(mark, np.arange(2 * r), -1), axis=1)
    return last[0, r:] > last[1, r - 1:-1]     # last seed, last blocked step


def _pass_needless(bnd, u, bad, piece_ratio, tolp, scale):
    """True when the error of every ``bad`` piece (r,) is a jump's or its ringing
    (:func:`_jump_pieces`).  Checked first with every candidate break taken for a
    jump (a superset of the pieces, no data evaluated): most holes stop there."""
    ju = breaks.jump_breaks(bnd)[0]
    if not ju.size:
        return False
    i, ok = _break_index(u, ju)
    cand = np.zeros(u.size, bool)
    cand[i[ok]] = cand[(i[ok] - 1) % u.size] = True
    if (bad & ~_ringing(cand, piece_ratio)).any():
        return False
    return not (bad & ~_jump_pieces(bnd, u, piece_ratio, tolp, scale)).any()


def fit_boundary(bnd, spans0=8, extra=None, brk=None):
    """B_o, B_v, B_vv as degree-6 periodic poles on data-placed breaks, adaptively refined.

    The breaks come from :mod:`breaks` (corners, blend ends, jet knots, coarse
    breaks); each piece between two breaks starts with ``spans0`` uniform
    spans (raised a priori to what B_o needs, :func:`_first_pieces`) and is
    refined where the residual at the fit points (:func:`fit_params`, Gauss
    points per span for about one new pole per span) exceeds the tolerance,
    up to ``MAX_SPANS`` per piece; errors that are a jump of the data at a
    jet knot (or its ringing) alone call for no pass (:func:`_jump_pieces`).
    At a corner B_o is the corner point and
    its first two u-derivatives vanish: the 3 poles there are fixed
    (:func:`space.corner_poles`) and the sides' poles decouple
    (:func:`space.banded_fit_fixed`); a round hole (no corner) solves the
    cyclic-banded normal equations (:func:`space.cyclic_lsq`).

    Parameters
    ----------
    bnd : join.Boundary
    spans0 : int
        Initial spans per 1/15 of u (``PIECE_U``), before refinement.
    extra : (callable, ndarray (r, 3, e)), optional
        Functions of the space to represent too, in the same solve: values
        at u (k, e) and their derivatives 0..2 at the corners.
    brk : (u, mult), optional
        The breaks (default :func:`data_breaks`).

    Returns
    -------
    knots, poles (3, m, 3), spans per side (n,), errors (3,) relative, extra poles (m, e);
    ``bnd.fit_passes`` and ``bnd.fit_trace`` (per pass: spans and error ratio per piece)
    are set.
    """
    n = bnd.hole.n
    u, mult = data_breaks(bnd) if brk is None else brk
    cu = bnd.breaks[:-1] if n > 1 else np.zeros(0)
    ne = 0 if extra is None else extra[1].shape[2]
    if n > 1:
        ders = np.zeros((cu.size, 3, 9 + ne))
        ders[:, 0, :9] = bnd.at_corners().transpose(1, 0, 2).reshape(cu.size, 9)
        if ne:
            ders[:, :, 9:] = extra[1]
    pieces, thresh, tolp = _first_pieces(bnd, u, spans0)
    last, done = np.full(u.size, np.inf), np.zeros(u.size, bool)
    bnd.fit_passes, bnd.fit_trace = 0, []
    rhs, fresh = None, np.ones(u.size, bool)
    while True:
        bnd.fit_passes += 1
        knots = breaks.knots_from_pieces(u, mult, pieces)
        t = fit_params(knots)
        piece = np.minimum(np.maximum(u.searchsorted(t, side="right") - 1, 0), u.size - 1)
        rhs = _pass_data(bnd, t, fresh[piece], rhs, extra)
        vals = rhs[:, :9].reshape(-1, 3, 3).transpose(1, 0, 2)
        fixed = _corner_fixed(knots, cu, ders) if n > 1 else (None, None)
        fitter = space.BandedFit(knots, 6, t, fixed[0]) if n > 1 else None
        if fitter is not None and fitter.ok:       # B_o, B_v, B_vv and the extra: one solve
            poles, got = fitter.solve(rhs, fixed[1])
        elif n == 1:            # no fixed pole: the cyclic-banded normal equations (LAPACK)
            B, cols = space.design_rows(knots, 6, t)
            poles = space.cyclic_lsq(B, cols, rhs, space.n_ctrl(knots, 6))
            got = space.spline_values(B, cols, poles)
        else:
            fitter = None
            A = space.collocation(knots, 6, t)[0]
            poles = space.fit_fixed(knots, 6, t, rhs, *fixed, A=A)
            got = A @ poles
        # ndarray.max as the ufunc's reduce (the same numbers, fewer Python calls)
        mx = np.maximum.reduce
        scale = [bnd.size, mx(np.abs(vals[1]), axis=None),
                 max(mx(np.abs(vals[2]), axis=None), 1e-300)]
        # the largest of 3 coordinates / fields by chained maxima (nurbs.lean.max_last: the same numbers)
        err = (lean.max_last(np.abs(got[:, :9] - rhs[:, :9]).reshape(-1, 3, 3))
               / np.array(scale)).T                             # (3, k)
        # t and the pieces are sorted: the largest error ratio of every piece by reduceat
        ratio = np.maximum.reduceat(lean.max_first(err / tolp.take(piece, axis=1)),
                                    piece.searchsorted(np.arange(u.size)))
        bnd.fit_trace.append((pieces.copy(), ratio))
        # a piece whose error stopped falling has hit the noise of the jets
        done |= ratio > STALL * last
        # only a piece well over the tolerance pays a pass (n = 1: over it, first pass)
        bad = (ratio > (thresh if bnd.fit_passes == 1 else RETRY)) & ~done & (pieces < MAX_SPANS)
        # no pass for pieces whose error is a jump of the data or its ringing alone; a
        # pass paid for other pieces refines them too (their ringing then narrows)
        if not bad.any() or (bnd.fit_passes == 1
                             and _pass_needless(bnd, u, bad, ratio, tolp, scale)):
            break
        rhs, fresh = rhs[~bad[piece]], bad
        # error ~ h^RATE: predict the spans that meet the tolerance (at least 1.5 x)
        last = np.where(bad, ratio, np.inf)
        grow = np.maximum(1.5, SAFETY * ratio[bad] ** (1 / RATE))
        pieces[bad] = np.minimum(np.ceil(pieces[bad] * grow), MAX_SPANS).astype(int)
    # the last pass's design rows, grouped by span, for the second ring's fit
    # (pole_ring.g2_first_ring: the same knots, the fit's Gauss points)
    if fitter is not None and fitter.valid is None:
        bnd.fit_design = (fitter.B, fitter.cols)
    elif n == 1:
        bnd.fit_design = space._grouped_rows(B, cols)
    else:
        bnd.fit_design = None
    if ne:      # the extra functions lie in the space: their fit is exact to rounding
        e = np.abs(got[:, 9:] - rhs[:, 9:]).max()
        if e > 1e-9 * max(np.abs(rhs[:, 9:]).max(), space.TINY):
            raise FillError(f"internal: D_v products do not lie in the boundary spline"
                            f" space (error {e:.1e})")
    side = np.minimum(np.maximum(bnd.breaks.searchsorted(u, side="right") - 1, 0), n - 1)
    per_side = np.bincount(side, weights=pieces, minlength=n)[::-1].astype(int)
    return (knots, poles[:, :9].reshape(-1, 3, 3).transpose(1, 0, 2), per_side,
            err.max(axis=1), poles[:, 9:])


def fill(hole, continuity=2, pole=None, normal=None, curvatures=None, radial_degree=6,
         curvature_fit="circle", corner_blend=0.1, spans=6, pole_quartic=True,
         implicit_quadric=True, follow_quadric=True):
    """Fill a hole with one polar cap, G2 (or G1) to every neighbour and G2 at the pole.

    Parameters
    ----------
    hole : Hole
    continuity : 1 or 2
    pole, normal : array_like (3,), optional
        Pole position and normal (default: quadric fit :func:`estimate_pole`).
    curvatures : (L, M, R), optional
        Second fundamental form at the pole in the frame ``frame(normal)``.
    radial_degree : int >= 5
        With 6 or more (default 6) the normal part of ``S_vvv`` at the pole
        is set to 0 (:func:`hermite.pole_third`), so the curvature on a ring
        of radius v differs from the pole's by O(v^2), not O(v).
    curvature_fit : "circle" (default: §7 with the circle through O and B_o
        instead of the parabola, exact on a sphere), "paper" (§7 parabolas) or
        "quadric" (Hessian of :func:`estimate_pole`)
    corner_blend : float
        Fraction of each side blended at a corner where the neighbours disagree.
    spans : int
        Initial boundary-fit spans per 1/15 of u (:func:`fit_boundary`),
        refined per piece between two data breaks until ``FIT_TOL`` holds.
    pole_quartic : bool
        With radial degree >= 6, correct the tangential part of ``S_vvv`` at
        the pole so that the cap's fourth-order term there is a quartic form
        (:mod:`quartic`): the curvature on a ring of radius v then varies
        like v^3, not like v^2 with a constant that grows where D_v follows
        the corners.
        Not on a cap that follows a height field (``follow_quadric``): there
        :func:`pole_height.match_pole` gives rows 3 and 4 the field's cubic and
        quartic terms, a form by construction, which replaces the correction
        (tests/engine/test_polar_pole_matched.py).
    implicit_quadric : bool
        Where the boundary lies on one implicit quadric (a hole cut from a
        sphere, ellipsoid, cylinder ...), take the pole, normal and, unless
        ``curvatures`` are given, L, M, R from it (:mod:`quadric`); the
        pole and normal arguments still win.
    follow_quadric : bool
        With such a quadric (and no pole, normal or curvatures given), raise
        the radial degree to 8 and move the one free row so that the cap
        follows the quadric (:func:`quadric.follow`).

    Returns
    -------
    ([Surface], dict)
    """
    t0 = time.perf_counter()
    if continuity not in (1, 2):
        raise FillError(f"continuity must be 1 or 2, got {continuity!r}")
    space.forget()                      # no rows kept from an earlier fill
    jets = HoleJets(hole)
    multi = hole.n > 1                  # (Hole.n is a property: read once)
    # n > 1: one evaluation of the jets at the samples: points and normals, the pole
    # fit's second-order data, the corners' end jets, the fit tolerances' magnitudes
    # (a round hole needs its points and normals only)
    sampled = _SampledJets(jets, hole) if multi else None
    smp = sampled.samples if multi else _samples(hole, jets=jets)
    # n > 1: the samples are HoleJets.size()'s points (33 a side, ends included)
    if not multi:
        size = jets.size()
    else:       # np.linalg.norm of the box diagonal: sqrt(d . d), without its dispatch
        box = np.maximum.reduce(smp[0], axis=0) - np.minimum.reduce(smp[0], axis=0)
        size = float(np.sqrt(box.dot(box)))
    # the first estimate only where it is used (a quadric's pole, no model, or its L, M, R)
    est = _once(lambda: estimate_pole(hole, smp, size))
    # second-order boundary data only when no quadric fits (pole_height's fallback)
    quad = quadric.fit_pole(*smp, lambda: est()[:2], None, size,
                            second=lambda: pole_height.second_order(sampled, *sampled.kt)) \
        if implicit_quadric and multi else None
    O, N = (quad[0], quad[1]) if quad is not None else est()[:2]
    if pole is not None:
        O = np.asarray(pole, float)
    if normal is not None:
        N = np.asarray(normal, float) / np.linalg.norm(normal)
    X, Y, N = frame(N)
    bnd = Boundary(hole, O, continuity, corner_blend, jets, size,
                   *((smp[0], sampled.cm) if multi else (None, None)))
    # D_v: eq. (10) as a least-squares cubic periodic fit on the coarse breaks
    brk = data_breaks(bnd)
    k3 = _coarse_knots(bnd)
    tt = space.sample_params(k3, 3, 12)
    chord = bnd.points(tt) - O
    dv3 = space.lsq_dense(k3, 3, tt, arc_scale(chord, N[None]))
    xy = np.empty((3, 2))
    xy[:, 0], xy[:, 1] = X, Y
    ab3 = dv3 @ xy                                    # poles of alpha, beta (cubic)
    ab3 = star.star_poles(ab3)[0]                     # D_v turns one way: no fold at the pole
    if curvatures is not None:
        L, M, R = (float(c) for c in curvatures)
    elif quad is not None and pole is None and normal is None:
        L, M, R = quad[2]
    elif curvature_fit == "quadric" or continuity == 1:
        L, M, R = est()[2]
    else:                                # §7 on (alpha, beta) of the samples
        a_s, b_s = space.values(k3, 3, ab3, tt).T
        # "paper": parabola through O, B_o[i] (eq. 3); else the circle through O
        # tangent to the plane
        den = chord - np.outer(chord @ N, N) if curvature_fit == "paper" else chord
        (L, M, R), _ = fit_lmr(a_s, b_s, 2 * (chord @ N) * (a_s ** 2 + b_s ** 2)
                               / np.sum(den ** 2, axis=1))
    # alpha^2, alpha beta, beta^2 (degree 6, C2 at the cubic breaks) and D_v lie in
    # the boundary space: represented exactly in the boundary fit's own solve
    extra = _dv_products(k3, ab3, X, Y, bnd.breaks[:-1] if multi else np.zeros(0))
    knots, (bo, bv, bvv), sp, fit_err, cpw = fit_boundary(bnd, spans, extra, brk)
    aa, ab, bb, dv = cpw[:, 0], cpw[:, 1], cpw[:, 2], cpw[:, 3:]
    # homogeneous rows (m, 4) of the pole's and the boundary's O, D_v, D_vv / B_o, B_v, B_vv
    hom = np.zeros((2, 3, dv.shape[0], 4))
    hom[0, 0, :, :3], hom[1, 0, :, :3], hom[:, 0, :, 3] = O, bo, 1.0
    hom[0, 1, :, :3] = dv - (dv @ N)[:, None] * N      # D_v in the pole's tangent plane
    hom[0, 2, :, :3] = (L * aa + 2 * M * ab + R * bb)[:, None] * N
    hom[1, 1, :, :3], hom[1, 2, :, :3] = bv, bvv
    start, end = tuple(hom[0]), tuple(hom[1])
    third = hermite.pole_third(start, end, N) if radial_degree >= 6 else None
    quartic_res = None
    form = np.array([[L, M], [M, R]], float)
    # the cap follows its quadric or height field (degree 8, quadric.follow)
    follows = quad is not None and follow_quadric and pole is None and normal is None \
        and curvatures is None and radial_degree == 6
    # a height field's follow gives rows 3 and 4 the field's cubic and quartic terms at the
    # pole (pole_height.match_pole: forms by construction), which replaces what the quartic
    # correction would fit
    matched = follows and isinstance(quad[4], pole_height.HeightField)
    if third is not None and pole_quartic and not matched:
        rows, quartic_res = quartic.smooth_pole_quartic(
            hermite.bezier_rows(start, end, 6, third), knots, X, Y, N,
            form, bnd.breaks[:-1] if multi else ())
        rows = hermite.elevate_v(rows, radial_degree)
    else:
        rows = hermite.bezier_rows(start, end, radial_degree, third)
    follow = None
    if follows and rows.shape[1] == 7:
        rows, *follow = quadric.follow(rows, quad[4], knots)      # holds the corners (degree 8)
        radial_degree = rows.shape[1] - 1
    elif multi and rows.shape[1] == 7:
        # a degree-6 cap whose row 3 tilts out of a corner's tangent plane is raised to 8 and
        # held there (hermite.hold_corner_slopes: the corner ridge; cylinders_setback)
        rows = hermite.hold_corner_slopes(rows, knots, elevate=True)[0]
        radial_degree = rows.shape[1] - 1
    # rings 1, 2: on the plane, eq. 8 kept; the pole's form is L, M, R by construction (rows 0-2
    # carry it; the quartic correction and the follow change rows 3 and up only)
    rows = pole_ring.g2_first_ring(rows, N, knots, 6, pole_form=(form, X, Y),
                                  groups=bnd.fit_design)[0]
    surf = Surface.from_homogeneous(6, radial_degree, knots, hermite.bezier_knots(radial_degree),
                                    rows, rational=False, periodic_u=True)
    k1, k2 = eigvalsh(form)[::-1]       # np.linalg.eigvalsh's syevd
    report = {"method": "polar", "degrees": (6, radial_degree),
              "control_points": tuple(int(x) for x in surf.shape), "pole": O, "normal": N,
              "L": L, "M": M, "R": R, "principal_curvatures": (float(k1), float(k2)),
              "fit_residuals": {"B_o": float(fit_err[0]), "B_v": float(fit_err[1]),
                                "B_vv": float(fit_err[2])},
              "pole_quartic_residual": quartic_res,
              "quadric_residual": None if quad is None else quad[3],
              "pole_model": None if quad is None else
              ("height" if isinstance(quad[4], pole_height.HeightField) else "quadric"),
              "quadric_distance": follow,
              "spans_per_side": [int(s) for s in sp], "fit_passes": bnd.fit_passes,
              "corners": bnd.corners,
              "corner_mismatch_max": max([c["curvature_mismatch_rel"] for c in bnd.corners],
                                         default=0.0),
              "min_weight": float(np.minimum.reduce(surf.weights, axis=None)),
              "seconds": time.perf_counter() - t0}
    return [surf], report
