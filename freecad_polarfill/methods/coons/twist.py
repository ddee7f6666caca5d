"""The tangential part of a twist change, spread over the whole field (before §7.2 step 3).

Yang §7.2 imposes a corner's averaged twist ``T`` on a cross derivative ``X`` by
moving the pole next to the end (eq. 13) over a first span shortened by knot
insertion until the tangent planes along the edge are kept within the budget.
The whole change ``dT = T - X'(0)`` then happens over that short span: the
patch's ``S_u`` next to the *other* edge at the corner changes by ``-dT H_1(v)``
(Coons blend ``H_1``) across a strip of the span's width, a fold of the patch
there (a sphere triangle at epsilon = 0.01 deg turned 4.7 deg within 2.5e-4 of
an edge) that the angle along ``X``'s own edge does not see.

Here the part of ``dT`` in the 4D tangent space at the end,
``dT_t = c_0 P(0) + c_1 H'(0) + c_2 H(0)`` (least squares; ``P`` a field transversal
to the edge ``H`` in the same tangent planes: the half's field for a boundary
cross derivative, ``X`` itself for an inner one), is added first as

    M(t) = s(t) (c_0 P(t) + c_1 H'(t) + c_2 H(t)),   s = t (1 - t)^2  (end 0),
                                                     s = -t^2 (1 - t) (end 1),

which lies in the tangent 3-space at every t (the planes ``span(C', X)`` are
kept), keeps both end values and the other end's derivative, and has
``M'(end) = dT_t``.  Only the rest (the normal part: zero where the two
neighbours' second fundamental forms agree at the corner) is left to the
knot insertion.  ``M`` is put into ``X``'s own space by collocation at its
Greville points (:mod:`.space`; the product's degree would be p + 3): exact up
to the approximation error, which the whole-field angle check of
:func:`compat.impose_batch` bounds.

At a flat corner (a singular patch corner) the twist sets the tangent planes
next to the corner by itself; :func:`limit_terms`, :func:`limit_angle` and
:func:`balance_singular` give those limit planes and the twist that splits
their deviation between the two edges (:func:`fill.singular_twists`).
"""
import numpy as np
from scipy.interpolate import BSpline

from . import space
from .spline4 import insert


def end_derivative(p, U, P, end):
    """``X'(end)`` from the poles (NURBS Book eq. 3.7), shape (4,)."""
    if end == 0:
        return p / (U[p + 1] - U[0]) * (P[1] - P[0])
    return p / (U[-1] - U[-p - 2]) * (P[-1] - P[-2])


def _blend(t, end):
    """``s(t)`` of the module docstring on [0, 1], shape (m,)."""
    return t * (1.0 - t) ** 2 if end == 0 else -t * t * (1.0 - t)


#: Refinements (a knot at the middle of every span) allowed to bring the collocated ``M``
#: within its share of the budget; beyond that the field keeps Yang's plain step 3.
SPREAD_REFINE_MAX = 3
#: Sine of the angle between a field and its edge at an end below which the end is a
#: flat (singular) corner, where the tangential change is not spread (:func:`_singular`).
SPREAD_MIN_SINE = 0.1
#: Share of the angle budget the collocation error of ``M`` may use.
SPREAD_SHARE = 0.3


def split_tangential(B, v):
    """Coefficients ``c`` (3,) with ``v - B c`` normal to the tangent plane in 3D.

    ``B = [P, H', H]`` (4, 3) at a point ``H`` (4D).  In 3D
    (``to3(H, y) = (y_xyz - y_w x) / w``, which maps ``H`` to 0) the plane is
    spanned by the images of ``P`` and ``H'``: ``(c_0, c_1)`` is the orthogonal
    projection of ``to3(H, v)`` onto it, so the rest's image is the plane-normal
    part only.  ``c_2 = 0``: the rest keeps ``v``'s weight part (a multiple of
    ``H``, invisible in 3D at the corner), which Yang's step 3 imposes with the
    weight restriction of eq. 14-16 (spread over the field it would change the
    weights of every pole; for a non-rational hole ``P_w = H'_w = 0``: the
    weights stay 1).
    """
    H = B[:, 2]
    x, w = H[:3] / H[3], H[3]
    img = (B[:3, :2] - np.outer(x, B[3, :2])) / w
    ab, *_ = np.linalg.lstsq(img, (v[:3] - v[3] * x) / w, rcond=None)
    return np.array([ab[0], ab[1], 0.0])


def tangential_change(planes, p, U, P, T, end):
    """Poles (n, 4) of ``M`` in the space ``S(p, U)`` of the field, and ``dT_t``.

    Parameters
    ----------
    planes : compat._Planes
        Edge ``H``, its hodograph and the transversal field ``P`` (``planes.basis``).
    p : int
    U : ndarray (n + p + 1,)
        Clamped on [0, 1].
    P : ndarray (n, 4)
        The field's current poles.
    T : ndarray (4,)
        Twist wanted at ``end``.
    end : {0, 1}

    Returns
    -------
    ndarray (n, 4)
        ``M``'s poles, those of both end values and of the other end's
        derivative set to 0 (those ends stay exact).
    ndarray (4,)
        The tangential part of ``T - X'(end)`` that ``M`` carries.
    """
    te = np.array([U[0] if end == 0 else U[-1]])
    dT = np.asarray(T, float) - end_derivative(p, U, P, end)
    B = np.stack([planes.basis(te)[0], planes.tangent(te)[0], planes.edge(te)[0]], axis=1)
    c = split_tangential(B, dT)
    sp = space.space_of(p, U)
    g = sp.greville
    vals = _blend(g, end)[:, None] * (planes.basis(g) * c[0] + planes.tangent(g) * c[1]
                                      + planes.edge(g) * c[2])
    M = sp.solve(vals)
    M[[0, -1]] = 0.0
    M[-2 if end == 0 else 1] = 0.0
    return M, B @ c


def _singular(planes, p, U, PR, end):
    """Whether the field is (nearly) tangent to the edge at ``end`` (a flat corner).

    There the patch corner is a singular point and the planes next to it are
    spanned by ``X'``'s transversal part: a tangential change of ``X'`` spread
    over the field is then of the size of the field itself near the corner
    (it folded the capsule's patches); Yang's step 3 alone is used.
    """
    te = np.array([U[0] if end == 0 else U[-1]])
    h, d = planes.edge(te)[0], planes.tangent(te)[0]
    x = PR[0 if end == 0 else -1, 4:]
    a, b = (y[:3] - y[3] * h[:3] / h[3] for y in (d, x))
    return np.linalg.norm(np.cross(a, b)) <= SPREAD_MIN_SINE * np.linalg.norm(a) * np.linalg.norm(b)


def refine_mid(p, U, PR):
    """A knot at the middle of every knot span (Boehm, :func:`spline4.insert`)."""
    br = np.unique(U)
    for u in 0.5 * (br[:-1] + br[1:]):
        U, PR = insert(p, U, PR, u)
    return U, PR


def spread_end(planes, p, U, PR, T, end, budget, angles):
    """``PR`` with ``M`` added (:func:`tangential_change`), refined until it keeps the planes.

    Parameters
    ----------
    planes : compat._Planes
    p : int
    U : ndarray
    PR : ndarray (n, 8)
        New poles and, beside them, the exact field's.
    T : ndarray (4,)
    end : {0, 1}
    budget : float
        Degrees; ``M``'s collocation error may tilt the planes by
        ``SPREAD_SHARE * budget`` at :func:`whole_field_points`.
    angles : callable
        :func:`compat.angles`.

    Returns
    -------
    (U, PR, refinements) or None
        None when :data:`SPREAD_REFINE_MAX` refinements did not do.
    """
    if _singular(planes, p, U, PR, end):
        return None
    for k in range(SPREAD_REFINE_MAX + 1):
        M, _ = tangential_change(planes, p, U, PR[:, :4], T, end)
        Q = PR.copy()
        Q[:, :4] += M
        t = whole_field_points(p, U)
        if float(angles(*planes.samples(p, U, Q, t)).max()) <= SPREAD_SHARE * budget:
            return U, Q, k
        U, PR = refine_mid(p, U, PR)
    return None


def whole_field_points(p, U, per_span=4):
    """Check abscissae: ``per_span`` interior points of every knot span, shape (m,)."""
    br = np.unique(U)
    f = (np.arange(per_span) + 0.5) / per_span
    return (br[:-1, None] + np.diff(br)[:, None] * f[None, :]).ravel()


def field(p, U, PR):
    """scipy evaluator of the ``(n, 8)`` new-and-exact pole pairs."""
    return BSpline.construct_fast(U, PR, p)


# -- flat (singular) patch corners: the twist sets the planes next to the corner ---------
def limit_terms(jets, x0):
    """The limit normal of the planes ``span(H', X)`` at a flat corner, as ``K + g x tau``.

    At a flat corner (``mu_0 = 0``, :mod:`.compat`) the field is tangent to the
    edge at t = 0: with ``g(t) = to3(H, H')`` and ``f(t) = to3(H, X)``,
    ``g(0) x f(0) = 0`` and the normal ``g x f = t (g' x f + g x f')(0) + O(t^2)``.
    Its direction as t -> 0+ is set by the twist ``T = X'(0)``:
    ``f'(0) = tau + c`` with ``tau = to3(H(0), T)`` (linear in T) and
    ``c = -(X_w x' + f(0) H'_w) / w`` (quotient rule of ``to3``), so the limit
    normal is ``K + g(0) x tau``, ``K = g'(0) x f(0) + g(0) x c``.  Unlike at a
    regular corner no knot insertion shrinks its deviation (Yang §7.2 assumes
    a transversal ``X(0)``).

    Parameters
    ----------
    jets : ndarray (3, 4)
        ``H(0), H'(0), H''(0)`` of the 4D edge.
    x0 : ndarray (4,)
        ``X(0)``.

    Returns
    -------
    K, g : ndarray (3,)
    """
    H0, H1, H2 = jets
    w, x = H0[3], H0[:3] / H0[3]
    g = (H1[:3] - H1[3] * x) / w
    g1 = (H2[:3] - H2[3] * x - H1[3] * g) / w - g * H1[3] / w
    f0 = (x0[:3] - x0[3] * x) / w
    c = -(x0[3] * g + f0 * H1[3]) / w
    return np.cross(g1, f0) + np.cross(g, c), g


def _tau(jets, T):
    """``to3(H(0), T)``, shape (3,)."""
    H0 = jets[0]
    return (T[:3] - T[3] * H0[:3] / H0[3]) / H0[3]


def limit_angle(jets, x0, own, T):
    """Degrees between the limit planes (:func:`limit_terms`) with twist T and with ``own``.

    ``own`` is the field's own ``X'(0)`` (its planes are the neighbour's).
    """
    K, g = limit_terms(jets, x0)
    a, b = K + np.cross(g, _tau(jets, T)), K + np.cross(g, _tau(jets, own))
    return float(np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b)))


def balance_singular(ends, T):
    """Twist at a flat corner whose normal part splits the two fields' limit deviations.

    For each field ``x`` of the two edges at the corner take the frame
    ``e = g / |g|`` (:func:`limit_terms`), ``n`` the limit normal with its own
    twist, ``m = n x e`` (in its plane, into the patch).  With
    ``tau = to3(H(0), T)`` the limit normal is ``N = K + |g| (tau_m n - tau_n m)``:
    the twist's normal part ``tau_n`` tilts the plane, its part ``tau_m`` opens
    it.  ``N . m = -|g| (tau_n - r_x)`` vanishes at the field's own
    ``r_x``, and ``N . n = D_x`` is set by ``tau_m`` (kept), so the deviation is
    ``atan(k_x |tau_n - r_x|)``, ``k_x = |g_x| / D_x``.  The two are equal (the
    smallest largest one) at ``tau_n = (k_a r_a + k_b r_b) / (k_a + k_b)``, where
    ``tan theta* = k_a k_b |r_a - r_b| / (k_a + k_b)``: zero only where the two
    neighbours' normal curvatures along the edge agree at the corner (Yang
    §7.2's compatible data; :func:`prepare.curvature_jumps`).

    Parameters
    ----------
    ends : sequence of two (ndarray (3, 4), ndarray (4,), ndarray (4,))
        ``(jets, X(0), own X'(0))`` of the two fields at the corner (same ``H(0)``).
    T : ndarray (4,)
        The averaged (weight-restricted) twist; only its xyz part changes.

    Returns
    -------
    ndarray (4,)
        The balanced twist (``T`` itself where a plane is flipped, ``D_x <= 0``).
    float
        ``theta*`` in degrees (180 where flipped).
    """
    rows = []
    for jets, x0, own in ends:
        K, g = limit_terms(jets, x0)
        n = K + np.cross(g, _tau(jets, own))
        n /= np.linalg.norm(n)
        m = np.cross(n, g / np.linalg.norm(g))
        tau = _tau(jets, T)
        N = K + np.cross(g, tau)
        rows.append((np.linalg.norm(g) / (N @ n), tau @ n + (N @ m) / np.linalg.norm(g), n))
    (ka, ra, na), (kb, rb, nb) = rows
    if min(ka, kb) <= 0.0:
        return np.asarray(T, float), 180.0
    rb *= np.sign(na @ nb)                           # in the first field's tau_n
    H0 = ends[0][0][0]
    shift = (ka * ra + kb * rb) / (ka + kb) - _tau(ends[0][0], T) @ na
    out = np.array(T, dtype=float)
    out[:3] += shift * H0[3] * na
    return out, float(np.degrees(np.arctan(ka * kb * abs(ra - rb) / (ka + kb))))
