"""Continuity metrics on kernel objects (G0, G1, G2, pole, weights).

No FreeCAD here; :mod:`freecad_polarfill.freecad.metrics` applies the same
definitions (DESIGN.md "Quality metrics") to Part faces and reuses the maths
below.

* **G1**: angle between the fill normal and the neighbour normal.
* **G2** (Pegna-Wolter): with G1, the surfaces are G2 along an edge iff their
  normal curvatures agree in one direction transversal to it.  With ``T`` the
  unit edge tangent, ``N`` the neighbour normal and ``w = N x T``,
  ``g2_rel = |k_fill(w) - k_nb(w)| / max(|k_nb(w)|, 1/size)``.
* **Pole**: on rings at relative parameter distance ``r`` (1e-2, 1e-3, 1e-4)
  from a pole, the spread (max - min) of the Gaussian curvature K and mean
  curvature H over the ring, relative to the curvature scale
  ``s = max(max |k_i| on the ring, 1/size)``: ``ptp(K) / s**2`` and
  ``ptp(H) / s``.  G2 at the pole (Shi 2013, Condition 2) means both go to 0
  with ``r``.  Rounding floor: K and H divide by ``det I ~ r^2``, so even an
  exact sphere shows spreads of order ``eps / r^2`` (about 1e-8 at r = 1e-4).

Normal curvature in a tangent direction ``a = a1 S_u + a2 S_v`` is
``II(a, a) / I(a, a)`` (do Carmo §3-2; the fundamental forms E, F, G and
L, M, N from the partials).
"""
import numpy as np

from .errors import PolarFillError
from .nurbs import differential
from .nurbs.tolerances import DERIVATIVE_RTOL, POINT_TOL, SINGULAR_RTOL

#: Rings (relative parameter distance from the pole) of the pole spread.
POLE_RINGS = (1e-2, 1e-3, 1e-4)
#: Gauss-Newton iterations of the closest-point projection.
PROJECT_ITERATIONS = 12
#: Iteration cap of the Newton closest-point projection (:func:`closest_points`).
NEWTON_ITERATIONS = 30
#: Largest Newton step, as a fraction of the box's span per direction.
NEWTON_MAX_STEP = 0.125
SIDES = ("u0", "u1", "v0", "v1")


# -- differential geometry on derivative arrays ------------------------------
def _partials(ders):
    """S_u, S_v, S_uu, S_uv, S_vv from an (m, 3, 3, 3) derivative array."""
    return ders[:, 1, 0], ders[:, 0, 1], ders[:, 2, 0], ders[:, 1, 1], ders[:, 0, 2]


def unit_normal(ders):
    """Unit normal ``S_u x S_v / |.|``, shape (m, 3); NaN at singular points."""
    su, sv = ders[:, 1, 0], ders[:, 0, 1]
    n = np.cross(su, sv)
    ln = np.linalg.norm(n, axis=1)
    scale = np.linalg.norm(su, axis=1) * np.linalg.norm(sv, axis=1)
    bad = ln ** 2 <= SINGULAR_RTOL * scale ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        n = n / ln[:, None]
    n[bad | (scale == 0)] = np.nan
    return n


def curvatures(ders):
    """Gaussian and mean curvature (K, H), each shape (m,): :func:`nurbs.differential.curvatures`."""
    return differential.curvatures(ders)


def normal_curvature(ders, normal, w):
    """Normal curvature of a surface in tangent direction ``w``.

    Parameters
    ----------
    ders : ndarray, shape (m, 3, 3, 3)
        Partials as from ``Surface.derivatives(u, v, 2)``.
    normal : ndarray, shape (m, 3)
        Unit normal giving the sign of the curvature.
    w : ndarray, shape (m, 3)
        Direction; its part in the tangent plane (orthogonal to ``normal``) is used.

    Returns
    -------
    ndarray, shape (m,)
        ``II(a, a) / I(a, a)`` with ``a`` the tangent-plane coordinates of ``w``
        (NaN where the parameterisation is singular).
    """
    su, sv, suu, suv, svv = _partials(ders)
    wt = w - np.einsum("ij,ij->i", w, normal)[:, None] * normal
    e, f, g = (np.einsum("ij,ij->i", a, b) for a, b in ((su, su), (su, sv), (sv, sv)))
    bu, bv = np.einsum("ij,ij->i", su, wt), np.einsum("ij,ij->i", sv, wt)
    det = e * g - f * f
    bad = ~(det > SINGULAR_RTOL * e * g) | ~np.isfinite(det)
    with np.errstate(invalid="ignore", divide="ignore"):
        a1, a2 = (g * bu - f * bv) / det, (e * bv - f * bu) / det
        l, m, n = (np.einsum("ij,ij->i", x, normal) for x in (suu, suv, svv))
        k = (a1 * a1 * l + 2 * a1 * a2 * m + a2 * a2 * n) / (
            a1 * a1 * e + 2 * a1 * a2 * f + a2 * a2 * g)
    k[bad] = np.nan
    return k


def angle_deg(a, b):
    """Angle in degrees between row vectors, ``atan2(|a x b|, a . b)`` (accurate near 0).

    Parameters
    ----------
    a, b : ndarray, shape (m, 3)

    Returns
    -------
    ndarray, shape (m,)
        In [0, 180]; NaN where either vector is NaN.
    """
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=1),
                                 np.einsum("ij,ij->i", a, b)))


def g2_relative(k_fill, k_nb, size):
    """``|k_fill - k_nb| / max(|k_nb|, 1/size)`` (DESIGN.md G2), elementwise."""
    k_nb = np.asarray(k_nb, float)
    return np.abs(np.asarray(k_fill, float) - k_nb) / np.maximum(np.abs(k_nb), 1.0 / size)


# -- pole ----------------------------------------------------------------------
def _cart(surface):
    cpw = np.asarray(surface.cpw, float)
    return cpw[..., :-1] / cpw[..., -1:]


def _size(surface):
    pts = _cart(surface).reshape(-1, _cart(surface).shape[-1])
    return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))


def translated(surface, offset):
    """The surface moved by ``offset`` (d,): homogeneous poles ``(w x + w o, w)``, exact.

    Evaluating near a pole on the surface moved so that the pole is the
    origin avoids the cancellation ``sum N''_i P ~ 0`` of large coincident
    poles (the basis derivatives are large), so curvatures there keep digits.
    """
    cpw = np.array(surface.cpw, float)
    cpw[..., :-1] += cpw[..., -1:] * np.asarray(offset, float)
    return surface.with_cpw(cpw)


def pole_side(points):
    """Side ("u0", "u1", "v0", "v1") of a control net (nu, nv, d) whose row is one point, or None.

    Rows count as one point when they coincide within ``POINT_TOL`` times the
    net's bounding-box diagonal.
    """
    pts = np.asarray(points, float)
    flat = pts.reshape(-1, pts.shape[-1])
    tol = POINT_TOL * max(float(np.linalg.norm(flat.max(axis=0) - flat.min(axis=0))), 1e-300)
    rows = {"u0": pts[0], "u1": pts[-1], "v0": pts[:, 0], "v1": pts[:, -1]}
    for side in SIDES:
        if np.max(np.ptp(rows[side], axis=0)) <= tol:
            return side
    return None


def find_pole(surface):
    """Pole side of a kernel Surface (:func:`pole_side` of its control net), or None."""
    return pole_side(_cart(surface))


def ring_parameters(side, r, domain_u, domain_v, directions, periodic):
    """Parameters (directions, 2) of the ring at relative distance ``r`` from a pole side."""
    if side not in SIDES:
        raise PolarFillError(f"side={side!r} is not a side; use one of {', '.join(SIDES)}")
    across, along = (domain_u, domain_v) if side[0] == "u" else (domain_v, domain_u)
    a, b = across
    x = a + r * (b - a) if side[1] == "0" else b - r * (b - a)
    y = np.linspace(along[0], along[1], directions, endpoint=not periodic)
    xs = np.full(directions, x)
    return np.column_stack([xs, y] if side[0] == "u" else [y, xs])


def ring_spread(ders, size):
    """Spread of K and H over one ring, relative to the curvature scale.

    Parameters
    ----------
    ders : ndarray, shape (m, 3, 3, 3)
        Partials at the ring's points.
    size : float
        Length scale; the curvature scale is at least ``1/size``.

    Returns
    -------
    dict
        ``K_spread_rel`` = ptp(K) / s^2, ``H_spread_rel`` = ptp(H) / s (H signed
        by the normal ``S_u x S_v``, consistent around a ring), ``scale`` s,
        ``K_mean``, ``H_mean``.
    """
    k, h = curvatures(ders)
    kmax = np.abs(h) + np.sqrt(np.maximum(h * h - k, 0.0))
    scale = max(float(np.nanmax(kmax)) if np.isfinite(kmax).any() else 0.0, 1.0 / size)
    return dict(K_spread_rel=float(np.ptp(k)) / scale ** 2, H_spread_rel=float(np.ptp(h)) / scale,
                scale=scale, K_mean=float(np.mean(k)), H_mean=float(np.mean(h)))


def pole_spread(surface, side="v0", rings=POLE_RINGS, directions=64):
    """Spread of Gaussian and mean curvature on rings around a pole of a kernel Surface.

    Parameters
    ----------
    surface : nurbs.Surface
    side : {"u0", "u1", "v0", "v1"} or None
        Side collapsed to the pole; None detects it (:func:`find_pole`).
    rings : sequence of float
        Relative parameter distances from the pole side.
    directions : int
        Points per ring (uniform in the other parameter).

    Returns
    -------
    dict
        ``side``, ``pole`` (3,), ``rings`` {r: :func:`ring_spread` dict},
        ``spread_rel`` {r: max(K_spread_rel, H_spread_rel)}.
    """
    found = find_pole(surface)
    if side is not None and side not in SIDES:
        raise PolarFillError(f"side={side!r} is not a side; use one of {', '.join(SIDES)}")
    side = found if side is None else side
    if side is None:
        raise PolarFillError(f"the surface has no pole (no side whose control points coincide);"
                             f" side={side!r}: pass a polar surface or its pole side")
    pts = _cart(surface)
    row = {"u0": pts[0], "u1": pts[-1], "v0": pts[:, 0], "v1": pts[:, -1]}[side]
    size = _size(surface)
    if np.max(np.ptp(row, axis=0)) > POINT_TOL * size:
        hint = f"use side={found!r}" if found else "pass a polar surface"
        raise PolarFillError(f"side {side} of the surface is not a pole (its control points "
                             f"differ by {np.max(np.ptp(row, axis=0)):.3g}); {hint}")
    per = getattr(surface, "periodic_v" if side[0] == "u" else "periodic_u", False)
    out = {"side": side, "pole": row[0].copy(), "rings": {}}
    local = translated(surface, -row[0])
    for r in rings:
        uv = ring_parameters(side, r, surface.domain_u, surface.domain_v, directions, per)
        out["rings"][r] = ring_spread(local.derivatives(uv[:, 0], uv[:, 1], 2), size)
    out["spread_rel"] = {r: max(d["K_spread_rel"], d["H_spread_rel"])
                         for r, d in out["rings"].items()}
    return out


def min_weight(surfaces):
    """Smallest weight over kernel surfaces (or curves): min of ``cpw[..., -1]``."""
    if hasattr(surfaces, "cpw"):
        surfaces = [surfaces]
    ws = [float(np.min(np.asarray(s.cpw)[..., -1])) for s in surfaces]
    if not ws:
        raise PolarFillError("min_weight() got no surfaces")
    return min(ws)


# -- boundary deviation against jets -----------------------------------------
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
        a11, a12, a22 = (np.einsum("ij,ij->i", x, y) for x, y in ((su, su), (su, sv), (sv, sv)))
        g1, g2 = np.einsum("ij,ij->i", su, r), np.einsum("ij,ij->i", sv, r)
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
    pts = _cart(surface)
    tol = POINT_TOL * _size(surface)
    same_u = np.max(np.abs(pts[0] - pts[-1])) <= tol
    same_v = np.max(np.abs(pts[:, 0] - pts[:, -1])) <= tol
    return np.array([getattr(surface, "periodic_u", False) or same_u,
                     getattr(surface, "periodic_v", False) or same_v])


def _box(surface, box):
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
    lo, hi, _ = _box(surface, box)
    cu, cv = ((np.arange(k) + 0.5) / k if centres else np.linspace(0.0, 1.0, k) for k in n)
    gu, gv = np.meshgrid(lo[0] + cu * (hi[0] - lo[0]), lo[1] + cv * (hi[1] - lo[1]), indexing="ij")
    uv = np.column_stack([gu.ravel(), gv.ravel()])
    q = surface.derivatives(uv[:, 0], uv[:, 1], 0)[:, 0, 0]
    # |p - q|^2 = |p|^2 - 2 p.q + |q|^2; |p|^2 does not change the argmin
    near = np.argmin(np.einsum("ij,ij->i", q, q)[None, :] - 2.0 * pts @ q.T, axis=1)
    return uv[near]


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
    lo, hi, per = _box(surface, box)
    span = hi - lo
    tol = POINT_TOL * _size(surface) if tol is None else float(tol)
    flat = (DERIVATIVE_RTOL * partial_scale(surface)) ** 2, POINT_TOL * _size(surface)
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


def partial_scale(surface):
    """Typical ``|S_u|, |S_v|``, shape (2,): control-net size over the parameter spans."""
    lo, hi, _ = _box(surface, None)
    return _size(surface) / (hi - lo)


def _newton_step(surface, pts, uv, lo, hi, per, tol, flat):
    """Step (m, 2) to subtract and convergence flags (m,) of :func:`closest_points`."""
    d = surface.derivatives(uv[:, 0], uv[:, 1], 2)
    r = d[:, 0, 0] - pts
    su, sv, suu, suv, svv = _partials(d)
    dot = lambda a, b: np.einsum("ij,ij->i", a, b)  # noqa: E731
    g = np.column_stack([dot(su, r), dot(sv, r)])
    j11, j12, j22 = dot(su, su), dot(su, sv), dot(sv, sv)
    h11, h12, h22 = j11 + dot(r, suu), j12 + dot(r, suv), j22 + dot(r, svv)
    indef = ~((h11 > 0) & (h22 > 0) & (h11 * h22 - h12 * h12 > 0))
    h11, h12, h22 = (np.where(indef, a, b) for a, b in ((j11, h11), (j12, h12), (j22, h22)))
    held = ~per & (((uv <= lo) & (g > 0)) | ((uv >= hi) & (g < 0)))
    norms = np.sqrt(np.column_stack([j11, j22]))
    conv = np.all(held | (np.abs(g) <= tol * norms), axis=1)
    singular = (j11 <= flat[0][0]) | (j22 <= flat[0][1])
    conv &= ~singular | (np.linalg.norm(r, axis=1) <= flat[1])
    lam = 1e-14 * (j11 + j22) + 1e-300
    h11, h22 = h11 + lam, h22 + lam
    det = h11 * h22 - h12 * h12
    step = np.column_stack([(h22 * g[:, 0] - h12 * g[:, 1]) / det,
                            (h11 * g[:, 1] - h12 * g[:, 0]) / det])
    one_u, one_v = held[:, 1] & ~held[:, 0], held[:, 0] & ~held[:, 1]
    step[one_u] = np.column_stack([g[one_u, 0] / h11[one_u], np.zeros(one_u.sum())])
    step[one_v] = np.column_stack([np.zeros(one_v.sum()), g[one_v, 1] / h22[one_v]])
    step[held[:, 0] & held[:, 1]] = 0.0
    return step, conv


def _start_on_side(surface, side, pts, dense):
    """Nearest of ``dense`` samples along a side's iso-line, as (m, 2) parameters."""
    if side not in SIDES:
        raise PolarFillError(f"side={side!r} is not a side; use one of {', '.join(SIDES)}")
    du, dv = surface.domain_u, surface.domain_v
    fixed = (du if side[0] == "u" else dv)[0 if side[1] == "0" else 1]
    s = np.linspace(*(dv if side[0] == "u" else du), dense)
    uv = np.column_stack([np.full(dense, fixed), s] if side[0] == "u" else [s, np.full(dense, fixed)])
    q = surface.derivatives(uv[:, 0], uv[:, 1], 0)[:, 0, 0]
    near = np.argmin(np.linalg.norm(pts[:, None, :] - q[None, :, :], axis=2), axis=1)
    return uv[near]


def _neighbour_curvature(c1, c2, d, d1, e, n, w):
    """k_nb(w) from the jets: II(C',C') = C''.n, II(C',D) = D'.n, II(D,D) = E.n (hole.py)."""
    dot = lambda a, b: np.einsum("ij,ij->i", a, b)  # noqa: E731
    g11, g12, g22 = dot(c1, c1), dot(c1, d), dot(d, d)
    b1, b2 = dot(c1, w), dot(d, w)
    det = g11 * g22 - g12 * g12
    al, be = (g22 * b1 - g12 * b2) / det, (g11 * b2 - g12 * b1) / det
    return (al * al * dot(c2, n) + 2 * al * be * dot(d1, n) + be * be * dot(e, n)) / (
        al * al * g11 + 2 * al * be * g12 + be * be * g22)


def _nanmax(x):
    return float(np.nanmax(x)) if np.isfinite(x).any() else float("nan")


def boundary_deviation(surface, side, C, D, E=None, samples=101, size=None):
    """G0/G1/G2 of a kernel surface's side against a neighbour's jets.

    Parameters
    ----------
    surface : nurbs.Surface
    side : {"u0", "u1", "v0", "v1"}
        The surface's side lying on the hole edge (starting guess of the
        projection; the closest point is then found on the whole surface).
    C, D, E : nurbs.Curve
        Boundary, cross-boundary first and second derivative of the
        neighbour on [0, 1] (:class:`freecad_polarfill.hole.Side`); ``E`` None
        skips G2.
    samples : int
        Samples of C, uniform in t.
    size : float, optional
        Length scale of G2 (the hole's bounding-box diagonal, ``Hole.size()``);
        default the bounding-box diagonal of C's samples.

    Returns
    -------
    dict
        ``g0_max``, ``g1_max_deg``, ``g2_max_rel``, ``g2_mid80_max_rel`` (None
        without E), ``samples``, ``singular`` (samples where the fill normal is
        undefined, e.g. a polar cap's corners), ``size``, ``sign`` (orientation
        of the fill normal, by majority), and per-sample arrays ``t``, ``uv``,
        ``g0``, ``g1_deg``, ``g2_rel``.
    """
    t = np.linspace(0.0, 1.0, int(samples))
    cj = C.evaluate(t, 2)
    dj = D.evaluate(t, 1)
    p, c1, c2, d, d1 = cj[:, 0], cj[:, 1], cj[:, 2], dj[:, 0], dj[:, 1]
    if size is None:
        size = float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))
    uv = project(surface, p, _start_on_side(surface, side, p, 8 * len(t) + 1))
    ders = surface.derivatives(uv[:, 0], uv[:, 1], 2)
    g0 = np.linalg.norm(ders[:, 0, 0] - p, axis=1)
    n_nb = np.cross(c1, d)
    n_nb /= np.linalg.norm(n_nb, axis=1, keepdims=True)
    n_f = unit_normal(ders)
    dots = np.einsum("ij,ij->i", n_f, n_nb)
    sign = -1.0 if np.nansum(np.sign(dots)) < 0 else 1.0
    n_f = sign * n_f
    g1 = angle_deg(n_f, n_nb)
    out = dict(samples=len(t), size=size, sign=sign, t=t, uv=uv, g0=g0, g1_deg=g1,
               g0_max=float(np.max(g0)), g1_max_deg=_nanmax(g1),
               singular=int(np.count_nonzero(~np.isfinite(dots))),
               g2_rel=None, g2_max_rel=None, g2_mid80_max_rel=None)
    if E is not None:
        tan = c1 / np.linalg.norm(c1, axis=1, keepdims=True)
        w = np.cross(n_nb, tan)
        k_nb = _neighbour_curvature(c1, c2, d, d1, E(t), n_nb, w)
        g2 = g2_relative(normal_curvature(ders, n_f, w), k_nb, size)
        mid = (t >= 0.1) & (t <= 0.9)
        out.update(g2_rel=g2, g2_max_rel=_nanmax(g2), g2_mid80_max_rel=_nanmax(g2[mid]))
    return out
