"""Foot points of the edge's 3D curve on the neighbour surface (fitted jets, module jets).

The jets of a fitted side are taken at the foot points uv*(t) of the edge's
3D curve Gamma(t) on the face's surface S (see :mod:`.jet_edge`), found by
Gauss-Newton iteration from the pcurve's uv, vectorised over all samples of
a face: with r = S(uv) - Gamma and J = [S_u S_v],

    (J^T J) delta = -J^T r,    uv <- uv + delta,

the normal equations of min |S(uv) - Gamma|^2 without the r . S'' terms
(|r| is the edge's tolerance, so the iteration contracts by about |r| times
the curvature per step; from the pcurve's start, a few 1e-6 away, one step
leaves ~1e-11).  The parameter velocity of the foot-point curve follows
from Gamma' the same way, uv*' = (J^T J)^-1 J^T Gamma' (dropping r . S''
terms again: any smooth transversal in the tangent plane is admissible, and
D' . n = II(C', D) holds for the jets taken at uv*(t) whatever it is).
"""
import numpy as np

from ..nurbs.lean import dot3_cm, einsum
from ..nurbs.tolerances import PROJECT_RTOL

#: Gauss-Newton steps at most (each one surface evaluation); the first is taken
#: on S, S_u, S_v only, the jets are evaluated after it.
MAX_STEPS = 4


def row_norms(a):
    """|a_i| of the rows of a (m, 3): np.linalg.norm(a, axis=1) without its dispatch (the
    same squares summed in the same order, so the same numbers)."""
    sq = a * a
    return np.sqrt(sq[:, 0] + sq[:, 1] + sq[:, 2])


def _solve_tangent(su, sv, rhs):
    """(J^T J)^-1 J^T rhs for J = [su sv] (each (m, 3)), shape (m, 2); Cramer's rule,
    with the determinant (m,) (0 where J is singular: the solution is 0 there)."""
    g11, g12, g22 = (einsum("md,md->m", su, su), einsum("md,md->m", su, sv),
                     einsum("md,md->m", sv, sv))
    b1, b2 = einsum("md,md->m", su, rhs), einsum("md,md->m", sv, rhs)
    det = g11 * g22 - g12 * g12
    ok = det > 1e-24 * g11 * g22
    inv = 1.0 / det if ok.all() else np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    out = np.empty((det.shape[0], 2))
    out[:, 0] = (g22 * b1 - g12 * b2) * inv
    out[:, 1] = (g11 * b2 - g12 * b1) * inv
    return out, det


def _solve_tangent_cm(su, sv, rhs):
    """:func:`_solve_tangent` in component-major layout: su, sv, rhs (3, m) -> (2, m),
    and the determinant (m,) (the same numbers)."""
    g11, g12, g22 = dot3_cm(su, su), dot3_cm(su, sv), dot3_cm(sv, sv)
    b1, b2 = dot3_cm(su, rhs), dot3_cm(sv, rhs)
    det = g11 * g22 - g12 * g12
    ok = det > 1e-24 * g11 * g22
    inv = 1.0 / det if ok.all() else np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    out = np.empty((2, det.shape[0]))
    out[0] = (g22 * b1 - g12 * b2) * inv
    out[1] = (g11 * b2 - g12 * b1) * inv
    return out, det


def _dot3(a, b):
    """a . b of two 3-vectors (Python floats) in :func:`.nurbs.lean.dot3_cm`'s order."""
    return (a[0] * b[0] + a[2] * b[2]) + a[1] * b[1]


def solve_tangent_floats(su, sv, rhs):
    """:func:`_solve_tangent_cm` of one point in Python floats: su, sv, rhs 3-vectors
    (sequences of floats) -> (J^T J)^-1 J^T rhs as two floats (0, 0 where J is
    singular); the same products, sums and quotients in the same order, so the same
    numbers (a few points: no array operations)."""
    g11, g12, g22 = _dot3(su, su), _dot3(su, sv), _dot3(sv, sv)
    b1, b2 = _dot3(su, rhs), _dot3(sv, rhs)
    det = g11 * g22 - g12 * g12
    inv = 1.0 / det if det > 1e-24 * g11 * g22 else 0.0
    return (g22 * b1 - g12 * b2) * inv, (g11 * b2 - g12 * b1) * inv


def _norms_cm(a):
    """|a_j| of the columns of a (3, m): :func:`row_norms`' sums in its order."""
    sq = a * a
    return np.sqrt(sq[0] + sq[1] + sq[2])


def cm_evaluator(evaluate):
    """The component-major form (uv (m, 2), order) -> (jets, 3, m) of a face's evaluator:
    its ``cm`` method (:class:`.jet_eval._NetEvaluator`), else its (m, jets, 3) result
    transposed (the same numbers)."""
    got = getattr(evaluate, "cm", None)
    if got is not None:
        return got
    return lambda uv, order=2: np.ascontiguousarray(evaluate(uv, order).transpose(1, 2, 0))


def foot_points(evaluate, uv0, target, scale, order=2, extra=None):
    """Foot points of ``target`` on S from ``uv0``, with the surface jets there.

    Parameters
    ----------
    evaluate : callable (uv (m, 2), order) -> (m, 6 or 3, 3)
        The face's evaluator (:func:`.jet_eval._surface_evaluator`).
    uv0 : (m, 2)
        Starting parameters (the pcurve's).
    target : (m, 3)
        The edge's points Gamma(t).
    scale : (m,)
        Length scale per point (the edge's length): converged when the
        tangential step |J delta| is below PROJECT_RTOL times it.
    order : 1 or 2
        The jets evaluated at the iterates (the steps use S, S_u, S_v only, so the
        foot points are the same bit for bit; 1 where the second derivatives are
        not needed).
    extra : (k, 2) or None
        Further face parameters (not iterated) whose jets of ``order`` are evaluated
        in the same surface call as the first iterates' (pointwise, so the same
        numbers as a call of their own; one call fewer per face).

    Returns
    -------
    uv : (m, 2)
    jets : (m, 6, 3), or (m, 3, 3) for ``order`` 1
        S, S_u, S_v, S_uu, S_uv, S_vv at uv.
    moved : (m,)
        Length of the last step taken, |J delta| (model units): 0 where the
        iteration converged, else the size of the remaining correction.
    start : (m,)
        |S(uv0) - target|, the distance of the start from the target.
    extra_jets : (k, 6 or 3, 3)
        Only where ``extra`` is given: the jets at ``extra``.

    (:func:`foot_points_cm` on the transposed arrays.)
    """
    got = foot_points_cm(cm_evaluator(evaluate), uv0, np.ascontiguousarray(target.T), scale,
                         order, extra)
    rows = np.ascontiguousarray(got[1].transpose(2, 0, 1))
    m = uv0.shape[0]
    if extra is None:
        return got[0], rows, got[2], got[3]
    return got[0], rows[:m], got[2], got[3], rows[m:]


def foot_points_cm(evaluate, uv0, target, scale, order=2, extra=None):
    """:func:`foot_points` in component-major layout: ``evaluate`` (uv, order) -> (jets,
    3, m) (:func:`cm_evaluator`), ``target`` (3, m); returns uv (m, 2), jets (jets, 3,
    m), or (jets, 3, m + k) with ``extra`` (k, 2): the extra points' jets after the foot
    points', and moved, start (m,): the same numbers (the same operations per element,
    on contiguous rows)."""
    d1 = evaluate(uv0, 1)
    start = _norms_cm(d1[0] - target)
    step, _ = _solve_tangent_cm(d1[1], d1[2], target - d1[0])
    uv = uv0 + step.T
    m = uv.shape[0]
    if extra is None:
        jets = both = evaluate(uv, order)
    else:
        both = evaluate(np.concatenate([uv, extra]), order)
        jets = both[:, :, :m]                     # a view: the steps below write into both
    todo = None                                   # all points (no gather in the first pass)
    last = np.zeros(m)
    for _ in range(MAX_STEPS - 1):
        d, tg, sc = (jets, target, scale) if todo is None else \
            (jets[:, :, todo], target[:, todo], scale[todo])
        step, _ = _solve_tangent_cm(d[1], d[2], tg - d[0])
        moved = _norms_cm(step[0] * d[1] + step[1] * d[2])
        big = ~(moved <= PROJECT_RTOL * sc)                   # NaN counts as not converged
        todo = np.flatnonzero(big) if todo is None else todo[big]
        if todo.size == 0:
            break
        last[todo] = moved[big]
        uv[todo] += step[:, big].T
        jets[:, :, todo] = evaluate(uv[todo], order)
    if todo is not None and todo.size:
        done = np.ones(m, dtype=bool)
        done[todo] = False
        last[done] = 0.0
    else:
        last[:] = 0.0
    return uv, both, last, start


def foot_velocity_cm(jets, tangent):
    """uv*' = (J^T J)^-1 J^T Gamma' at the foot points (module docstring), in
    component-major layout: jets (jets, 3, m), tangent (3, m) -> (2, m)."""
    return _solve_tangent_cm(jets[1], jets[2], tangent)[0]
