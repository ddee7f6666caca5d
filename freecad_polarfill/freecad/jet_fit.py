"""Least-squares B-spline fits of sampled jets (module jets): knots, samples, one banded solve.

All sides of a hole are fitted in one problem per refinement round
(:class:`_Batch`): degree FIT_DEGREE, both ends interpolated, the nine
columns C, D, E on one knot vector, so one banded Cholesky factorisation
(normal equations, LAPACK ``pbsv``) serves all of them.
"""
import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import solveh_banded
from scipy.sparse import csr_matrix

try:  # scipy's compiled design-matrix routine (private; see _design_rows)
    from scipy.interpolate import _bspl
except ImportError:  # pragma: no cover - other scipy versions
    _bspl = None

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
#: 1e-5), so the default stays the h^(p+1) law.
REFINE_RATE = FIT_DEGREE + 1.0
#: Refine the intervals that passed but are within REFINE_SAFETY^(p+1) of the tolerance.
REFINE_PASSED = False
#: At most this many times as many knots in an interval per refinement round (a fit
#: far off the tolerance first learns where its error is, before reaching MAX_SPANS).
REFINE_MAX_FACTOR = 8.0


def _with_breaks(simple, breaks):
    """Clamped degree-FIT_DEGREE knots on [0, 1]: the simple knots ``simple``
    (sorted, in (0, 1)) plus the breaks.

    A break where E is C^k gets multiplicity FIT_DEGREE - max(k, 0) (C^k fit);
    simple knots closer to a break than a quarter of their spacing are dropped."""
    k = FIT_DEGREE
    if breaks:
        bx = np.array([b for b, _ in breaks])
        spacing = np.diff(np.concatenate([[0.0], simple, [1.0]]))
        gap = 0.25 * np.minimum(spacing[:-1], spacing[1:])
        simple = simple[np.min(np.abs(simple[:, None] - bx[None, :]), axis=1) > gap]
        simple = np.sort(np.concatenate([simple, np.repeat(bx, [k - max(c, 0)
                                                                for _, c in breaks])]))
    return np.concatenate([np.zeros(k + 1), simple, np.ones(k + 1)])


def _fit_knots(spans, breaks):
    """First knots: ``spans`` uniform spans plus the breaks (:func:`_with_breaks`)."""
    return _with_breaks(np.linspace(0.0, 1.0, spans + 1)[1:-1], breaks)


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
    br = np.unique(knots)
    cell = np.minimum(np.maximum(np.searchsorted(br, xc, side="right") - 1, 0), br.size - 2)
    worst = np.zeros(br.size - 1)
    used, start = np.unique(cell, return_index=True)          # cell is sorted (xc is)
    worst[used] = np.maximum.reduceat(ratio, start)
    rate = np.where(worst > 1.0, REFINE_RATE, FIT_DEGREE + 1.0)
    density = np.clip(REFINE_SAFETY * worst ** (1.0 / rate), 1.0, REFINE_MAX_FACTOR)
    if not REFINE_PASSED:
        density = np.where(worst > 1.0, density, 1.0)
    cum = np.concatenate([[0.0], np.cumsum(density)])
    total = max(int(np.ceil(cum[-1] - 1e-9)), br.size)          # at least one more span
    simple = np.interp(np.arange(1, total) * (cum[-1] / total), cum, br)
    return _with_breaks(simple, breaks)


def _grid(knots):
    """Sample parameters, 2 (FIT_DEGREE + 1) sub-steps per knot interval and 1.0:
    the even ones are fitted, the odd ones check the fit (enough fitting
    samples even where the knot has multiplicity FIT_DEGREE)."""
    br = np.unique(knots)
    m = 2 * (FIT_DEGREE + 1)
    x = (br[:-1, None] + (np.arange(m) / m)[None, :] * np.diff(br)[:, None]).ravel()
    return np.append(x, 1.0)


def _design_rows(z, knots):
    """Non-zero basis values of degree FIT_DEGREE at z: values (m, k + 1) and the
    index of the first of them (m,) (NURBS Book A2.1 + A2.2 in scipy's compiled
    de Boor).

    scipy's ``BSpline.design_matrix`` runs a Python ``min``/``max`` over z before
    its compiled routine; that routine is called directly where it exists, the
    public function otherwise (same numbers)."""
    k = FIT_DEGREE
    z = np.ascontiguousarray(z, dtype=float)
    try:
        data, idx = _bspl._make_design_matrix(z, knots, k, False,
                                              np.empty(z.size * (k + 1), dtype=np.int32))
    except (AttributeError, TypeError, ValueError):
        mat = BSpline.design_matrix(z, knots, k)
        data, idx = mat.data, mat.indices
    return np.asarray(data).reshape(-1, k + 1), np.asarray(idx).reshape(-1, k + 1)[:, 0]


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
        self.n = np.array([kn.size - FIT_DEGREE - 1 for kn in knots])
        self.off = np.concatenate([[0], np.cumsum(self.n)])

    def _rows(self, zs):
        """Basis values (m, k + 1) and global index of the first (m,) at the
        parameters zs (one array per side), stacked (:func:`_design_rows`)."""
        rows = [_design_rows(z, kn) for z, kn in zip(zs, self.knots)]
        return (np.concatenate([r[0] for r in rows]),
                np.concatenate([r[1] + o for r, o in zip(rows, self.off)]))

    def _normal_band(self, data, base):
        """Upper band (k + 1, N) of A^T A from the rows' basis values (bincount per diagonal)."""
        k, size = FIT_DEGREE, int(self.off[-1])
        ab = np.empty((k + 1, size))
        for d in range(k + 1):
            cols = base[:, None] + np.arange(d, k + 1)
            ab[k - d] = np.bincount(cols.ravel(), (data[:, :k + 1 - d] * data[:, d:]).ravel(),
                                    size)
        return ab

    def fit(self, xs, ys):
        """Least squares on the even samples, both ends interpolated; errors on the odd ones.

        Parameters
        ----------
        xs, ys : lists of (m_i,) and (m_i, 9)
            Per side: parameters from :func:`_grid` (0 and 1 at the ends) and samples.

        Returns
        -------
        coefs : list of (n_i, 9)
        errors : list of (m_i // 2, 3), the check errors of C, D, E.
        """
        k, size = FIT_DEGREE, int(self.off[-1])
        yf = np.concatenate([y[2:-1:2] for y in ys])
        first, last = self.off[:-1], self.off[1:] - 1
        c_first, c_last = np.array([y[0] for y in ys]), np.array([y[-1] for y in ys])
        data, base = self._rows([x[2:-1:2] for x in xs])
        ab = self._normal_band(data, base)
        a = csr_matrix((data.ravel(), (base[:, None] + np.arange(k + 1)).ravel(),
                        np.arange(0, data.size + 1, k + 1)), shape=(yf.shape[0], size))
        rhs = a.T @ yf
        # the end coefficients are known: move their columns to the right-hand side
        fixed = np.zeros(size, dtype=bool)
        fixed[first] = fixed[last] = True
        for d in range(1, k + 1):
            rhs[first + d] -= ab[k - d, first + d][:, None] * c_first
            rhs[last - d] -= ab[k - d, last][:, None] * c_last
            ab[k - d, :d] = 0.0
            ab[k - d, d:][fixed[d:] | fixed[:-d]] = 0.0
        ab[k, fixed] = 1.0
        rhs[first], rhs[last] = c_first, c_last
        coef = solveh_banded(ab, rhs, check_finite=False)
        return self._split(coef, xs, ys)

    def _split(self, coef, xs, ys):
        """Per-side coefficients and check errors (:meth:`fit`)."""
        k = FIT_DEGREE
        res = -np.concatenate([y[1::2] for y in ys])
        data, base = self._rows([x[1::2] for x in xs])
        for j in range(k + 1):
            res += data[:, j:j + 1] * coef[base + j]
        r = res.reshape(-1, 3, 3)
        err = np.sqrt(np.einsum("mij,mij->mi", r, r))
        cuts = np.cumsum([x.size // 2 for x in xs])[:-1]
        return np.split(coef, self.off[1:-1]), np.split(err, cuts)


def _batch_tolerances(ys, fit_rtol):
    """Fit tolerances of C, D, E per side, shape (sides, 3): ``fit_rtol`` times C's
    bounding-box diagonal, max |D| and max |E| + max |D|^2 / size."""
    y = np.concatenate(ys)
    starts = np.concatenate([[0], np.cumsum([v.shape[0] for v in ys])[:-1]])
    box = np.maximum.reduceat(y[:, 0:3], starts) - np.minimum.reduceat(y[:, 0:3], starts)
    size = np.maximum(np.linalg.norm(box, axis=1), 1e-300)
    r = y.reshape(-1, 3, 3)
    top = np.sqrt(np.maximum.reduceat(np.einsum("mij,mij->mi", r, r),
                                      starts))
    dmax, emax = top[:, 1], top[:, 2]
    return fit_rtol * np.column_stack([size, dmax, emax + dmax ** 2 / size])


def _fit_curve(knots, points):
    """Non-rational degree-FIT_DEGREE Curve on valid arrays, without Curve's checks
    (:func:`.analytic.trusted_curve`; the fit's knots are clamped, sorted, with
    multiplicities <= FIT_DEGREE inside, and its points finite by construction)."""
    return trusted_curve(FIT_DEGREE, knots,
                         np.concatenate([points, np.ones((points.shape[0], 1))], axis=1), False)
