"""Pole, normal and curvatures from an implicit quadric fitted to the boundary jets.

Where a hole was cut from a quadric (sphere, ellipsoid, cylinder, cone ...),
the loop's points and the neighbours' normals determine that quadric
``Q(x) = x^T A x + b . x + c = 0``: ``Q(p_i) = 0`` and ``grad Q(p_i) . t = 0``
for two tangents ``t`` of every sample are linear and homogeneous in the ten
coefficients, so the quadric is the right singular vector of the smallest
singular value.  The pole is the foot point of the boundary centroid on it
(the point whose normal line passes through the centroid, :func:`_foot_point`:
on a sphere the circle-arc pole, with no first estimate to compute), or where
the line ``O + h N`` of a given first estimate meets it; the normal is
``grad Q / |grad Q|`` there and the second fundamental form in the frame (X, Y) is

    ``II = -2 P^T A P / |grad Q|``   (P = [X Y], implicit surface curvature),

so that ``S(a, b) = O + a X + b Y + II(a, b) N / 2 + ...``.  The circle-arc
pole of :func:`fill._arc_pole` is exact only on a sphere; on an ellipsoid
(radii 12, 8, 6) it sinks the pole by 0.06 (DESIGN.md: the cap's distance
from the surface the hole was cut from).

The fit is used only when it is trustworthy: the smallest singular value is
small against the data (the hole lies on a quadric, ``QUADRIC_RTOL``), and well
separated from the next one (``QUADRIC_GAP``: a round hole's circle lies on a
one-parameter family of quadrics, sphere + lambda plane^2).
"""
import math
from functools import lru_cache

import numpy as np

from ...nurbs.basis import bernstein
from . import pole_height, space
from ...nurbs.lean import dot3_cm
from .construct import cross, frame, norm, row_norms, svd_thin
from .hermite import elevate_v, held_rows

#: Largest relative residual (smallest / largest singular value) of a usable quadric.
QUADRIC_RTOL = 1e-6
#: Largest ratio smallest / second smallest singular value of a unique quadric.
QUADRIC_GAP = 1e-3
#: Largest move of the pole from the first estimate, as a fraction of the hole size.
QUADRIC_MOVE = 0.1
#: Largest distance of the pole from the boundary centroid (its foot point on the
#: quadric, :func:`_foot_point`), as a fraction of the hole size: a hemisphere's pole
#: is 0.35 away, the bench's box corner 0.16 (beyond, the first estimate is asked).
FOOT_REACH = 0.5
#: Steps and normal tolerance of the foot-point iteration (:func:`_foot_point`): one to
#: three steps on a sphere or cylinder, about 15 on the ellipsoid hole.
FOOT_STEPS, FOOT_NTOL = 40, 1e-14
#: Radial degree of a cap that follows its quadric, its free row and the sample rings.
#: Five rings fit row 5 as nine did (the step's data are one weighted sum over the rings
#: per u-sample) at 5/9 of the distance evaluations (bench: G0-G2, pole
#: spread and control points unchanged, truth ellipsoid 0.001111 -> 0.001115, box corner
#: 0.00324 -> 0.00327, bumpy 0.002089 -> 0.002093, saddle 0.0019404 -> 0.0019403;
#: corner ridges at v 0.9 / 0.99 ellipsoid 1.78 / 0.395 -> 1.77 / 0.393, bumpy 2.35 /
#: 0.102 -> 2.34 / 0.101; the spheres', cone's and setback's caps, which stay within
#: ``FOLLOW_RTOL``, bit for bit).
FOLLOW_DEGREE, FOLLOW_ROW = 8, 5
FOLLOW_V = np.linspace(0.1, 0.9, 5)
#: u-samples per span of the follow fit (Gauss points).  Two, with the rings and the
#: roughness term, fit row 5 as well as three did (bench: truth, G0-G2, pole spread and
#: control points unchanged to 3 digits, the ellipsoid's truth 0.00111546 either way, with
#: nine rings) at two thirds of the samples: the ellipsoid cap's follow 1.92 -> 1.19 ms.
FOLLOW_PER_SPAN = 2
#: Gauss-Newton steps of :func:`follow` (the distance is nearly linear in the row: one is enough).
FOLLOW_STEPS = 1
#: A cap whose radial rows stay within this fraction of the hole size of its quadric
#: keeps radial degree 6 (:func:`follow` leaves it alone).
FOLLOW_RTOL = 1e-4
#: Roughness weight of the free row's fit (:func:`space.faired_lsq`, dimensionless).
#: Without it the row's poles in a tiny span between two close breaks (fitted jets:
#: a C0 break 1e-4 from another) are free, jump, and the cap ripples across the span
#: along a whole radial line (bumpy hole: 42 deg turn of the normal in 1e-4 of u).
#: 1e-8 .. 1e-6 give the same bench figures (bumpy fold 4.1 deg either way).
FOLLOW_FAIR = 1e-6


_EYE3 = np.eye(3)
_EYE3.flags.writeable = False


def _rows(q, nrm):
    """Linear conditions on the ten quadric coefficients, shape (3 k, 10).

    Coefficients ``(a_xx, a_yy, a_zz, a_xy, a_xz, a_yz, b_x, b_y, b_z, c)``
    with ``Q = a_xx x^2 + ... + 2 a_xy x y + ... + b . x + c``.
    """
    x, y, z = q.T
    k = x.size
    out = np.empty((10, 3, k))          # coefficient-major, written in place, transposed once
    out[:, 0] = x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, x, y, z, np.ones(k)
    t1 = cross(nrm, _EYE3[np.abs(nrm).argmin(axis=1)])
    t1 /= row_norms(t1)[:, None]
    t2 = cross(nrm, t1)
    x2, y2, z2 = 2 * x, 2 * y, 2 * z
    for r, t in ((1, t1), (2, t2)):     # t . grad of every coefficient's term
        a, b, c = t.T
        out[:, r] = (a * x2, b * y2, c * z2, a * y2 + b * x2, a * z2 + c * x2,
                     b * z2 + c * y2, a, b, c, np.zeros(k))
    return out.reshape(10, 3 * k).T


def fit_pole(pts, nrm, O, N, size, second=None):
    """Pole, normal and (L, M, R) on the quadric, else the height field, through the boundary.

    Where the boundary lies on no unique quadric (or the quadric gives no
    pole near O) and the boundary's second-order data ``second`` are given,
    the pole data come from the degree-6 height polynomial of
    :func:`pole_height.fit_pole` (a hole cut from a smooth non-quadric
    surface), if that fits the boundary.

    Parameters
    ----------
    pts, nrm : ndarray (k, 3), boundary points and unit neighbour normals
    O, N : ndarray (3,), first estimate of the pole and its unit normal (the pole is
        where the line ``O + h N`` meets the quadric); or O a function returning
        ``(O, N)`` (N None) or None: then the pole is the foot point of the boundary
        centroid on the quadric (:func:`_foot_point`; exact for the circle-arc pole
        on a sphere), and the function is called only where that point is unusable
        (the height field does not need the estimate either)
    size : float, hole size
    second : tuple or callable, optional
        :func:`pole_height.second_order` at the samples of ``pts`` (or a
        function returning it, called only when no quadric fits): enables
        the height-field fallback.

    Returns
    -------
    (O (3,), N (3,), (L, M, R), residual, model) or None: ``model`` is
    ``(A, b, c, centre, size)`` of the quadric or a :class:`pole_height.HeightField`
    (both taken by :func:`follow`); None when neither fits.
    """
    out = _fit_quadric(pts, nrm, O, N, size)
    if out is None and second is not None:
        out = pole_height.fit_pole(pts, nrm, size, second() if callable(second) else second)
    return out


def _fit_quadric(pts, nrm, O, N, size):
    """:func:`fit_pole` on the implicit quadric only (None where there is no usable one).

    ``O`` may be a function returning the first estimate ``(O, N)``: it is called only
    once the quadric passes ``QUADRIC_RTOL`` and ``QUADRIC_GAP``.
    """
    c = np.add.reduce(pts, axis=0) / len(pts)           # pts.mean(axis=0), bit for bit
    sv, vt = svd_thin(_rows((pts - c) / size, nrm))[1:]
    if not (sv[-1] <= QUADRIC_RTOL * sv[0] and sv[-1] <= QUADRIC_GAP * sv[-2]):
        return None
    a = vt[-1]
    A = np.array([[a[0], a[3], a[4]], [a[3], a[1], a[5]], [a[4], a[5], a[2]]])
    b, cc = a[6:9], a[9]
    foot = None
    if O is None or callable(O):
        n0 = nrm.sum(axis=0)
        foot = _foot_point(A, b, cc, n0 / max(norm(n0), 1e-300))
        if foot is None and O is None:
            return None
        if foot is None:
            O, N = O()
    if foot is None:
        g0 = (O - c) / size
        h = _nearest_root(A, b, cc, g0, N)
        if h is None or abs(h) > QUADRIC_MOVE:
            return None
        p = g0 + h * N
    else:
        p, N = foot
    grad = 2 * A @ p + b
    gn = norm(grad)
    if gn == 0:
        return None
    Nq = grad / gn * np.sign(grad @ N)
    X, Y, Nq = frame(Nq)
    P = np.empty((3, 2))
    P[:, 0], P[:, 1] = X, Y
    II = -2 * P.T @ A @ P / (grad @ Nq) / size           # back to model units
    return (c + size * p, Nq, (float(II[0, 0]), float(II[0, 1]), float(II[1, 1])),
            float(sv[-1] / sv[0]), (A, b, cc, c, size))


def _nearest_root(A, b, cc, g0, n):
    """Parameter h (float) of the point of the quadric nearest g0 on the line ``g0 + h n``
    (scaled coordinates), or None where the line misses it.

    ``Q(g0 + h n) = qa h^2 + qb h + qc``: the root of smaller magnitude
    (:func:`_smaller_root`, which :func:`_foot_point` calls per step).  Plain floats
    (three-vectors: no array overhead).
    """
    A = np.asarray(A, float).tolist()
    b, g0, n = (np.asarray(x, float).tolist() for x in (b, g0, n))
    An = [sum(A[i][j] * n[j] for j in range(3)) for i in range(3)]
    Ag = [sum(A[i][j] * g0[j] for j in range(3)) for i in range(3)]
    qa = sum(n[i] * An[i] for i in range(3))
    qb = 2 * sum(g0[i] * An[i] for i in range(3)) + sum(b[i] * n[i] for i in range(3))
    qc = sum(g0[i] * Ag[i] for i in range(3)) + sum(b[i] * g0[i] for i in range(3)) + float(cc)
    return _smaller_root(qa, qb, qc)


def _smaller_root(qa, qb, qc):
    """Root of smaller magnitude of ``qa h^2 + qb h + qc`` (floats), or None (no real root)."""
    if abs(qa) > 1e-14 * (abs(qb) + abs(qc)):
        disc = qb * qb - 4 * qa * qc
        if disc < 0:
            return None
        r = math.sqrt(disc)
        roots = ((-qb + r) / (2 * qa), (-qb - r) / (2 * qa))
        return roots[0] if abs(roots[0]) <= abs(roots[1]) else roots[1]
    if qb != 0:
        return -qc / qb
    return None


def _foot_point(A, b, cc, n0):
    """Foot point on the quadric of the boundary centroid (the origin of the scaled
    coordinates) and the direction to it, or None.

    The point p whose normal line passes through the centroid: p_k is where the line
    along n_k meets the quadric (:func:`_smaller_root`), n_(k+1) the unit gradient at
    p_k (oriented like the neighbours' mean normal n0), until n stops moving
    (``FOOT_NTOL``).  On a sphere this is the circle-arc pole (the line from the
    centre through the centroid), so no first estimate is needed there.  Plain floats:
    a step is a few dozen float operations.

    Returns
    -------
    (p (3,), n (3,)) or None when a line misses the quadric, the iteration does not
    settle in ``FOOT_STEPS``, or p is farther than ``FOOT_REACH`` from the centroid.
    """
    A = np.asarray(A, float).tolist()
    b = np.asarray(b, float).tolist()
    cc = float(cc)
    n = np.asarray(n0, float).tolist()
    m0 = list(n)
    for _ in range(FOOT_STEPS):
        An = [A[i][0] * n[0] + A[i][1] * n[1] + A[i][2] * n[2] for i in range(3)]
        h = _smaller_root(n[0] * An[0] + n[1] * An[1] + n[2] * An[2],
                          b[0] * n[0] + b[1] * n[1] + b[2] * n[2], cc)
        if h is None or abs(h) > FOOT_REACH:
            return None
        G = [2 * h * An[i] + b[i] for i in range(3)]           # grad Q at p = h n
        gn = math.sqrt(G[0] * G[0] + G[1] * G[1] + G[2] * G[2])
        if gn == 0:
            return None
        sg = 1.0 if G[0] * m0[0] + G[1] * m0[1] + G[2] * m0[2] >= 0 else -1.0
        n1 = [sg * g / gn for g in G]
        if max(abs(n1[0] - n[0]), abs(n1[1] - n[1]), abs(n1[2] - n[2])) <= FOOT_NTOL:
            return h * np.array(n), np.array(n)
        n = n1
    return None


def _distance_function(quad):
    """(signed distance and unit normal of points (..., 3), size) of a :func:`fit_pole` model.

    The function takes ``normals=False`` where only the distance is wanted (normal None).
    """
    if isinstance(quad, pole_height.HeightField):
        return quad.distance, quad.size
    A, b, cc, c, size = quad
    A2 = 2.0 * A

    bc = b[:, None]

    def dist(P, normals=True):                      # signed distance and unit gradient
        # component-major (3, k): the gradient by one (3, 3) x (3, k) product, the dot
        # products by nurbs.lean.dot3_cm (the (k, 3) x (3, 3) product and the two row
        # einsums took 1.7x as long on the ellipsoid hole's 2754 samples; the products
        # round differently in the last bit at some samples)
        shp = P.shape[:-1]
        g = ((P.reshape(-1, 3) - c) / size).T      # (3, k): a transposed view
        G = A2 @ g + bc
        Q = 0.5 * dot3_cm(g, G + bc) + cc                           # g A g + b g + c
        gn = np.sqrt(dot3_cm(G, G))
        return (size * Q / gn).reshape(shp), ((G / gn).T.reshape(shp + (3,)) if normals else None)
    return dist, size


def follow(rows, quad, knots):
    """Radial rows raised to degree 8 whose free row brings the cap onto its quadric.

    Degree elevation of the degree-6 rows keeps rows 0-4 (pole value and
    v-derivatives 0..4, so the pole's curvature behaviour and the quartic term
    of :mod:`quartic`) and rows 6-8 (boundary value and derivatives 0..2, so
    G0-G2); row 5 (a u-spline ``Y(u)``) is then moved by Gauss-Newton steps on
    the algebraic distance ``d = Q / |grad Q|`` of the surface at the rings
    ``FOLLOW_V``: at every u-sample the best move along the quadric normal
    ``n`` is ``x = sum_r B_5(v_r) d_r / sum_r B_5(v_r)^2`` (Bernstein B_5 of
    degree 8), and ``Y`` takes the weighted least-squares fit of ``-x n``
    (cyclic-banded normal equations of the periodic u-space, :func:`space.cyclic_lsq`,
    with a small roughness term ``int |Y'|^2 du``, :func:`space.faired_lsq`).  A hole cut from an
    ellipsoid: the cap follows the ellipsoid instead of the radial
    Hermite's own bulge.  With a height field (:mod:`pole_height`) rows 3
    and 4 first take the field's cubic and quartic terms at the pole
    (:func:`pole_height.match_pole`, normal parts only), before the check.
    The first step reuses the distances and normals of the check against
    ``FOLLOW_RTOL`` (degree elevation does not move the surface): one
    evaluation less; the step's data then differ by rounding only, which the
    weakly determined row 5 (Tikhonov ``1e-12``) turns into pole moves up to
    5e-7 on the ellipsoid hole (the surface moves 1.7e-8, every metric of
    ``bench/run.py`` is unchanged).  The distance after the step is the held
    cap's own (:func:`hermite.held_rows`) at the same samples: one more evaluation of
    the rows and of the distances alone (a height field's by
    :meth:`pole_height.HeightField.offsets`).  (It replaced the expansion of Q in the
    step's and the hold's moves of the samples, exact for a quadric, with the hold's
    move evaluated at the spans it reaches: 1.65M instructions against 0.7M on the
    ellipsoid hole; the figure is the report's ``quadric_distance`` alone.)

    Parameters
    ----------
    rows : ndarray (m, 7, 4), homogeneous radial Bezier rows with weights 1
    quad : the last item of :func:`fit_pole`'s result (quadric tuple or height field)
    knots : periodic degree-6 u-knots of the rows

    Returns
    -------
    rows (m, 9, 4) -- or the given rows (a height field: matched) when the cap is
    within ``FOLLOW_RTOL`` x size of the quadric already --, max |distance| at the
    samples before and after the free row's move (model units)
    """
    q, k = FOLLOW_DEGREE, FOLLOW_ROW
    m = rows.shape[0]
    Bu, cols = space.design_rows(knots, 6, space.sample_params(knots, 6, FOLLOW_PER_SPAN))
    # the samples of a span share its 7 poles: one (per-span x 7) x (7 x r 3) product a span
    Bs, cs = space._grouped_rows(Bu, cols) or (Bu[:, None, :], cols)
    nr = FOLLOW_V.size

    def surface(rows, Bv):                         # (s, r, 3) points at samples x rings
        # rings of poles (r, m, 3): np.tensordot(Bv, rows[:, :, :3], axes=(1, 1))'s own dot
        cols_v = np.dot(Bv, rows[:, :, :3].transpose(1, 0, 2).reshape(Bv.shape[1], -1))
        cols_v = cols_v.reshape(nr, m, 3).transpose(1, 0, 2).reshape(m, -1)   # (m, r * 3)
        return np.matmul(Bs, cols_v.take(cs, axis=0)).reshape(len(Bu), nr, 3)

    dist, size = _distance_function(quad)
    if isinstance(quad, pole_height.HeightField):
        # the field's pole terms first: the check and the step see the matched cap
        rows = pole_height.match_pole(elevate_v(rows, q), quad, quad.pole()[1])
    P = surface(rows, _bernstein(rows.shape[1] - 1))
    # distances (s, r) and normals (s, r, 3) at the samples: the check's, and the first
    # step's (degree elevation does not move the surface: the same to rounding)
    field = isinstance(quad, pole_height.HeightField)
    d, n = dist(P)
    before = float(np.abs(d).max())
    if before <= FOLLOW_RTOL * size:
        return rows, before, before
    up = elevate_v(rows, q)                 # a new array, unless rows had degree q already
    rows = up.copy() if up is rows else up
    bk = _bernstein(q)[:, k]
    w = np.sqrt(bk @ bk)
    for step in range(FOLLOW_STEPS):
        if step:
            P = P - bk[None, :, None] * Ys[:, None, :]
            d, n = dist(P)
        x = np.matmul((d * bk)[:, None, :], n)[:, 0]            # (s, 3): W x-hat n
        # (W N^T N + eps) y = N^T x: the cyclic-banded least squares of sqrt(W) N y = x / sqrt(W)
        y = space.faired_lsq(Bu * w, cols, x / w, m, knots, 6, FOLLOW_FAIR, 1e-12)
        rows[:, k, :3] -= y
        if step + 1 < FOLLOW_STEPS:
            # the samples move with row k alone: by -B_k(v_r) times the spline of y at u_s
            Ys = np.matmul(Bs, y.take(cs, axis=0)).reshape(len(Bu), 3)        # (s, 3)
    # the interior rows held in each hole corner's tangent plane (hermite.hold_corner_slopes)
    held = held_rows(rows, knots)[0]
    # the distance after the step: the held cap's own, at the same samples (one evaluation
    # of the rows and of the distances alone; a height field's by
    # pole_height.HeightField.offsets: no normals, no synthetic division)
    P = surface(held, _bernstein(q))
    after = float(np.maximum.reduce(np.abs(quad.offsets(P) if field else dist(P, False)[0]),
                                    axis=None))
    return held, before, after


@lru_cache(maxsize=None)
def _bernstein(q):
    """Bernstein polynomials of degree q at the rings ``FOLLOW_V``, (r, q + 1), read-only."""
    v = FOLLOW_V
    B = bernstein(q, v).T
    B.setflags(write=False)
    return B
