"""The first ring of a cap made coplanar with its pole in floating point (polar.pole_ring):
the pole spread then shrinks with the ring instead of growing like 1/v below 3e-4."""
import numpy as np
import pytest

from freecad_polarfill.analysis_pole import pole_spread
from freecad_polarfill.methods import get
from freecad_polarfill.methods.polar import pole_ring
from freecad_polarfill.methods.polar.conditions import pole_conditions

from polar_cases import mapped_hole, sphere_ngon

RINGS = (1e-3, 1e-4, 1e-5)


def SNAP(S, normal):
    """What fill does to the rows of S: pole_ring.g2_first_ring."""
    return pole_ring.g2_first_ring(S.cpw, normal, S.knots_u, S.degree_u)


def _cap(n, shift, axis_normal, monkeypatch=None):
    """Polar cap of a sphere n-gon moved by ``shift``; the pole normal is +z, or tilted.
    With ``monkeypatch``: as built, without fill's snapping of the first ring."""
    hole = sphere_ngon(n, r=2.0, theta=0.6, phase=0.3)
    if not axis_normal:
        c, s = np.cos(0.7), np.sin(0.7)
        Rm = np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        hole = mapped_hole(hole, lambda x: x @ Rm.T + shift,
                           lambda x: np.broadcast_to(Rm, (len(x), 3, 3)))
    else:
        hole = mapped_hole(hole, lambda x: x + shift, lambda x: np.broadcast_to(np.eye(3), (len(x), 3, 3)))
    if monkeypatch is None:
        (S,), rep = get("polar")(hole)
        return S, rep
    with monkeypatch.context() as mp:
        mp.setattr(pole_ring, "g2_first_ring", lambda rows, *a, **k: (rows, 0.0, 0.0))
        (S,), rep = get("polar")(hole)
    return S, rep


@pytest.mark.parametrize("axis_normal", [True, False])
def test_snapped_ring_is_planar_and_moves_by_ulps(axis_normal, monkeypatch):
    shift = np.array([7.3, -11.1, 9.7])
    S, rep = _cap(5, shift, axis_normal, monkeypatch)
    rows = S.cpw
    out, before, after = SNAP(S, rep["normal"])
    assert np.array_equal(_cap(5, shift, axis_normal)[0].cpw, out)   # what fill builds
    changed = np.ones(rows.shape[1], bool)
    changed[1:3] = False
    assert np.array_equal(out[:, changed], rows[:, changed])
    move = np.abs(out[:, 1, :3] - rows[:, 1, :3]).max()
    size = np.ptp(rows[..., :3].reshape(-1, 3), axis=0).max()
    print("off plane before", before, "after", after, "move", move)
    assert before > 1e-16 and after < before / 4 and move < 1e-12 * size
    if axis_normal:
        assert after == 0.0                   # an axis normal: the ring snaps exactly
    # Conditions 1 and 2 still hold to rounding
    pc = pole_conditions(S.with_cpw(out))
    assert pc["g1"] and pc["g2"]


def test_snapped_ring_pole_spread_shrinks(monkeypatch):
    """A cap far from the origin (|O| ~ 17): as built, the ring curvature at v = 1e-5 is
    float noise of the first ring's normal rounding (~1/v); snapped, the spread falls
    with v down to the rounding floor of the measurement (~eps / v^2, 1e-8 at 1e-4)."""
    S, rep = _cap(5, np.array([7.3, -11.1, 9.7]), True, monkeypatch)
    out, _, _ = SNAP(S, rep["normal"])
    sp0 = pole_spread(S, "v0", RINGS)["spread_rel"]
    sp1 = pole_spread(S.with_cpw(out), "v0", RINGS)["spread_rel"]
    print("as built", sp0, "snapped", sp1)
    assert sp1[1e-4] < sp1[1e-3] and sp1[1e-4] < 1e-7
    assert sp1[1e-5] < sp0[1e-5] / 10


def test_representable_normal_drops_invisible_tilt():
    N = pole_ring.representable_normal([1e-12, -3e-11, -2.0])
    assert np.array_equal(N, [0.0, 0.0, -1.0])
    M = np.array([0.6, 0.8, 1e-3])
    assert np.allclose(pole_ring.representable_normal(M), M / np.linalg.norm(M), rtol=0, atol=0)
