"""Parametric document objects (``Part::FeaturePython``), without any GUI.

Modelled on FreeCAD's Draft module: one GUI-less creation function per
feature (``make_fill``, ``make_replace_face``, ``make_reformed``,
``make_polar_surface``), each building a ``Part::FeaturePython`` whose proxy
recomputes the result from linked inputs.  Commands in ``gui/`` only call these
functions inside one transaction.

Nothing machine-specific is stored: proxies keep no state beyond the object's
properties, so saved documents reopen and recompute anywhere the add-on is
installed.
"""
import json

import FreeCAD
import Part

from ..errors import PolarFillError
from .proxy import Stateless

FILL_METHODS = ("polar", "coons", "piegl")
REPORT_FLOATS = (("G0Max", "g0_max"), ("G1MaxDeg", "g1_max_deg"),
                 ("G2MaxRel", "g2_max_rel"), ("MinWeight", "min_weight"),
                 ("Seconds", "seconds"))


class progress:
    """FreeCAD's progress indicator (status bar in the GUI) as a context manager.

    ``with progress("Polar cap", 3) as step: ...; step(); ...``.  Falls back to
    a no-op where the indicator is unavailable.
    """

    def __init__(self, text, steps):
        self.text, self.steps = text, steps
        try:
            self.bar = FreeCAD.Base.ProgressIndicator()
        except Exception:  # pragma: no cover - very old or headless builds
            self.bar = None

    def __enter__(self):
        if self.bar is not None:
            self.bar.start(self.text, self.steps)
        return self.step

    def step(self):
        if self.bar is not None:
            self.bar.next()

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.stop()
        return False


def _add(obj, kind, name, group, doc, value=None, mode=0):
    """Add property ``name`` (``kind``, e.g. "App::PropertyFloat") unless present; editor
    ``mode`` (1: read-only); set ``value`` unless None (an enumeration's value is its list)."""
    if name not in obj.PropertiesList:
        obj.addProperty(kind, name, group, doc)
        obj.setEditorMode(name, mode)
    if value is not None:
        setattr(obj, name, value)


def _json_default(x):
    try:
        import numpy as np
        if isinstance(x, np.ndarray):
            return x.tolist()
        if isinstance(x, np.generic):
            return x.item()
    except ImportError:  # pragma: no cover
        pass
    return str(x)


def store_report(obj, report):
    """Write a fill report into the object's read-only output properties."""
    obj.Report = json.dumps(report, default=_json_default, indent=1, sort_keys=True)
    for prop, key in REPORT_FLOATS:
        val = report.get(key)
        setattr(obj, prop, float(val) if isinstance(val, (int, float)) else -1.0)
    if hasattr(obj, "Unmet"):
        obj.Unmet = [e["text"] for e in report.get("unmet") or []]


def report_of(obj):
    """The report dict stored on a PolarFill object (empty if none yet)."""
    try:
        return json.loads(obj.Report) if obj.Report else {}
    except ValueError:
        return {}


def _output_properties(obj):
    _add(obj, "App::PropertyString", "Report", "Result", "Continuity report (JSON)", mode=1)
    for prop, key in REPORT_FLOATS:
        _add(obj, "App::PropertyFloat", prop, "Result", f"Measured {key}", mode=1)
    _add(obj, "App::PropertyStringList", "Unmet", "Result",
         "Promises the fill did not meet, one line each (empty: all met)", mode=1)


class _Proxy(Stateless):
    """Common proxy behaviour: no pickled state, restore on load.

    ``PROPERTIES``: the input and option properties of the feature, in
    property-editor order, each ``(kind, name, group, doc[, value])``
    (:func:`_add`); the read-only output properties follow them.
    """

    Type = "PolarFill"
    PROPERTIES = ()

    def __init__(self, obj):
        obj.Proxy = self
        for spec in self.PROPERTIES:
            _add(obj, *spec)
        _output_properties(obj)

    def onDocumentRestored(self, obj):
        obj.Proxy = self
        _output_properties(obj)        # documents saved before an output was added

    last_error = ""

    def execute(self, obj):
        """Recompute; remember the message of a failure for the creation function."""
        self.last_error = ""
        try:
            self.compute(obj)
        except Exception as exc:  # shown in the Report view by FreeCAD, kept for callers
            self.last_error = f"{obj.Label}: {exc}"
            raise


class _FillProxy(_Proxy):
    """A fill feature: hole, ``api.fill_hole``, shape and report, in three progress steps.

    Subclasses give :meth:`hole` (list of (Part.Edge, Part.Face)),
    :meth:`fill_options` (keyword arguments of ``api.fill_hole``, ``method``
    included) and :meth:`shape_of` (the object's shape from the fill result).
    """

    def compute(self, obj):
        from .. import api
        with progress(f"PolarFill: {obj.Label}", 3) as step:
            hole = self.hole(obj)
            step()
            r = api.fill_hole(hole, **self.fill_options(obj))
            step()
            obj.Shape = self.shape_of(obj, r)
            store_report(obj, r.report)
            step()
        unmet = r.report.get("unmet") or []
        if unmet:
            FreeCAD.Console.PrintWarning(
                f"{obj.Label}: {len(unmet)} promise(s) not met:\n  "
                + "\n  ".join(e["text"] for e in unmet) + "\n")


def store_surface(obj, surf):
    """Shape = the face of a Part.BSplineSurface; report = its smallest weight."""
    obj.Shape = Part.Face(surf)
    store_report(obj, {"min_weight": float(min(min(r) for r in surf.getWeights()))})


# -- hole from linked sources ------------------------------------------------
def hole_from_sources(sources):
    """Hole (list of (edge, face) pairs) from a PropertyLinkSubList value.

    ``sources``: list of ``(obj, subnames)``; faces select the hole next to
    them, edges select the hole's edges directly, no sub-elements means "the
    shape's only hole".
    """
    from .. import api
    if not sources:
        raise PolarFillError("no input: select the faces around a hole, or its edges")
    obj, subs = sources[0]
    shape = obj.Shape
    subs = list(subs)
    for other, osubs in sources[1:]:
        if other != obj:
            raise PolarFillError(f"selection spans {obj.Label} and {other.Label}; "
                                 "select faces or edges of one object")
        subs += list(osubs)
    faces = [s for s in subs if s.startswith("Face")]
    edges = [s for s in subs if s.startswith("Edge")]
    if faces and edges:
        raise PolarFillError("select either the faces around the hole or its edges, not both")
    if faces:
        return api.hole_from_faces(shape, faces)
    if edges:
        return hole_from_edges(shape, edges)
    holes = api.find_holes(shape)
    if len(holes) != 1:
        raise PolarFillError(f"{obj.Label} has {len(holes)} holes; select the faces "
                             "or edges of the one to fill")
    return holes[0]


def hole_from_edges(shape, names):
    """(edge, face) pairs for named edges; each edge's face is the one it bounds.

    A free edge has one face; for an edge shared by two faces the first is
    taken (the fill then replaces the other side).
    """
    pairs = []
    for name in names:
        try:
            edge = shape.getElement(name)
        except Exception:
            raise PolarFillError(f"{name} does not exist in the shape; select its edges again")
        faces = shape.ancestorsOfType(edge, Part.Face)
        if not faces:
            raise PolarFillError(f"{name} bounds no face; a hole edge must lie on a "
                                 "neighbour face")
        pairs.append((edge, faces[0]))
    return pairs


class FillFeature(_FillProxy):
    """A polar or Coons fill of the hole described by ``Sources``."""

    Type = "PolarFill::Fill"

    PROPERTIES = (
        ("App::PropertyLinkSubList", "Sources", "Input", "Faces around the hole, or its edges"),
        ("App::PropertyEnumeration", "Method", "Options", "Fill method", list(FILL_METHODS)),
        ("App::PropertyIntegerConstraint", "Continuity", "Options", "1 = G1, 2 = G2 (polar)",
         (2, 1, 2, 1)),
        ("App::PropertyIntegerConstraint", "RadialDegree", "Options",
         "Radial degree of a polar cap (>= 5 for G2; 6 for a quadratically converging pole)",
         (6, 5, 9, 1)),
        ("App::PropertyFloat", "AngularTolerance", "Options",
         "Epsilon of the Coons fill (degrees)", 0.1))

    def __init__(self, obj, method="polar"):
        super().__init__(obj)
        obj.Method = method

    def options(self, obj):
        if obj.Method == "polar":
            return dict(continuity=obj.Continuity, radial_degree=obj.RadialDegree)
        return dict(angular_tolerance=obj.AngularTolerance)

    def hole(self, obj):
        return hole_from_sources(obj.Sources)

    def fill_options(self, obj):
        return dict(method=obj.Method, **self.options(obj))

    def shape_of(self, obj, r):
        return Part.Shell(r.faces) if len(r.faces) > 1 else r.faces[0]


class ReplaceFaceFeature(_FillProxy):
    """A shape with one face replaced by a G2 polar cap, sewn into a shell or solid."""

    Type = "PolarFill::ReplaceFace"

    PROPERTIES = (
        ("App::PropertyLinkSub", "Base", "Input", "The face to replace"),
        ("App::PropertyIntegerConstraint", "RadialDegree", "Options", "Radial degree of the cap",
         (6, 5, 9, 1)))

    def hole(self, obj):
        from .. import api
        base, subs = obj.Base
        if not subs or not subs[0].startswith("Face"):
            raise PolarFillError("ReplaceFace needs one face of a shape; select a face")
        return api.hole_from_face(base.Shape, subs[0])

    def fill_options(self, obj):
        return dict(method="polar", radial_degree=obj.RadialDegree)

    def shape_of(self, obj, r):
        base, subs = obj.Base
        index = int(subs[0][4:]) - 1
        return sew([f for i, f in enumerate(base.Shape.Faces) if i != index] + list(r.faces))


def sew(faces, tolerance=1e-6):
    """Sew faces into a shell, and into a solid when the shell is closed."""
    shell = Part.Shell(faces)
    shell.sewShape()
    shells = shell.Shells if shell.ShapeType != "Shell" else [shell]
    result = shells[0] if len(shells) == 1 else Part.Compound(shells)
    if len(shells) == 1 and result.isClosed():
        solid = Part.Solid(result)
        if solid.isValid():
            return solid
    return result


class ReformFeature(_Proxy):
    """A polar B-spline face reformed to be G2 at its pole (Shi 2013 section 6)."""

    Type = "PolarFill::Reform"

    PROPERTIES = (
        ("App::PropertyLinkSub", "Base", "Input", "The polar B-spline face"),
        ("App::PropertyBool", "KeepControlPoints", "Options",
         "Keep the number of control points, weights and knots", False))

    def compute(self, obj):
        from .. import api
        base, subs = obj.Base
        face = base.Shape.getElement(subs[0]) if subs else base.Shape.Faces[0]
        surf = face.Surface
        if not isinstance(surf, Part.BSplineSurface):
            raise PolarFillError(f"{base.Label}.{subs[0] if subs else 'Face1'} is not a "
                                 "B-spline face; select a polar B-spline face")
        store_surface(obj, api.reform_polar_g2(surf, keep_control_points=obj.KeepControlPoints))


class PolarSurfaceFeature(_Proxy):
    """A polar G2 surface from a pole, normal, radius and principal curvatures."""

    Type = "PolarFill::PolarSurface"

    PROPERTIES = (
        ("App::PropertyVector", "Center", "Pole", "Pole position"),
        ("App::PropertyVector", "Normal", "Pole", "Normal at the pole", FreeCAD.Vector(0, 0, 1)),
        ("App::PropertyVector", "Direction", "Pole", "Direction of k1 (zero: any)",
         FreeCAD.Vector(1, 0, 0)),
        ("App::PropertyLength", "Radius", "Pole", "|D_v| at the pole", 10.0),
        ("App::PropertyFloat", "K1", "Pole", "Principal curvature along Direction", 0.05),
        ("App::PropertyFloat", "K2", "Pole", "Principal curvature across it", 0.02))

    def compute(self, obj):
        from .. import api
        direction = obj.Direction if obj.Direction.Length > 0 else None
        store_surface(obj, api.make_polar_surface(obj.Center, obj.Normal, float(obj.Radius),
                                                  obj.K1, obj.K2, direction=direction))


# -- creation functions (GUI-less) ---------------------------------------------
def _finish(doc, obj):
    """Recompute; on failure remove the object and raise PolarFillError."""
    doc.recompute()
    if "Invalid" in obj.State or "Error" in obj.State or obj.Shape.isNull():
        msg = getattr(obj.Proxy, "last_error", "") or f"{obj.Label} failed; see the Report view"
        doc.removeObject(obj.Name)
        raise PolarFillError(msg)
    return obj


def _new(doc, proxy_cls, name, *args):
    doc = doc or FreeCAD.ActiveDocument or FreeCAD.newDocument()
    obj = doc.addObject("Part::FeaturePython", name)
    proxy_cls(obj, *args)
    if FreeCAD.GuiUp:
        from .gui.viewproviders import ViewProviderPolarFill
        ViewProviderPolarFill(obj.ViewObject)
    return doc, obj


def make_fill(sources, method="polar", doc=None, name=None, **options):
    """Create a parametric fill of the hole next to ``sources``.

    Parameters
    ----------
    sources : list of (DocumentObject, list of str)
        Faces around the hole or its edges, e.g. ``[(box, ["Face1", "Face2"])]``.
    method : {"polar", "coons", "piegl"}
    options : continuity, radial_degree, angular_tolerance

    Returns
    -------
    The new ``Part::FeaturePython``; raises PolarFillError (and leaves the
    document as it was) when the fill fails.
    """
    if method not in FILL_METHODS:
        raise PolarFillError(f"unknown method {method!r}; use one of {', '.join(FILL_METHODS)}")
    doc, obj = _new(doc, FillFeature, name or ("PolarCap" if method == "polar" else "CoonsFill"),
                    method)
    obj.Sources = [(o, tuple(s)) for o, s in sources]
    for key, prop in (("continuity", "Continuity"), ("radial_degree", "RadialDegree"),
                      ("angular_tolerance", "AngularTolerance")):
        if key in options:
            setattr(obj, prop, options.pop(key))
    if options:
        doc.removeObject(obj.Name)
        raise PolarFillError(f"unknown option(s) {', '.join(options)} for make_fill")
    return _finish(doc, obj)


def make_replace_face(base, face_name, doc=None, radial_degree=6):
    """Create a copy of ``base`` whose face ``face_name`` is replaced by a G2 cap."""
    doc, obj = _new(doc, ReplaceFaceFeature, "ReplaceFace")
    obj.Base = (base, [face_name])
    obj.RadialDegree = radial_degree
    return _finish(doc, obj)


def make_reformed(base, face_name="Face1", doc=None, keep_control_points=False):
    """Create the G2-at-the-pole reformation of a polar B-spline face."""
    doc, obj = _new(doc, ReformFeature, "ReformedPolar")
    obj.Base = (base, [face_name])
    obj.KeepControlPoints = keep_control_points
    return _finish(doc, obj)


def make_polar_surface(center=(0, 0, 0), normal=(0, 0, 1), radius=10.0, k1=0.05, k2=0.02,
                       direction=(1, 0, 0), doc=None):
    """Create a parametric polar G2 surface (Shi 2013 section 5)."""
    doc, obj = _new(doc, PolarSurfaceFeature, "PolarSurface")
    obj.Center = FreeCAD.Vector(*center)
    obj.Normal = FreeCAD.Vector(*normal)
    obj.Direction = FreeCAD.Vector(*(direction or (0, 0, 0)))
    obj.Radius = radius
    obj.K1, obj.K2 = k1, k2
    return _finish(doc, obj)
