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


#: Pole spread at the float noise of curvature evaluation on a cap at the origin.
FLOAT_FLOOR = 1e-9


def _centred_fill(hole, pole, **options):
    """The cap of ``hole`` translated by ``-pole`` before filling (pole at the origin)."""
    def move(c):
        cpw = c.cpw.copy()
        cpw[:, :3] -= np.asarray(pole) * cpw[:, 3:]
        return c.with_cpw(cpw)
    moved = Hole([Side(move(s.C), s.D, s.E, name=s.name) for s in hole.sides])
    (S,), rep = get("polar")(moved, **options)
    assert np.linalg.norm(rep["pole"]) < 1e-12
    return S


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
    sp = pole_spread(_at_pole(S, rep["pole"]))
    assert sp[0] > sp[1] and sp[1] < 1e-4 and sp[2] < 3e-3
    # convergence at the pole (normal part of S_vvv(0) = 0, fourth-order term a
    # quartic form), measured on the cap of the same hole moved so that its pole is
    # the origin: no rounding of |P0| in the stored poles (~ eps |P0| / v)
    sp = pole_spread(_centred_fill(hole, rep["pole"]))
    assert sp[0] < 1e-4 and sp[2] < 1e-6
    assert all(b < a / 15 or b < FLOAT_FLOOR for a, b in zip(sp, sp[1:]))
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
    (S6,), rep6 = get("polar")(hole, radial_degree=6, pole_quartic=False)
    sp5 = pole_spread(_at_pole(S5, rep5["pole"]))
    sp6 = pole_spread(_at_pole(S6, rep6["pole"]))
    assert 5 < sp5[1] / sp5[2] < 20            # linear
    assert sp6[1] / sp6[2] > 30                 # quadratic
    assert sp5[2] > 100 * sp6[2]
    # the quartic correction keeps the pole data and makes the O(v^2) term vanish
    spq = pole_spread(_centred_fill(hole, rep6["pole"]))
    sp6c = pole_spread(_centred_fill(hole, rep6["pole"], pole_quartic=False))
    assert spq[0] < sp6c[0] / 10 and spq[1] < sp6c[1] / 50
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


def test_pole_quartic_keeps_pole_data_and_makes_a_quartic_form():
    """quartic.smooth_pole_quartic: rows 0-2 and the normal part of row 3 are kept,
    the non-form part of F4 (relative) falls by orders of magnitude."""
    hole = sphere_ngon(5, phase=0.3)
    (Sq,), rq = get("polar")(hole)
    (S0,), r0 = get("polar")(hole, pole_quartic=False)
    before, after = rq["pole_quartic_residual"]
    assert r0["pole_quartic_residual"] is None
    assert before > 1e-3 and after < before / 1e3
    u = np.linspace(0, 1, 41)
    d0, dq = (S.derivatives(u, np.zeros_like(u), 2) for S in (S0, Sq))
    assert np.allclose(d0, dq, atol=1e-10)          # P0, D_v, D_vv unchanged
    n = rq["normal"]
    t0, tq = (hermite.start_third(S.cpw[:, :7]) for S in (S0, Sq))
    assert np.abs((tq - t0)[:, :3] @ n).max() < 1e-9 * np.abs(t0).max()
    assert np.abs(tq - t0).max() > 1e-6 * np.abs(t0).max()   # the tangential part moved


def test_very_short_side_does_not_fold():
    """A side 1 % of the others (robustness issue: the cap folded, g1 = 180 deg)."""
    from polar_cases import sphere_short_side
    hole = sphere_short_side()
    lengths = [np.linalg.norm(s.C(np.array([1.0]))[0] - s.C(np.array([0.0]))[0])
               for s in hole.sides]
    assert hole.n == 6 and min(lengths) < 0.02 * max(lengths)
    (S,), rep = get("polar")(hole)
    assert edge_metrics(S, hole, rep["pole"], trim=0.01)[0] <= 1e-7
    long = list(range(1, 6))
    assert edge_metrics(S, hole, rep["pole"], trim=0.01, sides=long)[1] <= 2e-3
    assert edge_metrics(S, hole, rep["pole"], trim=0.1, sides=long)[2] <= 1e-3
    # the short side itself (known gap: its G2 on the middle 80 % is ~7e-3)
    _, g1, g2 = edge_metrics(S, hole, rep["pole"], trim=0.1, sides=[0])
    assert g1 <= 2e-3 and g2 <= 1e-2
    # no fold: S_u x S_v points out of the sphere everywhere off the pole and corners
    u, v = np.meshgrid(np.linspace(0, 1, 1201), np.linspace(0.02, 0.98, 25))
    d = S.derivatives(u.ravel(), v.ravel(), 1)
    nrm = np.cross(d[:, 1, 0], d[:, 0, 1])
    cos = (nrm * d[:, 0, 0]).sum(1) / np.linalg.norm(nrm, axis=1) / R_SPHERE
    assert cos.min() > 0.99
    assert _truth(S) < 1e-3 * R_SPHERE


@pytest.mark.parametrize("scale", [1e-3, 1e4])
def test_relative_figures_do_not_depend_on_scale(scale):
    """The same hole at 1e-3 and 1e4 times the size: the same relative figures."""
    ref_hole, hole = sphere_ngon(5, phase=0.3), sphere_ngon(5, r=R_SPHERE * scale, phase=0.3)
    (S0,), r0 = get("polar")(ref_hole)
    (S,), r = get("polar")(hole)
    assert S.shape == S0.shape and r["spans_per_side"] == r0["spans_per_side"]
    assert np.allclose(S.points / scale, S0.points, rtol=0, atol=1e-9 * R_SPHERE)
    m0 = edge_metrics(S0, ref_hole, r0["pole"], trim=0.1)
    m = edge_metrics(S, hole, r["pole"], trim=0.1)
    assert m[0] == pytest.approx(m0[0], rel=1e-2, abs=1e-12)
    # G1 in degrees through arccos of a cosine near 1: resolved to ~sqrt(2 eps) rad = 1.2e-6 deg
    assert m[1] == pytest.approx(m0[1], rel=1e-3, abs=3e-6)
    assert m[2] == pytest.approx(m0[2], rel=1e-3)
    assert np.allclose(np.array(r["principal_curvatures"]) * scale, r0["principal_curvatures"],
                       rtol=1e-9)
