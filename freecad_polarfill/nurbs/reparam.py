"""Reparameterizations that keep a curve's geometry: affine and Möbius.

Möbius (linear rational) reparameterization (Lee & Lucian, CAGD 8, 1991;
Yang 2006 §3 eq. 4).  Let ``s = psi(u) = (alpha u + beta) / (gamma u + delta)``
with ``alpha delta - beta gamma > 0`` and ``gamma u + delta != 0`` on the
knots, so ``psi`` is increasing; its inverse is
``u = phi(s) = (delta s - beta) / (alpha - gamma s)``.

Derivation.  For ``mu(s) = alpha - gamma s`` one has
``phi(s) - phi(s_i) = det (s - s_i) / (mu(s) mu(s_i))`` with ``s_i = psi(u_i)``.
Put that into the Cox–de Boor recursion: by induction on the degree,

    N_{i,p}(phi(s)) = Ñ_{i,p}(s) prod_{j=1..p} mu(s_{i+j}) / mu(s)^p,

``Ñ`` the B-splines on the mapped knots ``s_i`` (for p = 1 this is the line
above; the step p - 1 -> p multiplies the two recursion weights by the same
ratio).  Hence

    C(phi(s)) = sum Ñ_i(s) w_i c_i P_i / sum Ñ_i(s) w_i c_i,
    c_i = prod_{j=1..p} mu(s_{i+j}),

the factor ``mu(s)^p`` cancelling: the same control points, knots ``s_i``,
weights ``w_i c_i`` (Yang's ``prod (gamma s_{i+j} - alpha)`` is ``(-1)^p``
times this, the same curve).  In homogeneous form every ``P^w_i`` is multiplied
by ``c_i``.  Degree and knot multiplicities are kept.

The one-parameter family keeping the domain ``[a, b]`` is, with
``x = (u - a) / (b - a)`` and ``y = (s - a) / (b - a)``,

    x = alpha y / (alpha y + (1 - alpha) (1 - y)),   0 < alpha < 1,

i.e. ``y = psi(x) = (1 - alpha) x / (alpha + (1 - 2 alpha) x)`` and
``mu(y) = (1 - alpha) (1 - y) + alpha y``; ``alpha = 1/2`` is the identity.
For a clamped curve the end weights become ``w_0 (1 - alpha)^p`` and
``w_n alpha^p``, so with a constant factor any pair of positive end weights can
be prescribed (:func:`mobius_for_end_weights`).
"""
import numpy as np

from ..errors import KernelError
from .curve import Curve


def affine(curve, a, b):
    """Same poles, knots mapped linearly onto the domain ``[a, b]``.

    Parameters
    ----------
    curve : Curve
    a, b : float
        New domain, ``a < b``.

    Returns
    -------
    Curve
        ``C_new(s) = C(lo + (s - a) (hi - lo) / (b - a))``.
    """
    a, b = float(a), float(b)
    if not b > a:
        raise KernelError(f"reparameterize(): the new domain [{a}, {b}] is empty;"
                          " give a < b")
    lo, hi = curve.domain
    k = a + (curve.knots - lo) * ((b - a) / (hi - lo))
    k[curve.knots == lo], k[curve.knots == hi] = a, b
    return Curve.from_homogeneous(curve.degree, k, curve.cpw.copy(), curve.rational,
                                  curve.periodic)


def _require_open(curve, what):
    if curve.periodic:
        raise KernelError(f"{what}: a Möbius map is not periodic; convert the curve "
                          "with periodic.to_open() first")


def mobius_map(curve, alpha, beta, gamma, delta):
    """General Möbius reparameterization ``s = (alpha u + beta) / (gamma u + delta)``.

    Yang 2006 eq. 4 with the weight rule of Lee & Lucian (see module docstring).

    Parameters
    ----------
    curve : Curve
        Open (not periodic), rational or not.
    alpha, beta, gamma, delta : float
        ``alpha delta - beta gamma > 0`` and ``gamma u + delta`` of one sign on
        the knots.

    Returns
    -------
    Curve
        Rational, same degree and control points, knots ``psi(u_i)``,
        homogeneous poles multiplied by ``prod_{j=1..p} (alpha - gamma s_{i+j})``
        (normalised to positive).  ``C_new(psi(u)) = C(u)``.
    """
    _require_open(curve, "mobius_map()")
    u = curve.knots
    den = gamma * u + delta
    if alpha * delta - beta * gamma <= 0:
        raise KernelError("mobius_map(): alpha delta - beta gamma must be > 0"
                          " (an increasing map); reverse the curve instead")
    if np.any(den == 0) or np.any(np.sign(den) != np.sign(den[0])):
        raise KernelError("mobius_map(): gamma u + delta vanishes inside the knot "
                          "range; choose a pole of the map outside the domain")
    s = (alpha * u + beta) / den
    p = curve.degree
    mu = alpha - gamma * s
    idx = np.arange(curve.n_ctrl)[:, None] + 1 + np.arange(p)
    c = np.prod(mu[idx], axis=1)
    c = c / c[np.argmax(np.abs(c))]                       # global scale and sign: same curve
    return Curve.from_homogeneous(p, s, curve.cpw * c[:, None], True, False)


def mobius_coefficients(alpha, a, b):
    """``(alpha_, beta, gamma, delta)`` of the domain-keeping map of :func:`mobius`.

    ``s = psi(u)`` with ``y = (1 - alpha) x / (alpha + (1 - 2 alpha) x)``,
    ``x = (u - a)/(b - a)``, ``y = (s - a)/(b - a)``.
    """
    L = b - a
    A, G, D = 1.0 - alpha, 1.0 - 2.0 * alpha, alpha
    # s = a + L A (u - a) / (G (u - a) + D L), written as (alpha_ u + beta) / (gamma u + delta)
    return a * G + L * A, a * D * L - a * a * G - L * A * a, G, D * L - G * a


def mobius_parameter(alpha, s, a=0.0, b=1.0):
    """Old parameter ``u`` at new parameter ``s`` for :func:`mobius`, shape of ``s``.

    ``x = alpha y / (alpha y + (1 - alpha) (1 - y))`` in normalised coordinates.
    """
    y = (np.asarray(s, dtype=float) - a) / (b - a)
    x = alpha * y / (alpha * y + (1.0 - alpha) * (1.0 - y))
    return a + (b - a) * x


def mobius(curve, alpha):
    """Domain-keeping Möbius reparameterization (Yang 2006 eq. 4), ``0 < alpha < 1``.

    Parameters
    ----------
    curve : Curve
        Open curve on ``[a, b]``.
    alpha : float
        ``1/2`` is the identity; ``C_new(s) = C(mobius_parameter(alpha, s, a, b))``.

    Returns
    -------
    Curve
        Same degree, control points and knot multiplicities; knots
        ``a + (b - a) psi(x_i)``; homogeneous poles times
        ``prod_{j=1..p} ((1 - alpha)(1 - y_{i+j}) + alpha y_{i+j})``.
    """
    if not 0.0 < alpha < 1.0:
        raise KernelError(f"mobius(): alpha = {alpha!r} must lie in (0, 1); 1/2 keeps"
                          " the parameterization")
    _require_open(curve, "mobius()")
    a, b = curve.domain
    out = mobius_map(curve, *mobius_coefficients(alpha, a, b))
    k = out.knots
    k[curve.knots == a], k[curve.knots == b] = a, b
    return out


def scale_weights(curve, factor):
    """The same curve with every homogeneous pole (so every weight) times ``factor > 0``."""
    if not factor > 0:
        raise KernelError(f"scale_weights(): factor {factor!r} must be positive")
    return curve.with_cpw(curve.cpw * float(factor), rational=True)


def mobius_alpha_for_end_weights(curve, w_start, w_end):
    """``alpha`` of :func:`mobius` making the end-weight ratio ``w_end / w_start``.

    For a clamped curve of degree p the end weights after :func:`mobius` are
    ``w_0 (1 - alpha)^p`` and ``w_n alpha^p``; solve
    ``(alpha / (1 - alpha))^p = (w_end / w_start) / (w_n / w_0)``.
    """
    w = curve.cpw[:, -1]
    rho = ((w_end / w_start) / (w[-1] / w[0])) ** (1.0 / curve.degree)
    return rho / (1.0 + rho)


def mobius_for_end_weights(curve, w_start, w_end=None):
    """The same curve with prescribed end weights (Yang 2006 §3).

    Parameters
    ----------
    curve : Curve
        Open and clamped (its end poles are its end points).
    w_start : float
        Weight wanted at the first pole (> 0).
    w_end : float, optional
        Weight wanted at the last pole (> 0).  When omitted all weights are
        scaled by ``w_start / w_0`` (Yang's ``f_s`` step).

    Returns
    -------
    Curve
        A Möbius reparameterization (:func:`mobius`) times a constant: same
        geometry, degree, knot structure and domain.
    """
    _require_open(curve, "mobius_for_end_weights()")
    p = curve.degree
    k = curve.knots
    if np.any(k[:p + 1] != k[0]) or np.any(k[-p - 1:] != k[-1]):
        raise KernelError("mobius_for_end_weights(): the curve is not clamped, its end "
                          "poles are not its end points; insert the end knots first")
    for name, w in (("w_start", w_start), ("w_end", w_end)):
        if w is not None and not w > 0:
            raise KernelError(f"mobius_for_end_weights(): {name} = {w!r} must be > 0")
    out = curve
    if w_end is not None:
        out = mobius(curve, mobius_alpha_for_end_weights(curve, w_start, w_end))
    return scale_weights(out, w_start / out.cpw[0, -1])
