"""Runs INSIDE the real FreeCAD GUI (``freecad gui_script.py``) and writes a JSON result.

Driven by tests/gui/test_gui.py.  Environment: POLARFILL_GUI_OUT (result
folder).  Every step is recorded; the process exits itself with os._exit.
"""
import json
import os
import traceback

import FreeCAD
import FreeCADGui
import Part

OUT = os.environ.get("POLARFILL_GUI_OUT", "/tmp/polarfill_gui")
os.makedirs(OUT, exist_ok=True)
result = {"steps": {}, "errors": []}


def step(name):
    def wrap(fn):
        try:
            result["steps"][name] = fn()
        except Exception:
            result["errors"].append(f"{name}: {traceback.format_exc()}")
            result["steps"][name] = None
        return fn
    return wrap


def box_corner():
    """A 10 mm box with the three edges at one corner filleted; corner face removed."""
    box = Part.makeBox(10, 10, 10)
    corner = FreeCAD.Vector(10, 10, 10)
    edges = [e for e in box.Edges if any(v.Point.isEqual(corner, 1e-9) for v in e.Vertexes)]
    fil = box.makeFillet(2.0, edges)
    # the corner face is the one whose vertices are all near the corner
    idx = [i for i, f in enumerate(fil.Faces)
           if all((v.Point - corner).Length < 3.0 for v in f.Vertexes)][0]
    faces = [f for i, f in enumerate(fil.Faces) if i != idx]
    return Part.Shell(faces), fil, idx


def run():
    import freecad_polarfill.freecad.gui.commands as cmds
    FreeCADGui.polarfill_quiet = True
    FreeCADGui.activateWorkbench("PolarFillWorkbench")
    doc = FreeCAD.newDocument("GuiTest")
    shell, solid, corner_idx = box_corner()
    feat = doc.addObject("Part::Feature", "Corner")
    feat.Shape = shell
    doc.recompute()

    @step("commands")
    def _():
        have = set(FreeCADGui.listCommands())
        return {c: c in have for c in cmds.COMMANDS}

    # free-edge neighbours: faces of the shell touching a free edge
    def hole_faces():
        names = []
        for i, f in enumerate(feat.Shape.Faces):
            for e in f.Edges:
                if len(feat.Shape.ancestorsOfType(e, Part.Face)) == 1:
                    names.append(f"Face{i + 1}")
                    break
        return names

    @step("polar_cap")
    def _():
        FreeCADGui.Selection.clearSelection()
        names = hole_faces()
        FreeCADGui.Selection.addSelection(feat, names[0])   # click 1: one face at the hole
        active = FreeCADGui.Command.get("PolarFill_PolarCap").isActive()
        FreeCADGui.runCommand("PolarFill_PolarCap")         # click 2: the toolbar button
        panel = cmds.LAST_PANEL
        panel.accept()                                      # click 3: OK
        obj = doc.getObject("PolarCap")
        rep = json.loads(obj.Report)
        return dict(active=active, faces=names, valid=obj.Shape.isValid(),
                    g0=rep.get("g0_max"), g1=rep.get("g1_max_deg"), g2=rep.get("g2_max_rel"),
                    min_weight=rep.get("min_weight"))

    @step("undo_redo")
    def _():
        n0 = len(doc.Objects)
        doc.undo()
        n1 = len(doc.Objects)
        doc.redo()
        return dict(before=n0, after_undo=n1, after_redo=len(doc.Objects))

    @step("coons_cancel")
    def _():
        FreeCADGui.Selection.clearSelection()
        for n in hole_faces():
            FreeCADGui.Selection.addSelection(feat, n)
        n0 = len(doc.Objects)
        FreeCADGui.runCommand("PolarFill_CoonsFill")
        created = len(doc.Objects)
        cmds.LAST_PANEL.reject()                            # Cancel undoes everything
        return dict(before=n0, created=created, after_cancel=len(doc.Objects))

    @step("coons_fill")
    def _():
        FreeCADGui.Selection.clearSelection()
        for n in hole_faces():
            FreeCADGui.Selection.addSelection(feat, n)
        FreeCADGui.runCommand("PolarFill_CoonsFill")
        cmds.LAST_PANEL.accept()
        obj = doc.getObject("CoonsFill")
        rep = json.loads(obj.Report)
        return dict(valid=obj.Shape.isValid(), faces=len(obj.Shape.Faces),
                    g1=rep.get("g1_max_deg"), g0=rep.get("g0_max"))

    @step("wrong_selection")
    def _():
        FreeCADGui.Selection.clearSelection()
        active = FreeCADGui.Command.get("PolarFill_PolarCap").isActive()
        n0 = len(doc.Objects)
        FreeCADGui.Selection.addSelection(feat, "Face1")
        cmds.LAST_PANEL = None
        FreeCADGui.runCommand("PolarFill_ReplaceFace")      # planar face of an open shell
        if cmds.LAST_PANEL is not None:                     # it worked after all: Cancel
            cmds.LAST_PANEL.reject()
        return dict(active_without_selection=active, objects_unchanged=len(doc.Objects) == n0)

    @step("replace_face")
    def _():
        full = doc.addObject("Part::Feature", "FilletedBox")
        full.Shape = solid
        doc.recompute()
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(full, f"Face{corner_idx + 1}")
        FreeCADGui.runCommand("PolarFill_ReplaceFace")
        panel = cmds.LAST_PANEL
        rows = sorted(panel.widgets)
        panel.accept()
        obj = doc.getObject("ReplaceFace")
        return dict(exists=obj is not None, valid=bool(obj and obj.Shape.isValid()), rows=rows,
                    type=obj.Shape.ShapeType if obj else None,
                    closed=bool(obj and obj.Shape.isClosed()))

    @step("polar_surface_and_reform")
    def _():
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.runCommand("PolarFill_PolarSurface")
        ps = doc.getObject("PolarSurface")
        FreeCADGui.Selection.addSelection(ps, "Face1")
        FreeCADGui.runCommand("PolarFill_ReformPolar")
        rf = doc.getObject("ReformedPolar")
        return dict(surface=bool(ps and ps.Shape.isValid()), reformed=bool(rf and rf.Shape.isValid()))

    @step("continuity_and_curvature")
    def _():
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(doc.getObject("PolarCap"))
        FreeCADGui.runCommand("PolarFill_Continuity")
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelection(doc.getObject("PolarCap"), "Face1")
        FreeCADGui.runCommand("PolarFill_CurvatureMap")
        cm = doc.getObject("CurvatureMap")
        return dict(exists=cm is not None, minimum=getattr(cm, "Minimum", None),
                    maximum=getattr(cm, "Maximum", None))

    @step("screenshot")
    def _():
        gdoc = FreeCADGui.ActiveDocument
        shown = {"Corner", "PolarCap", "CurvatureMap"}
        for o in doc.Objects:
            gdoc.getObject(o.Name).Visibility = o.Name in shown
        gdoc.getObject("CurvatureMap").Visibility = False
        view = gdoc.ActiveView
        view.viewIsometric()
        view.fitAll()
        FreeCADGui.updateGui()
        path = os.path.join(OUT, "polarcap.png")
        view.saveImage(path, 800, 600, "White")
        gdoc.getObject("PolarCap").Visibility = False
        gdoc.getObject("CurvatureMap").Visibility = True
        FreeCADGui.updateGui()
        path2 = os.path.join(OUT, "curvature_map.png")
        view.saveImage(path2, 800, 600, "White")
        return dict(path=path, size=os.path.getsize(path), size_map=os.path.getsize(path2))

    @step("save_reopen")
    def _():
        path = os.path.join(OUT, "guitest.FCStd")
        doc.saveAs(path)
        FreeCAD.closeDocument(doc.Name)
        d2 = FreeCAD.openDocument(path)
        for o in d2.Objects:
            o.touch()
        d2.recompute()
        names = ["PolarCap", "CoonsFill", "ReplaceFace", "PolarSurface"]
        return {n: bool(d2.getObject(n) and d2.getObject(n).Shape.isValid()
                        and "Invalid" not in d2.getObject(n).State) for n in names}


try:
    run()
except Exception:
    result["errors"].append(traceback.format_exc())
with open(os.path.join(OUT, "result.json"), "w") as fh:
    json.dump(result, fh, indent=1, default=str)
os._exit(0)
