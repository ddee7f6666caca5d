"""fill._ringing by prefix scans: the same pieces as growing the frozen set step by step."""
import numpy as np
import pytest

from freecad_polarfill.methods.polar import fill


def _grown(frozen, ratio):
    """The step-by-step growth (the loop _ringing replaced), the reference."""
    frozen, new = frozen.copy(), frozen.copy()
    while new.any():
        idx = np.flatnonzero(new)
        new = np.zeros(frozen.size, bool)
        for nb in ((idx + 1) % frozen.size, (idx - 1) % frozen.size):
            new[nb[~frozen[nb] & (ratio[nb] <= fill.RING * ratio[idx])]] = True
        frozen |= new
    return frozen


@pytest.mark.parametrize("seed", range(40))
def test_ringing_is_the_stepwise_growth(seed):
    rng = np.random.default_rng(seed)
    r = int(rng.integers(1, 60))
    # ratios falling by ~RING a piece in places (geometric runs), random elsewhere
    ratio = np.exp(rng.normal(0.0, 1.5, r)) * np.where(rng.random(r) < 0.5, 1.0, 0.1)
    if seed % 5 == 0:
        ratio[rng.integers(0, r, 3)] = 0.0              # zeros pass every step (<= 0)
    if seed % 7 == 0:
        ratio[:] = 1.0 / 3.0 ** np.arange(r)              # one long falling run
    frozen = rng.random(r) < 0.1
    got = fill._ringing(frozen, ratio)
    assert np.array_equal(got, _grown(frozen, ratio))
    assert not np.shares_memory(got, frozen)


def test_ringing_wraps_and_stops_at_a_rise():
    ratio = np.array([1.0, 0.4, 0.1, 0.5, 0.2, 0.09, 3.0, 2.0])
    frozen = np.zeros(8, bool)
    frozen[0] = True
    # right: 0 -> 1 -> 2 (0.1 <= 0.2), then 0.5 > 0.05 stops; left: 0 -> 7? 2.0 > 0.5: no
    assert np.flatnonzero(fill._ringing(frozen, ratio)).tolist() == [0, 1, 2]
    frozen[:] = False
    frozen[6] = True            # right: 2.0 > 1.5 stops; left: 0.09 <= 1.5, then 0.2 > 0.045
    assert np.flatnonzero(fill._ringing(frozen, ratio)).tolist() == [5, 6]
    frozen[:] = False
    frozen[2] = True                            # left: 0.4 > 0.05 stops at once; right too
    assert np.flatnonzero(fill._ringing(frozen, ratio)).tolist() == [2]
    ratio[:] = 0.0                              # no ratio: every step allowed, all around
    assert fill._ringing(frozen, ratio).all()
