"""Exact partials to order 2 of a ``Part.OffsetSurface``, from its basis surface.

OCC's ``getDN`` of an offset surface (FreeCAD 0.20.2) is wrong in the u
direction: ``getDN(u, v, 1, 0)`` and ``getDN(u, v, 2, 0)`` of the offset
sheet of tests/freecad/test_offset_partials.py are off by ~3 % of |S_u| and
|S_uu| (finite differences of ``value``), while the v, uv and ``normalAt``
results are right; and ``face.toNurbs()`` of an offset is an approximation.
So the partials are computed here from the basis' partials to order 3:

    S = B + d N,   N = m / |m|,   m = B_u x B_v,
    N_i  = P m_i / L,   P a = a - (N . a) N,   L = |m|,
    N_ij = P m_ij / L + [3 (N.m_i)(N.m_j) N - (m_i.m_j) N - (N.m_i) m_j - (N.m_j) m_i] / L^2,

with m_i, m_ij by the product rule (the derivatives of m / |m|, the
Weingarten-type expansion of do Carmo, Differential Geometry, sec. 3-3).
"""
import numpy as np

#: Basis partials needed, as (k, l) = d^{k+l} B / du^k dv^l.
_BASIS_ORDERS = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2),
                 (3, 0), (2, 1), (1, 2), (0, 3))


def _basis_jet(basis, uv):
    """Basis partials of :data:`_BASIS_ORDERS` at ``uv`` (m, 2) -> dict (k, l) -> (m, 3)."""
    out = {kl: np.empty((len(uv), 3)) for kl in _BASIS_ORDERS}
    for i, (u, v) in enumerate(uv):
        out[0, 0][i] = tuple(basis.value(u, v))
        for k, l in _BASIS_ORDERS[1:]:
            out[k, l][i] = tuple(basis.getDN(u, v, k, l))
    return out


def _dot(a, b):
    return np.einsum("md,md->m", a, b)[:, None]


def offset_partials(surface, uv):
    """S, S_u, S_v, S_uu, S_uv, S_vv of an offset surface at ``uv`` (m, 2).

    Parameters
    ----------
    surface : Part.OffsetSurface
        Its ``BasisSurface`` must have correct ``getDN`` to order 3 (B-spline,
        analytic); a basis of degree < 3 simply has zero third partials.
    uv : array_like, shape (m, 2)

    Returns
    -------
    ndarray, shape (m, 6, 3)
        The :func:`.jet_eval._surface_evaluator` layout (module docstring formulas).
    """
    uv = np.asarray(uv, float).reshape(-1, 2)
    b = _basis_jet(surface.BasisSurface, uv)
    d = float(surface.OffsetValue)
    x = np.cross
    m = x(b[1, 0], b[0, 1])
    mi = {"u": x(b[2, 0], b[0, 1]) + x(b[1, 0], b[1, 1]),
          "v": x(b[1, 1], b[0, 1]) + x(b[1, 0], b[0, 2])}
    mij = {"uu": x(b[3, 0], b[0, 1]) + 2 * x(b[2, 0], b[1, 1]) + x(b[1, 0], b[2, 1]),
           "uv": x(b[2, 1], b[0, 1]) + x(b[2, 0], b[0, 2]) + x(b[1, 1], b[1, 1])
           + x(b[1, 0], b[1, 2]),
           "vv": x(b[1, 2], b[0, 1]) + 2 * x(b[1, 1], b[0, 2]) + x(b[1, 0], b[0, 3])}
    L = np.linalg.norm(m, axis=1)[:, None]
    n = m / L

    def proj(a):
        return (a - _dot(n, a) * n) / L

    def hess(a, c):
        na, nc = _dot(n, a), _dot(n, c)
        return (3 * na * nc * n - _dot(a, c) * n - na * c - nc * a) / L ** 2

    out = np.empty((len(uv), 6, 3))
    out[:, 0] = b[0, 0] + d * n
    out[:, 1] = b[1, 0] + d * proj(mi["u"])
    out[:, 2] = b[0, 1] + d * proj(mi["v"])
    for j, (key, p, q, kl) in enumerate((("uu", "u", "u", (2, 0)), ("uv", "u", "v", (1, 1)),
                                         ("vv", "v", "v", (0, 2)))):
        out[:, 3 + j] = b[kl] + d * (proj(mij[key]) + hess(mi[p], mi[q]))
    return out
