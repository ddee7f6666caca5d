"""Cancelling a fast-changing tangential part of a cross-derivative field (input handling).

A side's field ``F = (A, 0)`` may carry a tangential part that varies fast
(a fitted jet whose transversal parameter lines turn sharply near a corner).
Everything of Yang 2006 §5-§8 that is built from ``F`` inherits that turn, and
the patch next to the corner folds (§7.1 only fixes the ends).  Only the
tangent planes ``span(C^w, C^w', F)`` matter for G1, so ``F`` may be replaced by

    F~(t) = F(t) + b(t) C^w'(t)

for any scalar spline ``b`` (DESIGN.md "Corners": ``D' = mu D + lambda C'``,
here with ``mu = 1``): every tangent plane is kept *exactly*, whatever ``b``.
In 3D (``to3`` is linear in the vector) the field becomes ``D + b T`` with
``T = to3(C^w, C^w')`` the boundary tangent, so the choice

    b = -beta,   beta(t) = (D . T) / (T . T)

makes ``F~`` perpendicular to the boundary.  ``beta`` is rational in general;
``b`` interpolates ``-beta`` at the Greville abscissae of a spline space of
degree ``max(1, deg F - deg C^w')`` on the breaks of ``F`` and ``C^w`` (exact
when the tangential part is a spline of that space times ``C^w'``, as in the
test holes), and ``F~`` is the exact product ``b C^w'`` (Mørken / Piegl &
Tiller symbolic product) added to ``F``.  This raises the field's degree at
most to ``deg F`` (plus knots), so it is done only where the tangential part
changes fast: ``max |d tau / dt| > TANGENTIAL_RATE * max |D|`` with
``tau = beta |T|`` its 3D length, or where it is large:
``max |tau| > TANGENTIAL_LEAN * min |n|``, ``n = D - beta T`` the field's part
perpendicular to the boundary (:func:`tangential_lean`).  A field lying nearly
along its side somewhere makes every Coons patch built from it shear along
the side: the patch next to a flat (split) corner overshoots the inner curve
and folds along it (issue #8: a torus, a cylinder across its seam, a revolved
sheet, a capsule junction; a lean 2.2 .. 5.1 there, at most 1.24 on the bench
holes).

A positive factor keeps the tangent planes as well: :func:`even_size`
multiplies a field whose normal part varies more than ``SIZE_RATIO`` times
along its side by a cubic ``s > 0`` that makes it nearly constant (the
creased revolved hole of issue #8, 7.6 times; the bench holes vary at most
1.38 times and are untouched).
"""
import numpy as np

from ...nurbs import Curve
from ...nurbs.product import product
from .space import Space, combine, merged_space
from .spline4 import Spline, einsum, evaluate_bs
from .splines import hodograph, to3

#: Tangential change per unit parameter, relative to the field's size, above which
#: the tangential part is cancelled.
TANGENTIAL_RATE = 6.0
#: Samples for the rate test (and :func:`even_size`'s factor).
RATE_SAMPLES = 257
#: Samples of :func:`tangential_measures` (every other one of RATE_SAMPLES): scipy's de
#: Boor costs per point.  On every side of the engine and FreeCAD test suites (1051
#: sides) the three decisions (rate, lean, spread against their thresholds) are those
#: of RATE_SAMPLES; every fourth (65) gave the same too.
MEASURE_SAMPLES = 129
#: Largest tangential length of the field relative to its smallest normal part above
#: which the tangential part is cancelled (:func:`tangential_lean`).
TANGENTIAL_LEAN = 1.75
#: Ratio of the largest to the smallest normal part of a field above which the field is
#: rescaled by a positive spline (:func:`even_size`; 5.4 .. 11 on the folding holes of
#: issue #8, at most 1.38 on the bench holes).
SIZE_RATIO = 3.0
#: Degree and interior knots of :func:`even_size`'s scale factor.
SIZE_DEGREE = 3
SIZE_KNOTS = (0.25, 0.5, 0.75)


def _beta(H, dH, F, t):
    return _beta_of(H(t), dH(t), F(t))


def _beta_of(e, e1, f):
    """``beta = (D . T) / (T . T)``, the tangential length ``beta |T|`` and ``|D|`` (m,) each."""
    T, D = to3(e, e1), to3(e, f)
    tt = einsum("ij,ij->i", T, T)
    beta = einsum("ij,ij->i", D, T) / tt
    return beta, beta * np.sqrt(tt), np.sqrt(einsum("ij,ij->i", D, D))


def _lean(tau, size):
    """``max |tau| / min |n|`` along the last axis, ``|n| = sqrt(|D|^2 - tau^2)``.

    Parameters
    ----------
    tau, size : ndarray (..., m)
        Tangential lengths and field lengths (:func:`_beta_of`) at m samples.

    Returns
    -------
    ndarray (...)
    """
    normal = np.sqrt(np.maximum(size * size - tau * tau, 0.0)).min(axis=-1)
    return np.abs(tau).max(axis=-1) / np.maximum(normal, 1e-300)


def _spread(tau, size):
    """``max |n| / min |n|`` along the last axis (``inf`` where ``n`` vanishes)."""
    normal = np.sqrt(np.maximum(size * size - tau * tau, 0.0))
    lo = normal.min(axis=-1)
    return np.where(lo > 0.0, normal.max(axis=-1) / np.where(lo > 0.0, lo, 1.0), np.inf)


def size_spread(H, F, m=RATE_SAMPLES):
    """``max |n| / min |n|`` of the field's part perpendicular to the boundary (float;
    :func:`tangential_lean`'s samples).  Adding ``b C^w'`` does not change ``n``."""
    t = np.linspace(0.0, 1.0, m)
    _, tau, size = _beta(H, hodograph(H), F, t)
    return float(_spread(tau, size))


def tangential_lean(H, F, m=RATE_SAMPLES):
    """``max |tau| / min |n|`` of the field ``F`` along the 4D edge ``H`` (float).

    ``tau = (D . T) / |T|`` is the 3D length of the field's part along the
    boundary tangent ``T``, ``n = D - tau T / |T|`` its part perpendicular to
    the boundary (DESIGN.md "Corners"); samples as :func:`tangential_rate`.
    """
    t = np.linspace(0.0, 1.0, m)
    _, tau, size = _beta(H, hodograph(H), F, t)
    return float(_lean(tau, size))


#: Parameters of the rate test, and of :func:`tangential_measures`.
_RATE_T = np.linspace(0.0, 1.0, RATE_SAMPLES)
_MEASURE_T = np.linspace(0.0, 1.0, MEASURE_SAMPLES)


def tangential_rate(H, F, m=RATE_SAMPLES):
    """``max |d tau / dt| / max |D|`` of the field ``F`` along the 4D edge ``H`` (float)."""
    t = _RATE_T if m == RATE_SAMPLES else np.linspace(0.0, 1.0, m)
    if isinstance(H, Spline):                       # H' from the same evaluator, no hodograph
        s = H.spline()
        _, tau, size = _beta_of(s(t), s(t, nu=1), F(t))
    else:
        _, tau, size = _beta(H, hodograph(H), F, t)
    return float(np.abs(np.diff(tau)).max() * (m - 1) / max(size.max(), 1e-300))


def tangential_rates(pairs):
    """:func:`tangential_rate` of several ``(H, F)`` at ``MEASURE_SAMPLES``, shape (k,).

    One evaluation per curve and one :func:`_beta_of` on all samples stacked (the
    same arithmetic per sample, so the same rates).
    """
    return tangential_measures(pairs)[0]


def tangential_measures(pairs, samples=None):
    """:func:`tangential_rate`, :func:`tangential_lean` and :func:`size_spread` of several
    ``(H, F)`` from one set of samples (see :func:`tangential_rates`), at
    ``MEASURE_SAMPLES`` parameters (the figures decide only whether a field is
    changed, :func:`cancel_tangential` and :func:`even_size`).

    Parameters
    ----------
    pairs : list of (Spline, Spline)
    samples : (e, e1, f), optional
        ``H``, ``H'`` and ``F`` at ``_MEASURE_T``, each (k, MEASURE_SAMPLES, 4), if
        already evaluated (:func:`prepare._side_samples`).

    Returns
    -------
    rates, leans, spreads : ndarray (k,) each
    """
    m = MEASURE_SAMPLES
    if samples is not None:
        return _measures_of(*samples)
    if not all(isinstance(c, Spline) and c.dim == 4 for pair in pairs for c in pair):
        return tuple(np.array([f(H, F, m) for H, F in pairs])
                     for f in (tangential_rate, tangential_lean, size_spread))
    return _measures_of(*_measure_samples(pairs))


def _measure_samples(pairs):
    """``H``, ``H'`` and ``F`` of every pair at ``_MEASURE_T``, (k, MEASURE_SAMPLES, 4) each:
    one scipy evaluation per space for the values and one for the edges' derivatives."""
    t, m = _MEASURE_T, MEASURE_SAMPLES
    k = len(pairs)
    e, e1, f = (np.empty((k, m, 4)) for _ in range(3))
    for edges, fields in _by_space(pairs):
        c0 = (edges or fields)[0][0]
        P = np.concatenate([c.points for c, _ in edges + fields], axis=1)
        v = evaluate_bs(c0.knots, P, c0.degree, t).reshape(m, -1, 4)
        for j, (_, i) in enumerate(edges):
            e[i] = v[:, j]
        for j, (_, i) in enumerate(fields):
            f[i] = v[:, len(edges) + j]
        if edges:
            v1 = evaluate_bs(c0.knots, P[:, :4 * len(edges)], c0.degree, t, 1).reshape(m, -1, 4)
            for j, (_, i) in enumerate(edges):
                e1[i] = v1[:, j]
    return e, e1, f


def _measures_of(e, e1, f):
    """:func:`tangential_measures` from the samples (k, m, 4) of ``H``, ``H'`` and ``F``."""
    k, m = e.shape[:2]
    _, tau, size = _beta_of(e.reshape(-1, 4), e1.reshape(-1, 4), f.reshape(-1, 4))
    tau, size = tau.reshape(k, m), size.reshape(k, m)
    rates = np.abs(np.diff(tau, axis=1)).max(axis=1) * (m - 1) / np.maximum(size.max(axis=1),
                                                                             1e-300)
    return rates, _lean(tau, size), _spread(tau, size)


def _by_space(pairs):
    """The edges and fields of :func:`tangential_rates` grouped by (degree, knots).

    Returns ``(edges, fields)`` per space, each a list of ``(curve, pair index)``.
    Scipy evaluates every column with the same basis values, so one evaluation
    of a space's poles side by side gives each curve its own values.
    """
    spaces = {}
    for i, (H, F) in enumerate(pairs):
        for c, role in ((H, 0), (F, 1)):
            key = (c.degree, c.knots.tobytes())
            spaces.setdefault(key, ([], []))[role].append((c, i))
    return list(spaces.values())


def cancel_tangential(H, F, rate=TANGENTIAL_RATE, measured=None, lean=TANGENTIAL_LEAN,
                      measured_lean=None):
    """``F + b H'`` with the tangential part of F cancelled where it changes fast or is large.

    Parameters
    ----------
    H : Curve
        4D non-rational edge ``C^w`` on [0, 1].
    F : Curve
        4D field ``(A, 0)`` (or any field in the tangent planes).
    rate : float
        Threshold of :func:`tangential_rate`; ``0`` always cancels.
    measured : float, optional
        :func:`tangential_rate` of ``(H, F)`` if already known (:func:`tangential_rates`).
    lean : float
        Threshold of :func:`tangential_lean`; ``None`` tests the rate only.
    measured_lean : float, optional
        :func:`tangential_lean` of ``(H, F)`` if already known.

    Returns
    -------
    Curve
        The new field (``F`` itself when its tangential part changes slowly).
    bool
        Whether it was changed.
    """
    fast = (tangential_rate(H, F) if measured is None else measured) > rate
    if not fast and (lean is None or (tangential_lean(H, F) if measured_lean is None
                                      else measured_lean) <= lean):
        return F, False
    dH = hodograph(H)
    q = max(1, F.degree - dH.degree)
    base = merged_space([F, H], degree=q)
    p, U = base.degree, base.knots
    br, idx = np.unique(U[p + 1:U.size - p - 1], return_counts=True)
    sp = Space(q, np.r_[np.zeros(q + 1), np.repeat(br, np.minimum(idx, q)), np.ones(q + 1)])
    beta, _, _ = _beta(H, dH, F, sp.greville)
    b = Curve(q, sp.knots, sp.solve(-beta[:, None]))
    return combine([(None, F), (None, product(b, dH))]), True


def _normal_sizes(H, F, t):
    """``|n|`` (m,) of the field's part perpendicular to the boundary at t (:func:`_beta_of`)."""
    _, tau, size = _beta(H, hodograph(H), F, t)
    return np.sqrt(np.maximum(size * size - tau * tau, 0.0))


def even_size(H, F, ratio=SIZE_RATIO, measured=None):
    """``s F`` with ``s > 0`` a cubic spline making the field's normal part nearly constant.

    Only the tangent planes ``span(C^w, C^w', F)`` matter for G1, so any positive
    scalar factor keeps them exactly.  A neighbour's field whose size varies
    many times along a side (a jet of a surface whose transversal speed changes,
    the revolved and toroidal faces of issue #8) gives inner curves that start
    with a tiny or a huge cross derivative at the side's midpoint, and the two
    patches there fold across the inner curve.  Where ``max |n| / min |n|``
    exceeds ``ratio`` the field is multiplied by the cubic spline on
    :data:`SIZE_KNOTS` interpolating ``sqrt(max |n| min |n|) / |n|`` at its
    Greville abscissae (exact symbolic product, Piegl & Tiller / Mørken; the
    degree rises by :data:`SIZE_DEGREE`).  The factor is used only when all its
    poles are positive (then ``s > 0`` by the convex hull property).

    Parameters
    ----------
    H : Curve
        4D non-rational edge ``C^w`` on [0, 1].
    F : Curve
        4D field in the tangent planes (after :func:`cancel_tangential`).
    ratio : float
    measured : float, optional
        :func:`size_spread` of ``(H, F)`` if already known (:func:`tangential_measures`;
        the same before and after :func:`cancel_tangential`).

    Returns
    -------
    Curve
        The new field (``F`` itself when its size varies less).
    bool
        Whether it was changed.
    """
    if measured is not None and not measured > ratio:
        return F, False
    n = _normal_sizes(H, F, _RATE_T)
    if not n.max() > ratio * n.min() or not n.min() > 0.0:
        return F, False
    q = SIZE_DEGREE
    sp = Space(q, np.r_[np.zeros(q + 1), SIZE_KNOTS, np.ones(q + 1)])
    target = np.sqrt(n.max() * n.min()) / _normal_sizes(H, F, sp.greville)
    poles = sp.solve(target[:, None])
    if not np.all(poles > 0.0):
        return F, False
    return combine([(None, product(Curve(q, sp.knots, poles), F))]), True

