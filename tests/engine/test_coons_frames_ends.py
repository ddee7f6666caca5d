"""merge._frames from the sides' pole ends (Spline.ends, NURBS Book eq. 3.7) in one pass:
the numbers of splines.at at t = 0 and 1 side by side, bit for bit.  No FreeCAD."""
import numpy as np
import pytest

from test_coons_shared_samples import HOLES
from freecad_polarfill.methods.coons import merge
from freecad_polarfill.methods.coons.prepare import prepare
from freecad_polarfill.methods.coons.splines import at, cross3, to3


def _frames_by_at(sides):
    c0 = np.array([at(s.Cw, 0.0, 1) for s in sides])
    c1 = np.roll(np.array([at(s.Cw, 1.0, 1) for s in sides]), 1, axis=0)
    f0 = np.array([at(s.Fw, 0.0)[0] for s in sides])
    f1 = np.roll(np.array([at(s.Fw, 1.0)[0] for s in sides]), 1, axis=0)
    ta, tb = to3(c1[:, 0], c1[:, 1]), to3(c0[:, 0], c0[:, 1])
    return ta, cross3(ta, to3(c1[:, 0], f1)), tb, cross3(tb, to3(c0[:, 0], f0))


@pytest.mark.parametrize("name", sorted(HOLES))
def test_frames_from_pole_ends_are_those_of_at(name):
    sides = prepare(HOLES[name]())
    # Möbius-mapped fields are ordinary Curves (splines.at evaluates them): the loop
    fast = all(isinstance(c, merge.Spline) for s in sides for c in (s.Cw, s.Fw))
    assert (merge._pole_ends(sides) is not None) == fast
    assert fast or name in ("lens", "mobius")
    for a, b in zip(merge._frames(sides), _frames_by_at(sides)):
        np.testing.assert_array_equal(a, b)


def test_frames_fall_back_for_other_curves():
    sides = prepare(HOLES["sphere5"]())
    ref = merge._frames(sides)
    s = sides[1]
    s.Cw = s.Cw.reparameterize(0.0, 2.0)             # an ordinary Curve on [0, 2]
    assert merge._pole_ends(sides) is None
    got = merge._frames(sides)                       # by splines.at (its own evaluation)
    for a, b in zip(got, _frames_by_at(sides)):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(got[2][2], ref[2][2], rtol=1e-6, atol=0)  # same direction
