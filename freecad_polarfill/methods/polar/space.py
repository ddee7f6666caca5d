"""Periodic spline spaces on the domain [0, 1]: knots, collocation, fits.

A space is (degree p, unwrapped periodic knots) in the storage of
:mod:`freecad_polarfill.nurbs.curve`.  Spaces used by the polar cap are
nested (a cubic C^2 space lies in the degree-6 space whose breaks contain its
breaks with multiplicity >= 4), so a least-squares fit of a function of the
smaller space in the larger one reproduces it to rounding: that is the exact
change of basis used here in place of degree elevation + knot refinement
(NURBS Book A5.4 / A5.9 give the same coefficients).
"""
import numpy as np
from scipy import sparse
from scipy.sparse import linalg as splinalg

from ...errors import FillError
from ...nurbs import basis
from ...nurbs.curve import Curve


def periodic_knots(breaks, mults, degree):
    """Unwrapped periodic knot vector on [0, 1].

    Parameters
    ----------
    breaks : array_like, shape (r,)
        Distinct breaks in [0, 1), ``breaks[0] == 0``.
    mults : array_like of int, shape (r,)
        Multiplicity of each break (<= degree).
    degree : int

    Returns
    -------
    ndarray, shape (m + 2 degree + 1,) with m = sum(mults)
    """
    base = np.repeat(np.asarray(breaks, float), np.asarray(mults, int))
    m, p = base.size, degree
    if m < p + 1:
        raise FillError(f"periodic space of degree {p} needs at least {p + 1} knots"
                        f" per period, got {m}; use more spans")
    i = np.arange(m + 2 * p + 1) - p
    return base[i % m] + np.floor_divide(i, m)


def n_ctrl(knots, degree):
    """Number of distinct poles of a periodic space."""
    return knots.size - 2 * degree - 1


def collocation(knots, degree, t, nder=0):
    """Sparse collocation matrices of a periodic space.

    Parameters
    ----------
    knots : ndarray, unwrapped periodic knots
    degree : int
    t : ndarray, shape (k,), in [0, 1]
    nder : int

    Returns
    -------
    list of scipy.sparse.csr_matrix, each shape (k, m): the ``d``-th entry maps
    poles to the ``d``-th derivative at ``t``.
    """
    p, m = degree, n_ctrl(knots, degree)
    t = np.asarray(t, float)
    span = basis.find_span(knots, p, t, m + p)
    ders = basis.basis_derivatives(knots, p, span, t, nder)       # (k, nder+1, p+1)
    cols = (span[:, None] - p + np.arange(p + 1)) % m
    rows = np.repeat(np.arange(t.size), p + 1)
    return [sparse.csr_matrix((ders[:, d].ravel(), (rows, cols.ravel())),
                              shape=(t.size, m)) for d in range(nder + 1)]


def sample_params(knots, degree, per_span=None):
    """Parameters for fits: ``per_span`` Gauss-like points in every non-empty span."""
    per_span = per_span or degree + 2
    a, b = knots[degree], knots[-degree - 1]
    brk = np.unique(knots[(knots >= a) & (knots <= b)])
    g = (np.polynomial.legendre.leggauss(per_span)[0] + 1) / 2
    return (brk[:-1, None] + np.diff(brk)[:, None] * g[None, :]).ravel()


def fit(knots, degree, t, values, constraints=()):
    """Least-squares fit in a periodic space, with exact linear constraints.

    Minimises ``|A x - values|`` subject to ``x`` reproducing every
    constraint ``(tc, order, value)`` (value of the ``order``-th derivative at
    ``tc``) exactly, by the sparse KKT system of the normal equations.

    Parameters
    ----------
    knots, degree : the space
    t : ndarray, shape (k,)
    values : ndarray, shape (k, d)
    constraints : sequence of (float, int, ndarray shape (d,))

    Returns
    -------
    ndarray, shape (m, d) : poles
    """
    values = np.asarray(values, float).reshape(len(t), -1)
    A = collocation(knots, degree, t)[0]
    N = (A.T @ A).tocsc()
    rhs = A.T @ values
    if constraints:
        tc = np.array([c[0] for c in constraints])
        order = np.array([c[1] for c in constraints])
        mats = collocation(knots, degree, tc, int(order.max()))
        C = sparse.vstack([mats[o][i] for i, o in enumerate(order)])
        d = np.array([c[2] for c in constraints], float).reshape(len(tc), -1)
        N = sparse.bmat([[N, C.T], [C, None]]).tocsc()
        rhs = np.vstack([rhs, d])
    x = splinalg.splu(N).solve(rhs)
    return x[:n_ctrl(knots, degree)]


def represent(curve, knots, degree):
    """Poles of ``curve`` (homogeneous, treated as non-rational) in a containing space.

    Exact to rounding when the curve's space lies in the target one
    (checked: raises :class:`FillError` otherwise).

    Returns
    -------
    ndarray, shape (m, d + 1)
    """
    t = sample_params(knots, degree)
    vals = curve.homogeneous_derivatives(t, 0)[:, 0]
    cpw = fit(knots, degree, t, vals)
    err = np.abs(collocation(knots, degree, t)[0] @ cpw - vals).max()
    if err > 1e-9 * max(1.0, np.abs(vals).max()):
        raise FillError(f"internal: curve does not lie in the target spline space"
                        f" (error {err:.1e})")
    return cpw


def curve(knots, degree, points):
    """Non-rational periodic :class:`Curve` in the space."""
    return Curve(degree, knots, points, periodic=True)


def _breaks_mults(c, tol=1e-12):
    """Breaks in [0, 1) of a periodic curve and their multiplicities."""
    p, m = c.degree, c.n_ctrl
    k = np.mod(c.knots[p:p + m] - c.domain[0], c.period)
    k[k > c.period - tol] = 0.0
    k = np.sort(k)
    new = np.r_[True, np.diff(k) > tol]
    starts = np.flatnonzero(new)
    return k[starts], np.diff(np.r_[starts, k.size])


def common_space(curves):
    """Smallest periodic space containing every curve (degree elevation + merged breaks).

    Parameters
    ----------
    curves : sequence of periodic Curve on [0, 1]

    Returns
    -------
    (knots, degree) ; a break where curve c (degree p_c, multiplicity m_c) has
    continuity p_c - m_c gets multiplicity P - min_c(p_c - m_c) (NURBS Book §5.5
    degree elevation keeps continuity; §5.3 refinement merges knots).
    """
    P = max(c.degree for c in curves)
    data = [_breaks_mults(c) for c in curves]
    brk = np.unique(np.round(np.concatenate([b for b, _ in data]), 13))
    cont = np.full(brk.size, P, dtype=int)
    for c, (b, mlt) in zip(curves, data):
        idx = np.searchsorted(brk, np.round(b, 13))
        cont[idx] = np.minimum(cont[idx], c.degree - mlt)
    return periodic_knots(brk, P - cont, P), P
