"""Property-based suite (issue 8): random holes cut in random smooth B-spline surfaces.

Hypothesis (derandomized, few examples: each fill takes seconds) draws a
seeded random B-spline surface, a polygon with 3 to 6 sides, its size,
position and rotation, and cuts that hole through the surface.  For each
fill method: nothing but PolarFillError may escape ``api.fill_hole``; when a
fill succeeds, its faces are valid, every weight is positive, and the G0 and
G1 promises hold (G0 within 1e-5 of the hole size, G1 within 0.5 degrees;
the hole's corners are smooth here, the neighbour being one smooth surface).
"""
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import FreeCAD  # noqa: E402,F401  (FreeCAD before Part, or Part's import crashes)
import Part  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402

from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.errors import PolarFillError  # noqa: E402

import _hole_shapes as hs  # noqa: E402

PROPERTY = settings(max_examples=5, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))
SAMPLES = 11
G0_REL = 1e-5
G1_DEG = 0.5


@st.composite
def random_holes(draw):
    """(shell, hole, description): a polygon hole through a random B-spline sheet."""
    seed = draw(st.integers(0, 10_000))
    sides = draw(st.integers(3, 6))
    radius = draw(st.floats(0.8, 1.8))
    cx, cy = draw(st.floats(3.0, 5.0)), draw(st.floats(2.4, 3.6))
    phase = draw(st.floats(0.0, 2 * np.pi / sides))
    rational = draw(st.booleans())
    surf = hs.random_bspline_surface(seed, rational=rational)
    prism = hs.polygon_prism(sides, radius, -10.0, 20.0, phase=phase)
    prism.translate(V(cx, cy, 0))
    shell = Part.Shell(surf.toShape().cut(prism).Faces)
    holes = api.find_holes(shell)
    hole = min(holes, key=lambda h: Part.Compound([e for e, _ in h]).BoundBox.DiagonalLength)
    desc = dict(seed=seed, sides=sides, radius=radius, centre=(cx, cy), phase=phase,
                rational=rational, loops=[len(h) for h in holes])
    return shell, hole, desc


def fill_or_polarfill_error(hole, method):
    """The FillResult, or None when a PolarFillError was raised; anything else fails."""
    try:
        return api.fill_hole(hole, method=method, samples=SAMPLES)
    except PolarFillError as exc:
        assert len(str(exc)) > 20
        return None
    except Exception as exc:  # noqa: BLE001 - the property under test
        pytest.fail(f"{type(exc).__name__} escaped fill_hole: {exc}")


def check_promises(r, hole, desc):
    rep = r.report
    assert r.faces and all(f.isValid() for f in r.faces), desc
    assert rep["min_weight"] > 0, desc
    size = rep["size"]
    assert size == pytest.approx(Part.Compound([e for e, _ in hole]).BoundBox.DiagonalLength,
                                 rel=1e-6)
    assert rep["g0_max"] <= G0_REL * size, (rep["g0_max"], desc)
    assert rep["g1_max_deg"] <= G1_DEG, (rep["g1_max_deg"], desc)
    # every sample of every hole edge lies on the fill: an independent G0 check
    faces = Part.Compound(r.faces)
    for edge, _ in hole:
        for t in np.linspace(*edge.ParameterRange, 4):
            d = faces.distToShape(Part.Vertex(edge.valueAt(float(t))))[0]
            assert d <= 10 * G0_REL * size, (d, desc)


@settings(PROPERTY, max_examples=4)          # a polar fit of a cut edge takes ~10 s here
@given(random_holes())
def test_polar_fill_of_random_hole(case):
    shell, hole, desc = case
    assert len(hole) == desc["sides"]
    r = fill_or_polarfill_error(hole, "polar")
    if r is not None:
        check_promises(r, hole, desc)
        assert r.report["g2_mid80_max_rel"] >= 0


@PROPERTY
@given(random_holes())
def test_coons_fill_of_random_hole(case):
    shell, hole, desc = case
    assert len(hole) == desc["sides"]
    r = fill_or_polarfill_error(hole, "coons")
    if r is not None:
        check_promises(r, hole, desc)
