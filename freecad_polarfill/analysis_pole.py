"""Pole of a polar surface: finding it, and the curvature spread on rings around it.

On rings at relative parameter distance ``r`` (1e-2, 1e-3, 1e-4) from a pole,
the spread (max - min) of the Gaussian curvature K and mean curvature H over
the ring, relative to the curvature scale ``s = max(max |k_i| on the ring,
1/size)``: ``ptp(K) / s**2`` and ``ptp(H) / s``.  G2 at the pole (Shi 2013,
Condition 2) means both go to 0 with ``r``.  Rounding floor: K and H divide by
``det I ~ r^2``, so even an exact sphere shows spreads of order ``eps / r^2``
(about 1e-8 at r = 1e-4).  No FreeCAD here.
"""
import numpy as np

from .analysis_geometry import curvatures, net_points, net_size
from .errors import PolarFillError
from .nurbs.tolerances import POINT_TOL

#: Rings (relative parameter distance from the pole) of the pole spread.
POLE_RINGS = (1e-2, 1e-3, 1e-4)
SIDES = ("u0", "u1", "v0", "v1")


def check_side(side):
    """Raise PolarFillError unless ``side`` is one of :data:`SIDES`."""
    if side not in SIDES:
        raise PolarFillError(f"side={side!r} is not a side; use one of {', '.join(SIDES)}")


def side_row(points, side):
    """The control-net row (n, d) of ``points`` (nu, nv, d) on a side."""
    return {"u0": points[0], "u1": points[-1], "v0": points[:, 0], "v1": points[:, -1]}[side]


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
    for side in SIDES:
        if np.max(np.ptp(side_row(pts, side), axis=0)) <= tol:
            return side
    return None


def find_pole(surface):
    """Pole side of a kernel Surface (:func:`pole_side` of its control net), or None."""
    return pole_side(net_points(surface))


def ring_parameters(side, r, domain_u, domain_v, directions, periodic):
    """Parameters (directions, 2) of the ring at relative distance ``r`` from a pole side."""
    check_side(side)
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


def rings_around(surface, side, pole, size, rings=POLE_RINGS, directions=64):
    """:func:`ring_spread` on each ring around the pole ``pole`` (d,) on ``side``.

    Evaluated on the surface translated so that the pole is the origin
    (:func:`translated`, no cancellation).

    Returns
    -------
    rings : dict
        {r: :func:`ring_spread` dict}.
    spread_rel : dict
        {r: max(K_spread_rel, H_spread_rel)}.
    """
    per = getattr(surface, "periodic_v" if side[0] == "u" else "periodic_u", False)
    local = translated(surface, -np.asarray(pole, float))
    out = {}
    for r in rings:
        uv = ring_parameters(side, r, surface.domain_u, surface.domain_v, directions, per)
        out[r] = ring_spread(local.derivatives(uv[:, 0], uv[:, 1], 2), size)
    return out, {r: max(d["K_spread_rel"], d["H_spread_rel"]) for r, d in out.items()}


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
    if side is not None:
        check_side(side)
    side = found if side is None else side
    if side is None:
        raise PolarFillError(f"the surface has no pole (no side whose control points coincide);"
                             f" side={side!r}: pass a polar surface or its pole side")
    row = side_row(net_points(surface), side)
    size = net_size(surface)
    if np.max(np.ptp(row, axis=0)) > POINT_TOL * size:
        hint = f"use side={found!r}" if found else "pass a polar surface"
        raise PolarFillError(f"side {side} of the surface is not a pole (its control points "
                             f"differ by {np.max(np.ptp(row, axis=0)):.3g}); {hint}")
    out = {"side": side, "pole": row[0].copy()}
    out["rings"], out["spread_rel"] = rings_around(surface, side, row[0], size, rings, directions)
    return out


def min_weight(surfaces):
    """Smallest weight over kernel surfaces (or curves): min of ``cpw[..., -1]``."""
    if hasattr(surfaces, "cpw"):
        surfaces = [surfaces]
    ws = [float(np.min(np.asarray(s.cpw)[..., -1])) for s in surfaces]
    if not ws:
        raise PolarFillError("min_weight() got no surfaces")
    return min(ws)
