"""The public macro API of PolarFill (imports FreeCAD/Part, never FreeCADGui).

Example
-------
>>> from freecad_polarfill import api
>>> hole = api.find_holes(shape)[0]          # list of (Part.Edge, Part.Face)
>>> r = api.fill_hole(hole, method="polar")
>>> r.surfaces, r.faces, r.report["g1_max_deg"]

A hole is a list of (Part.Edge, Part.Face) pairs in any order and orientation;
it is ordered and oriented by :func:`freecad_polarfill.freecad.holes.order_hole`.
Every error caused by the input is a :class:`~freecad_polarfill.errors.PolarFillError`.
"""
import functools
import inspect
import time

import Part

from . import collector, methods, promises
from .blas import single_threaded
from .errors import FillError, PolarFillError
from .freecad import holes as _holes
from .freecad import jets as _jets
from .nurbs.tolerances import FIT_RTOL

__all__ = ["find_holes", "hole_from_faces", "hole_from_face", "fill_hole", "FillResult",
           "continuity"]


def find_holes(shape):
    """Every loop of free edges of ``shape``: a list of holes (``[]`` if closed)."""
    return _holes.find_holes(shape)


def hole_from_faces(shape, names):
    """The free-edge loop next to the named faces, e.g. ``["Face3", "Face7"]``."""
    return _holes.hole_from_faces(shape, names)


def hole_from_face(shape, name):
    """The loop around face ``name`` with its adjacent faces as neighbours."""
    return _holes.hole_from_face(shape, name)


def continuity(faces, hole, samples=101, **options):
    """Continuity metrics of ``faces`` against the hole's neighbours (DESIGN.md)."""
    from .freecad import metrics
    return metrics.continuity(faces, hole, samples=samples, **options)


class FillResult:
    """What :func:`fill_hole` returns.

    Attributes
    ----------
    surfaces : list of Part.BSplineSurface
    faces : list of Part.Face (untrimmed, one per surface)
    report : dict
        Continuity metrics, the method's own figures, corner angles, ``seconds``,
        and ``unmet``: one entry per promise the fill did not meet, each with a
        ``text`` a designer can act on (:func:`freecad_polarfill.promises.unmet`;
        ``[]`` when every promise holds).
        The metrics and corner angles are measured on first access (they sample every edge with
        OCC, which costs more than the fill itself), so ``seconds`` is the
        time of the fill alone and ``seconds_metrics`` that of the metrics.
    hole : freecad_polarfill.hole.Hole
        The engine hole (jets) the method filled.
    """

    def __init__(self, surfaces, faces, report, hole=None, pairs=None, samples=101,
                 targets=None):
        self.surfaces, self.faces, self.hole = surfaces, faces, hole
        self._base, self._pairs, self._samples = report, pairs, samples
        self._targets = targets
        self._report = None if pairs is not None else report

    @property
    def report(self):
        if self._report is None:
            t1 = time.perf_counter()
            report = dict(continuity_metrics(self.faces, self._pairs, self._samples))
            if self.hole is not None:   # corner angles: measured on demand too
                report.update(_jets.corner_report(self.hole))
            report.update(self._base)
            if self._targets is not None:
                report["promised"] = self._targets
                report["unmet"] = promises.unmet(report, self._targets, self._edge_names(),
                                                 self._corner_names())
            report["seconds_metrics"] = time.perf_counter() - t1
            self._report = report
        return self._report

    def _edge_names(self):
        """Names of the report's ``edges`` (the pairs as given): "Edge3" where known."""
        return [getattr(p, "edge_name", None) or f"edge {k + 1}"
                for k, p in enumerate(self._pairs or [])]

    def _corner_names(self):
        """``names[k]``: corner k of the engine hole, "Edge3 (Face1)/Edge4 (Face2)"."""
        sides = self.hole.sides if self.hole is not None and self.hole.n > 1 else []
        return [f"{sides[k - 1].name}/{sides[k].name}" for k in range(len(sides))]

    @property
    def shape(self):
        """The faces as one Part.Compound."""
        return Part.Compound(self.faces)

    def __repr__(self):
        return f"<FillResult {len(self.surfaces)} surface(s), g1_max_deg=" \
               f"{self.report.get('g1_max_deg')}>"


@functools.lru_cache(maxsize=None)
def _parameters(fill):
    """``inspect.signature(fill).parameters`` (20-30 us a call), once per method function."""
    return inspect.signature(fill).parameters


def _method_options(fill, method, options):
    """Check option names against the fill function's signature."""
    params = _parameters(fill)
    if any(p.kind == p.VAR_KEYWORD for p in params.values()):
        return options
    known = [n for n, p in params.items() if p.kind == p.KEYWORD_ONLY or
             (p.kind == p.POSITIONAL_OR_KEYWORD and n != "hole")]
    bad = sorted(set(options) - set(known))
    if bad:
        raise PolarFillError(f"unknown option(s) {', '.join(bad)} for method {method!r};"
                             f" it accepts: {', '.join(known) or 'none'}, fit_rtol, samples")
    return options


#: Continuity each method aims at when the caller does not say: the polar cap
#: is G2; the Coons patches are (epsilon-)G1 and need no second-order jets.
DEFAULT_CONTINUITY = {"polar": 2, "coons": 1, "piegl": 1}


def fill_hole(hole, method="polar", continuity=None, fit_rtol=FIT_RTOL, samples=101,
              **options):
    """Fill a hole with NURBS surfaces that meet its neighbours smoothly.

    Parameters
    ----------
    hole : list of (Part.Edge, Part.Face)
        Any order and orientation.
    method : {"polar", "coons", "piegl"}
    continuity : 1 or 2, optional
        G1 or G2 to the neighbours (2 needs the second-order jets); default
        2 for "polar", 1 for "coons" and "piegl".
    fit_rtol : float
        Tolerance of the jets fitted on non-iso-parametric edges.
    samples : int
        Samples per edge for the report's metrics.
    **options
        Options of the method (see ``freecad_polarfill.methods``).

    Returns
    -------
    FillResult
    """
    fill = methods.get(method)
    if continuity is None:
        continuity = DEFAULT_CONTINUITY[method]
    if continuity not in (1, 2):
        raise PolarFillError(f"continuity must be 1 (G1) or 2 (G2), got {continuity!r}")
    options = _method_options(fill, method, options)
    if "continuity" in _parameters(fill):
        options = dict(options, continuity=continuity)
    t0 = time.perf_counter()
    from .freecad import convert
    with collector.paused():
        with single_threaded():
            engine = _jets.engine_hole(hole, continuity=continuity, fit_rtol=fit_rtol)
            try:
                surfaces, method_report = fill(engine, **options)
            except PolarFillError:
                raise
            except Exception as exc:  # noqa: BLE001 - never a raw traceback to the user
                raise FillError(f"method {method!r} failed on this hole ({type(exc).__name__}:"
                                f" {exc}); try the other method or check the hole's edges"
                                ) from exc
        part_surfaces = [convert.surface_to_part(s) for s in surfaces]
        faces = [s.toShape() for s in part_surfaces]
    seconds = time.perf_counter() - t0
    report = dict(method_report or {})
    report["seconds"] = seconds
    report["method"] = method
    targets = promises.targets(method, continuity, options.get("angular_tolerance"))
    return FillResult(part_surfaces, faces, report, engine, pairs=hole, samples=samples,
                      targets=targets)


def continuity_metrics(faces, hole, samples=101):
    """Alias of :func:`continuity` (the name ``continuity`` is shadowed in fill_hole)."""
    return continuity(faces, hole, samples=samples)


# -- polar surfaces (paper sections 5 and 6): added by the polar engineer below ----------
# reform_polar_g2(surface, keep_control_points=False) -> Part.BSplineSurface
# make_polar_surface(center, normal, radius, k1, k2, direction=None) -> Part.BSplineSurface


def reform_polar_g2(surface, keep_control_points=False):
    """Reform a polar Part.BSplineSurface to G2 at its pole (Shi 2013 §6).

    The pole may be at any of the four sides; the pole and the first ring
    (so D_v) are kept, the second ring is rebuilt.  ``keep_control_points``
    keeps degrees, knots, weights and the number of poles (least-squares fit of
    the second ring); otherwise the u-degree doubles and the result is exact.
    """
    from .freecad import convert
    from .methods.polar.reform import reform_polar_g2 as _reform
    if not hasattr(surface, "getPoles"):
        raise PolarFillError("reform_polar_g2: give a Part.BSplineSurface (face.Surface"
                             " of a B-spline face)")
    out, _ = _reform(convert.surface_from_part(surface), keep_control_points)
    return convert.surface_to_part(out)


def make_polar_surface(center, normal, radius, k1, k2, direction=None):
    """G2 polar Part.BSplineSurface (Shi 2013 §5): pole at ``center``, ``normal``,
    principal curvature ``k1`` along ``direction`` (any tangent one if None) and
    ``k2`` across it (positive when bending towards the normal), |D_v| ~ radius.
    """
    from .freecad import convert
    from .methods.polar.construct import frame, polar_surface
    vec = lambda p, what: [float(x) for x in (p if not hasattr(p, "x") else (p.x, p.y, p.z))]  # noqa: E731
    X, Y, N = frame(vec(normal, "normal"), None if direction is None else vec(direction, "d"))
    if not radius > 0:
        raise PolarFillError(f"make_polar_surface: radius must be > 0, got {radius!r}")
    s = polar_surface(vec(center, "center"), N, X, Y, L=float(k1), R=float(k2),
                      radius=float(radius))
    return convert.surface_to_part(s)
