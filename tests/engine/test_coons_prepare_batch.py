"""Batched input handling of the Coons fill: knot smoothing, flat-corner flags, alpha."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import inner, merge, prepare
from freecad_polarfill.methods.coons.splines import at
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


def _mult(u, knots):
    return int(np.count_nonzero(np.abs(knots - u) < 1e-12))


def _counting_refit(monkeypatch):
    calls = []
    real = prepare._refit
    monkeypatch.setattr(prepare, "_refit", lambda *a: calls.append(a[0].dim) or real(*a))
    return calls


def test_side_with_shared_knots_is_refitted_once(monkeypatch):
    """C and D on the same knots, both smooth there (a fitted side), share one
    least-squares solve, and each comes out as smoothed on its own."""
    rng = np.random.default_rng(4)
    c = _fake_bezier(_smooth_curve(rng, 5, [0.3, 0.6]))
    d = _fake_bezier(_smooth_curve(rng, 5, [0.3, 0.6]))
    assert np.array_equal(c.knots, d.knots)
    one = [prepare.smooth_knots(x) for x in (c, d)]
    calls = _counting_refit(monkeypatch)
    got = prepare.smooth_all([c, d], [0.0, 0.0])
    assert calls == [2 * (c.dim + 1)]                      # one solve, both cpw side by side
    for x, g, o in zip((c, d), got, one):
        assert np.array_equal(g.knots, o.knots) and np.abs(g.cpw - o.cpw).max() <= 1e-12
        assert g.n_ctrl < x.n_ctrl and np.abs(g(T) - x(T)).max() <= 1e-11
        assert _mult(0.3, g.knots) == 1 and _mult(0.6, g.knots) == 1


def test_shared_knots_do_not_lend_a_jump_to_the_smooth_curve(monkeypatch):
    """C and D on the same knots where only D really jumps at 0.3: C is still lowered
    there (its own space), D keeps the jump.  A common space with the larger
    multiplicities gave C back its C0 knots, and the Coons fill of the random
    3-hole (seed 0, radius 0.8, centre (3, 2.4)) folded: G1 166 deg."""
    rng = np.random.default_rng(4)
    c = _fake_bezier(_smooth_curve(rng, 5, [0.3, 0.6]))
    kinked = c.cpw.copy()
    j = int(np.searchsorted(c.knots, 0.3, side="right")) - c.degree
    kinked[j + 1, :3] += 0.5                               # a real jump at 0.3
    d = Curve.from_homogeneous(c.degree, c.knots, kinked, rational=False)
    one = [prepare.smooth_knots(x) for x in (c, d)]
    calls = _counting_refit(monkeypatch)
    out_c, out_d = prepare.smooth_all([c, d], [0.0, 0.0])
    assert calls == [c.dim + 1, d.dim + 1]                 # different spaces: a solve each
    for x, g, o in zip((c, d), (out_c, out_d), one):
        assert np.array_equal(g.knots, o.knots) and np.abs(g.cpw - o.cpw).max() <= 1e-12
        assert np.abs(g(T) - x(T)).max() <= 1e-11
    assert _mult(0.3, out_c.knots) == 1 and _mult(0.6, out_c.knots) == 1
    assert _mult(0.3, out_d.knots) >= 2 and _mult(0.6, out_d.knots) < c.degree
    u = np.array([0.3 - 1e-9, 0.3 + 1e-9])
    tan = out_c.evaluate(u, 1)[:, 1]
    assert np.abs(tan[0] - tan[1]).max() <= 1e-6 * np.abs(tan).max()   # C1 at 0.3


def _flat_by_definition(prev, side):
    """Tangents and normals C' x D at the corner agree within JOIN_DEG, one corner."""
    def frame(s, t):
        c, f = at(s.Cw, t, 1), at(s.Fw, t)[0]                          # (2, 4), (4,)
        tan = c[1, :3] * c[0, 3] - c[0, :3] * c[1, 3]
        return tan, np.cross(tan, f[:3] * c[0, 3] - c[0, :3] * f[3])
    (ta, na), (tb, nb) = frame(prev, 1.0), frame(side, 0.0)
    ang = lambda a, b: np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b),
                                                    -1, 1)))  # noqa: E731
    return bool(ang(ta, tb) < merge.JOIN_DEG and ang(na, nb) < merge.JOIN_DEG)


@pytest.mark.parametrize("n, jitter", [(4, 0.0), (5, 0.2), (6, 0.1)])
def test_flat_flags_are_the_definition(n, jitter):
    sides = prepare.prepare(sphere_hole(n, jitter=jitter, seed=n))
    want = [_flat_by_definition(sides[k - 1], s) for k, s in enumerate(sides)]
    assert prepare.flat_flags(sides).tolist() == want
    assert [merge.is_flat(sides[k - 1], s) for k, s in enumerate(sides)] == want


def test_flat_flags_see_a_split_side():
    """A 1-sided hole is split into three pieces of one smooth curve: all corners flat."""
    from coons_cases import circle_hole
    hole = circle_hole()
    triples = prepare.split_sides(hole.sides, smooth=True)
    assert len(triples) == 3
    sides = prepare.prepare(hole)
    assert prepare.flat_flags(sides).all()
    assert all(merge.is_flat(sides[k - 1], s) for k, s in enumerate(sides))
    assert all(_flat_by_definition(sides[k - 1], s) for k, s in enumerate(sides))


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
