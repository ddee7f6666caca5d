"""Exact symbolic product of two non-rational B-splines.

The product ``h = f g`` of a B-spline ``f`` of degree ``pa`` and ``g`` of
degree ``pb`` is a spline of degree ``p = pa + pb`` (Piegl & Tiller's symbolic
operators; Mørken, "Some identities for products and degree raising of
splines", Constr. Approx. 7, 1991).  Its knots are the merged breaks of both
factors, a break ``x`` with multiplicities ``ma`` in ``f`` and ``mb`` in ``g``
(0 where absent) getting multiplicity

    m(x) = p - min(pa - ma, pb - mb) = max(ma + pb, mb + pa),

so that the space contains every product (``h`` is at least
``C^{min(pa - ma, pb - mb)}`` at ``x``).  This is Mørken's rule; at a break of
one factor only it may allot more knots than the minimal ``pa + mb`` (the
result is still exact, merely not the smallest representation).

The coefficients are computed exactly (no sampling, no solve) from blossoms:
by the dual-functional property (Ramshaw, "Blossoms are polar forms",
CAGD 6, 1989; de Boor–Fix) the
``i``-th coefficient of ``h`` on knots ``tau`` is the blossom of the polynomial
piece of ``h`` on any non-empty span inside the support of ``N_{i,p}``,

    c_i = B_h(tau_{i+1}, ..., tau_{i+p}),

and the blossom of a product is the symmetrised product of the factors'
blossoms,

    B_h(x_1..x_p) = C(p, pa)^{-1} sum_{|S| = pa} B_f(x_S) B_g(x_{not S}).

Each factor blossom is de Boor's algorithm (the triangular scheme of knot
insertion, NURBS Book §5.2) with a different parameter at each level.  Everything is vectorised over the
coefficients and the ``C(p, pa)`` subsets.
"""
from itertools import combinations

import numpy as np

from ..errors import KernelError
from . import basis
from .curve import Curve
from .tolerances import KNOT_TOL


def _check(a, b):
    for name, c in (("first", a), ("second", b)):
        if not isinstance(c, Curve):
            raise KernelError(f"product(): the {name} factor is not a nurbs.Curve")
        if c.rational:
            raise KernelError(
                f"product(): the {name} factor is rational; the product of rational "
                "curves is not a B-spline product: multiply the homogeneous "
                "coordinates (curve.cpw as non-rational curves) and the weights "
                "yourself with product()")
    if a.dim != 1 and b.dim != 1:
        raise KernelError(f"product(): one factor must be scalar (d = 1); got d = {a.dim}"
                          f" and d = {b.dim}; split one into its coordinates")
    if a.periodic != b.periodic:
        raise KernelError("product(): one factor is periodic and the other is not; "
                          "convert the periodic one with periodic.to_open() first")
    (a0, a1), (b0, b1) = a.domain, b.domain
    scale = max(1.0, abs(a0), abs(a1))
    if abs(a0 - b0) > KNOT_TOL * scale or abs(a1 - b1) > KNOT_TOL * scale:
        raise KernelError(f"product(): the factors' domains differ ({a.domain} vs "
                          f"{b.domain}); reparameterize one onto the other's domain")


def _cluster(values, tol):
    """Sorted distinct values (within ``tol``) and their counts."""
    values = np.sort(values)
    if values.size == 0:
        return values, np.zeros(0, dtype=int)
    new = np.r_[True, np.diff(values) > tol]
    starts = np.flatnonzero(new)
    counts = np.diff(np.r_[starts, values.size])
    return values[starts], counts


def _period_knots(c, tol):
    """Knots of one period ``[a, a + T)`` of a periodic curve, shape (m,)."""
    a, _ = c.domain
    T = c.period
    k = c.knots[c.degree:c.degree + c.n_ctrl]
    k = a + np.mod(k - a, T)
    k[k > a + T - tol] = a
    return k


def _interior_knots(c, tol):
    """Knots strictly inside the domain of an open curve."""
    a, b = c.domain
    k = c.knots
    return k[(k > a + tol) & (k < b - tol)]


def _multiplicity_at(breaks, knots, tol):
    """How often each break occurs in ``knots`` (within ``tol``), shape (r,)."""
    return (np.abs(knots[None, :] - breaks[:, None]) <= tol).sum(axis=1)


def product_knots(a, b):
    """Knot vector of the product space of ``a`` and ``b``.

    Parameters
    ----------
    a, b : Curve
        Non-rational, same domain, both open or both periodic.

    Returns
    -------
    ndarray, shape (n + p + 1,) (open) or (m + 2 p + 1,) (periodic, unwrapped)
        Degree ``p = pa + pb``; interior multiplicity
        ``p - min(pa - ma, pb - mb)`` at every break of either factor.
    """
    pa, pb = a.degree, b.degree
    p = pa + pb
    lo, hi = a.domain
    tol = KNOT_TOL * max(1.0, abs(lo), abs(hi))
    if a.periodic:
        ka, kb = _period_knots(a, tol), _period_knots(b, tol)
    else:
        ka, kb = _interior_knots(a, tol), _interior_knots(b, tol)
    breaks, _ = _cluster(np.r_[ka, kb], tol)
    ma = _multiplicity_at(breaks, ka, tol)
    mb = _multiplicity_at(breaks, kb, tol)
    mult = p - np.minimum(pa - ma, pb - mb)
    base = np.repeat(breaks, mult)
    if not a.periodic:
        return np.r_[[lo] * (p + 1), base, [hi] * (p + 1)]
    M, T = base.size, hi - lo
    i = np.arange(M + 2 * p + 1) - p
    return base[i % M] + np.floor_divide(i, M) * T


def _blossom(knots, degree, span, ctrl, args):
    """Blossom of a B-spline piece by de Boor's algorithm with varying parameters.

    Parameters
    ----------
    knots : ndarray, shape (k,)
    degree : int
    span : ndarray of int, shape (N,)
        Non-empty knot span selecting the polynomial piece.
    ctrl : ndarray, shape (n, d)
    args : ndarray, shape (N, K, degree)
        Blossom arguments (order irrelevant: the blossom is symmetric).

    Returns
    -------
    ndarray, shape (N, K, d)
    """
    p = degree
    N, K = args.shape[:2]
    idx = span[:, None] - p + np.arange(p + 1)
    P = np.broadcast_to(ctrl[idx][:, None], (N, K, p + 1, ctrl.shape[1])).copy()
    for r in range(1, p + 1):
        gi = span[:, None] - p + np.arange(r, p + 1)             # (N, p + 1 - r)
        lo, hi = knots[gi], knots[gi + p + 1 - r]
        alpha = (args[:, :, r - 1, None] - lo[:, None]) / (hi - lo)[:, None]
        P[:, :, r:] = ((1.0 - alpha)[..., None] * P[:, :, r - 1:p]
                       + alpha[..., None] * P[:, :, r:])
    return P[:, :, p]


def _pick_spans(tau, p, count):
    """For coefficient i < count: the longest non-empty span j in [i, i + p]."""
    lengths = np.diff(tau)                                       # span j = [tau_j, tau_{j+1}]
    cand = np.arange(count)[:, None] + np.arange(p + 1)          # (count, p + 1)
    j = cand[np.arange(count), np.argmax(lengths[cand], axis=1)]
    if np.any(lengths[j] <= 0):
        raise KernelError("product(): empty support in the product knot vector")
    return j


def product(a, b):
    """Exact product ``a(t) * b(t)`` of two non-rational B-splines.

    Parameters
    ----------
    a, b : Curve
        Non-rational; one of them scalar (d = 1); the same domain; both open
        or both periodic.

    Returns
    -------
    Curve
        Degree ``a.degree + b.degree``, knots :func:`product_knots`, points of
        dimension ``max(a.dim, b.dim)``, periodic if the factors are.

    Raises
    ------
    KernelError
        Rational factor (multiply homogeneous coordinates instead), two vector
        factors, different domains, or mixed periodicity.
    """
    _check(a, b)
    pa, pb = a.degree, b.degree
    p = pa + pb
    tau = product_knots(a, b)
    count = tau.size - 2 * p - 1 if a.periodic else tau.size - p - 1
    j = _pick_spans(tau, p, count)
    args = tau[np.arange(count)[:, None] + 1 + np.arange(p)]      # (count, p)
    mid = 0.5 * (tau[j] + tau[j + 1])
    if a.periodic:                                                # shift pieces into the domain
        lo, hi = a.domain
        shift = -np.floor((mid - lo) / (hi - lo)) * (hi - lo)
        mid, args = mid + shift, args + shift[:, None]
    sub = np.array(list(combinations(range(p), pa)), dtype=int)   # (K, pa)
    comp = np.array([[k for k in range(p) if k not in s] for s in sub], dtype=int)
    vals = []
    for c, s in ((a, sub), (b, comp)):
        q = c.unwrapped_cpw()[:, :-1]
        span = basis.find_span(c.knots, c.degree, mid, q.shape[0])
        vals.append(_blossom(c.knots, c.degree, span, q, args[:, s]))
    coef = (vals[0] * vals[1]).mean(axis=1)
    return Curve(p, tau, coef, periodic=a.periodic)
