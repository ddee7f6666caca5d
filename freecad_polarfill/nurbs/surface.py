"""Tensor-product NURBS surfaces in homogeneous form.

A :class:`Surface` of degrees ``(p, q)`` holds flat knot vectors ``knots_u``,
``knots_v`` and homogeneous control points ``cpw`` of shape ``(nu, nv, d + 1)``
(``(w x, w)``).  Each direction may be periodic with the storage of
:mod:`curve`: the distinct poles along that direction and the unwrapped knot
vector (length ``n + 2 p + 1``), poles ``Q_j = P_{j mod n}``.

Operations along one direction (knot insertion, refinement, degree
elevation) view the net as a non-rational :class:`Curve` whose "points" are
whole rows of homogeneous poles, flattened, and call the curve operation; that
is exact because those algorithms are linear in the homogeneous poles.
"""
from math import comb

import numpy as np

from ..errors import KernelError
from . import basis
from .curve import Curve, _check_knots, _floats, _integer, homogeneous
from .tolerances import MIN_WEIGHT

#: Points per evaluation chunk (bounds the gathered (chunk, p+1, q+1, d+1) array).
_CHUNK = 4096


def _direction(direction):
    if direction not in ("u", "v"):
        raise KernelError(f"direction must be 'u' or 'v', got {direction!r}")
    return 0 if direction == "u" else 1


def rational_surface_derivatives(hders, n):
    """Derivatives of the projection of a homogeneous surface (NURBS Book A4.4).

    Parameters
    ----------
    hders : ndarray, shape (m, n + 1, n + 1, d + 1)
        ``hders[:, k, l]`` = d^{k+l}/du^k dv^l of ``(w x, w)``.
    n : int

    Returns
    -------
    ndarray, shape (m, n + 1, n + 1, d)
        Exact partials of ``x`` for ``k + l <= n``, zero elsewhere.
    """
    A = hders[..., :-1]
    w = hders[..., -1]
    S = np.zeros_like(A)
    w0 = w[:, 0, 0, None]
    for k in range(n + 1):
        for l in range(n - k + 1):
            v = A[:, k, l].copy()
            for j in range(1, l + 1):
                v -= comb(l, j) * w[:, 0, j, None] * S[:, k, l - j]
            for i in range(1, k + 1):
                v -= comb(k, i) * w[:, i, 0, None] * S[:, k - i, l]
                for j in range(1, l + 1):
                    v -= comb(k, i) * comb(l, j) * w[:, i, j, None] * S[:, k - i, l - j]
            S[:, k, l] = v / w0
    return S


class Surface:
    """A tensor-product NURBS surface, rational or not, open or periodic per direction.

    Parameters
    ----------
    degree_u, degree_v : int
    knots_u, knots_v : array_like
        Flat knot vectors, shape (nu + p + 1,) (or (nu + 2 p + 1,) if periodic), same in v.
    points : array_like, shape (nu, nv, d)
    weights : array_like, shape (nu, nv), optional
        Positive weights; the surface is rational when given.
    periodic_u, periodic_v : bool
    """

    def __init__(self, degree_u, degree_v, knots_u, knots_v, points, weights=None,
                 periodic_u=False, periodic_v=False):
        pts = _floats(points, "surface control points")
        if pts.ndim == 2:
            pts = pts[..., None]
        if pts.ndim != 3:
            raise KernelError(f"surface control points must have shape (nu, nv, d); got"
                              f" {pts.shape}")
        cpw = homogeneous(pts, weights)
        self._init(degree_u, degree_v, knots_u, knots_v, cpw, weights is not None,
                   periodic_u, periodic_v)

    def _init(self, pu, pv, ku, kv, cpw, rational, periodic_u, periodic_v):
        self.degree_u = pu = _integer(pu, "degree_u")
        self.degree_v = pv = _integer(pv, "degree_v")
        self.periodic_u, self.periodic_v = bool(periodic_u), bool(periodic_v)
        nu, nv = cpw.shape[:2]
        for name, p, n, per in (("u", pu, nu, periodic_u), ("v", pv, nv, periodic_v)):
            if n < p + (0 if per else 1):
                raise KernelError(f"{n} control points in {name} are too few for degree {p}")
        try:
            self.knots_u = _check_knots(ku, self.degree_u, nu, self.periodic_u)
            self.knots_v = _check_knots(kv, self.degree_v, nv, self.periodic_v)
        except KernelError as exc:
            raise KernelError(f"surface: {exc}") from None
        self.cpw = np.ascontiguousarray(cpw, dtype=float)
        self.rational = bool(rational)

    @classmethod
    def from_homogeneous(cls, degree_u, degree_v, knots_u, knots_v, cpw, rational=None,
                         periodic_u=False, periodic_v=False):
        """Surface from homogeneous control points ``cpw`` of shape (nu, nv, d + 1)."""
        cpw = _floats(cpw, "homogeneous surface poles")
        if cpw.ndim != 3 or cpw.shape[2] < 2:
            raise KernelError("homogeneous surface poles must have shape (nu, nv, d + 1)")
        if not np.all(np.isfinite(cpw)) or np.any(cpw[..., -1] < MIN_WEIGHT):
            raise KernelError("homogeneous weights must be finite and positive; got min "
                              f"{np.nanmin(cpw[..., -1])!r}")
        if rational is None:
            rational = not np.allclose(cpw[..., -1], 1.0, rtol=0, atol=1e-15)
        self = cls.__new__(cls)
        self._init(degree_u, degree_v, knots_u, knots_v, cpw, rational, periodic_u,
                   periodic_v)
        return self

    # -- properties -------------------------------------------------------
    @property
    def dim(self):
        return self.cpw.shape[2] - 1

    @property
    def shape(self):
        """Numbers of stored poles ``(nu, nv)``."""
        return self.cpw.shape[:2]

    @property
    def points(self):
        """Cartesian poles, shape (nu, nv, d)."""
        return self.cpw[..., :-1] / self.cpw[..., -1:]

    @property
    def weights(self):
        """Weights, shape (nu, nv)."""
        return self.cpw[..., -1].copy()

    @staticmethod
    def _domain(knots, p):
        return float(knots[p]), float(knots[-p - 1])

    @property
    def domain_u(self):
        return self._domain(self.knots_u, self.degree_u)

    @property
    def domain_v(self):
        return self._domain(self.knots_v, self.degree_v)

    def _params(self, axis):
        if axis == 0:
            return self.degree_u, self.knots_u, self.periodic_u, self.domain_u
        return self.degree_v, self.knots_v, self.periodic_v, self.domain_v

    def unwrapped_cpw(self):
        """Poles of the equivalent open net, shape (nu [+ p], nv [+ q], d + 1)."""
        nu, nv = self.shape
        iu = np.arange(nu + (self.degree_u if self.periodic_u else 0)) % nu
        iv = np.arange(nv + (self.degree_v if self.periodic_v else 0)) % nv
        return self.cpw[iu[:, None], iv[None, :]]

    def copy(self):
        return self.with_cpw(self.cpw.copy())

    def with_cpw(self, cpw, rational=None):
        """Same degrees, knots and periodicity, new homogeneous poles."""
        return Surface.from_homogeneous(
            self.degree_u, self.degree_v, self.knots_u.copy(), self.knots_v.copy(), cpw,
            self.rational if rational is None else rational, self.periodic_u,
            self.periodic_v)

    # -- evaluation -------------------------------------------------------
    def _basis(self, t, axis, n, n_ctrl):
        p, knots, periodic, (a, b) = self._params(axis)
        t = np.atleast_1d(np.asarray(t, dtype=float)).ravel()
        if periodic:
            t = a + np.mod(t - a, b - a)
        span = basis.find_span(knots, p, t, n_ctrl)
        return span, basis.basis_derivatives(knots, p, span, t, n)

    def homogeneous_derivatives(self, u, v, n=2):
        """Partials of the homogeneous surface, shape (m, n + 1, n + 1, d + 1).

        NURBS Book A3.6 vectorised: spans and basis derivatives for all
        parameters at once, the (p + 1) x (q + 1) poles of each point gathered
        by fancy indexing and contracted with matmul/einsum.
        """
        u, v = np.broadcast_arrays(np.atleast_1d(np.asarray(u, dtype=float)),
                                   np.atleast_1d(np.asarray(v, dtype=float)))
        q = self.unwrapped_cpw()
        su, Nu = self._basis(u, 0, n, q.shape[0])
        sv, Nv = self._basis(v, 1, n, q.shape[1])
        p, r = self.degree_u, self.degree_v
        m, nq = su.size, q.shape[1]
        flat = q.reshape(-1, q.shape[2])
        out = np.empty((m, n + 1, n + 1, q.shape[2]))
        au, av = np.arange(p + 1) * nq, np.arange(r + 1)
        for c in range(0, m, _CHUNK):
            sl = slice(c, c + _CHUNK)
            idx = ((su[sl, None] - p) * nq + au)[:, :, None] + (sv[sl, None] - r + av)[:, None]
            P = flat[idx]                                         # (mc, p+1, q+1, D)
            tmp = np.matmul(Nv[sl, None], P)                      # (mc, p+1, n+1, D)
            out[sl] = np.einsum("mka,mald->mkld", Nu[sl], tmp)
        return out

    def derivatives(self, u, v, n=2):
        """Point and partial derivatives up to total order ``n``.

        Parameters
        ----------
        u, v : array_like, shape (m,) (broadcast together)
        n : int

        Returns
        -------
        ndarray, shape (m, n + 1, n + 1, d)
            ``[:, k, l]`` = d^{k+l} S / du^k dv^l for ``k + l <= n``, zero
            elsewhere; exact rational partials (NURBS Book A4.4).
        """
        h = self.homogeneous_derivatives(u, v, n)
        if self.rational:
            return rational_surface_derivatives(h, n)
        out = h[..., :-1].copy()
        k = np.arange(n + 1)
        out[:, k[:, None] + k[None, :] > n] = 0.0
        return out

    def evaluate(self, u, v):
        """Points, shape (m, d)."""
        h = self.homogeneous_derivatives(u, v, 0)[:, 0, 0]
        return h[:, :-1] / h[:, -1:]

    __call__ = evaluate

    def iso_curve(self, t, direction="u"):
        """Iso-parametric curve: ``"u"``: u = t fixed, a Curve in v; ``"v"``: v = t, in u.

        Returns
        -------
        Curve
            Exact (same degree, knots, periodicity and rationality as the free
            direction).
        """
        axis = _direction(direction)
        net = self.cpw if axis == 0 else self.cpw.transpose(1, 0, 2)
        p, _, periodic, _ = self._params(axis)
        if periodic:
            net = net[np.arange(net.shape[0] + p) % net.shape[0]]
        span, N = self._basis([t], axis, 0, net.shape[0])
        cpw = np.einsum("a,avd->vd", N[0, 0], net[span[0] - p + np.arange(p + 1)])
        q, knots, per, _ = self._params(1 - axis)
        return Curve.from_homogeneous(q, knots.copy(), cpw, self.rational, per)

    # -- operations along one direction -----------------------------------
    def _as_curve(self, axis):
        net = self.cpw if axis == 0 else self.cpw.transpose(1, 0, 2)
        p, knots, periodic, _ = self._params(axis)
        return Curve(p, knots.copy(), net.reshape(net.shape[0], -1), periodic=periodic), \
            net.shape[1:]

    def _from_curve(self, curve, axis, rest):
        net = curve.cpw[:, :-1].reshape((curve.n_ctrl,) + tuple(rest))
        pu, pv = self.degree_u, self.degree_v
        ku, kv = self.knots_u.copy(), self.knots_v.copy()
        peru, perv = self.periodic_u, self.periodic_v
        if axis == 0:
            pu, ku, peru = curve.degree, curve.knots, curve.periodic
        else:
            net = net.transpose(1, 0, 2)
            pv, kv, perv = curve.degree, curve.knots, curve.periodic
        return Surface.from_homogeneous(pu, pv, ku, kv, net, self.rational, peru, perv)

    def _apply(self, direction, op):
        axis = _direction(direction)
        curve, rest = self._as_curve(axis)
        return self._from_curve(op(curve), axis, rest)

    def insert_knot(self, t, times=1, direction="u"):
        """Insert knot ``t`` ``times`` times along ``direction`` (NURBS Book A5.3)."""
        return self._apply(direction, lambda c: c.insert_knot(t, times))

    def refine(self, knots, direction="u"):
        """Insert all ``knots`` along ``direction`` (NURBS Book A5.5)."""
        return self._apply(direction, lambda c: c.refine(knots))

    def elevate_degree(self, times=1, direction="u"):
        """Raise the degree along ``direction`` by ``times`` (NURBS Book A5.10)."""
        return self._apply(direction, lambda c: c.elevate_degree(times))

    def reverse(self, direction="u"):
        """The same surface with ``direction`` reversed, domain kept.

        Knots ``a + b - t_{L-1-i}``; poles reversed; a periodic direction keeps
        its storage: ``P'_j = P_{(n + p - 1 - j) mod n}``.
        """
        axis = _direction(direction)
        p, knots, periodic, (a, b) = self._params(axis)
        m = self.shape[axis]
        idx = (m + (p if periodic else 0) - 1 - np.arange(m)) % m
        rev = knots[::-1]
        k = (a + b) - rev
        k[rev == b], k[rev == a] = a, b
        ku, kv = (k, self.knots_v.copy()) if axis == 0 else (self.knots_u.copy(), k)
        return Surface.from_homogeneous(self.degree_u, self.degree_v, ku, kv,
                                        np.take(self.cpw, idx, axis=axis), self.rational,
                                        self.periodic_u, self.periodic_v)

    def swap_uv(self):
        """The same surface with u and v exchanged: poles transposed."""
        return Surface.from_homogeneous(
            self.degree_v, self.degree_u, self.knots_v.copy(), self.knots_u.copy(),
            self.cpw.transpose(1, 0, 2).copy(), self.rational, self.periodic_v,
            self.periodic_u)

    def __repr__(self):
        kind = "".join(("periodic-u " if self.periodic_u else "",
                        "periodic-v " if self.periodic_v else "",
                        "rational " if self.rational else ""))
        return (f"<{kind}Surface degrees=({self.degree_u}, {self.degree_v}) "
                f"poles={self.shape} d={self.dim} domain={self.domain_u} x {self.domain_v}>")

