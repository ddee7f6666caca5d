"""Finding, ordering and orienting holes (freecad/holes.py) and the public api.py."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import Part  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402

from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.errors import HoleError, PolarFillError  # noqa: E402
from freecad_polarfill.freecad import holes  # noqa: E402

import _hole_shapes as hs  # noqa: E402


def _loop_points(hole):
    return np.array([p.endpoints() for p in hole])          # (n, 2, 3)


def assert_closed_loop(hole, tol=1e-9):
    ends = _loop_points(hole)
    gaps = np.linalg.norm(ends[:, 1] - np.roll(ends[:, 0], -1, axis=0), axis=1)
    assert gaps.max() < tol


def orientation(pair):
    """(T x n_face) . (material direction): < 0 means the hole is on the left of n x T."""
    e, f = pair
    a, b = e.ParameterRange
    t = 0.5 * (a + b)
    tan = np.array(tuple(e.tangentAt(t))) * pair.sense
    p = e.valueAt(t)
    u, v = f.Surface.parameter(p)
    n = np.array(tuple(f.normalAt(u, v)))
    into_face = np.array(tuple(f.CenterOfMass - p))
    return np.cross(n, tan).dot(into_face)


def test_fillet_corner_has_one_three_sided_hole():
    shell = hs.fillet_corner_shell()
    found = holes.find_holes(shell)
    assert len(found) == 1 and len(found[0]) == 3
    hole = found[0]
    assert all(isinstance(p.face.Surface, Part.Cylinder) for p in hole)
    assert_closed_loop(hole)
    # counter-clockwise seen from outside: the loop's area vector points along (1, 1, 1)
    pts = _loop_points(hole)[:, 0]
    area = sum(np.cross(pts[k], pts[(k + 1) % 3]) for k in range(3))
    assert area.dot([1, 1, 1]) > 0
    assert all(orientation(p) < 0 for p in hole)
    assert [p.edge_name[:4] for p in hole] == ["Edge"] * 3


@pytest.mark.parametrize("n", [3, 5])
def test_ngon_hole_in_a_sphere(n):
    shell = hs.sphere_ngon_shell(n)
    found = holes.find_holes(shell)
    assert len(found) == 1
    hole = found[0]
    assert n <= len(hole) <= n + 1                    # the sphere's seam may split one side
    assert_closed_loop(hole)
    r, rho, phase = 3.0, 0.45 * 3.0, 0.3
    ang = phase + 2 * np.pi * np.arange(n) / n
    corners = np.stack([rho * np.cos(ang), rho * np.sin(ang), np.full(n, np.sqrt(r * r - rho * rho))], 1)
    starts = _loop_points(hole)[:, 0]
    dist = np.linalg.norm(corners[:, None] - starts[None], axis=2).min(axis=1)
    assert dist.max() < 1e-6
    assert all(orientation(p) < 0 for p in hole)


def test_bspline_surface_with_hexagonal_hole():
    found = holes.find_holes(hs.bspline_ngon_shell(6))
    sizes = sorted(len(h) for h in found)
    assert sizes == [4, 6]
    for h in found:
        assert_closed_loop(h, 1e-6)


def _filleted_box_shell():
    box = Part.makeBox(1, 1, 1)
    return Part.Shell(box.makeFillet(0.2, box.Edges[:3]).Faces)


@pytest.mark.parametrize("make", [lambda: Part.makeBox(2, 3, 4), lambda: Part.makeSphere(2),
                                  lambda: Part.makeCylinder(1, 3), lambda: Part.makeTorus(4, 1),
                                  lambda: _filleted_box_shell()])
def test_closed_shapes_have_no_hole(make):
    assert holes.find_holes(make()) == []


def test_order_hole_any_order_and_orientation():
    ref = holes.find_holes(hs.fillet_corner_shell())[0]
    rng = np.random.default_rng(11)
    for _ in range(4):
        pairs = [(e.reversed() if rng.uniform() < 0.5 else e, f) for e, f in ref]
        pairs = [pairs[i] for i in rng.permutation(3)]
        got = holes.order_hole(pairs)
        k = [i for i, p in enumerate(ref) if p.edge.isSame(got[0].edge)][0]
        for j, p in enumerate(got):
            q = ref[(k + j) % 3]
            assert p.edge.isSame(q.edge) and p.face.isSame(q.face)
            assert np.allclose(p.endpoints(), q.endpoints(), atol=1e-12)


def test_hole_from_faces_and_from_face():
    shell = hs.fillet_corner_shell()
    names = [f"Face{k + 1}" for k, f in enumerate(shell.Faces) if isinstance(f.Surface, Part.Cylinder)]
    hole = holes.hole_from_faces(shell, names[:1])
    assert len(hole) == 3
    box = Part.makeBox(1, 2, 3)
    ring = holes.hole_from_face(box, "Face1")
    assert len(ring) == 4 and not any(p.face.isSame(box.Faces[0]) for p in ring)
    assert_closed_loop(ring)
    assert all(orientation(p) < 0 for p in ring)


def test_errors_name_the_problem():
    hole = holes.find_holes(hs.fillet_corner_shell())[0]
    box = Part.makeBox(1, 1, 1)
    with pytest.raises(HoleError, match="empty"):
        holes.order_hole([])
    with pytest.raises(HoleError, match="twice"):
        holes.order_hole([tuple(hole[0]), tuple(hole[0]), tuple(hole[1]), tuple(hole[2])])
    with pytest.raises(HoleError, match="not closed"):
        holes.order_hole([tuple(p) for p in hole[:2]])
    with pytest.raises(HoleError, match="not an edge of its face"):
        holes.order_hole([(hole[0].edge, hole[1].face), tuple(hole[1]), tuple(hole[2])])
    with pytest.raises(HoleError, match="Face99"):
        holes.hole_from_faces(box, ["Face99"])
    with pytest.raises(HoleError, match="Bogus"):
        holes.hole_from_face(box, "Bogus")
    with pytest.raises(HoleError, match="no hole"):
        holes.hole_from_faces(box, ["Face1"])
    with pytest.raises(HoleError, match="no neighbouring face"):
        holes.hole_from_face(Part.Shell([box.Faces[0]]), "Face1")
    with pytest.raises(HoleError, match="pair"):
        holes.order_hole([(hole[0].edge,)])
    assert issubclass(HoleError, PolarFillError)


def test_api_fill_hole_options_and_result():
    hole = api.find_holes(hs.fillet_corner_shell())[0]
    with pytest.raises(PolarFillError, match="unknown method"):
        api.fill_hole(hole, method="nope")
    with pytest.raises(PolarFillError, match="bogus"):
        api.fill_hole(hole, method="polar", bogus=1)
    r = api.fill_hole(list(reversed([tuple(p) for p in hole])), method="polar")
    assert len(r.surfaces) == 1 and len(r.faces) == 1
    assert isinstance(r.surfaces[0], Part.BSplineSurface)
    assert r.report["g0_max"] < 1e-6 and r.report["g1_max_deg"] < 0.1
    assert r.report["seconds"] > 0 and r.report["corner_angle_max_deg"] < 1e-6
    assert r.shape.ShapeType == "Compound"


SENSE_SHAPES = {
    "fillet_corner": hs.fillet_corner_shell,
    "sphere_pentagon": lambda: hs.sphere_ngon_shell(5),
    "bspline_hexagon": lambda: hs.bspline_ngon_shell(6),
    "bspline_trimmed": lambda: Part.Shell([hs.bspline_trimmed_face(4)]),
}


@pytest.mark.parametrize("name", sorted(SENSE_SHAPES))
def test_calibrated_edge_sense_agrees_with_probing_every_edge(name, monkeypatch):
    """One face classification per face (and face orientation) calibrates OCC's
    edge-orientation rule for the face's other edges: same senses as probing each."""
    pairs = holes.free_edges(SENSE_SHAPES[name]())
    pairs += [(e, f.reversed()) for e, f in pairs]             # reversed faces too
    reference = [holes.edge_sense(e, f) for e, f in pairs]
    assert len(set(reference)) == 2                            # both senses occur
    probes = []
    real_probe = holes._probe_side
    monkeypatch.setattr(holes, "_probe_side", lambda *a: probes.append(1) or real_probe(*a))
    cache = {}
    assert [holes.edge_sense(e, f, cache=cache) for e, f in pairs] == reference
    assert len(probes) == len({(f.hashCode(), f.Orientation) for _, f in pairs})
