"""Radial Hermite interpolation of a polar cap (Shi 2013 §5 last step, SYSP11).

Every column ``i`` of the cap is a Bezier curve in v of degree q whose first
three control points reproduce the pole data ``(P0, D_v, D_vv)`` at v = 0 and
whose last three reproduce the boundary data ``(B_o, B_v, B_vv)`` at v = 1
(NURBS Book eq. 2.8: ``S_v(0) = q (R_1 - R_0)``,
``S_vv(0) = q (q - 1) (R_2 - 2 R_1 + R_0)``, symmetric at v = 1).  All rows
are homogeneous u-curves on one common knot vector with a common weight
function ``w(u)`` (the k-th ring has the same weight as the pole ring, as in
the paper), so the weight is constant in v and the Cartesian derivatives are
the given ones even for rational data.
"""
import numpy as np

from ...errors import FillError


def _start_rows(h0, h1, h2, q):
    r0 = h0
    r1 = r0 + h1 / q
    r2 = 2 * r1 - r0 + h2 / (q * (q - 1))
    return [r0, r1, r2]


def _third_row(r, h3, q):
    """Fourth control point from the first three and ``S_vvv(0) = h3`` (NURBS Book eq. 2.8)."""
    return 3 * r[2] - 3 * r[1] + r[0] + h3 / (q * (q - 1) * (q - 2))


def start_third(rows):
    """Third v-derivative at v = 0 of radial Bezier rows, shape (m, d)."""
    q = rows.shape[1] - 1
    return q * (q - 1) * (q - 2) * (rows[:, 3] - 3 * rows[:, 2] + 3 * rows[:, 1] - rows[:, 0])


def pole_third(start, end, normal):
    """``S_vvv(0)`` of the quintic Hermite with its normal part removed, shape (m, 4).

    The normal part of ``S_vvv`` at the pole is the cubic term of the cap seen
    as a graph over the pole's tangent plane; any u-dependence of it that is
    not a cubic form makes the curvature on a ring of radius v vary by O(v)
    with the direction.  Zeroing it (and keeping the quintic's tangential
    part, which only enters the graph at order v^4) leaves the curvature on
    the ring K(pole) + O(v^2): the pole spread converges quadratically.
    """
    h3 = start_third(bezier_rows(start, end, 5))
    n = np.zeros(4)
    n[:3] = normal
    return h3 - (h3 @ n)[:, None] * n                  # np.outer's own product


def bezier_rows(start, end=None, q=5, third=None):
    """Rows of homogeneous control points of a radial Bezier of degree q.

    Parameters
    ----------
    start : tuple of 3 ndarray, each shape (m, 4)
        ``(w P0, w D_v, w D_vv)`` in homogeneous form (the last coordinate of
        the derivative rows is 0).
    end : tuple of 3 ndarray, shape (m, 4), optional
        ``(w B_o, w B_v, w B_vv)`` at v = 1.  Without it the cap is the cubic
        Bezier form of the quadratic ``P0 + v D_v + v^2 D_vv / 2`` (q = 3).
    q : int
        Radial degree (>= 5 with ``end``, >= 6 with ``third``).
    third : ndarray, shape (m, 4), optional
        ``w S_vvv`` at v = 0 (only with ``end``): one more pole row at the
        pole end, so the radial Bezier has degree 6 before elevation.

    Returns
    -------
    ndarray, shape (m, q + 1, 4)
    """
    if end is None:
        h0, h1, h2 = start
        rows = [h0, h0 + h1 / 3, h0 + 2 * h1 / 3 + h2 / 6, h0 + h1 + h2 / 2]
        return elevate_v(_stack_rows(rows), q)
    if q < 5:
        raise FillError(f"radial degree {q} < 5 cannot interpolate G2 data at both"
                        " ends; use radial_degree >= 5")
    k = 5 if third is None else 6
    if q < k:
        raise FillError(f"radial degree {q} < 6 cannot also take the third derivative"
                        " at the pole; use radial_degree >= 6")
    a = _start_rows(*start, k)
    if third is not None:
        a.append(_third_row(a, third, k))
    g0, g1, g2 = end
    b = _start_rows(g0, -g1, g2, k)[::-1]
    return elevate_v(_stack_rows(a + b), q)


def _stack_rows(rows):
    """``np.stack(rows, axis=1)`` (m, len(rows), d) of rows (m, d) each, filled in place."""
    out = np.empty((rows[0].shape[0], len(rows)) + rows[0].shape[1:])
    for i, r in enumerate(rows):
        out[:, i] = r
    return out


def elevate_v(rows, q):
    """Bezier degree elevation of every column up to degree q (Farin, eq. 6.3).

    Each step is ``R'_i = (i / n) R_(i-1) + (1 - i / n) R_i``, computed on the
    rows flattened to (m, (k + 1) d): one element-wise product over each column's
    k d interior entries (on the (m, k + 1, d) layout numpy's inner loop ran over the
    d = 4 coordinates only: 258 -> 150 us for 393 x 7 rows raised to 8), the same
    products and sums.

    Parameters
    ----------
    rows : ndarray, shape (m, k + 1, d)
    q : int >= k

    Returns
    -------
    ndarray, shape (m, q + 1, d) (``rows`` itself when k >= q)
    """
    m, n0 = rows.shape[:2]
    if n0 - 1 >= q:
        return rows
    d = rows[0, 0].size
    R = rows.reshape(m, n0 * d)
    for n in range(n0, q + 1):                 # n = current degree + 1
        i = (np.arange(1, n) / n).repeat(d)
        out = np.empty((m, (n + 1) * d))
        out[:, :d], out[:, n * d:] = R[:, :d], R[:, (n - 1) * d:]      # end rows are kept
        out[:, d:n * d] = i * R[:, :-d] + (1 - i) * R[:, d:]
        R = out
    return R.reshape((m, q + 1) + rows.shape[2:])


def bezier_knots(q):
    """Clamped Bezier knot vector on [0, 1], shape (2 q + 2,)."""
    return np.array([0.0] * (q + 1) + [1.0] * (q + 1))      # np.repeat([0, 1], q + 1)
