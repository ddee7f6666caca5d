"""A priori knot density of a fitted side from its curve's derivatives (module jets).

The fit of :mod:`.jet_fit` starts from uniform knots plus the breaks; where the
side's curve (the pcurve, or the 3D curve it follows) wiggles, one knot interval
of that first grid misses the tolerance by up to 1000x and a second round of
samples and fits follows.  OCC's intersection curves (degree 6 to 8) do so in
their short spans: their speed |g'| oscillates there, and the jets inherit it
(D is linear, E quadratic in the transversal (-v', u')).  This module predicts
the first round's error per knot interval from the curve alone (its exact
derivative at PRIOR_NODES Chebyshev points per smooth piece between the breaks,
one curve evaluation per side, no jet sample) and cuts the intervals predicted
to fail into equal parts beforehand (:func:`prior_knots`).  On a piece of length
H, with f = g' in the side's parameter x (the arc-length map applied exactly),

    ratio(piece) = max(tail(f) / max|f|, tail(f f^T) / max|f|^2) / rtol,

tail(y) the size of the Chebyshev coefficients of degree > FIT_DEGREE of y's
interpolant on the piece (the error of its best degree-FIT_DEGREE approximation up
to a factor near 1), and a knot interval of length h in it gets
ratio(piece) (h / H)^(p+1).  Measured on the bench's B-spline hexagon and
ellipsoid: every interval that misses by more than 10x is predicted within 0.4x ..
2.5x (and those that miss less by neighbour pollution are not); on smooth data the
surface's own variation (not seen here) dominates by ~30x, left to the uniform
knots and the refinement rounds.  Closed edges keep the uniform first grid.

:func:`coarse_knots` goes the other way (fewer knots for a side that met the
tolerance by a wide margin; off by default, see COARSEN).
"""
import itertools

import numpy as np

from .jet_fit import FIRST_SPANS, FIT_DEGREE, REFINE_MAX_FACTOR, _distinct, _fit_knots

#: Cut the first grid's intervals predicted to miss (False: uniform knots and breaks only).
PRIOR_KNOTS = True
#: Factor on the predicted error / tolerance ratio before an interval is cut (the
#: constrained least-squares fit on the grid is worse than the best approximation).
PRIOR_SAFETY = 8.0
#: Convergence order assumed when cutting an interval (the error of the B-spline
#: hexagon's end spans falls like h^4 over the first cuts, not h^6).
PRIOR_RATE = 4.0
#: Chebyshev points per knot interval where the curve's derivative is taken.
PRIOR_NODES = 8
#: The nodes as fractions of an interval, (PRIOR_NODES,), and the rows of the inverse
#: Chebyshev-Vandermonde matrix that give the coefficients of degree > FIT_DEGREE.
_NODES = 0.5 * (1.0 - np.cos(np.pi * (np.arange(PRIOR_NODES) + 0.5) / PRIOR_NODES))
_TAIL_ROWS = np.linalg.inv(np.polynomial.chebyshev.chebvander(2 * _NODES - 1, PRIOR_NODES - 1)
                           )[FIT_DEGREE + 1:]


def _curve_spline(sampler):
    """The FastSpline of the side's curve (:attr:`_Sampler.base`) if it is a
    non-rational B-spline, else None."""
    base = sampler.base                 # a _PCurve or EdgeCurve; B-splines have fast, rational
    fast = getattr(base, "fast", None)
    return None if fast is None or base.rational else fast


def _cheb_tail(y):
    """Size of the Chebyshev coefficients of degree > FIT_DEGREE of the interpolants
    of y (c, PRIOR_NODES, d) at the nodes (:data:`_NODES`): sum_j |a_j| (c,)."""
    a = np.matmul(_TAIL_ROWS, y)                                     # (c, j, d)
    return np.sqrt((a * a).sum(axis=2)).sum(axis=1)


def _spans(sampler):
    """The side's smooth pieces: sorted distinct parameters [0, breaks..., 1] (a list)."""
    ends = [0.0] + sorted(x for x, _ in sampler.breaks()) + [1.0]
    return [e for k, e in enumerate(ends) if k == 0 or e != ends[k - 1]]


def _speeds(samplers):
    """The x-derivatives f = g' (m, 3) of the sides' curves at the nodes of their
    smooth pieces (:func:`_spans`): f stacked, padded to 3 columns, the samplers
    used, their pieces' ends (lists) and the pieces' lengths (pieces,)."""
    used, spans, fasts = [], [], []
    for i, sm in enumerate(samplers):
        fast = None if sm.closed else _curve_spline(sm)
        if fast is None or fast.k <= FIT_DEGREE:
            continue            # f is of degree < FIT_DEGREE in t (affine map: exact fit)
        used.append(i)
        spans.append(_spans(sm))
        fasts.append(fast)
    if not used:
        return None, used, spans, None
    lo = np.array([e for br in spans for e in br[:-1]])
    length = np.array([e for br in spans for e in br[1:]]) - lo
    x = (lo[:, None] + _NODES[None, :] * length[:, None]).ravel()
    f = np.zeros((x.size, 3))
    start = 0
    for i, br, fast in zip(used, spans, fasts):
        sm, stop = samplers[i], start + (len(br) - 1) * _NODES.size
        xs = x[start:stop]
        if sm.amap is None:                     # affine map: dt/dx is the span
            span = sm.t1 - sm.t0
            g1 = fast(sm.t0 + xs * span, 1)
            g1 *= span
        else:
            t, dt = sm.edge_param(xs)
            g1 = fast(t, 1)
            g1 *= dt[:, None]
        f[start:stop, :g1.shape[1]] = g1
        start = stop
    return f, used, spans, length


def predicted_ratios(samplers, knots, rtol, below=0.0):
    """Predicted error / tolerance of the first fits on ``knots``, per knot interval.

    The derivative f = g' of the side's curve g (x-derivative, the side's parameter
    map applied exactly) at PRIOR_NODES Chebyshev points per smooth piece (between
    the side's breaks), one curve evaluation per side (:func:`_speeds`); the sizes
    of the Chebyshev coefficients above FIT_DEGREE of f and of f f^T on the piece
    (the errors of their best degree-FIT_DEGREE fits, up to a factor near 1)
    relative to max |f| and max |f|^2 of the side, over ``rtol``, times
    (h / H)^(p+1) for a knot interval of length h in a piece of length H (the
    h^(p+1) error law); all sides in one array.

    Parameters
    ----------
    samplers : list of :class:`.jet_sample._Sampler` (set up)
    knots : list of (n_i + p + 1,) clamped fit knots on [0, 1] with the samplers'
        breaks among them, one per sampler
    rtol : float, the fit's relative tolerance
    below : float
        None for a side whose pieces' bound (intervals of at most 1.25 / FIRST_SPANS,
        the longest of :func:`.jet_fit._fit_knots`) is at most this.

    Returns
    -------
    list of (s_i,) float per distinct knot interval, or None where the side's curve
    is not a non-rational B-spline of degree > FIT_DEGREE (or below ``below``), or the
    edge is closed (the bench's sphere_round: its Coons fold went 2.5 -> 3.8 deg with
    the prior's knots, so it keeps the refined uniform fit).
    """
    out = [None] * len(samplers)
    f, used, spans, length = _speeds(samplers)
    if f is None:
        return out
    nn, counts = _NODES.size, [len(b) - 1 for b in spans]
    total = sum(counts)
    speed = np.sqrt((f * f).sum(axis=1)).reshape(total, nn).max(axis=1)
    first = np.array(list(itertools.accumulate(counts[:-1], initial=0)))
    fmax = np.maximum(np.maximum.reduceat(speed, first), 1e-300).repeat(counts)
    f = f.reshape(total, nn, 3)
    ff = (f[:, :, :, None] * f[:, :, None, :]).reshape(total, nn, 9)
    piece = np.maximum(_cheb_tail(f) / fmax, _cheb_tail(ff) / fmax ** 2) / rtol
    bound = piece * (np.minimum(length, 1.25 / FIRST_SPANS) / length) ** (FIT_DEGREE + 1)
    low = (np.maximum.reduceat(bound, first) <= below).tolist()
    memo = {}
    for i, a, n, br, skip in zip(used, first.tolist(), counts, spans, low):
        if skip:                        # no interval of the first grid reaches ``below``
            continue
        key = (id(knots[i]), tuple(br))
        if key not in memo:             # sides with the same knots and pieces: once
            cells = _distinct(knots[i])
            which = np.array(br).searchsorted(0.5 * (cells[:-1] + cells[1:])) - 1
            memo[key] = which, ((cells[1:] - cells[:-1]) / length[a:a + n][which]) \
                ** (FIT_DEGREE + 1)                                     # np.diff's numbers
        which, scale = memo[key]
        out[i] = piece[a:a + n][which] * scale
    return out


def prior_knots(samplers, knots, rtol):
    """``knots`` (list, one per sampler) with the intervals predicted to fail
    (:func:`predicted_ratios` times PRIOR_SAFETY above 1) cut into
    f = ceil((PRIOR_SAFETY r)^(1/PRIOR_RATE)) equal parts (at most REFINE_MAX_FACTOR;
    simple knots): a new list, holding the same array where no interval is cut."""
    out = list(knots)
    for i, pred in enumerate(predicted_ratios(samplers, knots, rtol, 1.0 / PRIOR_SAFETY)):
        if pred is None:
            continue
        need = PRIOR_SAFETY * pred
        cut = (need > 1.0).nonzero()[0]                   # np.flatnonzero's indices
        if cut.size == 0:
            continue
        parts = np.minimum(np.ceil(need[cut] ** (1.0 / PRIOR_RATE)), REFINE_MAX_FACTOR)
        br = _distinct(knots[i])
        new = [br[c] + (q / n) * (br[c + 1] - br[c]) for c, n in zip(cut, parts.astype(int))
               for q in range(1, n)]
        kn = np.concatenate((knots[i], new))
        kn.sort()
        out[i] = kn
    return out


#: Try fewer knots for a side whose first fit met the tolerance by a wide margin
#: (:func:`coarse_knots`, fitted to the same samples by the module jets) unless
#: ``engine_hole(..., coarsen=...)`` says otherwise.  Off: on the bench's spheres the
#: Coons patches get half the poles (sphere_8gon 968 -> 422, G1 <= 0.015 deg), but the
#: polar cap's figures get worse (sphere_5gon pole spread at 1e-4 2e-5 -> 3.4e-3, over
#: its 1e-3 bar; truth 5.8e-6 -> 2.6e-3; fold 0.74 -> 13 deg; cylinders_setback fold
#: 2.9 -> 7.9 deg), so it is for the Coons filling only.
COARSEN = False
#: Factor on the first fit's error / tolerance before the h^(p+1) law picks the spans.
COARSEN_SAFETY = 8.0
#: Fewest uniform spans of a coarse fit.
COARSEN_MIN_SPANS = 3


def coarse_knots(knots, breaks, ratio):
    """Coarser first knots for a side whose first fit (on ``knots``, the uniform
    FIRST_SPANS ones plus ``breaks``) has worst error / tolerance ``ratio``: m uniform
    spans plus the breaks (:func:`.jet_fit._fit_knots`), m = max(COARSEN_MIN_SPANS,
    ceil(FIRST_SPANS (COARSEN_SAFETY ratio)^(1/(p+1)))) from the h^(p+1) error law;
    None where m would not be at most half of FIRST_SPANS, or ``knots`` are not the
    uniform first ones (cut by :func:`prior_knots`)."""
    if not 0.0 <= ratio <= 0.5 ** (FIT_DEGREE + 1) / COARSEN_SAFETY:
        return None                             # (NaN fails too)
    m = max(COARSEN_MIN_SPANS,
            int(np.ceil(FIRST_SPANS * (COARSEN_SAFETY * ratio) ** (1.0 / (FIT_DEGREE + 1)))))
    if 2 * m > FIRST_SPANS or not np.array_equal(knots, _fit_knots(FIRST_SPANS, breaks)):
        return None
    return _fit_knots(m, breaks)
