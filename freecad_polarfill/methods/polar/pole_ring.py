"""The first two rings of a polar cap made G2 at the pole in floating point.

Why.  A cap's pole row ``R_0 = O`` and first ring ``R_1 = O + D_v / q`` are
stored in model coordinates, so ``R_1`` is rounded to the float grid of
``|O|``: ``(R_1 - O) . N`` is ``~eps |O|`` instead of 0 (box corner, ``|O| =
15``: 3.4e-15).  On a ring of radius v this normal wobble of the first ring,
varying from pole to pole, enters the normal curvature as
``~ delta / (v |S_u / v|^2)`` times the squared u-frequency of the poles: the
pole spread grows like 1/v (box corner 8.3e-6 at 1e-4, 8.3e-5 at 1e-5)
although Conditions 1 and 2 hold to rounding.  Checked on the stored caps
with an exact evaluation of the poles as stored (mpmath, 60 digits, and
``analysis_pole._exact_ring_spread``): the growth is the surface's, not the
evaluation's (ellipsoid hole at 1e-4 / 1e-5 / 1e-6: 1.2e-5 / 1.2e-4 / 1.2e-3
both ways).  Likewise a Condition 2 residual ``rho(u)`` that varies from pole
to pole reaches the ring curvature times that squared frequency (~1e5 for
400 poles), so it must be far below the 1e-9 that counts as G2.

How (:func:`g2_first_ring`; :func:`planar_first_ring` is steps 1 and 3 alone).
The normal is cleaned (:func:`representable_normal`); every ``R_1`` is
projected onto the plane ``(x - O) . N = 0`` and moved on the float grid
until its *exact* height ``h`` (:func:`exact_heights`, twice double
precision) is a small fraction of an ulp:

1. along the axis ``a`` the plane faces (largest ``|N_a|``) by whole ulps,
   ``k = rint(-h / (ulp_a N_a))``: leaves ``|h| <= ulp_a |N_a| / 2``;
2. by a slide in the plane ``x_a = const`` along ``t = N - N_a e_a``,
   ``-h t / |t|^2``, at most ``SLIDE_RTOL`` times the ring radius: the height
   then comes from the other two coordinates, whose ulp times ``N_b`` is far
   finer (ellipsoid hole, ``|O| = 12``, ``|t| = 3.7e-4``: 2e-15 -> 1e-20, slide
   1.9e-12);
3. the nearest of the ``(2 REACH + 1)^3`` whole-ulp grid neighbours, for the poles
   still higher than ``GRID_FLOOR_RTOL`` x the ring radius (ellipsoid and round
   holes: none after the slide, whose heights the grid lowered by 1.4x at most,
   1.0e-20 -> 7.0e-21, and no bench figure moved).

Then the second ring: ``D_vv = q (q - 1) (R_2 - 2 R_1 + R_0)``, so ``R_2``
moves by twice ``R_1``'s move (``D_vv`` kept), and along N by
:func:`second_ring_moves`, which restores Shi's eq. (8) for the moved ``D_v``
(the slide changes alpha, beta by ~1e-11 pole by pole; uncorrected, the
ellipsoid's spread stays at 1.8e-6 on every ring below 1e-4) -- where the first
ring slid tangentially by more than ``SECOND_RING_RTOL`` of its radius: moves
along N (an axis normal's whole ulps, a dropped tilt) leave alpha and beta alone.

Cleaning the normal.  A component under ``TILT_MAX`` (a pole normal within
1e-9 rad of an axis, the sphere holes: 3e-11 on the triangle) cannot be
honoured (the slide would be ``ulp / TILT_MAX``): it is set to 0 and the ring
rotated onto the axis plane, which moves ``R_1`` by up to ``TILT_MAX`` x the
ring radius along the normal and, without the second ring's move, changes
``D_vv . N`` by ``-2 q (q - 1) delta . N`` (sphere triangle: Condition 2
residual 1e-13 -> 1.7e-9, a flat spread 5.7e-8 from 1e-3 down).  Magnitudes
equal within ``EQUAL_RTOL`` are made equal, so that for a normal like
(1, 1, 1)/sqrt 3 the grid holds points exactly on the plane.
"""
import functools
import math

import numpy as np

from . import space
from .conditions import fit_lmr
from .construct import einsum, norm, row_norms, svd_thin

#: Largest move of a coordinate of the first ring off its projection, in units in the last place.
REACH = 2
#: Normal components (of a unit normal) under this are dropped (:func:`representable_normal`).
TILT_MAX = 1e-9
#: Normal components whose magnitudes differ by less than this (relative) are made equal
#: (:func:`representable_normal`): a rotation of the plane by at most this angle.
EQUAL_RTOL = 1e-13
#: Largest tangential slide of a first-ring pole (step 2), relative to the ring radius: a
#: geometric move far under every fit tolerance, whose change of eq. 8's alpha, beta the second
#: ring absorbs (:func:`second_ring_moves`; round hole, slide 6e-10: residual 2.6e-12).  It
#: reaches the plane for normals ``>= ulp(|O|) / (2 SLIDE_RTOL radius)`` off an axis (~2e-6).
SLIDE_RTOL = 1e-9
#: Largest tangential move of a first-ring pole (relative to the ring radius) after which the
#: second ring needs no eq. (8) projection (:func:`second_ring_moves`): the moves change
#: alpha, beta by about twice this (relative), a Condition 2 residual the projection would
#: answer with second-ring moves of a few ulps.  Measured on the bench and robustness holes:
#: the slides that need it (normals 1e-4 .. 1e-6 off an axis: ellipsoid, round, cylinder and
#: torus-seam holes) move by 8.6e-12 .. 4.3e-10, every other cap by rounding only, at most
#: 3.8e-14 (axis normals: 0); skipping the projection there changes the spread at 1e-4 by
#: at most 2x at the 1e-9 .. 1e-8 level (box corner 4.1e-8 -> 4.4e-8).
SECOND_RING_RTOL = 1e-13
#: Exact first-ring heights at or below this fraction of the ring radius are final: the grid
#: search (step 3) is not tried on them.  A ring wobble delta reaches the ring curvature at
#: radius v as ~ delta f^2 / (v r^2) for a u-frequency f of the poles (module docstring):
#: 1e-19 r with 400 poles gives ~ 1e-10 / r at v = 1e-4, under the double-precision floor
#: of the pole figure there (1e-9 .. 1e-8 on the bench caps).
GRID_FLOOR_RTOL = 1e-19
_SPLIT = 134217729.0            # 2^27 + 1, Dekker's splitter for doubles


@functools.lru_cache(maxsize=None)
def _offsets(reach):
    """All integer triples in [-reach, reach]^3, shape ((2 reach + 1)^3, 3), the zero first,
    and their transpose as floats (3, K); cached per reach, read-only."""
    r = np.arange(-reach, reach + 1)
    g = np.stack(np.meshgrid(r, r, r, indexing="ij"), axis=-1).reshape(-1, 3)
    g = g[np.argsort(np.abs(g).sum(axis=1), kind="stable")]
    gt = np.ascontiguousarray(g.T, dtype=float)
    g.flags.writeable = gt.flags.writeable = False
    return g, gt


def _two_sum(a, b):
    """Knuth's TwoSum: ``s + e == a + b`` exactly, ``s = fl(a + b)`` (arrays)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _two_prod(a, b):
    """Dekker's TwoProduct (no FMA needed): ``p + e == a * b`` exactly (arrays)."""
    p = a * b
    ca, cb = _SPLIT * a, _SPLIT * b
    ah, bh = ca - (ca - a), cb - (cb - b)
    al, bl = a - ah, b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def exact_heights(points, origin, normal):
    """Heights ``(points - origin) . normal``, shape (m,), as if computed in twice double precision.

    Error-free transformations (Ogita, Rump & Oishi 2005, Dot2): the
    differences by TwoSum, the products by TwoProduct, the nine terms summed
    with their errors carried.  Error ~ eps^2 |points - origin| (the plain
    float dot product errs by ~eps |origin|, the quantity to remove).

    Parameters
    ----------
    points : ndarray (m, 3)
    origin, normal : ndarray (3,)
    """
    d, dl = _two_sum(np.asarray(points, float), -np.asarray(origin, float))
    p, pl = _two_prod(d, np.asarray(normal, float))              # the normal split once, (3,)
    s, err = p[:, 0], pl[:, 0] + dl[:, 0] * normal[0]
    for c in (1, 2):
        s, e = _two_sum(s, p[:, c])
        err = err + e + pl[:, c] + dl[:, c] * normal[c]
    return s + err


def ring_normal(rows):
    """Unit normal (3,) of the least-squares plane through the pole and the first ring."""
    return svd_thin(rows[:, 1, :3] - rows[0, 0, :3])[2][-1]       # np.linalg.svd's


def representable_normal(N):
    """Unit normal N (3,) whose plane holds many float points: tiny components 0, near-equal equal.

    Components under ``TILT_MAX`` (not the largest) are set to 0; magnitudes
    within ``EQUAL_RTOL`` of each other are set to their mean (signs kept).
    With ``|N_b| = |N_c|`` the height over the plane of a whole-ulp move of
    ``x_b`` and ``x_c`` (same binade) is a multiple of ``ulp |N_b|``, as is the
    height of the projected ring point itself, so the grid search reaches 0
    exactly (a box corner's normal (1, 1, 1)/sqrt 3, 4e-14 off in the data:
    residual 5e-16 -> 0, pole spread at 1e-4 3.3e-7 -> 9e-8 on the setback
    vertex).
    """
    N = np.array(N, float)
    N = N / norm(N)
    v = N.tolist()                                     # three floats: no array overhead
    a = [abs(x) for x in v]
    top = a.index(max(a))                              # the axis the plane faces stays
    for i in range(3):
        if i != top and a[i] < TILT_MAX:
            v[i] = a[i] = 0.0
    order = sorted(range(3), key=a.__getitem__)        # stable, as np.argsort on 3 values
    gap = EQUAL_RTOL * max(a)
    runs, run = [], [order[0]]                         # runs of near-equal magnitudes
    for i, j in zip(order, order[1:]):
        if a[j] - a[i] > gap:
            runs.append(run)
            run = []
        run.append(j)
    for idx in runs + [run]:
        if a[idx[0]] > 0 and len(idx) > 1:
            mean = sum(a[i] for i in idx) / len(idx)
            for i in idx:
                v[i] = math.copysign(mean, v[i])
    N = np.array(v)
    return N / norm(N)


def _slide(R1, h, O, N, radius):
    """Step 2: the rest of the height by a slide of the other two coordinates, (m, 3).

    ``-h t / |t|^2`` with ``t = N - N_a e_a`` changes the height by ``-h``
    exactly (before rounding); clipped to ``SLIDE_RTOL * radius``.
    """
    t = N.copy()
    t[int(np.abs(N).argmax())] = 0.0
    tt = float(t @ t)
    if tt == 0.0:
        return R1
    lim = SLIDE_RTOL * radius / np.sqrt(tt)
    return R1 + np.minimum(np.maximum(-h / tt, -lim), lim)[:, None] * t


def _grid_search(R1, h, O, N, reach):
    """Step 3: the nearest of the whole-ulp neighbours to the plane, (m, 3)."""
    ulp = np.spacing(np.abs(R1))                                  # (m, 3)
    steps, steps_t = _offsets(reach)                              # (K, 3), (3, K), in ulps
    # candidate k of point i: R1[i] + steps[k] * ulp[i] (on the grid); its height over the
    # plane, linear in the steps (exact base height; the choice is re-measured by the caller)
    est = (ulp * N) @ steps_t                                     # (m, K)
    est += h[:, None]
    best = np.abs(est).argmin(axis=1)                          # ties keep the smallest move
    return R1 + steps[best] * ulp


def _snap(rows, normal, reach, slide):
    """Rows with the first ring snapped (module docstring, steps 1-3; 2 only with ``slide``),
    the largest exact height before and after.

    ``normal`` is the cleaned normal (:func:`representable_normal`) or None
    (:func:`ring_normal`, then cleaned).  A step is tried only on the poles it
    can move: step 1 where its ulp count is not 0, step 2 where the exact
    height is not 0 yet (a pole on the plane cannot get lower), step 3 where it
    is above ``GRID_FLOOR_RTOL`` x the ring radius; each move is kept per pole
    where it lowers the exact height.
    """
    out = np.array(rows, float)
    O = out[0, 0, :3]
    N = representable_normal(ring_normal(out)) if normal is None else normal
    m = out.shape[0]
    d = out[:, 1, :3] - O
    # the ring as given and projected (then rounded), their exact heights in one call
    both = np.empty((2 * m, 3))
    both[:m], both[m:] = out[:, 1, :3], O + (d - (d @ N)[:, None] * N)
    hh = exact_heights(both, O, N)
    before, R1, h = float(np.abs(hh[:m]).max()), both[m:], hh[m:]
    a = int(np.abs(N).argmax())
    ulp = np.spacing(np.abs(R1[:, a]))
    k = np.rint(-h / (ulp * N[a]))                                # step 1, in ulps of x_a
    _keep_lower(R1, h, k.nonzero()[0], O, N, lambda R, i: _axis_move(R, a, k[i] * ulp[i]))
    radius = float(row_norms(d).max())
    if slide:
        _keep_lower(R1, h, h.nonzero()[0], O, N,
                    lambda R, i: _slide(R, h[i], O, N, radius))
    _keep_lower(R1, h, (np.abs(h) > GRID_FLOOR_RTOL * radius).nonzero()[0], O, N,
                lambda R, i: _grid_search(R, h[i], O, N, reach))
    out[:, 1, :3] = R1
    return out, before, float(np.abs(h).max())


def _axis_move(R1, a, delta):
    """R1 (m, 3) with ``delta`` (m,) added to coordinate a (step 1's whole-ulp move)."""
    out = R1.copy()
    out[:, a] += delta
    return out


def _keep_lower(R1, h, idx, O, N, step):
    """In place: ``R1[idx]`` moved by ``step(R1[idx], idx)`` where that lowers the exact
    height, ``h[idx]`` updated; R1 (m, 3), h (m,), idx (j,) int."""
    if idx.size == 0:
        return
    moved = step(R1[idx], idx)
    hm = exact_heights(moved, O, N)
    better = np.abs(hm) < np.abs(h[idx])
    R1[idx[better]], h[idx[better]] = moved[better], hm[better]


def planar_first_ring(rows, normal=None, reach=REACH):
    """Radial rows whose first ring lies on the pole's tangent plane to a fraction of an ulp.

    Projection, then steps 1 and 3 of the module docstring (axis ulps, grid
    neighbours; a step kept per pole only where it lowers the exact height).
    No slide (step 2): without the second ring's correction
    (:func:`g2_first_ring`) a slide costs more than it gains (round hole,
    normal 1.5e-6 off an axis: pole spread at 1e-4 3.9e-8 -> 5.7e-7).

    Parameters
    ----------
    rows : ndarray (m, q + 1, 4)
        Non-rational (weights 1) radial Bezier rows of a polar cap, pole row
        ``rows[:, 0]`` one point.
    normal : ndarray (3,), optional
        The pole's unit normal (default :func:`ring_normal`), cleaned by
        :func:`representable_normal`.
    reach : int
        Largest move per coordinate in step 3, in ulps.

    Returns
    -------
    rows (m, q + 1, 4), a new array (only ``rows[:, 1, :3]`` changed), and the
    largest exact ``|(R_1 - O) . N|`` before and after (model units, N the cleaned normal).
    """
    N = None if normal is None else \
        representable_normal(_unit(normal))
    return _snap(rows, N, reach, slide=False)


def _frame(N):
    """Orthonormal X, Y (3,) spanning the plane of the unit normal N."""
    i = int(np.abs(N).argmin())
    X = -N[i] * N                                      # e_i - (e_i . N) N, e_i . N = N_i
    X[i] += 1.0
    X /= norm(X)
    (n0, n1, n2), (x0, x1, x2) = N.tolist(), X.tolist()
    return X, np.array([n1 * x2 - n2 * x1, n2 * x0 - n0 * x2, n0 * x1 - n1 * x0])   # N x X


def second_ring_moves(old, new, normal, knots, degree, pole_form=None, groups=None):
    """Normal moves of the second ring restoring Condition 2 after the first ring moved.

    Shi 2013 eq. (8): ``D_vv . N = L alpha^2 + 2 M alpha beta + R beta^2`` with
    ``D_v = alpha X + beta Y``, ``D_v = q (R_1 - R_0)`` and
    ``D_vv = q (q - 1) (R_2 - 2 R_1 + R_0)`` (Bezier rows).  L, M, R are
    fitted to the old rows (:func:`conditions.fit_lmr`, their own Condition
    2); the residual of eq. (8) for the new rows, ``II(D_v') - D_vv' . N``
    (``II(D_v')`` lies in the product space of degree 2 p_u, and, for moves
    that differ from pole to pole, not in the rows' space), is projected by
    least squares (``p_u + 2`` Gauss points per span, the banded normal
    equations of :func:`space.cyclic_lsq`) onto the u-space of ``D_vv . N``
    and removed: eq. (9) on the control points, to the projection error.
    Without it a tangential slide ``s`` of ``R_1`` leaves a residual
    ``~2 s / |R_1 - R_0|`` varying from pole to pole, which the ring
    curvature sees times the squared u-frequency of the poles (ellipsoid
    hole, 405 poles, slide 1.9e-12: residual 1.3e-11, pole spread 1.8e-6 on
    every ring below 1e-4; projected: residual 7e-14, spread 8e-8 at 1e-4
    and 1e-8 at 1e-5).

    Parameters
    ----------
    old, new : ndarray (m, q + 1, >= 3)
        Radial rows before and after the first ring moved (the same pole row);
        ``new``'s second ring already moved by twice the first's (``D_vv`` kept).
    normal : ndarray (3,)
        Unit normal of the new first ring's plane.
    knots : ndarray
        Unwrapped periodic u-knots of the rows; ``degree`` their degree.
    pole_form : (H (2, 2), X (3,), Y (3,)), optional
        The pole's second fundamental form ``[[L, M], [M, R]]`` in the tangent frame
        X, Y (the cap's own, :func:`fill.fill`'s L, M, R): eq. (8) with it instead of
        L, M, R refitted to the old rows, so the old rows are not evaluated (3 spline
        columns, not 6, and no :func:`conditions.fit_lmr`), and the residual the old
        rows had against it is removed too (ellipsoid hole: Condition 2 residual
        7.9e-14 -> 7.5e-14, pole spread at 1e-4 / 1e-5 1.5e-8 / 9.0e-9 -> 1.1e-8 /
        5.2e-9; round hole unchanged).  Its plane must be the normal's.
    groups : (B (S, r, p + 1), cols (S, p + 1)), optional
        Design rows of the u-space grouped by span (:func:`space._grouped_rows`): ``r``
        points in each of its S spans, ``r >= p + 1`` (the boundary fit's own rows,
        :func:`fill.fit_boundary`: 7 Gauss points a span), instead of the
        ``p + 2`` Gauss points a span evaluated here (:func:`space.design_rows`).

    Returns
    -------
    ndarray (m,)
        Moves of the second ring along ``normal``.
    """
    q = old.shape[1] - 1
    if groups is None:
        B, cols = space.design_rows(knots, degree,                 # (k, p + 1) each
                                    space.sample_params(knots, degree, degree + 2))
        groups = space._grouped_rows(B, cols)
    if groups is None:
        groups = (B[:, None, :], cols)                            # one "span" per point
    O, X, Y = old[0, 0, :3], *_frame(normal)
    if pole_form is None:
        # alpha, beta (old, new) and D_vv . N / (q - 1) (old, new) at t, (k,) each: the
        # poles projected on X, Y, N first (linear maps: 6 spline columns, no (k, 3) products)
        a0, b0, a, b, s0, s1 = (q * _grouped_values(
            groups, _projected_differences(old, new, O, X, Y, normal))).T
        (L, M, R), _ = fit_lmr(a0, b0, (q - 1) * s0)
    else:
        L, M, R = _form_in_frame(*pole_form, X, Y)
        a, b, s1 = (q * _grouped_values(groups, _projected_new(new, O, X, Y, normal))).T
    res = L * a * a + 2 * M * a * b + R * b * b - (q - 1) * s1
    Bs = groups[0]
    return space.cyclic_lsq(Bs.reshape(-1, Bs.shape[2]), None, res, old.shape[0],
                            groups=groups).reshape(-1) / (q * (q - 1))


def _grouped_values(groups, poles):
    """Values (k, d) of splines with poles (m, d) at the points of design rows grouped by
    span (S, r, p + 1), (S, p + 1) (:func:`space.spline_values` on grouped rows: one
    batched (r, p + 1) x (p + 1, d) product a span, NURBS Book A3.1)."""
    Bs, cs = groups
    return np.matmul(Bs, poles.take(cs, axis=0)).reshape(-1, poles.shape[1])


def _projected_differences(old, new, O, X, Y, N):
    """Pole columns (m, 6) of :func:`second_ring_moves`: ``(R_1 - O) . X``, ``. Y`` of the
    old and the new rows (m, q + 1, >= 3), then ``(R_2 - 2 R_1 + O) . N`` of both
    (D_v / q and D_vv / (q (q - 1)) of Bezier rows, projected on the frame X, Y, N (3,)).

    Old and new rows stacked (2 m, 3): one 2-D product each for X, Y and N (the batched
    (m, 2, 3) x (3, 2) product ran one tiny product per pole: 81 -> 42 us on the
    ellipsoid hole's 393 poles), the same sums."""
    m = old.shape[0]
    R1, R2, XY = np.empty((2, m, 3)), np.empty((2, m, 3)), np.empty((3, 2))
    R1[0], R1[1] = old[:, 1, :3], new[:, 1, :3]                      # (2, m, 3)
    R2[0], R2[1] = old[:, 2, :3], new[:, 2, :3]
    XY[:, 0], XY[:, 1] = X, Y
    out = np.empty((m, 6))
    ab = (R1 - O).reshape(2 * m, 3) @ XY                              # (2 m, 2)
    out[:, 0:2], out[:, 2:4] = ab[:m], ab[m:]
    s = (R2 - 2 * R1 + O).reshape(2 * m, 3) @ N                      # (2 m,)
    out[:, 4], out[:, 5] = s[:m], s[m:]
    return out


def _projected_new(new, O, X, Y, N):
    """Pole columns (m, 3) ``(R_1 - O) . X``, ``. Y`` and ``(R_2 - 2 R_1 + O) . N`` of the
    new rows (m, q + 1, >= 3) alone (:func:`second_ring_moves` with a given pole form)."""
    R1 = new[:, 1, :3] - O
    out = np.empty((new.shape[0], 3))
    out[:, 0], out[:, 1] = R1 @ X, R1 @ Y
    out[:, 2] = (new[:, 2, :3] - 2 * new[:, 1, :3] + O) @ N
    return out


def _form_in_frame(H, X0, Y0, X, Y):
    """(L, M, R) of the tangent-plane form H (2, 2) given in the frame X0, Y0 (3,), in the
    frame X, Y (3,) of the same plane: ``P^T (P0 H P0^T) P`` with ``P = [X Y]``."""
    P0, P = np.empty((3, 2)), np.empty((3, 2))
    P0[:, 0], P0[:, 1], P[:, 0], P[:, 1] = X0, Y0, X, Y
    T = P0.T @ P                                                  # (2, 2): X, Y in X0, Y0
    F = T.T @ np.asarray(H, float) @ T
    return float(F[0, 0]), float(0.5 * (F[0, 1] + F[1, 0])), float(F[1, 1])


def g2_first_ring(rows, normal, knots, degree, reach=REACH, pole_form=None, groups=None):
    """The first ring snapped (steps 1-3, slide included), the second moved to keep Condition 2.

    The second ring moves by twice the first ring's move, which keeps
    ``D_vv = q (q - 1) (R_2 - 2 R_1 + R_0)`` (NURBS Book eq. 3.8 twice) and with
    it the normal part of ``D_vv`` (a move of ``R_1`` alone along the normal,
    as dropping the tilt of a nearly-axis normal makes, changes ``D_vv . N`` by
    ``-2 q (q - 1) delta . N``: sphere triangle, Condition 2 residual 1e-13 ->
    1.7e-9 and a flat pole spread 5.7e-8); then along the normal by
    :func:`second_ring_moves`, which puts back eq. (8) for the moved ``D_v``
    (only where the first ring slid tangentially by more than ``SECOND_RING_RTOL``
    x its radius: normal moves leave alpha and beta alone, and D_vv is kept).
    Rows whose first ring needs no move are returned unchanged.

    Parameters
    ----------
    rows, normal, reach : as :func:`planar_first_ring` (``normal`` required)
    knots : ndarray
        Unwrapped periodic u-knots of the rows (the cap's ``knots_u``).
    degree : int
        Their u-degree.
    pole_form : (H (2, 2), X (3,), Y (3,)), optional
        The pole's second fundamental form in the frame X, Y, for
        :func:`second_ring_moves` (default: refitted to the rows).
    groups : (B (S, r, p + 1), cols (S, p + 1)), optional
        Design rows of the u-space grouped by span, ``r >= p + 1`` points a span, for
        :func:`second_ring_moves` (default: its own ``p + 2`` Gauss points a span).

    Returns
    -------
    rows (m, q + 1, 4) (only ``[:, 1:3, :3]`` changed; needs q >= 2), and the
    largest exact height of the first ring over the plane before and after.
    """
    old = np.asarray(rows, float)
    N = representable_normal(_unit(normal))
    out, before, after = _snap(old, N, reach, slide=True)
    if out.shape == old.shape and (out == old).all():      # np.array_equal
        return out, before, after
    move = out[:, 1, :3] - old[:, 1, :3]
    out[:, 2, :3] += 2.0 * move
    if _tangential_move(move, N, old) > SECOND_RING_RTOL:
        out[:, 2, :3] += second_ring_moves(old, out, N, knots, degree, pole_form,
                                                 groups)[:, None] * N
    return out, before, after


def _tangential_move(move, N, rows):
    """Largest tangential part of the first ring's moves (m, 3), relative to the ring radius."""
    tan = move - (move @ N)[:, None] * N
    d = rows[:, 1, :3] - rows[0, 0, :3]
    return float(np.sqrt(einsum("ij,ij->i", tan, tan).max() / einsum("ij,ij->i", d, d).max()))


def _unit(v):
    """``v / np.linalg.norm(v)`` of a three-vector (float64 array)."""
    v = np.asarray(v, float)
    return v / norm(v)
