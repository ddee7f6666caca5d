"""Inner cross-boundary derivatives in 4D (Yang 2006 §6).

Along the inner curve ``CI_j^w`` the two patches that share it get the cross
derivatives

    X(t) = p(t) CI_j^w'(t) + q(t) T(t) + r(t) CI_j^w(t),

``p, q, r`` linear, ``T(t) = (1 - t) T_s + t T_e`` one tangent field for both
patches.  Every ``X(t)`` then lies in the 3-space ``span(CI^w, CI^w', T)``, so
the determinant of Yang's matrix (12), ``|X_a X_b CI^w' CI^w|``, vanishes and
the two patches are exactly G1 along the inner curve (before the twist
adjustment of §7.2).

The 4D cross operator of §6 gives Yang's ``T_s, T_e``; it does not put the
required end vectors exactly into ``span(D_s, T_s)`` when weights vary (the
term in ``CI^w`` is missing), so here the fields are chosen in the right
3-spaces directly and the ``r`` term makes the end conditions exact:

* ``T_s = CL_j^w'(1)``, the side's homogeneous tangent at the midpoint: with
  ``CI^w(0)`` and ``CI^w'(0)`` (parallel to the side's cross derivative) it
  spans the neighbour's tangent plane at the midpoint, and the end vectors
  are ``X_a(0) = CL_j^w'(1) = T_s`` and ``X_b(0) = CR~_j^w'(1) = -T_s``;
* ``T_e = (w_c N_f x t_e, 0)`` scaled to the 3D length of ``T_s``, ``t_e`` the unit
  tangent of ``CI_j`` at the centre: with ``C^w`` and ``CI^w'(1)`` it spans the
  central plane; ``X_a(1) = CI_{j-1}^w'(1)``, ``X_b(1) = CI_{j+1}^w'(1)``.

``p, q, r`` at each end solve a 4x3 system (exact, residual checked).  The
sign of ``T_e`` is taken so that ``q_a > 0`` at both ends (``q_b < 0``): the
two patches lie on opposite sides of the inner curve.  (``l_s = l_e = 1``: the
weights are checked on the final patches instead.)
"""
import numpy as np

from ...errors import FillError
from .splines import at, bezier, combine, hodograph, to3

#: Relative residual above which an end condition of §6 is not met.
END_FIT_RTOL = 1e-9
#: Coefficients below this (relative) are dropped (keeps degree 3 when r = 0).
ZERO_COEF_RTOL = 1e-13


def _coefs(basis, target):
    M = np.stack(basis, axis=1)
    c, *_ = np.linalg.lstsq(M, target, rcond=None)
    res = np.linalg.norm(M @ c - target)
    if res > END_FIT_RTOL * max(np.linalg.norm(target), 1e-300):
        raise FillError(f"inner cross derivative: end vector off its tangent plane by"
                        f" {res:.3g}; the inner curves are degenerate")
    return c


def _field(ci, dci, T, c0, c1):
    terms = [((c0[0], c1[0]), dci), ((c0[1], c1[1]), T)]
    scale = max(abs(c0[1]), abs(c1[1]), 1e-300)
    if max(abs(c0[2]), abs(c1[2])) > ZERO_COEF_RTOL * scale:
        terms.append(((c0[2], c1[2]), ci))
    return combine(terms)


def inner_cross(curves, out, inn, centre):
    """Cross derivatives on both sides of every inner curve.

    Parameters
    ----------
    curves : list of Curve
        ``CI_j^w`` (4D), from :func:`inner.inner_curves`.
    out, inn : list of Half
        From :func:`boundary.split_halves`.
    centre : Centre

    Returns
    -------
    xa, xb : list of Curve
        ``xa[j]`` = ``S_u(1, v)`` of patch j along ``CI_j``; ``xb[j]`` =
        ``S_v(u, 1)`` of patch j + 1 along ``CI_j`` (both 4D).
    """
    n = len(curves)
    xa, xb = [], []
    for j, ci in enumerate(curves):
        dci = hodograph(ci)
        e0, e1 = at(ci, 0.0, 1), at(ci, 1.0, 1)
        ts = at(out[j].edge, 1.0, 1)[1]
        te3 = np.cross(centre.normal, to3(e1[0], e1[1]))
        te3 *= np.linalg.norm(to3(e0[0], ts)) / np.linalg.norm(te3)
        te = np.r_[centre.weight * te3, 0.0]
        a_end = at(curves[j - 1], 1.0, 1)[1]
        b_end = at(curves[(j + 1) % n], 1.0, 1)[1]
        if _coefs([e1[1], te, e1[0]], a_end)[1] < 0.0:
            te = -te
        T = bezier([ts, te])
        b_start = at(inn[(j + 1) % n].edge, 1.0, 1)[1]
        ca0, ca1 = _coefs([e0[1], ts, e0[0]], ts), _coefs([e1[1], te, e1[0]], a_end)
        cb0, cb1 = _coefs([e0[1], ts, e0[0]], b_start), _coefs([e1[1], te, e1[0]], b_end)
        if not (ca1[1] > 0.0 and cb1[1] < 0.0 and cb0[1] < 0.0):
            raise FillError(f"inner curve {j}: the neighbouring inner curves do not lie on"
                            " opposite sides of it at the centre; the hole is too"
                            " distorted for a Coons fill (try method='polar')")
        xa.append(_field(ci, dci, T, ca0, ca1))
        xb.append(_field(ci, dci, T, cb0, cb1))
    return xa, xb
