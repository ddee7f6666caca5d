"""Rational Coons filling of an n-sided hole (Yang 2006 on Piegl & Tiller 1999).

``fill(hole, angular_tolerance=0.1)`` returns one rational bicubically blended
Coons patch per corner (Lin's homogeneous construction), exact on the
(rational) boundaries and epsilon-G1 along boundary and inner edges.
``fill_piegl`` is Piegl's non-rational method: the same construction on the
hole with every weight set to 1 (Yang §8, Fig. 13), which leaves a gap on
rational boundaries.

Patch k fills the region at corner k (between side k-1 and side k):
``S(u, 0)`` = first half of side k, ``S(0, v)`` = second half of side k-1
reversed, ``S(1, v)`` = inner curve k, ``S(u, 1)`` = inner curve k-1; its
normal ``S_u x S_v`` is the neighbours' outward normal.
"""
import time
from dataclasses import dataclass

import numpy as np

from ...errors import FillError
from ...nurbs import Curve
from ...nurbs.elevate import bezier_elevation_matrix
from ...nurbs.tolerances import SINGULAR_TWIST_SHARE, SINGULAR_TWIST_STRETCH
from .boundary import align_flat_corners, split_halves, weight_margins
from .center import centre
from .bcross import cross_fields, end_data
from .compat import average_twist, corner_steps, impose_batch, restrict_twists
from .cross import inner_cross
from .inner import inner_curves
from . import space
from .patch import coons_patch, coons_patches  # noqa: F401 (coons_patch)
from .prepare import flat_flags, prepare
from .spline4 import spline
from .splines import angle_deg, bezier, h4, plane_normals, to3
from .twist import balance_singular, limit_angle

#: Central point choices: Yang §4 (projected onto the midpoints' plane) or unprojected.
CENTRE_MODES = ("plane", "raised")
#: Samples per edge for the report's metrics.
REPORT_SAMPLES = 101
#: Samples per side for the nearest-point search of the report, and Newton steps after.
REF_SAMPLES = 401
#: Parameter step inside the edges at which the report's G1 is measured too (:func:`_metrics`).
INSIDE_STEP = 1e-7
NEWTON_STEPS = 4
#: Share of epsilon given to each of the two cross derivatives along an edge.
BUDGET_SHARE = 0.45
#: Share of epsilon a boundary cross derivative in its lean space may tilt the tangent
#: planes (:mod:`.bcross`); on top of BUDGET_SHARE it stays under epsilon / 2 on the
#: boundary (only one patch's field there), the inner edges do not use it.
APPROX_SHARE = 0.05


@dataclass
class CornerData:
    """The data of patch k after §7 (boundary, twist and weight compatibility).

    ``C0, D0, C1, D1`` run in u (edges v = 0, 1 and their v-derivatives),
    ``E0, F0, E1, F1`` in v (:func:`patch.coons_patch`), ``twists`` maps
    ``(i, j)`` to the 4D twist at that corner; ``info`` holds the diagnostics.
    """
    C0: object
    D0: object
    C1: object
    D1: object
    E0: object
    F0: object
    E1: object
    F1: object
    twists: dict
    info: dict

    def curves(self):
        """The eight curves in :func:`patch.coons_patch`'s order."""
        return (self.C0, self.D0, self.C1, self.D1, self.E0, self.F0, self.E1, self.F1)


def corner_twists(k, out, inn, ci, xa, xb, names=None, tolerance=None):
    """Patch k's edges, boundary-compatible cross derivatives (§7.1) and averaged,
    weight-restricted twists (§7.2 steps 1-2, eq. 15, 16), before they are imposed.

    Parameters
    ----------
    k : int
    out, inn : list of Half
    ci : list of Curve
        Inner curves.
    xa, xb : list of Curve
        Inner cross derivatives (:func:`cross.inner_cross`).
    names : list of str, optional
        Side names for messages.
    tolerance : float, optional
        Degrees allowed for the lean space of the boundary cross derivatives
        (:mod:`.bcross`); None: their exact space.

    Returns
    -------
    CornerData
    """
    return all_corner_twists(out, inn, ci, xa, xb, names, tolerance, [k])[0]


def all_corner_twists(out, inn, ci, xa, xb, names=None, tolerance=None, corners=None):
    """:func:`corner_twists` of several corners (all by default), the §7.1 fits batched.

    Returns
    -------
    list of CornerData
        In the order of ``corners``.
    """
    names = names or [str(i) for i in range(len(out))]
    ks = range(len(out)) if corners is None else corners
    d1 = lambda c, i: end_data(spline(c))[i, 1]                           # noqa: E731
    halves, starts, ends, where = [], [], [], []
    for k in ks:
        halves += [out[k], inn[k]]
        starts += [d1(inn[k].edge, 0), d1(out[k].edge, 0)]
        ends += [d1(ci[k], 0), d1(ci[k - 1], 0)]
        where += [f"corner between side {names[k - 1]} and side {names[k]}"] * 2
    cross = cross_fields(halves, starts, ends, where, tolerance)
    return [_corner(k, out, inn, ci, xa, xb, cross[2 * i], cross[2 * i + 1])
            for i, k in enumerate(ks)]


def _corner(k, out, inn, ci, xa, xb, left, right):
    """CornerData of patch k from its two boundary cross derivatives ``(D~, residual)``."""
    (dl, res_l), (dr, res_r) = left, right
    cip, cik = ci[k - 1], ci[k]
    C0, E0 = out[k].edge, inn[k].edge
    d1 = raised(xb[k - 1], _patch_degree(C0, dl, cip))
    f1 = raised(xa[k], _patch_degree(E0, dr, cik))
    gl, gr, g1, h1 = (end_data(spline(c))[:, 1] for c in (dl, dr, d1, f1))
    tw = {(0, 0): average_twist(gl[0], gr[0]),
          (1, 0): average_twist(gl[1], h1[0]),
          (0, 1): average_twist(g1[0], gr[1]),
          (1, 1): average_twist(g1[1], h1[1])}
    tw, restricted = restrict_twists(tw, C0, cip, E0, cik, corner_steps([C0, dl, cip, d1]),
                                     corner_steps([E0, dr, cik, f1]))
    info = {"corner_residual": max(res_l, res_r), "twists_restricted": restricted}
    return CornerData(C0, dl, cip, d1, E0, dr, cik, f1, tw, info)


def _patch_degree(*curves):
    """Degree of a patch direction: the largest of its curves', at least cubic
    (:func:`space.merged_space` of the direction, :func:`patch._direction`)."""
    return max([3] + [spline(c).degree for c in curves])


def raised(X, degree):
    """A Bézier field raised to ``degree`` (NURBS Book eq. 5.36), the same curve.

    The inner cross derivatives (:func:`cross.inner_cross`, cubic or quartic
    Béziers) are raised to their patch direction's degree P *before* the twists
    are imposed (§7.2 step 3): a knot inserted there is then a simple knot of
    the patch (one pole row), where a simple knot of the cubic needed
    multiplicity ``1 + P - 3`` in the patch's space (four rows at P = 6) to
    keep the cubic's continuity.  Not a Bézier, or already of that degree: X itself.

    Parameters
    ----------
    X : Spline
        Poles (p + 1, 4) on [0, 1] when a Bézier.
    degree : int

    Returns
    -------
    Spline
    """
    X = spline(X)
    p = X.degree
    if p >= degree or X.n_ctrl != p + 1:
        return X
    return bezier(_elevation(p, degree - p) @ X.points)


_ELEVATIONS = {}


def _elevation(p, t):
    """:func:`nurbs.elevate.bezier_elevation_matrix` ``(p + t + 1, p + 1)``, kept per (p, t)
    (shared, not to be modified)."""
    E = _ELEVATIONS.get((p, t))
    if E is None:
        E = _ELEVATIONS[p, t] = bezier_elevation_matrix(p, t)
    return E


def _singular_ends(cd):
    """``(jets, X(0), own X'(0))`` of the fields ``D0``, ``F0`` at patch corner (0, 0)."""
    out = []
    for edge, X in ((cd.C0, cd.D0), (cd.E0, cd.F0)):
        X = spline(X)
        out.append((spline(edge).evaluate([0.0], 2)[0], X.points[0], end_data(X)[0, 1]))
    return out


def singular_twists(corners, flat, budget, labels=None):
    """Twists at the flat (singular) hole corners, balanced where they must be; in place.

    At a flat corner k (:func:`flat_corners`) patch k's corner (0, 0) is a
    singular point and the twist alone sets the tangent planes next to it
    (:func:`twist.limit_terms`): knot insertion does not shrink their
    deviation.  Criterion (``SINGULAR_TWIST_SHARE`` of ``nurbs.tolerances``):
    where the averaged twist's limit deviation on either edge is within that
    share of the budget nothing changes (Yang §7.2 as everywhere); else the
    twist's normal part is balanced (:func:`twist.balance_singular`), and where
    even the balanced deviation ``theta*`` exceeds it the corner data are
    incompatible (the neighbours' normal curvatures along the edge differ):
    the twist is imposed on the first ``SINGULAR_TWIST_STRETCH`` of both halves
    only (:func:`impose_all`) and the corner is reported in ``info["twist_unmet"]``.

    Parameters
    ----------
    corners : list of CornerData
        All patches, patch k at hole corner k.
    flat : sequence of int
    budget : float
        Degrees per cross derivative.
    labels : list of str, optional
        Corner names for the report (default ``"corner k"``).

    Returns
    -------
    list of CornerData
    """
    limit = SINGULAR_TWIST_SHARE * budget
    for k in flat:
        cd = corners[k]
        ends = _singular_ends(cd)
        T = cd.twists[0, 0]
        if max(limit_angle(*e, T) for e in ends) <= limit:
            continue
        cd.twists[0, 0], theta = balance_singular(ends, T)
        if theta > limit:
            speed = np.linalg.norm(to3(ends[0][0][0], ends[0][0][1]))
            cd.info["twist_unmet"] = {
                "corner": labels[k] if labels else f"corner {k}", "limit_deg": theta,
                "stretch": SINGULAR_TWIST_STRETCH,
                "stretch_length": float(speed * SINGULAR_TWIST_STRETCH)}
    return corners


def corner_label(sides, k):
    """``"Edge12/Edge8"``: the last piece of side k-1 and the first of side k
    (``" / "`` between names that hold a slash themselves)."""
    a, b = (n.split(" (")[0] for n in (sides[k - 1].pieces[-1].name, sides[k].pieces[0].name))
    return f"{a}{' / ' if '/' in a + b else '/'}{b}"


def impose_all(corners, budget):
    """§7.2 step 3 on every patch at once (:func:`compat.impose_batch`); in place.

    Parameters
    ----------
    corners : list of CornerData
        From :func:`corner_twists`; their cross derivatives are replaced.
    budget : float
        Degrees allowed for each cross derivative's deviation.

    Returns
    -------
    list of CornerData
    """
    jobs, confined = [], {}
    for i, cd in enumerate(corners):
        tw = cd.twists
        jobs += [(cd.C0, cd.D0, tw[0, 0], tw[1, 0]), (cd.E0, cd.F0, tw[0, 0], tw[0, 1]),
                 (cd.C1, cd.D1, tw[0, 1], tw[1, 1]), (cd.E1, cd.F1, tw[1, 0], tw[1, 1])]
        if "twist_unmet" in cd.info:
            confined[4 * i] = confined[4 * i + 1] = cd.info["twist_unmet"]["stretch"]
    done = impose_batch(jobs, budget, confined=confined)
    for i, cd in enumerate(corners):
        (cd.D0, a), (cd.F0, b), (cd.D1, c), (cd.F1, e) = done[4 * i:4 * i + 4]
        knots = a["knots"] + b["knots"] + c["knots"] + e["knots"]
        cd.info.update(knots_inserted=len(knots),
                       smallest_inserted_span=float(min(knots)) if knots else None)
        if "twist_unmet" in cd.info:
            u = cd.info["twist_unmet"]
            u["deviation_deg"] = max(u["limit_deg"], a["angle"][0], b["angle"][0])
    return corners


def corner_data(k, out, inn, ci, xa, xb, budget, names=None, tolerance=None):
    """Patch k's data after all of §7: :func:`corner_twists` then :func:`impose_all`."""
    return impose_all([corner_twists(k, out, inn, ci, xa, xb, names, tolerance)], budget)[0]


def back_half(out, inn, ci, xa, xb, budget, names=None, tolerance=None, flat=(),
              labels=None):
    """§7 and §8 for every corner: the patches and their diagnostics.

    Parameters
    ----------
    out, inn, ci, xa, xb
        As for :func:`corner_twists`.
    budget : float
        Degrees per cross derivative for the twist compatibility (§7.2).
    names : list of str, optional
    tolerance : float, optional
        Degrees for the lean boundary cross derivatives (:mod:`.bcross`).
    flat : sequence of int
        Flat hole corners (:func:`flat_corners`), for :func:`singular_twists`.
    labels : list of str, optional
        Corner names (:func:`corner_label`).

    Returns
    -------
    surfaces : list of Surface
    info : list of dict
        Per patch: :class:`CornerData` info and ``lin_points``.
    """
    corners = all_corner_twists(out, inn, ci, xa, xb, names, tolerance)
    corners = impose_all(singular_twists(corners, flat, budget, labels), budget)
    surfs, info = [], []
    for cd, (S, lin) in zip(corners, coons_patches([(cd.curves(), cd.twists) for cd in corners])):
        surfs.append(S)
        info.append({**cd.info, **lin})
    return surfs, info


def _normals(surf, u, v):
    d = surf.derivatives(u, v, 1)
    n = np.cross(d[:, 1, 0], d[:, 0, 1])
    return d[:, 0, 0], n / np.linalg.norm(n, axis=1, keepdims=True)


class _Reference:
    """The given sides (pieces, exact NURBS) for the report's G0/G1: nearest points."""

    def __init__(self, pieces, m=REF_SAMPLES):
        self.curves = [Curve.from_homogeneous(p.Cw.degree, p.Cw.knots, p.Cw.points)
                       for p in pieces]
        self.fields = [p.Fw for p in pieces]
        self.t = np.linspace(0.0, 1.0, m)
        self.samples = np.stack([c(self.t) for c in self.curves])          # (k, m, 3)

    def nearest(self, pts):
        """Distances to the sides and the neighbours' unit normals there."""
        d = np.linalg.norm(self.samples[:, :, None] - pts[None, None], axis=3)   # (k, m, q)
        flat = d.reshape(-1, pts.shape[0]).argmin(axis=0)
        piece, idx = np.divmod(flat, self.t.size)
        dist, nrm = np.empty(pts.shape[0]), np.empty(pts.shape)
        for k in np.unique(piece):
            sel = piece == k
            c, t = self.curves[k], self.t[idx[sel]]
            for _ in range(NEWTON_STEPS):
                e = c.evaluate(t, 2)
                r = e[:, 0] - pts[sel]
                den = np.sum(e[:, 1] ** 2, 1) + np.sum(r * e[:, 2], 1)
                t = np.clip(t - np.sum(r * e[:, 1], 1) / den, 0.0, 1.0)
            dist[sel] = np.linalg.norm(c(t) - pts[sel], axis=1)
            nrm[sel] = plane_normals(h4(c), self.fields[k], t)
        return dist, nrm


def flat_corners(sides):
    """Indices k of corners where sides k-1 and k meet at ~180 degrees (singular points)."""
    return [int(k) for k in np.flatnonzero(flat_flags(sides))]


def _metrics(surfs, ref, flat, step=INSIDE_STEP):
    """Boundary G0 (distance to the given sides), boundary and inner-edge G1 (degrees),
    and G1 a step inside all edges (degrees; the report's ``engine_g1_inside_max_deg``).

    G1 is also measured a parameter ``step`` inside every edge (rows ``v = step``,
    columns ``u = step``, and ``1 - step`` on the inner edges), against the
    neighbour's normal at the nearest point: a strip where the patch's normal
    turns fast next to an edge (a micro-fold) is G1 on the edge itself but not a
    step inside, where a projection of the edge points onto the patch lands (the
    Part metric's projections are off the edge by 1e-9 .. 1e-7 in parameter).  The
    inside rows leave out the end samples (within 1/100 of a patch corner).
    """
    g0, g1, gi, gin = 0.0, 0.0, 0.0, 0.0
    n = len(surfs)
    full = np.linspace(0.0, 1.0, REPORT_SAMPLES)
    for k, S in enumerate(surfs):
        s = full[1:] if k in flat else full      # a flat corner is a singular point
        zero = np.zeros_like(s)
        for u, v in ((s, zero), (zero, s)):
            p, nrm = _normals(S, u, v)
            dist, m = ref.nearest(p)
            g0 = max(g0, float(dist.max()))
            g1 = max(g1, float(angle_deg(nrm, m).max()))
            if step > 0.0:       # not at the ends: the corners' own tangent planes
                p, nrm = _normals(S, np.maximum(u, step)[1:-1], np.maximum(v, step)[1:-1])
                gin = max(gin, float(angle_deg(nrm, ref.nearest(p)[1]).max()))
        one = np.ones_like(full)
        nxt = surfs[(k + 1) % n]
        for h in (0.0, step) if step > 0.0 else (0.0,):
            inner = full if h == 0.0 else full[1:-1]
            _, na = _normals(S, one[:inner.size] - h, inner)
            _, nb = _normals(nxt, inner, one[:inner.size] - h)
            a = float(angle_deg(na, nb).max())
            gi, gin = (max(gi, a), gin) if h == 0.0 else (gi, max(gin, a))
    return g0, g1, gi, gin


def _size(sides):
    """Bounding-box diagonal of the sides' poles (3D): the hole's length scale."""
    pts = np.concatenate([s.Cw.cpw[:, :3] / s.Cw.cpw[:, 3:4] for s in sides])
    return float(np.linalg.norm(np.ptp(pts, axis=0)))


def _min_span(surfs):
    """Smallest non-zero knot span of the patches (knots sorted: the positive steps are the
    steps between distinct knots)."""
    d = np.concatenate([kn[1:] - kn[:-1] for S in surfs for kn in (S.knots_u, S.knots_v)])
    return float(d[d > 0.0].min())


def _run(hole, angular_tolerance, rational, method, centre_mode="plane", measure=False,
         cancel_tangential=True):
    if centre_mode not in CENTRE_MODES:
        raise FillError(f"centre={centre_mode!r}: use one of {', '.join(CENTRE_MODES)}")
    if not angular_tolerance > 0.0:
        raise FillError(f"angular_tolerance = {angular_tolerance!r}: give a positive"
                        " angle in degrees (e.g. 0.1)")
    t0 = time.perf_counter()
    space.clear_caches()
    sides, flags = prepare(hole, rational=rational, cancel_tangential=cancel_tangential,
                           flags=True)
    out, inn = split_halves(sides)
    aligned = align_flat_corners(out, inn, _size(sides))
    cen = centre(sides, project=centre_mode == "plane")
    ci, alphas = inner_curves(cen, sides)
    xinfo = {}
    xa, xb = inner_cross(ci, out, inn, cen, info=xinfo)
    budget = BUDGET_SHARE * angular_tolerance
    names = [s.name for s in sides]
    flat = [int(k) for k in np.flatnonzero(flags)]          # flat_corners(sides), from prepare
    surfs, info = back_half(out, inn, ci, xa, xb, budget, names,
                            APPROX_SHARE * angular_tolerance, flat,
                            [corner_label(sides, k) for k in range(len(sides))])
    seconds = time.perf_counter() - t0
    report = {
        "method": method, "sides": len(sides), "side_names": [s.name for s in sides],
        "angular_tolerance": angular_tolerance,
        "min_weight": float(min(S.cpw[..., -1].min() for S in surfs)),
        "degrees": [(S.degree_u, S.degree_v) for S in surfs],
        "control_points": [tuple(S.cpw.shape[:2]) for S in surfs],
        "knots_inserted": [i["knots_inserted"] for i in info],
        "knots_inserted_total": int(sum(i["knots_inserted"] for i in info)),
        "smallest_knot_span": _min_span(surfs),
        "corner_residual_max": float(max(i["corner_residual"] for i in info)),
        "weight_margin_min": float(min(weight_margins(out).min(),
                                       weight_margins(inn).min())),
        "lin_points": [i["lin_points"] for i in info],
        "twists_restricted": [i["twists_restricted"] for i in info],
        "singular_corners": flat, "aligned_flat_corners": aligned,
        "twist_unmet": [i["twist_unmet"] for i in info if "twist_unmet" in i],
        "tangential_cancelled": [p.name for s in sides for p in s.pieces if p.straightened],
        "alphas": alphas.tolist(), "centre": cen.point.tolist(),
        "lambda_ratios": [float(x) for x in xinfo["ratios"]],
        "sv_weight_min": float(xinfo["sv_weight_min"]),
        "inner_end_residual_max": xinfo["end_residual_max"],
        "mobius_alphas": [s.alpha for s in sides],
        "seconds": seconds,
    }
    if measure:
        ref_sides = sides if rational else prepare(hole, rational=True)
        ref = _Reference([p for s in ref_sides for p in s.pieces])
        g0, g1, gi, gin = _metrics(surfs, ref, flat)
        report.update(engine_g0_max=g0, engine_g1_max_deg=max(g1, gi),
                      engine_g1_boundary_max_deg=g1, g1_inner_max_deg=gi,
                      engine_g1_inside_max_deg=gin)
    return surfs, report


def fill(hole, angular_tolerance=0.1, centre="plane", measure=False, cancel_tangential=True):
    """Fill a hole with epsilon-G1 rational Coons patches (Yang 2006).

    Parameters
    ----------
    hole : Hole
        3 to 12 sides (1 or 2 sides are split into 3 or 4).
    angular_tolerance : float
        epsilon in degrees: the largest angle between tangent planes along
        boundary and inner edges (away from corners where the neighbours'
        own normals disagree).
    centre : {"plane", "raised"}
        "plane" is Yang §4 (the centre projected onto the least-squares plane
        of the side midpoints); "raised" keeps the unprojected mean point,
        closer to a convex surface the hole was cut from.
    measure : bool
        Also measure the patches against the given sides (the ``engine_*``
        entries below; the API measures on the Part faces instead).
    cancel_tangential : bool
        Replace a side field whose tangential part changes fast by one
        perpendicular to the boundary, same tangent planes
        (:mod:`.tangential`; the report's ``tangential_cancelled`` names them).

    Returns
    -------
    surfaces : list of Surface
        One rational patch per corner, every weight > 0.
    report : dict
        ``min_weight``, ``degrees``, ``control_points``, ``knots_inserted``
        (per patch) and total, ``smallest_knot_span``, ``seconds`` and
        diagnostics; with ``measure``: ``engine_g0_max`` (distance of the
        patch edges from the given sides), ``engine_g1_boundary_max_deg``,
        ``g1_inner_max_deg`` (the inner-edge angle), ``engine_g1_max_deg``, and
        ``engine_g1_inside_max_deg`` (G1 a parameter step ``INSIDE_STEP`` inside
        every edge: a micro-fold there is invisible on the edge itself).
        ``twist_unmet``: one entry per flat hole corner whose data are
        incompatible (:func:`singular_twists`): ``corner`` (the two edges),
        ``deviation_deg`` (the tangent planes' deviation next to it, above
        epsilon), ``limit_deg``, ``stretch`` and ``stretch_length`` (how far
        from the corner the deviation reaches); empty for ordinary holes.
    """
    return _run(hole, float(angular_tolerance), True, "coons", centre, measure,
                bool(cancel_tangential))


def fill_piegl(hole, angular_tolerance=0.1, centre="plane", measure=False,
               cancel_tangential=True):
    """Piegl & Tiller's non-rational fill: ``fill`` on the hole with all weights 1.

    With ``measure`` the report's ``engine_g0_max`` and ``engine_g1_*`` are
    measured against the *given* (rational) hole, so they show the gap of
    Yang Fig. 13.
    """
    return _run(hole, float(angular_tolerance), False, "piegl", centre, measure,
                bool(cancel_tangential))
