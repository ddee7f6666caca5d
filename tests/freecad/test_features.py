"""Parametric features headless: recompute on input change, undo, save/reopen, clean failure."""
import os
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import FreeCAD  # noqa: E402  (FreeCAD before Part)
import Part  # noqa: E402
import pytest  # noqa: E402

from freecad_polarfill.errors import PolarFillError  # noqa: E402
from freecad_polarfill.freecad import features  # noqa: E402


def corner_shell(radius):
    """Box corner with three fillets of ``radius``, the corner face removed."""
    fil, name = filleted_box(radius)
    return Part.Shell([f for i, f in enumerate(fil.Faces) if f"Face{i + 1}" != name])


def hole_faces(shape):
    return [f"Face{i + 1}" for i, f in enumerate(shape.Faces)
            if any(len(shape.ancestorsOfType(e, Part.Face)) == 1 for e in f.Edges)]


@pytest.fixture
def doc():
    d = FreeCAD.newDocument("FeatTest")
    d.UndoMode = 1
    name = d.Name
    yield d
    if name in FreeCAD.listDocuments():
        FreeCAD.closeDocument(name)


def test_fill_follows_its_input(doc):
    base = doc.addObject("Part::Feature", "Corner")
    base.Shape = corner_shell(2.0)
    doc.recompute()
    cap = features.make_fill([(base, hole_faces(base.Shape)[:1])], method="polar", doc=doc)
    box0 = cap.Shape.BoundBox
    assert cap.Shape.isValid() and cap.G1MaxDeg < 0.002 and cap.G0Max < 1e-6
    base.Shape = corner_shell(3.0)          # the designer changes the fillet radius
    doc.recompute()
    box1 = cap.Shape.BoundBox
    assert "Invalid" not in cap.State and cap.Shape.isValid()
    assert box1.XMin < box0.XMin - 0.5      # the cap grew with the fillets
    assert cap.G1MaxDeg < 0.002 and cap.G0Max < 1e-6


def test_creation_is_one_undo_step(doc):
    base = doc.addObject("Part::Feature", "Corner")
    base.Shape = corner_shell(2.0)
    doc.recompute()
    n0 = len(doc.Objects)
    doc.openTransaction("Coons fill")
    features.make_fill([(base, hole_faces(base.Shape))], method="coons", doc=doc)
    doc.commitTransaction()
    assert len(doc.Objects) == n0 + 1
    doc.undo()
    assert len(doc.Objects) == n0
    doc.redo()
    assert len(doc.Objects) == n0 + 1


def test_failure_leaves_document_unchanged(doc):
    base = doc.addObject("Part::Feature", "Box")
    base.Shape = Part.makeBox(1, 1, 1)          # closed: no hole anywhere
    doc.recompute()
    names = [o.Name for o in doc.Objects]
    with pytest.raises(PolarFillError, match="Face1"):
        features.make_fill([(base, ["Face1"])], doc=doc)
    assert [o.Name for o in doc.Objects] == names


def test_saved_document_reopens_and_recomputes(doc, tmp_path):
    base = doc.addObject("Part::Feature", "Corner")
    base.Shape = corner_shell(2.0)
    doc.recompute()
    cap = features.make_fill([(base, hole_faces(base.Shape))], method="polar", doc=doc)
    g1 = cap.G1MaxDeg
    path = os.path.join(str(tmp_path), "feat.FCStd")
    name = cap.Name
    doc.saveAs(path)
    FreeCAD.closeDocument(doc.Name)
    d2 = FreeCAD.openDocument(path)
    try:
        cap2 = d2.getObject(name)
        assert cap2.Proxy is not None and cap2.Method == "polar"
        cap2.touch()
        d2.recompute()
        assert "Invalid" not in cap2.State and cap2.Shape.isValid()
        assert abs(cap2.G1MaxDeg - g1) <= 1e-9 + 1e-6 * g1
    finally:
        FreeCAD.closeDocument(d2.Name)


def filleted_box(radius=2.0):
    """Closed box with three fillets at one corner, and the name of its spherical corner face."""
    box = Part.makeBox(10, 10, 10)
    c = FreeCAD.Vector(10, 10, 10)
    fil = box.makeFillet(radius, [e for e in box.Edges
                                  if any(v.Point.isEqual(c, 1e-9) for v in e.Vertexes)])
    idx = [i for i, f in enumerate(fil.Faces)
           if all((v.Point - c).Length < 1.8 * radius for v in f.Vertexes)][0]
    return fil, f"Face{idx + 1}"


def test_replace_face_gives_a_closed_solid_and_a_report(doc):
    solid, name = filleted_box()
    base = doc.addObject("Part::Feature", "FilletedBox")
    base.Shape = solid
    doc.recompute()
    obj = features.make_replace_face(base, name, doc=doc, radial_degree=6)
    assert type(obj.Proxy).__name__ == "ReplaceFaceFeature" and obj.Proxy.Type == \
        "PolarFill::ReplaceFace"
    assert obj.Shape.ShapeType == "Solid" and obj.Shape.isValid() and obj.Shape.isClosed()
    assert len(obj.Shape.Faces) == len(solid.Faces)     # one face out, one cap in
    assert abs(obj.Shape.Volume - solid.Volume) < 1e-3 * solid.Volume
    rep = features.report_of(obj)
    assert obj.G1MaxDeg == rep["g1_max_deg"] and 0 <= obj.G1MaxDeg < 0.01
    assert obj.G0Max == rep["g0_max"] and obj.G0Max < 1e-6 and obj.MinWeight > 0


def test_replace_face_of_an_edge_fails_cleanly(doc):
    solid, _ = filleted_box()
    base = doc.addObject("Part::Feature", "FilletedBox")
    base.Shape = solid
    doc.recompute()
    names = [o.Name for o in doc.Objects]
    with pytest.raises(PolarFillError, match="select a face"):
        features.make_replace_face(base, "Edge1", doc=doc)
    assert [o.Name for o in doc.Objects] == names
