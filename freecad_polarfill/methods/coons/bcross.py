"""Boundary-compatible cross derivatives of Yang 2006 §7.1, all halves of a fill at once.

Along a half ``H`` (corner at t = 0, midpoint at t = 1) with field ``F`` the
cross derivative is (see :mod:`.compat`)

    D~(t) = mu(t) F(t) + lambda(t) H'(t) + nu(t) H(t)  [+ R_0 (1 - t) + R_1 t],

``mu, lambda, nu`` linear, fitted at both ends (4x3 least squares, here one
batched pseudo-inverse for every end of every half).

The space of ``D~``.  ``mu F`` and ``nu H`` lie exactly in the *lean* space:
degree ``P = max(p_F, p_H) + 1``, at every break the larger of the raised
multiplicities ``m + P - p`` of ``F`` and ``H`` (a linear factor keeps the
continuity).  ``lambda H'`` is one order less smooth than ``H`` at each break,
so the exact space has one more knot at every break where ``F`` is as smooth
as ``H`` (the net grows by one pole row per break).  With a tolerance the
tangential term is instead collocated in the lean space at its Greville
abscissae (de Boor XIII; exact at both ends, which are Greville points) and
the 3D angle between the planes ``span(C', D~_lean)`` and
``span(C', D~_exact)`` is measured at :data:`CHECK_FRACTIONS` of every span;
above the tolerance (or at a flat corner, where ``mu(0) = 0`` leaves no
transversal part to measure against) the exact space is used.  On fitted
jets the measured angle is ~1e-6 degrees: the jump of ``H``'s top derivative
at a knot is of the order of the fit tolerance.

The *leaner* space is tried first: the merged space of ``F`` and ``H`` without
the linear factor's extra order (degree ``max(p_F, p_H)``, their own
multiplicities), so ``mu F`` and ``nu H`` are collocated one degree lower too.
Their top-order term ``(p + 1) mu' F^(p)`` is what a degree-p spline on those
knots leaves out: on fitted jets (knots placed for the fit tolerance) the
planes move by 4e-12 .. 1.6e-6 degrees on the bench and robustness holes.  The
same check decides (then the lean space, then the exact one); taken, the patch
is one degree lower in that direction and its net ~2x smaller (sphere holes
17 x 17 -> 11 x 11 poles per patch).  Where the lean space is exact
(polynomial jets) it is kept: no leaner space is tried.

With ``THIN_LEANER`` the *thin* leaner space goes first: ``F``'s breaks with
``H``'s continuity (``F``'s own multiplicities left out).  A fitted jet's D keeps a C0
knot at every knot of the neighbour's 3D curve, where its parametric speed
jumps, while C was smoothed to C1 there (:func:`prepare.smooth_knots`): the jump
of D' lies in the tangent plane (the neighbour's normal turns smoothly), along
D and C', so the planes of ``D~`` do not kink and it fits the thin space within
the same check (bench ellipsoid / saddle / bumpy holes at epsilon 1, 0.1, 0.01:
patches 19-23 / 11-13 / 17-20 % fewer poles; G0, G1, knots inserted, weights,
truth and fold as before).  Where the planes do kink the check fails and the
merged space with ``F``'s multiplicities is tried next (:func:`_leaner_then_lean`).
"""
from types import SimpleNamespace

import numpy as np

from ...errors import FillError
from . import space
from .spline4 import Spline, einsum, evaluate_bs, pinv, spline
from .splines import bezier, c0_knots, combine, corner_term, hodograph, tangent_field

#: Relative |mu_0| below which a corner is flat (as :data:`compat.FLAT_RTOL`).
FLAT_RTOL = 1e-5
#: Where in each knot span of the lean space the lean field's plane is checked.  (With
#: 0.3 and 0.7 too, on every lean check of the engine and FreeCAD test suites the same
#: fields were taken; the planes move by ~1e-6 degrees where they are, the tolerance is
#: 5e-4 .. 0.05.  scipy's de Boor costs per point.)
CHECK_FRACTIONS = np.array([0.1, 0.5, 0.9])
#: The same for the thin leaner space, whose error peaks *at* the breaks where it is
#: smoother than F (a crease of F's planes smoothed: on a 0.03 degree crease of a sphere
#: field the plane angle was 1.7 x the tolerance at the break, under 0.13 x at the
#: CHECK_FRACTIONS; test_coons_thin): each span's start (the breaks) and its middle.
#: (0.1 and 0.9 as well, and 12 fractions 0 .. 0.95, took the same fields on every bench
#: and engine-test hole at epsilon 1, 0.1, 0.01, both methods: 123 fills bit for bit the
#: same; the thin check's points are 60 % of the lean evaluations on fitted jets, and the
#: two fractions take 1.25 % of the callgrind instructions off a Coons fill of the
#: ellipsoid.)
THIN_CHECK_FRACTIONS = np.array([0.0, 0.5])
#: Lowest degree of a leaner space (the patches are at least cubic).
LEANER_MIN_DEGREE = 3
#: Try the thin leaner space first (F's breaks with H's continuity, see the module
#: docstring).  False: only the merged space of F and H with their own multiplicities
#: (the fills of before the switch, bit-identical).  On: it takes 11-23 % of the poles off
#: the B-spline bench holes at the same quality (lighter patches for the document); it
#: saves no time (paired, process time: coons_patches and the Part conversion gain what
#: cross_fields' extra check spends, +-1 %).  tests/freecad/test_jets_g1_knots.py measures
#: the jets' D multiplicities on the patches' size with it off (the thin space makes them moot).
THIN_LEANER = True


def end_data(s):
    """Value and first derivative at both ends of a clamped spline, from its poles.

    NURBS Book eq. 3.7: ``C'(0) = p / (u_{p+1} - u_0) (P_1 - P_0)`` and
    mirrored at the end.

    Parameters
    ----------
    s : Spline
        Clamped, degree >= 1.

    Returns
    -------
    ndarray (2, 2, d)
        ``[[C(0), C'(0)], [C(1), C'(1)]]``, kept on the Spline (do not modify).
    """
    return s.ends()


def _fit_ends(halves, starts, ends):
    """Batched end fits: coefficients (m, 2, 3) of ``[F, H', H]`` and residuals (m, 2, 4)."""
    eh = np.array([end_data(spline(h.edge)) for h in halves])           # (m, 2, 2, 4)
    ef = np.array([end_data(spline(h.field)) for h in halves])
    M = np.stack([ef[:, :, 0], eh[:, :, 1], eh[:, :, 0]], axis=3)       # (m, 2, 4, 3)
    T = np.stack([np.asarray(starts, float), np.asarray(ends, float)], axis=1)   # (m, 2, 4)
    c = einsum("mekj,mej->mek", pinv(M), T)
    return c, T - einsum("mejk,mek->mej", M, c), M


def _exact_terms(H, F, c0, c1, r0, r1):
    """The terms of :func:`space.combine` for the exact space (and C0 knots of H)."""
    dH = hodograph(H)
    G, ab = tangent_field(H, dH) if c0_knots(H).size else (None, None)
    if G is not None:            # G1 joins: a continuous tangent field G, G(1) = a H' + b H
        lam1 = c1[1] / ab[0]
        terms = [((c0[0], c1[0]), F), ((c0[1], lam1), G), ((c0[2], c1[2] - lam1 * ab[1]), H)]
    elif c0_knots(H).size:       # H' jumps at a crease: confine the tangential term
        terms = [((c0[0], c1[0]), F), (None, corner_term(H, dH, c0[1])),
                 ((c0[2], c1[2]), H)]
        r1 = r1 + c1[1] * np.asarray(dH.points[-1])
    else:
        terms = [((c0[0], c1[0]), F), ((c0[1], c1[1]), dH), ((c0[2], c1[2]), H)]
    if np.linalg.norm(r0) + np.linalg.norm(r1) > 0.0:
        terms.append((None, bezier([r0, r1])))
    return terms


def _check_points(U, fractions=CHECK_FRACTIONS):
    a = U.flatten()                             # np.unique(U), without its dispatch
    a.sort()
    keep = np.empty(a.size, bool)
    keep[:1] = True
    np.not_equal(a[1:], a[:-1], out=keep[1:])
    br = a[keep]
    return (br[:-1, None] + (br[1:] - br[:-1])[:, None] * fractions[None, :]).ravel()


def _lean_spaces(firsts, leaner=False):
    """Lean space of each group and whether ``lambda H'`` lies in it too (see the module
    docstring), all groups' knots in one pass (:func:`space.merged_knots_many`).

    ``firsts``: one ``(H, F)`` per group.  Returns list of (Space, bool).  With
    ``leaner`` also each group's two leaner spaces (degree ``max(p_F, p_H)``, the lean
    space is either degree-elevated, NURBS Book §5.5): the *thin* one, with ``F``'s
    breaks but ``H``'s continuity (``F``'s breaks at multiplicity 1, merged with ``H``'s
    own), and the merged space of ``F`` and ``H`` themselves (their own
    multiplicities), None where it is the thin one; both None where the lean space is
    exact (``lambda H'`` in it: kept exact) or the leaner degree would be below
    ``LEANER_MIN_DEGREE``: list of ((degree, knots) of the lean space, bool, Space or
    None, (degree, knots) or None).  (Only the thin space is built here: a space
    factors its collocation matrix, and the others are wanted only where it fails.)
    """
    G = len(firsts)
    dHs = [SimpleNamespace(degree=H.degree - 1, knots=H.knots[1:-1])   # the space of H'
           for H, _ in firsts]
    groups = [[F, H] for H, F in firsts] + [[F, dH, H] for (H, F), dH in zip(firsts, dHs)]
    extras = [[1, 1]] * G + [[1, 1, 1]] * G
    caps, thin = None, leaner and THIN_LEANER
    if leaner:
        groups, extras = groups + [[F, H] for H, F in firsts], extras + [[0, 0]] * G
    if thin:                                        # the thin ones: F's breaks, H's continuity
        groups, extras = groups + groups[2 * G:], extras + [[0, 0]] * G
        caps = [None] * (3 * G) + [[1, None]] * G
    knots = space.merged_knots_many(groups, None, extras, caps)
    same = [U.size == full.size for (_, U), (_, full) in zip(knots[:G], knots[G:2 * G])]
    if not leaner:
        return [(space.space_of(P, U), s) for (P, U), s in zip(knots[:G], same)]
    # the lean space is built only where no leaner one is taken (_leaner_then_lean)
    out = []
    for lean, s, (P, U), (_, Ut) in zip(knots[:G], same, knots[2 * G:3 * G],
                                        knots[3 * G:] if thin else knots[2 * G:3 * G]):
        if s or P < LEANER_MIN_DEGREE or P >= lean[0]:
            out.append((lean, s, None, None))
        else:
            out.append((lean, s, space.space_of(P, Ut), None if Ut.size == U.size else (P, U)))
    return out


def _lean_group(items, tolerance, lean=None):
    """``D~`` in the lean space where its planes stay within ``tolerance`` degrees (else
    None), for halves whose ``H`` and ``F`` have the same degrees and knots.

    One lean space, one scipy evaluation per curve kind (the halves' poles side
    by side), one collocation solve and one angle check for all of them: the
    same fields as one half at a time.  (:func:`_lean_groups` does several
    groups with one angle check.)

    Parameters
    ----------
    items : list of (Spline, Spline, ndarray (3,), ndarray (3,), ndarray (4,), ndarray (4,))
        ``(H, F, c0, c1, r0, r1)`` per half.
    tolerance : float
    lean : (Space, bool), optional
        The group's :func:`_lean_spaces` entry (computed if not given).

    Returns
    -------
    list of (Spline or None)
    """
    return _lean_groups([items], tolerance, None if lean is None else [lean])[0]


def _lean_samples(items, lean, same, fractions=CHECK_FRACTIONS):
    """Parameters t (m,) of one group (the lean Greville points, then the check points
    unless ``same``) and ``H, H', F`` there, each (m, k, 4) for its k halves."""
    H, F = items[0][0], items[0][1]
    k = len(items)
    p, U = H.degree, H.knots
    g = lean.greville
    t = g if same else np.concatenate([g, _check_points(lean.knots, fractions)])
    hp = H.points if k == 1 else np.concatenate([it[0].points for it in items], 1)
    dh = evaluate_bs(U, hp, p, t, 1).reshape(t.size, k, 4)
    if F.degree == p and F.knots.shape == U.shape and (F.knots == U).all():   # np.array_equal:
        # one evaluation of H and F
        both = np.concatenate([it[j].points for j in (0, 1) for it in items], 1)
        v = evaluate_bs(U, both, p, t)
        h, f = v[:, :4 * k].reshape(t.size, k, 4), v[:, 4 * k:].reshape(t.size, k, 4)
    else:
        fp = F.points if k == 1 else np.concatenate([it[1].points for it in items], 1)
        h = evaluate_bs(U, hp, p, t).reshape(t.size, k, 4)
        f = evaluate_bs(F.knots, fp, F.degree, t).reshape(t.size, k, 4)
    return t, h, dh, f


def _combined(groups, samples):
    """``D~ = mu F + lambda H' + nu H + R_0 (1 - t) + R_1 t`` at every group's samples,
    all rows at once (the same products and sums per row as group by group).

    Returns list of (m, k, 4), per group.
    """
    items = [it for g in groups for it in g]
    c0, c1, r0, r1 = (np.array([it[i] for it in items]) for i in range(2, 6))
    rows = sum(len(g) * smp[0].size for g, smp in zip(groups, samples))
    half, sv, o, first = np.empty(rows, int), np.empty((rows, 1)), 0, 0
    for g, (t, *_) in zip(groups, samples):      # t-major rows: item indices, t repeated
        k = len(g)
        half[o:o + k * t.size].reshape(t.size, k)[...] = np.arange(first, first + k)
        sv[o:o + k * t.size].reshape(t.size, k)[...] = t[:, None]
        o, first = o + k * t.size, first + k
    h, dh, f = (np.concatenate([smp[j].reshape(-1, 4) for smp in samples]) for j in (1, 2, 3))
    a = 1.0 - sv
    lin = a * c0[half] + sv * c1[half]                       # (rows, 3): mu, lambda, nu
    d = lin[:, 0:1] * f + lin[:, 1:2] * dh + lin[:, 2:3] * h + a * r0[half] + sv * r1[half]
    ends = np.cumsum([0] + [smp[1].size // 4 for smp in samples])
    return [d[e0:e1].reshape(smp[1].shape) for e0, e1, smp in zip(ends[:-1], ends[1:], samples)]


def _lean_fit(lean, same, sample, d):
    """The lean ``D~`` poles (n, 4k) of one group from its :func:`_combined` values ``d``
    (m, k, 4), and unless ``same`` its angle-check rows ``(C, C', [D~_lean, D~_exact])``
    at the check points, half by half (shapes (k c, 4), (k c, 4), (k c, 8))."""
    t, h, dh, _ = sample
    n, k = lean.greville.size, d.shape[1]
    P = lean.solve(d[:n].reshape(n, 4 * k))
    if same:
        return P, None
    tc = t[n:]
    dl = evaluate_bs(lean.knots, P, lean.degree, tc).reshape(tc.size, k, 4)
    flat = lambda a: a.transpose(1, 0, 2).reshape(-1, a.shape[2])      # noqa: E731
    return P, (flat(h[n:]), flat(dh[n:]), flat(np.concatenate([dl, d[n:]], axis=2)))


def _lean_groups(groups, tolerance, spaces=None, fractions=CHECK_FRACTIONS):
    """:func:`_lean_group` of several groups, their angle checks in one call.

    Parameters
    ----------
    groups : list of list of items (as :func:`_lean_group`)
    tolerance : float
    spaces : list of (Space, bool), optional
        :func:`_lean_spaces` of the groups (computed if not given).
    fractions : ndarray or list of ndarray
        Where in each knot span the planes are checked (per group if a list;
        ``THIN_CHECK_FRACTIONS`` for the thin leaner spaces).

    Returns
    -------
    list of list of (Spline or None)
    """
    from .compat import angles
    spaces = _lean_spaces([g[0][:2] for g in groups]) if spaces is None else spaces
    fr = fractions if isinstance(fractions, list) else [fractions] * len(groups)
    samples = [_lean_samples(items, sp, same, f)
               for items, (sp, same), f in zip(groups, spaces, fr)]
    fits = [_lean_fit(sp, same, smp, d) for (sp, same), smp, d
            in zip(spaces, samples, _combined(groups, samples))]
    checked = [i for i, (_, smp) in enumerate(fits) if smp is not None]
    ok = [np.ones(len(items), bool) for items in groups]
    if checked:
        rows = [fits[i][1] for i in checked]
        ang = angles(*(np.concatenate([r[j] for r in rows]) for j in range(3)))
        per = [len(groups[i]) for i in checked]                    # halves per checked group
        counts = np.repeat([r[0].shape[0] // q for r, q in zip(rows, per)], per)  # per half
        worst = np.maximum.reduceat(ang, np.cumsum(counts) - counts)
        for i, flags in zip(checked, np.split(worst <= tolerance, np.cumsum(per)[:-1])):
            ok[i] = flags
    out = []
    for (sp, _), (P, _), good in zip(spaces, fits, ok):
        out.append([Spline(sp.degree, sp.knots, P[:, 4 * i:4 * i + 4]) if good[i] else None
                    for i in range(good.size)])
    return out


def _leaner_then_lean(groups, idx, tolerance):
    """``{half index: D~}`` of the halves whose ``D~`` fits a lean space within ``tolerance``:
    the thin leaner space first, then the leaner one with F's multiplicities where it
    differs (:func:`_lean_spaces`, where there are any), then the lean one for the
    halves they do not hold; one angle check per step for all halves.

    Parameters
    ----------
    groups : list of list of items (as :func:`_lean_group`)
    idx : list of list of int
        The half index of each item.
    tolerance : float

    Returns
    -------
    dict
        Halves with no lean field are left out.
    """
    spaces = _lean_spaces([g[0][:2] for g in groups], leaner=True)
    out = {}
    _leaner_step(groups, idx, tolerance, spaces, 2, out)       # the thin (or only) one
    if THIN_LEANER:
        _leaner_step(groups, idx, tolerance, spaces, 3, out)   # then F's own continuity
    retry, retry_idx, retry_sp = [], [], []
    for g, ids, (sp, same, _, _) in zip(groups, idx, spaces):
        left = [j for j, h in enumerate(ids) if h not in out]
        if left:
            retry.append([g[j] for j in left])
            retry_idx.append([ids[j] for j in left])
            retry_sp.append((space.space_of(*sp), same))
    if retry:
        for ids, fields in zip(retry_idx, _lean_groups(retry, tolerance, retry_sp)):
            out.update((h, D) for h, D in zip(ids, fields) if D is not None)
    return out


def _leaner_step(groups, idx, tolerance, spaces, step, out):
    """One leaner space of :func:`_lean_spaces` (entry ``step``: 2 the thin or only one,
    3 the one with F's multiplicities) tried on the halves not yet in ``out``, one angle
    check for all; the fields that pass go into ``out`` (half index -> D~), in place."""
    if step == 2:
        todo = [i for i, sp in enumerate(spaces) if sp[2] is not None]
        sub, ids = [groups[i] for i in todo], [idx[i] for i in todo]
    else:
        todo, sub, ids = [], [], []
        for i, sp in enumerate(spaces):
            js = [] if sp[3] is None else [j for j, h in enumerate(idx[i]) if h not in out]
            if js:
                todo.append(i)
                sub.append([groups[i][j] for j in js])
                ids.append([idx[i][j] for j in js])
    if not todo:
        return
    sps = [spaces[i][2] if step == 2 else space.space_of(*spaces[i][3]) for i in todo]
    fr = (CHECK_FRACTIONS if step == 3 or not THIN_LEANER else
          [CHECK_FRACTIONS if spaces[i][3] is None else THIN_CHECK_FRACTIONS for i in todo])
    for hs, fields in zip(ids, _lean_groups(sub, tolerance, [(sp, False) for sp in sps], fr)):
        out.update((h, D) for h, D in zip(hs, fields) if D is not None)


def cross_fields(halves, starts, ends, names, tolerance=None):
    """:func:`compat.boundary_cross` for many halves (§7.1).

    Parameters
    ----------
    halves : list of Half
    starts, ends : array_like (m, 4)
        Homogeneous vectors required at t = 0 (corner) and t = 1 (midpoint).
    names : list of str
        Where each half is, for messages.
    tolerance : float, optional
        Degrees the lean space's cross derivative may tilt the tangent planes
        (see the module docstring); None: always the exact space.

    Returns
    -------
    list of (Spline, float)
        ``D~`` and the relative residual at the corner, per half.
    """
    c, res, M = _fit_ends(halves, starts, ends)
    norm = lambda x: np.sqrt(einsum("ij,ij->i", x, x))               # noqa: E731
    n_start = norm(np.asarray(starts, float))
    flats = FLAT_RTOL * n_start / norm(M[:, 0, :, 0])
    rel = norm(res[:, 0]) / n_start
    c0s = c[:, 0].copy()
    mu0 = c0s[:, 0]
    mu0[(-flats < mu0) & (mu0 <= flats)] = 0.0   # flat corner (a split 1- or 2-sided hole)
    bad = np.flatnonzero((mu0 < 0.0) | (c[:, 1, 0] <= 0.0))
    if bad.size:
        raise FillError(f"{names[bad[0]]}: the sides meet at a reflex (> 180 degree) or"
                        " inverted angle, which a Coons patch cannot fill; split the"
                        " side there or fill with method='polar'")
    prep, groups = [], {}
    for i, h in enumerate(halves):
        H, F = spline(h.edge), spline(h.field)
        prep.append((H, F, c0s[i], c[i, 1], res[i, 0], res[i, 1]))
        if tolerance is not None and mu0[i] != 0.0 and not c0_knots(H).size:
            key = (H.degree, H.knots.tobytes(), F.degree, F.knots.tobytes())
            groups.setdefault(key, []).append(i)
    lean = _leaner_then_lean([[prep[i] for i in idx] for idx in groups.values()],
                             list(groups.values()), tolerance) if groups else {}
    out = []
    for i, (H, F, c0, c1, r0, r1) in enumerate(prep):
        D = lean.get(i)
        if D is None:
            D = spline(combine(_exact_terms(H, F, c0, c1, r0, r1)))
        out.append((D, float(rel[i])))
    return out
