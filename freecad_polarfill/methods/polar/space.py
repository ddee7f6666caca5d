"""Periodic spline spaces on the domain [0, 1]: knots, collocation, fits.

A space is (degree p, unwrapped periodic knots) in the storage of
:mod:`freecad_polarfill.nurbs.curve`.  Spaces used by the polar cap are
nested (a cubic C^2 space lies in the degree-6 space whose breaks contain its
breaks with multiplicity >= 4), so a least-squares fit of a function of the
smaller space in the larger one reproduces it to rounding: that is the exact
change of basis used here in place of degree elevation + knot refinement
(NURBS Book A5.4 / A5.9 give the same coefficients).
"""
import functools

import numpy as np
from scipy import sparse
from scipy.interpolate import BSpline
from scipy.linalg import cho_solve_banded
from scipy.sparse import linalg as splinalg

from ...errors import FillError
from ...nurbs import basis, deboor
from ...nurbs.banded import solve_spd_banded  # noqa: F401  (also used as space.solve_spd_banded)
from ...nurbs.curve import Curve
from ...nurbs.lean import lstsq

#: ``np.finfo(float).tiny``, looked up once.
TINY = np.finfo(float).tiny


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
    base = np.asarray(breaks, float).repeat(np.asarray(mults, int))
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
    if nder == 0 and t.size and t.min() >= knots[p] and t.max() < knots[-p - 1]:
        # scipy's compiled de Boor (same basis); fold the p wrapped columns
        A = BSpline.design_matrix(t, knots, p, extrapolate=True)
        A.indices %= m
        return [sparse.csr_matrix((A.data, A.indices, A.indptr), shape=(t.size, m))]
    span = basis.find_span(knots, p, t, m + p)
    ders = basis.basis_derivatives(knots, p, span, t, nder)       # (k, nder+1, p+1)
    cols = (span[:, None] - p + np.arange(p + 1)) % m
    rows = np.repeat(np.arange(t.size), p + 1)
    return [sparse.csr_matrix((ders[:, d].ravel(), (rows, cols.ravel())),
                              shape=(t.size, m)) for d in range(nder + 1)]


@functools.lru_cache(maxsize=None)
def _gauss_rule(k):
    """Gauss-Legendre nodes and weights on [0, 1] (the weights summing to 1), (k,) each,
    read-only (``leggauss`` solves an eigenproblem: ~130 us a call)."""
    x, w = np.polynomial.legendre.leggauss(k)
    out = ((x + 1) / 2, w / 2)
    for a in out:
        a.flags.writeable = False
    return out


def _gauss(k):
    """Gauss-Legendre nodes on [0, 1], shape (k,) (read-only)."""
    return _gauss_rule(k)[0]


def _gauss_weights(k):
    """Gauss-Legendre weights on [0, 1] (summing to 1), shape (k,) (read-only)."""
    return _gauss_rule(k)[1]


@functools.lru_cache(maxsize=None)
def _wrap_index(m, degree):
    """Pole index of the m + degree unwrapped poles of a periodic space, (m + degree,), cached."""
    idx = np.arange(m + degree) % m
    idx.flags.writeable = False
    return idx


def values(knots, degree, poles, t, nu=0):
    """Derivative ``nu`` at t of the periodic spline with poles (m, d): compiled de Boor.

    scipy's private ``evaluate_spline`` where it exists (what ``BSpline.__call__``
    runs, without building and checking a BSpline object each call), the public
    ``BSpline`` otherwise: the same numbers.  NaN outside the domain; zero for
    ``nu`` above the degree (never asked of scipy 1.10, which corrupts memory there).

    Returns ndarray (len(t), d).
    """
    c = np.asarray(poles, float).take(_wrap_index(knots.size - 2 * degree - 1, degree), axis=0)
    t = np.ascontiguousarray(t, dtype=float).reshape(-1)
    if nu > degree:
        return np.zeros((t.size,) + c.shape[1:])
    try:        # c: a fresh (fancy-indexed) array, so its 2-D view is contiguous
        c2 = c.reshape(c.shape[0], -1)
        out = np.empty((t.size, c2.shape[1]))
        deboor.evaluate_spline(np.ascontiguousarray(knots, dtype=float), c2, degree, t, nu,
                               False, out)
        return out if c.ndim == 2 else out.reshape((t.size,) + c.shape[1:])
    except (ImportError, AttributeError, TypeError, ValueError):
        return BSpline(knots, c, degree, extrapolate=False)(t, nu)


def lsq_dense(knots, degree, t, vals):
    """Least-squares fit in a small periodic space (dense, for a few dozen poles).

    The dense collocation matrix from :func:`design_rows` (t in the domain),
    then ``numpy.linalg.lstsq``.  Returns poles (m, d).
    """
    rows, cols = design_rows(knots, degree, t)
    k, m = rows.shape[0], n_ctrl(knots, degree)
    # wrapped columns add up (bincount: the order of np.add.at, without its per-item cost)
    A = np.bincount((np.arange(k)[:, None] * m + cols).ravel(), weights=rows.ravel(),
                    minlength=k * m).reshape(k, m)
    return lstsq(A, np.asarray(vals, float).reshape(len(t), -1))     # np.linalg.lstsq's gelsd


def sorted_unique(x, return_counts=False):
    """``np.unique`` of a sorted 1-D array (a knot vector): the same values and counts,
    without the sort."""
    mask = np.empty(x.size, bool)
    mask[:1] = True
    np.not_equal(x[1:], x[:-1], out=mask[1:])
    if not return_counts:
        return x[mask]
    first = mask.nonzero()[0]
    counts = np.empty(first.size, int)
    counts[:-1] = first[1:] - first[:-1]
    counts[-1:] = x.size - first[-1:]
    return x[first], counts


def sample_params(knots, degree, per_span=None):
    """Parameters for fits: ``per_span`` Gauss-like points in every non-empty span."""
    per_span = per_span or degree + 2
    a, b = knots[degree], knots[-degree - 1]
    brk = sorted_unique(knots[(knots >= a) & (knots <= b)])
    g = _gauss(per_span)
    return (brk[:-1, None] + (brk[1:] - brk[:-1])[:, None] * g[None, :]).ravel()


def basis_at(knots, degree, t, nder):
    """Non-zero basis functions and derivatives 0..nder at a few parameters (NURBS Book A2.3).

    scipy's compiled ``evaluate_all_bspl`` per point and order where it exists
    (a private routine: the package's :func:`basis.basis_derivatives`
    otherwise, same numbers); for the handful of corner parameters of a cap.

    Parameters
    ----------
    knots : unwrapped periodic knots; degree : int
    t : ndarray (r,), in [0, 1); nder : int <= degree (scipy 1.10: never above it)

    Returns
    -------
    cols (r, p + 1) pole indices (wrapped), ders (r, nder + 1, p + 1); read-only arrays
    (the last space's corners are kept for the rest of the fill, :data:`_BASIS_CACHE`, :func:`forget`)

    A cap asks for the basis at its corners three times on one space (the boundary
    fit's fixed poles, :func:`fill._corner_fixed`, to the second derivative; the
    quartic's corner rows and the corner hold, :func:`hermite.held_rows`, to the
    first): the last call's parameters and their derivatives up to ``BASIS_KEEP`` are
    kept, and a call on the same knots and parameters takes its orders from them
    (scipy computes each order on its own: the same numbers).
    """
    p, m = degree, n_ctrl(knots, degree)
    t = np.asarray(t, float)
    key = (knots.tobytes(), t.tobytes(), p)
    if _BASIS_CACHE.get("key") == key and nder <= BASIS_KEEP:
        cols, ders = _BASIS_CACHE["value"]
        return cols, ders[:, :nder + 1]
    cols, ders = _basis_at(knots, p, m, t, max(nder, min(BASIS_KEEP, p)))
    cols.flags.writeable = ders.flags.writeable = False
    if nder <= BASIS_KEEP:
        _BASIS_CACHE.clear()
        _BASIS_CACHE.update(key=key, value=(cols, ders))
    return cols, ders[:, :nder + 1]


#: Derivative order kept for the corners by :func:`basis_at` (the boundary fit's 2).
BASIS_KEEP = 2
#: The last :func:`basis_at` call's key and result (read-only arrays).
_BASIS_CACHE = {}


def forget():
    """Drop the kept last space's rows (:data:`_BASIS_CACHE`, :data:`_FAIR_CACHE`).

    :func:`fill.fill` calls it first: the caches serve the stages of one fill that
    ask for the same space (three corner bases, two or three fairing rows), never a
    later fill of the same hole (a benchmark's repeats would time a cache hit, not
    the work a first fill does).
    """
    _BASIS_CACHE.clear()
    _FAIR_CACHE.clear()


def _basis_at(knots, p, m, t, nder):
    """:func:`basis_at`'s computation: cols (r, p + 1), ders (r, nder + 1, p + 1) (m poles)."""
    span = knots.searchsorted(t, side="right") - 1             # knots[span] <= t < next
    cols = (span[:, None] - p + np.arange(p + 1)) % m
    try:
        evaluate_all_bspl = deboor.evaluate_all_bspl
        kn = np.ascontiguousarray(knots, float)
        ders = np.array([[evaluate_all_bspl(kn, p, float(x), int(i), nu)[:p + 1]
                          for nu in range(nder + 1)] for x, i in zip(t, span)])
    except (ImportError, AttributeError, TypeError, ValueError):
        ders = basis.basis_derivatives(knots, p, span, t, nder)
    return cols, ders.reshape(t.size, nder + 1, p + 1)


def basis_rows(knots, degree, t, nder):
    """:func:`basis_at` for many parameters: one vectorised NURBS Book A2.3
    (:func:`basis.basis_derivatives`), same layout.

    Parameters
    ----------
    knots : unwrapped periodic knots; degree : int; t : ndarray (r,), in [0, 1)
    nder : int <= degree

    Returns
    -------
    cols (r, p + 1) pole indices (wrapped), ders (r, nder + 1, p + 1)
    """
    p, m = degree, n_ctrl(knots, degree)
    t = np.asarray(t, float)
    span = np.searchsorted(knots, t, side="right") - 1
    cols = (span[:, None] - p + np.arange(p + 1)) % m
    ders = basis.basis_derivatives(knots, p, span, t, nder)
    return cols, ders.reshape(t.size, nder + 1, p + 1)


def span_table(knots, degree):
    """Non-empty spans of the period: left ends, widths and left-break multiplicities, (S,) each.

    The multiplicity of the break at a span's left end is the number of basis
    functions whose support starts there (Schoenberg-Whitney: a least-squares
    fit is regular when every span holds at least that many distinct points).
    """
    a, b = knots[degree], knots[-degree - 1]
    brk, mult = sorted_unique(knots[(knots >= a) & (knots <= b)], return_counts=True)
    return brk[:-1], brk[1:] - brk[:-1], mult[:-1]


@functools.lru_cache(maxsize=None)
def _gauss_table(q):
    """Row j: the j Gauss-Legendre nodes on [0, 1], zero-padded, shape (q + 1, q)."""
    tab = np.zeros((q + 1, q))
    for j in range(1, q + 1):
        tab[j, :j] = _gauss(j)
    return tab


def gauss_points(left, width, counts):
    """``counts[i]`` Gauss-Legendre points in span i, in span order, shape (sum(counts),).

    Parameters
    ----------
    left, width : ndarray (S,), the spans (:func:`span_table`)
    counts : ndarray of int (S,), >= 1
    """
    counts = np.asarray(counts, int)
    if counts.size and (counts == counts[0]).all():       # one count: an outer product
        return (left[:, None] + width[:, None] * _gauss(int(counts[0]))[None]).ravel()
    tab = _gauss_table(int(counts.max()))
    sidx = np.repeat(np.arange(counts.size), counts)
    loc = np.arange(sidx.size) - np.repeat(np.cumsum(counts) - counts, counts)
    return left[sidx] + width[sidx] * tab[counts[sidx], loc]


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


def fit_fixed(knots, degree, t, values, fixed=None, fixed_values=None, A=None):
    """Least-squares fit in a periodic space with some poles given.

    Minimises ``|A x - values|`` over the free poles (``A`` the collocation
    matrix at ``t``), the poles ``fixed`` being ``fixed_values``: with the
    corners of a polar cap fixed, the free poles of the sides decouple and
    the normal matrix is banded (sparse LU, no KKT system).

    Parameters
    ----------
    knots, degree : the space
    t : ndarray, shape (k,)
    values : ndarray, shape (k, d)
    fixed : ndarray of int, shape (f,), optional
    fixed_values : ndarray, shape (f, d)
    A : sparse (k, m), optional : the collocation matrix, if known

    Returns
    -------
    ndarray, shape (m, d) : poles
    """
    values = np.asarray(values, float).reshape(len(t), -1)
    A = collocation(knots, degree, t)[0] if A is None else A
    m = A.shape[1]
    x = np.zeros((m, values.shape[1]))
    if fixed is None or not len(fixed):
        return _solve_lsq(A, values)
    free = np.setdiff1d(np.arange(m), fixed)
    x[fixed] = fixed_values
    A = A.tocsc()
    rhs = values - A[:, fixed] @ x[fixed]
    x[free] = _solve_lsq(A[:, free], rhs)
    return x


def _cyclic_free_order(m, fixed):
    """Free pole indices in cyclic order starting right after a fixed pole, (m - f,)."""
    isfree = np.ones(m, bool)
    isfree[fixed] = False
    after = (~isfree[:-1] & isfree[1:]).nonzero()[0]             # fixed, next one free
    start = after[0] + 1 if after.size else 0          # else the last pole is fixed: 0
    order = (np.arange(m) + start) % m             # start .. m - 1, then 0 .. start - 1
    return order[isfree[order]]


def design_rows(knots, degree, t):
    """Non-zero basis values at t and their (wrapped) pole indices, both (k, p + 1).

    scipy's compiled de Boor: its private ``_make_design_matrix`` where it
    exists (``BSpline.design_matrix`` runs Python-level checks and builds a
    sparse matrix around it), the public function otherwise (same numbers).
    t must lie in the domain.
    """
    p, m = degree, knots.size - 2 * degree - 1                     # n_ctrl
    data, idx = _raw_design(knots, p, t)
    return data, idx % m


def _raw_design(knots, p, t):
    """:func:`design_rows` before the wrap: values and unwrapped pole indices (k, p + 1)."""
    data, idx = deboor.design_rows(t, knots, p, True)
    return data.reshape(-1, p + 1), idx.reshape(-1, p + 1)


def first_derivative_rows(knots, p, t):
    """First derivatives of the p + 1 non-zero degree-p basis functions at t, (k, p + 1),
    and their unwrapped pole indices (k, p + 1).

    From the degree p - 1 rows of the same knots (scipy's compiled de Boor, one call;
    NURBS Book eq. 2.9): with ``s`` the knot span of t,

        ``N'_{i,p} = p N_{i,p-1} / (u_{i+p} - u_i) - p N_{i+1,p-1} / (u_{i+p+1} - u_{i+1})``,
        ``i = s - p .. s``,

    where the degree p - 1 functions ``N_{s-p+1..s, p-1}`` are the only non-zero ones and a
    zero denominator (a knot of multiplicity p + 1) drops its term.  The same rows as A2.3
    (:func:`nurbs.basis.basis_derivatives`) to rounding.  t strictly inside the spans
    (a point on a knot may take the degree p - 1 span to the right of the degree-p one).
    """
    kn = np.ascontiguousarray(knots, float)
    low, idx = _raw_design(kn, p - 1, t)                 # N_{s-p+1 .. s, p-1}, (k, p)
    i = idx[:, :1] - 1 + np.arange(p + 1)                # (k, p + 1): s - p .. s
    den0, den1 = kn.take(i + p) - kn.take(i), kn.take(i + p + 1) - kn.take(i + 1)
    a, b = np.zeros(i.shape), np.zeros(i.shape)
    a[:, 1:], b[:, :-1] = low, low                       # N_{i,p-1}, N_{i+1,p-1}
    a = np.divide(a, den0, out=np.zeros(i.shape), where=den0 > 0)
    b = np.divide(b, den1, out=np.zeros(i.shape), where=den1 > 0)
    return p * (a - b), i


def _grouped_rows(B, cols):
    """Collocation rows of ``BSpline.design_matrix`` grouped by span, or None.

    ``B, cols`` (k, p + 1): :func:`design_rows`.  Returns (B (S, q, p + 1),
    cols (S, p + 1)) when the points come in runs of
    q that share their p + 1 columns (as :func:`sample_params` gives them), so
    the normal equations can be assembled per span (S x (p + 1)^2 products
    instead of k x (p + 1)^2 scattered ones).

    A row of periodic design rows is ``q`` consecutive poles modulo m (its span's),
    so its first column determines it: runs and blocks are found on that column
    alone (a reduction along the rows' short axis cost 3-4 x the rest: 33 -> 8 us at
    560 rows), with the same grouping.
    """
    k = cols.shape[0]
    if not k:
        return None
    c0 = cols[:, 0]
    # runs (np.sum / np.all as the ufuncs' reduce: the same counts)
    S = int(np.add.reduce(c0[1:] != c0[:-1])) + 1
    q = k // S
    # S runs and S blocks of q rows that each repeat their first row: the runs are the blocks
    if q * S != k or not np.logical_and.reduce(c0.reshape(S, q) == c0[::q, None], axis=None):
        return None
    return B.reshape(S, q, -1), cols[::q]


def spline_values(B, cols, poles):
    """Values at the design rows' points of splines with these poles, (k, d).

    ``B, cols`` (k, p + 1) from :func:`design_rows`, poles (m, d):
    ``sum_j B[k, j] poles[cols[k, j]]`` (NURBS Book A3.1 on the non-zero basis
    values), one batched (r, p + 1) x (p + 1, d) product per span when the
    points come in runs sharing their columns (:func:`sample_params`), an
    einsum over the gathered poles otherwise.
    """
    grp = _grouped_rows(B, cols)
    if grp is None:
        return np.einsum("kj,kjd->kd", B, poles.take(cols, axis=0))
    Bs, cs = grp                                                  # (S, r, p + 1), (S, p + 1)
    # ndarray.take: the rows fancy indexing gathers, without its per-row memcpy (3-15x)
    return np.matmul(Bs, poles.take(cs, axis=0)).reshape(B.shape[0], -1)


def _padded_rows(B, cols):
    """Collocation rows grouped by span, zero-padded to the longest run.

    ``B, cols`` (k, p + 1): :func:`design_rows` of points sorted by span (any
    number per span).  Returns (B (S, q, p + 1), cols (S, p + 1), valid (S, q)
    bool or None when every span has q points): zero rows add nothing to the
    local Gram matrices, so spans with fewer points need no other code.
    """
    c0 = cols[:, 0]
    # a span = its first pole
    first = np.empty(c0.size, bool)
    first[:1] = True
    np.not_equal(c0[1:], c0[:-1], out=first[1:])
    first = first.nonzero()[0]
    counts = np.empty(first.size, int)
    counts[:-1], counts[-1:] = first[1:] - first[:-1], cols.shape[0] - first[-1:]
    q = int(np.maximum.reduce(counts))           # ndarray.max / .all as the ufuncs' reduce
    if np.logical_and.reduce(counts == q):
        return B.reshape(first.size, q, -1), cols.take(first, axis=0), None
    valid = np.arange(q)[None, :] < counts[:, None]
    Bp = np.zeros((first.size, q, B.shape[1]))
    Bp[valid] = B
    return Bp, cols.take(first, axis=0), valid


@functools.lru_cache(maxsize=None)
def _triu(q):
    """``np.triu_indices(q)``, cached."""
    return np.triu_indices(q)


@functools.lru_cache(maxsize=None)
def _triu_flat(q):
    """Flat indices ``i q + j`` (q (q + 1) / 2,) of :func:`_triu`'s pairs, cached, read-only."""
    iu, ju = np.triu_indices(q)
    flat = iu * q + ju
    flat.flags.writeable = False
    return flat


def _upper(G):
    """``G[:, iu, ju]`` (S, q (q + 1) / 2) for local Gram matrices G (S, q, q), pairs i <= j
    of :func:`_triu`: one ``take`` on the flattened matrices (the same entries, a copy)."""
    S, q = G.shape[0], G.shape[1]
    return G.reshape(S, q * q).take(_triu_flat(q), axis=1)


class BandedFit:
    """Least squares in a periodic space with fixed poles that cut the period (banded).

    With the poles of every corner of a polar cap fixed, no basis function
    row couples free poles on both sides of a corner, so the free poles in
    cyclic order from a corner give a banded SPD normal matrix (bandwidth
    ``degree``): assembled per span (points of one span share their columns:
    local Gram matrices ``B_s^T B_s`` by batched products), factored once by
    LAPACK's banded Cholesky (:func:`solve_spd_banded`, by the first :meth:`solve`,
    which keeps the factor); :meth:`solve` then serves any number of
    right-hand sides -- O(m) work, no sparse matrices.

    ``ok`` is False when the structure is not banded (then use
    :func:`fit_fixed`).  The points must be sorted; spans may hold different
    numbers of them (:func:`_padded_rows`).

    Parameters
    ----------
    knots, degree : the space
    t : ndarray (k,), sorted fit points (:func:`sample_params`, :func:`gauss_points`)
    fixed : ndarray of int (f,), the fixed poles
    """

    def __init__(self, knots, degree, t, fixed):
        p, m = degree, n_ctrl(knots, degree)
        self.ok = False
        B, cols, self.valid = _padded_rows(*design_rows(knots, p, np.asarray(t, float)))
        free = _cyclic_free_order(m, fixed)
        nf = free.size
        pos = np.full(m, -1)
        pos[free] = np.arange(nf)
        P = pos.take(cols)                                          # (S, p + 1)
        iu, ju = _triu(p + 1)                                       # local pairs i <= j
        pi, pj = P.take(iu, axis=1), P.take(ju, axis=1)
        pair = (pi >= 0) & (pj >= 0)
        band = (pj - pi)[pair]
        if band.size and (np.maximum.reduce(band) > p or np.minimum.reduce(band) < 0):
            return
        G = np.matmul(B.transpose(0, 2, 1), B)                      # (S, p+1, p+1)
        ab = np.bincount((p - band) * nf + pj[pair], weights=_upper(G)[pair],
                         minlength=(p + 1) * nf).reshape(p + 1, nf)
        self.ab, self.chol = ab, None                # factored by the first solve
        self.B, self.cols, self.P, self.m = B, cols, P, m
        self.touch = np.logical_or.reduce(P < 0, axis=1).nonzero()[0]   # spans seeing a fixed pole
        self.fixed, self.free, self.ok = fixed, free, True

    def solve(self, values, fixed_values):
        """Poles (m, d) and the fitted values at t (k, d) for ``values`` (k, d)."""
        B, cols, P = self.B, self.cols, self.P
        S, q = B.shape[:2]
        d = values.shape[1]
        x = np.zeros((self.m, d))
        x[self.fixed] = fixed_values
        if self.valid is None:
            vals = values.reshape(S, q, d)
        else:                                                       # zero rows: no weight
            vals = np.zeros((S, q, d))
            vals[self.valid] = values
        # the fixed poles' part of the data (x is 0 elsewhere: other spans keep their values)
        r = vals.copy()
        t = self.touch
        r[t] -= np.matmul(B[t], x.take(cols[t], axis=0))
        g_loc = np.matmul(B.transpose(0, 2, 1), r)                  # (S, p+1, d)
        ok = P >= 0
        g = np.bincount((P[ok][:, None] * d + np.arange(d)).ravel(), weights=g_loc[ok].ravel(),
                        minlength=self.free.size * d).reshape(-1, d)
        if self.chol is None:
            x[self.free], self.chol = solve_spd_banded(self.ab, g)
        else:
            x[self.free] = cho_solve_banded((self.chol, False), g)
        got = np.matmul(B, x.take(cols, axis=0))
        return x, got.reshape(-1, d) if self.valid is None else got[self.valid]


def banded_fit_fixed(knots, degree, t, values, fixed, fixed_values):
    """:func:`fit_fixed` by a banded solve, for fixed poles that cut the period (:class:`BandedFit`).

    Returns
    -------
    poles (m, d), fitted values at t (k, d) ; or None when the structure is
    not banded (then use :func:`fit_fixed`).
    """
    fit = BandedFit(knots, degree, t, fixed)
    if not fit.ok:
        return None
    values = np.asarray(values, float).reshape(len(t), -1)
    return fit.solve(values, np.asarray(fixed_values, float).reshape(len(fixed), -1))


def corner_poles(knots, degree, u, M=None):
    """Indices of the poles whose basis functions are non-zero at the parameters u.

    At a knot of multiplicity ``degree - 2`` these are 3 poles, and value, first
    and second derivative there (both sides) depend on them only: "value V,
    derivatives 0" is "these poles = V".  Shape (len(u), q).  ``M``: the dense
    collocation matrix at u, if known.
    """
    if M is None:
        M = collocation(knots, degree, np.asarray(u, float))[0].toarray()
    q = int((np.abs(M) > 1e-13).sum(axis=1).max())
    return np.argsort(-np.abs(M), axis=1, kind="stable")[:, :q]


def represent(curve, knots, degree):
    """Poles of ``curve`` (homogeneous, treated as non-rational) in a containing space.

    Exact to rounding when the curve's space lies in the target one
    (checked: raises :class:`FillError` otherwise).

    Returns
    -------
    ndarray, shape (m, d + 1)
    """
    t = sample_params(knots, degree)
    return represent_samples(knots, degree, t, curve.homogeneous_derivatives(t, 0)[:, 0])


def represent_samples(knots, degree, t, vals):
    """Poles of a function of the space from its values ``vals`` (k, d) at ``t`` (k,).

    Exact to rounding when the function lies in the space (checked: raises
    :class:`FillError` otherwise); ``t`` must be unisolvent
    (:func:`sample_params` with >= degree + 1 points per span).
    """
    A = collocation(knots, degree, t)[0]
    cpw = _solve_lsq(A, vals)
    err = np.abs(A @ cpw - vals).max()
    if err > 1e-9 * max(np.abs(vals).max(), TINY):
        raise FillError(f"internal: curve does not lie in the target spline space"
                        f" (error {err:.1e})")
    return cpw


def _solve_lsq(A, vals):
    """Least squares by the sparse normal equations."""
    return splinalg.splu((A.T @ A).tocsc()).solve(np.asarray(A.T @ vals))


def curve(knots, degree, points):
    """Non-rational periodic :class:`Curve` in the space."""
    return Curve(degree, knots, points, periodic=True)


def _breaks_mults(c, tol=1e-12):
    """Breaks in [0, 1) of a periodic curve and their multiplicities."""
    p, m = c.degree, c.n_ctrl
    k = np.mod(c.knots[p:p + m] - c.domain[0], c.period)
    k[k > c.period - tol] = 0.0
    k = np.sort(k)
    new = np.concatenate(([True], np.diff(k) > tol))
    starts = new.nonzero()[0]
    return k[starts], np.diff(np.append(starts, k.size))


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


def cyclic_lsq(rows, cols, r, m, regular=0.0, extra=None, groups=None, gram=None):
    """Least squares ``min |M x - r|^2 + eps |x|^2`` for a cyclic-banded collocation M.

    ``M[k, cols[k, j]] = rows[k, j]`` (every row touches q consecutive poles
    modulo m, as a periodic B-spline row does).  Interleaving the unknowns
    ``0, m-1, 1, m-2, ...`` turns the cyclic band of half-width q - 1 into an
    ordinary band of half-width 2 q - 1, so the SPD normal equations go to
    LAPACK's banded Cholesky (:func:`solve_spd_banded`): O(m q^2), no sparse matrices.

    (Measured and not used: the natural order at half-width h = q - 1 with the
    wrap-around block K = A[:h, m-h:] moved out by Sherman-Morrison-Woodbury,
    ``A + W W^T`` banded for ``W = [sqrt(s) I; -K^T / sqrt(s)]`` on the first and
    last h unknowns, then ``x = y + Z (I - W^T Z)^{-1} W^T y``, ``y, Z = (A + W
    W^T)^{-1} (b, W)``: exact to 4e-15, but dpbsv's cost here is in its h + d
    right-hand sides, not the factor: 137 and 466 poles, d = 6: 51 -> 141 us and
    161 -> 305 us.)

    Parameters
    ----------
    rows : ndarray (k, q), cols : ndarray of int (k, q), r : ndarray (k,) or (k, d)
    m : int, number of unknowns
    regular : float, ``eps`` relative to the largest diagonal entry
    extra : (rows (e, q), cols (e, q), r (e,) or (e, d)), optional
        A few more rows of M, assembled one by one (the main rows keep their
        per-span Gram matrices when they come in runs sharing their columns).
    groups : (B (S, q', q), cols (S, q)), optional
        The main rows already grouped by span (:func:`_grouped_rows`), when the
        caller built them so (``cols`` is then not read).
    gram : ndarray (S, q, q), optional
        With ``groups``: Gram matrices of more rows per span (rows with a zero
        right-hand side, such as the roughness rows of :func:`faired_lsq`), added
        to the spans' own ``B_s^T B_s``.

    Returns
    -------
    x : ndarray (m,) or (m, d)
    """
    q = rows.shape[1]
    half = min(2 * q - 1, m - 1)
    pos = interleaved(m)[1]
    r2 = r.reshape(r.shape[0], -1)
    d = r2.shape[1]
    grp = _grouped_rows(rows, cols) if groups is None else groups
    if grp is None:                      # one "span" per row
        Bs, cs, rs = rows[:, None, :], cols, r2[:, None, :]
    else:                                # rows sharing their columns: local Gram matrices
        Bs, cs = grp
        rs = r2.reshape(Bs.shape[0], Bs.shape[1], d)
    if extra is not None:
        Be, ce, re = extra
        Bt, Bte = Bs.transpose(0, 2, 1), Be[:, :, None]
        G = np.concatenate([np.matmul(Bt, Bs), np.matmul(Bte, Be[:, None, :])])
        gl = np.concatenate([np.matmul(Bt, rs), np.matmul(Bte, re.reshape(len(Be), 1, d))])
        P = pos[np.concatenate([cs, ce])]
    else:
        Bt = Bs.transpose(0, 2, 1)
        G, gl = np.matmul(Bt, Bs), np.matmul(Bt, rs)                # (S, q, q), (S, q, d)
        P = pos.take(cs)
    if gram is not None:
        G[:gram.shape[0]] += gram
    ab = banded_normal(G, P, m, half, regular)
    g = np.bincount((P[:, :, None] * d + np.arange(d)).ravel(), weights=gl.ravel(),
                    minlength=m * d).reshape(m, d)
    x = solve_spd_banded(ab, g)[0][pos]
    return x.reshape((m,) + r.shape[1:])


@functools.lru_cache(maxsize=64)
def interleaved(m):
    """The unknowns' order ``0, m-1, 1, m-2, ...`` (m,) and its inverse ``pos`` (m,)
    (``pos[order] = arange(m)``): a cyclic band of half-width h becomes an ordinary
    one of half-width 2 h + 1 (:func:`cyclic_lsq`).  Cached: read-only arrays."""
    order = np.empty(m, int)
    order[0::2] = np.arange((m + 1) // 2)
    order[1::2] = m - 1 - np.arange(m // 2)
    pos = np.empty(m, int)
    pos[order] = np.arange(m)
    order.flags.writeable = pos.flags.writeable = False
    return order, pos


def banded_normal(G, P, m, half, regular=0.0):
    """Upper banded form ``ab`` (half + 1, m) of ``sum_s G_s`` placed at the (interleaved)
    positions ``P`` (S, q) of the local Gram matrices G (S, q, q), with the Tikhonov term
    ``regular`` x the largest diagonal entry added (:func:`cyclic_lsq`).

    Only the local pairs i <= j are read (G symmetric); a pole met twice in a row
    (m < q) gets both.
    """
    q = G.shape[1]
    iu, ju = _triu(q)
    pi, pj = P.take(iu, axis=1), P.take(ju, axis=1)
    lo, hi = np.minimum(pi, pj), np.maximum(pi, pj)
    w = _upper(G)
    if m < q:
        w = np.where((lo == hi) & (iu != ju), 2 * w, w)
    ab = np.bincount(((half + lo - hi) * m + hi).ravel(), weights=w.ravel(),
                     minlength=(half + 1) * m).reshape(half + 1, m)
    ab[half] += regular * max(np.maximum.reduce(ab[half]), 1e-300)     # ndarray.max
    return ab


#: The last :func:`fairing_rows` (key and rows; read-only arrays).
_FAIR_CACHE = {}


def fairing_rows(knots, degree, order=1):
    """Least-squares rows of the roughness ``int |x^(order)(u)|^2 du`` of a periodic spline.

    ``degree`` Gauss-Legendre points per non-empty span, each row the
    ``order``-th derivatives of the non-zero basis functions (NURBS Book
    A2.3) times ``sqrt(weight x span width)``, so that ``|F x|^2`` is the
    Gauss quadrature of the integral (exact up to degree ``2 degree - 1`` of
    the integrand).  A tiny span between two close breaks weighs its
    poles' differences by ~ 1 / width: appended to a fit, these rows damp
    the poles that the fit's few points there leave free (they would
    otherwise jump and make the surface ripple across that span).

    Returns
    -------
    rows (k, p + 1), cols (k, p + 1) int (wrapped pole indices), in span order;
    the last space's rows are kept for the rest of the fill (read-only; :func:`forget`).
    """
    key = (np.asarray(knots, float).tobytes(), degree, order)
    if _FAIR_CACHE.get("key") == key:
        return _FAIR_CACHE["rows"]
    p, m = degree, n_ctrl(knots, degree)
    left, width, _ = span_table(knots, p)
    g = _gauss(p)
    t = (left[:, None] + width[:, None] * g[None]).ravel()
    if order == 1:          # one compiled call of degree p - 1 (eq. 2.9), not A2.3 in numpy
        d, first = first_derivative_rows(knots, p, t)
    else:
        span = basis.find_span(knots, p, t, m + p)
        d = basis.basis_derivatives(knots, p, span, t, order)[:, order]
        first = span[:, None] - p + np.arange(p + 1)
    w = np.sqrt((width[:, None] * _gauss_weights(p)[None]).ravel())
    out = d * w[:, None], first % m
    for a in out:
        a.flags.writeable = False
    _FAIR_CACHE.clear()
    _FAIR_CACHE.update(key=key, rows=out)     # a cap asks 2-3 times for its own space
    return out


def fairing_gram(knots, degree, order=1):
    """Per-span Gram matrices ``F_s^T F_s`` of :func:`fairing_rows`, (S, p + 1, p + 1).

    ``degree`` rows a span, sharing the span's p + 1 columns (``fairing_rows``'
    cols[::degree]); they depend on the knots only, so they are formed once per
    space (cached with the rows, read-only) and scaled by each fit's weight.
    """
    F, _ = fairing_rows(knots, degree, order)
    G = _FAIR_CACHE.get("gram")
    if G is None:
        Fs = F.reshape(-1, degree, degree + 1)
        G = np.matmul(Fs.transpose(0, 2, 1), Fs)
        G.flags.writeable = False
        _FAIR_CACHE["gram"] = G
    return G


def faired_lsq(rows, cols, r, m, knots, degree, fair, regular=0.0, order=1, scale=None,
               extra=None):
    """:func:`cyclic_lsq` with the roughness rows of :func:`fairing_rows` appended.

    ``min |M x - r|^2 + mu |F x|^2 + eps |x|^2`` with ``mu = fair * scale / m``,
    ``scale = sum(M^2)`` unless given: the fit's weight per pole against the
    roughness of a function that varies once per period (``|F x|^2 ~ |x|^2``
    there), so ``fair`` is dimensionless and a tiny span is damped as strongly
    as its width demands (its own ``|F|^2 ~ 1 / width`` does not dilute mu).
    ``extra``: more rows, as in :func:`cyclic_lsq` (not in ``scale``).
    """
    F, fc = fairing_rows(knots, degree, order)
    scale = np.einsum("kj,kj->", rows, rows) if scale is None else scale
    mu = fair * scale / m
    r2 = r.reshape(r.shape[0], -1)
    d = r2.shape[1]
    grp = _grouped_rows(rows, cols)
    fcs = fc[::degree]
    if grp is not None and grp[1].shape == fcs.shape and \
            np.logical_and.reduce(grp[1] == fcs, axis=None):
        # the fit's points come per span (sample_params): the span's roughness rows
        # share its columns and have a zero right-hand side, so they add mu F_s^T F_s
        # (formed once per space, fairing_gram) to its local Gram matrix
        x = cyclic_lsq(rows, None, r2, m, regular, extra, groups=grp,
                       gram=mu * fairing_gram(knots, degree, order))
    else:
        F = np.sqrt(mu) * F
        x = cyclic_lsq(np.concatenate([rows, F]), np.concatenate([cols, fc]),
                       np.concatenate([r2, np.zeros((F.shape[0], d))]), m, regular, extra)
    return x.reshape((m,) + r.shape[1:])
