"""The shared banded assembly of the cyclic normal equations (space.interleaved,
space.banded_normal) as quartic._normal_solver uses it: equal to the dense normal
matrix of the same rows."""
import numpy as np
import pytest

from freecad_polarfill.methods.polar import quartic, space


def _dense(rows, cols, m):
    """Dense matrix (k, m) of the cyclic collocation ``M[k, cols[k, j]] += rows[k, j]``."""
    M = np.zeros((len(rows), m))
    np.add.at(M, (np.arange(len(rows))[:, None], cols), rows)
    return M


def test_interleaved_order_and_its_inverse():
    order, pos = space.interleaved(7)
    assert order.tolist() == [0, 6, 1, 5, 2, 4, 3]
    assert np.array_equal(pos[order], np.arange(7))


@pytest.mark.parametrize("nb, with_extra", [(7, False), (11, True), (30, True)])
def test_normal_solver_is_the_dense_normal_solve(nb, with_extra):
    rng = np.random.default_rng(nb)
    brk = np.sort(rng.random(nb))
    brk[0] = 0.0
    knots = space.periodic_knots(brk, np.ones(nb, int), 6)
    m = space.n_ctrl(knots, 6)
    B, cols = space.design_rows(knots, 6, space.sample_params(knots, 6, quartic.POINTS))
    Mv = B * rng.standard_normal(B.shape)
    extra = (2.0 * B[:3], cols[:3], None) if with_extra else None
    F, fc = space.fairing_rows(knots, 6, 1)
    F = np.sqrt(quartic.FAIR * np.einsum("kj,kj->", Mv, Mv) / m) * F
    A = np.vstack([_dense(Mv, cols, m), _dense(F, fc, m)]
                  + ([_dense(extra[0], extra[1], m)] if with_extra else []))
    G = A.T @ A
    G[np.diag_indices(m)] += quartic.REGULAR * np.diag(G).max()
    y = rng.standard_normal((m, 3))
    got = quartic._normal_solver(Mv, cols, m, knots, extra)(y)
    want = np.linalg.solve(G, y)
    assert np.abs(got - want).max() <= 1e-9 * np.abs(want).max()
