"""Boundary-compatible cross derivatives of Yang 2006 §7.1, all halves of a fill at once.

Along a half ``H`` (corner at t = 0, midpoint at t = 1) with field ``F`` the
cross derivative is (see :mod:`.compat`)

    D~(t) = mu(t) F(t) + lambda(t) H'(t) + nu(t) H(t)  [+ R_0 (1 - t) + R_1 t],

``mu, lambda, nu`` linear, fitted at both ends (4x3 least squares, here one
batched pseudo-inverse for every end of every half).

The space of ``D~``.  ``mu F`` and ``nu H`` lie exactly in the *lean* space:
degree ``P = max(p_F, p_H) + 1``, at every break the larger of the raised
multiplicities ``m + P - p`` of ``F`` and ``H`` (a linear factor keeps the
continuity).  ``lambda H'`` is one order less smooth than ``H`` at each break,
so the exact space has one more knot at every break where ``F`` is as smooth
as ``H`` (the net grows by one pole row per break).  With a tolerance the
tangential term is instead collocated in the lean space at its Greville
abscissae (de Boor XIII; exact at both ends, which are Greville points) and
the 3D angle between the planes ``span(C', D~_lean)`` and
``span(C', D~_exact)`` is measured at :data:`CHECK_FRACTIONS` of every span;
above the tolerance (or at a flat corner, where ``mu(0) = 0`` leaves no
transversal part to measure against) the exact space is used.  On fitted
jets the measured angle is ~1e-6 degrees: the jump of ``H``'s top derivative
at a knot is of the order of the fit tolerance.
"""
from types import SimpleNamespace

import numpy as np
from scipy.interpolate import BSpline

from ...errors import FillError
from . import space
from .spline4 import Spline, spline
from .splines import bezier, c0_knots, combine, corner_term, hodograph, tangent_field

#: Relative |mu_0| below which a corner is flat (as :data:`compat.FLAT_RTOL`).
FLAT_RTOL = 1e-5
#: Where in each knot span of the lean space the lean field's plane is checked.
CHECK_FRACTIONS = np.array([0.1, 0.3, 0.5, 0.7, 0.9])


def end_data(s):
    """Value and first derivative at both ends of a clamped spline, from its poles.

    NURBS Book eq. 3.7: ``C'(0) = p / (u_{p+1} - u_0) (P_1 - P_0)`` and
    mirrored at the end.

    Parameters
    ----------
    s : Spline
        Clamped, degree >= 1.

    Returns
    -------
    ndarray (2, 2, d)
        ``[[C(0), C'(0)], [C(1), C'(1)]]``, kept on the Spline (do not modify).
    """
    e = s._ends
    if e is None:
        p, U, P = s.degree, s.knots, s.points
        e = s._ends = np.empty((2, 2, P.shape[1]))
        e[0, 0], e[1, 0] = P[0], P[-1]
        if P.shape[0] < 2:
            e[:, 1] = 0.0
        else:
            e[0, 1] = p / (U[p + 1] - U[0]) * (P[1] - P[0])
            e[1, 1] = p / (U[-1] - U[-p - 2]) * (P[-1] - P[-2])
    return e


def _fit_ends(halves, starts, ends):
    """Batched end fits: coefficients (m, 2, 3) of ``[F, H', H]`` and residuals (m, 2, 4)."""
    m = len(halves)
    M = np.empty((m, 2, 4, 3))
    for i, h in enumerate(halves):
        eh, ef = end_data(spline(h.edge)), end_data(spline(h.field))
        M[i, :, :, 0], M[i, :, :, 1], M[i, :, :, 2] = ef[:, 0], eh[:, 1], eh[:, 0]
    T = np.stack([np.asarray(starts, float), np.asarray(ends, float)], axis=1)   # (m, 2, 4)
    c = np.einsum("mekj,mej->mek", np.linalg.pinv(M), T)
    return c, T - np.einsum("mejk,mek->mej", M, c), M


def _exact_terms(H, F, c0, c1, r0, r1):
    """The terms of :func:`space.combine` for the exact space (and C0 knots of H)."""
    dH = hodograph(H)
    G, ab = tangent_field(H, dH) if c0_knots(H).size else (None, None)
    if G is not None:            # G1 joins: a continuous tangent field G, G(1) = a H' + b H
        lam1 = c1[1] / ab[0]
        terms = [((c0[0], c1[0]), F), ((c0[1], lam1), G), ((c0[2], c1[2] - lam1 * ab[1]), H)]
    elif c0_knots(H).size:       # H' jumps at a crease: confine the tangential term
        terms = [((c0[0], c1[0]), F), (None, corner_term(H, dH, c0[1])),
                 ((c0[2], c1[2]), H)]
        r1 = r1 + c1[1] * np.asarray(dH.points[-1])
    else:
        terms = [((c0[0], c1[0]), F), ((c0[1], c1[1]), dH), ((c0[2], c1[2]), H)]
    if np.linalg.norm(r0) + np.linalg.norm(r1) > 0.0:
        terms.append((None, bezier([r0, r1])))
    return terms


def _check_points(U):
    br = np.unique(U)
    return (br[:-1, None] + np.diff(br)[:, None] * CHECK_FRACTIONS[None, :]).ravel()


def _lean_group(items, tolerance):
    """``D~`` in the lean space where its planes stay within ``tolerance`` degrees (else
    None), for halves whose ``H`` and ``F`` have the same degrees and knots.

    One lean space, one scipy evaluation per curve kind (the halves' poles side
    by side), one collocation solve and one angle check for all of them: the
    same fields as one half at a time.

    Parameters
    ----------
    items : list of (Spline, Spline, ndarray (3,), ndarray (3,), ndarray (4,), ndarray (4,))
        ``(H, F, c0, c1, r0, r1)`` per half.
    tolerance : float

    Returns
    -------
    list of (Spline or None)
    """
    from .compat import angles
    H, F = items[0][0], items[0][1]
    k = len(items)
    lean = space.merged_space([F, H], extra=1)
    p, U = H.degree, H.knots
    dH = SimpleNamespace(degree=p - 1, knots=U[1:-1])                 # the space of H'
    same = space._merged_knots([F, dH, H], None, [1, 1, 1])[1].size == lean.knots.size
    g = lean.greville
    tc = np.zeros(0) if same else _check_points(lean.knots)
    t = np.concatenate([g, tc])
    if k == 1:
        bs, fs = H.spline(), F.spline()
    else:
        bs = BSpline.construct_fast(U, np.concatenate([it[0].points for it in items], 1), p)
        fs = BSpline.construct_fast(F.knots, np.concatenate([it[1].points for it in items], 1),
                                    F.degree)
    h, dh, f = (v.reshape(t.size, k, 4) for v in (bs(t), bs(t, nu=1), fs(t)))
    c0, c1, r0, r1 = (np.stack([it[i] for it in items]) for i in range(2, 6))
    sv = t[:, None, None]
    lin = lambda j: (1.0 - sv) * c0[None, :, j, None] + sv * c1[None, :, j, None]  # noqa: E731
    d = lin(0) * f + lin(1) * dh + lin(2) * h + (1.0 - sv) * r0[None] + sv * r1[None]
    P = lean.solve(d[:g.size].reshape(g.size, 4 * k))
    ok = np.ones(k, bool)
    if not same:
        n = g.size
        dl = BSpline.construct_fast(lean.knots, P, lean.degree)(tc).reshape(tc.size, k, 4)
        flat = lambda a: a.transpose(1, 0, 2).reshape(-1, a.shape[2])      # noqa: E731
        ang = angles(flat(h[n:]), flat(dh[n:]), flat(np.concatenate([dl, d[n:]], axis=2)))
        ok = ang.reshape(k, tc.size).max(axis=1) <= tolerance
    return [Spline(lean.degree, lean.knots, P[:, 4 * i:4 * i + 4]) if ok[i] else None
            for i in range(k)]


def cross_fields(halves, starts, ends, names, tolerance=None):
    """:func:`compat.boundary_cross` for many halves (§7.1).

    Parameters
    ----------
    halves : list of Half
    starts, ends : array_like (m, 4)
        Homogeneous vectors required at t = 0 (corner) and t = 1 (midpoint).
    names : list of str
        Where each half is, for messages.
    tolerance : float, optional
        Degrees the lean space's cross derivative may tilt the tangent planes
        (see the module docstring); None: always the exact space.

    Returns
    -------
    list of (Spline, float)
        ``D~`` and the relative residual at the corner, per half.
    """
    c, res, M = _fit_ends(halves, starts, ends)
    prep, groups = [], {}
    for i, h in enumerate(halves):
        c0, c1 = c[i, 0].copy(), c[i, 1]
        r0, r1 = res[i, 0], res[i, 1]
        start = np.asarray(starts[i], float)
        flat = FLAT_RTOL * np.linalg.norm(start) / np.linalg.norm(M[i, 0, :, 0])
        if -flat < c0[0] <= flat:
            c0[0] = 0.0              # flat corner (a split 1- or 2-sided hole): singular
        if c0[0] < 0.0 or c1[0] <= 0.0:
            raise FillError(f"{names[i]}: the sides meet at a reflex (> 180 degree) or"
                            " inverted angle, which a Coons patch cannot fill; split the"
                            " side there or fill with method='polar'")
        H, F = spline(h.edge), spline(h.field)
        prep.append((H, F, c0, c1, r0, r1))
        if tolerance is not None and c0[0] != 0.0 and not c0_knots(H).size:
            key = (H.degree, H.knots.tobytes(), F.degree, F.knots.tobytes())
            groups.setdefault(key, []).append(i)
    lean = {}
    for idx in groups.values():
        lean.update(zip(idx, _lean_group([prep[i] for i in idx], tolerance)))
    out = []
    for i, (H, F, c0, c1, r0, r1) in enumerate(prep):
        D = lean.get(i)
        if D is None:
            D = spline(combine(_exact_terms(H, F, c0, c1, r0, r1)))
        start = np.asarray(starts[i], float)
        out.append((D, float(np.linalg.norm(r0) / np.linalg.norm(start))))
    return out
