"""Shared checks of the robustness round 2 suites (test_robustness_faces/_scale).

Each fill goes through ``api.fill_hole`` and is checked against issue 8's
promises: no exception but PolarFillError, valid faces, weights > 0,
G0 <= 1e-7 x size, G1 <= 0.002 deg (polar) / <= epsilon (coons), G2 on the
middle 80 % of every edge <= 1e-3 (polar), and a report that states the
corner angles that cannot be met.  Where the neighbours are not tangent at a
corner, G1 is measured on the middle 80 % of each edge (a fill has one normal
at the corner, so it cannot be within half the corner angle of both).
"""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401  (FreeCAD before Part)
import Part  # noqa: E402

from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.errors import PolarFillError  # noqa: E402

SAMPLES = 41                 # metric samples per edge (keeps the suites fast)
G0_REL = 1e-7                # G0 / hole size
G1_POLAR_DEG = 0.002
COONS_EPSILON_DEG = 0.1      # the Coons default angular_tolerance
G2_MID80 = 1e-3
CORNER_TANGENT_DEG = 0.01    # neighbours count as tangent at a corner below this
CORNER_REPORT_ABS_DEG = 0.05  # reported vs independently measured corner angle
XFAIL_RAISES = (AssertionError, pytest.fail.Exception)


def inner_hole(shape):
    """The hole with the smallest bounding box (not a sheet's outer boundary)."""
    holes = api.find_holes(shape)
    assert holes, "the test shape has no hole"
    return min(holes, key=lambda h: Part.Compound([e for e, _ in h]).BoundBox.DiagonalLength)


def fill_or_fail(hole, method, **options):
    """``api.fill_hole``; a PolarFillError fails the test (an expected outcome of
    an xfail), any other exception propagates (never masked by an xfail)."""
    try:
        return api.fill_hole(hole, method=method, samples=SAMPLES, **options)
    except PolarFillError as exc:
        pytest.fail(f"{method}: PolarFillError on legal input: {exc}")


def _vec(p):
    return np.array([p.x, p.y, p.z])


def _face_normal(face, point):
    u, v = face.Surface.parameter(point)
    return _vec(face.normalAt(u, v))


def measured_corner_angle_max(hole):
    """Max angle (deg) between the two neighbours' normals at the hole's corners,
    measured directly on the Part faces (0 for a hole of closed edges)."""
    pairs = [(e, f) for e, f in hole if not e.isClosed()]
    best = 0.0
    for i, (e1, f1) in enumerate(pairs):
        for e2, f2 in pairs[i + 1:]:
            for v1 in e1.Vertexes:
                for v2 in e2.Vertexes:
                    if (v1.Point - v2.Point).Length < 1e-7 * max(e1.Length, 1e-300) or \
                            v1.isSame(v2):
                        n1, n2 = _face_normal(f1, v1.Point), _face_normal(f2, v1.Point)
                        c = np.dot(n1, n2) / np.linalg.norm(n1) / np.linalg.norm(n2)
                        best = max(best, float(np.degrees(np.arccos(np.clip(c, -1, 1)))))
    return best


def mid80_hole(hole):
    """The middle 80 % of each edge, each with its neighbour face."""
    out = []
    for e, f in hole:
        a, b = e.ParameterRange
        out.append((Part.Edge(e.Curve, a + 0.1 * (b - a), b - 0.1 * (b - a)), f))
    return out


def figures(r):
    rep = r.report
    return dict(g0_rel=rep["g0_max"] / rep["size"], g1=rep["g1_max_deg"],
                g2_mid80=rep["g2_mid80_max_rel"], min_weight=rep["min_weight"],
                corner_max=rep["corner_angle_max_deg"])


def check_fill(hole, r, method):
    """Every promise of issue 8 for one fill (asserts; message has the figures)."""
    rep = r.report
    fig = figures(r)
    assert r.faces and all(f.isValid() for f in r.faces), f"invalid fill face {fig}"
    assert rep["min_weight"] > 0, fig
    assert fig["g0_rel"] <= G0_REL, f"G0 {fig}"
    # the report states the corner angles, the same as measured on the faces
    n_corners = len(rep["corner_angles_deg"])
    assert n_corners == (len(hole) if len(hole) > 1 else 0), rep["corner_angles_deg"]
    measured = measured_corner_angle_max(hole)
    assert rep["corner_angle_max_deg"] == pytest.approx(measured, abs=CORNER_REPORT_ABS_DEG)
    g1_limit = G1_POLAR_DEG if method == "polar" else COONS_EPSILON_DEG
    if measured > CORNER_TANGENT_DEG:
        mid = api.continuity(r.faces, mid80_hole(hole), samples=SAMPLES)
        assert mid["g1_max_deg"] <= g1_limit, f"G1 mid80 {mid['g1_max_deg']} {fig}"
        assert fig["g1"] <= measured + g1_limit, f"G1 at corners {fig}"
    else:
        assert fig["g1"] <= g1_limit, f"G1 {fig}"
    if method == "polar":
        assert fig["g2_mid80"] <= G2_MID80, f"G2 mid80 {fig}"
    return fig
