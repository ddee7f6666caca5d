"""Polar G2 cap on real FreeCAD holes (bench/cases.py): the issue's acceptance figures.

Each case is filled once with ``api.fill_hole(hole, method="polar")`` and once
with ``Surface::Filling`` (G1, BoundaryOrder 1) in the same process; the figures
are ``freecad.metrics.continuity`` (DESIGN.md metrics).  Three small cases keep
the run short; the benchmark runner covers the rest.
"""
import os
import sys
if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

Part = pytest.importorskip("Part")
import FreeCAD  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "bench"))
import cases  # noqa: E402
from run import run_filling  # noqa: E402

from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.freecad import metrics  # noqa: E402

_CACHE = {}


def _filled(name):
    """(case, hole, polar FillResult, polar metrics, Filling metrics), computed once."""
    if name not in _CACHE:
        case = {"box_corner": cases.box_corner, "sphere_3gon": lambda: cases.sphere_ngon(3),
                "sphere_round": cases.sphere_round, "conic_hole": cases.conic_hole,
                "ellipsoid_hole": cases.ellipsoid_hole, "bumpy_hole": cases.bumpy_hole}[name]()
        hole = api.find_holes(case.shape)[0]
        r = api.fill_hole(hole, method="polar")
        ours = metrics.continuity(r.faces, hole, truth=case.truth)
        doc = FreeCAD.newDocument(f"polar_{name}")
        try:
            feat = doc.addObject("Part::Feature", "Holed")
            feat.Shape = case.shape
            doc.recompute()
            hole_doc = api.find_holes(feat.Shape)[0]
            try:
                _, faces = run_filling(doc, feat, hole_doc, 1, 1)
                theirs = metrics.continuity(faces, hole_doc, truth=case.truth)
            except RuntimeError:        # Surface::Filling makes no face on a 1-edge hole
                theirs = None
        finally:
            FreeCAD.closeDocument(doc.Name)
        _CACHE[name] = (case, hole, r, ours, theirs)
    return _CACHE[name]


CASES = ["box_corner", "sphere_3gon", "sphere_round"]
#: Pole spread under which a ring is at the float noise of the stored poles.
POLE_FLOOR = 1e-5


@pytest.mark.parametrize("name", CASES)
def test_g0_g1_g2_mid80(name):
    _, _, r, m, _ = _filled(name)
    print(name, {k: m[k] for k in ("g0_max", "g1_max_deg", "g2_max_rel", "g2_mid80_max_rel")})
    assert m["g0_max"] <= 1e-7 * m["size"]
    assert m["g1_max_deg"] <= 0.002
    assert m["g2_mid80_max_rel"] <= 1e-3
    assert r.report["corner_mismatch_max"] < 1e-3     # these neighbours agree at corners


@pytest.mark.parametrize("name", ["box_corner", "sphere_round"])
def test_g2_whole_edge(name):
    m = _filled(name)[3]
    assert m["g2_max_rel"] <= 1e-3


def test_g2_whole_edge_sphere_ngon():
    """G2 up to the corners (the fit pieces end at the corners and blend ends)."""
    assert _filled("sphere_3gon")[3]["g2_max_rel"] <= 1e-3


@pytest.mark.parametrize("name", CASES)
def test_pole_weights_validity(name):
    _, _, r, m, _ = _filled(name)
    sp = m["pole_spread_rel"]
    print(name, "pole spread", sp)
    assert sp[1e-4] <= 1e-4 and sp[1e-2] <= 1e-3 and sp[1e-2] > sp[1e-3]
    # shrinking faster than linearly, down to the float noise of a cap stored at
    # |P0| ~ size (rounding of the poles: ~ eps |P0| / v, ~1e-6 at v = 1e-3)
    assert sp[1e-3] > sp[1e-4] or sp[1e-3] < POLE_FLOOR
    assert sp[1e-2] / sp[1e-3] > 30 or sp[1e-3] < POLE_FLOOR
    assert m["min_weight"] > 0 and m["valid"]
    assert all(f.isValid() for f in r.faces)


@pytest.mark.parametrize("name", ["box_corner", "sphere_round", "sphere_3gon"])
def test_truth_no_worse_than_filling(name):
    _, _, _, m, f = _filled(name)
    if f is None:
        pytest.skip("Surface::Filling produced no face on this hole")
    print(name, "truth polar", m["truth_max"], "Filling G1", f["truth_max"])
    assert m["truth_max"] <= f["truth_max"]
    if name == "sphere_3gon":       # D_v follows the corners, the fourth-order pole term
        assert m["truth_max"] <= f["truth_max"] / 5


def test_bumpy_hole_pole_on_surface():
    """Off a sphere the pole comes from a height fit: the arc pole sat 0.11 below
    the bumps, tilted 7 degrees, and the cap was 7x further from the truth than Filling."""
    _, _, _, m, f = _filled("bumpy_hole")
    if f is None:
        pytest.skip("Surface::Filling produced no face on this hole")
    print("bumpy_hole truth polar", m["truth_max"], "Filling G1", f["truth_max"])
    assert m["truth_max"] <= 1.5 * f["truth_max"]
    assert m["g1_max_deg"] < 1e-3 and m["g2_mid80_max_rel"] < 1e-3


# -- holes cut from one quadric: the cylinder's conic hole and the ellipsoid ------------
QUADRIC_CASES = ["conic_hole", "ellipsoid_hole"]


def _g2_samples(r, hole, size):
    """Per-edge arrays of the relative G2 figure at the metric's 101 samples."""
    cache = {}
    kfill = metrics._kernel_faces(r.faces, cache)
    raw = metrics._measure_edges(hole, kfill, 101, size, cache)
    signs = metrics._orientation_signs(raw, len(r.faces))
    return [metrics._edge_metrics(rr, signs, size)[2] for rr in raw]


@pytest.mark.parametrize("name", QUADRIC_CASES)
def test_quadric_hole_continuity(name):
    _, hole, r, m, _ = _filled(name)
    print(name, {k: m[k] for k in ("g0_max", "g1_max_deg", "g2_max_rel", "g2_mid80_max_rel")})
    # the ellipsoid's G0 is the jets' own fit error (2.9e-6, the same for every method)
    assert m["g0_max"] <= (1e-7 if name == "conic_hole" else 1e-6) * m["size"]
    assert m["g1_max_deg"] <= 0.002
    assert m["g2_mid80_max_rel"] <= 1e-3
    assert r.report["corner_mismatch_max"] < 1e-3     # one smooth surface at every corner
    assert r.report["quadric_residual"] is not None and r.report["quadric_residual"] < 1e-6


def test_ellipsoid_hole_g2_whole_edge():
    """Up to the corners (the pieces at a corner are fitted 10x tighter, fill.CORNER_TOL)."""
    assert _filled("ellipsoid_hole")[3]["g2_max_rel"] <= 1e-3


def test_conic_hole_g2_off_the_vertices():
    """G2 <= 1e-3 at every edge sample but the two vertex samples of each edge.

    At a vertex the jets miss FreeCAD's vertex by 2.5e-8 (their fit error), so the
    metric's nearest point lands ~1.6e-4 in u beside the cap's singular corner,
    where |S_u| ~ s^2 ~ 3e-4 and the rounding of the stored poles alone
    (eps |P| (p / h)^2 / |S_u|^2) is ~1e-2 of the curvature: that sample is
    left out here (the whole-edge maximum is printed).
    """
    _, hole, r, m, _ = _filled("conic_hole")
    g2 = _g2_samples(r, hole, m["size"])
    inner = max(float(np.nanmax(g[1:-1])) for g in g2)
    print("conic G2 off the vertices", inner, "whole edge", m["g2_max_rel"])
    assert inner <= 1e-3


@pytest.mark.parametrize("name", QUADRIC_CASES)
def test_quadric_hole_pole_truth(name):
    _, _, r, m, f = _filled(name)
    sp = m["pole_spread_rel"]
    print(name, "pole spread", sp, "truth polar", m["truth_max"],
          "Filling G1", None if f is None else f["truth_max"])
    assert sp[1e-4] <= 1e-4 and sp[1e-2] > sp[1e-3]
    assert sp[1e-3] > sp[1e-4] or sp[1e-3] < POLE_FLOOR
    assert m["min_weight"] > 0 and m["valid"] and all(x.isValid() for x in r.faces)
    assert m["truth_max"] <= f["truth_max"]
    if name == "ellipsoid_hole":    # quadric pole + follow step: 0.064 -> 0.0014
        assert r.report["degrees"] == (6, 8) and m["truth_max"] <= f["truth_max"] / 1.5
