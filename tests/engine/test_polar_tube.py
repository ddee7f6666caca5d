"""A round hole at the end of a tube: the neighbours' normals cancel out (robustness).

The hole normal then comes from the boundary itself (the normal of its
least-squares plane, oriented away from the material along D): the cap is a
dome that is G1/G2 to the tube wall.
"""
import numpy as np
import pytest

from freecad_polarfill.methods import get
from freecad_polarfill.methods.polar import breaks

from polar_cases import edge_metrics, pole_spread, tube_end


def _fill(hole):
    (S,), rep = get("polar")(hole)
    return S, rep


def test_circular_tube_end_gets_a_dome_on_the_axis():
    r, length = 1.5, 2.0
    hole = tube_end(r, r, length)
    S, rep = _fill(hole)
    size = hole.size()
    assert np.allclose(rep["normal"], [0, 0, 1], atol=1e-12)
    # the circle-arc height of a planar circle with horizontal normals is its radius
    assert np.allclose(rep["pole"], [0, 0, length + r], atol=1e-9 * size)
    assert rep["L"] == pytest.approx(-1 / r, rel=1e-9) and abs(rep["M"]) < 1e-12
    g0, g1, g2 = edge_metrics(S, hole, rep["pole"])
    assert g0 <= 1e-7 * size and g1 <= 2e-3 and g2 <= 1e-3
    spread = pole_spread(S)
    assert spread[-1] <= 1e-3 and spread[1] < spread[0]
    pts = S.points.reshape(-1, 3)
    assert pts[:, 2].min() > length - 1e-9 and pts[:, 2].max() <= length + r + 1e-9


def test_elliptic_tube_end_fills_and_bulges_out():
    length = 2.0
    hole = tube_end(1.8, 1.1, length)
    S, rep = _fill(hole)
    size = hole.size()
    assert np.allclose(rep["normal"], [0, 0, 1], atol=1e-9)
    g0, g1, g2 = edge_metrics(S, hole, rep["pole"])
    assert g0 <= 1e-7 * size and g1 <= 2e-3 and g2 <= 1e-3
    assert pole_spread(S)[-1] <= 1e-3
    u, v = np.meshgrid(np.linspace(0, 1, 241), np.linspace(0.0, 1.0, 41))
    z = S.derivatives(u.ravel(), v.ravel(), 0)[:, 0, 0, 2]
    assert z.min() > length - 1e-9 * size             # out of the tube, not into it


def test_tube_end_pointing_down_flips_the_normal():
    """The same tube with the material above the hole: the normal follows D (down)."""
    hole = tube_end(1.5, 1.5, 2.0)
    for s in hole.sides:                      # mirror z -> -z: D = -e_z, normals stay radial
        for c in (s.C, s.D, s.E):
            c.cpw[:, 2] *= -1
    S, rep = _fill(hole)
    assert np.allclose(rep["normal"], [0, 0, -1], atol=1e-12)
    assert rep["pole"][2] == pytest.approx(-3.5, abs=1e-9)
    g0, g1, _ = edge_metrics(S, hole, rep["pole"])
    assert g0 <= 1e-7 * hole.size() and g1 <= 2e-3


def test_seam_kink_of_a_round_hole_gets_a_c0_break():
    """A round hole whose jets are only C1 across the seam (C'' jumps tangentially):
    the seam break is C0 (multiplicity 6), the fit converges in a few passes and the
    cap meets the tube; a smooth seam keeps the C2 break."""
    smooth, kinked = tube_end(1.8, 1.1), tube_end(1.8, 1.1, seam_kink=0.3)
    C = kinked.sides[0].C
    a, b = C.evaluate(np.array([0.0, 1.0]), 2)
    assert np.abs(a[1] - b[1]).max() < 1e-6 * np.abs(a[1]).max()        # C' continuous
    assert np.abs(a[2] - b[2]).max() > 0.05 * np.abs(a[2]).max()         # C'' jumps
    assert breaks.seam_mult(smooth.sides[0]) == breaks.C2_MULT
    assert breaks.seam_mult(kinked.sides[0]) == breaks.DEGREE
    S, rep = _fill(kinked)
    size = kinked.size()
    assert rep["fit_passes"] <= 3 and rep["fit_residuals"]["B_o"] < 1e-9
    g0, g1, g2 = edge_metrics(S, kinked, rep["pole"])
    assert g0 <= 1e-7 * size and g1 <= 2e-3 and g2 <= 1e-3
