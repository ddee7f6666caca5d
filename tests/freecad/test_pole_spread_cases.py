"""Issue #4, the pole criterion on the benchmark caps: the report's pole spread (rings
1e-2 / 1e-3 / 1e-4) is at most 1e-3 on the finest ring and falls ring by ring, and it is
the stored surface's own figure (the exact rational evaluation of the same poles agrees).

Before: ellipsoid_hole 0.0017 / 8.7e-06 / 1.2e-05 (first ring off the pole's plane by
half an ulp of |O| = 12: the normal is 3.7e-4 off the x axis), sphere_3gon
2.3e-05 / 6.1e-08 / 5.7e-08 (the normal's 3e-11 tilt dropped and the first ring rotated
alone: a Condition 2 residual of 1.7e-9).  polar.pole_ring.g2_first_ring (called by
polar.fill) fixes both.
"""
import os
import sys

FREECAD_LIB = "/usr/lib/freecad-python3/lib"
if FREECAD_LIB not in sys.path:
    sys.path.append(FREECAD_LIB)
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from bench import cases  # noqa: E402
from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.analysis_pole import (_exact_ring_spread, pole_side, rings_around,  # noqa: E402
                                            side_row)
from freecad_polarfill.freecad.metrics_kernel import KernelFace  # noqa: E402

_CACHE = {}


def _filled(name):
    """(api result, kernel Surface of the stored cap) for a benchmark case, cached."""
    if name not in _CACHE:
        case = getattr(cases, name)() if hasattr(cases, name) else cases.sphere_ngon(int(name[7]))
        r = api.fill_hole(api.find_holes(case.shape)[0], method="polar")
        _CACHE[name] = r, KernelFace(r.faces[0]).surface
    return _CACHE[name]


@pytest.mark.parametrize("name", ["ellipsoid_hole", "sphere_3gon", "box_corner",
                                  "cylinders_setback"])
def test_pole_spread_falls_ring_by_ring(name):
    r, _ = _filled(name)
    sp = r.report["pole_spread_rel"]
    print(name, sp)
    assert sp[1e-4] <= 1e-3
    assert sp[1e-3] < 0.2 * sp[1e-2] and sp[1e-4] < 0.2 * sp[1e-3]


@pytest.mark.parametrize("name", ["ellipsoid_hole", "box_corner"])
def test_pole_spread_is_the_stored_surface_s(name):
    """The report's evaluator (double precision in the pole's frame) against the exact
    evaluation of the same stored poles, on 16 directions of the rings 1e-2 and 1e-4."""
    r, S = _filled(name)
    side = pole_side(S.points)
    size = float(r.faces[0].BoundBox.DiagonalLength)
    dbl = rings_around(S, side, side_row(S.points, side)[0], size, (1e-2, 1e-4), 16, model=True)[0]
    for ring in (1e-2, 1e-4):
        ex = _exact_ring_spread(S, side, ring, size, 16)
        top = max(ex["K_spread_rel"], ex["H_spread_rel"])
        got = max(dbl[ring]["K_spread_rel"], dbl[ring]["H_spread_rel"])
        print(name, ring, "double (frame)", got, "model axes", dbl[ring]["model_spread_rel"],
              "exact", top)
        assert abs(got - top) <= 0.05 * top
        assert abs(dbl[ring]["K_mean"] - ex["K_mean"]) <= 1e-9 * abs(ex["K_mean"])
    assert np.isfinite(dbl[1e-4]["model_spread_rel"])
