"""Boundary jets of a hole from its neighbour faces (FreeCAD -> engine Hole).

For a hole edge ``e`` on neighbour face ``f`` with surface ``S(u, v)`` we
choose a *transversal parameterisation* ``X(t, s)`` of the neighbour near the
edge and return ``C = X(t, 0)``, ``D = X_s(t, 0)``, ``E = X_ss(t, 0)`` on
``t in [0, 1]`` running in the hole direction (see
:mod:`freecad_polarfill.hole` and :mod:`.holes`).  Two cases:

Exact (iso-line of the face's NURBS form ``B(u, v)``)
    If the pcurve is ``u = u0`` (or ``v = v0``), take ``X(t, s) =
    B(u0 + sigma s, v(t))`` with ``v(t)`` affine, so ``C = B(u0, v(t))``,
    ``D = sigma B_u(u0, v(t))``, ``E = B_uu(u0, v(t))``.  With the homogeneous
    iso-curves ``A = (a, w)``, ``A_u``, ``A_uu`` (rows of the net times the
    u-basis derivatives at ``u0``: NURBS Book eq. 4.9, linear in the net) the
    quotient rule gives the exact rational curves

        C = a / w,
        D = sigma (a_u w - a w_u) / w^2,
        E = (a_uu w^2 - 2 a_u w_u w - a w_uu w + 2 a w_u^2) / w^3,

    i.e. homogeneous curves of degree p, 2p, 3p whose numerators and weights
    are products of B-splines (Piegl & Tiller's symbolic product).  Each
    product lies in the spline space of that degree on the iso-curve's knots
    (an interior knot of multiplicity m gets multiplicity m + (q - p)); we
    obtain its coefficients by interpolation at the Greville abscissae of that
    space, which is exact (up to rounding) because the function is in the
    space.  Non-rational nets give C, D, E of degree p directly.
Fitted (any other edge)
    Along the pcurve ``(u(t), v(t))`` on the face's own surface take the
    straight transversal ``d(t) = (-v'(t), u'(t))`` in the parameter plane,
    ``X(t, s) = S(u + s d_u, v + s d_v)``, hence by the chain rule
    ``D = sigma (S_u d_u + S_v d_v)`` and
    ``E = S_uu d_u^2 + 2 S_uv d_u d_v + S_vv d_v^2``.  Where the pcurve
    crosses a knot line of a B-spline face on which S is only C^1 (OCC's
    rational sphere and ellipsoid at the equator: two 90-degree arcs) this E
    jumps; the jump is tangential where the surface is curvature continuous,
    so such a side takes the *geodesic* transversal instead, whose E is the
    normal part ``(E . n) n = II(D, D) n`` (the tangential part of E is free
    for G2).  Samples (closed forms for analytic faces, scipy's de Boor on the
    net for B-spline faces, exact offset partials from the basis surface for
    offset faces (jet_offset.py: OCC 0.20's ``getDN`` is wrong in u there),
    Part's ``getDN`` otherwise; one vectorised call
    per face and round for all its sides) are fitted by least squares
    (degree 5, uniform knots plus knots where the pcurve or the face's knot
    lines make the data less smooth, the knot intervals where the side's curve
    predicts a miss cut beforehand, :mod:`.jet_prior`; both ends interpolated; a G1
    side's C on the same knots one order smoother at those breaks, :func:`_c_mults`), cutting the
    knot intervals where the fit misses into equal parts (from an h^3 error
    law), the new sample grid nested in the old one so that only the new
    samples are evaluated, until the max error on the midpoints between the fitting
    samples (those next to each knot and the two central ones of an interval,
    :data:`.jet_fit.CHECK_SUBSTEPS`; the other two are not sampled) is below
    ``fit_rtol`` times the data's scale (C: its bounding-box
    diagonal, D: max |D|, E: max |E| + max |D|^2 / size); the measured error
    is stored in ``Side.fit_error``.  Where the pcurve's image misses the
    edge's 3D curve by more than EDGE_FOLLOW_RTOL x the hole size (or the
    pcurve has C^0 knots), (u(t), v(t)) are instead the foot points of the 3D
    curve on S (:mod:`.jet_project`) and (u', v') follows from its derivative
    (:mod:`.jet_edge`): C then lies on the surface and on the edge.  Closed
    edges are sampled in the pcurve's arc length (:mod:`.jet_arclength`).

``sigma = +-1`` makes D point into the hole: ``D . (n x C') > 0`` with ``n`` the
face's outward normal, so ``C' x D`` is along ``+n``."""
import functools

import numpy as np

from ..errors import HoleError, PolarFillError
from ..hole import Hole, Side
from ..nurbs.tolerances import FIT_RTOL
from .analytic import trusted_curve
from .holes import order_hole, pcurve
from .jet_eval import _NetEvaluator, _surface_evaluator, nurbs_surface  # noqa: F401
from .jet_exact import _try_exact, banded_solve, exact_jets  # noqa: F401
from .jet_fit import (FIRST_SPANS, FIT_DEGREE, MAX_SPANS, _Batch, _batch_tolerances,  # noqa: F401
                      _design_rows, _distinct, _fit_curve, _fit_knots, _grid, _refine_knots,
                      _refine_nested, _row_masks)
from . import jet_fit, jet_prior
from .jet_sample import _PCurve, _Sampler, _sample_sides, sample_jets, setup_samplers  # noqa: F401

#: Fit a G1 side's boundary C on knots of its own, one order smoother than D's at the
#: side's breaks (:func:`_c_mults`); False: C on D's knots.
C_OWN_KNOTS = True


def _fit_sides(samplers, names, fit_rtol, coarsen=None):
    """Least-squares jets of several sides in lockstep rounds, one :class:`_Batch` per round.

    Each side starts from FIRST_SPANS uniform spans plus its breaks, cut where its
    curve predicts a miss (:func:`.jet_prior.prior_knots`), and is
    refined until the max check errors of C, D, E are below the tolerances
    (:func:`_batch_tolerances` of its first samples): by cutting its failing
    knot intervals (:func:`_refine_nested`, NESTED_REFINE: the grid is nested,
    only the new samples are evaluated), else by re-placing its knots
    (:func:`_refine_knots`, new samples everywhere).  ``coarsen`` (None:
    jet_prior.COARSEN): refit the sides that met the tolerance in the first round
    by a wide margin on fewer knots (:func:`_coarsen`).

    A G1 side's boundary C is fitted on knots of its own where it is smoother than D
    (:func:`_c_mults`), so that the Coons fill need not lower its multiplicities again.

    Returns
    -------
    list of (knots, coefficients (n, 9), errors (3,)), or (knots, coefficients (n, 9),
    errors (3,), C's knots, C's coefficients (n_c, 3)) where C has its own knots (then the
    coefficients' C columns are zeros)
    """
    if not samplers:
        return []
    knots, xs = _first_grids(samplers, fit_rtol)
    ys, tols = _first_samples(samplers, xs, fit_rtol)
    out = [None] * len(samplers)
    todo, first = list(range(len(samplers))), None
    coarsen = jet_prior.COARSEN if coarsen is None else coarsen
    columns = _fit_columns(samplers)
    c_mults = [_c_mults(sm) for sm in samplers]
    while todo:
        c_knots = [_c_knots(knots[i], c_mults[i]) for i in todo]
        try:
            coefs, c_coefs, errs, worst = jet_fit.fit_round(
                [knots[i] for i in todo], c_knots, [xs[i] for i in todo],
                [ys[i] for i in todo], columns)
        except np.linalg.LinAlgError:
            raise HoleError(f"the jets of {', '.join(names[i] for i in todo)} could not be"
                            " fitted (singular least-squares system after refining the"
                            " knots); raise fit_rtol or use continuity=1") from None
        met = (worst <= tols[todo]).all(axis=1).tolist()
        later = []
        for k, (i, coef, errs_i, err, ok) in enumerate(zip(todo, coefs, errs, worst, met)):
            if ok:
                out[i] = _result(knots[i], coef, err, c_knots, c_coefs, k)
                continue
            _refine_side(i, knots, xs, ys, (errs_i / tols[i]).max(axis=1), samplers[i])
            if _distinct(knots[i]).size - 1 > MAX_SPANS:
                raise HoleError(f"the jets of {names[i]} could not be fitted to the tolerance"
                                f" (errors {err.tolist()} > {tols[i].tolist()}); raise fit_rtol"
                                " or use continuity=1 if the neighbour's curvature jumps")
            later.append(i)
        if coarsen and first is None:
            first = [(i, knots[i], float((worst[k] / tols[i]).max()))
                     for k, (i, ok) in enumerate(zip(todo, met)) if ok]
        _sample_fresh(later, samplers, xs, ys)
        todo = later
    if coarsen:
        _coarsen(first, samplers, xs, ys, tols, out, columns, c_mults)
    return out


def _c_mults(sm):
    """The multiplicities [(x, m)] of a G1 side's boundary C at its breaks, where C is one
    order smoother than D (:meth:`.jet_sample._Sampler.breaks`: a break (x, k) is D's C^k
    there, and C is C^(k + 1) at a knot of the side's own curve and at a knot line of a
    face it crosses along the pcurve), or None: C on D's knots (a G2 side: E's breaks;
    C_OWN_KNOTS off; the arc-length map, whose breaks are measured on C and D together).

    A side that follows its 3D curve (foot points on S: C is the projection of that
    curve, as smooth as it wherever the surface is geometrically smooth) keeps a simple
    knot where it crosses a knot line (multiplicity 1; the check samples next to it still
    measure C's error there).  Fitting C in its own space is what the Coons fill's
    :func:`~freecad_polarfill.methods.coons.prepare.smooth_all` otherwise refits it to."""
    if sm.continuity >= 2 or not C_OWN_KNOTS or getattr(sm, "amap", None) is not None:
        return None
    breaks = sm.breaks()
    if not breaks:
        return None
    own = None
    if sm.edge3d is not None:                 # the x of every knot of the 3D curve: its breaks'
        own = set(((sm.edge3d.knots - sm.t0) / (sm.t1 - sm.t0)).tolist())
    out = [(x, FIT_DEGREE - max(k + 1, 0) if own is None or x in own else 1)
           for x, k in breaks]
    return out if any(m < FIT_DEGREE - max(k, 0) for (_, m), (_, k) in zip(out, breaks)) \
        else None


def _c_final(sm, fitted):
    """:attr:`.hole.Side.c_knots_final` of a fitted side: its C came on knots of its own
    (:func:`_c_mults`; a 5-item :func:`_fit_sides` result) and the side follows its 3D
    curve, so C's multiple knots are that curve's knots at the continuity they give
    (C, the foot points of the curve on the face, is as smooth as the curve there) and
    its other knots simple: the Coons preparation's jump test
    (:func:`~freecad_polarfill.methods.coons.prepare.smooth_all`) lowered none of them on
    the bench holes.  Sides that do not follow keep the test: there C's knots come from
    the face's knot lines and the pcurve, and the loose test lowers some (bumpy_hole)."""
    return len(fitted) == 5 and sm.edge3d is not None


def _c_knots(knots, mults):
    """C's knots for a side's ``knots`` (:func:`_c_mults`' ``mults``), or None where they are
    ``knots`` (:func:`.jet_fit.lowered`)."""
    if not mults:
        return None
    got = jet_fit.lowered(knots, mults)
    return None if got is knots else got


def _result(knots, coef, err, c_knots, c_coefs, k):
    """Side k's :func:`_fit_sides` result from :func:`.jet_fit.fit_round`'s: (knots, coef
    (n, 9), err) where the round fitted C on the sides' knots (``c_coefs`` None), else
    (knots, D's coef (n, 3), err, C's knots, C's coef (n_c, 3)) (C's knots ``knots`` where
    C has none of its own, ``c_knots[k]`` None)."""
    if c_coefs is None:
        return knots, coef, err
    return knots, coef, err, (knots if c_knots[k] is None else c_knots[k]), c_coefs[k]


def _fit_columns(samplers):
    """Columns of the samples the fits need: 9 (C, D, E), or 6 where no side is G2 (their
    E samples are zeros: :func:`.jet_sample._combine`; :meth:`_Batch.fit`)."""
    return 9 if any(sm.continuity >= 2 for sm in samplers) else 6


def _coarsen(first, samplers, xs, ys, tols, out, columns, c_mults=None):
    """Fewer knots for the sides that met the tolerance in the first round by a wide
    margin: :func:`.jet_prior.coarse_knots` (uniform, fewer spans, the same breaks),
    fitted in one batch to the same samples (the grid's odd samples still check the
    fit); a side keeps the coarse fit where it meets the tolerance too (in place in
    ``out``).  ``first``: (side, its first knots, worst error / tolerance); ``columns``:
    :func:`_fit_columns` of the samplers."""
    cand = []
    for i, kn, ratio in first:
        coarse = jet_prior.coarse_knots(kn, samplers[i].breaks(), ratio)
        if coarse is not None:
            cand.append((i, coarse))
    if not cand:
        return
    c_knots = [_c_knots(kn, None if c_mults is None else c_mults[i]) for i, kn in cand]
    try:
        coefs, c_coefs, _, worst = jet_fit.fit_round(
            [kn for _, kn in cand], c_knots, [xs[i] for i, _ in cand],
            [ys[i] for i, _ in cand], columns)
    except np.linalg.LinAlgError:          # pragma: no cover - more samples than knots
        return
    for k, ((i, kn), coef, err) in enumerate(zip(cand, coefs, worst)):
        if (err <= tols[i]).all():
            out[i] = _result(kn, coef, err, c_knots, c_coefs, k)


def _first_grids(samplers, fit_rtol=FIT_RTOL):
    """First knots (:func:`_fit_knots`, then :func:`.jet_prior.prior_knots` where the
    side's curve predicts a miss) and grids (:func:`_grid`) of the samplers, two
    lists; sides with the same knots share the arrays (not modified in place: a
    refined side gets new ones, :func:`_fitted_curves` copies the knots)."""
    memo, knots = {}, []
    for sm in samplers:
        breaks = sm.breaks()
        key = tuple(breaks)
        if key not in memo:
            memo[key] = _fit_knots(FIRST_SPANS, breaks)
        knots.append(memo[key])
    if jet_prior.PRIOR_KNOTS:
        knots = jet_prior.prior_knots(samplers, knots, fit_rtol)
    grids = {}
    for kn in knots:
        if id(kn) not in grids:
            grids[id(kn)] = _grid(kn)
    return knots, [grids[id(kn)] for kn in knots]


def _first_samples(samplers, xs, fit_rtol):
    """The samples (m_i, 9) of the first grids at their sampled rows
    (:func:`.jet_fit.sampled_rows`: the fitting and check rows, one :func:`_sample_sides`
    call; the other rows hold copies of their neighbours, never read by the fit) and
    the tolerances (:func:`_batch_tolerances`) of those samples."""
    masks = {}
    for x in xs:
        if id(x) not in masks:
            masks[id(x)] = x.compress(jet_fit.sampled_rows(x.size))
    got = _sample_sides(samplers, [masks[id(x)] for x in xs])
    tols = _batch_tolerances(got, fit_rtol)
    return [y.take(_spread_index(x.size), axis=0) for x, y in zip(xs, got)], tols


def _spread(y, rows):
    """Samples ``y`` of the rows ``rows`` (bool (m,), ``y`` (rows.sum(), 9)) on all m rows:
    each row not sampled holds its predecessor's sample (the first row is sampled)."""
    idx = np.cumsum(rows) - 1
    return y.take(idx, axis=0)


@functools.lru_cache(maxsize=256)
def _spread_index(size):
    """:func:`_spread`'s row indices for the sampled rows of a first grid of ``size``
    samples (:func:`.jet_fit.sampled_rows`), read-only, cached."""
    idx = np.cumsum(jet_fit.sampled_rows(size)) - 1
    idx.flags.writeable = False
    return idx


def _refine_side(i, knots, xs, ys, ratio, sampler):
    """Side i's next knots and grid (in place in the lists ``knots``, ``xs``); ``ys[i]``
    becomes (samples of the old grid, the new rows holding them, the new rows to sample):
    the old samples where the grid is nested (:func:`_refine_nested`; an old row that was
    not sampled, :func:`.jet_fit.sampled_rows`, is sampled if it is now needed), else
    nothing (:func:`_refine_knots`, all fresh)."""
    need_old = jet_fit.sampled_rows(xs[i].size)
    if jet_fit.NESTED_REFINE:
        knots[i], xs[i], fresh = _refine_nested(knots[i], xs[i], ratio)
        have = np.zeros(fresh.size, dtype=bool)
        have[~fresh] = need_old                      # the old rows, in order, at q = 0
        ys[i] = (ys[i], have, jet_fit.sampled_rows(fresh.size))
        return
    checks = _row_masks((xs[i].size,))[2]
    knots[i] = _refine_knots(knots[i], xs[i][checks], ratio, sampler.breaks())
    xs[i] = _grid(knots[i])
    ys[i] = (np.empty((0, 9)), np.zeros(xs[i].size, dtype=bool), jet_fit.sampled_rows(xs[i].size))


def _sample_fresh(todo, samplers, xs, ys):
    """Evaluate the new samples of the sides ``todo`` (the rows to sample that hold no old
    sample, :func:`_refine_side`; one :func:`_sample_sides` call) and merge them with the
    kept ones, in place in ``ys`` (rows not sampled: their predecessor's, :func:`_spread`)."""
    if not todo:
        return
    got = _sample_sides([samplers[i] for i in todo],
                        [xs[i][ys[i][2] & ~ys[i][1]] for i in todo])
    for i, y_new in zip(todo, got):
        old, have, need = ys[i]
        y = np.empty((have.size, 9))
        if old.shape[0]:
            y[have] = old.compress(jet_fit.sampled_rows(old.shape[0]), axis=0)
        fresh = need & ~have
        y[fresh] = y_new
        keep = have | fresh
        ys[i] = _spread(y.compress(keep, axis=0), keep)


def _face_sigma(pair):
    """+1.0 if the sampled D of a fitted side points into the hole, else -1.0: no evaluation.

    The sampled D is S_u d_u + S_v d_v with (d_u, d_v) = (-v', u'), so
    C' x D = (S_u x S_v)(u'^2 + v'^2); with the face's outward normal
    n = o (S_u x S_v) / |S_u x S_v| (o = -1 on a reversed face: ``Face.normalAt``),
    D . (n x C') = n . (C' x D) = o |S_u x S_v| (u'^2 + v'^2): its sign is o, times -1 on a
    flipped pair (its normal reversed to make the loop consistent).  The answer of the
    sampled test (S_u x S_v against ``normalAt`` at a regular point of the side) on every
    fitted side of the bench and test holes, reversed or flipped too
    (tests/freecad/test_jets_exact_sigma.py)."""
    return 1.0 if (pair.face.Orientation == "Reversed") == pair.flipped else -1.0


def _fitted_curves(pair, fitted, continuity):
    """C, D (into the hole: :func:`_face_sigma`), E Curves from one :func:`_fit_sides`
    result."""
    if len(fitted) == 5:
        return _own_c_curves(pair, fitted)
    knots, coef = fitted[0], fitted[1]
    sigma = _face_sigma(pair)
    n = coef.shape[0]
    cpw = np.empty((3, n, 4))                    # C, D, E homogeneous (weights 1), contiguous
    cpw[:, :, :3] = coef.reshape(n, 3, 3).transpose(1, 0, 2)
    cpw[:, :, 3] = 1.0
    if sigma != 1.0:
        cpw[1, :, :3] = sigma * coef[:, 3:6]
    knots = knots.copy()                         # own knots (the first ones may be shared)
    c, d, e = (trusted_curve(FIT_DEGREE, knots, cpw[i], False) for i in range(3))
    return c, d, (e if continuity >= 2 else None)


def _own_c_curves(pair, fitted):
    """C, D (into the hole: :func:`_face_sigma`) and None (a G1 side) from a
    :func:`_fit_sides` result whose C has knots of its own (:func:`_c_mults`)."""
    knots, d_coef, _, c_knots, c_coef = fitted
    knots = knots.copy()                         # own knots (the first ones may be shared)
    c_knots = knots if c_knots is fitted[0] else c_knots      # a new array (lowered's)
    out = []
    for kn, coef, sign in ((c_knots, c_coef, 1.0), (knots, d_coef, _face_sigma(pair))):
        cpw = np.ones((coef.shape[0], 4))
        cpw[:, :3] = coef if sign == 1.0 else sign * coef
        out.append(trusted_curve(FIT_DEGREE, kn, cpw, False))
    return out[0], out[1], None


def fit_jets(pair, continuity=2, fit_rtol=FIT_RTOL, cache=None, pcd=None):
    """Least-squares jets of a side, refined until the fit tolerance is met.

    ``cache`` and ``pcd``: see :class:`_Sampler` (optional).

    Returns
    -------
    C, D, E : Curve on [0, 1] (E None if continuity < 2)
    errors : ndarray, shape (3,)
        Max errors of C, D, E on the check samples (model units).
    """
    cache = {} if cache is None else cache
    sampler = _Sampler(pair, continuity, cache, pcd)
    fitted = _fit_sides([sampler], [pair.name], fit_rtol)[0]
    return (*_fitted_curves(pair, fitted, continuity), fitted[2])


# -- the hole -----------------------------------------------------------------------
def side_jets(pair, continuity=2, fit_rtol=FIT_RTOL, cache=None):
    """The engine Side of one oriented HolePair (exact where possible)."""
    cache = {} if cache is None else cache
    pcd = pcurve(pair.edge, pair.face, pair.name)
    got = _try_exact(pair, continuity, cache, pcd)
    if got is not None:
        return Side(*got, name=pair.name, exact=True, fit_error=np.zeros(3))
    c, d, e, err = fit_jets(pair, continuity, fit_rtol, cache, pcd)
    return Side(c, d, e, name=pair.name, exact=False, fit_error=err)


def engine_hole(pairs, continuity=2, fit_rtol=FIT_RTOL, coarsen=None):
    """Engine :class:`~freecad_polarfill.hole.Hole` from (Part.Edge, Part.Face) pairs.

    Parameters
    ----------
    pairs : sequence of (Part.Edge, Part.Face)
        In any order and orientation (ordered by :func:`.holes.order_hole`).
    continuity : 1 or 2
        2 also extracts the second derivatives E.
    fit_rtol : float
        Tolerance of fitted jets relative to the data's scale.
    coarsen : bool or None
        Fit the sides that meet the tolerance by a wide margin again on fewer knots
        (:func:`_coarsen`; fewer poles downstream: good for the Coons filling, not
        for the polar cap, see :data:`.jet_prior.COARSEN`); None: that default.
    """
    if continuity not in (1, 2):
        raise PolarFillError(f"continuity must be 1 or 2, got {continuity!r}")
    if not fit_rtol > 0:
        raise PolarFillError(f"fit_rtol must be positive, got {fit_rtol!r}")
    cache, ordered = {}, order_hole(pairs)
    sides, pending = [None] * len(ordered), []
    for i, pair in enumerate(ordered):
        pcd = pair.pcurve()
        got = _try_exact(pair, continuity, cache, pcd)
        if got is not None:
            sides[i] = Side(*got, name=pair.name, exact=True, fit_error=np.zeros(3))
        else:
            pending.append((i, pair, _Sampler(pair, continuity, cache, pcd, setup=False)))
    setup_samplers([sm for _, _, sm in pending])     # the sides' setup batched per face
    fits = _fit_sides([sm for _, _, sm in pending], [p.name for _, p, _ in pending], fit_rtol,
                      coarsen)
    for (i, pair, sm), fitted in zip(pending, fits):
        curves = _fitted_curves(pair, fitted, continuity)
        sides[i] = Side(*curves, name=pair.name, exact=False, fit_error=fitted[2],
                        c_knots_final=_c_final(sm, fitted))
    return Hole(sides)


def corner_report(hole):
    """Corner figures: normals' angles (degrees) and gaps, one per corner."""
    corners = hole.corners() if hole.n > 1 else []
    angles = [c.angle_deg for c in corners]
    return {
        "corner_angles_deg": angles,
        "corner_angle_max_deg": max(angles, default=0.0),
        "corner_gaps": [c.gap for c in corners],
        "jets_exact": [s.exact for s in hole.sides],
        "jets_fit_error": max((float(np.max(s.fit_error)) for s in hole.sides), default=0.0),
    }
