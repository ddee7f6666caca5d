"""api.fill_hole(hole, method="coons" | "piegl") on Part shells with rational boundaries."""
import sys
if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")
import os  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

Part = pytest.importorskip("Part")

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _hole_shapes import fillet_corner_shell, sphere_ngon_shell  # noqa: E402

from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.errors import PolarFillError  # noqa: E402

_CACHE = {}


def _shell(name):
    if name not in _CACHE:
        _CACHE[name] = {"box": lambda: fillet_corner_shell(),
                        "sphere5": lambda: sphere_ngon_shell(5)}[name]()
    return _CACHE[name]


def _size(shape):
    b = shape.BoundBox
    return float(np.linalg.norm([b.XLength, b.YLength, b.ZLength]))


@pytest.mark.parametrize("name,eps", [("box", 1.0), ("box", 0.01), ("sphere5", 0.1)])
def test_coons_fill_through_api(name, eps):
    shell = _shell(name)
    (hole,) = api.find_holes(shell)
    r = api.fill_hole(hole, method="coons", angular_tolerance=eps)
    rep = r.report
    # one patch per corner; sides split by a seam (flat corners) are joined first
    assert len(r.faces) == rep["sides"] == len(r.surfaces) <= len(hole)
    assert rep["sides"] == {"box": 3, "sphere5": 5}[name]
    size = _size(shell)
    assert rep["g0_max"] <= 1e-8 * size                # exact on the rational arcs
    assert rep["g1_max_deg"] <= eps
    assert rep["g1_inner_max_deg"] <= eps
    assert rep["min_weight"] > 0
    for s, f in zip(r.surfaces, r.faces):
        assert isinstance(s, Part.BSplineSurface) and f.isValid()
        assert min(min(row) for row in s.getWeights()) > 0
        assert s.isURational() or s.isVRational()
    assert len(rep["degrees"]) == len(rep["control_points"]) == rep["sides"]
    # the patches sew with the neighbours into one valid closed-up shell
    sewn = Part.Shell(list(shell.Faces) + list(r.faces))
    sewn.sewShape()
    assert sewn.isValid()
    assert len(sewn.Faces) == len(shell.Faces) + len(r.faces)


def test_knots_reported_per_epsilon_and_piegl_gap():
    (hole,) = api.find_holes(_shell("box"))
    knots = [api.fill_hole(hole, method="coons", angular_tolerance=e).report[
        "knots_inserted_total"] for e in (1.0, 0.01)]
    assert knots[1] > knots[0]
    p = api.fill_hole(hole, method="piegl", angular_tolerance=0.1).report
    assert p["g0_max"] > 1e-4 * _size(_shell("box"))    # all weights 1: a gap (Yang Fig. 13)


def test_bad_option_is_a_polarfill_error():
    (hole,) = api.find_holes(_shell("box"))
    with pytest.raises(PolarFillError, match="angular_tolerance"):
        api.fill_hole(hole, method="coons", angular_tolerance=-1.0)


def test_random_sheet_corner_with_a_fast_turning_jet():
    """Regression: a 4-gon in random_bspline_surface(1) whose fitted cross derivative turns
    fast at one corner (end derivative ~60x the other field's); the plain twist mean
    folded the patch there (API g0 4.6e-4, g1 4.9 deg)."""
    import _hole_shapes as hs
    from FreeCAD import Vector as V
    prism = hs.polygon_prism(4, 1.2, -10.0, 20.0, phase=1.017)
    prism.translate(V(3.249, 3.205, 0))
    shell = Part.Shell(hs.random_bspline_surface(1).toShape().cut(prism).Faces)
    hole = min(api.find_holes(shell),
               key=lambda h: Part.Compound([e for e, _ in h]).BoundBox.DiagonalLength)
    r = api.fill_hole(hole, method="coons", angular_tolerance=0.1, samples=31)
    rep = r.report
    assert rep["g0_max"] <= 1e-5 * rep["size"]
    assert rep["g1_max_deg"] <= 0.1 and rep["g1_inner_max_deg"] <= 0.1
    assert rep["min_weight"] > 0 and all(f.isValid() for f in r.faces)


@pytest.mark.parametrize("eps", [0.1, 0.01])
def test_one_sided_round_hole(eps):
    """bench sphere_round: one closed circular edge (fitted jets), split into 3 sides at
    flat corners.  Refitting each piece on its own used to move the pieces apart at the
    split points: G1 7.4 deg there at eps = 0.01, twist knots down to spans of 3e-11."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    if root not in sys.path:
        sys.path.insert(0, root)
    from bench import cases
    case = cases.sphere_round()
    shell = case[1]
    (hole,) = api.find_holes(shell)
    r = api.fill_hole(hole, method="coons", angular_tolerance=eps)
    c = api.continuity(r.faces, hole)
    assert r.report["sides"] == 3 and len(r.report["singular_corners"]) == 3
    assert c["g1_max_deg"] <= eps and c["g1_inner_max_deg"] <= eps
    assert c["g0_max"] <= 1e-7 * _size(shell)
    assert r.report["smallest_knot_span"] > 1e-6 and r.report["min_weight"] > 0
    sewn = Part.Shell(list(shell.Faces) + list(r.faces))
    sewn.sewShape()
    assert sewn.isValid() and all(f.isValid() for f in r.faces)


def _vase_seam_hole():
    """tests/freecad/test_robustness_faces.py revolution_sheet_seam: a radial hole across
    the seam of a revolved B-spline sheet; two fitted sides meeting at two flat corners."""
    from FreeCAD import Vector as V
    if "vase" not in _CACHE:
        prof = Part.BSplineCurve()
        prof.interpolate([V(2, 0, 0), V(3, 0, 1.5), V(2.5, 0, 3), V(2.8, 0, 5)])
        vase = prof.toShape().revolve(V(0, 0, 0), V(0, 0, 1), 360)
        _CACHE["vase"] = Part.Shell(vase.cut(Part.makeCylinder(0.8, 6, V(0, 0, 2.5),
                                                               V(1, 0, 0))).Faces)
    shell = _CACHE["vase"]
    hole = min(api.find_holes(shell),
               key=lambda h: Part.Compound([e for e, _ in h]).BoundBox.DiagonalLength)
    return shell, hole


@pytest.mark.parametrize("eps", [0.1])
def test_flat_seam_corners_keep_epsilon(eps):
    """Regression: at the seam's flat corners the two fitted jets' tangents differ by
    ~3e-7 rad out of the tangent plane; that residual of boundary_cross tilted the
    singular patch corner's tangent plane by up to 0.45 deg (API G1 0.1006 > 0.1).
    The halves' tangents are now made collinear there (boundary.align_flat_corners)."""
    from freecad_polarfill.methods.coons import fill as coons_fill
    shell, hole = _vase_seam_hole()
    r = api.fill_hole(hole, method="coons", angular_tolerance=eps)
    assert r.report["aligned_flat_corners"] and r.report["singular_corners"]
    c = api.continuity(r.faces, hole, samples=201)
    assert c["g1_max_deg"] <= eps, c["g1_max_deg"]
    assert c["g0_max"] <= 1e-7 * c["size"]
    assert r.report["min_weight"] > 0 and all(f.isValid() for f in r.faces)
    # inner edges on the engine's own measure (api.continuity's projection on the
    # 31 x 124-pole patch lands on a wrong local minimum there; see the report)
    _, rep = coons_fill.fill(r.hole, angular_tolerance=eps, measure=True)
    assert rep["g1_inner_max_deg"] <= eps and rep["engine_g1_boundary_max_deg"] <= eps


@pytest.mark.parametrize("name,eps", [("saddle_hole", 0.1)])
def test_thin_leaner_space_fewer_poles_same_quality(name, eps, monkeypatch):
    """Fitted jets keep C0 knots in D where C is C1 (the neighbour curve's own knots):
    the boundary cross derivatives in the thin leaner space (methods/coons/bcross.py,
    C's continuity there) give patches with >= 10 % fewer poles and the same G0, G1
    (boundary and inner edges) and weights as with D's own multiplicities."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    if root not in sys.path:
        sys.path.insert(0, root)
    from bench import cases
    from freecad_polarfill.methods.coons import bcross
    (hole,) = api.find_holes(getattr(cases, name)()[1])
    got = {}
    for thin in (True, False):
        monkeypatch.setattr(bcross, "THIN_LEANER", thin)
        r = api.fill_hole(hole, method="coons", angular_tolerance=eps)
        m = api.continuity(r.faces, hole)
        poles = sum(S.NbUPoles * S.NbVPoles for S in r.surfaces)
        got[thin] = poles, m, r.report
    (p1, m1, r1), (p0, m0, r0) = got[True], got[False]
    assert p1 <= 0.9 * p0
    assert m1["g1_max_deg"] <= eps and m1["g1_inner_max_deg"] <= eps
    assert m1["g0_max"] <= 1.01 * m0["g0_max"] + 1e-12
    assert m1["g1_max_deg"] <= 1.01 * m0["g1_max_deg"]
    assert r1["min_weight"] > 0 and r1["knots_inserted_total"] == r0["knots_inserted_total"]
    assert all(f.isValid() for f in r.faces)
