"""metrics_faces.fold_angle: the largest normal turn between neighbouring samples of a face,
near 180 degrees where the parameterisation folds, a few degrees on a fair face."""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import FreeCAD  # noqa: E402,F401  (FreeCAD before Part)
import Part  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402

from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.freecad.metrics_faces import fold_angle  # noqa: E402


def _sheet(xs, bump=0.0, seed=3):
    """Bicubic B-spline sheet over x poles ``xs`` (y 0..3), z jittered by ``bump``."""
    rng = np.random.default_rng(seed)
    ys = np.linspace(0.0, 3.0, 5)
    poles = [[V(x, y, bump * rng.standard_normal()) for y in ys] for x in xs]
    s = Part.BSplineSurface()
    nu, nv = len(xs), len(ys)
    s.buildFromPolesMultsKnots(poles, [4] + [1] * (nu - 4) + [4], [4] + [1] * (nv - 4) + [4],
                               list(range(nu - 2)), list(range(nv - 2)), False, False, 3, 3)
    return s.toShape()


def test_a_fair_sheet_turns_little():
    got = fold_angle(_sheet([0, 1, 2, 3, 4, 5, 6], bump=0.05))
    assert 0.0 < got["fold_max_deg"] < 10.0


def test_a_sheet_whose_x_poles_go_back_folds():
    """x poles 0 1 2 0.5 0 3 4: u -> x reverses in the middle, S_u flips, so does the normal."""
    got = fold_angle(_sheet([0, 1, 2, 0.5, 0, 3, 4]))
    assert got["fold_max_deg"] > 170.0
    u, _ = got["fold_uv"]
    assert 0.5 < u < 3.5                         # inside the reversing poles' spans


def test_the_report_carries_the_fold_figure():
    face = _sheet([0, 1, 2, 0.5, 0, 3, 4])
    hole = [(e, face) for e in face.Edges]
    rep = api.continuity([face], hole)
    assert rep["fold"]["deg"] == pytest.approx(fold_angle(face)["fold_max_deg"])
    assert rep["fold"]["face"] == 0
