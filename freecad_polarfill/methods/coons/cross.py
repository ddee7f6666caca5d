"""Inner cross-boundary derivatives in 4D (Yang 2006 §6).

Along the inner curve ``CI_j^w`` the two patches that share it get the cross
derivatives

    X(t) = p(t) CI_j^w'(t) + q(t) T(t) + r(t) CI_j^w(t)   [+ R(t)],

``p, q, r`` linear, ``T(t) = (1 - t) T_s / l_s + t T_e / l_e`` one tangent
field for both patches, ``q(t) = (1 - t) q_s l_s + t q_e l_e`` (Yang's steps
4-6).  Every ``X(t)`` then lies in the 3-space ``span(CI^w, CI^w', T)``, so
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
  are ``X_a(0) = CL_j^w'(1) = T_s`` and ``X_b(0) = CR~_j^w'(1) ~ -T_s``;
* ``T_e = (w_c N_f x t_e, 0)`` scaled to the 3D length of ``T_s``, ``t_e`` the unit
  tangent of ``CI_j`` at the centre: with ``C^w`` and ``CI^w'(1)`` it spans the
  central plane; ``X_a(1) = CI_{j-1}^w'(1)``, ``X_b(1) = CI_{j+1}^w'(1)``.

``p, q, r`` at each end solve a 4x3 system.  Its residual ``R`` is zero up to
rounding except where the side was joined from two edges at its midpoint
(:mod:`merge`): the two halves' tangents there agree only to the jets' fit
error (1e-8 measured on a torus seam), so ``X_b(0)`` is off the plane of
``X_a(0)`` by that much.  The residual is added as the linear term
``R(t) = (1 - t) R_0 + t R_1`` (the ends stay exact, as §7 needs; the inner
edge's G1 is off by the residual's angle, ~1e-8 rad) and only a residual
above :data:`~freecad_polarfill.nurbs.tolerances.INNER_END_RTOL` is an
error.  The sign of ``T_e`` is taken so that ``q_a > 0`` at both ends
(``q_b < 0``): the two patches lie on opposite sides of the inner curve.

The scaling factors (step 7).  Only ``lambda = l_s / l_e`` matters: in
quadratic Bernstein form

    q(t) T(t) = (1-t)^2 q_s T_s + 2 t (1-t) g_1 + t^2 q_e T_e,
    g_1 = (lambda q_s T_e + q_e T_s / lambda) / 2,

so the ends are kept for every ``lambda > 0`` and the field, shared by both
patches, stays in the same 3-spaces (G1 exact for every ``lambda``).  Yang
asks that the poles of ``SV(t) = CI^w(t) - X(t) / 3`` (the Coons pole row
next to the inner curve, Lin's rule of §8) have positive weights.  In
Bernstein form of the field's degree ``d`` (3, or 4 with the ``r`` term) a
weight of ``SV`` is ``a_i + b_i lambda + c_i / lambda`` with ``b_i`` from
``E4(q_s T_e)`` and ``c_i`` from ``E4(q_e T_s)`` (the ends ``i = 0, d`` do
not depend on lambda: they are Yang's condition (2) and ``w_2 > 0`` of the
inner curve).  Yang's two linear equations for ``l_s, l_e`` (both printed
for ``E4`` of the middle poles of ``BR``) overdetermine the one free ratio;
what they are for is this positivity, so here ``lambda`` is the value
closest to 1 (in ``|log lambda|``) at which every interior weight of both
``SV_a`` and ``SV_b`` is at least :data:`WEIGHT_MARGIN` times the smaller end
weight of ``CI`` (``lambda = 1``, the unscaled field, whenever it already
is; otherwise a root of one of the quadratics
``b_i lambda^2 + (a_i - m) lambda + c_i = 0``).

Everything is built in Bernstein form directly (one inner curve is a cubic
Bézier; products with linear factors by ``(1-t) B^n_i = (n+1-i)/(n+1)
B^{n+1}_i``, ``t B^n_i = (i+1)/(n+1) B^{n+1}_{i+1}``), exact.
"""
import numpy as np

from ...errors import FillError
from ...nurbs.tolerances import INNER_END_RTOL
from .spline4 import Spline, pinv, spline
from .splines import at, cross3, to3

#: Coefficients below this (relative) are dropped (keeps degree 3 when r = 0).
ZERO_COEF_RTOL = 1e-13
#: Smallest interior weight of ``CI - X / 3`` wanted, relative to CI's smaller end weight.
WEIGHT_MARGIN = 0.05
#: Bézier knots of degree 3 and 4.
_BEZ = {d: np.r_[np.zeros(d + 1), np.ones(d + 1)] for d in (3, 4)}


def _linear_mats(n):
    """Matrices (n + 2, n + 1) of multiplying a degree-n Bézier by ``1 - t`` and by ``t``."""
    j = np.arange(n + 2)[:, None]
    i = np.arange(n + 1)[None, :]
    return (((i == j) * (n + 1 - j)) / (n + 1.0), ((i == j - 1) * j) / (n + 1.0))


_LIN = {n: _linear_mats(n) for n in range(5)}
#: Degree elevation matrices ``_ELEV[(n, d)]`` (d + 1, n + 1), n <= d <= 4.
_ELEV = {(n, n): np.eye(n + 1) for n in range(5)}
for _n in range(3, -1, -1):
    for _d in range(_n + 1, 5):
        _ELEV[(_n, _d)] = _ELEV[(_n + 1, _d)] @ (_LIN[_n][0] + _LIN[_n][1])


def _fits(M, B, names):
    """Batched 4D least squares ``B ~ M c`` at every inner curve end.

    Parameters
    ----------
    M : ndarray (m, 4, 3)
        Bases ``[CI', T, CI]`` at the ends.
    B : ndarray (m, 4, 2)
        Two target vectors per end (the two patches' end vectors).
    names : list of str
        Where each end is (messages).

    Returns
    -------
    c : ndarray (m, 3, 2)
        ``(p, q, r)`` per target.
    res : ndarray (m, 4, 2)
        Residuals ``B - M c``.
    off : ndarray (m, 2)
        Their lengths relative to the targets'.

    Raises FillError where a residual exceeds INNER_END_RTOL relative.
    """
    c = pinv(M) @ B
    res = B - M @ c
    off = np.linalg.norm(res, axis=1) / np.maximum(np.linalg.norm(B, axis=1), 1e-300)
    bad = np.argwhere(off > INNER_END_RTOL)
    if bad.size:
        i, k = bad[0]
        raise FillError(f"inner cross derivative at {names[i]}: end vector off its tangent"
                        f" plane by {off[i, k]:.3g} (relative); the inner curves are"
                        " degenerate (a side whose tangent turns there?); try method='polar'")
    return c, res, off


def _parts_many(Q, c0, c1, res0, res1, ts, te, d):
    """Bézier poles of m fields ``X = fixed + lambda Y + Z / lambda`` (module docstring).

    ``fixed`` = ``((1-t) p_0 + t p_1) CI'`` + ``q``'s ends ``q_0 T_s``, ``q_1 T_e`` (the
    quadratic's middle pole is ``Y`` and ``Z``) + the residual line ``R``, + ``((1-t) r_0
    + t r_1) CI`` when d = 4; products with linear factors and degree elevations by
    the exact Bernstein matrices ``_LIN``, ``_ELEV``.

    Parameters
    ----------
    Q : ndarray (m, 4, 4)
        Homogeneous cubic Bézier poles of the inner curves.
    c0, c1 : ndarray (m, 3)
        ``(p, q, r)`` at t = 0 and 1.
    res0, res1, ts, te : ndarray (m, 4)
    d : int
        3, or 4 with the r term.

    Returns
    -------
    fixed, Y, Z : ndarray (m, d + 1, 4)
    """
    m = Q.shape[0]
    dQ = 3.0 * np.diff(Q, axis=1)                                       # CI', (m, 3, 4)
    L0, L1 = _LIN[2]
    fixed = (c0[:, 0, None, None] * L0 + c1[:, 0, None, None] * L1) @ dQ
    zero = np.zeros((m, 4))
    fixed = fixed + _ELEV[(2, 3)] @ np.stack([c0[:, 1, None] * ts, zero, c1[:, 1, None] * te], 1)
    fixed = fixed + _ELEV[(1, 3)] @ np.stack([res0, res1], 1)
    fixed = _ELEV[(3, d)] @ fixed
    if d == 4:
        L0, L1 = _LIN[3]
        fixed = fixed + (c0[:, 2, None, None] * L0 + c1[:, 2, None, None] * L1) @ Q
    Y = _ELEV[(2, d)] @ np.stack([zero, 0.5 * c0[:, 1, None] * te, zero], 1)
    Z = _ELEV[(2, d)] @ np.stack([zero, 0.5 * c1[:, 1, None] * ts, zero], 1)
    return fixed, Y, Z


def _unscaled_ok(Qd, fixed, Y, Z):
    """Whether ``lambda = 1`` passes :func:`_ratio`'s weight test, per inner curve (m,).

    ``Qd`` (m, d + 1, 4): the curves' poles in degree d; ``fixed, Y, Z`` (2m, d + 1, 4):
    the fields a (first m) and b.  The same sums as ``_ratio``'s test at 1.
    """
    m = Qd.shape[0]
    thr = WEIGHT_MARGIN * np.minimum(Qd[:, 0, 3], Qd[:, -1, 3])
    a = Qd[None, :, 1:-1, 3] - fixed[:, 1:-1, 3].reshape(2, m, -1) / 3.0
    b, c = (-v[:, 1:-1, 3].reshape(2, m, -1) / 3.0 for v in (Y, Z))
    return np.all(a + b * 1.0 + c / 1.0 >= (thr * (1.0 - 1e-9))[None, :, None], axis=(0, 2))


def _ratio(Qd, parts):
    """``lambda = l_s / l_e`` of step 7: closest to 1 with every interior SV weight >= margin.

    Qd : (d + 1, 4) poles of CI in degree d; parts : list of (fixed, Y, Z) of the fields.
    """
    m = WEIGHT_MARGIN * min(Qd[0, 3], Qd[-1, 3])
    a = np.concatenate([Qd[1:-1, 3] - f[1:-1, 3] / 3.0 for f, _, _ in parts])
    b = np.concatenate([-Y[1:-1, 3] / 3.0 for _, Y, _ in parts])
    c = np.concatenate([-Z[1:-1, 3] / 3.0 for _, _, Z in parts])

    def ok(lam):
        return bool(np.all(a + b * lam + c / lam >= m * (1.0 - 1e-9)))

    if ok(1.0):
        return 1.0
    cands = []
    for bi, ai, ci in zip(b, a - m, c):
        roots = np.roots([bi, ai, ci]) if bi != 0.0 else (
            np.array([-ci / ai]) if ai != 0.0 else np.array([]))
        cands += [float(r.real) for r in np.atleast_1d(roots)
                  if abs(r.imag) <= 1e-12 * abs(r) and r.real > 0.0]
    good = [lam for lam in cands if ok(lam)]
    return min(good, key=lambda lam: abs(np.log(lam))) if good else 1.0


def _end_data(Qs, out, inn, centre):
    """Bases (2n, 4, 3) and targets (2n, 4, 2) of the end fits; rows 2j: midpoint, 2j+1: centre."""
    n = len(Qs)
    Q = np.array(Qs)                                                     # (n, 4, 4)
    d0, d1 = 3.0 * (Q[:, 1] - Q[:, 0]), 3.0 * (Q[:, 3] - Q[:, 2])
    ts = np.array([at(h.edge, 1.0, 1)[1] for h in out])
    bs = np.array([at(h.edge, 1.0, 1)[1] for h in inn])
    nxt, prv = np.arange(1, n + 1) % n, np.arange(-1, n - 1)
    bs = bs[nxt]                                                         # inn[j + 1]
    te3 = cross3(centre.normal, to3(Q[:, 3], d1))
    te3 *= (np.linalg.norm(to3(Q[:, 0], ts), axis=1)
            / np.linalg.norm(te3, axis=1))[:, None]
    te = np.concatenate([centre.weight * te3, np.zeros((n, 1))], axis=1)
    M = np.empty((2 * n, 4, 3))
    M[0::2] = np.stack([d0, ts, Q[:, 0]], axis=2)
    M[1::2] = np.stack([d1, te, Q[:, 3]], axis=2)
    B = np.empty((2 * n, 4, 2))
    B[0::2] = np.stack([ts, bs], axis=2)
    B[1::2] = np.stack([d1[prv], d1[nxt]], axis=2)
    return M, B, ts, te


def inner_cross(curves, out, inn, centre, info=None, ratio=None):
    """Cross derivatives on both sides of every inner curve.

    Parameters
    ----------
    curves : list of Curve
        ``CI_j^w`` (4D cubic Béziers), from :func:`inner.inner_curves`.
    out, inn : list of Half
        From :func:`boundary.split_halves`.
    centre : Centre
    info : dict, optional
        Filled with ``ratios`` (``l_s / l_e`` per inner curve) and
        ``end_residual_max`` (largest relative residual of the end fits).
    ratio : float, optional
        Use this ``l_s / l_e`` everywhere instead of step 7's choice (1 is the
        unscaled field; for tests and comparisons).

    Returns
    -------
    xa, xb : list of Spline
        ``xa[j]`` = ``S_u(1, v)`` of patch j along ``CI_j``; ``xb[j]`` =
        ``S_v(u, 1)`` of patch j + 1 along ``CI_j`` (both 4D Béziers of degree
        3, or 4 where the ``r`` term is needed).
    """
    n = len(curves)
    Qs = [spline(c).points for c in curves]                             # (4, 4) each
    M, B, ts, te = _end_data(Qs, out, inn, centre)
    names = [f"the {w} of inner curve {j}" for j in range(n) for w in ("midpoint", "centre end")]
    c, res, rel = _fits(M, B, names)
    flip = c[1::2, 1, 0] < 0.0                                          # q_a(1) > 0 wanted
    te[flip] *= -1.0
    c[1::2, 1][flip] *= -1.0
    c0, c1, r0, r1 = c[0::2], c[1::2], res[0::2], res[1::2]              # (n, 3|4, 2)
    bad = ~((c1[:, 1, 0] > 0.0) & (c1[:, 1, 1] < 0.0) & (c0[:, 1, 1] < 0.0))
    if bad.any():
        raise FillError(f"inner curve {int(np.argmax(bad))}: the neighbouring inner curves do"
                        " not lie on opposite sides of it at the centre; the hole is too"
                        " distorted for a Coons fill (try method='polar')")
    rmax = np.maximum(np.abs(c0[:, 2]).max(axis=1), np.abs(c1[:, 2]).max(axis=1))
    scale = np.maximum(np.maximum(np.abs(c0[:, 1]).max(axis=1), np.abs(c1[:, 1]).max(axis=1)),
                       1e-300)
    degs = np.where(rmax > ZERO_COEF_RTOL * scale, 4, 3)
    Q = np.array(Qs)
    xa, xb, ratios, sv = [None] * n, [None] * n, [None] * n, []
    for d in (3, 4):
        js = np.flatnonzero(degs == d)
        if not js.size:
            continue
        jj = np.concatenate([js, js])                   # field a of each curve, then field b
        side = np.repeat([0, 1], js.size)
        fixed, Y, Z = _parts_many(Q[jj], c0[jj, :, side], c1[jj, :, side], r0[jj, :, side],
                                  r1[jj, :, side], ts[jj], te[jj], d)
        m = js.size
        Qd = _ELEV[(3, d)] @ Q[js]                                        # (m, d + 1, 4)
        unscaled = _unscaled_ok(Qd, fixed, Y, Z)
        for i, j in enumerate(js):
            parts = [(fixed[i], Y[i], Z[i]), (fixed[m + i], Y[m + i], Z[m + i])]
            lam = float(ratio) if ratio is not None else \
                1.0 if unscaled[i] else _ratio(Qd[i], parts)
            pa = fixed[i] + lam * Y[i] + Z[i] / lam
            pb = fixed[m + i] + lam * Y[m + i] + Z[m + i] / lam
            xa[j], xb[j] = Spline(d, _BEZ[d], pa), Spline(d, _BEZ[d], pb)
            ratios[j] = lam
            sv.append(min((Qd[i, :, 3] - pa[:, 3] / 3.0).min(),   # weights of CI - X / 3
                          (Qd[i, :, 3] - pb[:, 3] / 3.0).min()))
    if info is not None:
        info.update(ratios=ratios, end_residual_max=float(rel.max()),
                    sv_weight_min=float(min(sv)))
    return xa, xb
