"""Shi 2013 §7: hole filling with one G2 polar cap, checked on analytic sphere holes."""
import numpy as np
import pytest

from freecad_polarfill.errors import FillError
from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods import get

from freecad_polarfill.methods.polar import hermite
from freecad_polarfill.nurbs.surface import Surface

from polar_cases import edge_metrics, pole_spread, sphere_ngon, sphere_round

R_SPHERE = 2.0


def _at_pole(S, pole):
    """The same surface translated so that its pole is the origin.

    Curvature on a ring of radius v needs the O(v^2) normal part of S_uu; with
    the pole at |P0| ~ 2 the float cancellation in sum_i N_i''(u) P_i is
    eps |P0| (p / h)^2 ~ 1e-10, i.e. ~1e-3 relative at v = 1e-4; translating
    removes it and shows the cap's own convergence.
    """
    cpw = S.cpw.copy()
    cpw[..., :3] -= pole
    return Surface.from_homogeneous(S.degree_u, S.degree_v, S.knots_u, S.knots_v, cpw,
                                    rational=False, periodic_u=True)


def _truth(S):
    u, v = np.meshgrid(np.linspace(0, 1, 120), np.linspace(0, 1, 30))
    return np.abs(np.linalg.norm(S.evaluate(u.ravel(), v.ravel()), axis=1) - R_SPHERE).max()


@pytest.mark.parametrize("n", [1, 3, 5, 8, 12])
def test_sphere_hole_g2(n):
    hole = sphere_round() if n == 1 else sphere_ngon(n, phase=0.3)
    (S,), rep = get("polar")(hole)
    assert S.weights.min() > 0 and S.degree_v == 6 and S.degree_u == 6
    g0, g1, _ = edge_metrics(S, hole, rep["pole"], trim=0.01)
    assert g0 <= 1e-7 and g1 <= 2e-3
    assert edge_metrics(S, hole, rep["pole"], trim=0.1)[2] <= 1e-3   # middle 80 %
    # exact sphere curvature at the pole, pole on the sphere
    assert np.allclose(rep["principal_curvatures"], -1 / R_SPHERE, atol=2e-3)
    assert abs(np.linalg.norm(rep["pole"]) - R_SPHERE) < 1e-4
    sp = pole_spread(S)
    assert sp[0] > sp[1] and sp[1] < 1e-4 and sp[2] < 3e-3
    # quadratic convergence at the pole (normal part of S_vvv(0) = 0)
    sp = pole_spread(_at_pole(S, rep["pole"]))
    assert sp[0] < 1e-3 and sp[1] < sp[0] / 15 and sp[2] < sp[1] / 15 and sp[2] < 1e-6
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


def test_pole_third_derivative_gives_quadratic_spread():
    """Radial degree 5 (free S_vvv) converges linearly, 6 (normal S_vvv = 0) quadratically."""
    hole = sphere_ngon(4, phase=0.3)
    (S5,), rep5 = get("polar")(hole, radial_degree=5)
    (S6,), rep6 = get("polar")(hole, radial_degree=6)
    sp5 = pole_spread(_at_pole(S5, rep5["pole"]))
    sp6 = pole_spread(_at_pole(S6, rep6["pole"]))
    assert 5 < sp5[1] / sp5[2] < 20            # linear
    assert sp6[1] / sp6[2] > 30                 # quadratic
    assert sp5[2] > 100 * sp6[2]
    # the same boundary and pole data: pole, first and second rings agree
    for k in range(3):
        d5 = S5.derivatives(np.linspace(0, 1, 7), np.zeros(7), 2)
        d6 = S6.derivatives(np.linspace(0, 1, 7), np.zeros(7), 2)
        assert np.allclose(d5[:, 0, k], d6[:, 0, k], atol=1e-10)


def test_hermite_third_row():
    rng = np.random.default_rng(11)
    start = [np.c_[rng.normal(size=(5, 3)), w] for w in (np.ones((5, 1)), np.zeros((5, 1)),
                                                         np.zeros((5, 1)))]
    end = [np.c_[rng.normal(size=(5, 3)), w] for w in (np.ones((5, 1)), np.zeros((5, 1)),
                                                       np.zeros((5, 1)))]
    n = np.array([0.0, 0.6, 0.8])
    third = hermite.pole_third(start, end, n)
    assert np.allclose(third[:, :3] @ n, 0, atol=1e-12)
    for q in (6, 8):
        rows = hermite.bezier_rows(start, end, q, third)
        assert np.allclose(hermite.start_third(rows), third, atol=1e-9)
        r = rows
        assert np.allclose(q * (r[:, 1] - r[:, 0]), start[1], atol=1e-12)
        assert np.allclose(q * (q - 1) * (r[:, 2] - 2 * r[:, 1] + r[:, 0]), start[2], atol=1e-9)
        assert np.allclose(r[:, -1], end[0], atol=1e-12)
        assert np.allclose(q * (r[:, -1] - r[:, -2]), end[1], atol=1e-11)
        assert np.allclose(q * (q - 1) * (r[:, -1] - 2 * r[:, -2] + r[:, -3]), end[2], atol=1e-9)
    with pytest.raises(FillError, match="radial_degree >= 6"):
        hermite.bezier_rows(start, end, 5, third)
