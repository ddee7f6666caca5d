"""Exact conversion between OCC B-splines (``Part``) and kernel NURBS.

``Part.BSplineCurve`` / ``Part.BSplineSurface`` store distinct knots with
multiplicities and Cartesian poles with separate weights; the kernel stores
flat knots and homogeneous poles ``(w x, w)`` (see
:mod:`freecad_polarfill.nurbs.curve`).

Periodic storage (checked by evaluation in ``tests/freecad/test_convert.py``)
---------------------------------------------------------------------------
OCC's periodic B-spline of degree ``p`` has knots ``k_0 < .. < k_K`` with
multiplicities ``m_0 .. m_K`` (``m_0 == m_K``), period ``T = k_K - k_0`` and
``n = m_0 + .. + m_{K-1}`` poles ``P_0 .. P_{n-1}``.  Let
``s_0, s_1, ..`` be ``k_0`` repeated ``m_0`` times, ``k_1`` repeated ``m_1``
times, ... extended periodically by ``s_{j + n} = s_j + T``.  Then the kernel
curve with poles ``Q_j = P_j`` and unwrapped flat knots

    t_i = s_{i - p + m_0 - 1},   i = 0 .. n + 2p,

is the same curve: ``t_p`` is the *last* copy of ``k_0`` (so the first span
``[t_p, t_{p+1}]`` is not empty) and the domain is ``[t_p, t_{p+n}] =
[k_0, k_K]``.  A kernel periodic curve whose ``t_p`` is not the last copy of
its value (``t_p == t_{p+r}``, ``r > 0``) is converted with its poles rolled by
``r``; converting back gives the canonical form above.  Knots in the domain
(``t_{p-m_0+1} .. t_{p+n}``) are OCC's own values, bit for bit; the ``p - m_0
+ 1`` knots on each side outside the domain are computed as ``s_j -/+ T``.

Exactness: knots, multiplicities, degree, periodicity and weights convert
bit for bit both ways, and so do the poles of non-rational splines.  Rational
poles go through ``(w x) / w``, which is exact to 1 ulp only (IEEE
multiplication then division does not always return ``x``).

This module imports FreeCAD; the engine never imports it.
"""
import numpy as np

import FreeCAD
import Part

from ..errors import KernelError
from ..nurbs import Curve, Surface


# -- knot vectors ------------------------------------------------------------
def _flat_open(knots, mults):
    """Flat knots of an open OCC spline: ``knots`` repeated by ``mults``."""
    return np.repeat(np.asarray(knots, dtype=float), np.asarray(mults, dtype=int))


def _flat_periodic(knots, mults, degree):
    """Unwrapped kernel knots, shape (n + 2p + 1,), of an OCC periodic spline.

    See the module docstring: ``t_i = s_{i - p + m_0 - 1}``.
    """
    knots = np.asarray(knots, dtype=float)
    mults = np.asarray(mults, dtype=int)
    n = int(mults[:-1].sum())
    full = np.repeat(knots, mults)            # s_0 .. s_{n + m_K - 1}, exact values
    period = knots[-1] - knots[0]
    j = np.arange(n + 2 * degree + 1) - degree + mults[0] - 1
    out = full[j % n] + period * (j // n)
    inside = (j >= 0) & (j < full.size)
    out[inside] = full[j[inside]]
    return out


def _distinct(flat):
    """Distinct values and multiplicities of a sorted flat knot vector (exact)."""
    flat = np.asarray(flat, dtype=float)
    start = np.concatenate([[True], np.diff(flat) > 0])
    idx = np.flatnonzero(start)
    counts = np.diff(np.concatenate([idx, [flat.size]]))
    return flat[idx], counts


def _occ_knots(flat, degree, periodic, n_ctrl, what):
    """OCC (knots, mults, roll) of kernel flat knots.

    Returns
    -------
    knots : list of float
    mults : list of int
    roll : int
        Periodic only: OCC pole ``j`` is kernel pole ``(j + roll) % n_ctrl``.
    """
    p = degree
    if not periodic:
        knots, mults = _distinct(flat)
        if mults[0] > p + 1 or mults[-1] > p + 1:
            raise KernelError(f"{what}: an end knot has multiplicity > degree + 1 = {p + 1};"
                              " remove the superfluous end knots before converting")
        return knots.tolist(), mults.tolist(), 0
    a = flat[p]
    roll = int(np.count_nonzero(flat[p + 1:p + n_ctrl + 1] == a))
    q = p + roll
    seg = flat[q + 1:q + n_ctrl + 1]          # one period after t_q: (a, b]
    knots, mults = _distinct(seg)
    return [float(a)] + knots.tolist(), [int(mults[-1])] + mults.tolist(), roll


# -- points ------------------------------------------------------------------
def _vec_array(vectors):
    """ndarray of shape (..., 3) from (nested lists of) FreeCAD.Vector."""
    if isinstance(vectors, FreeCAD.Vector):
        return np.array([vectors.x, vectors.y, vectors.z])
    return np.array([_vec_array(v) for v in vectors])


def _xyz(points, what):
    """Cartesian poles padded to d = 3; KernelError unless d is 2 or 3."""
    d = points.shape[-1]
    if d == 3:
        return points
    if d == 2:
        return np.concatenate([points, np.zeros(points.shape[:-1] + (1,))], axis=-1)
    raise KernelError(f"{what} has points of dimension {d}; FreeCAD needs 2 or 3"
                      " (project or drop coordinates first)")


def _homogeneous(points, weights):
    return np.concatenate([points * weights[..., None], weights[..., None]], axis=-1)


def _part_poles(cpw, rational, rolls, what):
    """Cartesian poles as nested lists of [x, y, z] (OCC's builders take them like
    FreeCAD.Vector, at a fraction of the cost) and the weights as nested lists (None
    when not rational), rolled by ``rolls`` (one shift per leading axis: OCC pole ``j``
    is kernel pole ``j + roll``).

    The same numbers as ``np.roll`` of ``cpw[..., :-1] / w`` (bit for bit): where a
    non-rational spline's weights are all exactly 1 the division (``x / 1.0 == x``) is
    skipped, and the roll is a rotation of the lists (no array copy); one ``tolist`` of
    the points, none of the weights of a non-rational spline."""
    w = cpw[..., -1]
    exact_ones = not rational and (w == 1.0).all()
    points = cpw[..., :-1] if exact_ones else cpw[..., :-1] / w[..., None]
    points = _xyz(points, what)
    lists = [points.tolist(), w.tolist() if rational else None]
    for axis, r in enumerate(rolls):
        if r:
            lists = [None if a is None else _rotate(a, r, axis) for a in lists]
    return lists[0], lists[1]


def _rotate(nested, r, axis):
    """``np.roll(a, -r, axis)`` of a nested list (axis 0 or 1)."""
    if axis == 0:
        return nested[r:] + nested[:r]
    return [row[r:] + row[:r] for row in nested]


# -- curves ------------------------------------------------------------------
def curve_from_part(bc):
    """Kernel curve of a ``Part.BSplineCurve``, exactly.

    Parameters
    ----------
    bc : Part.BSplineCurve
        Open or periodic, rational or not.

    Returns
    -------
    Curve
        Homogeneous poles of shape (n, 4), flat knots of shape (n + p + 1,)
        (open) or unwrapped (n + 2p + 1,) (periodic, see module docstring).
    """
    if not isinstance(bc, Part.BSplineCurve):
        raise KernelError(f"curve_from_part needs a Part.BSplineCurve, got {type(bc).__name__};"
                          " convert it with to_bspline_curve first")
    p = bc.Degree
    periodic = bool(bc.isPeriodic())
    knots, mults = bc.getKnots(), bc.getMultiplicities()
    flat = _flat_periodic(knots, mults, p) if periodic else _flat_open(knots, mults)
    points = _vec_array(bc.getPoles())
    rational = bool(bc.isRational())
    w = np.array(bc.getWeights(), dtype=float) if rational else np.ones(len(points))
    return Curve.from_homogeneous(p, flat, _homogeneous(points, w), rational, periodic)


def curve_to_part(curve):
    """``Part.BSplineCurve`` of a kernel curve, exactly.

    Built with ``buildFromPolesMultsKnots(poles, mults, knots, periodic,
    degree, weights)``.  Curves of dimension 2 get z = 0; other dimensions
    raise :class:`KernelError`.
    """
    knots, mults, roll = _occ_knots(curve.knots, curve.degree, curve.periodic,
                                    curve.n_ctrl, "curve")
    poles, weights = _part_poles(curve.cpw, curve.rational, (roll,), "curve")
    bc = Part.BSplineCurve()
    bc.buildFromPolesMultsKnots(poles, mults, knots, curve.periodic, curve.degree, weights)
    return bc


# -- surfaces ----------------------------------------------------------------
def surface_from_part(bs):
    """Kernel surface of a ``Part.BSplineSurface``, exactly.

    Each direction converts like a curve (module docstring).

    Returns
    -------
    Surface
        Homogeneous poles of shape (nu, nv, 4), index [i, j] = OCC pole
        (i + 1, j + 1).
    """
    if not isinstance(bs, Part.BSplineSurface):
        raise KernelError(f"surface_from_part needs a Part.BSplineSurface, got"
                          f" {type(bs).__name__}; convert it with to_bspline_surface first")
    pu, pv = bs.UDegree, bs.VDegree
    per_u, per_v = bool(bs.isUPeriodic()), bool(bs.isVPeriodic())
    ku = (_flat_periodic if per_u else lambda k, m, p: _flat_open(k, m))(
        bs.getUKnots(), bs.getUMultiplicities(), pu)
    kv = (_flat_periodic if per_v else lambda k, m, p: _flat_open(k, m))(
        bs.getVKnots(), bs.getVMultiplicities(), pv)
    points = _vec_array(bs.getPoles())
    rational = bool(bs.isURational() or bs.isVRational())
    w = np.array(bs.getWeights(), dtype=float) if rational else np.ones(points.shape[:2])
    return Surface.from_homogeneous(pu, pv, ku, kv, _homogeneous(points, w),
                                             rational, per_u, per_v)


def surface_to_part(surface):
    """``Part.BSplineSurface`` of a kernel surface, exactly.

    Built with ``buildFromPolesMultsKnots(poles, umults, vmults, uknots,
    vknots, uperiodic, vperiodic, udegree, vdegree, weights)``.
    """
    per_u, per_v = bool(surface.periodic_u), bool(surface.periodic_v)
    nu, nv = surface.cpw.shape[:2]
    ku, mu, ru = _occ_knots(surface.knots_u, surface.degree_u, per_u, nu, "surface (u)")
    kv, mv, rv = _occ_knots(surface.knots_v, surface.degree_v, per_v, nv, "surface (v)")
    poles, weights = _part_poles(surface.cpw, surface.rational, (ru, rv), "surface")
    bs = Part.BSplineSurface()
    bs.buildFromPolesMultsKnots(poles, mu, mv, ku, kv, per_u, per_v,
                                surface.degree_u, surface.degree_v, weights)
    return bs


# -- any Part geometry -> exact NURBS ------------------------------------------
def _finite(value, what):
    if not np.isfinite(value) or abs(value) >= 1e99:
        raise KernelError(f"{what} is infinite; give finite bounds")
    return float(value)


def _is_part_geometry(obj, base):
    """True if ``obj`` derives from the Part class named ``base``.

    ``Part.Curve`` and ``Part.GeometrySurface`` are not module attributes in
    FreeCAD 0.20, so the class is found by name in the MRO.
    """
    return any(c.__name__ == base and c.__module__ == "Part" for c in type(obj).__mro__)


def to_bspline_curve(part_curve, first=None, last=None):
    """Exact ``Part.BSplineCurve`` of any ``Part`` curve on ``[first, last]``.

    * ``Part.BSplineCurve``: a copy, cut with ``segment(first, last)`` (knot
      insertion, exact) when the bounds differ from the curve's.
    * anything else (Line, Circle, Ellipse, Parabola, Hyperbola, Bezier,
      offset, trimmed ...): ``Part.Edge(curve, first, last).toNurbs()``
      (OCC ``BRepBuilderAPI_NurbsConvert``): exact, conics become rational
      degree 2 (a full circle periodic), the end parameters are kept, but the
      interior parameterization of conics differs from the angle.

    ``Curve.toBSpline`` is not used: in FreeCAD 0.20 it *approximates* conics
    (degree 8, error ~1e-9), and ``Curve.toNurbs(first, last)`` returns a
    wrong arc end for trimmed circles.

    Parameters
    ----------
    part_curve : Part.Curve
    first, last : float, optional
        Default: the curve's own bounds (required for infinite lines).
    """
    if not _is_part_geometry(part_curve, "Curve"):
        raise KernelError(f"to_bspline_curve needs a Part curve, got {type(part_curve).__name__}")
    a = part_curve.FirstParameter if first is None else first
    b = part_curve.LastParameter if last is None else last
    a, b = _finite(a, "curve start parameter"), _finite(b, "curve end parameter")
    if not b > a:
        raise KernelError(f"to_bspline_curve: last = {b} must exceed first = {a}")
    if isinstance(part_curve, Part.BSplineCurve):
        bc = part_curve.copy()
        if (a, b) != (bc.FirstParameter, bc.LastParameter):
            bc.segment(a, b)
        return bc
    edge = Part.Edge(part_curve, a, b)
    return edge.toNurbs().Edges[0].Curve


def to_bspline_surface(part_surface, bounds=None):
    """Exact ``Part.BSplineSurface`` of any ``Part`` surface or face.

    * ``Part.BSplineSurface``: a copy (cut with ``segment`` if ``bounds``).
    * ``Part.Face``: ``face.toNurbs()`` (``BRepBuilderAPI_NurbsConvert``),
      the surface of the converted face.
    * any other surface (Plane, Cylinder, Cone, Sphere, Toroid, revolution,
      extrusion, Bezier ...): ``surface.toShape(*bounds).toNurbs()``: exact
      (quadrics become rational degree 2 in the circular direction, periodic
      when closed), same parameter rectangle, but the parameterization along
      circles is not the angle.

    ``Surface.toBSpline`` is not used: it is an approximation
    (``GeomConvert_ApproxSurface``).

    Parameters
    ----------
    part_surface : Part.GeometrySurface or Part.Face
    bounds : tuple (u0, u1, v0, v1), optional
        Default: the surface's bounds (required for planes, cylinders, cones).
    """
    if isinstance(part_surface, Part.Face):
        return part_surface.toNurbs().Faces[0].Surface
    if not _is_part_geometry(part_surface, "GeometrySurface"):
        raise KernelError("to_bspline_surface needs a Part surface or face, got"
                          f" {type(part_surface).__name__}")
    box = part_surface.bounds() if bounds is None else bounds
    box = [_finite(x, f"surface bound {name}") for x, name in zip(box, ("u0", "u1", "v0", "v1"))]
    if isinstance(part_surface, Part.BSplineSurface):
        bs = part_surface.copy()
        if tuple(box) != tuple(bs.bounds()):
            bs.segment(*box)
        return bs
    return part_surface.toShape(*box).toNurbs().Faces[0].Surface
