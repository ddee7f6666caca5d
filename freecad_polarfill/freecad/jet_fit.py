"""Least-squares B-spline fits of sampled jets (module jets): knots, samples, one banded solve.

All sides of a hole are fitted in one problem per refinement round
(:class:`_Batch`): degree FIT_DEGREE, both ends interpolated, the nine
columns C, D, E on one knot vector, so one banded Cholesky factorisation
(normal equations, LAPACK ``pbsv``) serves all of them.  A side that misses
the tolerance has its failing knot intervals cut into equal parts, the new
grid nested in the old one (:func:`_refine_nested`: the old samples are
reused, the module jets evaluates only the new ones).
"""
import functools
import itertools

import numpy as np

from ..nurbs import deboor  # scipy's compiled design-matrix routine (see _design_rows)
from ..nurbs.banded import solve_spd_banded
from ..nurbs.lean import row_norms
from .analytic import trusted_curve

#: Degree of the least-squares jet fits.
FIT_DEGREE = 5
#: Largest number of knot intervals tried by the fit before giving up.
MAX_SPANS = 512
#: Uniform spans of the first fit (refined locally where the error is too big).
FIRST_SPANS = 12
#: Knot density factor on top of the h^(p+1) error law when refining a fit.
REFINE_SAFETY = 1.5
#: Convergence order assumed where a fit misses the tolerance.  OCC's intersection
#: curves (degree 6 to 8, short end spans) make the error there fall like h^2.5 to
#: h^3 over the first refinement, not h^6, so 3 (with REFINE_PASSED and a safety of
#: 1.8) fits the B-spline hexagon and the ellipsoid in two rounds instead of three;
#: but the polar cap's figures move with the knots (bumpy hole truth 0.031 -> 0.041,
#: over its test's bar 0.0345; ellipsoid pole spread at 1e-3 7.9e-6 -> 1.5e-5, over
#: 1e-5), so this law stays the h^(p+1) one.  (Used only without NESTED_REFINE.)
REFINE_RATE = FIT_DEGREE + 1.0
#: Refine the intervals that passed but are within REFINE_SAFETY^(p+1) of the tolerance.
REFINE_PASSED = False
#: Refine by cutting the failing knot intervals of the last round into equal parts, the
#: new grid nested in the old one (:func:`_refine_nested`: only the new samples are
#: evaluated) instead of re-placing all knots (:func:`_refine_knots`).
NESTED_REFINE = True
#: Convergence order assumed in a failing interval by :func:`_refine_nested` (measured
#: h^2.5 .. h^4 on OCC's intersection curves' short end spans and the ellipsoid).
NESTED_RATE = 3.0
#: Knot density factor on top of that law in a failing interval.
NESTED_SAFETY = 1.5
#: At most this many times as many knots in an interval per refinement round (a fit
#: far off the tolerance first learns where its error is, before reaching MAX_SPANS).
REFINE_MAX_FACTOR = 8.0


def _distinct_mask(a):
    """True at the first of each run of equal values of a sorted array (m,)."""
    keep = np.empty(a.size, dtype=bool)
    keep[:1] = True
    np.not_equal(a[1:], a[:-1], out=keep[1:])
    return keep


def _distinct(knots):
    """The distinct values of a sorted knot vector (``np.unique`` without its sort)."""
    return knots[_distinct_mask(knots)]


def _with_breaks(simple, breaks):
    """Clamped degree-FIT_DEGREE knots on [0, 1]: the simple knots ``simple``
    (sorted, in (0, 1)) plus the breaks.

    A break where the fitted columns are C^k (E on a G2 side, D on a G1 side:
    :meth:`.jet_sample._Sampler.breaks`) gets multiplicity FIT_DEGREE - max(k, 0)
    (C^k fit); simple knots closer to a break than a quarter of their spacing are dropped.
    With breaks the few knots are sorted as Python floats (:func:`_merge_breaks`: the same
    numbers as numpy's)."""
    k = FIT_DEGREE
    if breaks and all(b == b for b, _ in breaks):
        return np.array(_ENDS0 + _merge_breaks(simple.tolist(), breaks) + _ENDS1)
    if breaks:                                  # a NaN break: numpy's comparisons
        bx = np.array([b for b, _ in breaks])
        ext = np.empty(simple.size + 2)
        ext[0], ext[1:-1], ext[-1] = 0.0, simple, 1.0
        spacing = ext[1:] - ext[:-1]
        gap = 0.25 * np.minimum(spacing[:-1], spacing[1:])
        keep = np.abs(simple[:, None] - bx[None, :]).min(axis=1, initial=np.inf) > gap
        simple = np.concatenate((simple[keep], bx.repeat([k - max(c, 0) for _, c in breaks])))
        simple.sort()
    out = np.empty(simple.size + 2 * (k + 1))
    out[:k + 1], out[k + 1:-(k + 1)], out[-(k + 1):] = 0.0, simple, 1.0
    return out


#: The clamped ends of the fit's knot vectors, as lists (:func:`_with_breaks`).
_ENDS0, _ENDS1 = [0.0] * (FIT_DEGREE + 1), [1.0] * (FIT_DEGREE + 1)


def _merge_breaks(simple, breaks):
    """:func:`_with_breaks`' interior knots as a sorted list of floats: the simple knots
    ``simple`` (sorted list) farther from every break (x, c) than a quarter of the smaller
    spacing beside them, plus each break FIT_DEGREE - max(c, 0) times (no NaN among them)."""
    ext = [0.0] + simple + [1.0]
    bx = [b for b, _ in breaks]
    kept = [v for v, a, b, c in zip(simple, ext, ext[1:], ext[2:])
            if min([abs(v - x) for x in bx]) > 0.25 * min(b - a, c - b)]
    for x, c in breaks:
        kept += [x] * (FIT_DEGREE - max(c, 0))
    kept.sort()
    return kept


def _fit_knots(spans, breaks):
    """First knots: ``spans`` uniform spans plus the breaks (:func:`_with_breaks`); a
    new array each call (the uniform ones computed once per ``spans``)."""
    simple = _UNIFORM.get(spans)
    if simple is None:
        simple = _UNIFORM[spans] = np.linspace(0.0, 1.0, spans + 1)[1:-1]
        simple.flags.writeable = False
        _UNIFORM_KNOTS[spans] = _with_breaks(simple, ())
    if not breaks:
        return _UNIFORM_KNOTS[spans].copy()
    return _with_breaks(simple, breaks)


#: spans -> the interior knots of ``spans`` uniform spans on [0, 1] (:func:`_fit_knots`).
_UNIFORM = {}
#: spans -> the clamped knot vector of those spans, no breaks (copied by :func:`_fit_knots`).
_UNIFORM_KNOTS = {}


def _refine_knots(knots, xc, ratio, breaks=()):
    """New knots where the check error exceeds the tolerance (de Boor's
    equidistribution of the knot density).

    ``ratio`` (m,) is error / tolerance at the check parameters ``xc``.  The
    error of a degree-p least-squares fit falls like h^(p+1), so an interval
    with worst ratio r needs f = REFINE_SAFETY r^(1/(p+1)) times as many knots
    (at least 1: intervals are never merged); where r > 1 the order assumed is
    REFINE_RATE instead (measured: far from the asymptotic range).  The safety applies to the
    intervals that passed too (those above REFINE_SAFETY^-(p+1) of the
    tolerance): refining their neighbours moves their error, and a third
    round costs more than the few knots.  The new simple knots equidistribute that density (the
    inverse of its piecewise linear integral at integer levels), so the
    refinement is not restricted to whole subdivisions (8 uniform spans that
    need 12 get 12, not 16); the breaks are added back (:func:`_with_breaks`).
    """
    br = _distinct(knots)
    cell = np.searchsorted(br, xc, side="right") - 1
    np.clip(cell, 0, br.size - 2, out=cell)
    worst = np.zeros(br.size - 1)
    start = np.flatnonzero(_distinct_mask(cell))              # cell is sorted (xc is)
    worst[cell[start]] = np.maximum.reduceat(ratio, start)
    fail = worst > 1.0
    rate = np.where(fail, REFINE_RATE, FIT_DEGREE + 1.0)
    density = np.clip(REFINE_SAFETY * worst ** (1.0 / rate), 1.0, REFINE_MAX_FACTOR)
    if not REFINE_PASSED:
        density[~fail] = 1.0
    cum = np.zeros(density.size + 1)
    np.cumsum(density, out=cum[1:])
    total = max(int(np.ceil(cum[-1] - 1e-9)), br.size)          # at least one more span
    simple = np.interp(np.arange(1, total) * (cum[-1] / total), cum, br)
    return _with_breaks(simple, breaks)


def _refine_nested(knots, x, ratio):
    """Next round's knots and grid by subdividing the knot intervals that miss the
    tolerance, the grid nested in the last one (every old sample is reused).

    Parameters
    ----------
    knots : (n + k + 1,) clamped knots on [0, 1] whose grid (:func:`_grid`, or an
        earlier call of this function) is ``x``
    x : (S s + 1,) the last grid, S = 2 (FIT_DEGREE + 1) samples per knot interval
        (s intervals)
    ratio : (c s,) error / tolerance at the check samples (c = len(CHECK_SUBSTEPS) per
        interval, :func:`_row_masks`)

    Returns
    -------
    knots : new clamped knots (the old ones with their multiplicities, plus simple ones)
    x : (S s' + 1,) the new grid
    fresh : (S s' + 1,) bool, True at the samples not in the old grid

    An interval whose worst ratio is r > 1 is cut into f = ceil(NESTED_SAFETY
    r^(1/NESTED_RATE)) equal parts (2 <= f <= REFINE_MAX_FACTOR; de Boor's
    equidistribution restricted to the interval, the error falling like h^NESTED_RATE
    there; NaN counts as infinite), the others are kept as they are.  Each gap between two old samples
    gets f - 1 samples at the fractions q / f (q = 0 is the old sample, bit for
    bit), so every new interval again has S samples, alternately fitted and checked.
    """
    k, sub = FIT_DEGREE, _SUBSTEPS.size
    keep = _distinct_mask(knots)
    br = knots[keep]
    worst = ratio.reshape(br.size - 1, -1).max(axis=1)
    worst[np.isnan(worst)] = np.inf             # no number: cut as much as allowed
    parts = np.ones(worst.size, dtype=np.int64)
    fail = worst > 1.0
    parts[fail] = np.minimum(np.maximum(np.ceil(NESTED_SAFETY * worst[fail]
                                                ** (1.0 / NESTED_RATE)), 2), REFINE_MAX_FACTOR)
    per = parts.repeat(sub)                                     # parts of each old gap
    gap = np.arange(per.size).repeat(per)                       # old gap of each new one
    ends = per.cumsum()
    q = np.arange(gap.size) - (ends - per)[gap]
    new = np.empty(gap.size + 1)
    new[:-1] = x[:-1][gap] + (q / per[gap]) * (x[1:] - x[:-1])[gap]
    new[-1] = x[-1]
    fresh = np.empty(gap.size + 1, dtype=bool)
    np.not_equal(q, 0, out=fresh[:-1])
    fresh[-1] = False
    mult = np.ones(int(ends[-1]) // sub - 1, dtype=np.int64)   # interior distinct knots
    first = np.flatnonzero(keep)                                # multiplicity of each old knot
    mult[parts.cumsum()[:-1] - 1] = np.diff(np.append(first, knots.size))[1:-1]
    out = np.concatenate((np.zeros(k + 1), new[sub:-1:sub].repeat(mult), np.ones(k + 1)))
    return out, new, fresh


def _grid(knots):
    """Sample parameters, 2 (FIT_DEGREE + 1) sub-steps per knot interval and 1.0:
    the even ones are fitted, the odd ones at CHECK_SUBSTEPS check the fit, the other
    odd ones are not sampled (:func:`_row_masks`; enough fitting samples even where the
    knot has multiplicity FIT_DEGREE)."""
    br = _distinct(knots)
    x = np.empty(_SUBSTEPS.size * (br.size - 1) + 1)
    x[:-1] = (br[:-1, None] + _SUBSTEPS[None, :] * (br[1:] - br[:-1])[:, None]).ravel()
    x[-1] = 1.0
    return x


#: The sub-steps of one knot interval in :func:`_grid`.
_SUBSTEPS = np.arange(2 * (FIT_DEGREE + 1)) / (2 * (FIT_DEGREE + 1))
#: The odd sub-steps of a knot interval whose samples check the fit (:func:`_row_masks`):
#: the midpoints next to both knots and the two central ones, 4 of the 6 (the other two
#: are not sampled: 10 samples per interval instead of 12).  The max error of the
#: degree-5 least-squares fit lies next to a knot or in the middle: on every side of the
#: bench holes, on the final fit, the max over these 4 midpoints is the max over all 6,
#: and within 1.0-1.23x of the max over 20001 points (2 of them, (1, 11), miss it by
#: up to 7 %; (3, 9) by up to 2.6x).
CHECK_SUBSTEPS = (1, 5, 7, 11)


def _design_rows(z, knots):
    """Non-zero basis values of degree FIT_DEGREE at z: values (m, k + 1) and the
    index of the first of them (m,) (NURBS Book A2.1 + A2.2 in scipy's compiled
    de Boor).

    scipy's ``BSpline.design_matrix`` runs a Python ``min``/``max`` over z before
    its compiled routine; that routine is called directly where it exists, the
    public function otherwise (same numbers: :func:`.nurbs.deboor.design_rows`)."""
    k = FIT_DEGREE
    data, idx = deboor.design_rows(z, knots, k, False)
    return data.reshape(-1, k + 1), idx[::k + 1]


class _Batch:
    """The fits of several sides as one least-squares problem.

    Side i's coefficients get the indices ``off[i] .. off[i + 1] - 1`` of one
    unknown vector; no basis function is shared between sides, so the normal
    equations are block diagonal, banded of half bandwidth FIT_DEGREE, and one
    banded Cholesky solves all sides.  (Each side keeps its own knots on
    [0, 1]: shifting them into one joined knot vector would round nearly
    equal knots together.)
    """

    def __init__(self, knots):
        self.knots = knots
        n = [kn.size - FIT_DEGREE - 1 for kn in knots]
        self.sizes = tuple(n)
        self.n = np.array(n)
        self.off = np.array([0] + list(itertools.accumulate(n)))

    def _rows(self, zs):
        """Basis values (m, k + 1) and global index of the first (m,) at the
        parameters zs (one array per side), stacked (:func:`_design_rows`)."""
        memo, data, base = {}, [], []
        for z, kn, o in zip(zs, self.knots, self.off.tolist()):
            key = (id(z), id(kn))                # sides sharing knots and grid: one call
            got = memo.get(key)
            if got is None:
                got = memo[key] = _design_rows(z, kn)
            data.append(got[0])
            base.append(got[1] + o)
        return np.concatenate(data), np.concatenate(base)

    def _normal_band(self, data, base):
        """Upper band (k + 1, N) of A^T A from the rows' basis values, in LAPACK's
        storage (entry (i, i + d) at [k - d, i + d]): one ``bincount`` over the
        products of each row's pairs of basis values (every row adds at most one
        term to an entry, in the order of the rows)."""
        k, size = FIT_DEGREE, int(self.off[-1])
        idx = base[:, None] + (_BAND_ROW * size + _PAIR_J2)[None, :]     # same integers
        return np.bincount(idx.ravel(), (data[:, _PAIR_J1] * data[:, _PAIR_J2]).ravel(),
                           (k + 1) * size).reshape(k + 1, size)

    def fit(self, xs, ys, columns=9):
        """Least squares on the even samples, both ends interpolated; errors on the odd ones.

        Parameters
        ----------
        xs, ys : lists of (m_i,) and (m_i, 9)
            Per side: parameters from :func:`_grid` (0 and 1 at the ends, m_i odd)
            and samples (read at the fitting and check rows only, :func:`_row_masks`:
            the others may hold anything).
        columns : 9, 6 or 3
            6: only C and D are fitted (G1 jets: the samples' E columns are zeros, whose
            fit is zero), E's coefficients and check errors returned as zeros, the
            numbers of C and D the same as with 9 (each column's sums and LAPACK's
            banded solve are column by column).  3: one 3D column triple per side
            (:func:`fit_round`: a G1 side's C and D as two sides): coefficients (n_i, 3),
            the check errors in the first column, the others zero.

        Returns
        -------
        coefs : list of (n_i, 9) ((n_i, 3) with 3 columns)
        errors : list of (c_i, 3), the check errors of C, D, E (c_i = len(CHECK_SUBSTEPS)
            per knot interval).

        One design-row call per side for all its samples; the normal equations'
        band (:meth:`_normal_band`) and right-hand side A^T y (one ``bincount``
        over the rows' products, the order of summation of a sparse A^T y) from
        the fitting rows.
        """
        k, size = FIT_DEGREE, int(self.off[-1])
        sizes, starts, checks, fitting, counts = _row_masks(tuple(x.size for x in xs))
        y = np.concatenate(ys)
        if columns != 9:
            y = y[:, :columns]
        data, base = self._rows(xs)
        df, bf, yf = (a.compress(fitting, axis=0) for a in (data, base, y))   # = a[fitting]
        ends = _end_layout(self.sizes, tuple(sizes.tolist()))
        c_ends = y.take(ends.rows, axis=0)                  # C, D, E at both ends of each side
        c_first, c_last = c_ends[:len(xs)], c_ends[len(xs):]
        ab = self._normal_band(df, bf)
        cols = ((columns * bf)[:, None] + _RHS_COLS[columns][None, :]).ravel()  # (row, basis, col)
        rhs = np.bincount(cols, (df[:, :, None] * yf[:, None, :]).ravel(),
                          columns * size).reshape(size, columns)
        # the end coefficients are known: move their columns to the right-hand side
        a_first, a_last = ab.take(ends.band)            # A[first, first + d], A[last - d, last]
        rhs[ends.after] -= a_first[:, :, None] * c_first[:, None, :]       # rows distinct
        rhs[ends.before] -= a_last[:, :, None] * c_last[:, None, :]
        ab.put(ends.put, ends.values)                   # their couplings 0, diagonal 1
        rhs[ends.coef] = c_ends
        coef = solve_spd_banded(ab, rhs)[0]
        self._check = self._split(coef, *(a.compress(checks, axis=0) for a in (data, base, y)),
                                  counts)
        return self._check[0], _pieces(self._check[1], self._check[2])

    @staticmethod
    def _padded(a, width):
        """a (m, c) with zero columns appended up to ``width`` (a itself if c == width)."""
        if a.shape[1] == width:
            return a
        out = np.zeros((a.shape[0], width))
        out[:, :a.shape[1]] = a
        return out

    def stacked_errors(self):
        """The check errors of the last :meth:`fit`, all sides stacked: (sum c_i, 3),
        and the offsets of the sides' rows (sides + 1,) (for ``np.maximum.reduceat``)."""
        return self._check[1], self._check[2]

    def _split(self, coef, data, base, yc, counts):
        """Per-side coefficients (list), the check errors of all sides stacked and the
        offsets of the sides' rows there (:meth:`fit`), from the check rows' basis values
        (m, k + 1), first indices (m,) and samples (m, 9), ``counts`` (sides,) of them per
        side."""
        terms = coef.take(base[None, :] + _BASIS_J, axis=0)       # (k + 1, m, 9): j-major
        terms *= data.T[:, :, None]
        res = -yc
        for t in terms:                     # the terms in the order j = 0 .. k, as before
            res += t
        r = res.reshape(res.shape[0], -1, 3)
        err = self._padded(np.sqrt(np.einsum("mij,mij->mi", r, r)), 3)
        return (_pieces(coef if coef.shape[1] == 3 else self._padded(coef, 9),
                        self.off.tolist()), err, [0] + np.cumsum(counts).tolist())


#: The basis offsets j = 0 .. FIT_DEGREE as a column (k + 1, 1) (:meth:`_Batch._split`: one
#: gather of the coefficients c[base + j], j-major so that each j's rows are contiguous;
#: callgrind: -25 % instructions on 216 check rows, -10 % on 700, against a gather per j).
_BASIS_J = np.arange(FIT_DEGREE + 1)[:, None]
#: The pairs (j1, j2), j1 <= j2 <= FIT_DEGREE, of one row's basis values, and the band
#: row k - (j2 - j1) of their product (:meth:`_Batch._normal_band`).
_PAIR_J1, _PAIR_J2 = (np.array(v) for v in zip(*[(a, b) for a in range(FIT_DEGREE + 1)
                                                  for b in range(a, FIT_DEGREE + 1)]))
_BAND_ROW = FIT_DEGREE - (_PAIR_J2 - _PAIR_J1)
#: Per number of columns n (9: C, D, E; 6: C and D only; 3: one of them), n j + c for the basis offsets
#: j <= FIT_DEGREE and the n columns c of one fitting row: its entries' places in the
#: right-hand side A^T y, relative to n x its first index.
_RHS_COLS = {n: (n * np.arange(FIT_DEGREE + 1)[:, None] + np.arange(n)[None, :]).ravel()
             for n in (3, 6, 9)}


@functools.lru_cache(maxsize=256)
def _row_masks(sizes):
    """The row layout of :meth:`_Batch.fit` for sides of ``sizes`` (tuple of m_i = S s_i + 1,
    S = 2 (FIT_DEGREE + 1): :func:`_grid`) samples stacked: sizes (sides,), the sides'
    first rows (sides,), the check rows (the odd positions in a knot interval that are
    CHECK_SUBSTEPS) and the fitting rows (even positions but the two ends), each
    (sum m_i,) bool, and the number of check rows per side (sides,); read-only, cached
    (the same sizes recur round after round).  The sampled rows are the fitting and check
    rows and the two ends (:func:`sampled_rows`)."""
    n = np.array(sizes)
    starts = np.array([0] + list(itertools.accumulate(sizes))[:-1])
    pos = np.arange(int(n.sum())) - np.repeat(starts, n)
    odd = (pos & 1).astype(bool)
    fitting = ~odd
    fitting[starts] = False
    fitting[starts + n - 1] = False
    checks = _CHECK_OF_SUBSTEP[pos % _SUBSTEPS.size]
    checks[starts + n - 1] = False                  # the side's last row: 1.0, an end
    counts = (n // _SUBSTEPS.size) * len(CHECK_SUBSTEPS)
    for a in (n, starts, checks, fitting, counts):
        a.flags.writeable = False
    return n, starts, checks, fitting, counts


#: Per sub-step of a knot interval, True at CHECK_SUBSTEPS (:func:`_row_masks`).
_CHECK_OF_SUBSTEP = np.isin(np.arange(_SUBSTEPS.size), CHECK_SUBSTEPS)


def sampled_rows(size):
    """The rows of a side's grid of ``size`` samples (:func:`_grid`) that are sampled: the
    fitting and check rows and both ends (:func:`_row_masks`), bool (size,), read-only."""
    return _sampled_rows(int(size))


@functools.lru_cache(maxsize=256)
def _sampled_rows(size):
    pos = np.arange(size) % _SUBSTEPS.size
    out = ~(pos & 1).astype(bool) | _CHECK_OF_SUBSTEP[pos]
    out[-1] = True
    out.flags.writeable = False
    return out


class _Ends:
    """Index arrays of the end conditions of :meth:`_Batch.fit` for sides of n_i coefficients.

    Attributes (d = 1 .. FIT_DEGREE, first_i / last_i side i's first / last unknown)
    ----------
    after, before : (sides, k) the rows first_i + d and last_i - d
    band : (2, sides, k) flat indices into the (k + 1, N) band of A[first_i, first_i + d]
        and A[last_i - d, last_i]
    coef : (2 sides,) the rows first_i, then last_i
    rows : (2 sides,) the sample rows of the sides' first and last samples
    put, values : flat band indices and values that make the end rows and columns those
        of the identity (the couplings (end - d, end) and (end, end + d) 0, the diagonal 1)
    """


@functools.lru_cache(maxsize=256)
def _end_layout(n, sizes):
    """:class:`_Ends` for sides of ``n`` (tuple) coefficients and ``sizes`` (tuple) samples;
    read-only, cached (the same layouts recur round after round)."""
    k, size = FIT_DEGREE, sum(n)
    off = np.array([0] + list(itertools.accumulate(n)))
    first, last = off[:-1], off[1:] - 1
    d = np.arange(1, k + 1)
    e = _Ends()
    e.after, e.before = first[:, None] + d, last[:, None] - d
    e.band = np.stack([(k - d) * size + e.after, (k - d) * size + last[:, None]])
    e.coef = np.concatenate([first, last])
    m = np.array(sizes)
    starts = np.array([0] + list(itertools.accumulate(sizes))[:-1])
    e.rows = np.concatenate([starts, starts + m - 1])
    ends = e.coef[:, None]
    zero = [((k - d) * size + ends).ravel()]
    inside = ends + d < size
    zero.append(((k - d)[None, :] * size + ends + d)[inside])
    one = k * size + e.coef
    e.put = np.concatenate(zero + [one])
    e.values = np.zeros(e.put.size)
    e.values[-one.size:] = 1.0
    for a in (e.after, e.before, e.band, e.coef, e.rows, e.put, e.values):
        a.flags.writeable = False
    return e


def lowered(knots, mults):
    """``knots`` (sorted) with the multiplicity of each value x of ``mults`` [(x, m)], m >= 1,
    lowered to m (a value present fewer times, or absent, is kept as it is): a new array,
    or ``knots`` itself where nothing is lowered.  The distinct values stay, so a fit on
    the result has the same sample grid (:func:`_grid`)."""
    if not mults:
        return knots
    bx = np.array([x for x, _ in mults])
    lo, hi = knots.searchsorted(bx, "left"), knots.searchsorted(bx, "right")
    drop = (hi - lo - np.array([m for _, m in mults])).tolist()
    if max(drop) <= 0:
        return knots
    keep = np.ones(knots.size, dtype=bool)
    for a, d in zip(lo.tolist(), drop):
        if d > 0:
            keep[a:a + d] = False
    return knots[keep]


def fit_round(knots, c_knots, xs, ys, columns):
    """One least-squares round of several sides (:meth:`_Batch.fit`), the boundary C of a
    G1 side on knots of its own.

    Parameters
    ----------
    knots : list of (n_i + k + 1,) the sides' knots (of D, and of E)
    c_knots : list of None (C on ``knots[i]``) or the knots of C: ``knots[i]`` with lower
        multiplicities (:func:`lowered`: the same grid); used only with ``columns`` 6
    xs, ys, columns : as :meth:`_Batch.fit`

    Returns
    -------
    coefs : list of (n_i, 9), or of D's coefficients (n_i, 3) where C has knots of its own
        (any c_knots not None)
    c_coefs : None, or the list of C's coefficients (n_ci, 3) (on ``c_knots[i]``, or on
        ``knots[i]`` where that is None)
    errors : list of (c_i, 3), the check errors of C, D, E
    worst : (sides, 3) their maxima per side

    With own C knots every side is fitted as two sides of three columns in one
    :class:`_Batch` (C on its knots, D on ``knots[i]``): the normal equations stay block
    diagonal, one banded Cholesky solves all (the columns are independent, so D's
    coefficients are those of the joint fit up to rounding).
    """
    if columns != 6 or all(kc is None for kc in c_knots):
        batch = _Batch(knots)
        coefs, errs = batch.fit(xs, ys, columns)
        stacked, offs = batch.stacked_errors()
        return coefs, None, errs, np.maximum.reduceat(stacked, offs[:-1])
    s = len(knots)
    batch = _Batch([kn if kc is None else kc for kn, kc in zip(knots, c_knots)] + list(knots))
    coefs, _ = batch.fit(xs + xs, [y[:, 0:3] for y in ys] + [y[:, 3:6] for y in ys], 3)
    stacked, offs = batch.stacked_errors()
    half = offs[s]                                   # C's check rows, then D's: same layout
    err = np.zeros((half, 3))
    err[:, 0], err[:, 1] = stacked[:half, 0], stacked[half:, 0]
    return coefs[s:], coefs[:s], _pieces(err, offs[:s + 1]), \
        np.maximum.reduceat(err, offs[:s])


def _pieces(a, offsets):
    """Views a[offsets[i]:offsets[i + 1]] (``np.split`` without its per-piece overhead)."""
    return [a[i:j] for i, j in zip(offsets[:-1], offsets[1:])]


def _batch_tolerances(ys, fit_rtol):
    """Fit tolerances of C, D, E per side, shape (sides, 3): ``fit_rtol`` times C's
    bounding-box diagonal, max |D| and max |E| + max |D|^2 / size."""
    y = np.concatenate(ys)
    starts = _row_masks(tuple(v.shape[0] for v in ys))[1]      # the fit's cached layout
    c = y[:, 0:3]
    box = np.maximum.reduceat(c, starts)
    box -= np.minimum.reduceat(c, starts)
    size = np.maximum(row_norms(box), 1e-300)
    r = y.reshape(-1, 3, 3)
    top = np.sqrt(np.maximum.reduceat(np.einsum("mij,mij->mi", r, r),
                                      starts))
    dmax, emax = top[:, 1], top[:, 2]
    out = np.empty((size.size, 3))                  # np.column_stack's columns, in place
    out[:, 0], out[:, 1], out[:, 2] = size, dmax, emax + dmax ** 2 / size
    out *= fit_rtol
    return out


def _fit_curve(knots, points):
    """Non-rational degree-FIT_DEGREE Curve on valid arrays, without Curve's checks
    (:func:`.analytic.trusted_curve`; the fit's knots are clamped, sorted, with
    multiplicities <= FIT_DEGREE inside, and its points finite by construction)."""
    return trusted_curve(FIT_DEGREE, knots,
                         np.concatenate([points, np.ones((points.shape[0], 1))], axis=1), False)
