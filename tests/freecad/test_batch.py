"""Batch mode (freecad_polarfill.batch): every hole of an FCStd / STEP file filled and reported."""
import json
import os
import sys

_LIB = "/usr/lib/freecad-python3/lib"
if _LIB not in sys.path:
    sys.path.append(_LIB)

import FreeCAD  # noqa: E402
import Part  # noqa: E402
import pytest  # noqa: E402

from freecad_polarfill import batch  # noqa: E402
from freecad_polarfill.errors import FillError  # noqa: E402

from _hole_shapes import fillet_corner_shell  # noqa: E402

FAST = ["--samples", "5"]


def _fcstd(path):
    """An FCStd with a 3-sided hole (fillet corner), a closed box and a feature using it."""
    doc = FreeCAD.newDocument("batch_in")
    corner = doc.addObject("Part::Feature", "Corner")
    corner.Shape = fillet_corner_shell()
    box = doc.addObject("Part::Box", "Box")
    box.Placement.Base = FreeCAD.Vector(20, 0, 0)
    moved = doc.addObject("Part::Feature", "Holder")   # no hole: a closed solid
    moved.Shape = Part.makeBox(1, 1, 1, FreeCAD.Vector(-5, 0, 0))
    doc.recompute()
    doc.saveAs(str(path))
    FreeCAD.closeDocument(doc.Name)


def _open(path):
    doc = FreeCAD.openDocument(str(path))
    out = {o.Label: o.Shape.copy() for o in doc.Objects if o.isDerivedFrom("Part::Feature")}
    FreeCAD.closeDocument(doc.Name)
    return out


def test_batch_fcstd_polar(tmp_path, capsys):
    src = tmp_path / "model.FCStd"
    _fcstd(src)
    out = tmp_path / "out"
    rc = batch.main([str(src), "--out", str(out)] + FAST)
    printed = capsys.readouterr().out
    assert rc == 0
    assert "[1/1] Corner hole 0 (3 edges): ok" in printed and "Box: 0 hole(s)" in printed
    data = json.loads((out / "model_report.json").read_text())
    assert len(data) == 1
    hole = data[0]
    assert (hole["source"], hole["edges"], hole["ok"], hole["faces"]) == ("Corner", 3, True, 1)
    assert hole["summary"]["g0_max"] < 1e-6 and hole["summary"]["g1_max_deg"] < 1e-3
    assert hole["summary"]["g2_max_rel"] < 1e-3 and hole["summary"]["min_weight"] > 0
    shapes = _open(out / "model_filled.FCStd")
    assert set(shapes) == {"Corner", "Box", "Holder", "Corner_fill0_polar"}
    fill = shapes["Corner_fill0_polar"]
    assert len(fill.Faces) == 1 and fill.isValid()
    assert isinstance(fill.Faces[0].Surface, Part.BSplineSurface)
    step = Part.Shape()
    step.read(str(out / "model_filled.step"))
    n_src = len(shapes["Corner"].Faces) + len(shapes["Box"].Faces) + len(shapes["Holder"].Faces)
    assert len(step.Faces) == n_src + 1
    # the fill is the corner's cap: it stays inside the filleted box [0, 10]^3
    bb = fill.BoundBox
    assert min(bb.XMin, bb.YMin, bb.ZMin) > 7.9 and max(bb.XMax, bb.YMax, bb.ZMax) < 10 + 1e-6
    text = (out / "model_report.txt").read_text()
    assert "| Corner | 0 | 3 | polar | yes |" in text


def test_batch_step_coons(tmp_path):
    src = tmp_path / "corner.step"
    fillet_corner_shell().exportStep(str(src))
    out = tmp_path / "o"
    rc = batch.main([str(src), "--method", "coons", "--out", str(out), "--no-step"] + FAST)
    assert rc == 0
    data = json.loads((out / "corner_report.json").read_text())
    assert [(d["edges"], d["ok"], d["faces"], d["method"]) for d in data] == [(3, True, 3, "coons")]
    assert data[0]["summary"]["g0_max"] < 1e-6 and data[0]["summary"]["g1_max_deg"] < 1.0
    assert not (out / "corner_filled.step").exists()
    shapes = _open(out / "corner_filled.FCStd")
    assert len(shapes["corner_fill0_coons"].Faces) == 3


def test_batch_failure_is_recorded_and_batch_continues(tmp_path, monkeypatch, capsys):
    src = tmp_path / "two.step"
    Part.Compound([fillet_corner_shell(),
                   fillet_corner_shell().translated(FreeCAD.Vector(30, 0, 0))]).exportStep(str(src))
    from freecad_polarfill import api
    real, calls = api.fill_hole, []

    def first_fails(hole, **kw):
        calls.append(len(hole))
        if len(calls) == 1:
            raise FillError("edge Edge1: injected failure")
        return real(hole, **kw)

    monkeypatch.setattr(api, "fill_hole", first_fails)
    out = tmp_path / "o"
    rc = batch.main([str(src), "--out", str(out), "--no-step"] + FAST)
    assert rc == 1 and calls == [3, 3]
    data = json.loads((out / "two_report.json").read_text())
    assert [d["ok"] for d in data] == [False, True]
    assert "injected failure" in data[0]["error"] and data[0]["faces"] == 0
    assert "FAILED: edge Edge1: injected failure" in capsys.readouterr().out


@pytest.mark.parametrize("name, body", [("missing.FCStd", None), ("model.obj", "v 0 0 0\n")])
def test_batch_bad_input(tmp_path, capsys, name, body):
    path = tmp_path / name
    if body is not None:
        path.write_text(body)
    assert batch.main([str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert name in err and (".FCStd" in err)
    assert not os.path.exists(tmp_path / "o")


def test_jsonable_numpy_and_nan():
    import numpy as np
    got = batch.jsonable({1e-2: np.array([1.5, 2.0]), "t": (np.float64(3.0), float("nan"))})
    assert json.loads(json.dumps(got)) == {"0.01": [1.5, 2.0], "t": [3.0, None]}
