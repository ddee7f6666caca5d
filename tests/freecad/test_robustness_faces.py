"""Robustness round 2 (issue 8): awkward-but-legal neighbour faces.

A table of holes whose neighbours are surfaces of revolution and extrusion,
offset surfaces, cylinders, cones, spheres, tori and B-spline sheets of
degree 9; holes cut by booleans (trimmed neighbours), holes across a periodic
seam and holes whose neighbours meet with a crease at a corner.  Each is
filled with "polar" and "coons" and checked by :func:`_robust_checks.check_fill`.
Cases that fail today are strict xfails with the measured figures, so a fix
shows up as an XPASS.
"""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402

import _hole_shapes as hs  # noqa: E402
import _robust_checks as rc  # noqa: E402
from bench import cases as bc  # noqa: E402

_CACHE = {}


def cached(key, make):
    if key not in _CACHE:
        _CACHE[key] = make()
    return _CACHE[key]


# -- the shapes ----------------------------------------------------------------------
def revolution_cap():
    """Solid of a revolved B-spline shoulder profile, its top plane cap removed:
    one closed edge on a SurfaceOfRevolution, starting on the revolution seam."""
    prof = Part.BSplineCurve()
    prof.interpolate([V(2, 0, 0), V(3, 0, 1.5), V(2.5, 0, 3), V(1.5, 0, 4)],
                     Tangents=[V(1, 0, 1), V(0, 0, 1), V(-0.5, 0, 1), V(-1, 0, 0.6)])
    wire = Part.Wire([Part.makeLine(V(0, 0, 0), V(2, 0, 0)), prof.toShape(),
                      Part.makeLine(V(1.5, 0, 4), V(0, 0, 4))])
    solid = Part.Solid(Part.Shell(wire.revolve(V(0, 0, 0), V(0, 0, 1), 360).Faces))
    return Part.Shell([f for f in solid.Faces
                       if not (isinstance(f.Surface, Part.Plane) and f.CenterOfMass.z > 3)])


def revolution_sheet_seam():
    """Revolved B-spline sheet (a vase) with a radial hole across its seam (+x)."""
    prof = Part.BSplineCurve()
    prof.interpolate([V(2, 0, 0), V(3, 0, 1.5), V(2.5, 0, 3), V(2.8, 0, 5)])
    vase = prof.toShape().revolve(V(0, 0, 0), V(0, 0, 1), 360)
    return Part.Shell(vase.cut(Part.makeCylinder(0.8, 6, V(0, 0, 2.5), V(1, 0, 0))).Faces)


def extrusion_sheet():
    """Extruded wavy B-spline curve (SurfaceOfExtrusion) with a square hole cut."""
    c = Part.BSplineCurve()
    c.interpolate([V(0, 0, 0), V(2, 0.8, 0), V(4, 0.1, 0), V(6, 0.9, 0), V(8, 0.3, 0)])
    sheet = c.toShape().extrude(V(0, 0, 6))
    return Part.Shell(sheet.cut(bc.polygon_prism(4, 1.2, V(4, -5, 3), V(0, 1, 0), 10,
                                                 0.3)).Faces)


def tube_end():
    """Closed periodic B-spline profile extruded, the end face removed: the
    neighbour's tangent planes are perpendicular to the hole's plane (a dome)."""
    cc = Part.BSplineCurve()
    cc.interpolate([V(2, 0, 0), V(0.3, 1.5, 0), V(-1.8, 0.4, 0), V(-1, -1.5, 0),
                    V(1, -1.2, 0)], PeriodicFlag=True)
    prism = Part.Face(Part.Wire(cc.toShape())).extrude(V(0, 0, 4))
    return Part.Shell([f for f in prism.Faces
                       if not (isinstance(f.Surface, Part.Plane) and f.CenterOfMass.z > 3.9)])


def offset_sheet():
    """Part.OffsetSurface of a gentle B-spline sheet with a triangular hole cut."""
    base = bc.grid_surface(lambda x, y: 0.04 * x * x - 0.03 * y * y + 0.02 * x * y,
                           half=5.0, n=6)
    face = Part.OffsetSurface(base, 0.3).toShape()
    return Part.Shell(face.cut(bc.polygon_prism(3, 1.5, V(0.3, 0.2, -10), V(0, 0, 1), 20,
                                                0.3)).Faces)


def _radial_hole(solid, kind, tool, radius=None):
    keep = [f for f in solid.cut(tool).Faces if type(f.Surface).__name__ == kind and
            (radius is None or abs(f.Surface.Radius - radius) < 1e-9)]
    return Part.Shell(keep)


def torus_hole():
    return _radial_hole(Part.makeTorus(5, 2), "Toroid",
                        Part.makeCylinder(1.0, 8, V(0, 0, 0), V(0, 1, 0)))


def torus_seam():
    """Radial hole on the torus' outer equator at +x: across both of its seams."""
    return _radial_hole(Part.makeTorus(5, 2), "Toroid",
                        Part.makeCylinder(1.0, 8, V(0, 0, 0), V(1, 0, 0)))


def cone_hole():
    return _radial_hole(Part.makeCone(4, 2, 6), "Cone",
                        Part.makeCylinder(1.0, 6, V(0, 0, 3), V(0, 1, 0)))


def cylinder_hole():
    return _radial_hole(Part.makeCylinder(3, 8), "Cylinder",
                        Part.makeCylinder(1.2, 5, V(0, 0, 4), V(0, 1, 0)), radius=3)


def cylinder_seam():
    """Radial hole across the cylinder's seam (+x): the loop is split into two edges."""
    return _radial_hole(Part.makeCylinder(3, 8), "Cylinder",
                        Part.makeCylinder(1.2, 5, V(0, 0, 4), V(1, 0, 0)), radius=3)


def sphere_4gon_seam():
    """Sphere with a square hole (hs.sphere_ngon_shell): one side split by the seam."""
    return hs.sphere_ngon_shell(4)


def capsule_junction():
    """Cylinder fused with a hemisphere, radial hole across the tangent junction:
    neighbours a cylinder and a sphere (trimmed by the boolean)."""
    cap = Part.makeCylinder(3, 5).fuse(Part.makeSphere(3, V(0, 0, 5))).removeSplitter()
    return bc.open_by_cut(cap, Part.makeCylinder(1.2, 6, V(0, 0, 5), V(0, 1, 0)))


def cylinder_revolution_cone():
    """Revolved profile line / B-spline / line (cylinder, SurfaceOfRevolution, cone)
    with a spherical bite: six sides on three face types, creased corners."""
    bs = Part.BSplineCurve()
    bs.interpolate([V(3, 0, 4), V(2.6, 0, 5.2), V(2, 0, 6)],
                   Tangents=[V(0, 0, 1), V(-0.5, 0, 1), V(-0.6, 0, 1)])
    t_end = bs.tangent(bs.LastParameter)[0]
    top = V(2, 0, 6) + t_end * (1.0 / -t_end.x)
    wire = Part.Wire([Part.makeLine(V(0, 0, 0), V(3, 0, 0)), Part.makeLine(V(3, 0, 0), V(3, 0, 4)),
                      bs.toShape(), Part.makeLine(V(2, 0, 6), top),
                      Part.makeLine(top, V(0, 0, top.z))])
    solid = Part.Solid(Part.Shell(wire.revolve(V(0, 0, 0), V(0, 0, 1), 360).Faces))
    return bc.open_by_cut(solid, Part.makeSphere(1.6, V(2.6, 0, 5.2)))


def degree9_cut():
    """Degree-9 x 9 random B-spline sheet with a square hole cut by a prism."""
    s9 = hs.random_bspline_surface(7, nu=11, nv=10, degree=(9, 9))
    return Part.Shell(s9.toShape().cut(bc.polygon_prism(4, 1.2, V(4, 3, -10), V(0, 0, 1), 20,
                                                        0.3)).Faces)


def degree9_iso():
    """The same sheet as 8 sewn sub-patches around a missing middle one: the hole's
    four edges are iso-curves of degree 9."""
    s9 = hs.random_bspline_surface(7, nu=11, nv=10, degree=(9, 9))
    us, vs = [0, 1.3, 2.6, 4], [0, 1.0, 2.1, 3]
    faces = [s9.toShape(us[i], us[i + 1], vs[j], vs[j + 1])
             for i in range(3) for j in range(3) if (i, j) != (1, 1)]
    shell = Part.Shell(faces)
    shell.sewShape()
    return shell


# -- the table -----------------------------------------------------------------------
def xfail(reason):
    return pytest.mark.xfail(strict=True, raises=rc.XFAIL_RAISES, reason=reason)


#: name: (builder, sides, neighbour types, {method: xfail reason or None})
CASES = {
    "revolution_cap": (revolution_cap, 1, {"SurfaceOfRevolution"}, {}),
    "revolution_sheet_seam": (revolution_sheet_seam, 2, {"SurfaceOfRevolution"}, {}),
    "extrusion_sheet": (extrusion_sheet, 4, {"SurfaceOfExtrusion"}, {}),
    "tube_end": (tube_end, 1, {"SurfaceOfExtrusion"}, {}),
    "offset_sheet": (offset_sheet, 3, {"OffsetSurface"}, {}),
    "torus": (torus_hole, 3, {"Toroid"}, {}),
    "torus_seam": (torus_seam, 4, {"Toroid"}, {}),
    "cone": (cone_hole, 1, {"Cone"}, {}),
    "cylinder": (cylinder_hole, 1, {"Cylinder"}, {}),
    "cylinder_seam": (cylinder_seam, 2, {"Cylinder"}, {}),
    "sphere_4gon_seam": (sphere_4gon_seam, 5, {"Sphere"}, {}),
    "capsule_junction": (capsule_junction, 3, {"Cylinder", "Sphere"}, {}),
    "cylinder_revolution_cone": (cylinder_revolution_cone, 6,
                                 {"Cylinder", "SurfaceOfRevolution", "Cone"}, {}),
    "degree9_cut": (degree9_cut, 4, {"BSplineSurface"}, {}),
    "degree9_iso": (degree9_iso, 4, {"BSplineSurface"}, {}),
}


def _params():
    out = []
    for name, (_, _, _, fails) in CASES.items():
        for method in ("polar", "coons"):
            marks = [xfail(f"{method}: {fails[method]}")] if fails.get(method) else []
            out.append(pytest.param(name, method, marks=marks, id=f"{name}-{method}"))
    return out


def hole_of(name):
    build, sides, kinds, _ = CASES[name]
    hole = cached(name, lambda: rc.inner_hole(build()))
    return hole, sides, kinds


@pytest.mark.parametrize("name", sorted(CASES))
def test_case_geometry_is_what_it_claims(name):
    """The table's holes really have those sides and neighbour types (guards the
    suite against a boolean that silently builds something else)."""
    hole, sides, kinds = hole_of(name)
    assert len(hole) == sides
    assert {type(f.Surface).__name__ for _, f in hole} == kinds


def fill_of(name, method):
    """The fill of a table hole (cached: the promise and fold tests share it)."""
    hole, _, _ = hole_of(name)
    return hole, cached((name, method), lambda: rc.fill_or_fail(hole, method))


@pytest.mark.parametrize("name, method", _params())
def test_fill_meets_issue8_promises(name, method):
    hole, r = fill_of(name, method)
    print(name, method, rc.check_fill(hole, r, method))


#: Fills that fold (report["fold"]["deg"] above PROMISE_FOLD_DEG: the normal turns by
#: ~180 degrees between neighbouring interior samples, S_u or S_v reverses across a
#: line), as measured when the fold metric was added; the report lists each as an
#: unmet "fold".  Strict: a fix shows as XPASS and the entry goes.
FOLDS = {}


def _fold_params():
    out = []
    for name in CASES:
        for method in ("polar", "coons"):
            why = FOLDS.get((name, method))
            marks = [pytest.mark.xfail(strict=True, reason=why)] if why else []
            out.append(pytest.param(name, method, marks=marks, id=f"{name}-{method}"))
    return out


@pytest.mark.parametrize("name, method", _fold_params())
def test_fill_does_not_fold(name, method):
    from freecad_polarfill.nurbs.tolerances import PROMISE_FOLD_DEG
    _, r = fill_of(name, method)
    fold = r.report["fold"]
    print(name, method, fold)
    assert fold["deg"] <= PROMISE_FOLD_DEG, fold
    assert "fold" not in [e["what"] for e in r.report["unmet"]]


def test_degree9_iso_boundary_is_degree_9():
    hole, _, _ = hole_of("degree9_iso")
    assert [e.Curve.Degree for e, _ in hole] == [9, 9, 9, 9]


def test_seam_cases_cross_a_seam():
    """Each seam case's loop touches the periodic surface's seam (u = 0 or period)."""
    for name in ("revolution_sheet_seam", "cylinder_seam", "torus_seam", "sphere_4gon_seam"):
        hole, _, _ = hole_of(name)
        us = []
        for e, f in hole:
            for vx in e.Vertexes:
                us.append(f.Surface.parameter(vx.Point)[0])
        period = f.Surface.UPeriod() if f.Surface.isUPeriodic() else None
        assert period is not None, name
        d = [min(abs(u) % period, period - abs(u) % period) for u in us]
        assert min(d) < 1e-6, (name, us)


def test_mixed_creased_hole_reports_its_corner_angles():
    """Cylinder / revolution / cone hole: the report lists one angle per corner and
    their max is the crease measured on the faces (here several degrees)."""
    hole, _, _ = hole_of("cylinder_revolution_cone")
    measured = rc.measured_corner_angle_max(hole)
    assert measured > 1.0
    r = rc.fill_or_fail(hole, "polar")
    assert len(r.report["corner_angles_deg"]) == 6
    assert r.report["corner_angle_max_deg"] == pytest.approx(measured, abs=0.05)
