"""Closest points on a kernel surface: start grid, Gauss-Newton and projected Newton.

The sampling half of the metrics (DESIGN.md "Quality metrics"): each edge
sample is located on a surface by its closest point.  Parameter boxes clamp
(open directions) or wrap (periodic, or closed and spanned whole).  No FreeCAD
here.
"""
import numpy as np

from .analysis_geometry import net_points, net_size, partials, rowdot
from .nurbs.tolerances import DERIVATIVE_RTOL, POINT_TOL

#: Gauss-Newton iterations of the closest-point projection.
PROJECT_ITERATIONS = 12
#: Iteration cap of the Newton closest-point projection (:func:`closest_points`).
NEWTON_ITERATIONS = 30
#: Largest Newton step, as a fraction of the box's span per direction.
NEWTON_MAX_STEP = 0.125


def _wrap(x, domain, periodic):
    a, b = domain
    return a + np.mod(x - a, b - a) if periodic else np.clip(x, a, b)


def project(surface, pts, uv0):
    """Closest points on a surface by damped Gauss-Newton from ``uv0``.

    Parameters
    ----------
    surface : nurbs.Surface
    pts : ndarray, shape (m, 3)
    uv0 : ndarray, shape (m, 2)
        Starting parameters.

    Returns
    -------
    ndarray, shape (m, 2)
        Parameters, clamped to the domain (wrapped if periodic).
    """
    uv = uv0.astype(float).copy()
    pu, pv = getattr(surface, "periodic_u", False), getattr(surface, "periodic_v", False)
    for _ in range(PROJECT_ITERATIONS):
        d = surface.derivatives(uv[:, 0], uv[:, 1], 1)
        r = d[:, 0, 0] - pts
        su, sv = d[:, 1, 0], d[:, 0, 1]
        a11, a12, a22 = (rowdot(x, y) for x, y in ((su, su), (su, sv), (sv, sv)))
        g1, g2 = rowdot(su, r), rowdot(sv, r)
        lam = 1e-12 * (a11 + a22) + 1e-300
        a11, a22 = a11 + lam, a22 + lam
        det = a11 * a22 - a12 * a12
        uv[:, 0] -= (a22 * g1 - a12 * g2) / det
        uv[:, 1] -= (a11 * g2 - a12 * g1) / det
        uv[:, 0] = _wrap(uv[:, 0], surface.domain_u, pu)
        uv[:, 1] = _wrap(uv[:, 1], surface.domain_v, pv)
    return uv


def closed_directions(surface):
    """(closed_u, closed_v): periodic, or clamped with first and last pole rows equal
    within ``POINT_TOL`` times the net's size (then the sides ``u0``, ``u1`` coincide)."""
    pts = net_points(surface)
    tol = POINT_TOL * net_size(surface)
    same_u = np.max(np.abs(pts[0] - pts[-1])) <= tol
    same_v = np.max(np.abs(pts[:, 0] - pts[:, -1])) <= tol
    return np.array([getattr(surface, "periodic_u", False) or same_u,
                     getattr(surface, "periodic_v", False) or same_v])


def parameter_box(surface, box):
    """(lo, hi, wrap) arrays, each shape (2,), of a parameter box (default the domain).

    ``wrap``: the direction is periodic (always the full period, as OCC does),
    or closed (:func:`closed_directions`) and the box spans its whole domain.
    """
    per = np.array([getattr(surface, "periodic_u", False), getattr(surface, "periodic_v", False)])
    dom = np.array([*surface.domain_u, *surface.domain_v], float)
    b = dom if box is None else np.clip(np.asarray(box, float), dom[[0, 0, 2, 2]],
                                        dom[[1, 1, 3, 3]])
    b = np.where(np.repeat(per, 2), dom, b)
    full = (b[[0, 2]] == dom[[0, 2]]) & (b[[1, 3]] == dom[[1, 3]])
    return b[[0, 2]], b[[1, 3]], per | (full & closed_directions(surface))


def grid_start(surface, pts, box=None, n=(33, 33), centres=False):
    """Nearest point of an ``n[0] x n[1]`` uniform parameter grid, as starting parameters.

    Parameters
    ----------
    surface : nurbs.Surface
    pts : ndarray, shape (m, 3)
    box : (u0, u1, v0, v1), optional
        Parameter box searched (default the domain; periodic directions the domain).
    n : (int, int)
        Grid points per direction.
    centres : bool
        False: the grid includes the sides (exact starts at corners, where the
        normal is undefined); True: cell centres, never on a side (a start
        away from a pole, which is stationary for every point).

    Returns
    -------
    ndarray, shape (m, 2)
    """
    lo, hi, _ = parameter_box(surface, box)
    cu, cv = ((np.arange(k) + 0.5) / k if centres else np.linspace(0.0, 1.0, k) for k in n)
    gu, gv = np.meshgrid(lo[0] + cu * (hi[0] - lo[0]), lo[1] + cv * (hi[1] - lo[1]), indexing="ij")
    uv = np.column_stack([gu.ravel(), gv.ravel()])
    q = surface.derivatives(uv[:, 0], uv[:, 1], 0)[:, 0, 0]
    # |p - q|^2 = |p|^2 - 2 p.q + |q|^2; |p|^2 does not change the argmin
    near = np.argmin(rowdot(q, q)[None, :] - 2.0 * pts @ q.T, axis=1)
    return uv[near]


def partial_scale(surface):
    """Typical ``|S_u|, |S_v|``, shape (2,): control-net size over the parameter spans."""
    lo, hi, _ = parameter_box(surface, None)
    return net_size(surface) / (hi - lo)


def closest_points(surface, pts, uv0, box=None, tol=None):
    """Closest points on a surface patch by projected Newton iteration.

    Minimises ``f(u, v) = |S(u, v) - p|^2 / 2`` over the box: Newton step with
    the exact Hessian ``[S_i . S_j + r . S_ij]`` (Gauss-Newton ``S_i . S_j``
    where that is not positive definite), a parameter held at a bound of a
    non-periodic direction while the gradient pushes it out (then a 1-D Newton
    step in the other one), periodic and closed directions wrapped.  Converged where the
    tangential residual of every free parameter is small,
    ``|r . S_i| <= tol |S_i|`` (``r = S - p``), checked at the returned point;
    not converged at a singular point (a first partial below
    ``DERIVATIVE_RTOL`` times :func:`partial_scale`, e.g. a pole, which is
    stationary for every point) farther than ``POINT_TOL`` times the net's
    size from ``p``.

    Parameters
    ----------
    surface : nurbs.Surface
    pts : ndarray, shape (m, 3)
    uv0 : ndarray, shape (m, 2)
        Start (e.g. :func:`grid_start`).
    box : (u0, u1, v0, v1), optional
        Parameter box (default the domain).
    tol : float, optional
        Length tolerance; default ``POINT_TOL`` times the control net's size.

    Returns
    -------
    uv : ndarray, shape (m, 2)
    converged : ndarray of bool, shape (m,)
    """
    pts = np.asarray(pts, float)
    lo, hi, per = parameter_box(surface, box)
    span = hi - lo
    tol = POINT_TOL * net_size(surface) if tol is None else float(tol)
    flat = (DERIVATIVE_RTOL * partial_scale(surface)) ** 2, POINT_TOL * net_size(surface)
    uv = _wrap_box(np.asarray(uv0, float).copy(), lo, hi, per)
    done = np.zeros(len(pts), bool)
    for _ in range(NEWTON_ITERATIONS):
        idx = np.flatnonzero(~done)
        if idx.size == 0:
            break
        step, conv = _newton_step(surface, pts[idx], uv[idx], lo, hi, per, tol, flat)
        done[idx[conv]] = True
        step = np.clip(step, -NEWTON_MAX_STEP * span, NEWTON_MAX_STEP * span)
        move = idx[~conv]
        uv[move] = _wrap_box(uv[move] - step[~conv], lo, hi, per)
    return uv, done


def _wrap_box(uv, lo, hi, per):
    """Clamp (non-periodic) or wrap (periodic) parameters (m, 2) into the box."""
    wrapped = lo + np.mod(uv - lo, hi - lo)
    return np.where(per, wrapped, np.clip(uv, lo, hi))


def _newton_step(surface, pts, uv, lo, hi, per, tol, flat):
    """Step (m, 2) to subtract and convergence flags (m,) of :func:`closest_points`."""
    d = surface.derivatives(uv[:, 0], uv[:, 1], 2)
    r = d[:, 0, 0] - pts
    su, sv, suu, suv, svv = partials(d)
    g = np.column_stack([rowdot(su, r), rowdot(sv, r)])
    j11, j12, j22 = rowdot(su, su), rowdot(su, sv), rowdot(sv, sv)
    h11, h12, h22 = j11 + rowdot(r, suu), j12 + rowdot(r, suv), j22 + rowdot(r, svv)
    indef = ~((h11 > 0) & (h22 > 0) & (h11 * h22 - h12 * h12 > 0))
    h11, h12, h22 = (np.where(indef, a, b) for a, b in ((j11, h11), (j12, h12), (j22, h22)))
    held = ~per & (((uv <= lo) & (g > 0)) | ((uv >= hi) & (g < 0)))
    norms = np.sqrt(np.column_stack([j11, j22]))
    conv = np.all(held | (np.abs(g) <= tol * norms), axis=1)
    singular = (j11 <= flat[0][0]) | (j22 <= flat[0][1])
    conv &= ~singular | (np.linalg.norm(r, axis=1) <= flat[1])
    return _solve_step(g, h11, h12, h22, j11 + j22, held), conv


def _solve_step(g, h11, h12, h22, trace, held):
    """Newton step (m, 2) from gradient ``g`` (m, 2) and Hessian entries (m,), damped by
    ``1e-14 * trace``; 1-D where one parameter is ``held`` (m, 2), zero where both are."""
    lam = 1e-14 * trace + 1e-300
    h11, h22 = h11 + lam, h22 + lam
    det = h11 * h22 - h12 * h12
    step = np.column_stack([(h22 * g[:, 0] - h12 * g[:, 1]) / det,
                            (h11 * g[:, 1] - h12 * g[:, 0]) / det])
    one_u, one_v = held[:, 1] & ~held[:, 0], held[:, 0] & ~held[:, 1]
    step[one_u] = np.column_stack([g[one_u, 0] / h11[one_u], np.zeros(one_u.sum())])
    step[one_v] = np.column_stack([np.zeros(one_v.sum()), g[one_v, 1] / h22[one_v]])
    step[held[:, 0] & held[:, 1]] = 0.0
    return step
