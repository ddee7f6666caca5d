"""space.basis_at keeps the last corners' basis (three callers ask on one space)."""
import numpy as np
import pytest

from freecad_polarfill.methods.polar import space


def _space(rng):
    brk = np.sort(np.concatenate([[0.0], rng.uniform(0.01, 0.99, 11)]))
    mult = rng.integers(1, 5, brk.size)
    return space.periodic_knots(brk, mult, 6), brk


@pytest.mark.parametrize("seed", range(3))
def test_cached_orders_are_the_fresh_ones(seed, monkeypatch):
    rng = np.random.default_rng(700 + seed)
    knots, brk = _space(rng)
    t = np.concatenate([brk[:3], rng.uniform(0, 1, 2)])
    fresh = {}
    for nder in (0, 1, 2, 3):
        space._BASIS_CACHE.clear()
        fresh[nder] = space._basis_at(knots, 6, space.n_ctrl(knots, 6), t, nder)
    space._BASIS_CACHE.clear()
    calls = []
    real = space._basis_at
    monkeypatch.setattr(space, "_basis_at", lambda *a: calls.append(a[-1]) or real(*a))
    for nder in (2, 1, 0, 1, 3, 2):          # the fit's 2, the quartic's and hold's 1 ...
        cols, ders = space.basis_at(knots, 6, t, nder)
        assert np.array_equal(cols, fresh[nder][0]) and np.array_equal(ders, fresh[nder][1])
        assert not cols.flags.writeable and not ders.flags.writeable
    # computed once to order 2 (kept), once to order 3 (not kept: the order-2 entry stays)
    assert calls == [2, 3]
    # other parameters or knots: computed anew
    space.basis_at(knots, 6, t[:2], 1)
    space.basis_at(knots + 0.0 * knots, 6, t[:2], 1)
    assert calls == [2, 3, 2]
    knots2 = knots.copy()
    knots2[-1] += 1e-3
    space.basis_at(knots2, 6, t[:2], 1)
    assert calls == [2, 3, 2, 2]
