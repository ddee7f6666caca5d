"""Symmetric positive definite banded solves (the normal equations of spline fits).

One routine, LAPACK ``dpbsv`` (banded Cholesky factorisation and solve in one
call), the routine ``scipy.linalg.solveh_banded`` calls, called directly: its
wrapper's argument checks, copies and routine look-up cost more than the solve
of a fit with a few hundred unknowns.  Used by the polar cap's periodic fits
(methods.polar.space) and the boundary-jet fits (freecad.jet_fit).
"""
import numpy as np
from scipy.linalg.lapack import dpbsv


def solve_spd_banded(ab, b):
    """Solve A x = b, A symmetric positive definite in LAPACK's upper band storage.

    Parameters
    ----------
    ab : ndarray (u + 1, m), float64, the upper band (``ab[u + i - j, j] = A[i, j]``,
        i <= j); overwritten
    b : ndarray (m,) or (m, d), float64; overwritten

    Returns
    -------
    x (like b), factor (u + 1, m) : the solution and the upper Cholesky factor
    (for ``scipy.linalg.cho_solve_banded((factor, False), ...)``)

    Raises
    ------
    numpy.linalg.LinAlgError where the matrix is not positive definite.
    """
    c, x, info = dpbsv(ab, b, lower=0, overwrite_ab=1, overwrite_b=1)
    if info > 0:
        raise np.linalg.LinAlgError(f"{info}-th leading minor not positive definite")
    if info < 0:  # pragma: no cover - arguments are valid by construction
        raise ValueError(f"illegal value in argument {-info} of dpbsv")
    return x, c
