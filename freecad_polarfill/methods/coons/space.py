"""Spline spaces of the Coons construction, and exact changes of space by collocation.

Every linear step of Yang 2006 §6-§8 (sums of products of a linear factor and
a 4D spline, making boundary data compatible, raising the bicubic blends to the
patch's space) produces a spline that lies *exactly* in a known space
``S(p, U)``: degree ``p``, clamped knots ``U``.  Its poles are then the
solution of the collocation system at the Greville abscissae of ``S(p, U)``
(Schoenberg-Whitney holds there for interior multiplicities <= p, de Boor,
*A Practical Guide to Splines*, XIII), which reproduces the spline up to
round-off.  This replaces chains of degree elevations (NURBS Book A5.9),
knot refinements (A5.4) and symbolic products (Piegl & Tiller 1997) by one
solve per space, shared by all curves of that space.

Knots of different curves closer than ``KNOT_TOL`` relative to the domain are
one knot (round-off of Möbius maps and splits).
"""
from functools import lru_cache

import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import lapack, lu_factor
from scipy.sparse.linalg import splu

from ...nurbs.tolerances import KNOT_TOL
from .spline4 import Spline, evaluate_bs, spline

#: Above this many poles the collocation system is solved as a sparse (banded) one.
DENSE_MAX = 160
#: From this many entries (rows x columns) on :func:`_collocation` evaluates only each
#: row's span (timed crossover 4000-6000 at degree 5; bit-identical either way).
COLLOCATION_SPAN_MIN = 4096
#: Spaces (and merged spaces) kept for reuse; the caches are cleared when full.
CACHE_MAX = 512
_SPACES, _MERGED = {}, {}


def _collocation(t, U, p):
    """Dense collocation matrix ``N_j,p(t_i)``, shape (len(t), n) (NURBS Book A2.2 per row).

    The values of the identity's spline at t, ``evaluate_bs(U, eye(n), p, t)``
    (scipy's de Boor: each row the sum over its span's p + 1 basis functions
    of the poles' rows, exact for unit poles).  From ``COLLOCATION_SPAN_MIN``
    entries on, the same numbers bit for bit at (p + 1) / n of de Boor's work:
    the spline whose pole j is the unit vector ``e_(j mod (p + 1))`` holds in
    row i the p + 1 basis functions of its span, each alone in one column, and
    they are put into the columns ``s_i - p .. s_i`` of the span ``s_i`` de Boor
    takes (``find_interval``: the last knot <= t_i, kept in ``[p, n - 1]``).
    Below it the index work costs more than the columns it saves (callgrind,
    per Coons fill, scatter everywhere: ellipsoid -1.3 %, sphere_4gon +0.4 %, bumpy +0.7 %;
    with this threshold -1.6 %, 0.0 %, -0.9 %).

    Parameters
    ----------
    t : ndarray (m,), in the domain
    U : ndarray (n + p + 1,), clamped
    p : int

    Returns
    -------
    ndarray (m, n)
    """
    n, m = U.size - p - 1, t.size
    if n * m < COLLOCATION_SPAN_MIN:
        return evaluate_bs(U, np.eye(n), p, t)
    W = evaluate_bs(U, _unit_cycle(n, p), p, t)                        # (m, p + 1)
    first = U[p + 1:n].searchsorted(t, "right")       # s_i - p: interior knots <= t_i
    src, dst = _offsets(m, n, p)
    cols = first[:, None] + _arange(p + 1)                            # (m, p + 1)
    A = np.zeros((m, n))
    A.put(cols + dst, W.take(cols % (p + 1) + src))
    return A


@lru_cache(maxsize=256)
def _unit_cycle(n, p):
    """Poles (n, p + 1): pole j is the unit vector ``e_(j mod (p + 1))`` (do not modify)."""
    E = np.zeros((n, p + 1))
    E[np.arange(n), np.arange(n) % (p + 1)] = 1.0
    return E


@lru_cache(maxsize=256)
def _offsets(m, n, p):
    """Flat offsets (m, 1) of the rows of an (m, p + 1) and an (m, n) array (do not modify)."""
    r = np.arange(m)[:, None]
    return r * (p + 1), r * n


@lru_cache(maxsize=256)
def _arange(k):
    """``np.arange(k)``, built once (do not modify)."""
    return np.arange(k)


def _lu(A):
    """``scipy.linalg.lu_factor(A)``: the same LAPACK getrf, without its per-call checks
    (a singular matrix goes through lu_factor for its warning)."""
    lu, piv, info = lapack.dgetrf(A)
    return (lu, piv) if info == 0 else lu_factor(A, check_finite=False)


def greville(p, U):
    """Greville abscissae ``(u_{i+1} + ... + u_{i+p}) / p`` of a clamped space, shape (n,).

    From the cumulative sums of the knots (one pass); clipped to the domain.
    """
    n = U.size - p - 1
    if p == 0:
        return U[:-1].copy()
    c = U.cumsum()
    g = (c[p:p + n] - c[:n]) / p
    np.minimum(np.maximum(g, U[p], out=g), U[n], out=g)
    return g


def clear_caches():
    """Forget the spaces of earlier fills (each fill builds its own, once)."""
    _SPACES.clear()
    _MERGED.clear()


def space_of(degree, knots):
    """The :class:`Space` of ``(degree, knots)``, built once and reused (factored matrix)."""
    U = np.asarray(knots, dtype=float)
    key = (int(degree), U.tobytes())
    sp = _SPACES.get(key)
    if sp is None:
        if len(_SPACES) >= CACHE_MAX:
            _SPACES.clear()
        sp = _SPACES[key] = Space(degree, U)
    return sp


class Space:
    """A clamped spline space ``S(p, U)`` with its factored Greville collocation matrix.

    Parameters
    ----------
    degree : int
    knots : ndarray, shape (n + p + 1,)
        Clamped.
    """

    def __init__(self, degree, knots):
        self.degree, self.knots = int(degree), np.asarray(knots, dtype=float)
        p, U = self.degree, self.knots
        self.n = U.size - p - 1
        self.greville = greville(p, U)
        if self.n > DENSE_MAX:
            B = BSpline.design_matrix(self.greville, U, p)
            self._lu, self._dense = splu(B.tocsc()), False
        else:
            self._lu, self._dense = _lu(_collocation(self.greville, U, p)), True
        self._from = {}

    def solve(self, values):
        """Poles, shape (n, d), of the spline of this space with ``values`` at the Greville points."""
        if self._dense:             # scipy.linalg.lu_solve's LAPACK call (getrs), no checks
            x, info = lapack.dgetrs(self._lu[0], self._lu[1], values)
            if info < 0:
                raise ValueError(f"illegal value in argument {-info} of LAPACK getrs")
            return x
        return self._lu.solve(values)

    def curve(self, values):
        """The non-rational :class:`Spline` interpolating ``values`` (n, d)."""
        return Spline(self.degree, self.knots, self.solve(values))

    def matrix_from(self, degree, knots):
        """``R`` (n, m) with poles_here = R @ poles_there for a subspace ``S(degree, knots)``."""
        key = (int(degree), np.asarray(knots, float).tobytes())
        R = self._from.get(key)
        if R is None:
            R = self._from[key] = self.solve(_collocation(self.greville,
                                                          np.asarray(knots, float), degree))
        return R


def merged_space(curves, degree=None, extra=0):
    """The smallest clamped space holding every curve (after ``extra`` orders more).

    Parameters
    ----------
    curves : sequence of Curve
        Open, on one domain.
    degree : int, optional
        Lower bound on the degree.
    extra : int or sequence of int
        Per curve, how much its degree and knot multiplicities are raised
        (1 for a product with a linear factor).

    Returns
    -------
    Space
        Degree ``P = max(p_i + e_i)``; at every interior break the
        multiplicity is the largest ``m_i + P - p_i`` (degree elevation keeps
        the continuity, NURBS Book §5.5), capped at ``P``.
    """
    return merged_spaces([curves], degree, [extra])[0]


def merged_spaces(groups, degree=None, extras=None):
    """:func:`merged_space` of several lists of curves, the knots of all in one pass.

    Parameters
    ----------
    groups : list of sequence of Curve
    degree : int, optional
    extras : list of (int or sequence of int), optional
        ``extra`` per group (0 by default).

    Returns
    -------
    list of Space
    """
    extras = [0] * len(groups) if extras is None else extras
    extras = [[e] * len(c) if e.__class__ is int or np.ndim(e) == 0 else [int(x) for x in e]
              for c, e in zip(groups, extras)]
    keys = [(tuple((c.degree, c.knots.tobytes()) for c in curves), tuple(e), degree)
            for curves, e in zip(groups, extras)]
    miss = [i for i, k in enumerate(keys) if k not in _MERGED]
    if miss:
        if len(_MERGED) + len(miss) > CACHE_MAX:
            _MERGED.clear()
        knots = merged_knots_many([groups[i] for i in miss], degree, [extras[i] for i in miss])
        for i, (P, U) in zip(miss, knots):
            _MERGED[keys[i]] = space_of(P, U)
    return [_MERGED[k] for k in keys]


def merged_knots_many(groups, degree, extras, caps=None):
    """Degree and knots of :func:`merged_space` for several lists of curves at once.

    Per list: one curve's interior knots closer than ``KNOT_TOL`` (relative to
    the first curve's domain) are one break, its value the group's first knot,
    its multiplicity the group's size ``+ P - p`` (at most the curve's cap, if
    given); the breaks of all curves, in a stable sort, are merged within the
    same tolerance (value: the first), taking the largest multiplicity, capped
    at ``P``.  Segmented over all curves of all lists: one concatenation, one
    lexsort and one ``reduceat`` instead of a dozen numpy calls per list.

    Parameters
    ----------
    groups : list of sequence of Curve
    degree : int or None
        Lower bound on every degree.
    extras : list of sequence of int
        Per list, per curve.
    caps : list of sequence of (int or None), optional
        Per list, per curve: the largest multiplicity its breaks ask for (None:
        no cap).  A cap of 1 puts a curve's breaks into the space without its
        lower continuity there (:func:`bcross._lean_spaces`' leaner spaces).

    Returns
    -------
    list of (int, ndarray)
    """
    G = len(groups)
    Pl = [max([c.degree + e for c, e in zip(cs, ex)] + [degree or 0])
          for cs, ex in zip(groups, extras)]
    P = np.array(Pl)
    ends = np.array([(c[0].knots[c[0].degree], c[0].knots[-c[0].degree - 1]) for c in groups],
                    dtype=float).reshape(G, 2)
    tol = KNOT_TOL * np.maximum(np.maximum(1.0, np.abs(ends).max(axis=1)),
                                ends[:, 1] - ends[:, 0])
    # per curve with interior knots: the knots, their count, its list, P - p, its cap
    inner, lens, gids, offs, top = [], [], [], [], []
    for g, curves in enumerate(groups):
        Pg, cg = Pl[g], None if caps is None else caps[g]
        for i, c in enumerate(curves):
            p, U = c.degree, c.knots
            m = U.size - 2 * p - 2
            if m > 0:
                inner.append(U[p + 1:p + 1 + m])
                lens.append(m)
                gids.append(g)
                offs.append(Pg - p)
                top.append(Pg if cg is None or cg[i] is None else cg[i])
    counts = np.zeros(G, int)
    if inner:
        v = np.concatenate(inner)
        lens = np.array(lens)
        cid = np.repeat(np.arange(lens.size), lens)
        gid = np.array(gids)[cid]
        t = tol[gid]
        start = np.empty(v.size, bool)
        start[0] = True
        np.greater(v[1:] - v[:-1], t[1:], out=start[1:])
        start[1:] |= cid[1:] != cid[:-1]
        i = np.flatnonzero(start)                                  # breaks of each curve
        vals = v[i]
        mult = np.diff(np.append(i, v.size)) + np.array(offs)[cid[i]]   # continuity kept
        if caps is not None:
            mult = np.minimum(mult, np.array(top)[cid[i]])
        g = gid[i]
        order = np.lexsort((vals, g))                               # stable: curve order
        vals, mult, g = vals[order], mult[order], g[order]
        start = np.empty(vals.size, bool)
        start[0] = True
        np.greater(vals[1:] - vals[:-1], tol[g[1:]], out=start[1:])
        start[1:] |= g[1:] != g[:-1]
        j = np.flatnonzero(start)
        vals, g = vals[j], g[j]
        mult = np.minimum(np.maximum.reduceat(mult, j), P[g])
        counts = np.bincount(g, minlength=G)
    else:
        vals, mult, g = np.zeros(0), np.zeros(0, int), np.zeros(0, int)
    # every list's knots in one repeat: [a, breaks..., b] with counts [P + 1, mult..., P + 1]
    first = np.cumsum(counts) - counts                  # of each list's breaks
    at_a = first + 2 * np.arange(G)                     # where each list's a goes
    V, M = np.empty(vals.size + 2 * G), np.empty(vals.size + 2 * G, int)
    V[at_a], V[at_a + counts + 1] = ends[:, 0], ends[:, 1]
    M[at_a] = M[at_a + counts + 1] = P + 1
    inner_at = np.arange(vals.size) + 2 * g + 1
    V[inner_at], M[inner_at] = vals, mult
    U = np.repeat(V, M)
    if not G:
        return []
    stops = np.add.reduceat(M, at_a).cumsum().tolist()
    return [(int(p), U[a:b]) for p, a, b in zip(Pl, [0] + stops[:-1], stops)]


def compatible(curves, degree=None):
    """Curves in one common space (same degree and knots), geometry unchanged.

    Parameters
    ----------
    curves : sequence of Curve
        4D non-rational (homogeneous) curves on one domain.
    degree : int, optional
        Lower bound on the common degree.

    Returns
    -------
    Space, list of Curve
    """
    sp = merged_space(curves, degree)
    vals = np.concatenate([spline(c)(sp.greville) for c in curves], axis=1)
    P = sp.solve(vals)
    d = np.cumsum([0] + [c.dim for c in curves])
    return sp, [Spline(sp.degree, sp.knots, P[:, d[i]:d[i + 1]]) for i in range(len(curves))]


def combine(terms):
    """Exact sum of ``f_i(t) * curve_i(t)``, ``f_i`` linear (or 1), as one Curve.

    Parameters
    ----------
    terms : list of (tuple (f0, f1) or None, Curve)
        Factor ``(1 - t) f0 + t f1`` on the domain (None = 1) and a curve; all
        curves open on one domain, one dimension.

    Returns
    -------
    Curve
        In the merged space of the products (degree + 1 and multiplicities
        + 1 for a linear factor), by collocation.
    """
    terms = [(f, c) for f, c in terms if f is None or abs(f[0]) + abs(f[1]) > 0.0]
    curves = [c for _, c in terms]
    sp = merged_space(curves, extra=[0 if f is None or f[0] == f[1] else 1
                                     for f, _ in terms])
    a, b = curves[0].domain
    s = (sp.greville - a) / (b - a)
    vals = 0.0
    for f, c in terms:
        x = spline(c)(sp.greville)
        vals = vals + (x if f is None else ((1.0 - s) * f[0] + s * f[1])[:, None] * x)
    return sp.curve(vals)
