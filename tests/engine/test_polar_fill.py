"""Shi 2013 §7: hole filling with one G2 polar cap, checked on analytic sphere holes."""
import numpy as np
import pytest

from freecad_polarfill.errors import FillError
from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods import get

from polar_cases import edge_metrics, pole_spread, sphere_ngon, sphere_round

R_SPHERE = 2.0


def _truth(S):
    u, v = np.meshgrid(np.linspace(0, 1, 120), np.linspace(0, 1, 30))
    return np.abs(np.linalg.norm(S.evaluate(u.ravel(), v.ravel()), axis=1) - R_SPHERE).max()


@pytest.mark.parametrize("n", [1, 3, 5, 8, 12])
def test_sphere_hole_g2(n):
    hole = sphere_round() if n == 1 else sphere_ngon(n, phase=0.3)
    (S,), rep = get("polar")(hole)
    assert S.weights.min() > 0 and S.degree_v == 5 and S.degree_u == 6
    g0, g1, _ = edge_metrics(S, hole, rep["pole"], trim=0.01)
    assert g0 <= 1e-7 and g1 <= 2e-3
    assert edge_metrics(S, hole, rep["pole"], trim=0.1)[2] <= 1e-3   # middle 80 %
    # exact sphere curvature at the pole, pole on the sphere
    assert np.allclose(rep["principal_curvatures"], -1 / R_SPHERE, atol=2e-3)
    assert abs(np.linalg.norm(rep["pole"]) - R_SPHERE) < 1e-4
    sp = pole_spread(S)
    assert sp[0] > sp[1] > sp[2] and sp[2] < 1e-2
    assert _truth(S) < 3e-3 * R_SPHERE
    assert all(c["curvature_mismatch_rel"] < 1e-8 for c in rep["corners"])


def test_options_and_degree():
    hole = sphere_ngon(4)
    (S,), rep = get("polar")(hole, continuity=1, radial_degree=7,
                             pole=[0, 0, R_SPHERE], normal=[0, 0, 1],
                             curvatures=(-0.5, 0.0, -0.5))
    assert S.degree_v == 7 and rep["L"] == -0.5
    assert np.allclose(S.points[0, 0], [0, 0, R_SPHERE])
    g0, g1, g2 = edge_metrics(S, hole, rep["pole"], trim=0.1)
    assert g0 <= 1e-7 and g1 <= 2e-3 and g2 <= 1e-3


def test_bad_input_names_side():
    hole = sphere_ngon(3)
    with pytest.raises(FillError, match="continuity"):
        get("polar")(hole, continuity=3)
    bad = Hole([Side(s.C, s.D, None, name=s.name) for s in hole.sides])
    with pytest.raises(FillError, match="arc2"):
        get("polar")(bad)
    assert get("polar")(bad, continuity=1)[0][0].weights.min() > 0
