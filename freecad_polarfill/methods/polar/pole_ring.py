"""The first ring of a polar cap made coplanar with its pole in floating point.

A cap's pole row ``R_0 = O`` and first ring ``R_1 = O + D_v / q`` are stored
in model coordinates, so ``R_1`` is rounded to the float grid of ``|O|``:
``(R_1 - O) . N`` is ``~eps |O|`` instead of 0 (box corner, ``|O| = 15``:
3.4e-15).  On a ring of radius v this normal wobble of the first ring,
varying from pole to pole, enters the normal curvature as
``~ delta / (v |S_u / v|^2)`` times the squared u-frequency of the poles: the
pole spread grows like 1/v below v ~ 3e-4 (box corner 2.7e-6 at 3e-4, 8.3e-6 at
1e-4, 8.3e-5 at 1e-5) although Conditions 1 and 2 hold to rounding.  The data
(D_v in the tangent plane to rounding) cannot cure it; the stored poles can:
every ``R_1`` is projected onto the plane and then moved by at most
``REACH`` units in the last place per coordinate to the float point nearest
the plane (the differences ``R_1 - O`` are exact, so the residual is then a
small fraction of an ulp).  A normal component under ``TILT_MAX`` (a pole
normal within 1e-9 rad of an axis, the sphere holes: 3e-11 on the triangle)
cannot be honoured by a float ring to better than half an ulp of the axis
coordinate (the other coordinates' ulps times that component are far below
it): it is set to 0 first (:func:`representable_normal`), so that the ring can
be snapped exactly.  The moves are at most ``TILT_MAX`` x the ring radius,
far below every fit tolerance (Condition 2 residual ~1e-13).
"""
import numpy as np

#: Largest move of a coordinate of the first ring off its projection, in units in the last place.
REACH = 2
#: Normal components (of a unit normal) under this are dropped (:func:`representable_normal`).
TILT_MAX = 1e-9


def _offsets(reach):
    """All integer triples in [-reach, reach]^3, shape ((2 reach + 1)^3, 3), the zero first."""
    r = np.arange(-reach, reach + 1)
    g = np.stack(np.meshgrid(r, r, r, indexing="ij"), axis=-1).reshape(-1, 3)
    return g[np.argsort(np.abs(g).sum(axis=1), kind="stable")]


def ring_normal(rows):
    """Unit normal (3,) of the least-squares plane through the pole and the first ring."""
    d = rows[:, 1, :3] - rows[0, 0, :3]
    return np.linalg.svd(d, full_matrices=False)[2][-1]


def representable_normal(N):
    """Unit normal N (3,) with its components under ``TILT_MAX`` (not the largest) set to 0."""
    N = np.array(N, float) / np.linalg.norm(N)
    small = np.abs(N) < TILT_MAX
    small[np.argmax(np.abs(N))] = False                # the axis the plane faces stays
    N[small] = 0.0
    return N / np.linalg.norm(N)


def planar_first_ring(rows, normal=None, reach=REACH):
    """Radial rows whose first ring lies on the pole's tangent plane to a fraction of an ulp.

    Parameters
    ----------
    rows : ndarray (m, q + 1, 4)
        Non-rational (weights 1) radial Bezier rows of a polar cap, pole row
        ``rows[:, 0]`` one point.
    normal : ndarray (3,), optional
        The pole's unit normal (default :func:`ring_normal`), cleaned by
        :func:`representable_normal`.
    reach : int
        Largest move per coordinate, in ulps.

    Returns
    -------
    rows (m, q + 1, 4), a new array (only ``rows[:, 1, :3]`` changed), and the
    largest ``|(R_1 - O) . N|`` before and after (model units, N the cleaned normal).
    """
    out = np.array(rows, float)
    O = out[0, 0, :3]
    N = ring_normal(out) if normal is None else np.asarray(normal, float) / np.linalg.norm(normal)
    d = out[:, 1, :3] - O
    N = representable_normal(N)
    before = float(np.abs(d @ N).max())
    R1 = O + (d - np.outer(d @ N, N))                             # projected, then rounded
    ulp = np.spacing(np.abs(R1))                                  # (m, 3)
    steps = _offsets(reach)                                       # (K, 3), in ulps
    # candidate k of point i: R1[i] + steps[k] * ulp[i] (on the grid); its height over
    # the plane, linear in the steps (a first estimate, exact heights for the choice)
    est = ((R1 - O) @ N)[:, None] + (ulp * N) @ steps.T           # (m, K)
    best = np.argmin(np.abs(est), axis=1)                          # ties keep the smallest move
    out[:, 1, :3] = R1 + steps[best] * ulp
    return out, before, float(np.abs((out[:, 1, :3] - O) @ N).max())
