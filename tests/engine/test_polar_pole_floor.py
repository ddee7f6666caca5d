"""The grid search of the first-ring snap (pole_ring step 3) only where it can matter.

After a slide onto the plane (a normal 3.6e-4 rad off an axis, like the ellipsoid hole's)
the exact heights of the first ring are ~1e-20 of the ring radius, under
``GRID_FLOOR_RTOL``: the grid search (125 whole-ulp neighbours per pole) is not tried
there.  Against the same snap with the grid on every pole (floor 0) the heights stay
under the floor and the pole spread on the rings is the same to rounding.
"""
import numpy as np

from freecad_polarfill.analysis_pole import pole_spread
from freecad_polarfill.methods.polar import pole_ring

from test_pole_ring_g2 import FLOOR, RINGS, _raw_cap


def test_heights_at_the_floor_skip_the_grid_and_keep_the_spread(monkeypatch):
    S, rep = _raw_cap("tilt_3.6e-4", monkeypatch)
    N = rep["normal"]
    calls = []
    grid = pole_ring._grid_search

    def counted(R1, *a, **k):
        calls.append(len(R1))
        return grid(R1, *a, **k)
    monkeypatch.setattr(pole_ring, "_grid_search", counted)
    rows, before, after = pole_ring.g2_first_ring(S.cpw, N, S.knots_u, S.degree_u)
    searched, floor = sum(calls), pole_ring.GRID_FLOOR_RTOL
    monkeypatch.setattr(pole_ring, "GRID_FLOOR_RTOL", 0.0)
    calls.clear()
    ref, _, ref_after = pole_ring.g2_first_ring(S.cpw, N, S.knots_u, S.degree_u)
    radius = np.linalg.norm(S.cpw[:, 1, :3] - S.cpw[0, 0, :3], axis=1).max()
    sp, sp_ref = (pole_spread(S.with_cpw(r), "v0", RINGS)["spread_rel"] for r in (rows, ref))
    print("grid on", searched, "of", sum(calls), "poles; height", after, "(all:", ref_after,
          ") floor", floor * radius, "spread", sp, sp_ref)
    assert sum(calls) > 0.9 * len(S.cpw) and searched < sum(calls) // 10   # mostly skipped
    assert before > 1e-16 and after <= floor * radius
    assert ref_after <= after                       # the grid can only lower a height
    for r in RINGS:
        assert abs(sp[r] - sp_ref[r]) <= 0.02 * sp_ref[r] + 1e-10
    # still shrinking, down to the double-precision floor of a pole at |O| ~ 11.7
    assert sp[1e-3] < 0.2 * sp[1e-2] and sp[1e-4] < max(0.2 * sp[1e-3], FLOOR)
