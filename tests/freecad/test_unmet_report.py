"""Issue 8, "a report that says what could not be met": report["unmet"] of real fills,
the features' Unmet property and Report-view warning, and the GUI text."""
import os
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)
HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)

import FreeCAD  # noqa: E402  (FreeCAD before Part)
import Part  # noqa: E402
import pytest  # noqa: E402

from bench import cases as bench_cases  # noqa: E402
from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.freecad import features  # noqa: E402
from test_robustness import chamfer_shell  # noqa: E402

_CACHE = {}


def _fill(name, method):
    key = (name, method)
    if key not in _CACHE:
        shape = chamfer_shell() if name == "chamfer" else bench_cases.sphere_ngon(5).shape
        hole = api.find_holes(shape)[0]
        _CACHE[key] = hole, api.fill_hole(hole, method=method)
    return _CACHE[key]


@pytest.mark.parametrize("method", ["polar", "coons"])
def test_a_smooth_hole_meets_every_promise(method):
    _, r = _fill("sphere", method)
    assert r.report["unmet"] == []
    assert r.report["promised"]["g1_deg"] == (0.002 if method == "polar" else 0.1)


@pytest.mark.parametrize("method", ["polar", "coons"])
def test_the_chamfered_corner_names_its_three_creases(method):
    """Box faces meet at 90 degrees at each corner of the chamfer hole: three corner
    entries, each named after its two edges, with the measured angle."""
    hole, r = _fill("chamfer", method)
    corners = [e for e in r.report["unmet"] if e["what"] == "corner"]
    assert len(corners) == 3
    names = {p.edge_name for p in hole}
    for e in corners:
        assert e["value"] == pytest.approx(90.0, abs=1e-6)
        assert sum(n in e["where"] for n in names) == 2, e["where"]
    g1 = [e for e in r.report["unmet"] if e["what"] == "G1"]
    for e in g1:                               # any G1 shortfall is blamed on a crease
        assert e["where"] in names and "next to" in e["text"]
        assert e["value"] == pytest.approx(
            next(x["g1_max_deg"] for x, p in zip(r.report["edges"], hole)
                 if p.edge_name == e["where"]))


@pytest.fixture
def doc():
    d = FreeCAD.newDocument("UnmetTest")
    name = d.Name
    yield d
    if name in FreeCAD.listDocuments():
        FreeCAD.closeDocument(name)


def test_the_feature_lists_what_was_not_met_and_keeps_it_on_reopen(doc, tmp_path):
    base = doc.addObject("Part::Feature", "Chamfered")
    base.Shape = chamfer_shell()
    doc.recompute()
    faces = sorted({p.face_name for p in api.find_holes(base.Shape)[0]})
    fill = features.make_fill([(base, faces)], method="coons", doc=doc)
    report = features.report_of(fill)
    assert list(fill.Unmet) == [e["text"] for e in report["unmet"]]
    assert len(fill.Unmet) >= 3 and all("90 deg" in t for t in fill.Unmet[:3])
    # a document saved before the property existed gets it on restore
    fill.removeProperty("Unmet")
    fill.Proxy.onDocumentRestored(fill)
    assert "Unmet" in fill.PropertiesList
    doc.recompute()
    path, name = str(tmp_path / "unmet.FCStd"), fill.Name
    doc.saveAs(path)
    FreeCAD.closeDocument(doc.Name)
    again = FreeCAD.openDocument(path)
    try:
        obj = again.getObject(name)
        assert list(obj.Unmet) == [e["text"] for e in report["unmet"]]
    finally:
        FreeCAD.closeDocument(again.Name)


def test_the_continuity_text_ends_with_the_unmet_lines():
    from freecad_polarfill.freecad.report_text import format_report
    _, r = _fill("chamfer", "polar")
    text = format_report("Cap", r.report)
    assert "not met:" in text and text.count("90 deg") == 3
    _, ok = _fill("sphere", "polar")
    assert format_report("Cap", ok.report).endswith("every promise met")
