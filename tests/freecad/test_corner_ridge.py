"""bench/corner_ridge.py: the ring profile reads a smooth surface as turn == net, and finds its corners."""
import os
import sys

import numpy as np

import FreeCAD  # noqa: F401
import Part

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(__file__))), "bench"))
import corner_ridge  # noqa: E402


def _sphere_patch():
    """The unit sphere as a rational B-spline (OCC's exact conversion)."""
    return Part.makeSphere(1.0).Faces[0].toNurbs().Faces[0].Surface


def test_a_smooth_surface_turns_by_its_net_angle_and_the_turn_is_the_sphere_arc():
    s = _sphere_patch()
    u0, u1, v0, v1 = s.bounds()
    uc, v = 0.5 * (u0 + u1), 0.5 * (v0 + v1)
    turn, net, width = corner_ridge.ring_profile(s, uc, v, 0.02)
    assert abs(turn - net) < 1e-6 * net
    # on the unit sphere the normal turns by the arc length it travels (radians)
    assert abs(np.radians(turn) - width) < 1e-5 * width


def test_corner_params_find_the_boundary_points_nearest_the_vertices():
    s = _sphere_patch()
    u0, u1, v0, v1 = s.bounds()
    want = [u0 + 0.25 * (u1 - u0), u0 + 0.8 * (u1 - u0)]
    found = corner_ridge.corner_params(s, [[*s.value(u, v1)] for u in want])
    step = (u1 - u0) / (corner_ridge.SEARCH - 1)
    assert np.allclose(found, want, atol=step)
