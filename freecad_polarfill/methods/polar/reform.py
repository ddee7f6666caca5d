"""Reform a polar surface to G2 at its pole (Shi 2013 §6).

1. Re-orient so that the pole is the row v = 0 (:func:`conditions.to_pole_v0`).
2. If the first ring is not coplanar with the pole, project it onto the
   least-squares tangent plane (Condition 1), keeping the weights.
3. ``D_v``, ``alpha``, ``beta`` from the first ring; L, M, R by the
   Moore-Penrose least-squares solution of eq. (8)/(9); target
   ``D_vv* = (alpha^2 L + 2 alpha beta M + beta^2 R) N + Delta`` (eq. 7, the
   tangential part Delta of the old D_vv kept).
4. Second ring:
   * ``exact`` (non-rational surfaces): the u-direction goes to the product
     space of degree 2 p_u (symbolic products, exact change of basis of the
     other rows), ring 2 solved from ``D_vv*`` exactly;
   * ``keep`` (``keep_control_points=True``): same knots, degrees and weights;
     ring 2 is the least-squares fit of ``D_vv*`` (residual reported).
"""
import numpy as np

from ...errors import PolarFillError
from ...nurbs import basis
from ...nurbs.curve import Curve
from ...nurbs.product import product
from ...nurbs.surface import Surface
from . import space
from .conditions import fit_lmr, from_pole_v0, pole_conditions, pole_normal, to_pole_v0, u_samples


def _radial_coeffs(s):
    """a_j = N_j''(0) (j = 0, 1, 2) and b_j = N_j'(0) of the v basis."""
    kv, q = s.knots_v, s.degree_v
    span = basis.find_span(kv, q, np.zeros(1), s.shape[1])
    d = basis.basis_derivatives(kv, q, span, np.zeros(1), 2)[0]
    return d[1, :3], d[2, :3]


def _project_ring1(s, N):
    cpw = s.cpw.copy()
    P0 = s.points[0, 0]
    pts = s.points[:, 1]
    pts = pts - np.outer((pts - P0) @ N, N)
    cpw[:, 1, :3] = pts * cpw[:, 1, 3:]
    return s.with_cpw(cpw)


def reform_polar_g2(surface, keep_control_points=False, normal=None):
    """Reform a polar surface to be G2 at its pole.

    Parameters
    ----------
    surface : Surface
        Polar surface, pole at any of its four sides, periodic (or closed) in
        the other direction.
    keep_control_points : bool
        Keep degrees, knots, weights and the number of poles (fit ring 2).
    normal : array_like (3,), optional

    Returns
    -------
    (Surface, dict) : reformed surface (same orientation as the input) and a
    report with ``strategy``, ``degrees``, ``control_points``, ``L, M, R``,
    ``residual`` (relative fit error of D_vv, 0 for exact), ``before`` /
    ``after`` (:func:`conditions.pole_conditions` figures).
    """
    before = pole_conditions(surface, normal)
    s, where = to_pole_v0(surface)
    N = before["normal"]
    if before["g1_residual"] > 1e-12:
        s = _project_ring1(s, N)
    if s.degree_v < 2 or s.shape[1] < 3:
        raise PolarFillError("the surface needs at least 3 rings (degree >= 2) in the"
                             " radial direction to carry curvature at the pole")
    b, a = _radial_coeffs(s)
    u = u_samples(s)
    ders = s.derivatives(u, np.zeros_like(u), 2)
    dv, dvv = ders[:, 0, 1], ders[:, 0, 2]
    X, Y = before["frame"]
    al, be = dv @ X, dv @ Y
    (L, M, R), _ = fit_lmr(al, be, dvv @ N)
    delta = dvv - np.outer(dvv @ N, N)
    if keep_control_points or s.rational or not s.periodic_u:
        if not keep_control_points:
            raise PolarFillError("the exact strategy needs a non-rational surface periodic"
                                 " around the pole; use keep_control_points=True")
        new, residual = _keep(s, u, a, b, al, be, (L, M, R), N, X, Y, delta)
        strategy = "keep"
    else:
        new, residual = _exact(s, a, (L, M, R), N, X, Y), 0.0
        strategy = "exact"
    out = from_pole_v0(new, where)
    after = pole_conditions(out, N)
    return out, {"strategy": strategy, "degrees": (out.degree_u, out.degree_v),
                 "control_points": tuple(int(x) for x in out.shape),
                 "L": L, "M": M, "R": R, "residual": residual,
                 "before": {k: before[k] for k in ("g1_residual", "g2_residual", "g2_rel")},
                 "after": {k: after[k] for k in ("g1_residual", "g2_residual", "g2_rel")}}


def _keep(s, u, a, b, al, be, lmr, N, X, Y, delta):
    """Ring 2 as the least-squares fit of D_vv*, weights kept (homogeneous form)."""
    L, M, R = lmr
    target = np.outer(al ** 2 * L + 2 * al * be * M + be ** 2 * R, N) + delta
    H = s.homogeneous_derivatives(u, np.zeros_like(u), 2) if hasattr(
        s, "homogeneous_derivatives") else None
    W, Wv, Wvv = H[:, 0, 0, 3], H[:, 0, 1, 3], H[:, 0, 2, 3]
    S0 = s.points[0, 0]
    dv = (H[:, 0, 1, :3] - Wv[:, None] * S0) / W[:, None]
    need = W[:, None] * target + 2 * Wv[:, None] * dv + Wvv[:, None] * S0   # = H_vv xyz
    rows = [Curve.from_homogeneous(s.degree_u, s.knots_u, s.cpw[:, j], True,
                                   s.periodic_u).homogeneous_derivatives(u, 0)[:, 0, :3]
            for j in range(2)]
    rhs = (need - a[0] * rows[0] - a[1] * rows[1]) / a[2]
    A = space.collocation(s.knots_u, s.degree_u, u)[0] if s.periodic_u else \
        _open_collocation(s.knots_u, s.degree_u, u, s.shape[0])
    x = np.linalg.lstsq(A.toarray(), rhs, rcond=None)[0]
    cpw = s.cpw.copy()
    cpw[:, 2, :3] = x
    new = s.with_cpw(cpw)
    got = new.derivatives(u, np.zeros_like(u), 2)[:, 0, 2]
    scale = max(np.abs(target).max(), 1e-300)
    return new, float(np.abs(got - target).max() / scale)


def _open_collocation(knots, p, t, n):
    from scipy import sparse
    span = basis.find_span(knots, p, t, n)
    d = basis.basis_derivatives(knots, p, span, t, 0)[:, 0]
    cols = span[:, None] - p + np.arange(p + 1)
    return sparse.csr_matrix((d.ravel(), (np.repeat(np.arange(t.size), p + 1),
                                          cols.ravel())), shape=(t.size, n))


def _exact(s, a, lmr, N, X, Y):
    """Exact strategy on a non-rational periodic surface (degree 2 p_u in u)."""
    L, M, R = lmr
    pu = s.degree_u
    rows = [Curve(pu, s.knots_u, s.points[:, j], periodic=True) for j in range(s.shape[1])]
    P0 = s.points[0, 0]
    dv = Curve(pu, s.knots_u, (s.points[:, 1] - P0) * (-a[0]) / 1.0, periodic=True)
    # D_v = b1 (R1 - R0) with b1 = -b0: recompute from the basis
    kv, q = s.knots_v, s.degree_v
    span = basis.find_span(kv, q, np.zeros(1), s.shape[1])
    d = basis.basis_derivatives(kv, q, span, np.zeros(1), 2)[0]
    dv = Curve(pu, s.knots_u, d[1, 1] * (s.points[:, 1] - P0), periodic=True)
    al = Curve(pu, s.knots_u, dv.points @ X, periodic=True)
    be = Curve(pu, s.knots_u, dv.points @ Y, periodic=True)
    dvv_old = Curve(pu, s.knots_u, d[2, 0] * s.points[:, 0] + d[2, 1] * s.points[:, 1]
                    + d[2, 2] * s.points[:, 2], periodic=True)
    prods = [product(al, al), product(al, be), product(be, be)]
    knots, deg = space.common_space(prods)
    aa, ab, bb = (space.represent(p, knots, deg)[:, 0] for p in prods)
    old = space.represent(dvv_old, knots, deg)[:, :3]
    delta = old - np.outer(old @ N, N)
    target = np.outer(L * aa + 2 * M * ab + R * bb, N) + delta
    new_rows = [space.represent(r, knots, deg)[:, :3] for r in rows]
    new_rows[2] = (target - d[2, 0] * new_rows[0] - d[2, 1] * new_rows[1]) / d[2, 2]
    pts = np.stack(new_rows, axis=1)
    return Surface(deg, q, knots, kv, pts, periodic_u=True)
