"""Robustness (issue 8): bad input, awkward geometry, scale.

* A table of bad inputs through the public API: each raises PolarFillError
  whose message names the edge, face, method or option and says what to do;
  through ``features.make_fill`` inside a transaction the document keeps its
  objects.
* Awkward but legal holes (a chamfered box corner whose neighbours meet at
  90 degrees, a very short edge, 1e-3 and 1e4 scale, 12 sides, a hole across
  a sphere's seam) get a valid fill and a report of what could not be met.
"""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402  (FreeCAD before Part, or Part's import crashes)
import Part  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402

from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.errors import PolarFillError  # noqa: E402
from freecad_polarfill.freecad import features  # noqa: E402

import _hole_shapes as hs  # noqa: E402
from bench import cases as bench_cases  # noqa: E402

SAMPLES = 15          # metric samples per edge: enough for the figures, keeps the suite fast
_CACHE = {}


def cached(key, make):
    if key not in _CACHE:
        _CACHE[key] = make()
    return _CACHE[key]


def fillet_shell():
    return cached("fillet", hs.fillet_corner_shell)


def fillet_hole():
    return cached("fillet_hole", lambda: api.find_holes(fillet_shell())[0])


def inner_hole(shape):
    """The hole with the smallest bounding box (not the sheet's outer boundary)."""
    holes = api.find_holes(shape)
    return min(holes, key=lambda h: Part.Compound([e for e, _ in h]).BoundBox.DiagonalLength)


def chamfer_shell(size=10.0, cut=3.0):
    """Box with one corner cut off by a plane, the triangular chamfer face removed."""
    box = Part.makeBox(size, size, size)
    tool = bench_cases.half_space(V(size - cut, size, size), V(1, 1, 1), 4 * size)
    return bench_cases.open_by_cut(box, tool)


def plate_with_polygon(n, short=None, radius=2.0):
    """10 x 10 plane plate with a regular n-gon hole; ``short`` adds a vertex that
    splits off a side of relative length ``short``."""
    plate = Part.makePlane(10, 10, V(-5, -5, 0))
    ang = 0.3 + 2 * np.pi * np.arange(n) / n
    pts = [V(radius * np.cos(a), radius * np.sin(a), -1) for a in ang]
    if short:
        pts.insert(1, pts[0] + (pts[1] - pts[0]) * short)
    prism = Part.Face(Part.makePolygon(pts + pts[:1])).extrude(V(0, 0, 2))
    return Part.Shell(plate.cut(prism).Faces)


def scaled(shape, s):
    """A copy scaled by ``s`` about the origin (a similarity: face types are kept)."""
    out = shape.copy()
    out.scale(s, V(0, 0, 0))
    return out


# -- bad input ------------------------------------------------------------------------
def _swap_face(hole):
    (e0, _), (_, f1) = hole[0], hole[1]
    return [(e0, f1)] + list(hole[1:])


def _far_face(hole):
    other = api.find_holes(hs.sphere_ngon_shell(4))[0]
    return [(hole[0][0], other[0][1])] + list(hole[1:])


BAD_HOLES = {
    # case: (hole builder, words of which one must be in the message)
    "empty hole": (lambda h: [], ["empty", "edge"]),
    "None": (lambda h: None, ["empty"]),
    "open loop": (lambda h: list(h[:-1]), ["not closed", "edge"]),
    "edge not on its face": (_swap_face, ["edge 1", "face"]),
    "face far from edge": (_far_face, ["edge 1", "face"]),
    "duplicate edge": (lambda h: list(h) + [h[0]], ["twice"]),
    "null face": (lambda h: [(h[0][0], Part.Face())] + list(h[1:]), ["item 1", "face"]),
    "null edge": (lambda h: [(Part.Edge(), h[0][1])] + list(h[1:]), ["item 1", "edge"]),
    "vertex for edge": (lambda h: [(Part.Vertex(0, 0, 0), h[0][1])] + list(h[1:]),
                        ["item 1", "edge"]),
    "not pairs": (lambda h: [1, 2, 3], ["item 1", "edge"]),
}


def assert_polarfill_error(fn, words):
    """``fn()`` raises PolarFillError (only) with one of ``words`` in its message."""
    try:
        fn()
    except PolarFillError as exc:
        msg = str(exc)
        assert any(w.lower() in msg.lower() for w in words), msg
        assert len(msg) > 30, f"message too terse to say what to do: {msg!r}"
        return msg
    except Exception as exc:  # noqa: BLE001 - the point of the test
        pytest.fail(f"{type(exc).__name__} escaped instead of PolarFillError: {exc}")
    pytest.fail("bad input was accepted")


@pytest.mark.parametrize("method", ["polar", "coons"])
@pytest.mark.parametrize("case", sorted(BAD_HOLES))
def test_bad_hole_raises_polarfill_error_naming_it(case, method):
    build, words = BAD_HOLES[case]
    hole = build(fillet_hole())
    msg = assert_polarfill_error(lambda: api.fill_hole(hole, method=method, samples=SAMPLES),
                                 words)
    if "edge" in words[-1] and case not in ("empty hole", "None"):
        assert "edge" in msg.lower() or "face" in msg.lower()


BAD_CALLS = {
    "face name that does not exist": (lambda s, h: api.hole_from_faces(s, ["Face99"]),
                                      ["Face99"]),
    "face name (hole_from_face)": (lambda s, h: api.hole_from_face(s, "Face42"), ["Face42"]),
    "edge name given as a face": (lambda s, h: api.hole_from_faces(s, ["Edge1"]), ["Edge1"]),
    "faces with no hole next to them": (
        lambda s, h: api.hole_from_faces(Part.makeBox(1, 2, 3), ["Face1"]), ["Face1"]),
    "unknown method": (lambda s, h: api.fill_hole(h, method="magic"), ["magic"]),
    "unknown option (polar)": (lambda s, h: api.fill_hole(h, method="polar", bogus=1),
                               ["bogus"]),
    "continuity 3": (lambda s, h: api.fill_hole(h, continuity=3), ["continuity"]),
    "negative fit_rtol": (lambda s, h: api.fill_hole(h, fit_rtol=-1.0), ["fit_rtol"]),
    "radial degree too low": (lambda s, h: api.fill_hole(h, radial_degree=2, samples=SAMPLES),
                              ["radial"]),
    "reform a non-B-spline": (lambda s, h: api.reform_polar_g2(Part.Plane()), ["B-spline"]),
    "polar surface, zero radius": (
        lambda s, h: api.make_polar_surface((0, 0, 0), (0, 0, 1), 0.0, 0.1, 0.1), ["radius"]),
}


@pytest.mark.parametrize("case", sorted(BAD_CALLS))
def test_bad_call_raises_polarfill_error_naming_it(case):
    call, words = BAD_CALLS[case]
    assert_polarfill_error(lambda: call(fillet_shell(), fillet_hole()), words)


def test_unknown_option_for_coons_is_rejected():
    assert_polarfill_error(lambda: api.fill_hole(fillet_hole(), method="coons", bogus=1,
                                                 samples=SAMPLES), ["bogus"])


def test_surface_occ_cannot_evaluate_raises_polarfill_error():
    """A neighbour face whose surface is degenerate (all poles on one point)."""
    hole = fillet_hole()
    bs = Part.BSplineSurface()
    p = V(10, 10, 10)
    bs.buildFromPolesMultsKnots([[p, p], [p, p]], [2, 2], [2, 2], [0, 1], [0, 1],
                                False, False, 1, 1)
    bad = [(hole[0][0], bs.toShape())] + list(hole[1:])
    assert_polarfill_error(lambda: api.fill_hole(bad, samples=SAMPLES), ["edge", "face"])


# -- the document stays as it was ------------------------------------------------------
@pytest.fixture
def doc():
    d = FreeCAD.newDocument("PolarFillRobustness")
    obj = d.addObject("Part::Feature", "Shell")
    obj.Shape = fillet_shell()
    box = d.addObject("Part::Feature", "Box")
    box.Shape = Part.makeBox(2, 2, 2)
    d.recompute()
    yield d
    FreeCAD.closeDocument(d.Name)


DOC_CASES = {
    "no sources": (lambda d: [], {}),
    "face name that does not exist": (lambda d: [(d.getObject("Shell"), ["Face99"])], {}),
    "faces with no hole next to them": (lambda d: [(d.getObject("Box"), ["Face1"])], {}),
    "faces and edges mixed": (lambda d: [(d.getObject("Shell"), ["Face1", "Edge1"])], {}),
    "two objects": (lambda d: [(d.getObject("Shell"), ["Face1"]),
                               (d.getObject("Box"), ["Face1"])], {}),
    "unknown method": (lambda d: [(d.getObject("Shell"), [])], {"method": "magic"}),
    "unknown option": (lambda d: [(d.getObject("Shell"), [])], {"bogus": 3}),
}


@pytest.mark.parametrize("case", sorted(DOC_CASES))
def test_make_fill_on_bad_input_leaves_document_unchanged(doc, case):
    sources, kwargs = DOC_CASES[case]
    before = sorted(o.Name for o in doc.Objects)
    doc.openTransaction("PolarFill robustness")
    try:
        with pytest.raises(PolarFillError) as info:
            features.make_fill(sources(doc), doc=doc, **kwargs)
    finally:
        doc.abortTransaction()
    assert sorted(o.Name for o in doc.Objects) == before
    assert len(str(info.value)) > 20
    assert doc.getObject("Shell").Shape.isValid()


# -- awkward but legal -----------------------------------------------------------------
def fill(shape_key, make_shape, method, **kw):
    def run():
        hole = inner_hole(cached(shape_key, make_shape))
        return hole, api.fill_hole(hole, method=method, samples=SAMPLES, **kw)
    return cached((shape_key, method, tuple(sorted(kw.items()))), run)


def assert_valid_fill(r, g0_rel=1e-6):
    rep = r.report
    assert r.faces and all(f.isValid() for f in r.faces)
    assert rep["min_weight"] > 0
    assert rep["g0_max"] <= g0_rel * rep["size"], rep["g0_max"]


@pytest.mark.parametrize("method", ["polar", "coons"])
def test_chamfered_box_corner_fills_and_reports_the_corner_angle(method):
    hole, r = fill("chamfer", chamfer_shell, method)
    assert len(hole) == 3
    assert_valid_fill(r)
    # neighbours (box faces) meet at 90 degrees at every corner: G1 impossible there,
    # and the report says so
    assert r.report["corner_angle_max_deg"] == pytest.approx(90.0, abs=1e-6)
    assert len(r.report["corner_angles_deg"]) == 3


@pytest.mark.parametrize("method", ["polar", "coons"])
def test_very_short_edge(method):
    hole, r = fill("short", lambda: plate_with_polygon(5, short=0.01), method)
    assert len(hole) == 6
    lengths = sorted(e.Length for e, _ in hole)
    assert lengths[0] < 0.02 * lengths[-1]
    assert_valid_fill(r)
    assert r.report["g1_max_deg"] <= 0.5


@pytest.mark.parametrize("method", ["polar", "coons"])
def test_twelve_sides(method):
    hole, r = fill("plate12", lambda: plate_with_polygon(12), method)
    assert len(hole) == 12
    assert_valid_fill(r)
    assert r.report["g1_max_deg"] <= 0.5


def test_hole_across_sphere_seam_polar():
    """The round hole of a sphere cap runs across the sphere's periodic seam."""
    hole, r = fill("sphcap", hs.sphere_cap_shell, "polar")
    assert_valid_fill(r, g0_rel=1e-5)
    assert r.report["g1_max_deg"] <= 0.05


@pytest.mark.parametrize("scale", [1e-3, 1e4])
def test_scale_keeps_relative_figures_polar(scale):
    _, ref = fill("fillet@1", fillet_shell, "polar")
    _, r = fill(f"fillet@{scale}", lambda: scaled(fillet_shell(), scale), "polar")
    assert_scale_invariant(ref.report, r.report, scale)


@pytest.mark.parametrize("scale", [1e-3, 1e4])
def test_scale_keeps_relative_figures_coons(scale):
    _, ref = fill("fillet@1", fillet_shell, "coons")
    _, r = fill(f"fillet@{scale}", lambda: scaled(fillet_shell(), scale), "coons")
    assert_scale_invariant(ref.report, r.report, scale)


def assert_scale_invariant(ref, rep, scale):
    assert rep["size"] == pytest.approx(ref["size"] * scale, rel=1e-9)
    # G0 relative to the size, G1 in degrees, G2 relative: as at scale 1 (to noise)
    assert rep["g0_max"] / rep["size"] <= max(10 * ref["g0_max"] / ref["size"], 1e-12)
    # (figures below 1e-4 are round-off and may differ between scales)
    assert rep["g1_max_deg"] == pytest.approx(ref["g1_max_deg"], rel=1e-2, abs=1e-4)
    assert rep["g2_max_rel"] == pytest.approx(ref["g2_max_rel"], rel=1e-2, abs=1e-4)
    assert rep["min_weight"] > 0
