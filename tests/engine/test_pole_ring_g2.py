"""Issue #4, the pole criterion: the spread of K and H on rings around a polar cap's pole
shrinks with the ring (polar.pole_ring.g2_first_ring, analysis_pole._exact_ring_spread).

Two sphere caps far from the origin (|O| ~ 11.7), built without fill's snapping of the
first ring: one whose pole normal is 3e-11 rad off the z axis (the sphere holes of the
benchmark: the tilt is dropped and the ring rotated onto the axis plane), one 3.6e-4 rad
off it (the ellipsoid hole: the ring cannot be put on the plane by whole ulps of z).
Moving only the first ring (planar_first_ring) leaves a spread that stops falling below
1e-3 in both (a Condition 2 residual, resp. the ring's height over the plane, which the
ring curvature sees times the squared u-frequency of the poles); g2_first_ring (slide
onto the plane, second ring moved with the first and corrected by eq. 8) makes it fall
with the ring.
"""
from fractions import Fraction

import numpy as np
import pytest

from freecad_polarfill.analysis_pole import _exact_ring_spread, pole_spread
from freecad_polarfill.methods import get
from freecad_polarfill.methods.polar import pole_ring
from freecad_polarfill.methods.polar.conditions import pole_conditions
from freecad_polarfill.nurbs import Surface

from polar_cases import mapped_hole, sphere_ngon

RINGS = (1e-2, 1e-3, 1e-4)
#: Pole spread at the ring 1e-4 under which the caps below are at their rounding floor.
FLOOR = 1e-8
SHIFT = np.array([0.2, -0.1, 9.7])


def _rot(axis, a):
    """Rotation (3, 3) by angle a about a coordinate axis."""
    c, s = np.cos(a), np.sin(a)
    i, j = [k for k in range(3) if k != axis]
    R = np.eye(3)
    R[i, i] = R[j, j] = c
    R[i, j], R[j, i] = -s, s
    return R


TILTS = {"axis_3e-11": _rot(0, 3e-11) @ _rot(1, 2e-11),
         "tilt_3.6e-4": _rot(0, 3e-4) @ _rot(1, -2e-4)}


def _raw_cap(tilt, monkeypatch):
    """Polar cap of a 5-gon sphere hole turned by TILTS[tilt] and moved by SHIFT, as
    built before fill's first-ring snap; (Surface, report)."""
    Rm = TILTS[tilt]
    hole = mapped_hole(sphere_ngon(5, r=2.0, theta=0.6, phase=0.3), lambda x: x @ Rm.T + SHIFT,
                       lambda x: np.broadcast_to(Rm, (len(x), 3, 3)))
    with monkeypatch.context() as mp:             # whichever of the two fill calls
        for name in ("planar_first_ring", "g2_first_ring"):
            mp.setattr(pole_ring, name, lambda rows, *a, **k: (np.array(rows, float), 0.0, 0.0))
        (S,), rep = get("polar")(hole)
    return S, rep


@pytest.mark.parametrize("tilt", sorted(TILTS))
def test_second_ring_makes_the_pole_spread_shrink(tilt, monkeypatch):
    S, rep = _raw_cap(tilt, monkeypatch)
    N = rep["normal"]
    planar = S.with_cpw(pole_ring.planar_first_ring(S.cpw, N)[0])
    g2_rows, before, after = pole_ring.g2_first_ring(S.cpw, N, S.knots_u, S.degree_u)
    g2 = S.with_cpw(g2_rows)
    sp_raw, sp_planar, sp = (pole_spread(T, "v0", RINGS)["spread_rel"] for T in (S, planar, g2))
    res = {k: pole_conditions(T)["g2_rel"] for k, T in (("planar", planar), ("g2", g2))}
    print(tilt, "raw", sp_raw, "planar", sp_planar, "g2", sp, "Condition 2", res,
          "height before/after", before, after)
    # the first ring alone: a spread that stops falling below 1e-3 (axis: Condition 2 broken
    # by the rotation onto the axis plane; tilted: the ring off the plane by ~ulp(|O|) / 2)
    assert sp_planar[1e-4] > 0.3 * sp_planar[1e-3]
    if tilt.startswith("axis"):
        assert res["planar"] > 1e-11
    # both rings: Condition 2 to rounding and the spread falls ring by ring, down to the
    # double-precision floor of a pole at |O| ~ 11.7: below FLOOR the figure at 1e-4 is
    # rounding (six shifts of the cap by ~3e-3, pole on the line of the first estimate or
    # the centroid's foot point: 0.8e-9 .. 9.9e-9, ratio to the 1e-3 ring 0.04 .. 0.62)
    assert res["g2"] < 5e-13
    assert sp[1e-3] < 0.2 * sp[1e-2] and sp[1e-4] < max(0.2 * sp[1e-3], FLOOR)
    assert sp[1e-4] < sp_planar[1e-4] / 5 and sp[1e-4] < FLOOR
    assert after < 1e-19 * np.abs(S.points[0, 0]).max()        # far below an ulp (2e-15) of |O|


@pytest.mark.parametrize("tilt", sorted(TILTS))
def test_moves_are_small_and_keep_the_second_derivative(tilt, monkeypatch):
    """R_1 moves by at most the dropped tilt (x radius) or the slide bound plus ulps; R_2
    by twice that plus a normal correction of Condition-2 size; nothing else moves."""
    S, rep = _raw_cap(tilt, monkeypatch)
    rows = S.cpw
    out = pole_ring.g2_first_ring(rows, rep["normal"], S.knots_u, S.degree_u)[0]
    N = pole_ring.representable_normal(rep["normal"])
    keep = np.ones(rows.shape[1], bool)
    keep[1:3] = False
    assert np.array_equal(out[:, keep], rows[:, keep])
    radius = np.linalg.norm(rows[:, 1, :3] - rows[0, 0, :3], axis=1).max()
    d1 = out[:, 1, :3] - rows[:, 1, :3]
    ulp = np.spacing(np.abs(rows[:, 1, :3])).max()
    assert np.abs(d1).max() <= (pole_ring.TILT_MAX + pole_ring.SLIDE_RTOL) * radius + 4 * ulp
    q = rows.shape[1] - 1
    dvv = lambda r: q * (q - 1) * (r[:, 2, :3] - 2 * r[:, 1, :3] + r[:, 0, :3])  # noqa: E731
    change = dvv(out) - dvv(rows)
    tangential = change - np.outer(change @ N, N)
    scale = np.abs(dvv(rows)).max()
    print(tilt, "R1 move", np.abs(d1).max(), "D_vv change normal", np.abs(change @ N).max(),
          "tangential", np.abs(tangential).max(), "scale", scale)
    assert np.abs(tangential).max() < 1e-13 * scale        # D_vv kept but for rounding of R_2
    # eq. 8 restored for the moved D_v: a normal change of the order of the slide (relative)
    assert np.abs(change @ N).max() < 10 * pole_ring.SLIDE_RTOL * scale


def test_g2_first_ring_leaves_a_planar_ring_alone(monkeypatch):
    """Rows whose first ring is exactly on an axis plane (the tilt dropped and snapped)
    come back unchanged, second ring included."""
    S, rep = _raw_cap("axis_3e-11", monkeypatch)
    once = pole_ring.g2_first_ring(S.cpw, rep["normal"], S.knots_u, S.degree_u)
    assert once[2] == 0.0
    twice = pole_ring.g2_first_ring(once[0], rep["normal"], S.knots_u, S.degree_u)
    assert np.array_equal(twice[0], once[0]) and twice[1] == 0.0


def test_exact_heights_are_exact_to_twice_double():
    rng = np.random.default_rng(7)
    O = rng.uniform(-20, 20, 3)
    N = rng.normal(size=3)
    N[rng.integers(3)] *= 1e-4
    N /= np.linalg.norm(N)
    d = rng.normal(scale=0.5, size=(200, 3))
    P = O + (d - np.outer(d @ N, N))                  # on the plane but for rounding: h ~ 1e-15
    h = pole_ring.exact_heights(P, O, N)
    ref = [sum((Fraction(float(p)) - Fraction(float(o))) * Fraction(float(n))
               for p, o, n in zip(row, O, N)) for row in P]
    err = max(abs(Fraction(float(x)) - r) for x, r in zip(h, ref))
    plain = np.abs((P - O) @ N - np.array([float(r) for r in ref])).max()
    print("exact_heights error", float(err), "plain float", plain, "heights", np.abs(h).max())
    assert float(err) < 1e-30 and plain > 1e-17


def test_exact_evaluation_agrees_with_double_where_double_is_good(monkeypatch):
    """The exact evaluator (A2.3 basis, A4.4 partial sums in Fractions) and the double
    metric on the same stored poles: the same K, H and spread on the ring 1e-2 (rounding
    is far below the figure there); on the ring 1e-4 of the tilted cap, first ring moved
    alone, both see the same flat spread (the surface's, not the evaluation's)."""
    S, rep = _raw_cap("tilt_3.6e-4", monkeypatch)
    T = S.with_cpw(pole_ring.planar_first_ring(S.cpw, rep["normal"])[0])
    size = float(np.ptp(T.points.reshape(-1, 3), axis=0).max() * np.sqrt(3))
    from freecad_polarfill.analysis_pole import rings_around
    dbl = rings_around(T, "v0", T.points[0, 0], size, (1e-2, 1e-4), 16)[0]
    for r in (1e-2, 1e-4):
        ex = _exact_ring_spread(T, "v0", r, size, 16)
        print(r, "double", dbl[r], "exact", ex)
        assert abs(ex["K_mean"] - dbl[r]["K_mean"]) < 1e-9 * abs(ex["K_mean"])
        assert abs(ex["H_mean"] - dbl[r]["H_mean"]) < 1e-9 * abs(ex["H_mean"])
        for key in ("K_spread_rel", "H_spread_rel"):
            assert abs(ex[key] - dbl[r][key]) < 0.05 * ex[key]


@pytest.mark.parametrize("tilt, projected", [("axis_3e-11", False), ("tilt_3.6e-4", True)])
def test_second_ring_projection_only_after_a_tangential_slide(tilt, projected, monkeypatch):
    """The eq. (8) projection of the second ring runs where the first ring slid
    tangentially (a normal 3.6e-4 off the axis: slides ~1e-11 of the radius); where it
    moved along the normal only (the 3e-11 tilt dropped) the second ring's 2x move keeps
    D_vv and Condition 2 holds to rounding without it."""
    S, rep = _raw_cap(tilt, monkeypatch)
    N = rep["normal"]
    calls = []
    real = pole_ring.second_ring_moves
    monkeypatch.setattr(pole_ring, "second_ring_moves",
                        lambda *a: calls.append(1) or real(*a))
    out = pole_ring.g2_first_ring(S.cpw, N, S.knots_u, S.degree_u)[0]
    monkeypatch.undo()
    Nc = pole_ring.representable_normal(N)
    slide = pole_ring._tangential_move(out[:, 1, :3] - S.cpw[:, 1, :3], Nc, S.cpw)
    res = pole_conditions(S.with_cpw(out))["g2_rel"]
    print(tilt, "tangential move", slide, "projected", bool(calls), "Condition 2", res)
    assert bool(calls) == projected
    assert (slide > 10 * pole_ring.SECOND_RING_RTOL) if projected else \
        (slide <= pole_ring.SECOND_RING_RTOL)
    assert res < 5e-13
