"""Pole, normal and curvatures from an implicit quadric fitted to the boundary jets.

Where a hole was cut from a quadric (sphere, ellipsoid, cylinder, cone ...),
the loop's points and the neighbours' normals determine that quadric
``Q(x) = x^T A x + b . x + c = 0``: ``Q(p_i) = 0`` and ``grad Q(p_i) . t = 0``
for two tangents ``t`` of every sample are linear and homogeneous in the ten
coefficients, so the quadric is the right singular vector of the smallest
singular value.  The pole is where the line ``c + h N`` (the first estimate)
meets it; the normal is ``grad Q / |grad Q|`` there and the second
fundamental form in the frame (X, Y) is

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
from math import comb

import numpy as np

from . import pole_height, space
from .construct import frame
from .hermite import elevate_v
from .join import cross

#: Largest relative residual (smallest / largest singular value) of a usable quadric.
QUADRIC_RTOL = 1e-6
#: Largest ratio smallest / second smallest singular value of a unique quadric.
QUADRIC_GAP = 1e-3
#: Largest move of the pole from the first estimate, as a fraction of the hole size.
QUADRIC_MOVE = 0.1
#: Radial degree of a cap that follows its quadric, its free row and the sample rings.
FOLLOW_DEGREE, FOLLOW_ROW = 8, 5
FOLLOW_V = np.linspace(0.1, 0.9, 9)
#: u-samples per span of the follow fit (Gauss points).
FOLLOW_PER_SPAN = 3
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


def _rows(q, nrm):
    """Linear conditions on the ten quadric coefficients, shape (3 k, 10).

    Coefficients ``(a_xx, a_yy, a_zz, a_xy, a_xz, a_yz, b_x, b_y, b_z, c)``
    with ``Q = a_xx x^2 + ... + 2 a_xy x y + ... + b . x + c``.
    """
    x, y, z = q.T
    k = x.size
    val = np.stack([x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, x, y, z,
                    np.ones(k)], axis=1)
    t1 = cross(nrm, np.eye(3)[np.argmin(np.abs(nrm), axis=1)])
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = cross(nrm, t1)
    x2, y2, z2 = 2 * x, 2 * y, 2 * z

    def along(t):                       # t . grad of every coefficient's term, (k, 10)
        a, b, c = t.T
        return np.stack([a * x2, b * y2, c * z2, a * y2 + b * x2, a * z2 + c * x2,
                         b * z2 + c * y2, a, b, c, np.zeros(k)], axis=1)
    return np.vstack([val, along(t1), along(t2)])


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
    O, N : ndarray (3,), first estimate of the pole and its unit normal; or O a
        function returning ``(O, N)`` (N None), called only when a quadric fits
        (the height field does not need the estimate)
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
    c = pts.mean(axis=0)
    sv, vt = np.linalg.svd(_rows((pts - c) / size, nrm), full_matrices=False)[1:]
    if not (sv[-1] <= QUADRIC_RTOL * sv[0] and sv[-1] <= QUADRIC_GAP * sv[-2]):
        return None
    if callable(O):
        O, N = O()
    a = vt[-1]
    A = np.array([[a[0], a[3], a[4]], [a[3], a[1], a[5]], [a[4], a[5], a[2]]])
    b, cc = a[6:9], a[9]
    g0 = (O - c) / size                    # Q(g0 + h N) = qa h^2 + qb h + qc
    qa, qb, qc = N @ A @ N, 2 * g0 @ A @ N + b @ N, g0 @ A @ g0 + b @ g0 + cc
    if abs(qa) > 1e-14 * (abs(qb) + abs(qc)):
        disc = qb * qb - 4 * qa * qc
        if disc < 0:
            return None
        roots = (-qb + np.array([1.0, -1.0]) * np.sqrt(disc)) / (2 * qa)
    elif abs(qb) > 0:
        roots = np.array([-qc / qb])
    else:
        return None
    h = roots[np.argmin(np.abs(roots))]
    if abs(h) > QUADRIC_MOVE:
        return None
    p = g0 + h * N
    grad = 2 * A @ p + b
    gn = np.linalg.norm(grad)
    if gn == 0:
        return None
    Nq = grad / gn * np.sign(grad @ N)
    X, Y, Nq = frame(Nq)
    P = np.stack([X, Y], axis=1)
    II = -2 * P.T @ A @ P / (grad @ Nq) / size           # back to model units
    return (c + size * p, Nq, (float(II[0, 0]), float(II[0, 1]), float(II[1, 1])),
            float(sv[-1] / sv[0]), (A, b, cc, c, size))


def _distance_function(quad):
    """(signed distance and unit normal of points (..., 3), size) of a :func:`fit_pole` model.

    The function takes ``normals=False`` where only the distance is wanted (normal None).
    """
    if isinstance(quad, pole_height.HeightField):
        return quad.distance, quad.size
    A, b, cc, c, size = quad

    def dist(P, normals=True):                     # signed distance and unit gradient
        g = (P - c) / size
        G = 2 * g @ A + b
        Q = 0.5 * np.einsum("...i,...i->...", g, G + b) + cc      # g A g + b g + c
        gn = np.linalg.norm(G, axis=-1)
        return size * Q / gn, (G / gn[..., None] if normals else None)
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
    (:func:`pole_height.match_pole`, normal parts only).  On a quadric the
    first step reuses the distances and normals of the check against
    ``FOLLOW_RTOL`` (degree elevation does not move the surface): one
    evaluation less; the step's data then differ by rounding only, which the
    weakly determined row 5 (Tikhonov ``1e-12``) turns into pole moves up to
    5e-7 on the ellipsoid hole (the surface moves 1.7e-8, every metric of
    ``bench/run.py`` is unchanged).

    Parameters
    ----------
    rows : ndarray (m, 7, 4), homogeneous radial Bezier rows with weights 1
    quad : the last item of :func:`fit_pole`'s result (quadric tuple or height field)
    knots : periodic degree-6 u-knots of the rows

    Returns
    -------
    rows (m, 9, 4) -- or the given rows when the cap is within ``FOLLOW_RTOL`` x
    size of the quadric already --, max |distance| at the samples before and
    after (model units)
    """
    q, k = FOLLOW_DEGREE, FOLLOW_ROW
    v = FOLLOW_V
    m = rows.shape[0]
    Bu, cols = space.design_rows(knots, 6, space.sample_params(knots, 6, FOLLOW_PER_SPAN))
    # the samples of a span share its 7 poles: one (per-span x 7) x (7 x r 3) product a span
    Bs, cs = space._grouped_rows(Bu, cols) or (Bu[:, None, :], cols)

    def bernstein(q):
        return np.array([comb(q, i) * v ** i * (1 - v) ** (q - i) for i in range(q + 1)]).T

    def surface(rows, Bv):                         # (s, r, 3) points at samples x rings
        cols_v = (Bv @ rows[:, :, :3]).reshape(m, -1)             # (m, r * 3): rings of poles
        return np.matmul(Bs, cols_v[cs]).reshape(len(Bu), len(v), 3)

    dist, size = _distance_function(quad)

    field = isinstance(quad, pole_height.HeightField)
    # a quadric's first step sees the same surface (degree elevation keeps it): its
    # distances and normals at the samples are those of the rows as given, to rounding
    first = dist(surface(rows, bernstein(rows.shape[1] - 1)), not field)
    before = float(np.abs(first[0]).max())
    if before <= FOLLOW_RTOL * size:
        return rows, before, before
    rows = elevate_v(rows, q).copy()
    if field:
        rows = pole_height.match_pole(rows, quad, quad.pole()[1])
    Bv = bernstein(q)
    bk = Bv[:, k]
    w = np.sqrt(bk @ bk)
    for step in range(FOLLOW_STEPS):
        # distances (s, r) and normals (s, r, 3) at the samples
        d, n = first if step == 0 and not field else dist(surface(rows, Bv))
        x = np.matmul((d * bk)[:, None, :], n)[:, 0]            # (s, 3): W x-hat n
        # (W N^T N + eps) y = N^T x: the cyclic-banded least squares of sqrt(W) N y = x / sqrt(W)
        rows[:, k, :3] -= space.faired_lsq(Bu * w, cols, x / w, m, knots, 6, FOLLOW_FAIR, 1e-12)
    after = float(np.abs(dist(surface(rows, Bv), False)[0]).max())
    return rows, before, after
