"""§7.2 rounds in few compiled calls (compat._round_samples), the flat flags passed from
prepare to fill, and the cuts of a resplit loop kept off kinks (prepare._resplit_loop)."""
import numpy as np
import pytest
from scipy.interpolate import BSpline

from freecad_polarfill.methods import get
from freecad_polarfill.methods.coons import compat, merge
from freecad_polarfill.methods.coons import fill as coons_fill
from freecad_polarfill.methods.coons import prepare as prep
from freecad_polarfill.methods.coons.spline4 import evaluate_raw

from coons_cases import lens_hole, paraboloid_hole, sphere_hole
from test_coons_singular import _raw, folded_disc, folded_square


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_evaluate_raw_is_bsplines_call_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    for p in (1, 2, 3, 5):
        n = p + 1 + int(rng.integers(0, 6))
        inner = np.sort(rng.uniform(0.0, 1.0, n - p - 1))
        if inner.size > 1:
            inner[1] = inner[0]                                      # a double knot
        U = np.r_[np.zeros(p + 1), inner, np.ones(p + 1)]
        c = rng.normal(size=(n, 7))
        x = np.r_[rng.uniform(0.0, 1.0, 30), U[p:n + 1]]             # with the knots themselves
        for nu in range(p + 1):
            want = BSpline.construct_fast(U, c, p)(x, nu=nu)
            assert np.array_equal(evaluate_raw(U, c, p, x, nu), want)
            out = np.empty_like(want)
            assert evaluate_raw(U, c, p, x, nu, out=out) is out and np.array_equal(out, want)
        assert not evaluate_raw(U, c, p, x, p + 1).any()             # scipy never asked


def _pending_rounds(hole, monkeypatch):
    """Every round's pending ends of a fill (their state at the round)."""
    seen = []
    orig = compat._round_samples

    def spy(pending, trials=None):
        got = orig(pending, trials)
        seen.append((list(pending), got, [(e.U.copy(), e.PR.copy()) for e in pending]))
        return got
    monkeypatch.setattr(compat, "_round_samples", spy)
    get("coons")(hole, angular_tolerance=0.1)
    return seen


@pytest.mark.parametrize("hole", [sphere_hole(6, jitter=0.3, seed=5), paraboloid_hole(5, seed=3),
                                  lens_hole(), folded_square()],
                         ids=["sphere", "parab", "lens", "fold"])
def test_round_samples_are_the_single_trials(hole, monkeypatch):
    """Stacked evaluation of a round: the numbers of one _End.trial per end, bit for bit."""
    rounds = _pending_rounds(hole, monkeypatch)
    assert len(rounds) >= 2
    shared = 0
    for pending, (e0, e1, f), state in rounds:
        keys = {(e.p, e.end, e.U.tobytes()) for e in pending}
        shared += len(pending) - len(keys)
        for e, (U, PR) in zip(pending, state):
            e.U, e.PR = U, PR
        want = [np.concatenate(v) for v in zip(*(e.trial() for e in pending))]
        for got, w in zip((e0, e1, f), want):
            assert np.array_equal(got, w)
    assert shared > 0                                  # some ends really shared a call


def test_prepare_flags_are_flat_flags():
    for hole in (sphere_hole(5, jitter=0.2, seed=1), folded_square(),
                 folded_square(split_top=False), folded_disc(0.05), lens_hole(),
                 paraboloid_hole(4, seed=2)):
        sides, flags = prep.prepare(hole, flags=True)
        assert flags.dtype == bool and flags.tolist() == merge.flat_flags(sides).tolist()
        assert [s.name for s in sides] == [s.name for s in prep.prepare(hole)]


def test_min_span_is_the_smallest_distinct_knot_step():
    surfs, rep = get("coons")(sphere_hole(5, jitter=0.3, seed=2), angular_tolerance=0.1)
    want = min(float(np.diff(np.unique(k)).min()) for S in surfs for k in (S.knots_u, S.knots_v))
    assert rep["smallest_knot_span"] == want == coons_fill._min_span(surfs)


def _corner_points(sides):
    return np.array([s.Cw(np.array([0.0]))[0, :3] / s.Cw(np.array([0.0]))[0, 3] for s in sides])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_resplit_loop_keeps_its_cuts_off_kinks(seed, monkeypatch):
    """A folded disc (kinks at (+-1, 0, 0), joined inside the sides) resplit away from a
    flat corner at 240 degrees: the cuts evenly spread and farthest from it fall at 30,
    150 and 270 degrees of the loop from there, i.e. on the kink at 180 degrees."""
    slope = float(np.random.default_rng(seed).uniform(0.05, 0.3))
    sides = merge.join_flat(_raw(folded_disc(slope, degs=(0, 60, 120, 180, 240, 300))))
    assert [s.name for s in sides] == ["Edge5 + Edge6 + Edge1", "Edge2", "Edge3 + Edge4"]
    kinks = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    loop, _ = prep._join_all(sides)
    np.testing.assert_allclose(prep.loop_kinks(loop.Cw), [1 / 3, 5 / 6], atol=2e-3)

    def gap(parts):
        return np.linalg.norm(_corner_points(parts)[:, None] - kinks[None], axis=2).min()
    parts = prep._resplit_loop(sides, [0])
    assert len(parts) == 3 and gap(parts) > 0.4        # ~ 30 degrees of the unit circle
    assert np.all(merge.flat_flags(parts)) and not merge.kink_flags(parts).any()
    monkeypatch.setattr(prep, "loop_kinks", lambda cw: np.array([]))
    assert gap(prep._resplit_loop(sides, [0])) < 0.01  # without them: a cut on the kink


def test_resplit_loop_keeps_its_cuts_off_jumps_inside_sides(monkeypatch):
    """The circle-and-ellipse rim (curvature 1 | 4 at (+-1, 0, 0)) cut into three: one
    jump is a corner (moved), the other lies inside a side; the new cuts keep off both
    (before, only the corner's jump was avoided: a cut 0.21 from the other one)."""
    from test_coons_cross_weights import _circle_and_ellipse, _wall_hole
    hole = _wall_hole(_circle_and_ellipse())
    jumps = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])

    def gap():
        c = _corner_points(prep.prepare(hole))
        return np.linalg.norm(c[:, None] - jumps[None], axis=2).min()
    assert gap() > 0.5
    monkeypatch.setattr(prep, "loop_jumps", lambda loop, size: np.array([]))
    assert gap() < 0.3
