"""NURBS curves in homogeneous form.

A :class:`Curve` of degree ``p`` holds a flat knot vector and homogeneous
control points ``cpw`` of shape ``(n, d + 1)``: ``(w x, w)`` with ``x`` in R^d.
A non-rational curve has every weight 1 and ``rational == False``.

Periodic curves
---------------
A periodic curve stores its ``m`` distinct poles and the *unwrapped* flat knot
vector ``t_0 .. t_{m + 2p}`` (length ``m + 2p + 1``) with
``t_{i + m} - t_i = T`` (the period) for every valid ``i``.  It is the ordinary
B-spline with poles ``Q_j = P_{j mod m}`` (``j = 0 .. m + p - 1``) on the
domain ``[t_p, t_{p + m}]``; parameters outside the domain are wrapped modulo
``T``.  This is OCC's periodic form (see ``freecad/convert.py``) up to
renaming, so conversion both ways is exact.
"""
import numpy as np
from scipy.interpolate import BSpline

from ..errors import KernelError
from . import basis
from .tolerances import KNOT_TOL, MIN_WEIGHT


def _integer(value, what, low=1):
    """``value`` as an int >= ``low``, else KernelError naming ``what``."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    ok = ok and np.isfinite(value) and float(value) == int(value) and int(value) >= low
    if not ok:
        raise KernelError(f"{what} must be an integer >= {low}, got {value!r}")
    return int(value)


def _floats(values, what):
    """``values`` as a real float array, else KernelError naming ``what``."""
    try:
        complex_ = np.iscomplexobj(values)
        out = None if complex_ else np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise KernelError(f"{what} must be an array of numbers ({exc})") from None
    if complex_:
        raise KernelError(f"{what} must be real numbers, got complex ones")
    return out


def _max_run(a):
    """Length of the longest run of equal values in a sorted non-empty array (m,): the
    largest count of ``np.unique(a, return_counts=True)``, without its sort."""
    edges = np.empty(a.size + 1, dtype=bool)
    edges[0] = edges[-1] = True
    np.not_equal(a[1:], a[:-1], out=edges[1:-1])
    starts = edges.nonzero()[0]
    return int((starts[1:] - starts[:-1]).max())


def _check_knots(knots, degree, n_ctrl, periodic):
    knots = _floats(knots, "knot vector").ravel()
    expected = n_ctrl + 2 * degree + 1 if periodic else n_ctrl + degree + 1
    if knots.size != expected:
        raise KernelError(
            f"knot vector has {knots.size} knots; a {'periodic ' if periodic else ''}"
            f"curve of degree {degree} with {n_ctrl} control points needs {expected}")
    if not np.isfinite(knots).all():
        raise KernelError("knot vector contains NaN or infinity; give finite knots")
    if (knots[1:] < knots[:-1]).any():
        raise KernelError("knot vector is decreasing somewhere; sort the knots")
    lo, hi = knots[degree], knots[-degree - 1]
    if hi - lo <= KNOT_TOL:
        raise KernelError("the curve's domain [t_p, t_n] is empty; spread the knots")
    inner = knots[degree + 1:-degree - 1]
    if inner.size:
        most = _max_run(inner)
        if most > degree + (0 if periodic else 1):
            raise KernelError(
                f"an interior knot has multiplicity {most} > degree {degree}"
                " (+1); lower its multiplicity")
    if periodic:
        period = knots[degree + n_ctrl] - knots[degree]
        # np.allclose(a, period, rtol=0, atol) on finite knots, without its dispatch
        if not (abs(knots[n_ctrl:] - knots[:-n_ctrl] - period)
                <= 1e-12 * max(1.0, abs(period))).all():
            raise KernelError("periodic knot vector is not periodic: t[i+m] - t[i]"
                              " must be the same for every i")
    return knots


def homogeneous(points, weights=None):
    """Homogeneous control points ``(w x, w)`` from points and weights.

    Parameters
    ----------
    points : array_like, shape (n, d) or (n,)
    weights : array_like, shape (n,), optional

    Returns
    -------
    ndarray, shape (n, d + 1)
    """
    pts = _floats(points, "control points")
    if pts.ndim == 1:
        pts = pts[:, None]
    if weights is None:
        w = np.ones(pts.shape[:-1])
    else:
        w = _floats(weights, "weights")
        if w.shape != pts.shape[:-1]:
            raise KernelError(f"{w.size} weights for {pts.shape[0]} control points;"
                              " give one weight per control point")
        if not np.all(np.isfinite(w)) or np.any(w < MIN_WEIGHT):
            raise KernelError("weights must be finite and positive; got "
                              f"{w[~np.isfinite(w) | (w < MIN_WEIGHT)].ravel()[:3]!r}")
    if not np.all(np.isfinite(pts)):
        raise KernelError("control points contain NaN or infinity")
    return np.concatenate([pts * w[..., None], w[..., None]], axis=-1)


#: Up to this many parameters, curves are evaluated by scipy's compiled de Boor
#: routine (the same algorithm; it wins on per-call overhead), above it by the
#: vectorised A2.3 basis functions.
SCIPY_EVAL_MAX = 4096


def _scipy_derivatives(knots, q, p, t, n):
    """Homogeneous derivatives by ``scipy.interpolate.BSpline`` (de Boor).

    Same contract as :meth:`Curve.homogeneous_derivatives`; the span of a
    parameter on a knot is the one to its right, as in A2.1, and parameters
    outside the domain are extrapolated from the end spans.  Orders above the
    degree are zero: scipy 1.10 must never be asked for ``nu > k`` (it
    corrupts the heap).
    """
    spline = BSpline(knots, q, p, extrapolate=True)
    out = np.zeros((t.size, n + 1, q.shape[1]))
    for k in range(min(n, p) + 1):
        out[:, k] = spline(t, nu=k)
    return out


class Curve:
    """A NURBS curve, rational or not, open or periodic.

    Parameters
    ----------
    degree : int
    knots : array_like, shape (n + degree + 1,), or (n + 2 degree + 1,) if periodic
    points : array_like, shape (n, d), any d >= 1 ((n,) means d = 1)
    weights : array_like, shape (n,), optional
        Positive weights; the curve is rational when given.
    periodic : bool
        See the module docstring for the periodic storage.
    """

    def __init__(self, degree, knots, points, weights=None, periodic=False):
        pts = _floats(points, "control points")
        if pts.ndim > 2 or pts.ndim == 0 or (pts.ndim == 2 and pts.shape[1] < 1):
            raise KernelError(f"curve control points must have shape (n, d) with d >= 1;"
                              f" got {pts.shape}")
        cpw = homogeneous(pts, weights)
        self._init(degree, knots, cpw, weights is not None, periodic)

    def _init(self, degree, knots, cpw, rational, periodic):
        self.degree = _integer(degree, "degree")
        n = cpw.shape[0]
        if n < self.degree + (0 if periodic else 1) or n < 1:
            raise KernelError(f"{n} control points are too few for degree {degree}")
        self.periodic = bool(periodic)
        self.knots = _check_knots(knots, self.degree, n, self.periodic)
        self.cpw = np.ascontiguousarray(cpw, dtype=float)
        self.rational = bool(rational)

    @classmethod
    def from_homogeneous(cls, degree, knots, cpw, rational=None, periodic=False):
        """Curve from homogeneous control points ``cpw`` of shape (n, d + 1)."""
        cpw = _floats(cpw, "homogeneous control points")
        if cpw.ndim != 2 or cpw.shape[1] < 2:
            raise KernelError("homogeneous control points must have shape (n, d + 1)")
        if np.any(cpw[:, -1] < MIN_WEIGHT) or not np.all(np.isfinite(cpw)):
            raise KernelError("homogeneous weights must be finite and positive")
        if rational is None:
            rational = not np.allclose(cpw[:, -1], 1.0, rtol=0, atol=1e-15)
        self = cls.__new__(cls)
        self._init(degree, knots, cpw, rational, periodic)
        return self

    # -- properties -------------------------------------------------------
    @property
    def dim(self):
        """Dimension d of the points."""
        return self.cpw.shape[1] - 1

    @property
    def n_ctrl(self):
        """Number of stored (distinct) control points."""
        return self.cpw.shape[0]

    @property
    def points(self):
        """Cartesian control points, shape (n, d)."""
        return self.cpw[:, :-1] / self.cpw[:, -1:]

    @property
    def weights(self):
        """Weights, shape (n,)."""
        return self.cpw[:, -1].copy()

    @property
    def domain(self):
        """Parameter interval ``(a, b)``."""
        p = self.degree
        return float(self.knots[p]), float(self.knots[-p - 1])

    @property
    def period(self):
        a, b = self.domain
        return b - a

    def unwrapped_cpw(self):
        """Homogeneous poles of the equivalent open B-spline, shape (n + p, d + 1) if periodic."""
        if not self.periodic:
            return self.cpw
        idx = np.arange(self.n_ctrl + self.degree) % self.n_ctrl
        return self.cpw[idx]

    def copy(self):
        return Curve.from_homogeneous(self.degree, self.knots.copy(), self.cpw.copy(),
                                      self.rational, self.periodic)

    def with_cpw(self, cpw, rational=None):
        """Same degree, knots and periodicity, new homogeneous poles."""
        return Curve.from_homogeneous(self.degree, self.knots.copy(), cpw,
                                      self.rational if rational is None else rational,
                                      self.periodic)

    # -- evaluation -------------------------------------------------------
    def wrap(self, t):
        """Parameters mapped into the domain (modulo the period if periodic)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self.periodic:
            a, b = self.domain
            t = a + np.mod(t - a, b - a)
        return t

    def homogeneous_derivatives(self, t, n=0):
        """Derivatives of the homogeneous curve, shape (len(t), n + 1, d + 1)."""
        if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 0:
            raise KernelError(f"derivative order n must be an integer >= 0, got {n!r}")
        t = self.wrap(t)
        q = self.unwrapped_cpw()
        p = self.degree
        if t.size <= SCIPY_EVAL_MAX:
            return _scipy_derivatives(self.knots, q, p, t, n)
        span = basis.find_span(self.knots, p, t, q.shape[0])
        ders = basis.basis_derivatives(self.knots, p, span, t, n)
        idx = span[:, None] - p + np.arange(p + 1)
        return np.einsum("mkj,mjd->mkd", ders, q[idx])

    def evaluate(self, t, n=0):
        """Point and first n derivatives.

        Parameters
        ----------
        t : array_like, shape (m,)
        n : int

        Returns
        -------
        ndarray, shape (m, n + 1, d)
            Rational derivatives exact for any n (NURBS Book A4.2).
        """
        h = self.homogeneous_derivatives(t, n)
        if not self.rational:
            return h[..., :-1]
        return basis.rational_derivatives(h)

    def __call__(self, t):
        """Points at ``t``, shape (m, d)."""
        return self.evaluate(t, 0)[:, 0]

    # -- operations (each in its own module) ---------------------------------
    def insert_knot(self, t, times=1):
        from .knots import insert_knot
        return insert_knot(self, t, times)

    def refine(self, new_knots):
        from .knots import refine
        return refine(self, new_knots)

    def split(self, t):
        from .knots import split
        return split(self, t)

    def reverse(self):
        from .knots import reverse
        return reverse(self)

    def elevate_degree(self, times=1):
        from .elevate import elevate_degree
        return elevate_degree(self, times)

    def reparameterize(self, a, b):
        """Affine reparameterization onto ``[a, b]``."""
        from .reparam import affine
        return affine(self, a, b)

    def mobius(self, alpha):
        from .reparam import mobius
        return mobius(self, alpha)

    def __repr__(self):
        kind = ("periodic " if self.periodic else "") + ("rational " if self.rational else "")
        return (f"<{kind}Curve degree={self.degree} n={self.n_ctrl} d={self.dim}"
                f" domain={self.domain}>")
