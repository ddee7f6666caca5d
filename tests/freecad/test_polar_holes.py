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
                "sphere_round": cases.sphere_round}[name]()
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
