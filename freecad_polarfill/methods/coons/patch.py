"""Lin's homogeneous bicubically blended Coons patch (Yang 2006 §8; Lin & Hewitt 1993).

Data of one patch (all 4D, on [0, 1]): edges ``C0(u) = S(u, 0)``,
``C1(u) = S(u, 1)``, ``E0(v) = S(0, v)``, ``E1(v) = S(1, v)``, cross
derivatives ``D0 = S_v(u, 0)``, ``D1 = S_v(u, 1)``, ``F0 = S_u(0, v)``,
``F1 = S_u(1, v)``, twists ``T_ij = S_uv(i, j)`` (boundary and twist
compatible).  Then

* ``S_u`` (CUBIC_BLEND in v): Bézier rows ``C0, C0 + D0/3, C1 - D1/3, C1``;
* ``S_v`` (CUBIC_BLEND in u): Bézier columns ``E0, E0 + F0/3, E1 - F1/3, E1``;
* ``S_t``: bicubic Bézier of the corner points, derivatives and twists
  (Hermite to Bézier);
* all three brought into the patch's space (the two directions' merged
  spaces, :func:`space.compatible`) by exact changes of space, then
  Lin's rule: boundary rows/columns and their neighbours take
  ``P^w = P_u^w + P_v^w - P_t^w`` (this reproduces every edge and cross
  derivative exactly), every other pole takes the point
  ``P_u + P_v - P_t`` with weight ``w_u w_v`` (positive when the blends'
  weights are).
"""
import numpy as np

from ...errors import FillError
from ...nurbs import Surface
from ...nurbs.tolerances import MIN_WEIGHT
from . import space
from .splines import at

BEZ3 = np.r_[np.zeros(4), np.ones(4)]


def _hermite_net(corner):
    """4x4 Bézier net (4D) from corner data ``corner[(i, j)] = (S, Su, Sv, Suv)``."""
    b = np.zeros((4, 4, 4))
    for (i, j), (s, su, sv, suv) in corner.items():
        si, sj = (1.0 if i == 0 else -1.0), (1.0 if j == 0 else -1.0)
        a, c = 3 * i, 3 * j
        b[a, c] = s
        b[a + (1 if i == 0 else -1), c] = s + si * su / 3.0
        b[a, c + (1 if j == 0 else -1)] = s + sj * sv / 3.0
        b[a + (1 if i == 0 else -1), c + (1 if j == 0 else -1)] = (
            s + si * su / 3.0 + sj * sv / 3.0 + si * sj * suv / 9.0)
    return b


def _space(curves):
    """Common space of a direction (at least cubic) and the curves in it."""
    return space.compatible(list(curves), degree=3)


def coons_patch(C0, D0, C1, D1, E0, F0, E1, F1, twists):
    """Homogeneous bicubically blended Coons patch in NURBS form (Lin's rule).

    Parameters
    ----------
    C0, D0, C1, D1 : Curve
        4D curves in u (edges v = 0, 1 and their v-derivatives).
    E0, F0, E1, F1 : Curve
        4D curves in v (edges u = 0, 1 and their u-derivatives).
    twists : dict
        ``{(i, j): T_ij}``, 4D twists at the corners.

    Returns
    -------
    Surface
        Rational, degree ``(max(p_u, 3), max(p_v, 3))``.
    dict
        ``lin_points``: poles set by Lin's product rule.
    """
    spu, (c0, d0, c1, d1) = _space([C0, D0, C1, D1])
    spv, (e0, f0, e1, f1) = _space([E0, F0, E1, F1])
    pu, ku, pv, kv = spu.degree, spu.knots, spv.degree, spv.knots
    ru, rv = spu.matrix_from(3, BEZ3), spv.matrix_from(3, BEZ3)       # (nu, 4), (nv, 4)
    su = np.stack([c0.points, c0.points + d0.points / 3, c1.points - d1.points / 3,
                   c1.points], 1)                                        # (nu, 4, 4)
    sv = np.stack([e0.points, e0.points + f0.points / 3, e1.points - f1.points / 3,
                   e1.points], 0)                                        # (4, nv, 4)
    corner = {}
    for (i, j) in twists:
        cu, ev = (C0 if j == 0 else C1), (E0 if i == 0 else E1)
        du, dv = at(cu, float(i), 1), at(ev, float(j), 1)
        corner[(i, j)] = (du[0], du[1], dv[1], twists[(i, j)])
    Pu = np.einsum("jb,ibd->ijd", rv, su)
    Pv = np.einsum("ia,ajd->ijd", ru, sv)
    Pt = np.einsum("ia,abd,jb->ijd", ru, _hermite_net(corner), rv)
    cpw = Pu + Pv - Pt
    nu, nv = cpw.shape[:2]
    inner = np.zeros((nu, nv), bool)
    inner[2:nu - 2, 2:nv - 2] = True
    wu, wv, wt = Pu[..., 3], Pv[..., 3], Pt[..., 3]
    ok = inner & (wu > MIN_WEIGHT) & (wv > MIN_WEIGHT) & (wt > MIN_WEIGHT)
    x = Pu[..., :3] / np.where(ok, wu, 1)[..., None] + Pv[..., :3] / np.where(
        ok, wv, 1)[..., None] - Pt[..., :3] / np.where(ok, wt, 1)[..., None]
    w = wu * wv
    cpw[ok] = np.concatenate([x[ok] * w[ok][:, None], w[ok][:, None]], axis=1)
    if cpw[..., 3].min() <= MIN_WEIGHT:
        raise FillError(f"Coons patch: a weight {cpw[..., 3].min():.3g} is not positive"
                        " (Yang's conditions 2, 15 do not hold); try a smaller"
                        " angular_tolerance or reparameterize the boundary")
    return Surface.from_homogeneous(pu, pv, ku, kv, cpw), {"lin_points": int(ok.sum())}
