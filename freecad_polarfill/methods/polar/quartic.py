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

Where ``H q1 ~ 0`` (q1 along a ruling of the neighbour: a cone, an extruded
sheet) the fit drives lambda to ``6 r / |H q1|^2`` for a residual r the form
cannot take, and ``dS_vvv = lambda H q1`` becomes a narrow spike whose
u-derivative can turn ``S_u`` backwards in the middle of the cap (the
extrusion sheet: J -0.13 at v 0.26 - 0.48 next to 4e-4 u-spans).  So the
corrected cap's Jacobian is checked against the uncorrected one (exactly, it
is quadratic in lambda, :func:`_turn`) on a coarse (u, v) grid, and where it
falls low the correction is re-solved as a quadratic programme holding it
(:func:`_guard`, :func:`_programme`).
"""
import functools

import numpy as np

from ...nurbs.basis import bernstein
from . import space
from .construct import cross, einsum, lstsq, row_norms, svd_values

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
#: Most solves of the corners' no-fold active set (:func:`_hold_corners`).
HOLD_PASSES = 4
#: The coarse Jacobian check on every cap (:func:`smooth_pole_quartic`): Gauss points
#: per u-span (and every break), radial parameters (row 3 weighs most at v = 0.5,
#: b6_3 = 20 v^3 (1 - v)^3), and the corrected-over-uncorrected Jacobian above which
#: nothing more is done (lowest on the bench: bumpy 0.51, ellipsoid 0.75).
SCREEN_POINTS = 2
SCREEN_V = (0.15, 0.3, 0.45, 0.6, 0.75, 0.9)
SAFE = 0.5
#: The fine check where the coarse one is below SAFE (:func:`_guard`): Gauss points per
#: span (4 missed a turn between fit points on the extrusion sheet) and v.
CHECK_POINTS = 6
#: Gauss points per span of the guard's check over the whole period (:func:`_guard`),
#: evaluated CHUNK points at a time.
WHOLE_POINTS = 4
CHUNK = 256
#: Lower bound of ``1 - floor + s lin + s^2 quad`` on [0, 1] above which a grid point
#: cannot limit :func:`_largest_scale` (its roots are not computed).
SCALE_MARGIN = 1e-6
JACOBIAN_V = tuple(np.linspace(0.1, 0.95, 12))
#: Relative Jacobian under which :func:`_programme` holds a grid point (to CORNER_SPEED).
TURN = 0.1
#: Most linearisations of the Jacobian in :func:`_programme` (the extrusion sheet: 3)
#: and most rows held (its 47; a correction turning the cap at more points is scaled
#: down instead: the 12-gon in a random sheet, 409 points, residual 16x worse than
#: without it).
FOLD_ROUNDS = 10
PROGRAMME_ROWS = 200
#: Spans either side of a flagged one on the fine grid, and most regrowths of that
#: region (:func:`_guard`).
GUARD_SPANS = 3
GUARD_ROUNDS = 3


def _derivatives(rows):
    """Cartesian v-derivatives 1..4 at v = 0 of degree-6 radial Bezier rows (m, 7, 4),
    (m, 3) each (NURBS Book eq. 3.8: forward differences of the first five rows).

    The rows are copied row-major first ((5, m, 3)): the differences then run on
    contiguous (m, 3) arrays instead of views strided by the row length (the same
    operations: 75 -> 52 us on the ellipsoid hole's 393 poles)."""
    R = np.ascontiguousarray(rows[:, :5, :3].transpose(1, 0, 2))              # (5, m, 3)
    d1 = 6 * (R[1] - R[0])
    d2 = 30 * (R[2] - 2 * R[1] + R[0])
    d3 = 120 * (R[3] - 3 * R[2] + 3 * R[1] - R[0])
    d4 = 360 * (R[4] - 4 * R[3] + 6 * R[2] - 4 * R[1] + R[0])
    return d1, d2, d3, d4


def _pair_products(B, cols, a, g, grp=False):
    """``a[k] . g[cols[k, j]]``, shape (k, p + 1), for design rows ``B, cols`` (k, p + 1),
    a (k, 2) and pole vectors g (m, 2): one batched product per span when the
    points come in runs sharing their columns (:func:`space.sample_params`);
    ``grp``: their :func:`space._grouped_rows`, when the caller has it."""
    grp = space._grouped_rows(B, cols) if grp is False else grp
    if grp is None:
        return einsum("kd,kjd->kj", a, g.take(cols, axis=0))
    Bs, cs = grp
    return np.matmul(a.reshape(Bs.shape[0], Bs.shape[1], -1),
                     g.take(cs, axis=0).transpose(0, 2, 1)).reshape(B.shape)


def _form_basis(q1):
    """Quartic monomials ``a^4, a^3 b, a^2 b^2, a b^3, b^4`` of q1 = (a, b), shape (k, 5)."""
    a, b = q1[:, 0], q1[:, 1]
    a2, b2 = a * a, b * b
    out = np.empty((len(a), 5))
    out[:, 0], out[:, 1], out[:, 2] = a2 * a2, a2 * a * b, a2 * b2
    out[:, 3], out[:, 4] = a * b2 * b, b2 * b2
    return out


def _broken(cr, cc, need, lam, limit):
    """Rows (r,) whose ``cr . lambda`` falls below ``limit`` and that lambda can move."""
    have = einsum("rj,rj->r", cr, lam[cc])
    reach = np.abs(cr).max(axis=1)      # H q1 = 0: the correction cannot move this row
    return (have < limit - 1e-9 * np.abs(need)) & (reach > 1e-9 * max(reach.max(), 1e-300))


def _hold_corners(rows, knots, corners, gT, sol, fit):
    """Re-solve :func:`_joint_fit` with no-fold rows at the corners where needed.

    An active set: a corner gets a row (:func:`_corner_rows`) where the
    correction breaks its target ``j3 >= CORNER_SPEED j2``; up to
    ``HOLD_PASSES`` solves, each adding the rows then broken.

    Parameters
    ----------
    rows : ndarray (m, 7, 4), the uncorrected rows
    knots : the u-knots; corners : (r,) u of the corners
    gT : ndarray (m, 3), the correction's directions ``T H q1``
    sol : (lambda (m,), fitted (k,), c (5,)) of the fit without rows
    fit : (Mv, cols, rhs, form, m, c0, reg), the arguments of :func:`_joint_fit`

    Returns
    -------
    (lambda, fitted, c), re-solved or ``sol`` itself, and the weighted rows
    it was solved with (rows, cols, right-hand side), or None
    """
    if not len(corners):
        return sol, None
    Mv, cols, rhs, form, m = fit[:5]
    cr0, cc0, need0, _ = _corner_rows(rows, knots, np.asarray(corners, float), gT)
    held, extra = np.zeros(len(need0), bool), None
    for _ in range(HOLD_PASSES if need0.size else 0):
        bad = _broken(cr0, cc0, need0, sol[0], need0)
        if not (bad & ~held).any():
            break
        held |= bad
        cr, cc, need = cr0[held], cc0[held], need0[held]
        # weighted rows, CORNER_WEIGHT x the largest collocation entry (heavier
        # rows condition the banded normal equations so badly that the poles of
        # tiny spans far from the corner pick up rounding ripples)
        w = CORNER_WEIGHT * np.abs(Mv).max() / np.abs(cr).max(axis=1)
        ex = np.zeros((len(w), rhs.shape[1]))
        ex[:, 0] = need * w
        extra = (cr * w[:, None], cc, ex)
        sol = _joint_fit(*fit, knots, extra)
    return sol, extra


def _check_params(knots, per_span, spans=None):
    """u where the Jacobian is checked (k,) and their span indices (k,): every break,
    ``per_span`` Gauss points per span and, at a C0 break (multiplicity 6: S_u jumps),
    its left side 1e-9 of the span's width before it; ``spans`` (S,) bool selects spans."""
    brk, mult = space.sorted_unique(knots, return_counts=True)    # multiplicities across the seam
    inside = (brk >= knots[6]) & (brk <= knots[-7])
    brk, mult = brk[inside], mult[inside]
    w = brk[1:] - brk[:-1]
    g = np.concatenate([[0.0], space._gauss(per_span)])
    sel = np.arange(w.size) if spans is None else np.flatnonzero(spans)
    t = (brk[sel, None] + w[sel, None] * g[None, :]).ravel()
    c0 = sel[mult[sel + 1] >= 6]                              # spans ending at a C0 break
    return (np.concatenate([t, brk[c0 + 1] - 1e-9 * w[c0]]),
            np.concatenate([np.repeat(sel, g.size), c0]))


@functools.lru_cache(maxsize=8)
def _bernstein(v):
    """Bernstein bases at the tuple v (nv,): degree 6 (7, nv) and degree 5 (6, nv)
    (cached: the grids' v are module constants; read-only arrays)."""
    v = np.asarray(v, float)
    out = (bernstein(6, v), bernstein(5, v))
    for a in out:
        a.flags.writeable = False
    return out


@functools.lru_cache(maxsize=8)
def _radial_weights(v):
    """``[6 D b5 | b6]`` (7, 2 nv) at the tuple v: row i of the degree-6 Bezier rows
    times column r gives S_v (first nv columns: ``6 sum_i b5_i (R_(i+1) - R_i)``, D the
    (7, 6) difference operator) and S_u's poles (last nv: ``sum_i b6_i R_i'``), one
    product for both (:func:`_grid_poles`); cached, read-only."""
    b6, b5 = _bernstein(v)
    w = np.concatenate([6 * (np.vstack([np.zeros((1, b5.shape[1])), b5])
                             - np.vstack([b5, np.zeros((1, b5.shape[1]))])), b6], axis=1)
    w.flags.writeable = False
    return w


def _jacobian_grid(rows, knots, t, v, more=None):
    """The uncorrected radial family's S_u, S_v at u = t (k,) and v (nv,).

    ``S_u = sum_i b6_i(v) R_i'(u)`` and ``S_v = 6 sum_i b5_i(v) (R_{i+1} - R_i)(u)``
    (Bernstein b6, b5) are u-splines whose poles are those sums of the rows'
    poles: one compiled de Boor call for the values and one for the
    derivatives (:func:`space.values`), with the further u-splines ``more``
    (m, d) in the same calls.  The correction ``dR_3`` enters as
    ``S_u + b6_3 dR_3'`` and ``S_v + c5 dR_3``, ``c5 = 6 (b5_2 - b5_3)``
    (:func:`_turn`).

    Returns
    -------
    dict: t (k,), su, sv (k, 3, nv), b3 = b6_3 and c5 (nv,); and the value and
    u-derivative (k, d) of ``more``
    """
    return _grid_at(_grid_poles(rows, v, more), knots, t)


def _grid_poles(rows, v, more=None):
    """The u-poles of S_v and S_u at v (:func:`_jacobian_grid`), each with ``more``
    appended: (pv (m, 3 nv + d), pu (m, 3 nv + d), nv, b3, c5).

    One (m, 3, 7) x (7, 2 nv) product with :func:`_radial_weights` (was two products,
    a difference and two concatenations): the same sums to rounding (bit-identical on
    every bench cap, guard included; tests/engine/test_polar_pole_grid.py)."""
    v = tuple(float(x) for x in v)
    b6, b5 = _bernstein(v)
    m, nv = rows.shape[0], b6.shape[1]
    # (m, 3, 7) x (7, 2 nv) as one 2-D product of the (3 m, 7) rows (the batched product
    # ran one tiny product per pole; the same sums, bit for bit on the bench caps)
    P = np.dot(rows[:, :, :3].transpose(0, 2, 1).reshape(3 * m, -1),
               _radial_weights(v)).reshape(m, 3, 2 * nv)                          # (m, 3, 2 nv)
    pv, pu = P[:, :, :nv].reshape(m, 3 * nv), P[:, :, nv:].reshape(m, 3 * nv)
    if more is not None:
        pv, pu = np.concatenate([pv, more], axis=1), np.concatenate([pu, more], axis=1)
    return pv, pu, nv, b6[3], 6 * (b5[2] - b5[3])


def _grid_at(poles, knots, t):
    """:func:`_jacobian_grid` at u = t from :func:`_grid_poles`."""
    pv, pu, nv, b3, c5 = poles
    val = space.values(knots, 6, pv, t)
    der = space.values(knots, 6, pu, t, 1)
    k = len(t)
    grid = dict(t=t, su=der[:, :3 * nv].reshape(k, 3, nv), sv=val[:, :3 * nv].reshape(k, 3, nv),
                b3=b3, c5=c5)
    return grid, val[:, 3 * nv:], der[:, 3 * nv:]


def _correction(grid, lam, gT, knots):
    """``dR_3, dR_3'`` (k, 3) at the grid's u, ``dR_3 = sum_j B_j lambda_j (T g_j) / 120``."""
    lg = lam[:, None] * gT / 120
    return space.values(knots, 6, lg, grid["t"]), space.values(knots, 6, lg, grid["t"], 1)


def _turn(grid, dr, dr1, parts=False):
    """``J / J0`` (k, nv) of the corrected cap against the uncorrected one's unit normal
    nu (``J = (S_u x S_v) . nu``, ``J0 = |S_u x S_v|`` uncorrected; below 0 it folds).

    Exact, quadratic in the correction; with ``n0 = S_u x S_v`` (Lagrange's
    identities, dot products only): ``(S_v x n0) . a = |S_v|^2 S_u . a -
    (S_u . S_v) S_v . a``, ``(n0 x S_u) . a = |S_u|^2 S_v . a - (S_u . S_v) S_u . a``,
    ``n0 . (a x b) = (S_u . a)(S_v . b) - (S_u . b)(S_v . a)``,
    ``|n0|^2 = |S_u|^2 |S_v|^2 - (S_u . S_v)^2``.  ``parts``: the linear and
    quadratic terms (k, nv) instead, ``J / J0 = 1 + lin + quad``.
    """
    su, sv, b3, c5 = grid["su"], grid["sv"], grid["b3"], grid["c5"]
    uu, vv, uv = (einsum("kdv,kdv->kv", a, b) for a, b in ((su, su), (sv, sv), (su, sv)))
    # dR_3' . S_u, dR_3' . S_v, dR_3 . S_u, dR_3 . S_v (k, nv): einsum, not k (1, 3) x (3, nv)
    # matmuls (the same sums)
    u1, v1, u0, v0 = (einsum("kd,kdv->kv", a, b) for a, b in ((dr1, su), (dr1, sv), (dr, su),
                                                                (dr, sv)))
    J2 = np.maximum(uu * vv - uv * uv, 1e-300)
    lin = (b3 * (vv * u1 - uv * v1) + c5 * (uu * v0 - uv * u0)) / J2
    quad = b3 * c5 * (u1 * v0 - u0 * v1) / J2
    return (lin, quad) if parts else 1 + lin + quad


def _largest_scale(lin, quad, floor):
    """Largest s in [0, 1] with ``1 + s lin + s^2 quad >= floor`` at every point (< 1).

    ``f(s) = 1 - floor + s lin + s^2 quad`` is at least ``1 - floor + min(lin, 0) +
    min(quad, 0)`` on [0, 1], so only the points where that bound is under
    ``SCALE_MARGIN`` can put a root there (the rest have none below 1, which the
    result clips to anyway): the roots are computed for those few points only.
    """
    c = 1.0 - floor                                            # > 0: s = 0 is fine
    lin, quad = np.ravel(lin), np.ravel(quad)
    near = np.flatnonzero(c + np.minimum(lin, 0.0) + np.minimum(quad, 0.0) <= SCALE_MARGIN)
    if not near.size:
        return 1.0
    return _smallest_root(lin[near], quad[near], c)


def _smallest_root(lin, quad, c):
    """min(1, the smallest positive root over the points (m,) of ``c + s lin + s^2 quad``)
    (``c > 0``; a point with ``quad == 0`` has the linear root ``-c / lin``)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.sqrt(np.maximum(lin * lin - 4 * quad * c, 0.0))
        roots = np.stack([(-lin - disc) / (2 * quad), (-lin + disc) / (2 * quad),
                          np.where(lin < 0, -c / lin, np.inf)])
    real = lin * lin - 4 * quad * c >= 0
    ok = np.isfinite(roots) & (roots > 0) & np.stack([real, real, quad == 0])
    return float(min(1.0, np.where(ok, roots, np.inf).min()))


def _jacobian_rows(grid, dr, dr1, gT, knots, idx):
    """Gradient rows (n, 7) in lambda of ``J / J0`` (:func:`_turn`) at the flat grid
    indices idx, at the correction (dR_3, dR_3') = (dr, dr1) (k, 3), their pole
    columns (n, 7) and ``J / J0`` there (n,):
    ``dJ/dlambda_j = (b6_3 B_j' (T g_j) x S_v + c5 B_j S_u x (T g_j)) . nu / 120``
    (S_u, S_v corrected, nu uncorrected; NURBS Book A2.3 for B_j, B_j')."""
    i, iv = np.divmod(idx, grid["b3"].size)
    b3, c5 = grid["b3"][iv, None], grid["c5"][iv, None]
    su0, sv0 = grid["su"][i, :, iv], grid["sv"][i, :, iv]                       # (n, 3)
    n0 = cross(su0, sv0)
    nu = n0 / einsum("nd,nd->n", n0, n0)[:, None]                           # nu / J0
    su, sv = su0 + b3 * dr1[i], sv0 + c5 * dr[i]
    cols, ders = space.basis_rows(knots, 6, grid["t"][i], 1)
    g = gT.take(cols, axis=0)                                                   # (n, 7, 3)
    c = (b3 * ders[:, 1] * einsum("njd,nd->nj", g, cross(sv, nu))
         + c5 * ders[:, 0] * einsum("njd,nd->nj", g, cross(nu, su)))
    return c / 120, cols, einsum("nd,nd->n", cross(su, sv), nu)


def _guard(rows, knots, gT, sol, fit, extra, coarse, rel):
    """The correction held where it would turn the cap's Jacobian (:func:`_programme`).

    The fine grid (``CHECK_POINTS``, ``JACOBIAN_V``) covers the spans where the
    coarse one found ``J / J0 < SAFE`` and ``GUARD_SPANS`` spans either side; where
    the held correction turns the Jacobian on a grid over the whole period
    (``WHOLE_POINTS``, ``JACOBIAN_V``) outside them, those spans join and the
    programme is solved again (``GUARD_ROUNDS`` times at most).  What the
    programme cannot hold is scaled down towards no correction (lambda = 0 does
    not turn the cap) until no grid point is below ``TURN / 2``.

    Where the first programme holds nothing (no point of the fine grid below
    ``TURN``: the correction is the unguarded one) the whole-period check is not
    made: away from the flagged spans the coarse screen passed (``J / J0 >= SAFE``),
    which is all a cap that needs no guard gets, and the fine grid covered the rest.
    Measured on the bench, robustness and property tables (``J / J0`` minima, coarse /
    whole grid): every cap whose guard held nothing had 0.40 / 0.32 (bench bumpy hole)
    or more, the whole check then never flagged a span nor scaled lambda; the guard
    acted only on caps with a coarse minimum of 0.17 or less.

    Parameters
    ----------
    rows, knots, gT : as :func:`_hold_corners`; sol : (lambda, fitted, c) after it
    fit : the arguments of :func:`_joint_fit`; extra : its weighted corner rows or None
    coarse : the coarse grid (:func:`_jacobian_grid`) with ``span`` (k,) and ``spans``
    rel : (k, nv) its ``J / J0``

    Returns
    -------
    (lambda, fitted, c), or ``sol`` itself where nothing was held
    """
    flag = np.zeros(coarse["spans"], bool)
    flag[coarse["span"][rel.min(axis=1) < SAFE]] = True
    lam, x0 = sol[0], sol[0]
    tw = wspan = None
    reach = np.arange(-GUARD_SPANS, GUARD_SPANS + 1)
    for rnd in range(GUARD_ROUNDS):
        near = np.zeros_like(flag)                     # the flagged spans, GUARD_SPANS wider
        near[(np.flatnonzero(flag)[:, None] + reach).ravel() % flag.size] = True
        t, span = _check_params(knots, CHECK_POINTS, near)
        grid = _jacobian_grid(rows, knots, t, JACOBIAN_V)[0]
        grid["span"] = span
        lam, parts = _programme(grid, gT, x0, fit, knots, extra)
        if rnd == 0 and lam is x0:           # nothing held: no whole-period check
            s_whole = 1.0
            break
        if tw is None:      # the whole period at the fine grid's v (WHOLE_POINTS a span)
            tw, wspan = _check_params(knots, WHOLE_POINTS)
        low, s_whole = _whole_check(rows, knots, tw, lam, gT)
        out = (low < TURN) & ~near[wspan]
        if not out.any():
            break
        flag[wspan[out]] = True
    # the safety net: what the programme could not hold, lambda scaled towards 0 holds
    # (J / J0 is quadratic in the scale)
    if parts is None:                  # the programme's last lambda was not measured
        parts = _turn(grid, *_correction(grid, lam, gT, knots), parts=True)
    s = min(s_whole, _largest_scale(*parts, TURN / 2))
    lam = lam if s >= 1 else 0.99 * s * lam
    if lam is x0:
        return sol
    Mv, cols = fit[:2]
    return lam, einsum("kj,kj->k", Mv, lam[cols]), sol[2]


def _whole_check(rows, knots, t, lam, gT):
    """Over the grid at u = t (k,) and ``JACOBIAN_V``, ``CHUNK`` points at a time (the
    whole grid would hold some MB of temporaries at once): the lowest ``J / J0`` at
    each u (k,) and the largest scale of lambda that keeps ``J / J0 >= TURN / 2``."""
    poles = _grid_poles(rows, JACOBIAN_V, lam[:, None] * gT / 120)
    low, s = [], 1.0
    for i in range(0, len(t), CHUNK):
        lin, quad = _turn(*_grid_at(poles, knots, t[i:i + CHUNK]), parts=True)
        low.append((1 + lin + quad).min(axis=1))
        s = min(s, _largest_scale(lin, quad, TURN / 2))
    return np.concatenate(low), s


def _programme(grid, gT, x0, fit, knots, extra):
    """lambda nearest the fit's x0 (in its normal matrix G) keeping ``J / J0 >= CORNER_SPEED``
    at the grid points where it would fall below ``TURN``.

    The quadratic programme ``min (x - x0)^T G (x - x0) s.t. A x >= b`` (the
    Jacobian linearised at the last solution, :func:`_jacobian_rows`) by its dual
    ``min_{mu >= 0} mu^T Q mu / 2 - mu^T (b - A x0)``, ``Q = A W``,
    ``W = G^{-1} A^T`` (:func:`_normal_solver`), as a non-negative least squares
    (Lawson-Hanson on :func:`_half_system`); x = x0 + W mu.  Each
    round re-linearises, up to ``FOLD_ROUNDS`` rounds; each round adds one row per
    span that still turns (at its worst point and v: the neighbours follow it).

    Returns lambda (m,) and, where the last round measured the returned lambda
    (it ended the loop), the linear and quadratic terms (k, nv) of its ``J / J0``
    on the grid (:func:`_turn` with ``parts``; else None) for :func:`_guard`'s scale.
    """
    from scipy.optimize import nnls
    Mv, cols, m = fit[0], fit[1], fit[4]
    lam, idx, solve, parts = x0, np.zeros(0, int), None, None
    for _ in range(FOLD_ROUNDS):
        dr, dr1 = _correction(grid, lam, gT, knots)
        lin, quad = _turn(grid, dr, dr1, parts=True)
        rel = 1 + lin + quad                               # _turn's J / J0
        parts = (lam, lin, quad)
        worst = rel.min(axis=1)
        k = np.flatnonzero(worst < TURN)
        # one new row per span that still turns, at its worst point and v
        k = k[np.lexsort((worst[k], grid["span"][k]))]
        k = k[np.concatenate([[True], np.diff(grid["span"][k]) != 0])] if k.size else k
        new = np.union1d(idx, k * rel.shape[1] + np.argmin(rel[k], axis=1))
        if not k.size or new.size > PROGRAMME_ROWS:
            break                    # held, or too wild to hold: :func:`_guard` scales it
        idx = new
        A, gc, J = _jacobian_rows(grid, dr, dr1, gT, knots, idx)
        solve = solve or _normal_solver(Mv, cols, m, knots, extra)
        At = np.zeros((m, len(A)))
        np.add.at(At, (gc, np.arange(len(A))[:, None]), A)                     # A^T
        W = solve(At)                                                           # (m, n)
        Q = einsum("nj,njk->nk", A, W.take(gc, axis=0))
        r = CORNER_SPEED - J - einsum("nj,nj->n", A, (x0 - lam)[gc])       # b - A x0
        mu = nnls(*_half_system((Q + Q.T) / 2, r), maxiter=20 * len(r))[0]
        lam = x0 + W @ mu
    return lam, (parts[1:] if parts is not None and parts[0] is lam else None)


def _half_system(Q, r):
    """(L^T, L^{-1} r) with ``Q = L L^T`` (n, n) PSD: ``|L^T mu - L^{-1} r|^2`` is
    ``mu^T Q mu - 2 mu^T r`` up to a constant.  Cholesky with a 1e-12 ridge; where
    collinear rows leave Q singular, its eigenvalues floored at that ridge."""
    ridge = 1e-12 * max(np.abs(np.diag(Q)).max(), 1e-300)
    try:
        L = np.linalg.cholesky(Q + ridge * np.eye(len(Q)))
        from scipy.linalg import solve_triangular
        return L.T, solve_triangular(L, r, lower=True)
    except np.linalg.LinAlgError:
        w, V = np.linalg.eigh(Q)
        w = np.sqrt(np.maximum(w, ridge))
        return w[:, None] * V.T, (V.T @ r) / w


def _normal_solver(Mv, cols, m, knots, extra):
    """``y -> G^{-1} y`` (y (m, n)) for the normal matrix G of :func:`_joint_fit`'s solve.

    ``G = M^T M + mu F^T F + E^T E + eps I`` (collocation rows, roughness rows
    of :func:`space.faired_lsq` with its weight ``mu = FAIR sum(M^2) / m``, the
    ``extra`` rows, Tikhonov ``REGULAR``), assembled from per-span Gram matrices
    (the fit points come ``POINTS`` a span, sharing their columns; the roughness
    term is ``mu`` times the space's own per-span Gram matrices,
    :func:`space.fairing_gram`, formed once per knot vector, as
    :func:`space.faired_lsq` adds them) and factored once as :func:`space.cyclic_lsq`
    does (unknowns interleaved ``0, m-1, 1, m-2, ...``: a band of half-width 13,
    :func:`space.interleaved`, :func:`space.banded_normal`), so that each round of
    :func:`_programme` costs one banded solve.
    """
    from scipy.linalg import cho_solve_banded, cholesky_banded
    mu = FAIR * einsum("kj,kj->", Mv, Mv) / m
    fc = space.fairing_rows(knots, 6, 1)[1][::6]                 # each span's 7 columns
    grams, gc = [mu * space.fairing_gram(knots, 6, 1)], [fc]
    parts = [(Mv, cols, POINTS)] + ([(extra[0], extra[1], 1)] if extra is not None else [])
    for R, C, q in parts:
        Rs, Cs = R.reshape(-1, q, 7), C[::q]
        if not np.array_equal(np.repeat(Cs, q, axis=0), C):         # not in runs: row by row
            Rs, Cs = R[:, None, :], C
        grams.append(np.matmul(Rs.transpose(0, 2, 1), Rs))
        gc.append(Cs)
    G, C = np.concatenate(grams), np.concatenate(gc)
    order, pos = space.interleaved(m)
    chol = cholesky_banded(space.banded_normal(G, pos[C], m, min(13, m - 1), REGULAR))
    return lambda y: cho_solve_banded((chol, False), y.take(order, axis=0)).take(pos, axis=0)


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
    R = rows.take(cols, axis=0)[..., :3]                           # (r, 7, 7, 3): one gather
    r2 = einsum("rj,rjd->rd", d1, R[:, :, 2])
    r3 = einsum("rj,rjd->rd", d1, R[:, :, 3])
    bv = einsum("rj,rjd->rd", ders[:, 0], 6 * (R[:, :, 6] - R[:, :, 5]))
    n2 = cross(r2, bv)
    j2 = row_norms(n2)
    ok = j2 > 1e-12 * np.maximum(row_norms(r2) * row_norms(bv),
                                 1e-300)
    nu = n2[ok] / j2[ok, None]
    j3 = einsum("rd,rd->r", cross(r3[ok], bv[ok]), nu)
    dirs = einsum("rjd,rd->rj", cross(gT.take(cols[ok], axis=0), bv[ok, None, :]), nu)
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
    target get one weighted row each (:func:`_corner_rows`, ``CORNER_WEIGHT``,
    :func:`_hold_corners`) and the solve is repeated.  Then the corrected
    cap's Jacobian is checked on a coarse (u, v) grid against the uncorrected
    one's (:func:`_turn`: two compiled spline calls); below ``SAFE`` the
    correction is held by :func:`_guard` where it would turn the cap (this
    replaces the earlier rows at fit points, which measured row 3 against the
    boundary's B_v: 41 deg from S_v where the extrusion sheet folded, so
    they did not see it).  A small roughness term on lambda (``FAIR``) keeps
    the poles of tiny spans (between two close breaks) from jumping.
    """
    m = rows.shape[0]
    T = np.empty((3, 2))                                    # (3, 2)
    T[:, 0], T[:, 1] = X, Y
    d1, d2, d3, d4 = _derivatives(rows)
    per_pole = np.empty((m, 7))                             # (m, 7)
    q1p = d1 @ T
    per_pole[:, 0:2], per_pole[:, 2:4], per_pole[:, 4:6] = q1p, d2 @ T, d3 @ T
    per_pole[:, 6] = d4 @ N
    g = q1p @ H                                             # (m, 2): H q1 at each pole
    t = space.sample_params(knots, 6, POINTS)
    B, cols = space.design_rows(knots, 6, t)                # (k, 7) each
    grp = space._grouped_rows(B, cols)                      # runs of POINTS a span
    vals = space.spline_values(B, cols, per_pole) if grp is None else \
        np.matmul(grp[0], per_pole.take(grp[1], axis=0)).reshape(len(t), -1)
    q1, q2, q3, z4 = vals[:, 0:2], vals[:, 2:4], vals[:, 4:6], vals[:, 6]
    q1H = q1 @ H
    f4 = z4 / 24 - einsum("ij,ij->i", q1H, q3) / 6 - einsum("ij,jk,ik->i", q2, H, q2) / 8
    form = _form_basis(q1)
    scale = max(np.abs(f4).max(), 1e-300)
    c0 = lstsq(form, f4)                                    # the form fitted alone
    res = f4 - form @ c0
    # rows of the correction's collocation: M[k, cols[k, j]] = Mv[k, j] / 6
    Mv = B * _pair_products(B, cols, q1H, g, grp) / 6
    rhs = np.empty((len(f4), 6))
    rhs[:, 0], rhs[:, 1:] = f4, form
    fit = (Mv, cols, rhs, form, m, c0, FORM_REGULAR * svd_values(form.T @ form).max())
    lam, fitted, c = _joint_fit(*fit, knots)
    gT = g @ T.T                                            # (m, 3): the correction's directions
    (lam, fitted, c), extra = _hold_corners(rows, knots, corners, gT, (lam, fitted, c), fit)
    # the corrected cap's Jacobian: a coarse check (every bench hole passes it), the
    # full grid and the no-fold programme only where the correction turns it
    t, span = _check_params(knots, SCREEN_POINTS)
    coarse, dr, dr1 = _jacobian_grid(rows, knots, t, SCREEN_V, lam[:, None] * gT / 120)
    rel = _turn(coarse, dr, dr1)
    if rel.min() < SAFE:
        coarse.update(span=span, spans=span.max() + 1)
        lam, fitted, c = _guard(rows, knots, gT, (lam, fitted, c), fit, extra, coarse, rel)
    dT = lam[:, None] * gT
    # a correction far larger than S_vvv itself would bend the whole cap (the
    # boundary, not the pole, then rules the fourth-order term): cut it down
    big = np.abs(dT).max() / max(np.abs(d3).max(), 1e-300)
    f = min(1.0, LIMIT / big) if big > 0 else 1.0
    out = rows.copy()
    out[:, 3, :3] += f * dT / 120
    after = f4 - form @ c - f * fitted
    return out, (float(np.abs(res).max() / scale), float(np.abs(after).max() / scale))


def _joint_fit(Mv, cols, rhs, form, m, c0, reg, knots, extra=None):
    """lambda (m,), its fit M lambda at the fit points (k,) and the form c (5,) of the
    joint least squares of :func:`smooth_pole_quartic`, with a small roughness
    term (``FAIR``, :func:`space.faired_lsq`, weighed against the fit rows);
    ``extra`` constraint rows (rows, cols, right-hand side with column 0 only)
    take part in the solve but not in the form's reduced problem.  c0 (5,) is the
    form fitted alone, reg the weight of the form's move from it."""
    lam_all = space.faired_lsq(Mv, cols, rhs, m, knots, 6, FAIR, REGULAR,      # (m, 6)
                               extra=extra)
    fit_all = space.spline_values(Mv, cols, lam_all)                      # (k, 6)
    R = rhs - fit_all
    # the reduced problem A c = b, regularized towards the form fitted alone (c0):
    # where lambda can absorb a form (a sphere: H q1 never 0) A is nearly singular
    # and c would be rounding noise; c0 is then kept, as by the sequential fit
    A, b = form.T @ R[:, 1:], form.T @ R[:, 0]
    Ar, br = np.zeros((10, 5)), np.zeros(10)           # [A; reg I] and [b - A c0; 0]
    Ar[:5], Ar.reshape(-1)[25::6], br[:5] = A, reg, b - A @ c0
    c = c0 + lstsq(Ar, br)
    return lam_all[:, 0] - lam_all[:, 1:] @ c, fit_all[:, 0] - fit_all[:, 1:] @ c, c
