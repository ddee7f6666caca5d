"""API of the polar surfaces: make_polar_surface and reform_polar_g2 on Part objects."""
import sys
if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

Part = pytest.importorskip("Part")
import FreeCAD  # noqa: E402

from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.errors import PolarFillError  # noqa: E402


def test_make_and_reform_polar_surface():
    s = api.make_polar_surface(FreeCAD.Vector(1, 2, 3), FreeCAD.Vector(0, 0, 1), 2.0,
                               0.5, -0.25, direction=FreeCAD.Vector(1, 0, 0))
    assert isinstance(s, Part.BSplineSurface)
    assert s.toShape().isValid()
    p = s.value(0.3, 0.0)
    assert (p - FreeCAD.Vector(1, 2, 3)).Length < 1e-12
    k = s.curvature(0.1, 1e-3, "Max"), s.curvature(0.1, 1e-3, "Min")
    assert np.allclose(sorted(np.abs(k)), [0.25, 0.5], atol=5e-3)
    r = api.reform_polar_g2(s, keep_control_points=True)
    assert r.NbUPoles == s.NbUPoles and r.NbVPoles == s.NbVPoles
    assert (r.value(0.7, 0.5) - s.value(0.7, 0.5)).Length < 1e-9   # already G2: unchanged


def test_bad_input():
    with pytest.raises(PolarFillError):
        api.reform_polar_g2("not a surface")
    with pytest.raises(PolarFillError):
        api.make_polar_surface((0, 0, 0), (0, 0, 1), -1.0, 0.1, 0.1)


def _inner_hole(shape):
    holes = api.find_holes(shape)
    return min(holes, key=lambda h: Part.Compound([e for e, _ in h]).BoundBox.DiagonalLength)


def test_twelve_gon_in_bspline_sheet():
    """Robustness issue: a 12-gon cut in a random B-spline sheet (reported g1 167 deg, 88 s)."""
    import os
    sys.path.insert(0, os.path.dirname(__file__))
    import _hole_shapes as hs
    hole = _inner_hole(hs.bspline_ngon_shell(12, seed=3))
    assert len(hole) == 12
    r = api.fill_hole(hole, method="polar", samples=21)
    rep = r.report
    assert all(f.isValid() for f in r.faces) and rep["min_weight"] > 0
    assert rep["g0_max"] <= 1e-6 * rep["size"] and rep["g1_max_deg"] <= 0.002
    assert rep["g2_mid80_max_rel"] <= 1e-3
    assert rep["seconds"] < 5.0


def test_transform_geometry_scale_keeps_relative_figures():
    """Robustness issue: a shape scaled by 1e4 with transformGeometry (every face a
    B-spline) must give the figures of the same shape scaled by ~1."""
    box = Part.makeBox(10, 10, 10)
    corner = FreeCAD.Vector(10, 10, 10)
    edges = [e for e in box.Edges if any((v.Point - corner).Length < 1e-9 for v in e.Vertexes)]
    solid = box.makeFillet(2.0, edges)
    shell = Part.Shell([f for f in solid.Faces if not isinstance(f.Surface, Part.Sphere)])
    reps = []
    for s in (1.0001, 1e4):
        m = FreeCAD.Matrix()
        m.scale(s, s, s)
        scaled = shell.transformGeometry(m)
        assert all(type(f.Surface).__name__ == "BSplineSurface" for f in scaled.Faces)
        reps.append(api.fill_hole(_inner_hole(scaled), method="polar", samples=21).report)
    ref, big = reps
    assert big["size"] == pytest.approx(ref["size"] * 1e4 / 1.0001, rel=1e-9)
    assert big["g0_max"] / big["size"] <= max(10 * ref["g0_max"] / ref["size"], 1e-12)
    assert big["g1_max_deg"] == pytest.approx(ref["g1_max_deg"], rel=1e-2, abs=1e-5)
    assert big["g2_max_rel"] == pytest.approx(ref["g2_max_rel"], rel=1e-2, abs=1e-5)
    assert big["g1_max_deg"] <= 0.002 and big["g2_mid80_max_rel"] <= 1e-3
    assert big["control_points"] == ref["control_points"]
