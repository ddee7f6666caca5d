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
import functools

import numpy as np

from ...errors import FillError
from ...nurbs.banded import solve_spd_banded
from ...nurbs.basis import bernstein
from ...nurbs.differential import cross
from ...nurbs.lean import solve
from ...nurbs.tolerances import CORNER_STALL_RTOL
from . import space

#: Half-width (u, as a fraction of the period) of the stretch of a corner's radial rows
#: that :func:`hold_corner_slopes` moves, at most ``CORNER_GAP_SHARE`` of the u-distance to
#: the next corner; the roughness order of the move (third differences of its poles).
CORNER_WINDOW, CORNER_GAP_SHARE, CORNER_ORDER = 0.05, 0.45, 3
#: Radial parameters on which the lower interior rows cancel the top row's slope change
#: (:func:`hold_corner_slopes`): up to 0.7 the cap keeps its S_u . n_c (0.8 left the
#: ellipsoid's ridge at v 0.9 at 3.0 deg, 0.7 at 2.4; 0.9 raised it at v 0.7).
CORNER_CANCEL_V = tuple(np.linspace(0.05, 0.7, 14))
#: Tikhonov weight of the lower rows' slopes in that cancellation (relative to the
#: weighted Bernstein columns, which are ~1 / |S_u| ~ 1 .. 100).
CORNER_CANCEL_REG = 1e-3
#: Smallest ``1 - (n_c . N)^2`` (corner normal n_c, pole normal N) for the lower rows'
#: cancellation: those rows move in the pole's tangent plane (along n_c's part there), so
#: as not to touch the normal part of the pole's S_vvvv (the quartic form, :mod:`quartic`:
#: moving row 4 along n_c raised the ellipsoid cap's pole spread at 1e-2 from 8.6e-5 to
#: 2.3e-3, falling like v^2); below it (a corner normal within ~18 deg of N) the
#: tangential move is capped at 1 / CORNER_TANGENT_MIN times the n_c slope, a partial
#: cancellation (bumpy hole, 1 - (n_c . N)^2 0.09 .. 0.25: ridge at v 0.7 2.2 deg, 3.1
#: with the top row alone, 0.8 on m8).
CORNER_TANGENT_MIN = 0.1
#: Angle (degrees) of a cap's top interior row out of a corner's tangent plane (at u_c)
#: above which :func:`hold_corner_slopes` holds the rows (raising degree-6 rows to 8 with
#: ``elevate=True``); below it at every corner the rows are returned unchanged (the ridge's
#: turn at v 0.99 is about twice this angle; the bench's spheres read <= 0.01 deg,
#: cylinders_setback 10 deg, the ellipsoid's followed row 5 3.5 deg).
CORNER_TILT_DEG = 0.25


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


def _corner_frames(rows, knots, q, uc, wl, wr):
    """Corner normals n_c (r, 3) and the rows' u-derivatives at the corners (r, q + 1, 3).

    n_c is the mean of the unit normals ``B_o' x B_v`` half the shorter adjacent
    span before and after each corner (B_o' vanishes at u_c itself); the cap is G1
    there, so the two agree up to the neighbours' own mismatch.  Every row's
    u-derivative at the 3 r parameters ``u_c -+ h, u_c`` comes from one compiled
    de Boor call (the boundary row's at ``u_c -+ h`` is B_o': each column is evaluated
    on its own, so the figures are those of separate calls)."""
    m, r = rows.shape[0], len(uc)
    lo, per = knots[6], knots[-7] - knots[6]
    h = 0.5 * np.minimum(wl, wr)
    t = np.empty(3 * r)
    t[:2 * r] = lo + np.mod(np.concatenate([uc - h, uc + h]) - lo, per)
    t[2 * r:] = uc
    der = space.values(knots, 6, rows[..., :3].reshape(m, -1), t, 1)     # (3 r, (q + 1) 3)
    bo = der[:2 * r, 3 * q:]                                               # (2 r, 3)
    bv = space.values(knots, 6, q * (rows[:, q, :3] - rows[:, q - 1, :3]), uc)
    n2 = _unit(cross(bo.reshape(2, -1, 3), bv[None]))      # a degenerate corner: NaN
    return _unit(n2[0] + n2[1]), der[2 * r:].reshape(r, q + 1, 3)


def _corner_slopes(nc, dr, q):
    """Changes s (r, q - 6) of ``R_i'(u_c) . n_c`` for the interior rows i = 4 .. q - 3.

    The top interior row dominates ``S_u(u_c, v)`` as v -> 1 (the boundary rows
    stall there), so its normal slope is removed: ``s_top = -R_top' . n_c``.  The
    lower interior rows cancel that change of ``S_u . n_c`` at the rings
    ``CORNER_CANCEL_V`` (weighted by 1 / |S_u| in the tangent plane there), so that
    the cap's normal on the radial line stays where the neighbours put it."""
    top = q - 3
    s = np.zeros((len(nc), top - 3))
    s[:, -1] = -np.add.reduce(dr[:, top] * nc, axis=1)
    if top <= 4:
        return s
    b = _cancel_bernstein(q)                                                 # (q + 1, nv)
    tan = dr - np.add.reduce(dr * nc[:, None, :], axis=2)[..., None] * nc[:, None, :]
    St = np.matmul(b.T, tan)                                                 # (r, nv, 3)
    w2 = 1.0 / np.add.reduce(St * St, axis=2)                                # (r, nv): 1 / |S_u|^2
    lo = b[4:top]                                                            # (nl, nv)
    # the weighted least squares |w (b_low^T s_low + b_top s_top)|^2 + reg^2 |s_low|^2 of
    # every corner at once, by its (nl, nl) normal equations
    G = np.matmul(lo[None] * w2[:, None, :], lo.T[None])                     # (r, nl, nl)
    G += CORNER_CANCEL_REG ** 2 * np.eye(top - 4)
    y = -np.matmul(lo[None] * w2[:, None, :], b[top][None, :, None])[..., 0] * s[:, -1:]
    s[:, :-1] = solve(G, y[..., None])[..., 0]
    return s


@functools.lru_cache(maxsize=4)
def _cancel_bernstein(q):
    """Bernstein basis of degree q at ``CORNER_CANCEL_V``, (q + 1, nv), cached, read-only."""
    b = bernstein(q, np.asarray(CORNER_CANCEL_V))
    b.flags.writeable = False
    return b


def _corner_profiles(d, cols, ders, reach):
    """The corners' u-profiles: poles J (n,), weights a (n,) and the corner of each (n,),
    corner after corner, each corner's poles by distance.

    A corner's profile is the smoothest u-spline ``f = sum a_j B_j`` with ``f(u_c) = 0``,
    ``f'(u_c) = 1`` and no poles beyond ``reach`` of u_c (Greville); the poles that support
    u_c always take part.  It minimises ``|D a|^2``, D the ``CORNER_ORDER``-th differences
    of the poles padded with zeros (so ``D^T D`` is the banded Toeplitz matrix of
    ``(1 - z)^k (1 - 1/z)^k``), subject to ``C a = (0, 1)`` (C: the basis values and
    slopes at u_c): ``a = Y (C Y)^{-1} (0, 1)`` with ``Y = (D^T D)^{-1} C^T`` (a banded
    Cholesky solve, two right-hand sides).

    ``d`` (r, m): the poles' signed Greville distances from each u_c across the seam;
    ``cols`` (r, 7), ``ders`` (r, 2, 7): the poles and basis values and slopes at each
    u_c; ``reach`` (r,).  One banded Cholesky solve (LAPACK dpbsv) per corner (the
    corners' blocks set one after another in one band, couplings zeroed, solve to other
    figures in the last bits: OpenBLAS's banded kernels group the sums by position), the
    (2, 2) systems ``C Y`` of all corners in one batched gesv."""
    r, k = d.shape[0], CORNER_ORDER
    dc = np.take_along_axis(d, cols, axis=1)                      # (r, 7)
    reach = np.maximum(reach, np.maximum.reduce(np.abs(dc), axis=1))
    own, js = np.nonzero(np.abs(d) <= reach[:, None])             # corner-major
    dj = d[own, js]
    order = np.lexsort((dj, own))                                 # each corner's by distance
    own, js, dj = own.take(order), js.take(order), dj.take(order)
    size = np.bincount(own, minlength=r)
    start = np.zeros(r + 1, int)
    np.cumsum(size, out=start[1:])
    n = start[-1]
    C = np.zeros((n, 2))                                          # C^T of every corner
    Y, G = [], np.empty((r, 2, 2))
    for c in range(r):
        b = slice(start[c], start[c + 1])
        C[b][dj[b].searchsorted(dc[c])] = ders[c].T               # distinct poles: no sums
        Y.append(solve_spd_banded(_toeplitz_band(k, size[c]), C[b])[0])     # (n_c, 2): dpbsv
        G[c] = C[b].T @ Y[c]
    x = solve(G, np.broadcast_to(np.array([[0.0], [1.0]]), (r, 2, 1)).copy())[..., 0]
    a = np.empty(n)
    for c in range(r):
        a[start[c]:start[c + 1]] = Y[c] @ x[c]
    return js, a, own


def _toeplitz_band(k, n):
    """Upper banded form (k + 1, n) of ``D^T D`` (D the k-th differences, zero padding):
    ``(-1)^i C(2k, k - i)`` on diagonal i (a new array, from the cached column)."""
    ab = np.empty((k + 1, n))
    ab[:] = _band_column(k)
    return ab


@functools.lru_cache(maxsize=4)
def _band_column(k):
    """The diagonals' values (k + 1, 1) of :func:`_toeplitz_band`, cached, read-only."""
    from math import comb
    col = np.array([[(-1) ** (k - j) * comb(2 * k, j)] for j in range(k + 1)], float)
    col.flags.writeable = False
    return col


def hold_corner_slopes(rows, knots, elevate=False):
    """Radial rows whose interior rows run in each hole corner's tangent plane there.

    At a hole corner u_c the boundary rows stall (``R_i'(u_c) = 0`` for the last
    three rows), so on the rings next to v = 1 ``S_u(u_c, v)`` is carried by the
    top interior row alone (``b_{q-3}(v) R_{q-3}'`` outweighs the rows below it
    by ``v / (1 - v)``) while a few 1e-3 of u away the boundary rows take over.
    Where ``R_{q-3}'(u_c)`` leaves the corner's tangent plane (normal n_c) the
    normal swings out and back across a 1e-3-wide ridge (the quadric follow's
    row 5 on the ellipsoid hole: 11.6 deg at v 0.99 over 7e-4 units, net
    0.013).  Each corner's interior rows are moved along n_c by a smooth
    u-profile (:func:`_corner_profiles`: zero at u_c, unit slope, no poles beyond
    ``CORNER_WINDOW``) times the slope changes of :func:`_corner_slopes`: the
    top row's normal slope at u_c becomes 0, the rows from 4 up cancel that
    change on the rings up to ``CORNER_CANCEL_V`` (moving in the pole's tangent
    plane, ``CORNER_TANGENT_MIN``).  Rows 0-3 (the pole's G2 data
    and S_vvv) and the last three (the boundary's G0-G2 data) are not touched.

    Parameters
    ----------
    rows : ndarray (m, q + 1, 4), non-rational radial Bezier rows, q >= 8
        (below, the rows are returned unchanged unless ``elevate``: one interior
        row, the pole's S_vvv, cannot hold the slope)
    knots : ndarray, the unwrapped periodic degree-6 u-knots
    elevate : bool
        Rows of degree < 8 are raised to degree 8 (:func:`elevate_v`) and held.
        At any degree, rows whose top interior row leaves no corner's tangent plane
        by more than ``CORNER_TILT_DEG`` are returned unchanged (no ridge to hold:
        the box corner's follow rows, the spheres' degree-6 rows).

    Returns
    -------
    rows (a new array where a corner is found, else ``rows`` itself) and the
    corners' u (r,)
    """
    return held_rows(rows, knots, elevate)[:2]


def held_rows(rows, knots, elevate=False):
    """:func:`hold_corner_slopes` and the poles it moved: ``(rows, uc (r,), moved (n,))``
    (``moved``: the u-pole indices whose interior rows changed, empty where none did;
    :func:`quadric.follow` evaluates the move at the samples those poles support)."""
    q = rows.shape[1] - 1
    none = np.zeros(0, int)
    brk = space.sorted_unique(knots[6:-6])[:-1]
    if (q < 8 and not elevate) or q < 6 or brk.size < 2:
        return rows, brk[:0], none
    sp = space.values(knots, 6, rows[:, q, :3], brk, 1)
    sp = np.sqrt(np.add.reduce(sp * sp, axis=1))
    at = np.flatnonzero(sp < CORNER_STALL_RTOL * sp.max())
    if not at.size:
        return rows, brk[:0], none
    uc, per = brk[at], knots[-7] - knots[6]
    full = space.sorted_unique(knots)
    i = full.searchsorted(uc)
    wl, wr = uc - full[i - 1], full[i + 1] - uc
    gap = np.diff(np.concatenate([uc, uc[:1] + per]))            # to the next corner
    gap = np.minimum(gap, gap.take(np.arange(-1, gap.size - 1))) if uc.size > 1 else np.full(1, per)
    nc, dr = _corner_frames(rows, knots, q, uc, wl, wr)
    top = dr[:, q - 3]
    tilt = _ratio(np.abs(np.add.reduce(top * nc, axis=1)),
                  np.sqrt(np.add.reduce(top * top, axis=1)))
    if not (tilt > np.sin(np.radians(CORNER_TILT_DEG))).any():        # NaN: no frame
        return rows, uc[:0], none             # no ridge to hold (box corner, spheres)
    if q < 8:
        rows, q = elevate_v(rows, 8), 8
        nc, dr = _corner_frames(rows, knots, q, uc, wl, wr)
    ok = np.isfinite(nc).all(axis=1)          # B_o' parallel to B_v: no frame, no hold
    if not ok.all():
        uc, nc, dr, gap = uc[ok], nc[ok], dr[ok], gap[ok]
        if not uc.size:
            return rows, uc, none
    out, moved = _moved(rows, knots, q, uc, nc, dr, gap)
    return out, uc, moved


def _moved(rows, knots, q, uc, nc, dr, gap):
    """The held rows (m, q + 1, 4) and the moved poles (n,) of :func:`held_rows`
    (corners uc (r,), their frames nc (r, 3) and rows' slopes dr (r, q + 1, 3), the
    u-distance to the nearer neighbouring corner gap (r,))."""
    per = knots[-7] - knots[6]
    s = _corner_slopes(nc, dr, q)                                 # (r, q - 6)
    # directions (r, q - 6, 3): n_c for the top row, for the rows below n_c's part in the
    # pole's tangent plane scaled to a unit n_c-component (N: the first ring's plane)
    from .pole_ring import ring_normal       # (pole_ring -> construct -> hermite: not at the top)
    N = ring_normal(rows)
    cn = nc @ N
    e2 = 1.0 - cn * cn
    low = (nc - cn[:, None] * N) / np.maximum(e2, CORNER_TANGENT_MIN)[:, None]
    dirs = np.empty((uc.size, s.shape[1], 3))
    dirs[:] = low[:, None, :]
    dirs[:, -1] = nc
    m = rows.shape[0]
    gre = np.convolve(knots[1:m + 6], _SIXTHS, mode="valid")            # (m,) Greville
    cols, ders = space.basis_at(knots, 6, uc, 1)
    d = np.mod(gre[None, :] - uc[:, None] + per / 2, per) - per / 2          # (r, m)
    js, a, own = _corner_profiles(d, cols, ders, np.minimum(CORNER_WINDOW * per,
                                                            CORNER_GAP_SHARE * gap))
    move = a[:, None, None] * (s[:, :, None] * dirs).take(own, axis=0)     # (n, q - 6, 3)
    out = rows.copy()
    count = np.bincount(js, minlength=m)
    if count.max() <= 1:
        out[js, 4:q - 2, :3] += move
    else:                              # windows that meet: corner after corner, in order
        np.add.at(out, (js, slice(4, q - 2), slice(0, 3)), move)
    return out, count.nonzero()[0]


_SIXTHS = np.full(6, 1 / 6)
_SIXTHS.flags.writeable = False


def _ratio(a, b):
    """``a / b`` (NaN or inf where b = 0, without numpy's warning)."""
    if b.all():
        return a / b
    with np.errstate(invalid="ignore", divide="ignore"):
        return a / b


def _unit(v):
    """Rows of v (..., 3) over their lengths (NaN where a row is 0, without a warning)."""
    return _ratio(v, np.sqrt(np.add.reduce(v * v, axis=-1))[..., None])
