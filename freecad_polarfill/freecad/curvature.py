"""Curvature map data, computed from the surface itself (kernel evaluation).

GUI-less: ``curvature_grid`` samples a B-spline face on a parameter grid with
the kernel's exact partial derivatives and returns points, Gaussian or mean
curvature and triangle indices; the view provider in ``gui/`` only colours
them.  Non-B-spline faces are converted to their exact NURBS form first.
"""
import numpy as np

import Part

from ..errors import PolarFillError
from ..nurbs import differential
from . import convert
from .proxy import Stateless

KINDS = ("Gaussian", "Mean")


def curvature_grid(face, kind="Gaussian", n=48):
    """Sample a face's curvature.

    Parameters
    ----------
    face : Part.Face
    kind : {"Gaussian", "Mean"}
    n : int
        Grid size per direction.

    Returns
    -------
    points : ndarray, shape (n * n, 3)
    values : ndarray, shape (n * n,)
    triangles : ndarray of int, shape (2 (n-1)^2, 3)
    """
    if kind not in KINDS:
        raise PolarFillError(f"unknown curvature kind {kind!r}; use Gaussian or Mean")
    surf = face.Surface
    if not isinstance(surf, Part.BSplineSurface):
        surf = face.toNurbs().Faces[0].Surface
    ks = convert.surface_from_part(surf)
    u0, u1, v0, v1 = face.ParameterRange
    # stay off degenerate boundaries (poles) by a hair: curvature is a limit there
    eps_u, eps_v = 1e-6 * (u1 - u0), 1e-6 * (v1 - v0)
    uu, vv = np.meshgrid(np.linspace(u0 + eps_u, u1 - eps_u, n),
                         np.linspace(v0 + eps_v, v1 - eps_v, n), indexing="ij")
    ders = ks.derivatives(uu.ravel(), vv.ravel(), 2)
    gauss, mean = differential.curvatures(ders)
    values = gauss if kind == "Gaussian" else mean
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    a = (i * n + j).ravel()
    tris = np.concatenate([np.stack([a, a + n, a + n + 1], 1), np.stack([a, a + n + 1, a + 1], 1)])
    return ders[:, 0, 0], values, tris


def colour_range(values):
    """Robust colour range: the 1st and 99th percentiles of the finite values.

    A polar cap's corners and pole are singular points of its parameterization,
    where sampled curvature can blow up; a plain min/max would let one sample
    wash out the whole map.
    """
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return 0.0, 0.0
    return float(np.percentile(finite, 1)), float(np.percentile(finite, 99))


def colour_scale(values, lo=None, hi=None):
    """Blue (low) - green - red (high) colours, shape (m, 3), and the range used."""
    rlo, rhi = colour_range(values)
    lo = rlo if lo is None else lo
    hi = rhi if hi is None else hi
    values = np.where(np.isfinite(values), values, lo)
    s = np.zeros_like(values) if hi - lo <= 1e-300 else (values - lo) / (hi - lo)
    s = np.clip(s, 0.0, 1.0)
    r = np.clip(2 * s - 1, 0, 1)
    b = np.clip(1 - 2 * s, 0, 1)
    g = 1 - r - b
    return np.stack([r, g, b], 1), (lo, hi)


class CurvatureMapFeature(Stateless):
    """``App::FeaturePython`` holding a curvature map of one face."""

    Type = "PolarFill::CurvatureMap"

    def __init__(self, obj):
        obj.Proxy = self
        obj.addProperty("App::PropertyLinkSub", "Base", "Input", "The face to analyse")
        obj.addProperty("App::PropertyEnumeration", "Kind", "Options", "Curvature kind")
        obj.Kind = list(KINDS)
        obj.addProperty("App::PropertyInteger", "GridSize", "Options", "Samples per direction")
        obj.GridSize = 48
        for name in ("Minimum", "Maximum"):
            obj.addProperty("App::PropertyFloat", name, "Result",
                            f"{name} of the colour range (1st / 99th percentile)")
            obj.setEditorMode(name, 1)

    def execute(self, obj):
        base, subs = obj.Base
        face = base.Shape.getElement(subs[0]) if subs else base.Shape.Faces[0]
        pts, vals, tris = curvature_grid(face, obj.Kind, max(4, obj.GridSize))
        self.data = (pts, vals, tris)
        obj.Minimum, obj.Maximum = colour_range(vals)

    def onDocumentRestored(self, obj):
        obj.Proxy = self



def make_curvature_map(base, face_name="Face1", kind="Gaussian", doc=None):
    """Create a curvature map of ``base.face_name`` (GUI-less creation function)."""
    import FreeCAD
    doc = doc or FreeCAD.ActiveDocument
    obj = doc.addObject("App::FeaturePython", "CurvatureMap")
    CurvatureMapFeature(obj)
    obj.Base = (base, [face_name])
    obj.Kind = kind
    if FreeCAD.GuiUp:
        from .gui.viewproviders import ViewProviderCurvatureMap
        ViewProviderCurvatureMap(obj.ViewObject)
    doc.recompute()
    if "Invalid" in obj.State or "Error" in obj.State:
        doc.removeObject(obj.Name)
        raise PolarFillError(f"curvature map of {base.Label}.{face_name} failed; is it a face?")
    return obj
