"""FreeCAD commands of the PolarFill workbench.

Each command reads the selection, calls a GUI-less creation function of
``freecad/features.py`` inside one document transaction, and reports errors in
the Report view and a message box (never a bare traceback).
"""
import FreeCAD
import FreeCADGui
from PySide import QtGui

from ...errors import PolarFillError
from . import icon

COMMANDS = ["PolarFill_PolarCap", "PolarFill_CoonsFill", "PolarFill_ReplaceFace",
            "PolarFill_ReformPolar", "PolarFill_PolarSurface", "PolarFill_Continuity",
            "PolarFill_CurvatureMap"]


LAST_PANEL = None  # the panel opened last (scripts and GUI tests press its buttons)


def show_error(title, exc):
    """Report view + message box (suppressed when running GUI tests)."""
    FreeCAD.Console.PrintError(f"PolarFill: {title}: {exc}\n")
    if not getattr(FreeCADGui, "polarfill_quiet", False):
        QtGui.QMessageBox.warning(FreeCADGui.getMainWindow(), f"PolarFill: {title}", str(exc))


def open_panel(doc, obj):
    """Options panel with live preview; the transaction stays open until OK or Cancel."""
    if getattr(FreeCADGui, "polarfill_no_panel", False):
        doc.commitTransaction()
        return
    from .taskpanels import FillTaskPanel
    global LAST_PANEL
    LAST_PANEL = FillTaskPanel(obj)
    FreeCADGui.Control.showDialog(LAST_PANEL)


def selection():
    """[(object, [subnames])] of the current selection."""
    return [(s.Object, list(s.SubElementNames)) for s in FreeCADGui.Selection.getSelectionEx()]


def selected_subs(prefix):
    return [(o, [n for n in subs if n.startswith(prefix)]) for o, subs in selection()]


def one_face():
    sel = [(o, n) for o, subs in selected_subs("Face") for n in subs]
    return sel[0] if len(sel) == 1 else None


class _Command:
    menu, tip, pixmap = "", "", ""

    def GetResources(self):
        return {"Pixmap": icon(self.pixmap), "MenuText": self.menu, "ToolTip": self.tip}

    def run(self, doc):
        raise NotImplementedError

    def Activated(self):
        doc = FreeCAD.ActiveDocument
        doc.openTransaction(self.menu)
        try:
            obj = self.run(doc)
        except PolarFillError as exc:
            doc.abortTransaction()
            show_error(self.menu, exc)
            return
        except Exception as exc:  # never a bare traceback for the user
            doc.abortTransaction()
            show_error(self.menu, f"unexpected error ({type(exc).__name__}): {exc}")
            return
        self.after(doc, obj)

    def after(self, doc, obj):
        doc.commitTransaction()


class FillCommand(_Command):
    method = "polar"

    def IsActive(self):
        sel = selection()
        return bool(sel) and any(n.startswith(("Face", "Edge")) for _, s in sel for n in s)

    def run(self, doc):
        from ..features import make_fill
        sources = [(o, s) for o, s in selection() if s]
        FreeCADGui.Selection.clearSelection()
        return make_fill(sources, method=self.method, doc=doc)

    def after(self, doc, obj):
        open_panel(doc, obj)


class PolarCap(FillCommand):
    menu = "Polar G2 cap"
    tip = ("Fill the hole next to the selected faces (or bounded by the selected "
           "edges) with one G2 polar NURBS cap (Shi 2013)")
    pixmap = "PolarFill_PolarCap"


class CoonsFill(FillCommand):
    method = "coons"
    menu = "Rational Coons fill"
    tip = ("Fill the hole next to the selected faces (or bounded by the selected edges) "
           "with n epsilon-G1 rational Coons patches (Yang 2006)")
    pixmap = "PolarFill_CoonsFill"


class _FaceCommand(_Command):
    """A command on exactly one selected face: ``creator(obj, face_name, doc=doc)``."""
    what = "select exactly one face"

    def creator(self):
        raise NotImplementedError

    def IsActive(self):
        return one_face() is not None

    def run(self, doc):
        sel = one_face()
        if sel is None:
            raise PolarFillError(self.what)
        return self.creator()(sel[0], sel[1], doc=doc)


class ReplaceFace(_FaceCommand):
    menu = "Replace face by G2 cap"
    tip = "Replace the selected face by a G2 polar cap sewn with the rest of its shape"
    pixmap = "PolarFill_ReplaceFace"
    what = "select exactly one face to replace"

    def creator(self):
        from ..features import make_replace_face
        return make_replace_face

    def after(self, doc, obj):
        open_panel(doc, obj)


class ReformPolar(_FaceCommand):
    menu = "Reform polar surface to G2"
    tip = "Make the selected polar B-spline face curvature continuous at its pole"
    pixmap = "PolarFill_ReformPolar"
    what = "select exactly one polar B-spline face"

    def IsActive(self):
        sel = one_face()
        if sel is None:
            return False
        try:
            import Part
            return isinstance(sel[0].Shape.getElement(sel[1]).Surface, Part.BSplineSurface)
        except Exception:
            return False

    def creator(self):
        from ..features import make_reformed
        return make_reformed


class PolarSurface(_Command):
    menu = "Polar G2 surface"
    tip = "A polar G2 surface from a pole, a normal, a radius and principal curvatures"
    pixmap = "PolarFill_PolarSurface"

    def IsActive(self):
        return FreeCAD.ActiveDocument is not None

    def run(self, doc):
        from ..features import make_polar_surface
        return make_polar_surface(doc=doc)


class Continuity(_Command):
    menu = "Continuity report"
    tip = "Per-edge G0/G1/G2 and pole table of the selected fill against its neighbours"
    pixmap = "PolarFill_Continuity"

    def IsActive(self):
        return any(hasattr(o, "Report") for o, _ in selection())

    def Activated(self):
        from ..features import report_of
        from ..report_text import format_report
        for obj, _ in selection():
            if not hasattr(obj, "Report"):
                continue
            text = format_report(obj.Label, report_of(obj))
            FreeCAD.Console.PrintMessage(text + "\n")
            if not getattr(FreeCADGui, "polarfill_quiet", False):
                QtGui.QMessageBox.information(FreeCADGui.getMainWindow(),
                                              "PolarFill continuity", text)


class CurvatureMap(_FaceCommand):
    menu = "Curvature map"
    tip = "Colour map of Gaussian curvature of the selected face, computed from its surface"
    pixmap = "PolarFill_CurvatureMap"

    def creator(self):
        from ..curvature import make_curvature_map
        return make_curvature_map


def register():
    """Add every command to FreeCADGui (idempotent)."""
    for name, cls in zip(COMMANDS, (PolarCap, CoonsFill, ReplaceFace, ReformPolar,
                                     PolarSurface, Continuity, CurvatureMap)):
        FreeCADGui.addCommand(name, cls())


register()
