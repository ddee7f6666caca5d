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
from .bcross import end_data
from .spline4 import evaluate_bs, evaluate_many, spline


#: Bézier poles of a cubic from ``[f(0), f'(0), f(1), f'(1)]`` (Hermite to Bézier).
HERMITE = np.array([[1.0, 0.0, 0.0, 0.0], [1.0, 1.0 / 3.0, 0.0, 0.0],
                    [0.0, 0.0, 1.0, -1.0 / 3.0], [0.0, 0.0, 1.0, 0.0]])


def _corner_jets(ends_u, ends_v, twists):
    """Hermite data ``G`` (4, 4, 4) of the bicubic ``S_t``: ``G[2i + a, 2j + b]`` is
    ``d^a/du^a d^b/dv^b S(i, j)``, so that its Bézier net is ``HERMITE G HERMITE^T``.

    ``ends_u[j]`` holds (value, derivative) of the u-edge ``v = j`` at both ends
    (:func:`bcross.end_data`), ``ends_v[i]`` those of the v-edge ``u = i``.
    """
    G = np.empty((4, 4, 4))
    for j in (0, 1):
        G[0::2, 2 * j] = ends_u[j][:, 0]
        G[1::2, 2 * j] = ends_u[j][:, 1]
    for i in (0, 1):
        G[2 * i, 1::2] = ends_v[i][:, 1]
    for (i, j), T in twists.items():
        G[2 * i + 1, 2 * j + 1] = T
    return G


def _direction(curves):
    """One direction's space (the curves' merged space, at least cubic) and its poles.

    The four curves and the cubic Bernstein basis are collocated at the
    space's Greville abscissae and solved in one call (:mod:`.space`).

    Returns
    -------
    Space
    ndarray (4, n, 4)
        The four curves' poles in the space.
    ndarray (n, 4)
        ``R`` with poles_here = R @ Bézier poles (the cubic blends' change of space).
    """
    return _directions([curves])[0]


def _key(curves):
    return tuple((c.degree, c.knots.tobytes()) for c in curves)


def _directions(groups):
    """:func:`_direction` of many quadruples of curves; those with the same degrees and
    knots share one space, one scipy evaluation per curve slot and one solve.

    Parameters
    ----------
    groups : list of sequence of 4 Curve

    Returns
    -------
    list of (Space, ndarray (4, n, 4), ndarray (n, 4))
    """
    by_key = {}
    for i, curves in enumerate(groups):
        key = _key(curves)
        if key in by_key:
            by_key[key].append(i)
        else:
            by_key[key] = [i]
    out = [None] * len(groups)
    quads = [[[spline(c) for c in groups[i]] for i in idx] for idx in by_key.values()]
    spaces = space.merged_spaces([curves[0] for curves in quads], degree=3)
    _bernstein_many(spaces)
    for idx, curves, sp in zip(by_key.values(), quads, spaces):
        g = sp.greville
        bern = _bernstein(sp)
        if len(idx) == 1:           # curves sharing a space (two Béziers) in one evaluation
            vals = evaluate_many(curves[0], g)
        else:                       # slot j of every quadruple in one evaluation
            vals = []
            for j in range(4):
                c0 = curves[0][j]
                P = np.concatenate([cs[j].points for cs in curves], axis=1)
                v = evaluate_bs(c0.knots, P, c0.degree, g)
                vals.append(v.reshape(g.size, len(idx), 4))
            vals = [vals[j][:, q] for q in range(len(idx)) for j in range(4)]
        X = sp.solve(np.concatenate(vals + [bern], axis=1))
        R = X[:, -4:]
        for q, i in enumerate(idx):
            Xi = X[:, 16 * q:16 * q + 16]
            out[i] = (sp, Xi.reshape(-1, 4, 4).transpose(1, 0, 2), R)
    return out


def _bernstein(sp):
    """The cubic Bernstein basis (n, 4) at a space's Greville abscissae (mapped onto
    [0, 1]), kept on the :class:`space.Space` (one per space of a fill)."""
    bern = getattr(sp, "_bernstein", None)
    if bern is None:
        g = sp.greville
        s = (g - g[0]) / (g[-1] - g[0])
        bern = sp._bernstein = np.empty((s.size, 4))
        bern[:, 0], bern[:, 1] = (1 - s) ** 3, 3 * s * (1 - s) ** 2
        bern[:, 2], bern[:, 3] = 3 * s * s * (1 - s), s ** 3
    return bern


def _bernstein_many(spaces):
    """:func:`_bernstein` of every space that has none yet, all in one pass over their
    Greville abscissae side by side (the same operations element by element: the same
    numbers); kept on each space."""
    todo = list({id(sp): sp for sp in spaces if getattr(sp, "_bernstein", None) is None}
                .values())
    if len(todo) < 2:
        return
    gs = [sp.greville for sp in todo]
    sizes = [g.size for g in gs]
    g = np.concatenate(gs)
    ends = np.cumsum(sizes)
    first = g[ends - sizes].repeat(sizes)
    last = g[ends - 1].repeat(sizes)
    s = (g - first) / (last - first)
    bern = np.empty((s.size, 4))
    bern[:, 0], bern[:, 1] = (1 - s) ** 3, 3 * s * (1 - s) ** 2
    bern[:, 2], bern[:, 3] = 3 * s * s * (1 - s), s ** 3
    for sp, a, b in zip(todo, ends - sizes, ends):
        sp._bernstein = bern[a:b]


def _surface(pu, pv, ku, kv, cpw):
    """The kernel Surface of poles built here, without the kernel's input checks.

    The knots are those of two :class:`space.Space` (clamped, multiplicities
    <= degree) and the poles' shape matches them; weights > 0 and finiteness
    are checked by the caller.  ``rational`` as in ``Surface.from_homogeneous``.
    """
    S = Surface.__new__(Surface)
    S.degree_u, S.degree_v, S.periodic_u, S.periodic_v = pu, pv, False, False
    S.knots_u, S.knots_v = ku, kv
    S.cpw = np.ascontiguousarray(cpw)
    S.rational = bool(np.any(np.abs(S.cpw[..., -1] - 1.0) > 1e-15))
    return S


def _lin_rule(Pu, Pv, Pt, out):
    """Lin's rule on the inner poles, in place: point ``P_u + P_v - P_t``, weight ``w_u w_v``.

    Parameters
    ----------
    Pu, Pv, Pt : ndarray (a, b, 4)
        The three blends' homogeneous poles there.
    out : ndarray (a, b, 4)
        Set where all three weights exceed MIN_WEIGHT (elsewhere kept: the
        homogeneous sum).

    Returns
    -------
    int
        Poles set.
    """
    wu, wv, wt = Pu[..., 3], Pv[..., 3], Pt[..., 3]
    ok = (wu > MIN_WEIGHT) & (wv > MIN_WEIGHT) & (wt > MIN_WEIGHT)
    n = int(np.count_nonzero(ok))
    if n < ok.size:             # keep the homogeneous sum where a weight is not positive
        wu, wv, wt = (np.where(ok, w, 1.0) for w in (wu, wv, wt))
    w = wu * wv                 # (P_u / w_u + P_v / w_v - P_t / w_t) w_u w_v
    x = Pu[..., :3] * wv[..., None] + Pv[..., :3] * wu[..., None] - Pt[..., :3] * (w / wt)[..., None]
    if n == ok.size:
        out[..., :3], out[..., 3] = x, w
    elif n:
        out[ok] = np.concatenate([x[ok], w[ok][:, None]], axis=1)
    return n


def coons_patches(data):
    """:func:`coons_patch` of several patches, their directions' changes of space batched.

    Parameters
    ----------
    data : list of (tuple of 8 Curve, dict)
        The curves in :func:`coons_patch`'s order and the twists, per patch.

    Returns
    -------
    list of (Surface, dict)
    """
    dirs = _directions([c[:4] for c, _ in data] + [c[4:] for c, _ in data])
    n = len(data)
    return [_patch(curves, tw, dirs[i], dirs[n + i]) for i, (curves, tw) in enumerate(data)]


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
    curves = (C0, D0, C1, D1, E0, F0, E1, F1)
    return _patch(curves, twists, _direction(curves[:4]), _direction(curves[4:]))


def _patch(curves, twists, du, dv):
    """:func:`coons_patch` from the two directions' :func:`_direction` results."""
    C0, D0, C1, D1, E0, F0, E1, F1 = curves
    (spu, Xu, ru), (spv, Xv, rv) = du, dv
    G = _corner_jets([end_data(spline(C0)), end_data(spline(C1))],
                     [end_data(spline(E0)), end_data(spline(E1))], twists)
    ru, rv = ru @ HERMITE, rv @ HERMITE                                 # (nu, 4), (nv, 4)
    nu, nv = ru.shape[0], rv.shape[0]
    Pu = (rv @ Xu.reshape(4, -1)).reshape(nv, nu, 4).transpose(1, 0, 2)  # (nu, nv, 4)
    Pv = (ru @ Xv.reshape(4, -1)).reshape(nu, nv, 4)
    Pt = rv[None] @ (ru @ G.reshape(4, -1)).reshape(nu, 4, 4)
    cpw = Pu + Pv - Pt
    lin = _lin_rule(Pu[2:nu - 2, 2:nv - 2], Pv[2:nu - 2, 2:nv - 2], Pt[2:nu - 2, 2:nv - 2],
                    cpw[2:nu - 2, 2:nv - 2])
    if not (cpw[..., 3].min() > MIN_WEIGHT and np.isfinite(cpw).all()):
        raise FillError(f"Coons patch: a weight {cpw[..., 3].min():.3g} is not positive"
                        " (Yang's conditions 2, 15 do not hold); try a smaller"
                        " angular_tolerance or reparameterize the boundary")
    return _surface(spu.degree, spv.degree, spu.knots, spv.knots, cpw), {"lin_points": lin}
