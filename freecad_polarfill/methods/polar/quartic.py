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
it is corrected by a least-squares fit in the u-space until ``F4`` is the
best quartic form (5 coefficients, fitted too).
"""
import numpy as np

from . import space

#: Gauss points per u-span of the fit.
POINTS = 4
#: Largest correction of S_vvv, relative to max |S_vvv| (:func:`smooth_pole_quartic`).
LIMIT = 1.5
#: Tikhonov weight of the correction (relative to the largest normal-matrix diagonal).
REGULAR = 1e-10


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


def smooth_pole_quartic(rows, knots, X, Y, N, H):
    """Correct the tangential part of the pole's S_vvv so that F4 is a quartic form.

    Parameters
    ----------
    rows : ndarray (m, 7, 4)
        Non-rational degree-6 radial Bezier rows (:func:`hermite.bezier_rows`
        with ``third``), poles of the degree-6 periodic u-space ``knots``.
    knots : ndarray, the unwrapped periodic u-knots (degree 6)
    X, Y, N : ndarray (3,), the pole frame
    H : ndarray (2, 2), ``[[L, M], [M, R]]``

    Returns
    -------
    rows (m, 7, 4) with row 3 corrected, and the relative non-form residual of F4
    (max over the fit points, before, after).

    Notes
    -----
    The best quartic form is fitted first (5 coefficients, dense least
    squares); then ``dS_vvv = lambda(u) H q1`` (lambda a spline of the
    u-space) by the cyclic-banded normal equations of
    ``q1^T H dS_vvv / 6 = F4 - form``, assembled from the compiled
    collocation rows (:func:`space.cyclic_lsq`).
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
    a, b = q1[:, 0], q1[:, 1]
    a2, b2 = a * a, b * b
    form = np.stack([a2 * a2, a2 * a * b, a2 * b2, a * b2 * b, b2 * b2], axis=1)
    scale = max(np.abs(f4).max(), 1e-300)
    res = f4 - form @ np.linalg.lstsq(form, f4, rcond=None)[0]
    # rows of the correction's collocation: M[k, cols[k, j]] = Mv[k, j] / 6
    Mv = B * _pair_products(B, cols, q1H, g) / 6
    # Tikhonov, relative to the diagonal (poles the fit points do not see stay put)
    lam = space.cyclic_lsq(Mv, cols, res, m, REGULAR)
    dT = (lam[:, None] * g) @ T.T
    fitted = np.einsum("kj,kj->k", Mv, lam[cols])
    # a correction far larger than S_vvv itself would bend the whole cap (the
    # boundary, not the pole, then rules the fourth-order term): cut it down
    big = np.abs(dT).max() / max(np.abs(d3).max(), 1e-300)
    f = min(1.0, LIMIT / big) if big > 0 else 1.0
    out = rows.copy()
    out[:, 3, :3] += f * dT / 120
    after = res - f * fitted
    return out, (float(np.abs(res).max() / scale), float(np.abs(after).max() / scale))
