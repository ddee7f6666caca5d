"""Shi 2013 §4-§5: construction of G2 polar surfaces and the pole conditions."""
import numpy as np
import pytest

from freecad_polarfill.errors import PolarFillError
from freecad_polarfill.methods.polar.conditions import pole_conditions
from freecad_polarfill.methods.polar.construct import (circle_alpha_beta, frame,
                                                        polar_surface)
from freecad_polarfill.nurbs.differential import principal_curvatures

from polar_cases import pole_spread

FIG6 = {"ellipsoidal": (1.0, 0.3), "saddle": (0.8, -0.5), "spherical": (0.7, 0.7)}


@pytest.mark.parametrize("name", sorted(FIG6))
def test_fig6_pole_is_g2(name):
    k1, k2 = FIG6[name]
    X, Y, N = frame([0.2, -0.3, 1.0], [1.0, 0.0, 0.0])
    S = polar_surface([1.0, 2.0, -1.0], N, X, Y, L=k1, R=k2, radius=1.5)
    assert (S.degree_u, S.degree_v) == (6, 3)
    c = pole_conditions(S)
    assert c["g1"] and c["g2"]
    assert np.allclose(np.sort(c["principal"]), np.sort([k1, k2]), atol=1e-10)
    # curvature spread on rings (pole at the origin: no cancellation at v = 1e-4)
    S0 = polar_surface([0.0, 0.0, 0.0], N, X, Y, L=k1, R=k2, radius=1.5)
    spread = pole_spread(S0, vs=(1e-1, 1e-2, 1e-3, 1e-4))
    assert spread[0] > spread[1] > spread[2] > spread[3]
    assert spread[3] <= 1e-6
    u = np.arange(16) / 16
    kk = principal_curvatures(S0.derivatives(u, np.full(16, 1e-5), 2))
    got = np.sort(np.c_[kk[0], kk[1]], axis=1)                   # (16, 2)
    want = np.sort([k1, k2])
    assert np.allclose(got, want, atol=1e-3) or np.allclose(got, np.sort([-k1, -k2]), atol=1e-3)


def test_rational_circle_pole():
    a, b = circle_alpha_beta()
    u = np.linspace(0, 1, 37)
    assert np.allclose(a(u)[:, 0] ** 2 + b(u)[:, 0] ** 2, 1.0, atol=1e-14)
    S = polar_surface([0, 0, 0], [0, 0, 1], alpha=a, beta=b, L=-0.4, R=0.9, radius=2.0)
    assert S.rational and S.weights.min() > 0
    d = S.derivatives(u, np.zeros_like(u), 1)[:, 0, 1]
    assert np.allclose(np.linalg.norm(d, axis=1), 2.0, atol=1e-12)   # |D_v| = radius
    c = pole_conditions(S)
    assert c["g2"] and np.allclose(sorted(c["principal"]), [-0.4, 0.9], atol=1e-10)
    assert pole_spread(S)[2] <= 1e-3


def test_conditions_detect_violations():
    S = polar_surface([0, 0, 0], [0, 0, 1], L=0.5, R=0.2)
    rng = np.random.default_rng(7)
    cpw = S.cpw.copy()
    cpw[3, 2, :3] += 0.02 * rng.standard_normal(3)
    c = pole_conditions(S.with_cpw(cpw))
    assert c["g1"] and not c["g2"] and c["g2_residual"] > 1e-3
    cpw = S.cpw.copy()
    cpw[5, 1, 2] += 0.01
    c = pole_conditions(S.with_cpw(cpw))
    assert not c["g1"] and c["g1_residual"] > 1e-3
    # pole on another side is found
    assert pole_conditions(S.reverse("v"))["where"] == "v1"


def test_bad_input():
    with pytest.raises(PolarFillError, match="normal"):
        polar_surface([0, 0, 0], [0, 0, 0])
    with pytest.raises(PolarFillError, match="parallel"):
        frame([0, 0, 1], [0, 0, 2])
