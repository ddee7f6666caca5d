"""The polar cap's normal across a hole corner's radial line (hermite.hold_corner_slopes).

At a corner the boundary rows stall, so next to v = 1 the top interior row alone carries
S_u on the corner's radial line; where it left the corner's tangent plane the normal
swung out and back across a ridge a few 1e-4 wide (bench/corner_ridge.py).  Holes cut
from an exact ellipsoid (an affine image of a sphere hole), deterministic."""
import numpy as np
import pytest

from freecad_polarfill.methods import get
from freecad_polarfill.methods.polar import hermite, quadric
from freecad_polarfill.nurbs.surface import Surface

from polar_cases import edge_metrics, ellipsoid_ngon, pole_spread, sphere_round

AXES = (6.0, 3.0, 2.0)


def _hole():
    return ellipsoid_ngon(5, axes=AXES, theta=0.9, phase=0.3)


def _at_pole(S, pole):
    """The cap translated so that its pole is the origin (no rounding of |P0| in the
    ring curvatures)."""
    cpw = S.cpw.copy()
    cpw[..., :3] -= pole
    return Surface.from_homogeneous(S.degree_u, S.degree_v, S.knots_u, S.knots_v, cpw,
                                    rational=False, periodic_u=True)


def _corners(S, n=20001):
    """u of the local minima of |S_u(u, 1)| below 1e-2 of its largest value (the corners)."""
    us = np.linspace(0.0, 1.0, n, endpoint=False)
    sp = np.linalg.norm(S.derivatives(us, np.ones(n), 1)[:, 1, 0], axis=1)
    low = (sp <= np.roll(sp, 1)) & (sp <= np.roll(sp, -1)) & (sp < 1e-2 * sp.max())
    return us[low]


def _turn(S, uc, v, half=0.005, n=2001):
    """Total and net turn (degrees) of the unit normal on the ring v across [uc -+ half]."""
    us = np.mod(uc + np.linspace(-half, half, n), 1.0)
    d = S.derivatives(us, np.full(n, v), 1)
    nrm = np.cross(d[:, 1, 0], d[:, 0, 1])
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    steps = np.degrees(np.arccos(np.clip((nrm[1:] * nrm[:-1]).sum(axis=1), -1.0, 1.0)))
    return steps.sum(), np.degrees(np.arccos(np.clip(nrm[0] @ nrm[-1], -1.0, 1.0)))


def test_no_ridge_at_the_corners_of_an_ellipsoid_pentagon():
    """Turn across each corner's radial line (m8: 3.94 deg at v 0.99 over a net 0.022,
    2.08 at v 0.9): now about the net, with every promise kept."""
    hole = _hole()
    (S,), rep = get("polar")(hole)
    assert S.degree_v == 8
    ucs = _corners(S)
    assert len(ucs) == 5
    for v, bar in ((0.9, 1.0), (0.99, 0.3)):
        turn, net = max(_turn(S, uc, v) for uc in ucs)
        print(v, "turn", turn, "net", net)
        assert turn <= bar and net <= turn + 1e-9
    g0, g1, _ = edge_metrics(S, hole, rep["pole"])
    assert g0 <= 1e-7 * hole.size() and g1 <= 2e-3
    assert edge_metrics(S, hole, rep["pole"], trim=0.1)[2] <= 1e-3
    sp = pole_spread(_at_pole(S, rep["pole"]))
    print("pole spread", sp)
    assert sp[2] <= 1e-3 and sp[2] < sp[1] < sp[0]


def test_hold_moves_interior_rows_only_and_zeroes_the_top_slope(monkeypatch):
    """What follow hands to hold_corner_slopes and gets back: rows 0-3 and the last three
    bit-identical, the top interior row's slope at each found corner in the corner's
    tangent plane, the corners the boundary's stalls."""
    seen = {}
    real = quadric.hold_corner_slopes

    def spy(rows, knots):
        out = real(rows, knots)
        seen.update(rows=rows, knots=knots, out=out)
        return out
    monkeypatch.setattr(quadric, "hold_corner_slopes", spy)
    (S,), _ = get("polar")(_hole())
    rows, knots, (held, uc) = seen["rows"], seen["knots"], seen["out"]
    q = rows.shape[1] - 1
    assert q == 8 and len(uc) == 5
    assert np.abs(held - rows).max() > 0
    assert np.array_equal(held[:, :4], rows[:, :4]) and np.array_equal(held[:, -3:], rows[:, -3:])
    per = knots[-7] - knots[6]
    assert np.abs(np.mod(uc[:, None] - _corners(S)[None, :] + 0.5, 1.0) - 0.5).min(axis=1).max() \
        <= 1e-4 * per
    full = np.unique(knots)                     # the hold's own adjacent spans
    i = np.searchsorted(full, uc)
    wl, wr = uc - full[i - 1], full[i + 1] - uc
    nc, dr = hermite._corner_frames(held, knots, q, uc, wl, wr)
    top = np.einsum("rd,rd->r", dr[:, q - 3], nc)
    assert np.abs(top).max() <= 1e-9 * np.linalg.norm(dr[:, q - 3], axis=1).min()
    nc0, dr0 = hermite._corner_frames(rows, knots, q, uc, wl, wr)
    assert np.abs(np.einsum("rd,rd->r", dr0[:, q - 3], nc0)).max() > 1e3 * np.abs(top).max()


def _quartic_rows(hole, monkeypatch, **options):
    """The degree-6 rows and u-knots that quartic.smooth_pole_quartic returns in a fill."""
    from freecad_polarfill.methods.polar import quartic
    seen = {}
    real = quartic.smooth_pole_quartic

    def spy(rows, knots, *a, **k):
        out = real(rows, knots, *a, **k)
        seen.update(rows=out[0], knots=knots)
        return out
    monkeypatch.setattr(quartic, "smooth_pole_quartic", spy)
    get("polar")(hole, **options)
    monkeypatch.undo()
    assert seen["rows"].shape[1] == 7
    return seen["rows"], seen["knots"]


@pytest.mark.parametrize("degree", [6, 8])
def test_rows_without_a_stall_or_below_degree_8_are_returned(degree, monkeypatch):
    """A round hole's boundary never stalls, and a degree-6 cap has one interior row
    (row 3, the pole's S_vvv): both come back as the same object, no corners."""
    (S,), _ = get("polar")(sphere_round())
    rows = hermite.elevate_v(S.cpw, degree)
    out, uc = hermite.hold_corner_slopes(rows, S.knots_u)
    assert out is rows and uc.size == 0
    rows, knots = _quartic_rows(_hole(), monkeypatch, follow_quadric=False)
    out, uc = hermite.hold_corner_slopes(rows, knots)
    assert out is rows and uc.size == 0


def test_elevate_raises_a_tilted_degree_6_cap_and_holds_it(monkeypatch):
    """``elevate=True`` on degree-6 rows: an exact-ellipsoid pentagon's cap without the
    follow (row 3 tilted out of the corners' tangent planes) comes back at degree 8 with
    rows 0-3 of the elevated rows and the boundary rows kept and the top slope held; a
    sphere square's (tilt 1e-9 deg) comes back as the same object."""
    rows, knots = _quartic_rows(_hole(), monkeypatch, follow_quadric=False)
    held, uc = hermite.hold_corner_slopes(rows, knots, elevate=True)
    assert held.shape[1] == 9 and len(uc) == 5
    up = hermite.elevate_v(rows, 8)
    assert np.array_equal(held[:, :4], up[:, :4]) and np.array_equal(held[:, -3:], up[:, -3:])
    full = np.unique(knots)
    i = np.searchsorted(full, uc)
    nc, dr = hermite._corner_frames(held, knots, 8, uc, uc - full[i - 1], full[i + 1] - uc)
    assert np.abs(np.einsum("rd,rd->r", dr[:, 5], nc)).max() <= 1e-9 * np.abs(dr[:, 5]).max()
    from polar_cases import sphere_ngon
    rows, knots = _quartic_rows(sphere_ngon(4), monkeypatch)
    out, uc = hermite.hold_corner_slopes(rows, knots, elevate=True)
    assert out is rows and uc.size == 0


def test_degree_8_rows_without_a_tilt_are_returned(monkeypatch):
    """The tilt gate holds at degree 8 too: a sphere square's rows raised to degree 8 stall
    at their 4 corners but no top row leaves a corner's tangent plane (< CORNER_TILT_DEG),
    so they come back as the same object, no corners; the ellipsoid pentagon's rows raised
    the same way are held."""
    from polar_cases import sphere_ngon
    rows, knots = _quartic_rows(sphere_ngon(4), monkeypatch)
    up = hermite.elevate_v(rows, 8)
    out, uc = hermite.hold_corner_slopes(up, knots)
    assert out is up and uc.size == 0
    rows, knots = _quartic_rows(_hole(), monkeypatch, follow_quadric=False)
    up = hermite.elevate_v(rows, 8)
    out, uc = hermite.hold_corner_slopes(up, knots)
    assert out is not up and len(uc) == 5
