"""single_threaded() limits OpenBLAS inside and restores the count after."""
import numpy as np

from freecad_polarfill import blas


def test_single_threaded_restores_and_limits():
    lib = blas._openblas()
    before = lib.openblas_get_num_threads() if lib else None
    a = np.random.default_rng(0).normal(size=(40, 40))
    with blas.single_threaded():
        if lib:
            assert lib.openblas_get_num_threads() == 1
        x = np.linalg.solve(a, np.ones(40))
    assert np.allclose(a @ x, 1.0)
    if lib:
        assert lib.openblas_get_num_threads() == before
