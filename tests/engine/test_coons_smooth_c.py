"""prepare.split_sides lowers fake knot multiplicities of the boundaries C only; the
cross derivatives D are kept as given (their refit changed no figure, only a pole row
here and there, at 12 % of the engine time on the fitted bench holes)."""
import numpy as np
import pytest

from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods.coons import fill as coons_fill, prepare

from coons_cases import sphere_hole

T = np.linspace(0.0, 1.0, 97)


def _fake(c, at=(0.3, 0.6)):
    """The same curve with knots of multiplicity p (how fitted jets join their pieces)."""
    for u in at:
        c = c.insert_knot(u, c.degree - 1)
    return c


def _faked_hole(n=5, seed=3, fit=0.0):
    base = sphere_hole(n, jitter=0.2, seed=seed, elevate=3)
    sides = [Side(_fake(s.C), _fake(s.D), None, name=s.name, exact=not fit,
                  fit_error=np.full(3, fit)) for s in base.sides]
    return base, Hole(sides)


def _old_split_sides(sides, with_tol=False, smooth=False):
    """split_sides as it was: C and D both smoothed."""
    tols = [prepare._fit_tol(s) for s in sides]
    curves = [c for s in sides for c in (s.C, s.D)]
    curves = prepare.smooth_all(curves, [t for t in tols for _ in (0, 1)])
    return [(curves[2 * i], curves[2 * i + 1], s.name) for i, s in enumerate(sides)]


@pytest.mark.parametrize("fit", [0.0, 1e-9])
def test_split_sides_smooths_the_boundaries_only(fit):
    base, hole = _faked_hole(fit=fit)
    got = prepare.split_sides(hole.sides, smooth=True)
    old = _old_split_sides(hole.sides)
    for (C, D, _), (C0, D0, _), s, b in zip(got, old, hole.sides, base.sides):
        assert C.n_ctrl < s.C.n_ctrl                         # fake knots lowered ...
        assert np.array_equal(C.knots, C0.knots) and np.array_equal(C.cpw, C0.cpw)
        assert np.abs(C(T) - b.C(T)).max() <= 1e-10          # ... the same curve
        assert D is s.D                                      # the field as given
        assert D0.n_ctrl < s.D.n_ctrl                        # (the old pass refitted it)


@pytest.mark.parametrize("eps", [1.0, 0.1, 0.01])
def test_fill_figures_do_not_need_the_field_refit(eps, monkeypatch):
    _, hole = _faked_hole()
    surfs, rep = coons_fill.fill(hole, angular_tolerance=eps, measure=True)
    monkeypatch.setattr(prepare, "split_sides", _old_split_sides)
    ref, rr = coons_fill.fill(hole, angular_tolerance=eps, measure=True)
    assert rep["min_weight"] > 0
    assert abs(rep["engine_g0_max"] - rr["engine_g0_max"]) <= 1e-12
    assert rep["engine_g0_max"] <= 1e-9
    share = coons_fill.BUDGET_SHARE + coons_fill.APPROX_SHARE    # one field on the boundary
    for r in (rep, rr):
        assert r["engine_g1_boundary_max_deg"] <= share * eps
        assert r["g1_inner_max_deg"] <= eps and r["engine_g1_inside_max_deg"] <= eps
    # the field's fake knots stay: a pole row each where C's knot is lowered
    poles = lambda ss: sum(S.cpw.shape[0] * S.cpw.shape[1] for S in ss)    # noqa: E731
    assert poles(ref) <= poles(surfs) <= 1.5 * poles(ref)
