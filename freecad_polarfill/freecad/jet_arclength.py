"""Arc-length-like parameter of a B-spline pcurve across its knots (fitted jets).

A pcurve built by a boolean or an intersection is a B-spline of high degree
whose pieces meet only C^1 (or C^2): the *curve* is (nearly) smooth, its
*parameterisation* is not, so the sampled jets C(t), D(t), E(t) of the side
(module :mod:`.jets`) have kinks in their derivatives at every pcurve knot
(D's derivative jumps by up to 60 % on the ellipsoid hole).  A least-squares
fit then needs a C^0 knot of multiplicity FIT_DEGREE at every such knot.

In the arc length s of the pcurve these kinks disappear, up to the jumps of
the curve's geometric curvature (a property of the shape, tiny for an
approximated intersection).  :class:`ArcLengthMap` is a map x -> t (x in
[0, 1], t the edge parameter) that is one polynomial on each pcurve span and
whose one-sided derivatives of orders 0 to 3 at every knot are those of the
exact inverse arc length (septic Hermite interpolation, the orders of the
inverse function from the derivatives of s(t) by series reversion), so the
composed pcurve gamma(t(x)) is C^3 across the knots and its speed nearly
constant.  The x of a knot is its relative arc length (Gauss-Legendre
quadrature of |gamma'| on each span).
"""
import numpy as np

#: Gauss-Legendre nodes per pcurve span for its arc length.
GAUSS_NODES = 8
#: Hermite order matched at the knots (0..3: value to third derivative).
MATCH_ORDER = 3
#: Samples per span on which the map's derivative must stay positive.
MONOTONE_SAMPLES = 9

# monomial coefficients c4..c7 of the septic with given derivatives 0..3 at z = 0 and
# z = 1: P^(k)(1) = sum_j c_j j!/(j-k)!; the columns of _END act on c4..c7.
_FACT = np.array([1.0, 1.0, 2.0, 6.0])
_END = np.array([[np.prod(range(j - k + 1, j + 1)) for j in range(4, 8)] for k in range(4)])
_HEAD = np.array([[np.prod(range(j - k + 1, j + 1)) if j >= k else 0.0 for j in range(4)]
                  for k in range(4)])
_END_INV = np.linalg.inv(_END)
#: Gauss-Legendre nodes and weights on [-1, 1], (GAUSS_NODES,) each (``leggauss`` solves an
#: eigenproblem: computed once, not per map).
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(GAUSS_NODES)


def _inverse_derivatives(g1, g2, g3):
    """du/ds, d2u/ds2, d3u/ds3 of the inverse of the arc length s(u) of g.

    g1, g2, g3 : (m, 2), the first three derivatives of the curve g(u).
    With s1 = |g'|, s2 = g'.g''/s1, s3 = (g''.g'' + g'.g''')/s1 - s2^2/s1 the
    inverse has u' = 1/s1, u'' = -s2/s1^3, u''' = (3 s2^2 - s1 s3)/s1^5.
    Returns (m, 3).
    """
    s1 = np.linalg.norm(g1, axis=1)
    s2 = np.einsum("md,md->m", g1, g2) / s1
    s3 = (np.einsum("md,md->m", g2, g2) + np.einsum("md,md->m", g1, g3)) / s1 - s2 ** 2 / s1
    return np.column_stack([1.0 / s1, -s2 / s1 ** 3, (3 * s2 ** 2 - s1 * s3) / s1 ** 5])


class ArcLengthMap:
    """x in [0, 1] -> edge parameter t, C^3-matched to the inverse arc length at the knots.

    Parameters
    ----------
    spline : scipy BSpline, non-rational, values (m, 2)
        The pcurve.
    t0, t1 : float
        Edge parameters of the side's start and end (t1 < t0 runs backwards).
    knots : (k,) ndarray
        The pcurve's distinct interior knots strictly between t0 and t1.

    Attributes
    ----------
    xk : (k,) ndarray
        x of the knots, in the order of ``knots`` sorted from t0 to t1.
    ok : bool
        False when the map is not monotone (the caller keeps the affine map).
    """

    def __init__(self, spline, t0, t1, knots):
        self.spline, self.t0, self.delta = spline, float(t0), float(t1) - float(t0)
        uk = np.sort((np.asarray(knots, dtype=float) - t0) / self.delta)
        nodes = np.concatenate([[0.0], uk, [1.0]])                   # u at span ends, (n + 1,)
        gx, gw = _GAUSS_X, _GAUSS_W
        h = np.diff(nodes)
        ug = (nodes[:-1, None] + 0.5 * (gx + 1.0)[None, :] * h[:, None]).ravel()
        speed = np.linalg.norm(self._g(ug, 1), axis=1).reshape(h.size, GAUSS_NODES)
        length = 0.5 * h * (speed @ gw)
        total = length.sum()
        self.x = np.concatenate([[0.0], np.cumsum(length) / total])
        self.x[-1] = 1.0
        self.xk = self.x[1:-1]
        self.coef = self._hermite(nodes, total)
        self.ok = bool(np.all(h > 0) and total > 0 and np.all(np.isfinite(self.coef))
                       and self._monotone())

    def _g(self, u, k):
        """k-th u-derivative of g(u) = gamma(t0 + u delta), shape (m, 2) (zero above the degree)."""
        if k > self.spline.k:
            return np.zeros((np.size(u), self.spline.c.shape[1]))
        return self.spline(self.t0 + np.asarray(u) * self.delta, k) * self.delta ** k

    def _hermite(self, nodes, total):
        """Monomial coefficients (n, 8) of u(z) on each span, z in [0, 1] (septic Hermite)."""
        n = nodes.size - 1
        eps = 1e-12 * np.diff(nodes)
        ends = np.concatenate([nodes[:-1] + eps, nodes[1:] - eps])   # inside each span
        ders = [self._g(ends, k) for k in (1, 2, 3)]
        inv = _inverse_derivatives(*ders)                             # d^k u / ds^k, (2n, 3)
        hx = np.diff(self.x)                                          # span widths in x
        scale = np.concatenate([hx, hx])[:, None] * total             # ds/dz = total hx
        jet = np.column_stack([np.concatenate([nodes[:-1], nodes[1:]]),
                               inv * scale ** np.arange(1, 4)])[:, :MATCH_ORDER + 1]
        jet = np.pad(jet, ((0, 0), (0, 3 - MATCH_ORDER)))             # (2n, 4): u, u_z, ...
        a, b = jet[:n], jet[n:]
        head = a / _FACT                                              # c0..c3
        rest = (b - head @ _HEAD.T) @ _END_INV.T                      # c4..c7
        return np.concatenate([head, rest], axis=1)

    def _monotone(self):
        z = np.linspace(0.0, 1.0, MONOTONE_SAMPLES)
        d = np.polynomial.polynomial.polyval(z, np.polynomial.polynomial.polyder(
            self.coef.T))
        return bool(np.all(d > 0))

    def __call__(self, x):
        """Edge parameters t(x) and dt/dx, each (m,)."""
        x = np.asarray(x, dtype=float)
        j = np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, self.coef.shape[0] - 1)
        hx = self.x[j + 1] - self.x[j]
        z = (x - self.x[j]) / hx
        c = self.coef[j]
        u, du = c[:, 7], 7.0 * c[:, 7]
        for i in range(6, -1, -1):
            u = u * z + c[:, i]
            if i > 0:
                du = du * z + i * c[:, i]
        t = self.t0 + u * self.delta
        t = np.where(x <= 0.0, self.t0, np.where(x >= 1.0, self.t0 + self.delta, t))
        return t, du / hx * self.delta
