"""Inner cross derivatives raised to the patch degree before §7.2 (fill.raised), and the
ends at t = 0 and t = 1 of the twist imposition in shared rounds (compat._rounds_both)."""
import numpy as np
import pytest

from freecad_polarfill.methods.coons import compat
from freecad_polarfill.methods.coons import fill as cf
from freecad_polarfill.methods.coons.spline4 import Spline, spline
from freecad_polarfill.nurbs.knots import breaks_and_mults

from coons_cases import bumped_paraboloid_hole, lens_hole, paraboloid_hole, sphere_hole

HOLES = {"sphere5": lambda: sphere_hole(5, jitter=0.3, seed=2),
         "parab4": lambda: paraboloid_hole(4, seed=2),
         "bumped": lambda: bumped_paraboloid_hole(),
         "lens": lambda: lens_hole()}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_raised_bezier_is_the_same_curve(seed):
    rng = np.random.default_rng(seed)
    t = rng.uniform(0.0, 1.0, 40)
    for p, q in ((3, 6), (4, 6), (3, 4), (3, 3)):
        X = Spline(p, np.r_[np.zeros(p + 1), np.ones(p + 1)], rng.normal(size=(p + 1, 4)))
        R = cf.raised(X, q)
        assert R.degree == max(p, q) and R.n_ctrl == max(p, q) + 1
        np.testing.assert_allclose(R(t), X(t), rtol=0, atol=1e-14 * np.abs(X.points).max())
        for i in (0, 1):                                        # end values and derivatives
            np.testing.assert_allclose(R.ends()[i], X.ends()[i], rtol=1e-13, atol=1e-13)
    # not a Bezier: left alone
    U = np.r_[np.zeros(4), 0.5, np.ones(4)]
    Y = Spline(3, U, rng.normal(size=(5, 4)))
    assert cf.raised(Y, 6) is Y


def _patch_mults(S):
    """{knot: multiplicity} of a patch's two knot vectors (interior only)."""
    out = []
    for U, p in ((S.knots_u, S.degree_u), (S.knots_v, S.degree_v)):
        v, m = breaks_and_mults(U[p + 1:-p - 1], 1e-12)
        out.append(dict(zip(v.tolist(), m.tolist())))
    return out


@pytest.mark.parametrize("name", sorted(HOLES))
def test_inner_twist_knots_are_simple_patch_knots(name, monkeypatch):
    """The knots §7.2 inserts into an inner field are simple knots of its patch (one pole
    row each); imposed on the cubic they were 1 + P - 3 fold.  Fewer poles, G1 within
    epsilon, weights positive, about as many knots inserted."""
    hole = HOLES[name]()
    seen = []
    orig = cf.impose_all

    def spy(corners, budget):
        got = orig(corners, budget)
        seen.append([(cd.D1, cd.F1) for cd in got])
        return got
    monkeypatch.setattr(cf, "impose_all", spy)
    surfs, rep = cf.fill(hole, angular_tolerance=0.01, measure=True)
    monkeypatch.setattr(cf, "impose_all", orig)
    inserted = 0
    for S, (D1, F1) in zip(surfs, seen[0]):
        mu, mv = _patch_mults(S)
        for X, mults, P in ((D1, mu, S.degree_u), (F1, mv, S.degree_v)):
            X = spline(X)
            assert X.degree == P                              # raised before §7.2
            inner = X.knots[X.degree + 1:-X.degree - 1]
            inserted += inner.size
            for k in inner:                                   # twist knots of the inner field
                m = min((m for v, m in mults.items() if abs(v - k) < 1e-12), default=None)
                assert m is not None and m <= 2, (k, m)       # 1 (2 where a side's knot is)
    assert inserted > 0                                       # there were some to check
    assert rep["engine_g1_max_deg"] <= 0.01 and rep["min_weight"] > 0
    # the cubic imposition (raised disabled) for comparison
    monkeypatch.setattr(cf, "raised", lambda X, degree: spline(X))
    cubic, crep = cf.fill(hole, angular_tolerance=0.01, measure=True)
    poles = lambda ss: sum(S.cpw.shape[0] * S.cpw.shape[1] for S in ss)    # noqa: E731
    assert poles(surfs) <= poles(cubic)
    # about as many knots (parab4: 44 against the cubic's 43 with 49 angle samples per
    # changed interval, 45 against 42 with compat.TWIST_SAMPLES = 25)
    assert rep["knots_inserted_total"] <= crep["knots_inserted_total"] + 3


def _sequential(jobs, budget):
    """The two passes of compat._impose before the shared rounds (end 0, then end 1)."""
    state = []
    for job in jobs:
        edge, X, t0 = job[:3]
        X = spline(X)
        p, U, P = X.degree, X.knots, X.points
        if X.n_ctrl < 4:
            U, P = compat.insert(p, U, P, 0.5 * (U[0] + U[-1]))
        state.append(compat._End(compat._Planes(edge), p, U, np.concatenate([P, P], axis=1),
                                 t0, 0))
    compat._rounds(state, budget)
    second = [compat._End(s.planes, s.p, s.U, s.PR, j[3], 1) for s, j in zip(state, jobs)]
    compat._rounds(second, budget)
    return [(b.U, b.PR[:, :4], a.inserted + b.inserted, (a.angle, b.angle))
            for a, b in zip(state, second)]


@pytest.mark.parametrize("name", sorted(HOLES))
@pytest.mark.parametrize("eps", [1.0, 0.1, 0.01])
def test_shared_rounds_are_the_two_passes_bit_for_bit(name, eps, monkeypatch):
    """The same fields, knots and angles as end 0 then end 1 in separate rounds, in no
    more rounds (one per pass fewer where no end inserts a knot)."""
    hole = HOLES[name]()
    jobs_seen, rounds = [], []
    orig_batch, orig_samples = compat.impose_batch, compat._round_samples

    def spy_batch(jobs, budget, spread=False, *, confined=None):
        if not confined:
            jobs_seen.append((list(jobs), budget))
        return orig_batch(jobs, budget, spread, confined=confined)

    def spy_samples(pending, trials=None):
        rounds.append(len(pending))
        return orig_samples(pending, trials)
    monkeypatch.setattr(cf, "impose_batch", spy_batch)
    cf.fill(hole, angular_tolerance=eps)
    assert jobs_seen
    monkeypatch.setattr(compat, "_round_samples", spy_samples)
    for jobs, budget in jobs_seen:
        del rounds[:]
        got = orig_batch(jobs, budget)
        shared = len(rounds)
        want = _sequential(jobs, budget)
        assert 1 <= shared <= len(rounds) - shared
        if all(not info["knots"] for _, info in got):
            assert shared == 1 and len(rounds) - shared == 2
        for (X, info), (U, P, knots, angle) in zip(got, want):
            assert np.array_equal(X.knots, U) and np.array_equal(X.points, P)
            assert info["knots"] == knots and info["angle"] == angle
