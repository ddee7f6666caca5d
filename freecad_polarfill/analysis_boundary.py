"""G0/G1/G2 of a kernel surface's side against a neighbour's jets (C, D, E of hole.py).

* **G1**: angle between the fill normal and the neighbour normal.
* **G2** (Pegna-Wolter): with G1, the surfaces are G2 along an edge iff their
  normal curvatures agree in one direction transversal to it.  With ``T`` the
  unit edge tangent, ``N`` the neighbour normal and ``w = N x T``,
  ``g2_rel = |k_fill(w) - k_nb(w)| / max(|k_nb(w)|, 1/size)``.

No FreeCAD here.
"""
import numpy as np

from .analysis_geometry import angle_deg, g2_relative, nanmax, normal_curvature, rowdot, \
    unit_normal
from .analysis_pole import check_side
from .analysis_project import project


def _start_on_side(surface, side, pts, dense):
    """Nearest of ``dense`` samples along a side's iso-line, as (m, 2) parameters."""
    check_side(side)
    du, dv = surface.domain_u, surface.domain_v
    fixed = (du if side[0] == "u" else dv)[0 if side[1] == "0" else 1]
    s = np.linspace(*(dv if side[0] == "u" else du), dense)
    uv = np.column_stack([np.full(dense, fixed), s] if side[0] == "u" else [s, np.full(dense, fixed)])
    q = surface.derivatives(uv[:, 0], uv[:, 1], 0)[:, 0, 0]
    near = np.argmin(np.linalg.norm(pts[:, None, :] - q[None, :, :], axis=2), axis=1)
    return uv[near]


def _neighbour_curvature(c1, c2, d, d1, e, n, w):
    """k_nb(w) from the jets: II(C',C') = C''.n, II(C',D) = D'.n, II(D,D) = E.n (hole.py).

    All arguments (m, 3): C', C'', D, D', E, the unit normal and the direction;
    returns (m,).
    """
    g11, g12, g22 = rowdot(c1, c1), rowdot(c1, d), rowdot(d, d)
    b1, b2 = rowdot(c1, w), rowdot(d, w)
    det = g11 * g22 - g12 * g12
    al, be = (g22 * b1 - g12 * b2) / det, (g11 * b2 - g12 * b1) / det
    return (al * al * rowdot(c2, n) + 2 * al * be * rowdot(d1, n) + be * be * rowdot(e, n)) / (
        al * al * g11 + 2 * al * be * g12 + be * be * g22)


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
    dots = rowdot(n_f, n_nb)
    sign = -1.0 if np.nansum(np.sign(dots)) < 0 else 1.0
    n_f = sign * n_f
    g1 = angle_deg(n_f, n_nb)
    out = dict(samples=len(t), size=size, sign=sign, t=t, uv=uv, g0=g0, g1_deg=g1,
               g0_max=float(np.max(g0)), g1_max_deg=nanmax(g1),
               singular=int(np.count_nonzero(~np.isfinite(dots))),
               g2_rel=None, g2_max_rel=None, g2_mid80_max_rel=None)
    if E is not None:
        tan = c1 / np.linalg.norm(c1, axis=1, keepdims=True)
        w = np.cross(n_nb, tan)
        k_nb = _neighbour_curvature(c1, c2, d, d1, E(t), n_nb, w)
        g2 = g2_relative(normal_curvature(ders, n_f, w), k_nb, size)
        mid = (t >= 0.1) & (t <= 0.9)
        out.update(g2_rel=g2, g2_max_rel=nanmax(g2), g2_mid80_max_rel=nanmax(g2[mid]))
    return out
