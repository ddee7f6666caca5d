"""A star-shaped D_v: the cubic cross-derivative at the pole turns one way only.

Near the pole a polar cap is ``S(u, v) = O + v D_v(u) + O(v^2)``, so
``S_u x S_v = v D_v'(u) x D_v(u) + O(v^2)``: the cap folds next to the pole
wherever ``D_v`` turns backwards (its angle in the pole's tangent plane is not
monotone in u).  D_v is the least-squares cubic of eq. (10), the directions of
``B_o - O``; where the boundary slows down to a corner (the smoothstep of
DESIGN.md "Corners of a polar cap") those directions stall and the cubic
overshoots them: on the cylinder / revolution / cone hole it runs back by
2 deg over 2 % of u around a creased corner and the cap folds there
(180 deg next to the pole).

The cure works on the control polygon.  A B-spline curve is variation
diminishing: no line crosses it more often than its control polygon.  If the
polygon's angles about the origin increase monotonically through one turn,
every line through the origin crosses the polygon twice, so it crosses the
(closed, once-winding) curve twice too: every ray from the origin meets the
curve once, i.e. the curve's angle is monotone and ``D_v x D_v'`` keeps its
sign.  So where the fitted polygon's angles go back, they are replaced by the
least-squares non-decreasing sequence (pool adjacent violators) with a
minimal step ``gap`` x the mean step; the radii are kept.  Polygons that turn
one way already are returned unchanged (bit for bit).
"""
import numpy as np

#: Smallest angle step between consecutive poles of a corrected polygon, as a
#: fraction of the mean step ``2 pi / m``.
STAR_GAP = 0.05


def _nondecreasing(y):
    """Least-squares non-decreasing fit of y (n,) (pool adjacent violators), (n,)."""
    vals, wts = [], []
    for x in np.asarray(y, float):
        vals.append(x)
        wts.append(1)
        while len(vals) > 1 and vals[-2] > vals[-1]:
            w = wts[-2] + wts[-1]
            vals[-2:] = [(vals[-2] * wts[-2] + vals[-1] * wts[-1]) / w]
            wts[-2:] = [w]
    return np.repeat(vals, wts)


def star_poles(ab, gap=STAR_GAP):
    """Poles (alpha, beta) of a periodic curve made angle-monotone about the origin.

    Parameters
    ----------
    ab : ndarray (m, 2)
        Poles of the cubic D_v in the pole's frame (X, Y).
    gap : float
        Smallest step between consecutive corrected angles, x ``2 pi / m``.

    Returns
    -------
    ab (m, 2) (the input object itself when no angle step goes backwards),
    and the number of backward steps found.
    """
    ab = np.asarray(ab, float)
    m = ab.shape[0]
    th = np.arctan2(ab[:, 1], ab[:, 0])
    z = np.exp(1j * (np.concatenate((th[1:], th[:1])) - th))      # next angle (np.roll) ...
    step = np.arctan2(z.imag, z.real)                   # ... minus this one, wrapped (np.angle)
    s = np.sign(step.sum()) or 1.0
    back = int(np.count_nonzero(s * step <= 0))
    if back == 0 or m < 3:
        return ab, back
    start = (int(np.argmax(s * step)) + 1) % m                      # after the largest step
    idx = (np.arange(m) + start) % m
    psi = np.concatenate([[0.0], np.cumsum(s * step[idx][:-1])])    # unwrapped, increasing
    d = gap * 2 * np.pi / m
    ang = th[idx[0]] + s * (_nondecreasing(psi - d * np.arange(m)) + d * np.arange(m))
    r = np.hypot(ab[idx, 0], ab[idx, 1])
    out = np.empty_like(ab)
    out[idx] = np.column_stack([r * np.cos(ang), r * np.sin(ang)])
    return out, back
