"""The boundary fit without the work it did not need (issue #4, seeded).

Checked: the ringing (:func:`fill._ringing`) on a known run; jump breaks
computed once per boundary; the corner
blends evaluated only where they do not vanish (same numbers); a first pass
ends when every piece of an n > 1 hole is within ``RETRY`` x its tolerance;
and sphere caps with their promised figures kept.
"""
import numpy as np
import pytest

from freecad_polarfill.methods.polar import breaks, fill, space
from freecad_polarfill.methods.polar.join import Boundary, bump_step
from polar_cases import edge_metrics, sphere_ngon, sphere_round
from test_polar_cap_breaks import _fitted_hole


def test_ringing_spreads_along_a_falling_run_and_wraps():
    ratio = np.array([100.0, 10.0, 1.0, 0.9, 0.5, 0.05, 40.0, 30.0])
    seed = np.zeros(8, bool)
    seed[0] = True
    # right: 10 <= 50, 1 <= 5, 0.9 > 0.5 stops; left (wrapping): 30 <= 50, 40 > 15 stops
    assert fill._ringing(seed, ratio).tolist() == [True, True, True, False, False, False,
                                                    False, True]


def test_jump_breaks_are_computed_once_and_read_only():
    hole = _fitted_hole(kink_side=1)
    bnd = Boundary(hole, fill.estimate_pole(hole)[0])
    first = breaks.jump_breaks(bnd)
    assert breaks.jump_breaks(bnd) is first
    assert all(not a.flags.writeable for a in first)
    smooth = Boundary(_fitted_hole(), bnd.O)
    u, k, t = breaks.jump_breaks(smooth)
    assert u.size == k.size == t.size == 0


def test_corner_blends_only_where_they_do_not_vanish():
    """data_cm evaluates the blends only where bump_step's argument is under 1: the
    same numbers as every point blended (bump_step is exactly 1 from there on),
    right at the blend ends t = d, 1 - d too, and in any batch."""
    hole = sphere_ngon(4, phase=0.3)
    O = fill.estimate_pole(hole)[0]
    bnd = Boundary(hole, O, blend=0.1)
    rng = np.random.default_rng(3)
    t = np.concatenate([rng.random(200), [0.0, 0.1, 0.9, 1.0, 0.1 - 1e-15, 0.9 + 1e-15,
                                          0.1 + 1e-15, 0.9 - 1e-15]])
    k = rng.integers(0, 4, t.size)
    got = bnd.data_cm(k, t)
    # the reference: the blends' tables zeroed, then every point blended
    plain = Boundary(hole, O, blend=0.1)
    e = {key: v.copy() for key, v in plain._end_tables().items()}
    for key in ("dv0", "dv1", "dvv0", "dvv1", "dw0", "dw1"):
        plain._ends[key] = np.zeros_like(e[key])
    full = plain.data_cm(k, t)
    ps, pe = 1 - bump_step(t / 0.1), 1 - bump_step((1 - t) / 0.1)
    full[3:6] += ps * e["dv0"][k].T + pe * e["dv1"][k].T
    full[6:9] += ps * e["dvv0"][k].T + pe * e["dvv1"][k].T
    assert np.array_equal(full, got)
    assert np.count_nonzero(ps) + np.count_nonzero(pe) < t.size      # some points skipped
    one = np.stack([bnd.data_cm(k[i:i + 1], t[i:i + 1])[:, 0] for i in range(t.size)], axis=1)
    assert np.allclose(one, got, rtol=1e-14, atol=1e-14)


def test_first_pass_refines_above_retry_on_n_gons_and_above_one_on_round_holes():
    """The first pass's thresholds (:func:`fill._first_pieces`): RETRY on every piece of
    an n > 1 hole (the conic and cylinder holes' middle pieces end it at 1.1 x), 1 on a
    round hole's (at RETRY its G1 doubles)."""
    for hole, want in ((_fitted_hole(), fill.RETRY), (sphere_round(), 1.0)):
        bnd = Boundary(hole, fill.estimate_pole(hole)[0])
        u, _ = fill.data_breaks(bnd)
        pieces, thresh, tolp = fill._first_pieces(bnd, u, 6)
        assert thresh.shape == u.shape and np.all(thresh == want)
        assert np.all(pieces >= 1) and tolp.shape == (3, u.size)


@pytest.mark.parametrize("n", [3, 5])
def test_sphere_caps_keep_their_figures(n):
    """sphere_ngon caps: G0 and G1 inside the promises (1e-7 x size, 0.002 deg; measured
    9e-11, 2.8e-4 at 1 % from the corners), G2 on the middle 80 % of every edge under
    1e-3, one fit pass, and the fit's own residuals at their tolerances."""
    hole = sphere_ngon(n)
    (S,), rep = fill.fill(hole)
    g0, g1 = edge_metrics(S, hole, rep["pole"])[:2]
    g2 = edge_metrics(S, hole, rep["pole"], trim=0.1)[2]
    size = Boundary(hole, rep["pole"]).size
    assert rep["fit_passes"] == 1
    assert g0 < 1e-8 * size and g1 < 1e-3 and g2 < 1e-3, (g0, g1, g2)
    assert rep["fit_residuals"]["B_o"] < 1e-8
