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
    """What follow hands to the hold (hermite.held_rows) and gets back: rows 0-3 and the
    last three bit-identical, the top interior row's slope at each found corner in the
    corner's tangent plane, the corners the boundary's stalls, the moved poles exactly
    the u-poles whose rows changed (follow evaluates the move at their samples only)."""
    seen = {}
    real = quadric.held_rows

    def spy(rows, knots):
        out = real(rows, knots)
        seen.update(rows=rows, knots=knots, out=out)
        return out
    monkeypatch.setattr(quadric, "held_rows", spy)
    (S,), _ = get("polar")(_hole())
    rows, knots, (held, uc, moved) = seen["rows"], seen["knots"], seen["out"]
    q = rows.shape[1] - 1
    assert q == 8 and len(uc) == 5
    assert np.abs(held - rows).max() > 0
    changed = np.flatnonzero(np.any(held != rows, axis=(1, 2)))
    assert np.array_equal(changed, moved) and moved.size < rows.shape[0]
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


def _one_profile(d, cols, ders, reach):
    """One corner's profile the way hold_corner_slopes made it before the corners were
    batched (its own index search, band and solves): the reference of
    test_corner_profiles_are_the_one_corner_profiles."""
    from math import comb
    from freecad_polarfill.nurbs.banded import solve_spd_banded
    reach = max(reach, np.abs(d[cols]).max())
    js = np.flatnonzero(np.abs(d) <= reach)
    js = js[np.argsort(d[js])]
    n, k = len(js), hermite.CORNER_ORDER
    C = np.zeros((n, 2))
    C[np.searchsorted(d[js], d[cols])] = ders.T
    ab = np.empty((k + 1, n))
    for i in range(k + 1):
        ab[k - i] = (-1) ** i * comb(2 * k, k - i)
    Y = solve_spd_banded(ab, C)[0]
    return js, Y @ np.linalg.solve(C.T @ Y, np.array([[0.0], [1.0]]))[:, 0]


@pytest.mark.parametrize("reach", [0.003, 0.03, 0.3])
def test_corner_profiles_are_the_one_corner_profiles(reach, monkeypatch):
    """hermite._corner_profiles (every corner's index search and 2 x 2 solve batched, one
    dpbsv a corner) gives each corner's poles and weights bit for bit as the one-corner
    solve; the profile is 0 with unit slope at u_c, and its poles are those within the
    reach (widened to the supporting poles where they are farther)."""
    from freecad_polarfill.methods.polar import space
    rows, knots = _quartic_rows(_hole(), monkeypatch, follow_quadric=False)
    m, per = rows.shape[0], knots[-7] - knots[6]
    brk = np.unique(knots[6:-6])[:-1]
    sp = np.linalg.norm(space.values(knots, 6, rows[:, 6, :3], brk, 1), axis=1)
    uc = brk[sp < 1e-9 * sp.max()]
    assert uc.size == 5
    gre = np.convolve(knots[1:m + 6], np.full(6, 1 / 6), mode="valid")
    d = np.mod(gre[None, :] - uc[:, None] + per / 2, per) - per / 2
    cols, ders = space.basis_at(knots, 6, uc, 1)
    lim = np.full(uc.size, reach * per)
    js, a, own = hermite._corner_profiles(d, cols, ders, lim)
    assert np.array_equal(own, np.sort(own))
    for c in range(uc.size):
        j1, a1 = _one_profile(d[c], cols[c], ders[c], lim[c])
        assert np.array_equal(js[own == c], j1) and np.array_equal(a[own == c], a1)
        f = np.zeros(m)
        f[j1] = a1
        val = space.values(knots, 6, f[:, None], uc[c:c + 1], 0)[0, 0]
        slope = space.values(knots, 6, f[:, None], uc[c:c + 1], 1)[0, 0]
        assert abs(val) <= 1e-12 * np.abs(a1).max() and abs(slope - 1) <= 1e-9
        # the reach (or the supporting poles' farthest, where that is farther) bounds them
        bound = max(reach * per, np.abs(d[c, cols[c]]).max())
        assert np.array_equal(np.sort(j1), np.flatnonzero(np.abs(d[c]) <= bound))
        assert np.isin(cols[c], j1).all()


def test_moves_of_corners_whose_poles_meet_add_up(monkeypatch):
    """Two corners one knot span apart share poles (each corner's profile always takes the
    7 poles that support it): hermite._moved adds both corners' moves there (numpy's
    buffered fancy ``+=`` would keep one), each the move the corner makes alone, and
    reports every moved pole once."""
    from freecad_polarfill.methods.polar import space
    rows, knots = _quartic_rows(_hole(), monkeypatch, follow_quadric=False)
    rows = hermite.elevate_v(rows, 8)
    brk = np.unique(knots[6:-6])[:-1]
    uc = brk[[10, 11]]
    full = np.unique(knots)
    i = np.searchsorted(full, uc)
    nc, dr = hermite._corner_frames(rows, knots, 8, uc, uc - full[i - 1], full[i + 1] - uc)
    gap = np.full(2, uc[1] - uc[0])
    out, moved = hermite._moved(rows, knots, 8, uc, nc, dr, gap)
    alone = [hermite._moved(rows, knots, 8, uc[c:c + 1], nc[c:c + 1], dr[c:c + 1], gap[c:c + 1])
             for c in range(2)]
    both = np.intersect1d(alone[0][1], alone[1][1])
    assert both.size >= 5
    assert np.array_equal(moved, np.union1d(alone[0][1], alone[1][1]))
    want = rows + (alone[0][0] - rows) + (alone[1][0] - rows)
    scale = np.abs(want - rows).max()
    assert scale > 0 and np.abs(out - want).max() <= 1e-12 * max(scale, np.abs(rows).max())
    # both corners move the shared poles: keeping one move would miss the other by this
    print("shared poles", both.size, [np.abs(a[0] - rows)[both].max() / scale for a in alone])
    assert min(np.abs(a[0] - rows)[both].max() for a in alone) > 1e-6 * scale
