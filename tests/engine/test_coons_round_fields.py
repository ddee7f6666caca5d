"""Coons fill: round (1- and 2-sided) holes with flat split corners, and fields whose
tangential part changes fast (methods/coons/tangential.py).  No FreeCAD."""
import numpy as np
import pytest

from freecad_polarfill.methods import get
from freecad_polarfill.methods.coons.prepare import prepare
from freecad_polarfill.methods.coons.splines import angle_deg, plane_normals, to3
from freecad_polarfill.methods.coons.tangential import cancel_tangential, tangential_rate

from coons_cases import bumped_paraboloid_hole, circle_hole, lens_hole, paraboloid_hole
from test_coons_fill import boundary_metrics, inner_metrics, no_fold, sphere_normal


def _paraboloid_normal(p):
    n = np.concatenate([p[:, :2], np.ones((p.shape[0], 1))], axis=1)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _corner_normal_angles(S, radii, m=9):
    """Max angle (deg) between the patch normal and the sphere normal on quarter circles
    of radius r around the patch corner (0, 0), for each r."""
    th = np.linspace(0.0, np.pi / 2, m)
    out = []
    for r in radii:
        d = S.derivatives(r * np.cos(th), r * np.sin(th), 1)
        n = np.cross(d[:, 1, 0], d[:, 0, 1])
        out.append(angle_deg(n, sphere_normal(d[:, 0, 0])).max())
    return np.array(out)


@pytest.mark.parametrize("make,eps", [(circle_hole, 0.01), (lens_hole, 0.01), (circle_hole, 1.0)])
def test_flat_split_corners_are_tangent_plane_continuous(make, eps):
    """At a split point (180 degree corner) the patch corner is a singular point of the
    parameterisation, but its tangent plane has a limit, the neighbour's: the normal
    around the corner converges linearly to the sphere normal, and the twist knots stay
    coarse (an inconsistent corner twist drove them to spans ~1e-11)."""
    hole = make()
    surfs, rep = get("coons")(hole, angular_tolerance=eps, measure=True)
    flat = rep["singular_corners"]
    assert flat
    g1, pts = boundary_metrics(surfs, sphere_normal, singular=set(flat))
    assert g1 <= eps and inner_metrics(surfs)[1] <= eps
    assert np.abs(np.linalg.norm(pts, axis=1) - 1).max() <= 1e-8
    for k in flat:
        a = _corner_normal_angles(surfs[k], [1e-3, 1e-4, 1e-5])
        assert a[2] < 0.2 * a[0] and a[2] < 1e-2          # -> 0 linearly with r
    assert rep["smallest_knot_span"] > 1e-6
    assert no_fold(surfs) > 0.5


def test_fast_tangential_field_is_cancelled_and_does_not_fold():
    hole = bumped_paraboloid_hole(amp=3.0)
    surfs, rep = get("coons")(hole, angular_tolerance=0.1)
    assert rep["tangential_cancelled"] == ["Edge1"]
    g1, pts = boundary_metrics(surfs, _paraboloid_normal)
    assert np.abs(pts[:, 2] + 0.5 * (pts[:, 0] ** 2 + pts[:, 1] ** 2)).max() <= 1e-12
    assert g1 <= 0.1 and inner_metrics(surfs)[1] <= 0.1
    assert no_fold(surfs) > 0.5
    # without the cancellation the patch next to the bump folds back
    bad, rep0 = get("coons")(hole, angular_tolerance=0.1, cancel_tangential=False)
    assert rep0["tangential_cancelled"] == []
    assert no_fold(bad) < 0.0


def test_cancel_tangential_keeps_planes_and_makes_the_field_perpendicular():
    bumped = prepare(bumped_paraboloid_hole(amp=3.0), cancel_tangential=False)[0]
    plain = prepare(paraboloid_hole(5, seed=4), cancel_tangential=False)
    assert tangential_rate(bumped.Cw, bumped.Fw) > 6 > max(
        tangential_rate(s.Cw, s.Fw) for s in plain)
    new, changed = cancel_tangential(bumped.Cw, bumped.Fw)
    assert changed and new.degree <= bumped.Fw.degree + 1
    t = np.linspace(0.0, 1.0, 201)[1:-1]
    assert angle_deg(plane_normals(bumped.Cw, new, t),
                     plane_normals(bumped.Cw, bumped.Fw, t)).max() < 1e-9
    e = bumped.Cw.evaluate(t, 1)
    T = to3(e[:, 0], e[:, 1])

    def cosine(F):
        D = to3(e[:, 0], F(t))
        return np.abs(np.sum(T * D, 1) / np.linalg.norm(T, axis=1) / np.linalg.norm(D, axis=1))

    # the bump g C' lies in the space of b and is cancelled; the paraboloid's own
    # (rational) tangential part is interpolated, to about 1e-3
    assert cosine(bumped.Fw).max() > 0.5 and cosine(new).max() < 2e-3
    same, changed = cancel_tangential(plain[1].Cw, plain[1].Fw)
    assert not changed and same is plain[1].Fw
