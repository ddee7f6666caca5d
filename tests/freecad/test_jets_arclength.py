"""The arc-length-like parameter of fitted sides (freecad/jet_arclength.py), measured
knot savings and fill figures with it switched on, and the corner data of hole.py."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from bench import cases  # noqa: E402
from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.freecad import holes, jet_sample, jets  # noqa: E402
from freecad_polarfill.hole import Corner  # noqa: E402

import _robust_checks as rc  # noqa: E402


@pytest.fixture
def arclength(monkeypatch):
    """The map on every fitted side (by default only on closed edges)."""
    monkeypatch.setattr(jet_sample, "USE_ARCLENGTH", True)
    monkeypatch.setattr(jet_sample, "ARCLENGTH_CLOSED_ONLY", False)


def _ellipsoid_pairs():
    return holes.order_hole(holes.find_holes(cases.ellipsoid_hole().shape)[0])


def test_map_is_monotone_exact_at_the_ends_and_of_nearly_constant_speed(arclength):
    """Speed |d uv / dx| of the pcurve within 1e-4 of its mean (measured 3.3e-5 on the
    ellipsoid; the map is the pcurve's also where the side follows its 3D curve, whose
    foot points' parameter speed differs from the pcurve's by up to 6e-4)."""
    for pair in _ellipsoid_pairs():
        sm = jets._Sampler(pair, 2)
        assert sm.amap is not None
        x = np.linspace(0.0, 1.0, 2001)
        t, dt = sm.edge_param(x)
        assert t[0] == sm.t0 and t[-1] == sm.t1
        assert np.all(np.diff(t) * np.sign(sm.t1 - sm.t0) > 0) and np.all(dt * (sm.t1 - sm.t0) > 0)
        speed = np.linalg.norm(sm.start(x)[1], axis=1)           # the pcurve's own speed
        assert np.ptp(speed) < 1e-4 * speed.mean(), np.ptp(speed) / speed.mean()


def test_map_removes_the_speed_kinks_at_the_pcurve_knots(arclength):
    """d|uv'|/dx jumps by up to 60 % at the C^1 knots in the edge parameter; in x of
    the map the speed's one-sided slopes agree to 1e-5 relative."""
    pair = _ellipsoid_pairs()[0]
    sm = jets._Sampler(pair, 2)
    d = 1e-5
    for xk in sm.amap.xk:
        x = xk + d * np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
        s = np.linalg.norm(sm.start(x)[1], axis=1)
        left, right = (3 * s[2] - 4 * s[1] + s[0]) / (2 * d), (-3 * s[2] + 4 * s[3] - s[4]) / (2 * d)
        assert abs(right - left) < 1e-5 * s[2], (xk, right - left)


def _coefficients(pairs):
    hole = jets.engine_hole(pairs)
    return [s.C.cpw.shape[0] for s in hole.sides], hole


def test_arclength_fits_meet_the_tolerance_with_about_as_many_coefficients(monkeypatch):
    pairs = _ellipsoid_pairs()
    monkeypatch.setattr(jet_sample, "USE_ARCLENGTH", False)
    before, _ = _coefficients(pairs)
    monkeypatch.setattr(jet_sample, "USE_ARCLENGTH", True)
    monkeypatch.setattr(jet_sample, "ARCLENGTH_CLOSED_ONLY", False)
    after, hole = _coefficients(pairs)
    print("coefficients per side", before, "->", after)
    # following the 3D curve the map saves nothing on the ellipsoid (measured 179 -> 189;
    # 196 -> 166 on the pcurve alone): its use is the kinks of the 1-edge loops (cone)
    assert sum(after) <= 1.1 * sum(before)
    for side in hole.sides:
        scale = [np.ptp(side.C(np.linspace(0, 1, 33)), axis=0).max(), np.abs(side.D([0.5])).max(),
                 1.0]
        assert np.all(side.fit_error <= 1e-6 * np.maximum(scale, 1.0))


def _cone_hole():
    import test_robustness_faces as rf
    return rc.inner_hole(rf.cone_hole())


def test_cone_loop_g0_from_the_boundary_fit(monkeypatch):
    """The 1-edge cone intersection loop: G0 of the polar cap is set by the C fit's
    kinks at the pcurve knots (1.7e-7 x size in the edge parameter, under 1e-7 with
    the arc-length map)."""
    hole = _cone_hole()
    monkeypatch.setattr(jet_sample, "USE_ARCLENGTH", True)
    r = api.fill_hole(hole, method="polar", samples=rc.SAMPLES)
    fig = rc.figures(r)
    assert fig["g0_rel"] <= rc.G0_REL, fig


def test_vectorised_corners_equal_the_definition():
    hole = jets.engine_hole(holes.find_holes(cases.ellipsoid_hole().shape)[0])
    for k, c in enumerate(hole.corners()):
        prev, s = hole.sides[k - 1], hole.sides[k]
        p_end, p_start = prev.C([1.0])[0], s.C([0.0])[0]
        ref = Corner(0.5 * (p_end + p_start), prev.normal(np.array([1.0]))[0],
                     s.normal(np.array([0.0]))[0], float(np.linalg.norm(p_end - p_start)))
        assert np.abs(c.point - ref.point).max() < 1e-14 * 10
        assert np.abs(c.normal_in - ref.normal_in).max() < 1e-14
        assert np.abs(c.normal_out - ref.normal_out).max() < 1e-14
        assert abs(c.gap - ref.gap) < 1e-15 and abs(c.angle_deg - ref.angle_deg) < 1e-9
