"""Pieces whose fit error is a jump of the boundary data call for no refinement pass.

A fitted side whose boundary curve has a C0 knot with a tangent kink (what the
jets of a B-spline neighbour with a kink look like) makes B_v and B_vv jump in u.
The boundary space is at most C0 there, so the fit's error next to the jump is
about half the jump whatever the spans: refining there does not lower it and
costs a pass (:func:`fill._jump_pieces`, :func:`breaks.jump_breaks`).  What
refining does do is narrow the region the jump's error reaches (edge metrics
sampled at 101 points away from the kink: G1 2.7e-3 deg with the extra passes,
7.0e-3 without, at a 1e-3 kink that no G1 cap can follow anyway).
"""
import numpy as np
import pytest

from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods.polar import breaks, fill
from freecad_polarfill.methods.polar.join import Boundary
from freecad_polarfill.nurbs.curve import Curve
from test_polar_cap_breaks import _fitted_hole

T0, KINK_SIDE = 0.37, 1


def _kinked_hole(move):
    """The fitted sphere square with a C0 knot at T0 on one side (multiplicity 5 in
    C, D, E: the same curves), C's pole after the knot moved by ``move`` (model
    units, along and across the polygon): a tangent kink of that size at T0."""
    sides = list(_fitted_hole().sides)
    sd = sides[KINK_SIDE]
    C, D, E = (c.insert_knot(T0, 5) for c in (sd.C, sd.D, sd.E))
    P = np.array(C.points, float)
    j = int(np.argmin(np.linalg.norm(P - C.evaluate(np.array([T0]))[0, 0], axis=1)))
    step = (P[j + 2] - P[j + 1]) / np.linalg.norm(P[j + 2] - P[j + 1])
    P[j + 1] += move * step + move * np.cross(P[j + 2] - P[j], D.evaluate(np.array([T0]))[0, 0])
    sides[KINK_SIDE] = Side(Curve(C.degree, C.knots, P), D, E, name=sd.name, exact=False)
    return Hole(sides)


def _fill(hole, rule):
    """fill.fill with the jump rule on or off (off: no piece is a jump's)."""
    saved = fill._jump_pieces
    if not rule:
        fill._jump_pieces = lambda bnd, u, *a: np.zeros(u.size, bool)
    try:
        (S,), rep = fill.fill(hole)
    finally:
        fill._jump_pieces = saved
    return S, rep


def test_jump_breaks_are_the_c0_knots_of_fitted_sides_only():
    hole = _kinked_hole(1e-3)
    bnd = Boundary(hole, fill.estimate_pole(hole)[0])
    u, k, t = breaks.jump_breaks(bnd)
    assert k.tolist() == [KINK_SIDE] and t == pytest.approx([T0], abs=1e-12)
    kk, tt = bnd.side_of(u)
    assert kk.tolist() == [KINK_SIDE] and tt == pytest.approx([T0], abs=1e-9)
    # the same jets flagged exact: no candidates (exact jets keep the old refinement)
    exact = Hole([Side(s.C, s.D, s.E, name=s.name, exact=True) for s in hole.sides])
    assert breaks.jump_breaks(Boundary(exact, bnd.O))[0].size == 0


@pytest.mark.parametrize("move", [1e-5, 1e-3])
def test_a_jump_costs_no_pass_and_no_accuracy(move):
    """Without the rule the fit takes 3 passes and 19-92 u-spans more, and its largest
    residuals of B_v and B_vv (at the jump) are higher, not lower (4.98e-4 vs 4.15e-4,
    6.97e-3 vs 5.8e-3 at move 1e-3): refining a piece at a jump does not reduce its error."""
    hole = _kinked_hole(move)
    S1, r1 = _fill(hole, True)
    S0, r0 = _fill(hole, False)
    assert r1["fit_passes"] == 1 and r0["fit_passes"] == 3, (r1["fit_passes"], r0["fit_passes"])
    assert S1.shape[0] < S0.shape[0] - 15, (S1.shape, S0.shape)
    for key in ("B_v", "B_vv"):
        assert r1["fit_residuals"][key] <= r0["fit_residuals"][key], (key, r1, r0)
    assert r1["fit_residuals"]["B_o"] == pytest.approx(r0["fit_residuals"]["B_o"], rel=1e-6)
    # the jump is real: far above the tolerance of B_v
    assert r1["fit_residuals"]["B_v"] > 100 * fill.FIT_TOL[1]


def test_pieces_at_the_jump_and_its_ringing_are_marked_and_the_rest_not():
    hole = _kinked_hole(1e-3)
    seen = {}
    saved = fill._jump_pieces

    def spy(bnd, u, ratio, tolp, scale):
        out = saved(bnd, u, ratio, tolp, scale)
        seen.update(u=u, ratio=ratio, out=out, ju=breaks.jump_breaks(bnd)[0])
        return out
    fill._jump_pieces = spy
    try:
        fill.fill(hole)
    finally:
        fill._jump_pieces = saved
    u, ratio, out, ju = seen["u"], seen["ratio"], seen["out"], seen["ju"]
    i = int(np.argmin(np.abs(u - ju[0])))
    assert abs(u[i] - ju[0]) < 1e-9 and out[i] and out[i - 1]      # both pieces at the break
    assert ratio[i] > 1e3 and np.all(out[ratio > 1])                 # every bad piece explained
    # a neighbourhood, not all: under 40 % of the period (the kinked side is 0.25; its
    # smooth knots away from the kink are no breaks, so its pieces are long: 0.37)
    assert np.diff(np.append(u, 1.0))[out].sum() < 0.4


@pytest.mark.parametrize("move", [0.0, 1e-9])
def test_no_jump_or_one_under_the_tolerance_changes_nothing(move):
    """The knot alone (C0 representation of smooth curves) or a jump under the tolerance:
    the fit is bit-identical with and without the rule."""
    hole = _kinked_hole(move)
    S1, r1 = _fill(hole, True)
    S0, r0 = _fill(hole, False)
    assert r1["fit_passes"] == r0["fit_passes"]
    assert S1.cpw.shape == S0.cpw.shape and np.array_equal(S1.cpw, S0.cpw)


def test_jet_knot_table_is_the_per_side_knots_and_is_read_once():
    """breaks.jet_knot_table (one concatenated scan, kept on the boundary) gives every
    side's _jet_knots; all_jet_breaks and jump_breaks read the same table."""
    hole = _kinked_hole(1e-3)
    bnd = Boundary(hole, fill.estimate_pole(hole)[0])
    side, t, cont = breaks.jet_knot_table(bnd)
    for k, sd in enumerate(hole.sides):
        tk, ck = breaks._jet_knots(sd, bnd.need_e)
        assert np.array_equal(t[side == k], tk) and np.array_equal(cont[side == k], ck), k
    assert breaks.jet_knot_table(bnd)[1] is t                 # computed once
    assert np.all(cont[(side == KINK_SIDE) & (np.abs(t - T0) < 1e-12)] < 0)


@pytest.mark.parametrize("seed", range(5))
def test_ringing_grows_monotonically_with_its_seeds(seed):
    """_pass_needless first grows every candidate break's pieces (a superset of the
    jumps'): that shortcut is exact only if the ringing of a subset of seeds is a subset
    of the ringing of the superset."""
    rng = np.random.default_rng(seed)
    ratio = 10.0 ** rng.uniform(-2, 3, 60)
    sub = rng.random(60) < 0.05
    sup = sub | (rng.random(60) < 0.1)
    a, b = fill._ringing(sub, ratio), fill._ringing(sup, ratio)
    assert np.all(a <= b) and np.all(a >= sub) and np.all(b >= sup)
    # a piece joins only next to a member whose ratio is at least 1 / RING times its own
    new = b & ~sup
    for k in np.flatnonzero(new):
        nb = [(k - 1) % 60, (k + 1) % 60]
        assert any(b[j] and ratio[k] <= fill.RING * ratio[j] for j in nb), k


@pytest.mark.parametrize("move", [1e-5, 1e-3])
def test_a_ringing_kink_keeps_the_breaks_next_to_it(move):
    """A tangent kink (its top derivative jumps: above ``RING_RTOL``) keeps its C0 break
    and the smooth knots either side of it as C2 breaks (they localise its ringing), and
    the side keeps its first and last knot; its other smooth knots, whose jets join
    smoothly, are no breaks."""
    bnd = Boundary(_kinked_hole(move), fill.estimate_pole(_kinked_hole(move))[0])
    side, t, cont = breaks.jet_knot_table(bnd)
    kink = cont <= breaks.KINK_CONT
    assert kink.sum() == 1 and breaks.knot_jumps(bnd, side[kink], t[kink])[0] > breaks.RING_RTOL
    i = int(kink.nonzero()[0][0])
    tk, mult, sk = breaks.all_jet_breaks(bnd)
    assert np.all(sk == KINK_SIDE) and 3 <= tk.size < (side == KINK_SIDE).sum()
    j = int(np.searchsorted(tk, t[i] - 1e-12))
    assert tk[j - 1:j + 2] == pytest.approx(t[i - 1:i + 2], abs=1e-12)
    assert mult[j - 1:j + 2].tolist() == [breaks.C2_MULT, breaks.DEGREE, breaks.C2_MULT]
    # the others kept: the side's ends, and knots whose own jumps are not small (the moved
    # pole's neighbourhood)
    own = t[side == KINK_SIDE]
    assert tk[0] == own[0] and tk[-1] == own[-1]
    rest = np.ones(tk.size, bool)
    rest[j - 1:j + 2] = rest[0] = rest[-1] = False
    assert np.all(breaks.knot_jumps(bnd, sk[rest], tk[rest]) > breaks.JUMP_RTOL)
    # the per-side rule agrees (its jet breaks come after the corner, D_v and blend ones)
    assert breaks.side_breaks(bnd, KINK_SIDE)[1][-tk.size:].tolist() == mult.tolist()
