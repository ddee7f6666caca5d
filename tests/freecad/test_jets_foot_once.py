"""Foot points with one surface evaluation (jet_project.foot_points_once_cm) against the
plain Gauss-Newton iteration (foot_points_cm): the same foot points, bit for bit, where
one step converges (every sample of the ellipsoid's followed sides), S within 1e-13 of
the size, S_u, S_v within 1e-11 and the second partials within 1e-5 (relative: moved
by Taylor's formula, the second partials those at the start), the same convergence
test; from far starts the points that need more steps are iterated as before."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import FreeCAD  # noqa: E402,F401

from freecad_polarfill.freecad import holes, jet_project, jet_sample  # noqa: E402

import _hole_shapes as hs  # noqa: E402


def _followed():
    """The ellipsoid hole's samplers that follow their 3D curve (set up)."""
    ordered = holes.order_hole(hs.bench_hole("ellipsoid_hole"))
    cache = {}
    sms = [jet_sample._Sampler(p, 2, cache, p.pcurve(), setup=False) for p in ordered]
    jet_sample.setup_samplers(sms)
    got = [sm for sm in sms if sm.edge3d is not None]
    assert len(got) == 3
    return got


def _inputs(sm, x, far=0.0):
    t = sm.edge_param(x)[0]
    uv0 = sm.pcurve.points(t) + far * np.sin(7 * x)[:, None] * np.array([1.0, -0.6])
    return (jet_project.cm_evaluator(sm.surface), uv0,
            np.ascontiguousarray(sm.edge3d.points(t).T), np.full(x.size, sm.scale))


@pytest.mark.parametrize("order", [1, 2])
def test_one_evaluation_gives_the_iteration_s_foot_points(order):
    rng = np.random.default_rng(5)
    for sm in _followed():
        x = np.sort(rng.uniform(0.0, 1.0, 301))
        ev, uv0, target, scale = _inputs(sm, x)
        calls = []
        counted = lambda uv, o: calls.append(o) or ev(uv, o)       # noqa: E731
        uv, jets, moved, start = jet_project.foot_points_once_cm(counted, uv0, target, scale,
                                                                 order)
        ref = jet_project.foot_points_cm(ev, uv0, target, scale, 2)
        assert calls == [2]                                   # one evaluation, no fallback
        assert np.array_equal(uv, ref[0]) and np.array_equal(start, ref[3])
        assert np.array_equal(moved, ref[2]) and not moved.any()
        assert jets.shape == (3 * order, 3, x.size)
        size = np.abs(ref[1][0]).max()
        assert 0 < np.abs(jets[0] - ref[1][0]).max() < 1e-13 * size
        for k in (1, 2):
            assert np.abs(jets[k] - ref[1][k]).max() < 1e-11 * np.abs(ref[1][k]).max()
        for k in range(3, 3 * order):                      # the start's: O(S''' |delta|)
            err = np.abs(jets[k] - ref[1][k]).max() / np.abs(ref[1][k]).max()
            assert 1e-12 < err < 1e-5


def test_far_starts_fall_back_to_the_iteration():
    """Starts 0.05 off: the points whose predicted second step is not converged are
    evaluated at the first iterate and iterated as in foot_points_cm (same uv, jets and
    moved for them, bit for bit); the others are those one step converges."""
    sm = _followed()[0]
    x = np.linspace(0.0, 1.0, 57)
    ev, uv0, target, scale = _inputs(sm, x, far=0.05)
    uv, jets, moved, start = jet_project.foot_points_once_cm(ev, uv0, target, scale)
    ref = jet_project.foot_points_cm(ev, uv0, target, scale, 2)
    again = ~np.isclose(uv0, ref[0], rtol=0, atol=1e-4).all(axis=1)   # moved far: many steps
    assert again.sum() > 40
    assert np.array_equal(uv[again], ref[0][again])
    assert np.array_equal(jets[:, :, again], ref[1][:, :, again])
    assert np.array_equal(moved, ref[2]) and np.any(moved > 0) and np.any(moved == 0)
    assert np.array_equal(start, ref[3])


def test_extra_points_get_their_exact_jets():
    sm = _followed()[0]
    x = np.linspace(0.0, 1.0, 41)
    ev, uv0, target, scale = _inputs(sm, x)
    extra = uv0[::3] + 1e-3
    uv, both, _, _ = jet_project.foot_points_once_cm(ev, uv0, target, scale, 2, extra=extra)
    assert both.shape == (6, 3, x.size + extra.shape[0])
    assert np.array_equal(both[:, :, x.size:], ev(extra, 2))
    assert np.array_equal(uv, jet_project.foot_points_cm(ev, uv0, target, scale)[0])
