"""Batched input handling of the Coons fill: knot smoothing, flat-corner flags, alpha."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import inner, merge, prepare
from freecad_polarfill.nurbs import Curve

from coons_cases import sphere_hole

T = np.linspace(0.0, 1.0, 97)


def _smooth_curve(rng, p, inner_knots, d=4):
    U = np.r_[np.zeros(p + 1), inner_knots, np.ones(p + 1)]
    return Curve(p, U, rng.normal(size=(U.size - p - 1, d)))


def _fake_bezier(c, at=(0.3, 0.6)):
    """The same curve with knots raised to multiplicity p (fitted jets look like this)."""
    for u in at:
        c = c.insert_knot(u, c.degree - 1)
    return c


def test_smooth_all_matches_one_by_one_on_unrelated_curves():
    rng = np.random.default_rng(21)
    a = _fake_bezier(_smooth_curve(rng, 5, [0.3, 0.6]))
    b = _fake_bezier(_smooth_curve(rng, 4, [0.3, 0.45, 0.6]), at=(0.45,))
    got = prepare.smooth_all([a, b], [0.0, 0.0])
    for c, g in zip((a, b), got):
        one = prepare.smooth_knots(c)
        assert np.array_equal(g.knots, one.knots)
        assert np.abs(g.cpw - one.cpw).max() <= 1e-12
        assert g.n_ctrl < c.n_ctrl and np.abs(g(T) - c(T)).max() <= 1e-11


def test_side_with_shared_knots_is_refitted_once(monkeypatch):
    """C and D on the same knots (a fitted side) share one least-squares solve; a curve
    whose knots really jump keeps them, the other one is lowered in the common space."""
    rng = np.random.default_rng(4)
    c = _fake_bezier(_smooth_curve(rng, 5, [0.3, 0.6]))
    kinked = c.cpw.copy()
    j = int(np.searchsorted(c.knots, 0.3, side="right")) - c.degree
    kinked[j + 1, :3] += 0.5                               # a real jump at 0.3
    d = Curve.from_homogeneous(c.degree, c.knots, kinked, rational=False)
    calls = []
    real = prepare._refit
    monkeypatch.setattr(prepare, "_refit", lambda *a: calls.append(a[0].dim) or real(*a))
    out_c, out_d = prepare.smooth_all([c, d], [0.0, 0.0])
    assert calls == [2 * (c.dim + 1)]                      # one solve, both cpw side by side
    assert np.array_equal(out_c.knots, out_d.knots)
    assert out_c.n_ctrl < c.n_ctrl and out_c.n_ctrl == out_d.n_ctrl
    assert np.abs(out_c(T) - c(T)).max() <= 1e-11 and np.abs(out_d(T) - d(T)).max() <= 1e-11
    mult = lambda u, k: int(np.count_nonzero(np.abs(k - u) < 1e-12))   # noqa: E731
    assert mult(0.3, out_d.knots) >= 2 and mult(0.6, out_d.knots) < c.degree


@pytest.mark.parametrize("n, jitter", [(4, 0.0), (5, 0.2), (6, 0.1)])
def test_flat_flags_are_is_flat(n, jitter):
    sides = prepare.prepare(sphere_hole(n, jitter=jitter, seed=n))
    want = [merge.is_flat(sides[k - 1], s) for k, s in enumerate(sides)]
    assert prepare.flat_flags(sides).tolist() == want


def test_flat_flags_see_a_split_side():
    """A 1-sided hole is split into three pieces of one smooth curve: all corners flat."""
    from coons_cases import circle_hole
    hole = circle_hole()
    triples = prepare.split_sides(hole.sides, smooth=True)
    assert len(triples) == 3
    sides = prepare.prepare(hole)
    assert prepare.flat_flags(sides).all()
    assert all(merge.is_flat(sides[k - 1], s) for k, s in enumerate(sides))


def test_solve_alpha_speeds_agree():
    """The float form of g (eq. 9 with eq. 11 inside) gives equal speeds at 0, 1/2, 1."""
    rng = np.random.default_rng(9)
    for _ in range(40):
        p0, p3 = rng.normal(size=3), rng.normal(size=3)
        ts, te = (v / np.linalg.norm(v) for v in rng.normal(size=(2, 3)))
        w0, w3, wt = rng.uniform(0.6, 1.8), rng.uniform(0.6, 1.8), rng.uniform(-0.1, 0.3)
        a = inner.solve_alpha(p0, p3, ts, te, w0, w3, wt)
        cpw = inner._homogeneous_cubic(p0, p3, ts, te, w0, w3, wt, a)
        assert inner._mid_speed(cpw) == pytest.approx(a, rel=1e-12)
        cub = Curve.from_homogeneous(3, inner.BEZ3, cpw, rational=True)
        ends = cub.evaluate(np.array([0.0, 1.0]), 1)[:, 1]
        np.testing.assert_allclose(np.linalg.norm(ends, axis=1), [a, a], rtol=1e-12)
