"""Inner curves: cubic rational Béziers from the side midpoints to the centre (Yang 2006 §5).

``P_0 = C_k`` (weight ``w_0 = w_k``), ``P_3 = C`` (weight ``w_3 = w_c``),
end tangents ``T_s^u`` (the cross derivative at the midpoint) and
``T_e^u = unit(C - C_k^pi)`` (``C_k^pi`` the projection of ``C_k`` onto the
central plane), inner poles (eq. 8)

    P_1 = P_0 + w_0 alpha T_s^u / (3 w_1),   P_2 = P_3 - w_3 alpha T_e^u / (3 w_2),

so ``|CI'(0)| = |CI'(1)| = alpha``, with ``w_2 = (w_0 + 2 w_3) / 3`` and
``w_1 = w_0 + alpha w~`` (eq. 11, ``w~`` the fourth coordinate of the
homogeneous cross derivative per unit 3D speed).  Eq. 9 asks also
``|CI'(1/2)| = alpha``.  The paper's closed form of the quadratic eq. 10 is
garbled; for all weights 1 it is ``(16 - |T_s + T_e|^2) alpha^2 + 12 (P_3 - P_0)
. (T_s + T_e) alpha - 36 |P_3 - P_0|^2 = 0`` (derived here and checked by the
tests).  Instead of eq. 10 + the fixed-point iteration of eq. 11 we solve the
defining scalar equation ``|CI'(1/2; alpha)| = alpha`` (with eq. 11 inside)
directly by bracketing (``scipy.optimize.brentq``): ``g(0+) > 0`` and
``g(alpha) < 0`` for large alpha because ``|T_s + T_e| < 4``.
"""
import numpy as np
from scipy.optimize import brentq

from ...errors import FillError
from ...nurbs import Curve
from .spline4 import Spline, spline, vnorm

BEZ3 = np.r_[np.zeros(4), np.ones(4)]


def _homogeneous_cubic(p0, p3, ts, te, w0, w3, wt, alpha):
    """Homogeneous Bézier poles (4, 4) of the inner curve for a given alpha (eq. 8, 11)."""
    w1 = w0 + alpha * wt
    w2 = (w0 + 2.0 * w3) / 3.0
    if w1 <= 0.0:
        raise FillError("inner curve: the second weight (eq. 11) is not positive;"
                        " the cross derivative's weight decreases too fast at a midpoint")
    pts = np.array([p0, p0 + w0 * alpha * ts / (3.0 * w1), p3 - w3 * alpha * te / (3.0 * w2),
                    p3])
    w = np.array([w0, w1, w2, w3])
    return np.concatenate([pts * w[:, None], w[:, None]], axis=1)


def _rational_cubic(p0, p3, ts, te, w0, w3, wt, alpha):
    cpw = _homogeneous_cubic(p0, p3, ts, te, w0, w3, wt, alpha)
    return Curve.from_homogeneous(3, BEZ3, cpw, rational=True)


def _mid_speed(cpw):
    """3D speed at t = 1/2 of a homogeneous cubic Bézier (de Casteljau at 1/2 in closed form)."""
    h = (cpw[0] + 3.0 * (cpw[1] + cpw[2]) + cpw[3]) / 8.0
    d = 0.75 * (cpw[3] + cpw[2] - cpw[1] - cpw[0])
    return vnorm((d[:3] - d[3] * h[:3] / h[3]) / h[3])


def _speed_coefficients(p0, p3, ts, te, w0, w3, wt):
    """``h(alpha) = h0 + alpha h1`` and ``d(alpha) = d0 + alpha d1`` (4 floats each).

    The homogeneous poles of eq. 8 / 11 are affine in alpha: ``P^w_1 =
    (w_0 P_0, w_0) + alpha (wt P_0 + w_0 T_s / 3, wt)``, ``P^w_2 = (w_2 P_3, w_2)
    - alpha (w_3 T_e / 3, 0)``; so are the point ``h = B^w(1/2)`` and the
    derivative ``d = B^w'(1/2)`` (de Casteljau at 1/2 in closed form).
    """
    w2 = (w0 + 2.0 * w3) / 3.0
    a0 = np.empty((4, 4))
    a0[0, :3], a0[1, :3], a0[2, :3], a0[3, :3] = p0 * w0, p0 * w0, p3 * w2, p3 * w3
    a0[:, 3] = w0, w0, w2, w3
    a1 = np.empty((2, 4))
    a1[0, :3], a1[1, :3] = p0 * wt + w0 * ts / 3.0, -w3 * te / 3.0
    a1[:, 3] = wt, 0.0
    h0 = (a0[0] + 3.0 * (a0[1] + a0[2]) + a0[3]) / 8.0
    d0 = 0.75 * (a0[3] + a0[2] - a0[1] - a0[0])
    return [x.tolist() for x in (h0, 3.0 * (a1[0] + a1[1]) / 8.0, d0, 0.75 * (a1[1] - a1[0]))]


def solve_alpha(p0, p3, ts, te, w0=1.0, w3=1.0, wt=0.0):
    """Tangent length alpha of eq. 9: equal speed at t = 0, 1/2, 1.

    ``g(alpha) = |CI'(1/2; alpha)| - alpha`` is evaluated on plain floats
    from :func:`_speed_coefficients` (the same value as
    :func:`_mid_speed` of :func:`_homogeneous_cubic`), bracketed and solved by
    ``brentq``.

    Parameters
    ----------
    p0, p3 : ndarray (3,)
    ts, te : ndarray (3,)
        Unit end tangents.
    w0, w3 : float
        End weights.
    wt : float
        ``dw_1 / d alpha`` of eq. 11.

    Returns
    -------
    float
    """
    chord = vnorm(p3 - p0)
    if chord <= 0.0:
        raise FillError("a side midpoint coincides with the central point; the hole is"
                        " degenerate")
    h0, h1, d0, d1 = _speed_coefficients(p0, p3, ts, te, w0, w3, wt)
    w0, wt = float(w0), float(wt)
    (ha, hb, hc, hw), (ia, ib, ic, iw) = h0, h1
    (da, db, dc, dw), (ea, eb, ec, ew) = d0, d1

    def g(a):
        # |CI'(1/2)| - alpha on plain floats, written out (the same operations as the
        # sums over the coordinates: 0 + x is x)
        if w0 + a * wt <= 0.0:
            raise FillError("inner curve: the second weight (eq. 11) is not positive;"
                            " the cross derivative's weight decreases too fast at a midpoint")
        w = hw + a * iw
        r = (dw + a * ew) / w
        s = (((da + a * ea) - r * (ha + a * ia)) ** 2 + ((db + a * eb) - r * (hb + a * ib)) ** 2
             + ((dc + a * ec) - r * (hc + a * ic)) ** 2) ** 0.5
        return s / w - a

    hi = chord
    while g(hi) > 0.0:
        hi *= 2.0
    return brentq(g, 1e-9 * chord, hi, xtol=1e-14 * chord)


def inner_curves(centre, sides):
    """Homogeneous inner curves ``CI_k^w`` (4D non-rational cubic Béziers).

    Parameters
    ----------
    centre : Centre
    sides : list of SideData

    Returns
    -------
    curves : list of Curve
        ``CI_k^w`` from the midpoint of side k (t = 0) to the centre (t = 1).
    alphas : ndarray (n,)
    """
    nrm, c = centre.normal, centre.point
    out, alphas = [], []
    for k, s in enumerate(sides):
        p0 = centre.mids[k]
        proj = p0 - np.dot(p0 - c, nrm) * nrm
        te = c - proj
        if vnorm(te) <= 1e-12 * vnorm(p0 - c):
            te = c - p0
        te = te / vnorm(te)
        # eq. 11: w_1 = w_0 + t w~ with the 3D speed 3 |D - w~ P_0| t / w_0 = alpha
        f = spline(s.Fw)(0.5)[0] if centre.fields is None else centre.fields[k]
        w0 = centre.mid_weights[k]
        speed = vnorm(f[:3] - f[3] * p0)
        wt = f[3] * w0 / (3.0 * speed)
        a = solve_alpha(p0, c, centre.tangents[k], te, w0, centre.weight, wt)
        out.append(Spline(3, BEZ3, _homogeneous_cubic(p0, c, centre.tangents[k], te, w0,
                                                       centre.weight, wt, a)))
        alphas.append(a)
    return out, np.array(alphas)
