"""space._collocation: the basis functions of each row's span only, bit for bit the
identity spline's values (the dense evaluation it replaces)."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import space
from freecad_polarfill.methods.coons.spline4 import evaluate_bs


def _knots(rng, p, inner, mult):
    """Clamped knots on [0, 1] with ``inner`` random interior breaks of multiplicity <= mult."""
    brk = np.sort(rng.uniform(0.05, 0.95, inner))
    reps = rng.integers(1, mult + 1, inner)
    return np.concatenate([np.zeros(p + 1), np.repeat(brk, reps), np.ones(p + 1)])


@pytest.mark.parametrize("p", [1, 2, 3, 5, 6, 8])
def test_collocation_is_the_identity_spline_bit_for_bit(p):
    rng = np.random.default_rng(100 + p)
    for trial in range(20):
        U = _knots(rng, p, int(rng.integers(0, 40)), p)
        n = U.size - p - 1
        # sample points: Greville points, the knots themselves (span ends) and random ones
        t = np.sort(np.concatenate([space.greville(p, U), U, rng.uniform(0, 1, 17)]))
        A = space._collocation(t, U, p)
        ref = evaluate_bs(U, np.eye(n), p, t)
        assert A.shape == (t.size, n)
        assert A.tobytes() == ref.tobytes(), (p, trial)
        # rows are partitions of unity with at most p + 1 non-zero entries
        assert np.abs(A.sum(axis=1) - 1).max() < 1e-13
        assert ((A != 0).sum(axis=1) <= p + 1).all()


def test_collocation_of_another_space_at_greville_points():
    """matrix_from's use: the Greville points of one space in a subspace's basis."""
    rng = np.random.default_rng(7)
    U = _knots(rng, 3, 12, 2)
    V = np.concatenate([np.zeros(6), np.repeat(np.unique(U[4:-4]), 5), np.ones(6)])
    g = space.greville(5, V)
    A = space._collocation(g, U, 3)
    assert A.tobytes() == evaluate_bs(U, np.eye(U.size - 4), 3, g).tobytes()


@pytest.mark.parametrize("threshold", [0, 10 ** 9])
def test_both_collocation_paths_give_the_same_matrix(monkeypatch, threshold):
    """The span scatter (above COLLOCATION_SPAN_MIN entries) and the dense de Boor (below)
    are the same numbers: forced to one path, every size gives the identity spline's."""
    monkeypatch.setattr(space, "COLLOCATION_SPAN_MIN", threshold)
    rng = np.random.default_rng(11)
    for p in (2, 5):
        for inner in (0, 3, 30):
            U = _knots(rng, p, inner, p)
            n = U.size - p - 1
            t = np.sort(np.concatenate([U, rng.uniform(0, 1, 41)]))
            assert space._collocation(t, U, p).tobytes() == \
                evaluate_bs(U, np.eye(n), p, t).tobytes()
