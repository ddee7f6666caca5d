"""The leaner space of the boundary cross derivatives (bcross._lean_spaces, leaner=True):
``D~`` collocated in the merged space of F and H *without* the linear factor's extra
degree, where its tangent planes stay within the lean tolerance; else the lean space,
else the exact one.  Fewer poles (one degree less in both patch directions), the same
end vectors, G0, G1 within epsilon and positive weights."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import bcross, fill as coons_fill
from freecad_polarfill.methods.coons.spline4 import spline
from freecad_polarfill.methods.coons.splines import angle_deg, plane_normals

from coons_cases import bumped_paraboloid_hole, paraboloid_hole, sphere_hole
from test_coons_lean import REFINED, TOL, _halves, _kinked

T = np.linspace(0.0, 1.0, 801)
#: name: (hole, whether a leaner space is taken).  The polynomial paraboloid jets have
#: ``lambda H'`` in the lean space itself (exact, :func:`bcross._lean_spaces`' ``same``):
#: no leaner space is tried there, the fill is the one without it.
HOLES = {"sphere5": (lambda: sphere_hole(5, jitter=0.3, refine=REFINED), True),
         "sphere4_elev": (lambda: sphere_hole(4, elevate=2, refine=REFINED), True),
         "parab4": (lambda: paraboloid_hole(4, seed=2), False),
         "bumped": (lambda: bumped_paraboloid_hole(), False)}


def _no_leaner(monkeypatch):
    monkeypatch.setattr(bcross, "LEANER_MIN_DEGREE", 10 ** 6)


def _poles(surfs):
    return sum(S.cpw.shape[0] * S.cpw.shape[1] for S in surfs)


@pytest.mark.parametrize("amount", [0.0, 1e-4])
def test_leaner_fields_drop_a_degree_keep_ends_and_planes(amount, monkeypatch):
    halves, starts, ends = (_kinked(sphere_hole(5, jitter=0.3, refine=REFINED), amount)
                            if amount else _halves(sphere_hole(5, jitter=0.3, refine=REFINED)))
    names = [f"half {i}" for i in range(len(halves))]
    got = bcross.cross_fields(halves, starts, ends, names, tolerance=TOL)
    exact = bcross.cross_fields(halves, starts, ends, names)
    _no_leaner(monkeypatch)
    lean = bcross.cross_fields(halves, starts, ends, names, tolerance=TOL)
    dropped = 0
    for h, (dg, rg), (de, re), (dl, _), s, e in zip(halves, got, exact, lean, starts, ends):
        pH, pF = spline(h.edge).degree, spline(h.field).degree
        assert dg.degree in (max(pH, pF), de.degree) and dl.degree == de.degree
        dropped += dg.degree < dl.degree
        assert dg.n_ctrl <= dl.n_ctrl and rg == re
        scale = np.abs(de.points).max()
        for t, want in ((0, s), (1, e)):                 # §7.1's end conditions, exact
            assert np.abs(dg(float(t))[0] - want).max() <= 1e-12 * scale
        na, nb = plane_normals(h.edge, dg, T), plane_normals(h.edge, de, T)
        assert angle_deg(na, nb).max() <= TOL
    assert dropped >= len(halves) // 2


def test_leaner_space_that_tilts_the_planes_is_not_taken():
    """Edges kinked by 3e-2: the leaner (and lean) collocation leave the tolerance on
    some halves; those get a larger space and keep their planes."""
    halves, starts, ends = _kinked(sphere_hole(4, refine=REFINED), amount=3e-2)
    names = [f"half {i}" for i in range(len(halves))]
    got = bcross.cross_fields(halves, starts, ends, names, tolerance=TOL)
    exact = bcross.cross_fields(halves, starts, ends, names)
    kept = 0
    for h, (dg, _), (de, _) in zip(halves, got, exact):
        kept += dg.degree == de.degree
        na, nb = plane_normals(h.edge, dg, T), plane_normals(h.edge, de, T)
        assert angle_deg(na, nb).max() <= TOL
    assert kept > 0


@pytest.mark.parametrize("name", sorted(HOLES))
@pytest.mark.parametrize("eps", [1.0, 0.1, 0.01])
def test_fill_in_leaner_spaces_fewer_poles_same_quality(name, eps, monkeypatch):
    make, leaner = HOLES[name]
    hole = make()
    surfs, rep = coons_fill.fill(hole, angular_tolerance=eps, measure=True)
    _no_leaner(monkeypatch)
    ref, rr = coons_fill.fill(hole, angular_tolerance=eps, measure=True)
    if leaner:
        assert _poles(surfs) < 0.8 * _poles(ref)
    else:
        assert all(np.array_equal(a.cpw, b.cpw) for a, b in zip(surfs, ref))
    assert all(a[0] <= b[0] and a[1] <= b[1] for a, b in zip(rep["degrees"], rr["degrees"]))
    assert rep["min_weight"] > 0
    assert rep["engine_g0_max"] <= max(1e-9, 1.01 * rr["engine_g0_max"])
    assert rep["engine_g1_max_deg"] <= eps and rep["engine_g1_inside_max_deg"] <= eps
    # boundary: one patch's field, its twist budget and the lean share
    share = coons_fill.BUDGET_SHARE + coons_fill.APPROX_SHARE
    assert rep["engine_g1_boundary_max_deg"] <= share * eps
