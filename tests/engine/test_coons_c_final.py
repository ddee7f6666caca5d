"""prepare.split_sides skips the jump test of the boundaries whose multiplicities are
final (hole.Side.c_knots_final, set by freecad/jets.py on followed sides with C on knots
of its own) and tests every other boundary as before."""
import dataclasses

import numpy as np
import pytest

from freecad_polarfill.hole import Side
from freecad_polarfill.methods.coons import prepare

from coons_cases import sphere_hole

T = np.linspace(0.0, 1.0, 97)


def _faked_sides(final, fit=1e-9, seed=3):
    """Sides whose C has knots of multiplicity p - 1 at 0.3 and 0.6 that the jump test
    lowers (the curve is smooth there); ``final[i]``: side i's c_knots_final."""
    base = sphere_hole(5, jitter=0.2, seed=seed, elevate=3)
    out = []
    for s, f in zip(base.sides, final):
        C = s.C
        for u in (0.3, 0.6):
            C = C.insert_knot(u, C.degree - 1)
        out.append(Side(C, s.D, None, name=s.name, exact=False, fit_error=np.full(3, fit),
                        c_knots_final=f))
    return base.sides, out


def test_default_is_tested():
    side = Side(None, None)
    assert side.c_knots_final is False


@pytest.mark.parametrize("final", [(True, False, True, False, False),
                                   (False,) * 5, (True,) * 5])
def test_final_boundaries_are_passed_through(final):
    base, sides = _faked_sides(final)
    got = prepare.split_sides(sides, smooth=True)
    tested = prepare.split_sides([dataclasses.replace(s, c_knots_final=False)
                                  for s in sides], smooth=True)
    for (C, D, _), (C0, _, _), s, b, f in zip(got, tested, sides, base, final):
        assert D is s.D
        if f:
            assert C is s.C                                   # untested, as given
        else:                                                # as without the flag
            assert np.array_equal(C.knots, C0.knots) and np.array_equal(C.cpw, C0.cpw)
            assert C.n_ctrl < s.C.n_ctrl
        assert np.abs(C(T) - b.C(T)).max() <= 1e-9


def test_no_smooth_no_test():
    _, sides = _faked_sides((False,) * 5)
    for (C, _, _), s in zip(prepare.split_sides(sides), sides):
        assert C is s.C
