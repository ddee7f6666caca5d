"""Fourth-order term of a polar cap at its pole: make it a quartic form (smooth graph).

Seen as a graph ``z = F(q)`` over the pole's tangent plane (``q`` in the
frame X, Y), a cap that is G2 at the pole with a zero normal third
derivative (:func:`hermite.pole_third`) has ``F = q^T H q / 2 + F4(q) + ...``
where, along the radial curve of column u,

    F4(q1) = z4 / 24 - q1^T H q3 / 6 - q2^T H q2 / 8

(q1, q2, q3 the tangential parts of ``S_v, S_vv, S_vvv`` at v = 0, z4 the
normal part of ``S_vvvv``; from ``z(v) = F(q(v))`` expanded to order v^4).
The graph is C4 at the pole only if ``F4(q1(u))`` is a quartic form in
``q1``; where it is not, the curvature on a ring of radius v varies like
``v^2 F4''(theta)`` -- large where the radial directions bunch (near the
hole's corners, where D_v follows the boundary closely).  The tangential part
of ``S_vvv`` is free (it changes neither the G2 data at the pole nor z4), so
it is corrected by a least-squares fit in the u-space, jointly with the
quartic form it should match (5 coefficients), and held at the hole's corners
so that row 3 never runs backwards there (the cap would fold next to the
corner, :func:`_corner_rows`).
"""
import numpy as np

from . import space

#: Gauss points per u-span of the fit.
POINTS = 4
#: Largest correction of S_vvv, relative to max |S_vvv| (:func:`smooth_pole_quartic`).
LIMIT = 1.5
#: Tikhonov weight of the correction (relative to the largest normal-matrix diagonal).
REGULAR = 1e-10
#: Slowest u-speed of row 3 at a hole corner, as a fraction of row 2's
#: (:func:`_corner_rows`; the uncorrected quintic Hermite gives 0.6 at every corner).
CORNER_SPEED = 0.25
#: Weight of a corner's no-fold row against the largest collocation entry: enough to
#: meet CORNER_SPEED on the bench and robustness holes (bumpy 0.46, crc 0.25); 1e3
#: rippled the bumpy cap across a 1e-4 span (fold 10 deg instead of 4).
CORNER_WEIGHT = 10.0
#: Roughness weight of lambda (:func:`space.faired_lsq`, dimensionless): damps the
#: poles of tiny spans between close breaks, which the few fit points there leave
#: free.  1e-10 .. 1e-8 give the same bench figures (conic pole spread 1e-8 / 2.7e-8).
FAIR = 1e-10
#: Tikhonov weight of the quartic form's move from its own fit (:func:`_joint_fit`),
#: relative to |F^T F|.
FORM_REGULAR = 1e-6
#: Most solves of the no-fold active set (:func:`_hold_corners`).
HOLD_PASSES = 4


def _derivatives(rows):
    """Cartesian v-derivatives 1..4 at v = 0 of degree-6 radial Bezier rows (m, 7, 4)."""
    R = rows[:, :5, :3]
    d1 = 6 * (R[:, 1] - R[:, 0])
    d2 = 30 * (R[:, 2] - 2 * R[:, 1] + R[:, 0])
    d3 = 120 * (R[:, 3] - 3 * R[:, 2] + 3 * R[:, 1] - R[:, 0])
    d4 = 360 * (R[:, 4] - 4 * R[:, 3] + 6 * R[:, 2] - 4 * R[:, 1] + R[:, 0])
    return d1, d2, d3, d4


def _pair_products(B, cols, a, g):
    """``a[k] . g[cols[k, j]]``, shape (k, p + 1), for design rows ``B, cols`` (k, p + 1),
    a (k, 2) and pole vectors g (m, 2): one batched product per span when the
    points come in runs sharing their columns (:func:`space.sample_params`)."""
    grp = space._grouped_rows(B, cols)
    if grp is None:
        return np.einsum("kd,kjd->kj", a, g[cols])
    Bs, cs = grp
    return np.matmul(a.reshape(Bs.shape[0], Bs.shape[1], -1),
                     g[cs].transpose(0, 2, 1)).reshape(B.shape)


def _form_basis(q1):
    """Quartic monomials ``a^4, a^3 b, a^2 b^2, a b^3, b^4`` of q1 = (a, b), shape (k, 5)."""
    a, b = q1[:, 0], q1[:, 1]
    a2, b2 = a * a, b * b
    return np.stack([a2 * a2, a2 * a * b, a2 * b2, a * b2 * b, b2 * b2], axis=1)


def _broken(cr, cc, need, lam, limit):
    """Rows (r,) whose ``cr . lambda`` falls below ``limit`` and that lambda can move."""
    have = np.einsum("rj,rj->r", cr, lam[cc])
    reach = np.abs(cr).max(axis=1)      # H q1 = 0: the correction cannot move this row
    return (have < limit - 1e-9 * np.abs(need)) & (reach > 1e-9 * max(reach.max(), 1e-300))


def _hold_corners(rows, knots, corners, t, gT, sol, fit):
    """Re-solve :func:`_joint_fit` with no-fold rows (:func:`_corner_rows`) where needed.

    An active set: a corner gets a row where the correction breaks its target
    ``j3 >= CORNER_SPEED j2``; so does any fit point where the correction
    turns row 3 backwards (``j3 < 0``, same j3 with the boundary's B_v), held
    to the same target.  Where ``H q1 ~ 0`` (a cone's ruling: the round hole
    in a cone, one side and no corner, next to u = 0) lambda moves F4 only
    by ``|H q1|^2 lambda / 6``, the fit drives it to 600 x its median and
    ``dS_vvv = lambda H q1`` turned row 3 back (fold 180 deg); the rows hold
    it there and lower the residual (0.048 -> 0.042).  Up to ``HOLD_PASSES``
    solves, each adding the rows then broken.

    Parameters
    ----------
    rows : ndarray (m, 7, 4), the uncorrected rows
    knots : the u-knots; corners : (r,) u of the corners; t : (k,) fit points
    gT : ndarray (m, 3), the correction's directions ``T H q1``
    sol : (lambda (m,), fitted (k,), c (5,)) of the fit without rows
    fit : (Mv, cols, rhs, form, m), the arguments of :func:`_joint_fit`

    Returns
    -------
    (lambda, fitted, c), re-solved or ``sol`` itself
    """
    Mv, cols, rhs, form, m = fit
    empty = (np.zeros((0, 7)), np.zeros((0, 7), int), np.zeros(0), np.zeros(0))
    probe = [_corner_rows(rows, knots, np.asarray(corners, float), gT) if len(corners)
             else empty, _corner_rows(rows, knots, t, gT, space.basis_rows(knots, 6, t, 1))]
    held = [np.zeros(len(p[2]), bool) for p in probe]
    for _ in range(HOLD_PASSES):
        new = False
        for k, (cr, cc, need, j2) in enumerate(probe):
            if need.size:       # corners: their target; fit points: row 3 runs back
                bad = _broken(cr, cc, need, sol[0], need if k == 0 else need - CORNER_SPEED * j2)
                new |= bool((bad & ~held[k]).any())
                held[k] |= bad
        if not new:
            break
        cr, cc, need = (np.concatenate([p[i][h] for p, h in zip(probe, held)]) for i in range(3))
        # weighted rows, CORNER_WEIGHT x the largest collocation entry (heavier
        # rows condition the banded normal equations so badly that the poles of
        # tiny spans far from the corner pick up rounding ripples)
        w = CORNER_WEIGHT * np.abs(Mv).max() / np.abs(cr).max(axis=1)
        ex = np.zeros((len(w), rhs.shape[1]))
        ex[:, 0] = need * w
        sol = _joint_fit(Mv, cols, rhs, form, m, knots, (cr * w[:, None], cc, ex))
    return sol


def _corner_rows(rows, knots, corners, gT, basis_rows=None):
    """No-fold rows at the hole's corners: ``j3(u_c) = c . lambda`` and the target.

    Next to a corner the boundary rows 4-6 stall (their u-derivatives vanish
    to second order, DESIGN.md "Corners of a polar cap"), so near v = 1 the
    Jacobian ``(S_u x S_v) . nu`` is ``20 (1 - v)^3 j3 + O((1 - v)^2 (u - u_c)^2)``
    with ``j3 = (R_3'(u_c) x B_v(u_c)) . nu``: the cap folds in a wedge at the
    corner wherever ``j3 < 0`` (the wedge |u - u_c| ~ sqrt((1 - v) |j3|)).
    With ``nu`` the unit normal of ``R_2'(u_c) x B_v(u_c)`` (row 2 runs forward:
    the pole's D_v and D_vv do not stall), a fair radial family has R_3'
    oriented like R_2', between R_2' and R_4' = 0: ``j2 / 2`` for a linear
    interpolation of the rows' u-derivatives across the stalled boundary
    rows, ``0.6 j2`` for the uncorrected quintic Hermite (every bench corner),
    ``j2 = |R_2' x B_v|``.  The target is ``j3 >= CORNER_SPEED j2``: the
    correction may slow row 3 down, not turn it back.  The correction
    ``dR_3 = lambda_i (T g_i) / 120`` makes ``j3`` linear in lambda:
    ``j3 = j3_0 + sum_i B_i'(u_c) lambda_i ((T g_i) x B_v) . nu / 120``.

    Returns
    -------
    c (r, 7), cols (r, 7), need (r,) = CORNER_SPEED j2 - j3_0 (the change of j3
    that meets the target) and j2 (r,), all for the r corners with ``j2 > 0``.
    """
    cols, ders = basis_rows or space.basis_at(knots, 6, np.asarray(corners, float), 1)
    d1 = ders[:, 1]                                                # (r, 7)
    R = rows[:, :, :3]
    r2 = np.einsum("rj,rjd->rd", d1, R[cols, 2])
    r3 = np.einsum("rj,rjd->rd", d1, R[cols, 3])
    bv = np.einsum("rj,rjd->rd", ders[:, 0], 6 * (R[cols, 6] - R[cols, 5]))
    n2 = np.cross(r2, bv)
    j2 = np.linalg.norm(n2, axis=1)
    ok = j2 > 1e-12 * np.maximum(np.linalg.norm(r2, axis=1) * np.linalg.norm(bv, axis=1),
                                 1e-300)
    nu = n2[ok] / j2[ok, None]
    j3 = np.einsum("rd,rd->r", np.cross(r3[ok], bv[ok]), nu)
    dirs = np.einsum("rjd,rd->rj", np.cross(gT[cols[ok]], bv[ok, None, :]), nu)
    return d1[ok] * dirs / 120, cols[ok], CORNER_SPEED * j2[ok] - j3, j2[ok]


def smooth_pole_quartic(rows, knots, X, Y, N, H, corners=()):
    """Correct the tangential part of the pole's S_vvv so that F4 is a quartic form.

    Parameters
    ----------
    rows : ndarray (m, 7, 4)
        Non-rational degree-6 radial Bezier rows (:func:`hermite.bezier_rows`
        with ``third``), poles of the degree-6 periodic u-space ``knots``.
    knots : ndarray, the unwrapped periodic u-knots (degree 6)
    X, Y, N : ndarray (3,), the pole frame
    H : ndarray (2, 2), ``[[L, M], [M, R]]``
    corners : array_like (r,), optional
        u of the hole's corners: where the correction would make row 3 run
        backwards there (the cap then folds next to the corner), it is held
        to the no-fold target of :func:`_corner_rows`.

    Returns
    -------
    rows (m, 7, 4) with row 3 corrected, and the relative non-form residual of F4
    (max over the fit points, before, after).

    Notes
    -----
    The correction ``dS_vvv = lambda(u) H q1`` (lambda a spline of the
    u-space) changes F4 by ``q1^T H H q1 lambda / 6`` only: nothing where
    ``H q1 = 0`` (the axis direction of a cylinder).  So the quartic form
    (5 coefficients c) and lambda are fitted jointly,
    ``min |M lambda + F c - f4|^2 + eps |lambda|^2``: with
    ``lambda(c) = (M^T M + eps)^{-1} M^T (f4 - F c)`` (cyclic-banded normal
    equations, :func:`space.cyclic_lsq`, one solve for the 6 right-hand
    sides f4 and F) the reduced problem in c is the 5 x 5 least squares
    ``F^T (F - M Lambda_F) c = F^T (f4 - M lambda_f)``.  Fitting the form
    first and lambda to the rest (as before) let lambda chase the residual
    where it cannot move it: on the conic hole row 3 then ran backwards by
    6x its own speed next to every corner (fold 180 deg) and the residual
    fell by 2 % only.  Corners where the correction still breaks the no-fold
    target, and fit points where it turns row 3 backwards, get one weighted
    row each (:func:`_corner_rows`, ``CORNER_WEIGHT``, :func:`_hold_corners`)
    and the solve is repeated.  A small roughness term on lambda (``FAIR``) keeps the
    poles of tiny spans (between two close breaks) from jumping.
    """
    m = rows.shape[0]
    T = np.stack([X, Y], axis=1)                            # (3, 2)
    d1, d2, d3, d4 = _derivatives(rows)
    g = (d1 @ T) @ H                                        # (m, 2): H q1 at each pole
    per_pole = np.column_stack([d1 @ T, d2 @ T, d3 @ T, d4 @ N])        # (m, 7)
    t = space.sample_params(knots, 6, POINTS)
    B, cols = space.design_rows(knots, 6, t)                # (k, 7) each
    vals = space.spline_values(B, cols, per_pole)
    q1, q2, q3, z4 = vals[:, 0:2], vals[:, 2:4], vals[:, 4:6], vals[:, 6]
    q1H = q1 @ H
    f4 = z4 / 24 - np.einsum("ij,ij->i", q1H, q3) / 6 - np.einsum("ij,jk,ik->i", q2, H, q2) / 8
    form = _form_basis(q1)
    scale = max(np.abs(f4).max(), 1e-300)
    res = f4 - form @ np.linalg.lstsq(form, f4, rcond=None)[0]
    # rows of the correction's collocation: M[k, cols[k, j]] = Mv[k, j] / 6
    Mv = B * _pair_products(B, cols, q1H, g) / 6
    rhs = np.column_stack([f4, form])
    lam, fitted, c = _joint_fit(Mv, cols, rhs, form, m, knots)
    gT = g @ T.T                                            # (m, 3): the correction's directions
    lam, fitted, c = _hold_corners(rows, knots, corners, t, gT, (lam, fitted, c),
                                   (Mv, cols, rhs, form, m))
    dT = lam[:, None] * gT
    # a correction far larger than S_vvv itself would bend the whole cap (the
    # boundary, not the pole, then rules the fourth-order term): cut it down
    big = np.abs(dT).max() / max(np.abs(d3).max(), 1e-300)
    f = min(1.0, LIMIT / big) if big > 0 else 1.0
    out = rows.copy()
    out[:, 3, :3] += f * dT / 120
    after = f4 - form @ c - f * fitted
    return out, (float(np.abs(res).max() / scale), float(np.abs(after).max() / scale))


def _joint_fit(Mv, cols, rhs, form, m, knots, extra=None):
    """lambda (m,), its fit M lambda at the fit points (k,) and the form c (5,) of the
    joint least squares of :func:`smooth_pole_quartic`, with a small roughness
    term (``FAIR``, :func:`space.faired_lsq`, weighed against the fit rows);
    ``extra`` constraint rows (rows, cols, right-hand side with column 0 only)
    take part in the solve but not in the form's reduced problem."""
    k = Mv.shape[0]
    lam_all = space.faired_lsq(Mv, cols, rhs, m, knots, 6, FAIR, REGULAR,      # (m, 6)
                               extra=extra)
    fit_all = np.einsum("kj,kjd->kd", Mv, lam_all[cols])                # (k, 6)
    R = rhs - fit_all
    # the reduced problem A c = b, regularized towards the form fitted alone (c0):
    # where lambda can absorb a form (a sphere: H q1 never 0) A is nearly singular
    # and c would be rounding noise; c0 is then kept, as by the sequential fit
    A, b = form.T @ R[:, 1:], form.T @ R[:, 0]
    c0 = np.linalg.lstsq(form, rhs[:k, 0], rcond=None)[0]      # k: all fit points
    reg = FORM_REGULAR * np.linalg.norm(form.T @ form, 2)
    c = c0 + np.linalg.lstsq(np.vstack([A, reg * np.eye(5)]),
                             np.concatenate([b - A @ c0, np.zeros(5)]), rcond=None)[0]
    return lam_all[:, 0] - lam_all[:, 1:] @ c, fit_all[:, 0] - fit_all[:, 1:] @ c, c
