"""Shi 2013 §6: reformation of a polar surface to G2 at its pole, both strategies."""
import numpy as np
import pytest

from freecad_polarfill.methods.polar.construct import polar_surface
from freecad_polarfill.methods.polar.reform import reform_polar_g2

from polar_cases import pole_spread


def _perturbed(seed, tilt=0.0):
    S = polar_surface([0, 0, 0], [0, 0, 1], L=0.5, R=0.2)
    rng = np.random.default_rng(seed)
    cpw = S.cpw.copy()
    cpw[:, 2, :3] += 0.05 * rng.standard_normal((cpw.shape[0], 3))
    cpw[:, 1, 2] += tilt * rng.standard_normal(cpw.shape[0])
    return S.with_cpw(cpw)


@pytest.mark.parametrize("keep", [False, True])
def test_reform_keeps_pole_and_first_ring(keep):
    B = _perturbed(3).reverse("v")                        # pole at v = 1
    T, rep = reform_polar_g2(B, keep_control_points=keep)
    assert rep["before"]["g2_rel"] > 0.1
    u = np.linspace(0, 1, 41)
    for s in (B, T):
        assert np.allclose(s.points[0, -1], s.points[5, -1])
    old = B.derivatives(u, np.ones_like(u), 1)
    new = T.derivatives(u, np.ones_like(u), 1)
    assert np.abs(new[:, 0, 0] - old[:, 0, 0]).max() < 1e-12      # pole
    assert np.abs(new[:, 0, 1] - old[:, 0, 1]).max() < 1e-12      # D_v (first ring)
    if keep:
        assert T.shape == B.shape and (T.degree_u, T.degree_v) == (6, 3)
        assert np.allclose(T.weights, B.weights) and rep["after"]["g2_rel"] < 1e-4
    else:
        assert (T.degree_u, T.degree_v) == (12, 3) and rep["after"]["g2_rel"] < 1e-10
    sp = pole_spread(T.reverse("v"))
    assert sp[0] > sp[1] > sp[2] and sp[2] <= (2.5e-3 if keep else 1e-3)


def test_reform_projects_non_g1_ring():
    T, rep = reform_polar_g2(_perturbed(5, tilt=0.01))
    assert rep["before"]["g1_residual"] > 1e-3 and rep["after"]["g1_residual"] < 1e-11
    assert rep["after"]["g2_rel"] < 1e-10
