"""Data handed over between the polar fill's steps instead of evaluated again (issue #4).

The jets at the pole fit's samples are evaluated once (:class:`fill._SampledJets`): the
samples' points and normals, the pole-height fit's second-order data, the corners' end
jets and the fit tolerances' magnitudes read them, bit for bit what their own
evaluations gave.  The roughness rows' Gram matrices are formed once per space
(:func:`space.fairing_gram`): the faired fit stays the least-squares solution (dense
normal equations, seeded).
"""
import dataclasses

import numpy as np
import pytest

from freecad_polarfill.hole import Hole
from freecad_polarfill.methods.polar import fill, pole_height, space
from freecad_polarfill.methods.polar.join import Boundary, HoleJets
from polar_cases import ellipsoid_ngon, sphere_ngon
from test_polar_cap_breaks import _fitted_hole


def _holes():
    """An exact sphere 5-gon, a fitted (simple-knot) 4-gon with a kink, an ellipsoid 3-gon,
    the fitted one flagged with jet fit errors (so the tolerances read the magnitudes)."""
    fitted = _fitted_hole(kink_side=1)
    flagged = Hole([dataclasses.replace(s, fit_error=np.array([1e-7, 1e-6, 1e-4]))
                    for s in fitted.sides])
    return [sphere_ngon(5, phase=0.2), fitted, ellipsoid_ngon(3, phase=0.4), flagged]


@pytest.mark.parametrize("i", range(4))
def test_sampled_jets_are_the_samples_and_second_order_data(i):
    hole = _holes()[i]
    jets = HoleJets(hole)
    sampled = fill._SampledJets(jets, hole)
    for got, ref in zip(sampled.samples, fill._samples(hole, jets=jets)):
        assert np.array_equal(got, ref)
    got = pole_height.second_order(sampled, *sampled.kt)
    ref = pole_height.second_order(jets, *fill._sample_at(hole))
    assert all(np.array_equal(a, b) for a, b in zip(got, ref))


@pytest.mark.parametrize("i", range(4))
def test_corners_and_tolerances_from_the_sampled_jets(i):
    hole = _holes()[i]
    jets = HoleJets(hole)
    sampled = fill._SampledJets(jets, hole)
    O = fill.estimate_pole(hole)[0]
    size = hole.size()
    plain = Boundary(hole, O, 2, 0.1, jets, size, sampled.samples[0])
    handed = Boundary(hole, O, 2, 0.1, jets, size, sampled.samples[0], sampled.cm)
    for a, b in zip(plain.corner_values, handed.corner_values):
        assert np.array_equal(a, b)
    assert plain.corners == handed.corners
    for key, v in plain._end_tables().items():
        assert np.array_equal(v, handed._end_tables()[key])
    scale = [size, 1.0, 1.0]
    assert np.array_equal(fill._tolerances(plain, scale), fill._tolerances(handed, scale))
    if i == 3:                               # the magnitudes were read, not FIT_TOL
        assert np.any(fill._tolerances(handed, scale) > np.array(fill.FIT_TOL))


@pytest.mark.parametrize("seed", range(6))
def test_faired_fit_is_the_least_squares_solution(seed):
    """min |M x - r|^2 + mu |F x|^2 + eps |x|^2 by the dense normal equations: the faired
    fit with the cached roughness Gram matrices agrees to 1e-12 (relative)."""
    rng = np.random.default_rng(seed)
    brk = np.sort(np.concatenate([[0.0], rng.uniform(0.02, 0.98, 6 + seed)]))
    mult = rng.choice([1, 2, 4], brk.size)
    knots = space.periodic_knots(brk, mult, 6)
    m = space.n_ctrl(knots, 6)
    t = space.sample_params(knots, 6, 3 + seed % 3)
    B, cols = space.design_rows(knots, 6, t)
    r = rng.normal(size=(t.size, 1 + seed % 3))
    fair, reg = 10.0 ** rng.uniform(-6, -2), 1e-12
    got = space.faired_lsq(B, cols, r, m, knots, 6, fair, reg)
    M = np.zeros((t.size, m))
    np.add.at(M, (np.repeat(np.arange(t.size), 7), cols.ravel()), B.ravel())
    F, fc = space.fairing_rows(knots, 6, 1)
    Fd = np.zeros((F.shape[0], m))
    np.add.at(Fd, (np.repeat(np.arange(F.shape[0]), 7), fc.ravel()), F.ravel())
    G = M.T @ M + fair * np.sum(B * B) / m * (Fd.T @ Fd)
    G += reg * np.diag(G).max() * np.eye(m)
    ref = np.linalg.solve(G, M.T @ r)
    assert np.abs(got - ref).max() <= 1e-12 * np.abs(ref).max()


def test_fairing_gram_is_per_span_and_formed_once():
    knots = space.periodic_knots(np.array([0.0, 0.3, 0.5, 0.9]), np.array([4, 2, 1, 6]), 6)
    G = space.fairing_gram(knots, 6)
    F, fc = space.fairing_rows(knots, 6)
    Fs = F.reshape(-1, 6, 7)
    ref = np.einsum("sij,sik->sjk", Fs, Fs)
    assert np.abs(G - ref).max() <= 1e-14 * np.abs(ref).max()
    assert np.array_equal(fc[::6].repeat(6, axis=0), fc)        # a span's rows share columns
    assert space.fairing_gram(knots, 6) is G and not G.flags.writeable
    other = space.periodic_knots(np.array([0.0, 0.5]), np.array([4, 4]), 6)
    assert space.fairing_gram(other, 6).shape[0] != G.shape[0]    # a new space: new matrices
