"""Hole filling with one G2 polar cap (Shi 2013 §7 with SYSP11, DESIGN.md).

Steps: estimate the pole O and normal N; join the sides' jets into periodic
B_o, B_v, B_vv (:mod:`join`) and fit them in a periodic degree-6 space with
exact corner values (adaptive per side until the fit tolerances hold);
D_v = least-squares cubic periodic fit of eq. (10) (projection of B_o - O
into the pole's tangent plane); alpha, beta its coordinates; L, M, R by the
least-squares parabola fit of §7 (or given); D_vv by eq. (5) with exact
products; radial Hermite of degree >= 5 (:mod:`hermite`).
"""
import time

import numpy as np

from ...errors import FillError
from ...nurbs.product import product
from ...nurbs.surface import Surface
from . import hermite, space
from .conditions import fit_lmr
from .construct import frame
from .join import Boundary, arc_scale

#: Relative fit tolerances of B_o (x hole size), B_v (x max |B_v|), B_vv (x max |B_vv|).
FIT_TOL = (1e-10, 1e-9, 1e-7)
#: Maximum number of fine spans per side.
MAX_SPANS = 128


def _samples(hole, m=33):
    t = np.linspace(0, 1, m)
    pts = np.concatenate([s.C(t) for s in hole.sides])
    nrm = np.concatenate([s.normal(t) for s in hole.sides])
    return pts, nrm


def estimate_pole(hole):
    """Pole O, normal N and (L, M, R) in the frame ``frame(N)``.

    N and (L, M, R) come from a quadric fit, O from the circle-arc condition below.

    Fits ``z = h0 + g.x + x^T H x / 2`` (local frame at the boundary centroid,
    z along the mean neighbour normal) to the boundary points and, through
    the slopes, to the neighbours' normals, by linear least squares.
    """
    pts, nrm = _samples(hole)
    N0 = nrm.sum(axis=0)
    if np.linalg.norm(N0) < 1e-9 * len(nrm):
        raise FillError("the neighbours' normals cancel out; give the pole normal")
    X0, Y0, N0 = frame(N0)
    c = pts.mean(axis=0)
    q = (pts - c) @ np.c_[X0, Y0, N0]
    x, y, z = q.T
    nz = nrm @ N0
    if np.any(nz <= 0.05):
        raise FillError("a neighbour's normal is (nearly) perpendicular to the mean"
                        " normal of the hole; give the pole position and normal")
    sx, sy = -(nrm @ X0) / nz, -(nrm @ Y0) / nz
    one, zero = np.ones_like(x), np.zeros_like(x)
    size = hole.size()
    A = np.vstack([np.c_[one, x, y, x * x / 2, x * y, y * y / 2] / size,
                   np.c_[zero, one, zero, x, y, zero],
                   np.c_[zero, zero, one, zero, x, y]])
    b = np.r_[z / size, sx, sy]
    h0, g1, g2, a, bb, cc = np.linalg.lstsq(A, b, rcond=None)[0]
    N = N0 - g1 * X0 - g2 * Y0
    N /= np.linalg.norm(N)
    # height of O on the line c + h N: a circle arc from O (tangent to the pole
    # plane) to C_i (tangent to the neighbour) makes equal angles with both
    # tangents: (C_i - O) . (N + n_i) = 0, linear least squares in h
    ai = (pts - c) @ N + np.sum((pts - c) * nrm, axis=1)
    bi = 1 + nrm @ N
    O = c + (ai @ bi) / (bi @ bi) * N
    X, Y, _ = frame(N, X0)
    Q = np.array([[X @ X0, X @ Y0], [Y @ X0, Y @ Y0]])
    H = Q @ np.array([[a, bb], [bb, cc]]) @ Q.T / np.sqrt(1 + g1 * g1 + g2 * g2)
    return O, N, (float(H[0, 0]), float(H[0, 1]), float(H[1, 1]))


def _grading(k, grade):
    """k fine breaks in [0, 1) of one side, Chebyshev-graded towards the corners if grade.

    The cap's u-parameterization is singular to second order at a corner
    (smoothstep), so fit errors there are amplified in the G2 figure by
    ~1/s^4; graded spans (first span ~ 2.5 / k^2) keep them small.
    """
    i = np.arange(k)
    if not grade:
        return i / k
    loc = 0.5 - 0.5 * np.cos(np.pi * i / k)
    loc[i * 2 == k] = 0.5
    return loc


def _space(bnd, spans, coarse, grade=None):
    """Final degree-6 knots: corners and coarse breaks multiplicity 4, fine ones 1."""
    grade = False if grade is None else grade
    brk, mult = [], []
    for j in range(len(spans)):
        a, b = bnd.breaks[j], bnd.breaks[j + 1]
        loc = _grading(spans[j], grade)
        brk.append(a + (b - a) * loc)
        frac = np.mod(loc * coarse + 0.5, 1.0) - 0.5
        mult.append(np.where(np.abs(frac) < 1e-9, 4, 1))
    return space.periodic_knots(np.concatenate(brk), np.concatenate(mult), 6)


def fit_boundary(bnd, spans0, coarse):
    """B_o, B_v, B_vv as degree-6 periodic poles, adaptively refined.

    Returns
    -------
    knots, poles (3, m, 3), spans per interval, errors (3,) relative
    """
    n = len(bnd.breaks) - 1
    spans = np.full(n, spans0)
    cons_u = bnd.breaks[:-1] if n > 1 else np.zeros(0)
    while True:
        knots = _space(bnd, spans, coarse)
        t = space.sample_params(knots, 6, 9)
        vals = bnd(t)
        cons = []
        if cons_u.size:
            cv = bnd(cons_u)
            for i, uc in enumerate(cons_u):
                cons += [(uc, 0, cv[:, i].ravel()), (uc, 1, np.zeros(9)),
                         (uc, 2, np.zeros(9))]
        flat = np.concatenate(vals, axis=1)                      # (k, 9)
        poles = space.fit(knots, 6, t, flat, cons)
        tc = space.sample_params(knots, 6, 11)
        chk = bnd(tc)
        got = space.collocation(knots, 6, tc)[0] @ poles
        scale = [bnd.size, np.abs(chk[1]).max(), max(np.abs(chk[2]).max(), 1e-300)]
        err = np.array([np.abs(got[:, 3 * i:3 * i + 3] - chk[i]).max(axis=1) / scale[i]
                        for i in range(3)])                      # (3, k)
        bad_pt = np.any(err > np.array(FIT_TOL)[:, None], axis=0)
        j = np.clip(np.searchsorted(bnd.breaks, tc, side="right") - 1, 0, n - 1)
        bad = np.unique(j[bad_pt])
        if bad.size == 0 or spans[bad].max() >= MAX_SPANS:
            return knots, poles.reshape(-1, 3, 3).transpose(1, 0, 2), spans, err.max(axis=1)
        spans[bad] *= 2


def fill(hole, continuity=2, pole=None, normal=None, curvatures=None, radial_degree=6,
         curvature_fit="circle", corner_blend=0.1, spans=8):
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
        Initial fine spans per side (refined until ``FIT_TOL`` holds).

    Returns
    -------
    ([Surface], dict)
    """
    t0 = time.perf_counter()
    if continuity not in (1, 2):
        raise FillError(f"continuity must be 1 or 2, got {continuity!r}")
    O, N, lmr_q = estimate_pole(hole)
    if pole is not None:
        O = np.asarray(pole, float)
    if normal is not None:
        N = np.asarray(normal, float) / np.linalg.norm(normal)
    X, Y, N = frame(N)
    bnd = Boundary(hole, O, continuity, corner_blend)
    coarse = 2 if hole.n > 1 else 8
    knots, (bo, bv, bvv), sp, fit_err = fit_boundary(
        bnd, max(spans, coarse) if hole.n > 1 else 8 * spans, coarse)
    # D_v: eq. (10) as a least-squares cubic periodic fit on the coarse breaks
    ck = _space(bnd, np.full(hole.n, coarse), coarse)
    cbrk = np.unique(np.mod(ck[6:-6], 1.0))
    k3 = space.periodic_knots(cbrk, np.ones(cbrk.size, int), 3)
    tt = space.sample_params(k3, 3, 12)
    chord = bnd(tt)[0] - O
    dv3 = space.fit(k3, 3, tt, arc_scale(chord, np.tile(N, (len(tt), 1))))
    alpha = space.curve(k3, 3, dv3 @ X)
    beta = space.curve(k3, 3, dv3 @ Y)
    a_s, b_s = alpha(tt)[:, 0], beta(tt)[:, 0]
    if curvatures is not None:
        L, M, R = (float(c) for c in curvatures)
    elif curvature_fit == "quadric" or continuity == 1:
        L, M, R = lmr_q
    elif curvature_fit == "paper":       # §7: parabola through O, B_o[i] (eq. 3)
        (L, M, R), _ = fit_lmr(a_s, b_s, 2 * (chord @ N) * (a_s ** 2 + b_s ** 2)
                               / np.sum((chord - np.outer(chord @ N, N)) ** 2, axis=1))
    else:                                # circle through O tangent to the plane
        (L, M, R), _ = fit_lmr(a_s, b_s, 2 * (chord @ N) * (a_s ** 2 + b_s ** 2)
                               / np.sum(chord ** 2, axis=1))
    prods = [product(alpha, alpha), product(alpha, beta), product(beta, beta)]
    aa, ab, bb = (space.represent(p, knots, 6)[:, 0] for p in prods)
    dv = space.represent(space.curve(k3, 3, dv3), knots, 6)[:, :3]
    dvv = np.outer(L * aa + 2 * M * ab + R * bb, N)
    m = dv.shape[0]
    one, zero = np.ones((m, 1)), np.zeros((m, 1))
    h = lambda p, w: np.c_[p, w]  # noqa: E731
    start = (h(np.tile(O, (m, 1)), one), h(dv, zero), h(dvv, zero))
    end = (h(bo, one), h(bv, zero), h(bvv, zero))
    third = hermite.pole_third(start, end, N) if radial_degree >= 6 else None
    rows = hermite.bezier_rows(start, end, radial_degree, third)
    surf = Surface.from_homogeneous(6, radial_degree, knots, hermite.bezier_knots(radial_degree),
                                    rows, rational=False, periodic_u=True)
    k1, k2 = np.linalg.eigvalsh([[L, M], [M, R]])[::-1]
    report = {"method": "polar", "degrees": (6, radial_degree),
              "control_points": tuple(int(x) for x in surf.shape), "pole": O, "normal": N,
              "L": L, "M": M, "R": R, "principal_curvatures": (float(k1), float(k2)),
              "fit_residuals": {"B_o": float(fit_err[0]), "B_v": float(fit_err[1]),
                                "B_vv": float(fit_err[2])},
              "spans_per_side": [int(s) for s in sp[::-1]],
              "corners": bnd.corners,
              "corner_mismatch_max": max([c["curvature_mismatch_rel"] for c in bnd.corners],
                                         default=0.0),
              "min_weight": float(surf.weights.min()),
              "seconds": time.perf_counter() - t0}
    return [surf], report
