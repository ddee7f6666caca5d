"""Batched steps of the Coons back half (methods/coons/bcross.py, patch.py): halves or
patches with the same spaces are solved together, with the same numbers as one at a time."""
import numpy as np

from freecad_polarfill.methods.coons import bcross, fill as coons_fill
from freecad_polarfill.methods.coons.boundary import split_halves
from freecad_polarfill.methods.coons.patch import coons_patch, coons_patches
from freecad_polarfill.methods.coons.prepare import prepare

from coons_cases import sphere_hole
from test_coons_lean import TOL, _halves, _kinked


def _one_at_a_time(halves, starts, ends, tol):
    return [bcross.cross_fields([h], [s], [e], ["h"], tol)[0]
            for h, s, e in zip(halves, starts, ends)]


def test_lean_fields_of_a_group_equal_those_of_single_halves():
    halves, starts, ends = _halves(sphere_hole(5, jitter=0.3, seed=4))
    keys = {(h.edge.knots.tobytes(), h.field.knots.tobytes()) for h in halves}
    assert len(keys) < len(halves)                     # some halves really share a space
    batch = bcross.cross_fields(halves, starts, ends, ["h"] * len(halves), TOL)
    single = _one_at_a_time(halves, starts, ends, TOL)
    for (d, r), (d1, r1) in zip(batch, single):
        assert d.points.shape == d1.points.shape
        np.testing.assert_allclose(d.knots, d1.knots, rtol=0, atol=0)
        scale = np.abs(d1.points).max()
        assert np.abs(d.points - d1.points).max() <= 1e-13 * scale
        assert r == r1


def test_lean_group_decides_per_half():
    """Kinked edges (test_coons_lean): at tolerance 0 the halves that tilt fall back to
    the exact space one by one, the others stay lean, as one half at a time."""
    halves, starts, ends = _kinked(sphere_hole(4, refine=[0.25, 0.5, 0.75]))
    for tol in (0.0, TOL):
        batch = bcross.cross_fields(halves, starts, ends, ["h"] * len(halves), tol)
        single = _one_at_a_time(halves, starts, ends, tol)
        assert [d.n_ctrl for d, _ in batch] == [d.n_ctrl for d, _ in single]
        for (d, _), (d1, _) in zip(batch, single):
            assert np.abs(d.points - d1.points).max() <= 1e-13 * np.abs(d1.points).max()
    exact = bcross.cross_fields(halves, starts, ends, ["h"] * len(halves), None)
    zero = bcross.cross_fields(halves, starts, ends, ["h"] * len(halves), 0.0)
    assert any(a.n_ctrl == b.n_ctrl for (a, _), (b, _) in zip(zero, exact))


def test_batched_patches_equal_single_patches():
    hole = sphere_hole(6, jitter=0.2, seed=2)
    sides = prepare(hole)
    out, inn = split_halves(sides)
    cen = coons_fill.centre(sides)
    ci, _ = coons_fill.inner_curves(cen, sides)
    xa, xb = coons_fill.inner_cross(ci, out, inn, cen)
    corners = coons_fill.impose_all(coons_fill.all_corner_twists(out, inn, ci, xa, xb), 0.045)
    batch = coons_patches([(cd.curves(), cd.twists) for cd in corners])
    for cd, (S, lin) in zip(corners, batch):
        S1, lin1 = coons_patch(*cd.curves(), cd.twists)
        assert S.cpw.shape == S1.cpw.shape and lin == lin1
        assert np.abs(S.cpw - S1.cpw).max() <= 1e-13 * np.abs(S1.cpw).max()
        assert S.cpw[..., 3].min() > 0.0
