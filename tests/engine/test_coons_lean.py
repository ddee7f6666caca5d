"""Boundary cross derivatives in the lean space (methods/coons/bcross.py): fewer poles,
same end vectors, tangent planes within the tolerance, the exact space as fallback."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import bcross, fill as coons_fill
from freecad_polarfill.methods.coons.boundary import split_halves
from freecad_polarfill.methods.coons.prepare import prepare
from freecad_polarfill.methods.coons.spline4 import spline
from freecad_polarfill.methods.coons.splines import angle_deg, plane_normals

from coons_cases import sphere_hole

T = np.linspace(0.0, 1.0, 801)
TOL = 0.005                                  # degrees (APPROX_SHARE * 0.1)


def _halves(hole):
    out, inn = split_halves(prepare(hole))
    n = len(out)
    halves = [h for k in range(n) for h in (out[k], inn[k])]
    rng = np.random.default_rng(3)
    starts, ends = [], []
    for h in halves:               # end vectors in the tangent 3-space: (F, H', H) mixes
        e, f = bcross.end_data(spline(h.edge)), bcross.end_data(spline(h.field))
        c = rng.uniform(0.5, 1.5, (2, 3)) * [1.0, 0.3, 0.1]
        starts.append(c[0, 0] * f[0, 0] + c[0, 1] * e[0, 1] + c[0, 2] * e[0, 0])
        ends.append(c[1, 0] * f[1, 0] + c[1, 1] * e[1, 1] + c[1, 2] * e[1, 0])
    return halves, starts, ends


def _kinked(hole, amount=1e-4, seed=5):
    """The halves of ``hole`` with their edges' interior poles moved by ``amount``
    (relative): real jumps of the top derivative at the knots, fields kept."""
    halves, starts, ends = _halves(hole)
    rng = np.random.default_rng(seed)
    out = []
    for h in halves:
        e = spline(h.edge)
        P = e.points.copy()
        P[2:-2, :3] += amount * np.abs(P[:, :3]).max() * rng.normal(size=P[2:-2, :3].shape)
        out.append(type(h)(type(e)(e.degree, e.knots, P), h.field, h.side))
    return out, starts, ends


REFINED = [0.3, 0.55, 0.8]


def assert_ends_and_planes(h, got, exact, s, e, t=T):
    """One half's field ``got`` (spline, ratio) against the exact-space ``exact``: the same
    ratio, §7.1's end vectors s, e exactly, tangent planes within TOL at the samples t."""
    (dg, rg), (de, re) = got, exact
    assert rg == re
    scale = np.abs(de.points).max()
    for x, want in ((0, s), (1, e)):                     # §7.1's end conditions, exact
        assert np.abs(dg(float(x))[0] - want).max() <= 1e-12 * scale
    na, nb = plane_normals(h.edge, dg, t), plane_normals(h.edge, de, t)
    assert angle_deg(na, nb).max() <= TOL


@pytest.mark.parametrize("make", [lambda: _halves(sphere_hole(4, refine=REFINED)),
                                  lambda: _kinked(sphere_hole(4, refine=REFINED)),
                                  lambda: _kinked(sphere_hole(5, jitter=0.3, refine=REFINED))])
def test_lean_fields_are_smaller_keep_ends_and_planes(make):
    halves, starts, ends = make()
    names = [f"half {i}" for i in range(len(halves))]
    exact = bcross.cross_fields(halves, starts, ends, names)
    lean = bcross.cross_fields(halves, starts, ends, names, tolerance=TOL)
    saved = 0
    for h, (de, re), (dl, rl), s, e in zip(halves, exact, lean, starts, ends):
        # the leaner space (bcross._lean_spaces) is one degree below the exact one
        assert de.degree - 1 <= dl.degree <= de.degree and dl.n_ctrl <= de.n_ctrl
        saved += de.n_ctrl - dl.n_ctrl
        assert_ends_and_planes(h, (dl, rl), (de, re), s, e)
    assert saved >= len(halves)                          # at least one pole per half


def test_zero_tolerance_falls_back_to_the_exact_space():
    halves, starts, ends = _kinked(sphere_hole(4, refine=REFINED), amount=3e-2)
    names = [f"half {i}" for i in range(len(halves))]
    exact = bcross.cross_fields(halves, starts, ends, names)
    lean = bcross.cross_fields(halves, starts, ends, names, tolerance=TOL)
    zero = bcross.cross_fields(halves, starts, ends, names, tolerance=0.0)
    changed = [i for i, (a, b) in enumerate(zip(exact, lean)) if a[0].n_ctrl != b[0].n_ctrl]
    assert changed
    for i in changed:                                    # angle > 0 there: exact space
        assert zero[i][0].n_ctrl == exact[i][0].n_ctrl
        assert np.abs(zero[i][0].points - exact[i][0].points).max() <= 1e-13 * np.abs(
            exact[i][0].points).max()


@pytest.mark.parametrize("eps", [1.0, 0.1, 0.01])
def test_fill_nets_shrink_quality_kept(eps, monkeypatch):
    hole = sphere_hole(5, jitter=0.3, refine=REFINED)
    lean, rl = coons_fill.fill(hole, angular_tolerance=eps, measure=True)
    share = coons_fill.BUDGET_SHARE + coons_fill.APPROX_SHARE
    monkeypatch.setattr(coons_fill, "APPROX_SHARE", 0.0)  # every field in its exact space
    exact, re = coons_fill.fill(hole, angular_tolerance=eps, measure=True)
    count = lambda surfs: sum(S.cpw.shape[0] * S.cpw.shape[1] for S in surfs)   # noqa: E731
    assert count(lean) < count(exact)
    assert rl["min_weight"] > 0 and rl["engine_g0_max"] <= 1e-9
    assert rl["engine_g1_boundary_max_deg"] <= eps and rl["g1_inner_max_deg"] <= eps
    # on the boundary only one patch's field: its twist budget and its lean share (the
    # leaner space is one degree lower, so the twists' pole steps h / P, and the angles
    # they leave, differ from the exact fill's too: 0.148 against 0.097 deg at eps 1)
    assert rl["engine_g1_boundary_max_deg"] <= share * eps
    assert re["engine_g1_boundary_max_deg"] <= share * eps
