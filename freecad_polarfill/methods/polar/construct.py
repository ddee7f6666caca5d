"""Construction of a G2 polar NURBS surface (Shi 2013 §5, Fig. 5).

``D_v = alpha X + beta Y`` (eq. 6) and
``D_vv = (alpha^2 L + 2 alpha beta M + beta^2 R) N + xi X + phi Y`` (eq. 5)
are formed with the symbolic product of B-splines
(:func:`freecad_polarfill.nurbs.product.product`); rational ``alpha = a / w``,
``beta = b / w`` are handled on the homogeneous numerators over the common
denominator ``w^2``.  The three central rings come from
:func:`hermite.bezier_rows`.
"""
import math

import numpy as np

from ...errors import PolarFillError
from ...nurbs.curve import Curve
from ...nurbs.differential import cross  # noqa: F401 (construct.cross: used by the pole modules)
from ...nurbs.lean import (cholesky, eigvalsh, einsum, inv, lstsq, norm,  # noqa: F401
                           row_norms, solve, svd_thin, svd_values)  # (construct.*: used by the pole modules)
from ...nurbs.product import product
from ...nurbs.surface import Surface
from . import hermite, space


def cubic_alpha_beta(n=4):
    """Uniform periodic cubic ``alpha ~ cos``, ``beta ~ sin`` with n poles (§5).

    ``n = 4`` gives the paper's poles {0, 1, 0, -1} / {1, 0, -1, 0} (up to a
    quarter-period shift: alpha = {1, 0, -1, 0}, beta = {0, 1, 0, -1}); the
    poles are scaled so that ``alpha^2 + beta^2 = 1`` at the knots.
    """
    ang = 2 * np.pi * np.arange(n) / n
    scale = 6.0 / (4.0 + 2.0 * np.cos(2 * np.pi / n))
    knots = space.periodic_knots(np.arange(n) / n, np.ones(n, int), 3)
    # shift by one pole so that u = 0 sits at alpha = 1, beta = 0 (curve at knot 0
    # is the average (P_{-1} + 4 P_0 + P_1) / 6 of the poles around index 0 + 1)
    ang = np.roll(ang, 1)
    return (Curve(3, knots, scale * np.cos(ang), periodic=True),
            Curve(3, knots, scale * np.sin(ang), periodic=True))


def circle_alpha_beta():
    """Exact rational quadratic circle (9 poles, §5 / NURBS Book §7.5).

    Exact ``alpha = cos``, ``beta = sin`` of a parameter that is not the angle;
    the double knots make the surface only C1 across four radial lines.
    """
    r = np.sqrt(0.5)
    ang = np.pi / 4 * np.arange(8)
    rad = np.where(np.arange(8) % 2, 1 / r, 1.0)
    w = np.where(np.arange(8) % 2, r, 1.0)
    knots = space.periodic_knots([0, .25, .5, .75], [2, 2, 2, 2], 2)
    # periodic storage: pole 0 is the first one after the knot at 0; shift by one
    pts = np.roll(np.c_[rad * np.cos(ang), rad * np.sin(ang)], 1, axis=0)
    w = np.roll(w, 1)
    mk = lambda c: Curve(2, knots, c, weights=w, periodic=True)  # noqa: E731
    return mk(pts[:, 0]), mk(pts[:, 1])


def frame(normal, direction=None):
    """Orthonormal ``X, Y, N`` with X along ``direction`` projected into the plane."""
    N = np.asarray(normal, float)
    # |v| as sqrt(v . v): what np.linalg.norm computes for a vector, without its overhead
    if N.shape != (3,) or math.sqrt(N @ N) < 1e-300:
        raise PolarFillError(f"normal {normal!r} must be a non-zero 3-vector")
    N = N / math.sqrt(N @ N)
    d = None if direction is None else np.asarray(direction, float)
    if d is None or np.linalg.norm(d - (d @ N) * N) < 1e-9 * max(np.linalg.norm(d), 1e-300):
        if direction is not None:
            raise PolarFillError(f"direction {direction!r} is parallel to the normal;"
                                 " give a tangent direction")
        d = np.zeros(3)                                # np.eye(3)[argmin |N_i|]
        d[int(np.abs(N).argmin())] = 1.0
    X = d - (d @ N) * N
    X /= math.sqrt(X @ X)
    Y = np.array([N[1] * X[2] - N[2] * X[1], N[2] * X[0] - N[0] * X[2], N[0] * X[1] - N[1] * X[0]])
    return X, Y, N


def _scalar(c, name):
    if not isinstance(c, Curve) or c.dim != 1 or not c.periodic:
        raise PolarFillError(f"{name} must be a periodic scalar nurbs.Curve on [0, 1]")
    a, b = c.domain
    if abs(a) > 1e-12 or abs(b - 1) > 1e-12:
        raise PolarFillError(f"{name} has domain {c.domain}; reparameterize onto [0, 1]")
    return c


def _num(c, k):
    """Coordinate k of the homogeneous poles as a non-rational scalar curve."""
    return Curve(c.degree, c.knots, c.cpw[:, k], periodic=True)


def radial_derivatives(alpha, beta, X, Y, N, L, M, R, xi=None, phi=None):
    """Homogeneous pole data ``(w^2 P0-row weights, w^2 D_v, w^2 D_vv)`` (eqs. 5, 6).

    Returns
    -------
    knots : ndarray, degree : int, w2 : ndarray (m,), hv : (m, 3), hvv : (m, 3)
        ``D_v = hv / w2`` and ``D_vv = hvv / w2`` on the common space.
    """
    alpha, beta = _scalar(alpha, "alpha"), _scalar(beta, "beta")
    if alpha.degree != beta.degree or not np.allclose(alpha.knots, beta.knots) or \
            not np.allclose(alpha.weights, beta.weights):
        raise PolarFillError("alpha and beta must share degree, knots and weights")
    a, b, w = _num(alpha, 0), _num(beta, 0), _num(alpha, 1)
    terms = {"ww": product(w, w), "aw": product(a, w), "bw": product(b, w),
             "aa": product(a, a), "ab": product(a, b), "bb": product(b, b)}
    for name, f in (("xi", xi), ("phi", phi)):
        if f is not None:
            terms[name] = product(terms["ww"], _scalar(f, name))
    knots, deg = space.common_space(list(terms.values()))
    c = {k: space.represent(v, knots, deg)[:, 0] for k, v in terms.items()}
    hv = np.outer(c["aw"], X) + np.outer(c["bw"], Y)
    hvv = np.outer(L * c["aa"] + 2 * M * c["ab"] + R * c["bb"], N)
    if "xi" in c:
        hvv += np.outer(c["xi"], X)
    if "phi" in c:
        hvv += np.outer(c["phi"], Y)
    return knots, deg, c["ww"], hv, hvv


def polar_surface(P0, N, X=None, Y=None, alpha=None, beta=None, L=0.0, M=0.0, R=0.0,
                  xi=None, phi=None, radius=1.0, radial_degree=3):
    """G2 polar surface from pole data (Shi 2013 §5).

    Parameters
    ----------
    P0, N : array_like, shape (3,)
        Pole and normal.
    X, Y : array_like, shape (3,), optional
        Tangent frame (default: orthonormal, X arbitrary).  For a non-orthonormal
        frame L, M, R are the scalars of eq. (5) in that frame.
    alpha, beta : Curve, optional
        Periodic scalar curves on [0, 1] with the same knots and weights
        (default :func:`cubic_alpha_beta`); ``D_v = radius (alpha X + beta Y)``.
    L, M, R : float
        Second fundamental form at the pole in the frame (X, Y): normal
        curvature k(X) = L (orthonormal frame), sign positive towards N.
    xi, phi : Curve, optional
        Free tangential part of D_vv (eq. 4), scalar periodic.
    radius : float
    radial_degree : int >= 3

    Returns
    -------
    Surface : degree (2 p, radial_degree), periodic in u, pole at v = 0
    """
    P0 = np.asarray(P0, float)
    if X is None or Y is None:
        X, Y, N = frame(N)
    N = np.asarray(N, float) / np.linalg.norm(N)
    X, Y = radius * np.asarray(X, float), radius * np.asarray(Y, float)
    if abs(np.cross(X, Y) @ N) < 1e-12 * np.linalg.norm(X) * np.linalg.norm(Y):
        raise PolarFillError("X and Y must be independent tangent vectors at the pole")
    if alpha is None:
        alpha, beta = cubic_alpha_beta()
    knots, deg, w2, hv, hvv = radial_derivatives(alpha, beta, X, Y, N, L, M, R, xi, phi)
    hvv *= radius ** 2          # eq. (5) in the scaled frame (radius X, radius Y)
    h0 = np.c_[np.outer(w2, P0), w2]
    z = np.zeros((w2.size, 1))
    rows = hermite.bezier_rows((h0, np.c_[hv, z], np.c_[hvv, z]), None, radial_degree)
    rational = alpha.rational
    return Surface.from_homogeneous(deg, radial_degree, knots,
                                    hermite.bezier_knots(radial_degree), rows,
                                    rational=rational, periodic_u=True)
