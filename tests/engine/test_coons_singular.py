"""Coons corners the paper's data assumptions do not cover (issue 8).

* A flat (singular) patch corner where the two neighbours' normal curvatures
  along the edge differ: the twist alone sets the tangent planes next to the
  corner (``twist.limit_terms``), no knot insertion shrinks their deviation, so
  the twist's normal part is balanced (``twist.balance_singular``) and the
  unmet deviation is reported (``report["twist_unmet"]``), never passed silently.
* A kink: a nearly flat corner where the neighbours meet with a crease; a patch
  corner there has a tangent plane ~perpendicular to both neighbours, so the
  sides are joined across it (``merge.kink_flags``, ``merge.crease_join``).
"""
import numpy as np
import pytest

from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods import get
from freecad_polarfill.methods.coons import fill as coons_fill
from freecad_polarfill.methods.coons import compat, merge, twist
from freecad_polarfill.methods.coons import prepare as prep
from freecad_polarfill.methods.coons.splines import angle_deg, at, to3
from freecad_polarfill.nurbs import Curve
from freecad_polarfill.nurbs.tolerances import SINGULAR_TWIST_SHARE, SINGULAR_TWIST_STRETCH
from coons_cases import circle_hole, lens_hole, paraboloid_hole, sphere_hole
from test_coons_cross_weights import _circle_and_ellipse, _wall_hole

EPS = 0.1
BUDGET = coons_fill.BUDGET_SHARE * EPS


# -- the limit planes at a flat corner -----------------------------------------------
def _random_corner(rng, w=1.3):
    """Edge jets at t = 0 (4D, weight w) and a field tangent to the edge there."""
    x = rng.normal(size=3)
    t = rng.normal(size=3)
    H = np.array([np.r_[w * x, w], np.r_[rng.normal(size=3), rng.normal() * 0.2],
                  np.r_[rng.normal(size=3), rng.normal() * 0.2]])
    t = (H[1, :3] - H[1, 3] * x) / w                  # 3D tangent
    x0 = np.r_[-0.7 * t * w, 0.0]                     # to3 = -0.7 t: tangent to the edge
    return H, x0


def _planes_at(H, x0, T, t):
    """Unit normals of span(H'(s), X(s)) (3D) on Taylor polynomials, at small s."""
    Hs = H[0] + t * H[1] + 0.5 * t * t * H[2]
    Hd = H[1] + t * H[2]
    X = x0 + t * T
    n = np.cross(to3(Hs, Hd), to3(Hs, X))
    return n / np.linalg.norm(n)


def test_limit_terms_are_the_limit_of_the_planes():
    rng = np.random.default_rng(11)
    for _ in range(20):
        H, x0 = _random_corner(rng)
        T = np.r_[rng.normal(size=3), 0.3 * rng.normal()]
        K, g = twist.limit_terms(H, x0)
        lim = K + np.cross(g, twist._tau(H, T))
        lim /= np.linalg.norm(lim)
        far, near = (angle_deg(_planes_at(H, x0, T, t), lim) for t in (1e-4, 1e-6))
        assert near < 1e-3 and near < 0.02 * far + 1e-9          # O(t) convergence


def _opposite_pair(rng, same_curvature):
    """Two edges leaving one point in opposite directions, fields tangent there, with one
    limit tangent plane (normal n) for their own twists; the twists' normal parts agree
    (compatible data) iff same_curvature, else they follow from random edge curvatures."""
    Ha, xa = _random_corner(rng, w=1.0)
    Hb = Ha.copy()
    Hb[1] = -0.8 * Ha[1]
    Hb[2] = Ha[2] * 0.64 + np.r_[0.3 * rng.normal(size=3), 0.0]
    xb = np.r_[-xa[:3] * 1.1, 0.0]
    own_a = np.r_[rng.normal(size=3), 0.0]
    Ka, ga = twist.limit_terms(Ha, xa)
    n = Ka + np.cross(ga, own_a[:3])
    n /= np.linalg.norm(n)
    own_b = np.r_[rng.normal(size=3), 0.0]

    def tilt(H):                        # N_b . m for b's own twist (0: b's plane is n's)
        K, g = twist.limit_terms(H, xb)
        return (K + np.cross(g, own_b[:3])) @ np.cross(n, g / np.linalg.norm(g))
    if same_curvature:                  # same normal part; b's edge curvature adjusted
        own_b[:3] += (own_a[:3] - own_b[:3]) @ n * n
        H1 = Hb.copy()
        H1[2, :3] += n
        Hb[2, :3] -= tilt(Hb) / (tilt(H1) - tilt(Hb)) * n
    else:                               # the normal part that puts b's plane on n
        g = twist.limit_terms(Hb, xb)[1]
        own_b[:3] += tilt(Hb) / np.linalg.norm(g) * n
    assert abs(tilt(Hb)) < 1e-12
    return [(Ha, xa, own_a), (Hb, xb, own_b)]


def test_balanced_twist_splits_the_limit_deviation_evenly():
    rng = np.random.default_rng(5)
    done = 0
    while done < 10:
        ends = _opposite_pair(rng, same_curvature=False)
        T = 0.5 * (ends[0][2] + ends[1][2])
        Tb, theta = twist.balance_singular(ends, T)
        if theta >= 180.0:
            continue
        done += 1
        a = [twist.limit_angle(*e, Tb) for e in ends]
        assert a == pytest.approx([theta, theta], rel=1e-7, abs=1e-9)
        assert Tb[3] == T[3] and theta > 1e-3
        for d in (1e-3, -1e-3):                              # the smallest largest deviation
            moved = Tb + np.r_[d * (Tb[:3] - T[:3]) / max(np.linalg.norm(Tb[:3] - T[:3]),
                                                          1e-300) * 10, 0.0]
            assert max(twist.limit_angle(*e, moved) for e in ends) >= theta - 1e-9


def test_compatible_flat_corner_needs_no_balance():
    rng = np.random.default_rng(8)
    ends = _opposite_pair(rng, same_curvature=True)
    T = 0.3 * ends[0][2] + 0.7 * ends[1][2]
    _, theta = twist.balance_singular(ends, T)
    assert theta < 1e-9


# -- the report at an incompatible flat corner ---------------------------------------
def test_curvature_jump_corner_is_filled_and_reported(monkeypatch):
    """The rim of test_coons_cross_weights (curvature 1 -> 4 at its start) with the
    jump left as a patch corner: the fill is G1 within epsilon away from the corner,
    and the report states the corner, the deviation there (the balanced twist's
    limit, far above the budget) and the stretch it is confined to."""
    hole = _wall_hole(_circle_and_ellipse())
    monkeypatch.setattr(prep, "move_flat_corners", lambda sides, size, flat=None: sides)
    surfs, rep = get("coons")(hole, angular_tolerance=EPS, measure=True)
    (unmet,) = rep["twist_unmet"]
    assert unmet["corner"] == "Rim part 3/3 / Rim part 1/3"
    assert unmet["deviation_deg"] >= unmet["limit_deg"] > 30.0
    assert unmet["stretch"] == SINGULAR_TWIST_STRETCH and 0 < unmet["stretch_length"] < 2e-3
    assert rep["engine_g1_boundary_max_deg"] <= EPS and rep["g1_inner_max_deg"] <= EPS
    assert rep["engine_g0_max"] < 1e-12 and rep["min_weight"] > 0
    # the criterion: Yang's averaged twist is far beyond the budget at that corner
    sides = prep.prepare(hole)
    front = coons_fill.all_corner_twists(*_front(sides))
    ends = coons_fill._singular_ends(front[0])
    assert max(twist.limit_angle(*e, front[0].twists[0, 0]) for e in ends) \
        > SINGULAR_TWIST_SHARE * BUDGET


def _front(sides):
    from freecad_polarfill.methods.coons.boundary import align_flat_corners, split_halves
    from freecad_polarfill.methods.coons.center import centre
    from freecad_polarfill.methods.coons.cross import inner_cross
    from freecad_polarfill.methods.coons.inner import inner_curves
    out, inn = split_halves(sides)
    align_flat_corners(out, inn, coons_fill._size(sides))
    cen = centre(sides)
    ci, _ = inner_curves(cen, sides)
    xa, xb = inner_cross(ci, out, inn, cen)
    return out, inn, ci, xa, xb


@pytest.mark.parametrize("make", [lambda: sphere_hole(3), lambda: sphere_hole(6, jitter=0.3),
                                  circle_hole, lens_hole, lambda: paraboloid_hole(5)],
                         ids=["sphere3", "sphere6", "circle", "lens", "paraboloid5"])
def test_ordinary_holes_keep_yangs_twists(make, monkeypatch):
    """Holes whose flat corners (if any) have compatible data: no report entry and the
    very same patches as without the singular-corner step."""
    hole = make()
    surfs, rep = get("coons")(hole, angular_tolerance=EPS, measure=True)
    assert rep["twist_unmet"] == [] and not merge.kink_flags(prep.prepare(hole)).any()
    monkeypatch.setattr(coons_fill, "singular_twists", lambda corners, *a, **k: corners)
    plain, _ = get("coons")(hole, angular_tolerance=EPS, measure=True)
    for a, b in zip(surfs, plain):
        assert np.array_equal(a.cpw, b.cpw)
    assert rep["engine_g1_max_deg"] <= EPS


# -- kinks ---------------------------------------------------------------------------
def folded_square(slope=0.15, split_top=True):
    """Square hole across the crease y = 0 of two planes (z = 0 for y < 0, z = slope y
    for y > 0): kinks at (+-1, 0, 0) (turn = crease = atan(slope)), the top side split at
    its middle (a flat corner with the same plane on both sides) unless ``split_top`` is
    False, four 90 degree corners."""
    P = [(1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1)]
    if not split_top:
        P.remove((0, 1))
    sides = []
    for k in range(len(P)):
        a, b = np.array(P[k], float), np.array(P[(k + 1) % len(P)], float)
        s = slope if max(a[1], b[1]) > 0 else 0.0
        xy = np.array([a, 0.5 * (a + b), b])
        pts = np.c_[xy, s * xy[:, 1]]
        d = np.cross([0.0, -s, 1.0], pts[2] - pts[0])       # in the plane, into the hole
        sides.append(Side(Curve(2, [0, 0, 0, 1, 1, 1], pts),
                          Curve(2, [0, 0, 0, 1, 1, 1], np.tile(d, (3, 1))), None,
                          name=f"Edge{k + 1}"))
    return Hole(sides)


def test_kinks_are_found_and_joined():
    hole = folded_square()
    raw = _raw(hole)
    assert np.flatnonzero(merge.kink_flags(raw)).tolist() == [1, 5]
    assert np.flatnonzero(merge.flat_flags(raw)).tolist() == [3]
    assert [s.name for s in prep.prepare(hole)] == ["Edge1 + Edge2", "Edge3 + Edge4",
                                                    "Edge5 + Edge6", "Edge7"]


def test_kinks_are_joined_also_without_a_flat_corner():
    """No flat corner at all: prepare still joins across the two kinks (it used to return
    the sides unjoined when no corner was flat, leaving patch corners on the kinks)."""
    hole = folded_square(split_top=False)
    raw = _raw(hole)
    assert not merge.flat_flags(raw).any() and np.flatnonzero(merge.kink_flags(raw)).tolist() == [1, 4]
    assert merge.needs_join(raw)
    assert [s.name for s in prep.prepare(hole)] == ["Edge1 + Edge2", "Edge3", "Edge4 + Edge5",
                                                    "Edge6"]
    _, rep = get("coons")(hole, angular_tolerance=EPS, measure=True)
    assert rep["engine_g1_boundary_max_deg"] < 1e-3 and rep["min_weight"] > 0


def _hf(side):
    from freecad_polarfill.methods.coons.splines import field4, h4
    return h4(side.C), field4(side.D)


def _raw(hole):
    """The hole's sides as SideData (4D, unit end weights already), before any join."""
    raw = [prep.SideData(s.name, None, None, *_hf(s), 0.5, False) for s in hole.sides]
    for r in raw:
        r.pieces = [r]
    return raw


def test_crease_join_field_is_in_both_planes():
    raw = _raw(folded_square())
    a, b = raw[0], raw[1]
    j = merge.crease_join(a, b)
    (k,) = [u for u in np.unique(j.Cw.knots)[1:-1]]
    f = at(j.Fw, k)[0]
    for piece, t, s in ((a, 1.0, k - 1e-12), (b, 0.0, k + 1e-12)):
        c = at(piece.Cw, t, 1)
        n_piece = np.cross(to3(c[0], c[1]), to3(c[0], at(piece.Fw, t)[0]))
        cj = j.Cw.evaluate(np.array([s]), 1)[0]
        n_join = np.cross(to3(cj[0], cj[1]), to3(cj[0], f))
        assert angle_deg(n_piece, n_join) < 1e-9
    # the far ends keep their fields
    assert np.allclose(at(j.Fw, 0.0)[0], at(a.Fw, 0.0)[0], atol=1e-13)
    assert np.allclose(at(j.Fw, 1.0)[0], at(b.Fw, 1.0)[0], atol=1e-13)


def test_kinked_hole_is_g1_and_was_not_before(monkeypatch):
    hole = folded_square()
    surfs, rep = get("coons")(hole, angular_tolerance=EPS, measure=True)
    assert rep["engine_g0_max"] < 1e-12 and rep["min_weight"] > 0
    assert rep["engine_g1_boundary_max_deg"] < 1e-3 and rep["g1_inner_max_deg"] < 1e-2
    assert rep["engine_g1_inside_max_deg"] < 1e-2
    # a patch corner at a kink: its tangent plane is perpendicular to the neighbours'
    monkeypatch.setattr(merge, "_kinks", lambda ta, *frames: np.zeros(len(ta), bool))
    _, bad = get("coons")(hole, angular_tolerance=EPS, measure=True)
    assert bad["engine_g1_boundary_max_deg"] > 45


def test_a_creased_corner_that_turns_is_no_kink():
    """The triangle cut off a cube's vertex (faces z = 0, x = 0, y = 0): corner planes 55
    degrees off the faces, but the boundary turns 120 degrees there: ordinary corners."""
    q = np.eye(3)
    sides = []
    for k in range(3):
        a, b = q[k], q[(k + 1) % 3]
        face = np.cross(a, b)                             # that face's normal axis
        d = -(a + b) * (1.0 - face)                       # towards the vertex, in the face
        sides.append(Side(Curve(1, [0, 0, 1, 1], np.array([a, b])),
                          Curve(1, [0, 0, 1, 1], np.array([d, d])), None, name=f"Edge{k + 1}"))
    raw = _raw(Hole(sides))
    ta, na, tb, nb = merge._frames(raw)
    tilt = angle_deg(np.cross(ta, tb), na)
    assert np.all(np.minimum(tilt, 180 - tilt) > 45)
    assert not merge.kink_flags(raw).any()


def folded_disc(slope, degs=(0, 50, 110, 180, 230, 300)):
    """Unit circle across the crease y = 0 of the planes z = 0 (y < 0) and z = slope y
    (y > 0), cut into arcs at ``degs``: kinks at 0 and 180 degrees where the crease is
    above JOIN_DEG (slope >= 0.01), creased flat corners below it, flat corners between."""
    n, sides = len(degs), []
    for k in range(n):
        a0 = np.radians(degs[k])
        a1 = np.radians(degs[(k + 1) % n] + (360 if k == n - 1 else 0))
        h, mid = 0.5 * (a1 - a0), 0.5 * (a0 + a1)
        xy = np.array([[np.cos(a0), np.sin(a0)], [np.cos(mid) / np.cos(h), np.sin(mid) / np.cos(h)],
                       [np.cos(a1), np.sin(a1)]])
        pts = np.c_[xy, (slope if mid < np.pi else 0.0) * xy[:, 1]]
        w = np.array([1.0, np.cos(h), 1.0])
        sides.append(Side(Curve(2, [0, 0, 0, 1, 1, 1], pts, w),
                          Curve(2, [0, 0, 0, 1, 1, 1], -pts, w), None, name=f"Edge{k + 1}"))
    return Hole(sides)


@pytest.mark.parametrize("slope", [0.001, 0.05, 0.15])
def test_folded_disc_is_g1_also_a_step_inside(slope):
    """All patch corners flat after the joins (a 3-sided fill of a smooth-looking loop):
    the creased corners are inside sides, and no spurious knot from the degenerate plane
    at a flat corner itself makes a micro-fold (``engine_g1_inside`` was 24-179 deg)."""
    hole = folded_disc(slope)
    surfs, rep = get("coons")(hole, angular_tolerance=EPS, measure=True)
    assert rep["side_names"] == ["Edge5 + Edge6 + Edge1", "Edge2", "Edge3 + Edge4"]
    assert rep["singular_corners"] == [0, 1, 2] and rep["twist_unmet"] == []
    assert rep["engine_g1_max_deg"] <= EPS and rep["engine_g1_inside_max_deg"] <= EPS
    assert rep["engine_g0_max"] < 1e-12 and rep["min_weight"] > 0
    assert rep["smallest_knot_span"] > 1e-4


def test_angles_skip_a_degenerate_plane():
    """At the flat corner itself the field is tangent to the edge: no plane, angle 0
    (the atan2 of two round-offs); next to it the angle is measured as usual."""
    rng = np.random.default_rng(3)
    e0 = np.tile(np.r_[rng.normal(size=3), 1.0], (3, 1))
    t = rng.normal(size=3)
    e1 = np.tile(np.r_[t, 0.0], (3, 1))
    exact = np.array([np.r_[2.0 * t, 0.0], np.r_[2.0 * t + 1e-12 * rng.normal(size=3), 0.0],
                      np.r_[2.0 * t + rng.normal(size=3), 0.0]])
    new = exact + np.r_[1e-13 * rng.normal(size=3), 0.0]
    new[2] = exact[2] + np.r_[0.1 * np.cross(t, exact[2, :3]), 0.0]
    a = compat.angles(e0, e1, np.concatenate([new, exact], axis=1))
    assert a[0] == 0.0 and a[1] == 0.0 and 1.0 < a[2] < 90.0
