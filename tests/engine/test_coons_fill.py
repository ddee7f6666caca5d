"""Yang 2006 rational Coons fill, end to end, on analytic holes (no FreeCAD).

Sphere holes: every boundary is an exact rational circle arc (a plane section
of the unit sphere), so G0 is checked as |P| = 1 and P on the side's plane,
and G1 against the exact sphere normal P; nothing comes from the fill's own
report.
"""
from functools import lru_cache

import numpy as np
import pytest

from freecad_polarfill.errors import FillError, HoleError
from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods import get
from freecad_polarfill.nurbs import reparam

from coons_cases import circle_hole, lens_hole, paraboloid_hole, sphere_field, sphere_hole

#: Edge parameters: uniform plus geometric towards both ends (the twist knots sit there).
_G = np.geomspace(1e-6, 0.05, 40)
S_EDGE = np.unique(np.r_[np.linspace(0, 1, 151), _G, 1 - _G])


def _normal(S, u, v):
    d = S.derivatives(u, v, 1)
    n = np.cross(d[:, 1, 0], d[:, 0, 1])
    return d[:, 0, 0], n / np.linalg.norm(n, axis=1, keepdims=True)


def _deg(a, b):
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.sum(a * b, axis=1)))


def _edges(S, skip_corner=False):
    s = S_EDGE[1:] if skip_corner else S_EDGE
    z = np.zeros_like(s)
    return [(s, z), (z, s)]                     # v = 0 (side k), u = 0 (side k - 1)


def boundary_metrics(surfs, truth_normal, singular=()):
    """Max |truth residual|-free G1 angle along the boundary edges and the edge points."""
    g1, pts = 0.0, []
    for k, S in enumerate(surfs):
        for u, v in _edges(S, k in singular):
            p, n = _normal(S, u, v)
            g1 = max(g1, _deg(n, truth_normal(p)).max())
            pts.append(p)
    return g1, np.concatenate(pts)


def inner_metrics(surfs):
    """Max gap and normal angle between patch k (u = 1) and patch k + 1 (v = 1)."""
    s = S_EDGE
    g0 = g1 = 0.0
    for k, S in enumerate(surfs):
        T = surfs[(k + 1) % len(surfs)]
        pa, na = _normal(S, np.ones_like(s), s)
        pb, nb = _normal(T, s, np.ones_like(s))
        g0 = max(g0, np.linalg.norm(pa - pb, axis=1).max())
        g1 = max(g1, _deg(na, nb).max())
    return g0, g1


def no_fold(surfs, m=41):
    """Smallest cosine between a patch's normals on an m x m grid and its mean normal."""
    u, v = [a.ravel() for a in np.meshgrid(np.linspace(0.01, 0.99, m), np.linspace(0.01, 0.99, m))]
    out = 1.0
    for S in surfs:
        _, n = _normal(S, u, v)
        mean = n.mean(axis=0)
        out = min(out, float((n @ (mean / np.linalg.norm(mean))).min()))
    return out


def sphere_normal(p):
    return p / np.linalg.norm(p, axis=1, keepdims=True)


@lru_cache(maxsize=None)
def _fill(case, eps, method="coons"):
    hole = {"tri": lambda: sphere_hole(3, jitter=0.4, seed=1),
            "penta": lambda: sphere_hole(5, base_z=0.2),
            "hexa": lambda: sphere_hole(6, jitter=0.3, seed=2),
            "twelve": lambda: sphere_hole(12),
            "cubic": lambda: sphere_hole(4, elevate=1, refine=[0.3, 0.6]),
            "lens": lens_hole, "circle": circle_hole}[case]()
    return hole, get(method)(hole, angular_tolerance=eps, measure=True)


def _plane_residual(hole, pts):
    """Distance of each point to the nearest side plane (sides are plane sections)."""
    res = []
    for s in hole.sides:
        q = s.C(np.linspace(0, 1, 3))
        m = np.cross(q[1] - q[0], q[2] - q[0])
        m /= np.linalg.norm(m)
        res.append(np.abs((pts - q[0]) @ m))
    return np.min(res, axis=0)


@pytest.mark.parametrize("case", ["tri", "penta", "hexa"])
@pytest.mark.parametrize("eps", [1.0, 0.1, 0.01])
def test_sphere_epsilon_g1(case, eps):
    hole, (surfs, rep) = _fill(case, eps)
    assert len(surfs) == hole.n
    size = hole.size()
    g1, pts = boundary_metrics(surfs, sphere_normal)
    # G0 exact on the rational arcs: on the sphere and on the side planes
    assert np.abs(np.linalg.norm(pts, axis=1) - 1).max() <= 1e-8 * size
    assert _plane_residual(hole, pts).max() <= 1e-8 * size
    assert g1 <= eps
    gi0, gi1 = inner_metrics(surfs)
    assert gi0 <= 1e-10 * size and gi1 <= eps
    for S in surfs:
        assert S.rational and S.weights.min() > 0
    assert no_fold(surfs) > 0.5
    assert rep["min_weight"] == pytest.approx(min(S.weights.min() for S in surfs))
    assert rep["engine_g1_max_deg"] <= eps and rep["engine_g0_max"] <= 1e-8 * size


def test_knots_grow_as_epsilon_shrinks():
    reps = [_fill("hexa", e)[1][1] for e in (1.0, 0.1, 0.01)]
    knots = [r["knots_inserted_total"] for r in reps]
    spans = [r["smallest_knot_span"] for r in reps]
    assert knots[0] < knots[1] <= knots[2] and knots[2] > 0
    assert spans[0] > spans[1] > spans[2] > 0
    # the report lists one entry per patch
    assert len(reps[2]["knots_inserted"]) == 6 == len(reps[2]["degrees"])
    assert all(c[0] > d[0] for c, d in zip(reps[2]["control_points"], reps[2]["degrees"]))


def test_twelve_sides_and_higher_degree_boundaries():
    for case in ("twelve", "cubic"):
        hole, (surfs, rep) = _fill(case, 0.1)
        g1, pts = boundary_metrics(surfs, sphere_normal)
        assert np.abs(np.linalg.norm(pts, axis=1) - 1).max() <= 1e-8
        assert g1 <= 0.1 and inner_metrics(surfs)[1] <= 0.1
        assert min(S.weights.min() for S in surfs) > 0
    # cubic arcs: D of degree 6 times a linear factor is of degree 7 exactly; it is held
    # within the lean share of epsilon by the leaner space of degree 6 (bcross._lean_spaces)
    assert rep["degrees"][0] == (6, 6)


@pytest.mark.parametrize("case,sides,flat", [("lens", 3, 1), ("circle", 3, 3)])
def test_one_and_two_sided_holes_are_split(case, sides, flat):
    hole, (surfs, rep) = _fill(case, 0.1)
    assert len(surfs) == sides == rep["sides"]
    sing = set(rep["singular_corners"])
    assert len(sing) == flat     # split points: flat corners, joined while > 3 sides remain
    g1, pts = boundary_metrics(surfs, sphere_normal, singular=sing)
    assert np.abs(np.linalg.norm(pts, axis=1) - 1).max() <= 1e-8
    assert g1 <= 0.1 and inner_metrics(surfs)[1] <= 0.1


def test_non_rational_paraboloid():
    hole = paraboloid_hole(5, seed=4)
    surfs, rep = get("coons")(hole, angular_tolerance=0.1)

    def nrm(p):
        n = np.concatenate([p[:, :2], np.ones((p.shape[0], 1))], axis=1)
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    g1, pts = boundary_metrics(surfs, nrm)
    assert no_fold(surfs) > 0.5
    assert np.abs(pts[:, 2] + 0.5 * (pts[:, 0] ** 2 + pts[:, 1] ** 2)).max() <= 1e-12
    assert g1 <= 0.1 and inner_metrics(surfs)[1] <= 0.1
    assert all(np.allclose(S.weights, 1.0) for S in surfs)     # non-rational input


def test_mobius_makes_corner_weights_consistent():
    """Sides whose end weights differ (Yang condition 1) are reparameterized, still exact."""
    base = sphere_hole(4, seed=5, jitter=0.2)
    sides = []
    for k, s in enumerate(base.sides):
        C = reparam.mobius(s.C, 0.3 + 0.1 * k)         # same arc, end weights != 1
        C = reparam.scale_weights(C, 1.7)
        sides.append(Side(C, sphere_field(C), None, name=s.name))
    hole = Hole(sides)
    surfs, rep = get("coons")(hole, angular_tolerance=0.1)
    assert any(a != 0.5 for a in rep["mobius_alphas"])
    g1, pts = boundary_metrics(surfs, sphere_normal)
    assert np.abs(np.linalg.norm(pts, axis=1) - 1).max() <= 1e-8
    assert _plane_residual(hole, pts).max() <= 1e-8
    assert g1 <= 0.1 and inner_metrics(surfs)[1] <= 0.1


def test_piegl_variant_leaves_a_gap_on_rational_boundaries():
    hole, (surfs, rep) = _fill("hexa", 0.1, "piegl")
    _, (rsurfs, rrep) = _fill("hexa", 0.1)
    _, pts = boundary_metrics(surfs, sphere_normal)
    gap = np.abs(np.linalg.norm(pts, axis=1) - 1).max()
    assert gap > 1e-3                                   # Yang Fig. 13
    assert all(np.allclose(S.weights, 1.0) for S in surfs)
    assert rep["engine_g0_max"] > 1e3 * rrep["engine_g0_max"] and rep["engine_g0_max"] > 1e-3
    assert rep["method"] == "piegl" and rrep["method"] == "coons"


def test_bad_input_names_the_side():
    h = sphere_hole(5)
    s = h.sides
    moved = Side(s[2].C.with_cpw(s[2].C.cpw + np.r_[0.05, 0, 0, 0] * s[2].C.cpw[:, 3:]),
                 s[2].D, None, name="Edge3")
    with pytest.raises(HoleError, match="Edge2.*Edge3|Edge3.*Edge4"):
        get("coons")(Hole([s[0], s[1], moved, s[3], s[4]]))
    with pytest.raises(FillError, match="13 sides"):
        get("coons")(sphere_hole(13))
    with pytest.raises(FillError, match="angular_tolerance"):
        get("coons")(h, angular_tolerance=0.0)
    reflex = sphere_hole(12, jitter=0.3)                # corner 1 turns by more than 180 deg
    with pytest.raises(FillError, match="Edge1.*Edge2|corner"):
        get("coons")(reflex)


def test_report_gives_the_section6_scaling():
    """The report shows Yang section 6 step 7: one l_s / l_e ratio per inner curve
    (1 where no weight needed it), the smallest weight of the rows next to the
    inner curves (positive), and the absorbed end residual (rounding level)."""
    _, rep = get("coons")(sphere_hole(5), angular_tolerance=0.1)
    assert len(rep["lambda_ratios"]) == rep["sides"] == 5
    assert all(r > 0 for r in rep["lambda_ratios"])
    assert rep["sv_weight_min"] > 0
    assert rep["inner_end_residual_max"] < 1e-9
