"""Robustness round 2 (issue 8): holes at 1e-3 and 1e4 scale.

Two ways of scaling: a similarity (``Shape.scale``: face types kept) and
``transformGeometry`` with a uniform scale matrix (every face becomes a
B-spline).  Each scaled hole is filled with "polar" and "coons"; it must meet
the absolute promises (:func:`_robust_checks.check_fill`) and give the same
*relative* figures as the same hole at scale 1 made the same way: G0 / size,
G1 in degrees, G2 relative on the middle 80 %.
"""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import pytest  # noqa: E402

import FreeCAD  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402

import _hole_shapes as hs  # noqa: E402
import _robust_checks as rc  # noqa: E402

SCALES = [1e-3, 1e4]
#: figures below these are round-off and may differ between scales
G0_REL_FLOOR, G1_FLOOR_DEG, G2_FLOOR = 1e-11, 1e-4, 1e-4
RATIO_RTOL = 1e-2
_CACHE = {}


def cached(key, make):
    if key not in _CACHE:
        _CACHE[key] = make()
    return _CACHE[key]


def similar(shape, s):
    out = shape.copy()
    out.scale(s, V(0, 0, 0))
    return out


def transformed(shape, s):
    m = FreeCAD.Matrix()
    m.scale(s, s, s)
    return shape.transformGeometry(m)


BASES = {"bspline_square": lambda: hs.bspline_ngon_shell(4),
         "fillet_corner": hs.fillet_corner_shell}
MODES = {"similar": similar, "transform": transformed}


def hole_at(base, mode, s):
    def make():
        shape = cached(base, BASES[base])
        return rc.inner_hole(MODES[mode](shape, s))
    return cached((base, mode, s), make)


def filled(base, mode, s, method):
    def run():
        hole = hole_at(base, mode, s)
        r = rc.fill_or_fail(hole, method)
        return hole, r, rc.check_fill(hole, r, method)
    return cached((base, mode, s, method), run)


# the fillet corner under a similarity is covered by test_robustness.py
COMBOS = [("bspline_square", "similar"), ("bspline_square", "transform"),
          ("fillet_corner", "transform")]
#: (base, mode): why it fails today (the same at every scale, 1 included)
FAILS = {}   # (bspline_square, transform) passes since the jets follow the 3D edges
#            where transformGeometry leaves C0 knots in the pcurves


def combos():
    return [pytest.param(b, m, id=f"{b}-{m}", marks=[pytest.mark.xfail(
        strict=True, raises=rc.XFAIL_RAISES, reason=FAILS[b, m])] if (b, m) in FAILS else [])
        for b, m in COMBOS]


@pytest.mark.parametrize("method", ["polar", "coons"])
@pytest.mark.parametrize("base, mode", combos())
def test_reference_at_scale_1(base, mode, method):
    _, r, fig = filled(base, mode, 1.0, method)
    print(base, mode, method, fig)


@pytest.mark.parametrize("method", ["polar", "coons"])
@pytest.mark.parametrize("s", SCALES)
@pytest.mark.parametrize("base, mode", combos())
def test_scaled_hole_keeps_relative_figures(base, mode, s, method):
    ref_hole, _, ref = filled(base, mode, 1.0, method)
    hole, r, fig = filled(base, mode, s, method)
    print(base, mode, s, method, fig)
    assert len(hole) == len(ref_hole)
    assert r.report["size"] == pytest.approx(s * r_size(base, mode, method), rel=1e-6)
    assert fig["g0_rel"] <= max(10 * ref["g0_rel"], G0_REL_FLOOR)
    assert fig["g1"] == pytest.approx(ref["g1"], rel=RATIO_RTOL, abs=G1_FLOOR_DEG)
    assert fig["g2_mid80"] == pytest.approx(ref["g2_mid80"], rel=RATIO_RTOL, abs=G2_FLOOR)
    assert fig["corner_max"] == pytest.approx(ref["corner_max"], abs=rc.CORNER_REPORT_ABS_DEG)


def r_size(base, mode, method):
    return filled(base, mode, 1.0, method)[1].report["size"]


@pytest.mark.parametrize("s", SCALES)
def test_transform_makes_bspline_neighbours(s):
    """transformGeometry really changes the neighbours' type (else the mode is moot)."""
    hole = hole_at("fillet_corner", "transform", s)
    assert {type(f.Surface).__name__ for _, f in hole} == {"BSplineSurface"}
    ref = hole_at("fillet_corner", "similar", 1.0)
    assert {type(f.Surface).__name__ for _, f in ref} == {"Cylinder"}
