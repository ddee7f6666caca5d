"""Coons fill of the cylinder / revolution / cone hole (issue 8): kinks joined.

The sphere bite crosses the cylinder / revolution junction (a crease of 8.7
degrees) where the hole's boundary turns only 5.3 degrees: a patch corner there
had a tangent plane 103-110 degrees off both neighbours (G1 on the middle 80 %
38 degrees).  The two kinks are found (``merge.kink_flags``) and their sides
joined across them (``merge.crease_join``); the fill meets epsilon on the
middle 80 % of every edge and the crease angle at the corners.
"""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import numpy as np  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

import _robust_checks as rc  # noqa: E402
import test_robustness_faces as faces  # noqa: E402
from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.freecad import jets  # noqa: E402
from freecad_polarfill.methods.coons import merge  # noqa: E402
from freecad_polarfill.methods.coons import prepare as prep  # noqa: E402


def _hole():
    return faces.hole_of("cylinder_revolution_cone")[0]


def test_the_two_creased_corners_are_kinks(monkeypatch):
    seen = []
    real = prep.join_flat

    def spy(sides, *a, **k):
        seen.append((list(sides), merge.kink_flags(sides)))
        return real(sides, *a, **k)
    monkeypatch.setattr(prep, "join_flat", spy)
    final = prep.prepare(jets.engine_hole(_hole(), continuity=1))
    raw, kinks = seen[0]
    at = [f"{raw[k - 1].name.split(' (')[0]}/{raw[k].name.split(' (')[0]}"
          for k in np.flatnonzero(kinks)]
    assert sorted(at) == ["Edge3/Edge6", "Edge8/Edge5"]
    # no patch corner of the fill sits at a kink: both are inside a side
    point = lambda c, t: c(np.array([t]))[0, :3] / c(np.array([t]))[0, 3]     # noqa: E731
    kink_points = [point(raw[k].Cw, 0.0) for k in np.flatnonzero(kinks)]
    corners = [point(s.Cw, 0.0) for s in final]
    gap = min(np.linalg.norm(a - b) for a in kink_points for b in corners)
    assert len(final) == 3 and gap > 1e-2


def test_fill_meets_epsilon_away_from_the_creases():
    hole = _hole()
    r = api.fill_hole(hole, method="coons", samples=rc.SAMPLES)
    fig = rc.check_fill(hole, r, "coons")
    crease = rc.measured_corner_angle_max(hole)
    assert crease > 8.0
    assert fig["g1"] <= crease + rc.COONS_EPSILON_DEG
    mid = api.continuity(r.faces, rc.mid80_hole(hole), samples=rc.SAMPLES)
    assert mid["g1_max_deg"] <= rc.COONS_EPSILON_DEG
    assert r.report["twist_unmet"] == []          # every patch corner has compatible data
