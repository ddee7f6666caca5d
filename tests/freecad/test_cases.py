"""The benchmark hole cases (bench/cases.py) build valid shells with one hole.

For every case: the shell is valid, the edges bounding exactly one face
(counted with seams twice and degenerate edges ignored) form one closed loop,
that loop has the expected number of sides, and it agrees with OCC's own
free-bound analysis (``Shell.getFreeEdges``).
"""
import math
import os
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import pytest  # noqa: E402

import Part  # noqa: E402

from bench import cases  # noqa: E402

_CACHE = {}


def _all():
    if not _CACHE:
        _CACHE.update((c.name, c) for c in cases.all_cases())
    return _CACHE


def test_all_cases_have_distinct_names_and_expected_sides():
    names = list(_all())
    assert len(names) == len(set(names)) == 13
    assert set(names) == set(cases.EXPECTED_SIDES)


@pytest.mark.parametrize("name", sorted(cases.EXPECTED_SIDES))
def test_case_is_valid_shell_with_one_closed_free_loop(name):
    case = _all()[name]
    shape = case.shape
    assert shape.ShapeType == "Shell"
    assert shape.isValid()
    loops = cases.free_loops(shape)
    assert len(loops) == 1, f"{name}: {len(loops)} free-edge loops"
    loop = loops[0]
    assert cases.is_closed_loop(loop)
    print(f"{name}: {len(loop)} sides ({', '.join(cases.edge_kind(e) for e in loop)})")
    assert len(loop) == cases.EXPECTED_SIDES[name]
    occ_free = shape.getFreeEdges().Edges
    assert len(occ_free) == len(loop)
    # getFreeEdges returns copies: match by the middle point and the length
    for e in loop:
        mid = e.valueAt(sum(e.ParameterRange) / 2)
        assert any(f.distToShape(Part.Vertex(mid))[0] < 1e-7 and abs(f.Length - e.Length) < 1e-7
                   for f in occ_free), f"{name}: loop edge not among OCC's free edges"
    assert sum(e.Length for e in loop) == pytest.approx(sum(e.Length for e in occ_free), rel=1e-12)
    counts = [k for _, k in cases.edge_face_counts(shape)]
    assert set(counts) <= {1, 2}, f"{name}: an edge bounds more than two face sides"


def test_sides_of_regular_sphere_holes_are_equal_small_circle_arcs():
    radius, hole = 10.0, 4.0
    for n in range(3, 9):
        loop = cases.free_loops(_all()[f"sphere_{n}gon"].shape)[0]
        d = hole * math.cos(math.pi / n)                   # plane distance from the axis
        circle_r = math.sqrt(radius ** 2 - d ** 2)         # small circle radius
        for e in loop:
            assert isinstance(e.Curve, Part.Circle)
            assert e.Curve.Radius == pytest.approx(circle_r, rel=1e-9)
        lengths = [e.Length for e in loop]
        assert max(lengths) - min(lengths) < 1e-9 * max(lengths)
        angles = cases.corner_angles(loop)
        assert max(angles) - min(angles) < 1e-6


def test_box_corner_hole_is_three_quarter_circles_at_right_angles():
    case = _all()["box_corner"]
    loop = cases.free_loops(case.shape)[0]
    assert [e.Length for e in loop] == pytest.approx([math.pi / 2 * 3.0] * 3, rel=1e-9)
    assert cases.corner_angles(loop) == pytest.approx([90.0] * 3, abs=1e-6)
    truth = case.truth
    assert isinstance(truth, Part.Sphere) and truth.Radius == pytest.approx(3.0)
    for e in loop:
        for p in e.discretize(7):
            assert abs(p.distanceToPoint(truth.Center) - 3.0) < 1e-9


def test_setback_hole_alternates_arcs_and_lines_with_135_degree_corners():
    loop = cases.free_loops(_all()["cylinders_setback"].shape)[0]
    kinds = [cases.edge_kind(e) for e in Part.Wire(loop).OrderedEdges]
    assert sorted(kinds) == ["Circle"] * 3 + ["Line"] * 3
    assert all(kinds[k] != kinds[(k + 1) % 6] for k in range(6))
    assert cases.corner_angles(loop) == pytest.approx([135.0] * 6, abs=1e-6)


def test_conic_hole_sides_are_ellipse_arcs_on_the_cylinder():
    case = _all()["conic_hole"]
    loop = cases.free_loops(case.shape)[0]
    assert all(isinstance(e.Curve, Part.Ellipse) for e in loop)
    r = case.truth.Radius
    for e in loop:
        for p in e.discretize(9):
            assert math.hypot(p.x, p.y) == pytest.approx(r, rel=1e-9)
        # plane at 45 degrees to the cylinder axis: axes r and r*sqrt(2)
        assert e.Curve.MajorRadius == pytest.approx(r * math.sqrt(2.0), rel=1e-9)
        assert e.Curve.MinorRadius == pytest.approx(r, rel=1e-9)


@pytest.mark.parametrize("name", ["saddle_hole", "bumpy_hole", "ellipsoid_hole"])
def test_freeform_hole_boundary_lies_on_its_truth_surface(name):
    case = _all()[name]
    loop = cases.free_loops(case.shape)[0]
    face = Part.Face(case.truth)
    worst = max(face.distToShape(Part.Vertex(p))[0] for e in loop for p in e.discretize(12))
    assert worst < 1e-4, f"{name}: hole boundary {worst:.2e} off the truth surface"
    if name == "ellipsoid_hole":
        assert case.truth.isURational() and case.truth.isVRational()
        for e in loop:
            for p in e.discretize(12):
                assert (p.x / 12) ** 2 + (p.y / 8) ** 2 + (p.z / 6) ** 2 == pytest.approx(1.0, abs=1e-6)
