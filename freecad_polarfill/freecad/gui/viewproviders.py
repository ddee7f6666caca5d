"""View providers of PolarFill objects."""
import numpy as np

from . import icon
from ..proxy import Stateless


class ViewProviderPolarFill(Stateless):
    """View provider of fills: icon, double-click edits options in the task panel."""

    def __init__(self, vobj):
        vobj.Proxy = self

    def attach(self, vobj):
        self.Object = vobj.Object

    def getIcon(self):
        kind = getattr(getattr(self, "Object", None), "Proxy", None)
        name = {"PolarFill::ReplaceFace": "PolarFill_ReplaceFace",
                "PolarFill::Reform": "PolarFill_ReformPolar",
                "PolarFill::PolarSurface": "PolarFill_PolarSurface"}.get(
                    getattr(kind, "Type", ""), None)
        if name is None:
            method = getattr(getattr(self, "Object", None), "Method", "polar")
            name = "PolarFill_PolarCap" if method == "polar" else "PolarFill_CoonsFill"
        return icon(name)

    def setEdit(self, vobj, mode=0):
        if mode != 0 or not hasattr(vobj.Object, "Method"):
            return None
        import FreeCADGui
        from .taskpanels import FillTaskPanel
        vobj.Object.Document.openTransaction("Edit fill")
        FreeCADGui.Control.showDialog(FillTaskPanel(vobj.Object))
        return True

    def unsetEdit(self, vobj, mode=0):
        return None

    def doubleClicked(self, vobj):
        import FreeCADGui
        FreeCADGui.ActiveDocument.setEdit(vobj.Object.Name, 0)
        return True



class ViewProviderCurvatureMap(Stateless):
    """Coin rendering of a curvature map: per-vertex colours and a legend."""

    def __init__(self, vobj):
        vobj.Proxy = self

    def attach(self, vobj):
        from pivy import coin
        self.Object = vobj.Object
        self.root = coin.SoSeparator()
        self.coords = coin.SoCoordinate3()
        self.mat = coin.SoMaterial()
        bind = coin.SoMaterialBinding()
        bind.value = coin.SoMaterialBinding.PER_VERTEX_INDEXED
        self.faces = coin.SoIndexedFaceSet()
        self.legend = coin.SoSeparator()
        for node in (self.coords, self.mat, bind, self.faces, self.legend):
            self.root.addChild(node)
        vobj.addDisplayMode(self.root, "Map")

    def getDisplayModes(self, vobj):
        return ["Map"]

    def getDefaultDisplayMode(self):
        return "Map"

    def updateData(self, obj, prop):
        data = getattr(obj.Proxy, "data", None)
        if prop not in ("Minimum", "Maximum") or data is None or not hasattr(self, "root"):
            return
        from ..curvature import colour_scale
        pts, vals, tris = data
        cols, (lo, hi) = colour_scale(vals)
        self.coords.point.setValues(0, len(pts), pts.tolist())
        self.mat.diffuseColor.setValues(0, len(cols), cols.tolist())
        idx = np.concatenate([tris, -np.ones((len(tris), 1), int)], 1).ravel()
        self.faces.coordIndex.setValues(0, len(idx), idx.tolist())
        self.faces.materialIndex.setValues(0, len(idx), idx.tolist())
        self._legend(pts, lo, hi, obj.Kind)

    def _legend(self, pts, lo, hi, kind):
        """Three labelled colour swatches (min, middle, max) beside the map."""
        from pivy import coin
        self.legend.removeAllChildren()
        top = pts.max(axis=0)
        step = 0.3 * float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)) or 1.0)
        for i, (val, rgb) in enumerate(((hi, (1, 0, 0)), (0.5 * (lo + hi), (0, 1, 0)),
                                        (lo, (0, 0, 1)))):
            sep = coin.SoSeparator()
            tr = coin.SoTranslation()
            tr.translation.setValue(float(top[0]) + step, float(top[1]), float(top[2]) - i * step)
            m = coin.SoBaseColor()
            m.rgb.setValue(*rgb)
            text = coin.SoText2()
            text.string.setValue(f"{kind} {val:.4g}")
            for node in (tr, m, text):
                sep.addChild(node)
            self.legend.addChild(sep)

    def onChanged(self, vobj, prop):
        return None

    def getIcon(self):
        return icon("PolarFill_CurvatureMap")

