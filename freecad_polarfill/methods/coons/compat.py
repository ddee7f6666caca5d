"""Boundary (Yang 2006 §7.1) and twist (§7.2) compatibility in 4D.

Boundary compatibility.  Along a half ``H`` (corner at t = 0, midpoint at
t = 1) with field ``F = (A, 0)`` the patch's cross derivative must equal the
neighbouring edges' homogeneous derivatives at both ends.  Yang scales ``D``
by a linear ``f(t)`` (magnitudes); in 4D the end vectors also differ from
``F`` by multiples of ``H'`` and ``H`` (tangential part and weight), so

    D~(t) = mu(t) F(t) + lambda(t) H'(t) + nu(t) H(t)  [+ R_0 (1 - t) + R_1 t],

``mu, lambda, nu`` linear and fitted exactly at the ends.  The first three
terms keep the neighbour's tangent plane for every t (``mu > 0`` required);
At a flat corner (180 degrees, from splitting a 1- or 2-sided hole) ``mu_0 = 0``:
the patch corner is a singular point, the tangent planes are kept for t > 0.
``R_0, R_1`` are the residuals of the fits, non-zero only where the two
neighbours' tangent planes disagree at a corner (reported, unavoidable).

Twist compatibility.  At each patch corner the two cross derivatives' end
derivatives are averaged (step 1; weighted, see :func:`average_twist`); each cross derivative ``X`` of degree p on
``U`` gets ``V_1 = V_0 + (u_{p+1} - u_0) / p T`` (and mirrored at t = 1), so
``X'(0) = T`` (eq. 13).  The 3D angle between the tangent planes built with
the new and the exact field is measured along the changed spans; while it
exceeds the budget a knot is inserted at ``u_0 + Delta`` with
``Delta = Delta_old * min(1/2, 0.9 budget / angle)`` (the linear model behind
Yang's ``Delta u_s``, Box I, whose printed form is garbled), then ``V_1`` is
set again.  The angles of all fields of a fill are evaluated together, one
vectorized pass per round (:func:`impose_batch`), on samples taken with one
compiled de Boor call per group of trials sharing their knots
(:func:`_round_samples`; the numbers of one scipy call per trial, bit for bit).

At a flat (singular) patch corner the twist alone sets the planes next to the
corner, so the angle does not shrink with the span there
(:func:`twist.limit_terms`); where the two neighbours' data are incompatible
(:func:`fill.singular_twists`) the end is *confined*: its twist is imposed on
a fixed short stretch and the angle reached is reported, not looped on.

Weight restriction (step 2, eq. 14-16).  Before a twist is imposed, the
weight of the patch pole diagonal to its corner (``P_11`` at the lower left)
is computed from the corner data and the patch's first knot spans
(:func:`corner_weights`); where it is not positive (eq. 15) the twist's fourth
coordinate is set so that it is the mean of its two neighbours' weights
(eq. 16, :func:`restrict_twist`).
"""
import numpy as np

from ...errors import FillError
from ...nurbs.tolerances import PLANE_DEGENERATE_SINE
from .bcross import FLAT_RTOL, cross_fields, end_data  # noqa: F401 (FLAT_RTOL)
from .spline4 import Spline, evaluate_bs, evaluate_raw, insert, insert_end, spline
from .splines import hodograph
from .twist import spread_end, whole_field_points

#: Knot insertions allowed per curve end before giving up.
MAX_TWIST_KNOTS = 40
#: Safety factor of the linear model that places a twist knot (:meth:`_End.step`): the
#: first span becomes ``delta * min(1/2, KNOT_SAFETY * budget / angle)``.  Smaller
#: factors need fewer rounds and knots (bench holes: 106 rounds summed over epsilon 1,
#: 0.1, 0.01 at 0.9, 99 at 0.7, 88 at 0.4), but the knots closer to the corners leave
#: deviations between the TWIST_SAMPLES check points above the budget: 1.03 x budget
#: at 4x denser samples (0.7, sphere5 at 0.1; 0.8, sphere6 at 0.01;
#: test_coons_samples), boundary G1 / epsilon 1.016 at 0.4.  Kept at 0.9.
#: Measured and rejected: an end's first knot by a power model,
#: ``f = (0.9 budget / angle) ** (1 / a)`` (the first knot's angle falls like span ** 0.55-0.87,
#: later halvings like span ** 1.1-1.2), with the check samples split at the changed pole's
#: first knot where it is under half its support (else the dense check misses the peak).
#: Trials / knots summed over the bench holes at epsilon 0.1: 820 / 227 (a = 1), 808 / 217
#: (0.9), 772 / 182 (0.8), 741 / 151 (0.7); ellipsoid 72 / 32, 70 / 30, 62 / 22, 62 / 22.
#: Callgrind instructions per Coons fill on the ellipsoid at 0.1: +1.7 % (0.9, split
#: checks), -0.3 % (0.9, uniform checks), -2.8 % (0.8, split).  At 0.9 bench G1 up
#: (ellipsoid 0.023 -> 0.042, conic 0.006 -> 0.042 deg), bumpy 5344 -> 5370 control points;
#: at 0.8 the kinked square's inner G1 0.004 -> 0.042 deg and the leaning circle's fold
#: 28.8 -> 33.7 deg (test_coons_singular, test_coons_lean_fold), at 0.75 / 0.7 49 / 55 deg;
#: with uniform checks 0.7 leaves 1.14 budgets between check points (test_coons_samples).
KNOT_SAFETY = 0.9
#: Also guess end 1 in the round of an end-0 retry after a knot set by the linear model
#: (:func:`_rounds_both`; such a retry passes about half of the time).  False: end 1 is
#: guessed only beside an end-0 trial with no knot yet or after a halving step.
GUESS_AFTER_LINEAR = False
#: Squared twist size under which a twist counts as zero (weights of the average).
TINY = 1e-300
#: Samples per changed interval for the angular deviation (the trial abscissae of
#: :meth:`_End.trial_poles`; scipy's de Boor costs per point, so they set the cost of a
#: §7.2 round).  25 gave the knots of 49 on the bench and engine-test holes at epsilon
#: 1, 0.1, 0.01 but for two (407 against 408 summed at 0.1, 708 against 709 at 0.01),
#: G1 / epsilon 0.897 against 0.893 at most; 17 moved more (413 at 0.1).
TWIST_SAMPLES = 25
_GRID = np.linspace(0.0, 1.0, TWIST_SAMPLES)
_GRID1 = _GRID[1:]                  # the trial abscissae's fractions (t = 0 excluded)
#: Eq. 15 with a margin: a twist's weight coordinate is changed (eq. 16) where the
#: weight of the pole diagonal to a patch corner falls below this share of the mean of
#: its two neighbours' weights.
TWIST_WEIGHT_SHARE = 1e-2


def boundary_cross(half, start, end, name="corner", tolerance=None):
    """Cross derivative along a half, boundary compatible at both ends (§7.1).

    Parameters
    ----------
    half : Half
    start, end : ndarray (4,)
        Homogeneous vectors required at t = 0 (corner) and t = 1 (midpoint).
    name : str
        For messages.
    tolerance : float, optional
        Degrees the tangential term's collocation in the lean space may tilt
        the tangent planes (:mod:`.bcross`); None: the exact space.

    Returns
    -------
    Curve
        4D cross derivative ``D~``.
    float
        Relative residual at the corner (0 when the tangent planes agree).
    """
    return cross_fields([half], [start], [end], [name], tolerance)[0]


def average_twist(x, y):
    """Averaged homogeneous twist of two end derivatives (§7.2 step 1), shape (4,).

    Weighted by ``1 / |x|^2`` and ``1 / |y|^2``: Yang's plain mean when the
    two have equal size.  A field whose own end derivative is large varies fast
    there anyway, so pinning it to another twist over a short span changes it
    little; the smooth field is kept nearly as it is.  (With the plain mean a
    fitted jet whose cross derivative turns fast at a corner, |x| ~ 60 |y| on a
    random B-spline sheet, forced that fast turn onto the other field and
    folded the patch next to the corner.)
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    wx, wy = 1.0 / max(float(x @ x), TINY), 1.0 / max(float(y @ y), TINY)
    return (wx * x + wy * y) / (wx + wy)


def corner_steps(curves, min_degree=3):
    """Signed pole steps ``h / P`` of a patch direction at its two ends (eq. 13, 14).

    The patch's space in one direction is the merged space of its four curves
    there (:func:`space.compatible`, degree ``P = max(min_degree, p_i)``), whose
    first and last knot spans are the smallest ``h_0`` and ``h_1`` of the
    curves.  Pole 1 is ``P_0 + h_0 / P S'(0)`` and pole n - 2 is
    ``P_n-1 - h_1 / P S'(1)``.  Knots inserted later (§7.2) only shrink the spans.

    Parameters
    ----------
    curves : sequence of Curve
        On [0, 1].

    Returns
    -------
    ndarray (2,)
        ``(h_0 / P, -h_1 / P)``.
    """
    P = max([min_degree] + [c.degree for c in curves])
    lo, hi = 1.0, 0.0
    for c in curves:
        inner = c.knots[c.degree + 1:c.knots.size - c.degree - 1]
        if inner.size:
            lo, hi = min(lo, float(inner[0])), max(hi, float(inner[-1]))
    return np.array([lo / P, -(1.0 - hi) / P])


def corner_weights(point, du, dv, c, su, sv):
    """Weights of the four poles at a patch corner (eq. 14), from its homogeneous data.

    The tensor-product poles next to a corner are ``P_00 = S``,
    ``P_10 = S + su S_u``, ``P_01 = S + sv S_v`` and
    ``P_11 = S + su S_u + sv S_v + su sv S_uv`` (``su, sv`` the signed steps
    of :func:`corner_steps`); their fourth coordinates are the weights.

    Parameters
    ----------
    point, du, dv : ndarray (4,)
        ``S^w``, ``S_u^w``, ``S_v^w`` at the corner.
    c : float
        Fourth coordinate of the twist ``S_uv^w``.
    su, sv : float

    Returns
    -------
    w00, w10, w01, w11 : float
    """
    w00, w10, w01 = point[3], point[3] + su * du[3], point[3] + sv * dv[3]
    return w00, w10, w01, w10 + w01 - w00 + su * sv * c


def restrict_twist(point, du, dv, twist, su, sv):
    """Yang's weight restriction of a twist (§7.2, eq. 14-16), shape (4,).

    Eq. 14 at the lower left corner, with ``p, q`` the degrees, ``u_p+1, v_q+1``
    the first knots, ``omega_0`` the weight coordinate of ``S_v^w`` and
    ``c_s`` that of the twist, reads
    ``w_11 = w_10 + v_q+1 / q (omega_0 + c_s u_p+1 / p) > 0``; solved for
    ``c_s`` it is eq. 15, ``c_s > -(w_10 p q + omega_0 p v_q+1) / (u_p+1 v_q+1)``.
    :func:`corner_weights` writes it for any corner with signed steps
    ``su = +-h_u / p``, ``sv = +-h_v / q``: ``w_11 = w_10 + w_01 - w_00 + su sv c``.
    Where eq. 15 fails (here: ``w_11`` below ``TWIST_WEIGHT_SHARE`` of the mean
    of ``w_10, w_01``, a margin over the paper's ``> 0``), eq. 16 sets
    ``w_11 = (w_01 + w_10) / 2``, i.e.
    ``c = (w_00 - (w_01 + w_10) / 2) / (su sv)`` (at the lower left corner
    Yang's ``c_s = (p q (w_01 - w_10) - 2 p omega_0 v_q+1) / (2 u_p+1 v_q+1)``).
    Only the fourth coordinate changes (step 2 of §7.2; the printed
    ``T_s c_s / |T_s|`` is garbled: it would flip the twist with c_s's sign);
    the angle check of :func:`impose_twists` then covers the 3D change.

    ``w_11`` is bilinear in ``(su, sv)``, so with ``w_00, w_10, w_01, w_11 > 0`` at
    the steps of the curves before §7.2 it stays positive for every smaller
    step: knots inserted afterwards keep eq. 15.  Where ``w_10`` or ``w_01`` is not
    positive (the boundary breaks condition 2) nothing is changed.

    Parameters
    ----------
    point, du, dv : ndarray (4,)
        ``S^w``, ``S_u^w``, ``S_v^w`` at the corner.
    twist : ndarray (4,)
    su, sv : float
        Signed steps (:func:`corner_steps`).

    Returns
    -------
    ndarray (4,)
        The twist (the input itself when eq. 15 holds).
    bool
        Whether it was changed.
    """
    w00, w10, w01, w11 = corner_weights(point, du, dv, twist[3], su, sv)
    if w11 > TWIST_WEIGHT_SHARE * 0.5 * (w10 + w01) or min(w00, w10, w01) <= 0.0:
        return twist, False
    out = np.array(twist, dtype=float)
    out[3] = (w00 - 0.5 * (w01 + w10)) / (su * sv)
    return out, True


def restrict_twists(twists, C0, C1, E0, E1, steps_u, steps_v):
    """:func:`restrict_twist` at the four corners of a patch.

    Parameters
    ----------
    twists : dict
        ``{(i, j): T_ij}`` as for :func:`patch.coons_patch`.
    C0, C1, E0, E1 : Curve
        The patch's edges ``S(u, 0)``, ``S(u, 1)``, ``S(0, v)``, ``S(1, v)``.
    steps_u, steps_v : ndarray (2,)
        :func:`corner_steps` of the two directions.

    Returns
    -------
    dict
        The twists, restricted where eq. 15 fails.
    list of (i, j)
        Corners changed.
    """
    out, changed = {}, []
    for (i, j), T in twists.items():
        du, dv = end_data(spline((C0, C1)[j]))[i], end_data(spline((E0, E1)[i]))[j]
        out[i, j], hit = restrict_twist(du[0], du[1], dv[1], T, steps_u[i], steps_v[j])
        if hit:
            changed.append((i, j))
    return out, changed


class _Planes:
    """The 3D tangent planes ``span(C', X)`` along one edge: samples for :func:`angles`."""

    def __init__(self, edge, basis=None):
        self._curves = (spline(edge), hodograph(edge))
        self.basis = None if basis is None else spline(basis).spline()
        self.raw = [(c.degree, np.ascontiguousarray(c.knots), c.points)   # C-contiguous poles
                    for c in self._curves]                  # for :func:`_round_samples`
        self.keys = [(k, t.tobytes()) for k, t, _ in self.raw]
        self.known = {}     # abscissae bytes -> (C, C') there (:func:`_round_samples`)

    @property
    def edge(self):
        """scipy's ``BSpline`` of the edge (built on first use: the rounds use ``raw``)."""
        return self._curves[0].spline()

    @property
    def tangent(self):
        """scipy's ``BSpline`` of the edge's hodograph (built on first use)."""
        return self._curves[1].spline()

    def samples(self, p, U, PR, t):
        """``(C, C', [new field, exact field])`` at t, shapes (m, 4), (m, 4), (m, 8)."""
        (ke, Ue, ce), (kt, Ut, ct) = self.raw
        return (evaluate_bs(Ue, ce, ke, t), evaluate_bs(Ut, ct, kt, t), evaluate_bs(U, PR, p, t))

    def deviation(self, p, U, PR, t):
        """Largest angle (degrees) between the planes of a field and of the exact one.

        ``PR`` (n, 8): the new field's poles and, beside them, the exact field
        refined onto the same knots ``U`` (one scipy evaluation for both);
        see :func:`angles`.
        """
        return float(angles(*self.samples(p, U, PR, t)).max())


def angles(e0, e1, f):
    """Angles (degrees) between the planes ``span(C', B)`` and ``span(C', A)``, shape (m,).

    With ``T = C'``, ``A`` (exact, ``f[:, 4:]``) and ``B`` (new, ``f[:, :4]``)
    in 3D (:func:`to3` up to the common positive factor 1 / w, which leaves
    the angle alone), the normals ``T x A`` and ``T x B`` satisfy
    ``(T x A) x (T x B) = det(T, A, B) T`` and
    ``(T x A) . (T x B) = |T|^2 A.B - (T.A)(T.B)`` (Lagrange), so the angle
    is ``atan2(|T| |det|, |T|^2 A.B - (T.A)(T.B))`` without normalising.

    Where the exact plane is degenerate (``|T x A| <= PLANE_DEGENERATE_SINE |T| |A|``:
    the field tangent to the edge, at a flat corner itself) there is no plane
    to keep and the angle is 0: the atan2 of two round-offs there once read
    90 degrees and drove the insertion down to spans of 2e-7 (a micro-fold along
    the inner edge next to it).

    Parameters
    ----------
    e0, e1 : ndarray (m, 4)
        Edge points and derivatives (4D).
    f : ndarray (m, 8)
        New and exact fields (4D each).
    """
    G = np.empty((16, e0.shape[0]))
    G[:4], G[4:8], G[8:] = e0.T, e1.T, f.T
    return plane_angles(G)


def _dots(a, V):
    """Dot products (k, m) of ``a`` (3, m) with each vector of ``V`` (k, 3, m), summed as
    :func:`...nurbs.lean.dot3_cm` sums (``(a_0 v_0 + a_2 v_2) + a_1 v_1``), one product of
    all k vectors at once (no gathered copies of the rows)."""
    p = a * V
    return (p[:, 0] + p[:, 2]) + p[:, 1]


def plane_angles(G):
    """:func:`angles` of samples stored component by component, shape (m,).

    ``G`` (16, m): rows ``e0`` (4), ``e1`` (4), new field (4), exact field
    (4), i.e. ``[e0, e1, f].T``.  Every row operation runs over all m samples
    at once (no broadcasting of short rows); the numbers are those of the
    row-wise formulas: ``x = e0[:3] / w``, ``v[:3] - v_w x``, the triple
    product term by term, and each dot product as ``(a0 b0 + a2 b2) + a1 b1``,
    the order in which numpy's ``einsum("mk,mk->m")`` sums three products
    (:func:`...nurbs.lean.dot3_cm`).
    """
    m = G.shape[1]
    x = G[:3] / G[3]
    Y = G[4:].reshape(3, 4, m)
    Y = Y[:, :3] - Y[:, 3:] * x                    # (3 vectors T, B, A; 3 components; m)
    T, B, A = Y
    det = ((T[1] * A[2] - T[2] * A[1]) * B[0] + (T[2] * A[0] - T[0] * A[2]) * B[1]
           + (T[0] * A[1] - T[1] * A[0]) * B[2])
    tt, tb, ta = _dots(T, Y)                       # T.T, T.B, T.A, each (m,)
    ab, aa = _dots(A, Y[1:])                       # A.B, A.A
    out = np.degrees(np.arctan2(np.sqrt(tt) * np.abs(det), tt * ab - ta * tb))
    out[tt * aa - ta * ta <= PLANE_DEGENERATE_SINE ** 2 * tt * aa] = 0.0
    return out


class _End:
    """One end of one cross derivative under §7.2 (state of :func:`impose_batch`)."""

    def __init__(self, planes, p, U, PR, T, end, stretch=None):
        self.planes, self.p, self.U, self.PR, self.T, self.end = planes, p, U, PR, T, end
        self.inserted, self.angle, self.refined, self.stretch = [], None, 0, stretch
        self.halved = True      # no knot yet, or the last one halved the span (:meth:`step`)
        if stretch is not None:
            self._confine(stretch)

    def _confine(self, s):
        """Knots at ``s`` and ``s / 2`` from end 0 where the first spans are longer.

        Then pole 1 acts on ``[0, s]`` only (``U[p + 2] <= s``): at a corner whose
        data are incompatible (:func:`twist.balance_singular`) the twist is
        imposed there and the field is exact beyond (best effort, reported).
        """
        p = self.p
        for u, i in ((s, p + 2), (0.5 * s, p + 1)):
            if self.U[i] > u:
                self.U, self.PR = insert(p, self.U, self.PR, u)
                self.inserted.append(u)

    def trial(self):
        """Poles with the pole next to the end set for ``X'(end) = T`` (eq. 13), and samples."""
        return self.planes.samples(self.p, self.U, *self.trial_poles())

    def trial_poles(self):
        """The trial poles ``Q`` (n, 8) and the check abscissae ``t`` (m,) of :meth:`trial`."""
        p, U = self.p, self.U
        if self.end == 0:
            a = U[0]
            t = a + (U[p + 2] - a) * _GRID1
        else:
            a = U[-1]
            t = a - (a - U[-p - 3]) * _GRID1
        return self.poles(), t

    def poles(self):
        """The trial poles of :meth:`trial_poles` (kept as ``Q``; sets ``delta``)."""
        p, U, Q = self.p, self.U, self.PR.copy()
        if self.end == 0:
            self.delta = d = U[p + 1] - U[0]
            Q[1, :4] = Q[0, :4] + d / p * self.T
        else:
            self.delta = d = U[-1] - U[-p - 2]
            Q[-2, :4] = Q[-1, :4] - d / p * self.T
        self.Q = Q
        return Q

    def step(self, angle, budget):
        """True when done (within budget, or confined: :meth:`_confine`); else one knot
        is inserted (linear model)."""
        self.angle = angle
        if angle <= budget or self.stretch is not None:
            self.PR = self.Q
            return True
        if len(self.inserted) == MAX_TWIST_KNOTS:
            raise FillError(f"twist compatibility: {MAX_TWIST_KNOTS} knots did not bring the"
                            f" angular deviation under {budget:.3g} deg; raise"
                            " angular_tolerance")
        f = KNOT_SAFETY * budget / angle
        self.halved = f >= 0.5
        d = self.delta * min(0.5, f)
        self.U, self.PR = insert_end(self.p, self.U, self.PR,
                                     self.U[0] + d if self.end == 0 else self.U[-1] - d, self.end)
        self.inserted.append(d)
        return False


def _rounds(ends, budget):
    """Run all ends to completion; each round's angles in one vectorized evaluation."""
    pending = list(ends)
    while pending:
        ang = angles(*_round_samples(pending))
        worst = ang.reshape(len(pending), -1).max(axis=1)
        pending = [e for e, a in zip(pending, worst) if not e.step(float(a), budget)]


def _groups(keys):
    """Indices grouped by equal key, in first-seen order (list of lists)."""
    out = {}
    for i, key in enumerate(keys):
        if key in out:
            out[key].append(i)
        else:
            out[key] = [i]
    return list(out.values())


def _trials(ends):
    """:meth:`_End.trial_poles` of several ends, list of ``(Q, t)``; the abscissae of all
    in one array operation.

    Row i of ``a + s g`` (``g`` the grid's fractions, ``a`` the end's knot, ``s`` the
    signed length of its changed interval) is end i's ``t``, bit for bit: at t = 1
    ``a + (b - a) g`` is ``a - (a - b) g`` (``b - a = -(a - b)`` and
    ``x + (-y) = x - y`` exactly).
    """
    if not ends:
        return []
    a, s = [], []
    for e in ends:
        U = e.U
        if e.end == 0:
            x = U[0]
            s.append(U[e.p + 2] - x)
        else:
            x = U[-1]
            s.append(U[-e.p - 3] - x)
        a.append(x)
    T = np.array(a)[:, None] + np.array(s)[:, None] * _GRID1
    return [(e.poles(), t) for e, t in zip(ends, T)]


def _round_samples(pending, trials=None):
    """:meth:`_End.trial` of every pending end, stacked: ``(e0, e1, f)``, shapes
    (N m, 4), (N m, 4), (N m, 8); ``trials``: their :meth:`_End.trial_poles` if
    already taken.

    The same numbers as one :meth:`_End.trial` per end, in fewer and leaner
    compiled calls (:func:`spline4.evaluate_raw`, writing into the result):
    trial fields with the same knots (and end) side by side at their common
    abscissae, edges and their hodographs with the same knots and abscissae
    likewise (de Boor at a point uses only that point and the knots, and
    combines each column with the same basis values: the numbers of separate
    calls).  An edge's samples at abscissae it was sampled at in an earlier round
    (the end-1 guess of a field whose end 0 inserted a knot near t = 0 has the
    same last knots, so the same abscissae, as the round before) are taken from
    ``_Planes.known``: the same numbers, not computed again; two ends on one edge
    (the two fields of an inner curve) at the same abscissae in one round share
    one evaluation.  Equal edge knots make equal hodograph knots (``U[1:-1]``,
    degree - 1), so the edges and their hodographs are grouped alike.
    """
    trials = _trials(pending) if trials is None else trials
    n, m = len(pending), _GRID1.size
    ts = [t for _, t in trials]
    fields, edges, store = {}, {}, {}          # groups of fields; of edges; (planes, t) -> i
    e01 = np.empty((2, n, m, 4))
    copies = []                                # (i, j): end i takes end j's edge samples
    for i, e in enumerate(pending):
        key = (e.p, e.end, e.U.tobytes())
        g = fields.get(key)
        if g is None:
            fields[key] = [i]
        else:
            g.append(i)
        pl, tb = e.planes, ts[i].tobytes()
        got = pl.known.get(tb)                 # sampled there before
        if got is not None:
            e01[:, i] = got
            continue
        j = store.get((id(pl), tb))
        if j is not None:                      # the same edge at the same abscissae
            copies.append((i, j))
            continue
        store[id(pl), tb] = i
        key = pl.keys[0] + (tb,)               # equal edge knots <=> equal hodograph knots
        g = edges.get(key)
        if g is None:
            edges[key] = [i]
        else:
            g.append(i)
    f = np.empty((n, m, 8))
    _fill(f, list(fields.values()), [(e.p, e.U, q) for e, (q, _) in zip(pending, trials)], ts)
    groups = list(edges.values())
    for j in (0, 1):
        _fill(e01[j], groups, [e.planes.raw[j] for e in pending], ts)
    for i, j in copies:
        e01[:, i] = e01[:, j]
    for (pid, tb), i in store.items():
        pending[i].planes.known[tb] = e01[:, i]          # read only from here on
    return e01[0].reshape(n * m, 4), e01[1].reshape(n * m, 4), f.reshape(n * m, 8)


def _fill(out, groups, raw, ts):
    """``out[i] = spline_i(ts[i])`` (m, d) per i, one call per group of equal knots and abscissae.

    ``raw[i]``: ``(degree, knots, coefficients (n, d))`` of spline i (None where i is in
    no group), C-contiguous coefficients; ``out`` (N, m, d).
    """
    for g in groups:
        k, U, c = raw[g[0]]
        if not U.flags.c_contiguous:
            U = np.ascontiguousarray(U)
        if len(g) == 1:
            evaluate_raw(U, c, k, ts[g[0]], out=out[g[0]])
            continue
        d = out.shape[2]
        v = evaluate_raw(U, np.concatenate([raw[i][2] for i in g], axis=1), k, ts[g[0]])
        out[g] = v.reshape(-1, len(g), d).transpose(1, 0, 2)


def _spread(state, twists, end, budget):
    """:func:`twist.spread_end` on every state (in place); ``refined`` counts the knots.

    A state whose ``M`` does not fit keeps its field (Yang's step 3 alone).
    """
    for s, T in zip(state, twists):
        if s.planes.basis is None:
            continue
        got = spread_end(s.planes, s.p, s.U, s.PR, T, end, budget, angles)
        if got is not None:
            n0 = s.U.size
            s.U, s.PR, _ = got
            s.refined = s.U.size - n0


def _whole_field_ok(ends, budget):
    """Per end state: its final field keeps the planes within budget over the whole edge."""
    ok = []
    for e in ends:
        t = whole_field_points(e.p, e.U)
        ok.append(float(angles(*e.planes.samples(e.p, e.U, e.PR, t)).max()) <= budget)
    return ok


def _guess(e):
    """Whether the end-1 trial is guessed beside end 0's trial ``e`` (:func:`_rounds_both`)."""
    return GUESS_AFTER_LINEAR or e.halved


def _rounds_both(first, twists, budget):
    """:func:`_rounds` of the ends at t = 0, then of the ends at t = 1, in shared rounds.

    The end at t = 1 of a field starts from the field its end at t = 0 leaves
    (``_End(.., first.PR, T1, 1)``), and that is the end-0 trial's poles once
    it passes.  So each round also evaluates, for every pending end 0, the
    end-1 trial built on its current trial: where end 0 passes, that is the
    very first end-1 round (the same poles and abscissae, so the same numbers)
    and it is taken; where end 0 inserts a knot it is dropped.  The guess is
    made beside an end 0 with no knot yet and after a halving step (span / 2),
    not after a knot set by the linear model (``GUESS_AFTER_LINEAR``): such a
    retry passed 141 times of 269 on the bench holes at epsilon 1, 0.1, 0.01,
    and a pass saves a round only where that end is the last to finish, while
    every failed guess is one more trial (evaluations, planes, a trial copy of
    the poles).  Against guessing at every round: trials 80 -> 72 on the
    ellipsoid (4 rounds both), 162 -> 144 cylinders_setback (5), 121 -> 112
    bumpy_hole (5 -> 6 rounds), box_corner 60 both (3 -> 4 rounds); instructions
    per Coons fill (callgrind) -1.5 % ellipsoid, -3.2 % cylinders, -0.9 % bumpy,
    +0.7 % box_corner at epsilon 0.1 (-0.9, -1.2, +0.7 % at 0.01 for ellipsoid,
    bumpy, box_corner).  A fill whose twists need no knot
    then takes one round instead of two, and no round is spent on end 1 alone
    while some end 0 is still inserting.  The fields and
    knots are those of :func:`_rounds` on ``first`` and then on the seconds.

    Parameters
    ----------
    first : list of _End
        The ends at t = 0.
    twists : list of ndarray (4,)
        The twist wanted at t = 1 of each field.
    budget : float

    Returns
    -------
    list of _End
        The ends at t = 1, run to completion (``first`` is, too).
    """
    second = [None] * len(first)
    open0 = list(range(len(first)))              # fields whose end 0 is still pending
    open1 = []                                   # fields on their end 1
    while open0 or open1:
        trials = _trials([first[i] for i in open0])
        guess = {i: _End(first[i].planes, first[i].p, first[i].U, q, twists[i], 1)
                 for i, (q, _) in zip(open0, trials) if _guess(first[i])}
        later = list(guess.values()) + [second[i] for i in open1]
        pending = [first[i] for i in open0] + later
        ang = angles(*_round_samples(pending, trials + _trials(later)))
        worst = ang.reshape(len(pending), -1).max(axis=1).tolist()
        at = dict(zip(guess, range(len(open0), len(open0) + len(guess))))  # guess rows
        still0, still1 = [], []
        for j, i in enumerate(open0):
            if not first[i].step(worst[j], budget):
                still0.append(i)
                continue
            g = at.get(i)
            if g is None:                        # no guess: end 1 starts next round
                second[i] = _End(first[i].planes, first[i].p, first[i].U, first[i].PR,
                                 twists[i], 1)
                still1.append(i)
            else:                                # the guess was the first end-1 round
                second[i] = guess[i]
                if not second[i].step(worst[g], budget):
                    still1.append(i)
        for j, i in enumerate(open1, len(open0) + len(guess)):
            if not second[i].step(worst[j], budget):
                still1.append(i)
        open0, open1 = still0, still1
    return second


def _impose(jobs, budget, spread, confined=None):
    state, confined, planes = [], confined or {}, {}
    for i, job in enumerate(jobs):
        edge, X, t0 = job[:3]
        X = spline(X)
        p, U, P = X.degree, X.knots, X.points
        if X.n_ctrl < 4:
            U, P = insert(p, U, P, 0.5 * (U[0] + U[-1]))
        basis = (job[4] if len(job) > 4 and job[4] is not None else X) if spread else None
        if basis is None:           # an inner curve is the edge of two patches: one _Planes
            pl = planes.get(id(edge))
            if pl is None:
                pl = planes[id(edge)] = _Planes(edge)
        else:
            pl = _Planes(edge, basis)
        PP = np.empty((P.shape[0], 2 * P.shape[1]))               # [P, P] side by side
        PP[:, :P.shape[1]], PP[:, P.shape[1]:] = P, P
        state.append(_End(pl, p, U, PP, t0, 0, confined.get(i)))
    if not spread:                  # _spread does nothing: both ends in shared rounds
        return state, _rounds_both(state, [j[3] for j in jobs], budget)
    _spread(state, [j[2] for j in jobs], 0, budget)
    _rounds(state, budget)
    second = [_End(s.planes, s.p, s.U, s.PR, j[3], 1) for s, j in zip(state, jobs)]
    _spread(second, [j[3] for j in jobs], 1, budget)
    _rounds(second, budget)
    return state, second


def impose_batch(jobs, budget, spread=False, *, confined=None):
    """:func:`impose_twists` for many cross derivatives at once.

    Parameters
    ----------
    jobs : list of (Curve, Curve, ndarray (4,), ndarray (4,)[, Curve])
        ``(edge, X, t0, t1[, P])`` per cross derivative; ``P`` a field in the
        same tangent planes, transversal at the ends (default ``X``).
    budget : float
    spread : bool
        (Off by default, see :mod:`.twist`.)  First add the tangential part of each twist change over the whole field
        (:mod:`.twist`); a field whose planes then leave the budget anywhere is
        redone without it.
    confined : dict, optional
        ``{job index: s}``: that field's end at t = 0 is a flat corner whose
        data are incompatible (:func:`twist.balance_singular`); its twist is
        imposed on ``[0, s]`` (:meth:`_End._confine`) without the budget
        check, the angle reached there is returned (best effort, reported).

    Returns
    -------
    list of (Curve, dict)
        As :func:`impose_twists`, in the order of ``jobs``.

    The ends at t = 0 of all fields go first, then the ends at t = 1 (each on
    the field changed at t = 0), exactly as one field at a time; the angles of
    every pending end are evaluated together per round.
    """
    confined = confined or {}
    state, second = _impose(jobs, budget, spread, confined)
    if spread:
        bad = [i for i, ok in enumerate(_whole_field_ok(second, budget)) if not ok]
        if bad:
            redo = _impose([jobs[i] for i in bad], budget, False,
                           {j: confined[i] for j, i in enumerate(bad) if i in confined})
            for i, a, b in zip(bad, *redo):
                state[i], second[i] = a, b
    return [(Spline(b.p, b.U, b.PR[:, :4]),
             {"knots": a.inserted + b.inserted, "angle": (a.angle, b.angle),
              "refined": a.refined + b.refined})
            for a, b in zip(state, second)]


def impose_twists(edge, X, t0, t1, budget):
    """Cross derivative with end derivatives ``t0``, ``t1`` within an angle budget (§7.2).

    Parameters
    ----------
    edge : Curve
        4D edge curve the field is attached to.
    X : Curve
        4D cross derivative (in the edge's exact tangent planes).
    t0, t1 : ndarray (4,)
        Averaged twists wanted at t = 0 and t = 1.
    budget : float
        Largest 3D angle (degrees) between the new and the exact tangent planes.

    Returns
    -------
    Curve
    dict
        ``knots`` inserted (distances from the ends), ``angle`` reached per end.
    """
    return impose_batch([(edge, X, t0, t1)], budget)[0]
