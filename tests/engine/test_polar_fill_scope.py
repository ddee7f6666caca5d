"""The polar space's kept rows serve one fill only; the fairing rows' compiled path.

:func:`space.forget` (called first by :func:`fill.fill`) drops the rows kept from an
earlier fill, so a repeated fill of one hole does the work a first fill does (a
benchmark's repeats time that work, not a cache hit).  :func:`space.first_derivative_rows`
(eq. 2.9 from the degree p - 1 rows) gives A2.3's first-derivative rows.
"""
import numpy as np
import pytest

from freecad_polarfill.methods import get
from freecad_polarfill.methods.polar import space
from freecad_polarfill.nurbs import basis

from polar_cases import ellipsoid_ngon


def _clamped(rng, p):
    br = np.sort(rng.uniform(0.0, 1.0, int(rng.integers(1, 12))))
    inner = np.repeat(br, rng.integers(1, p + 1, br.size))     # up to multiplicity p
    return np.concatenate([np.zeros(p + 1), inner, np.ones(p + 1)])


@pytest.mark.parametrize("seed", range(4))
def test_first_derivative_rows_are_a23s(seed):
    rng = np.random.default_rng(900 + seed)
    for _ in range(40):
        p = int(rng.integers(2, 8))
        kn = _clamped(rng, p)
        left, width, _ = space.span_table(kn, p)
        t = (left[:, None] + width[:, None] * space._gauss(p)[None]).ravel()
        d, first = space.first_derivative_rows(kn, p, t)
        span = basis.find_span(kn, p, t, kn.size - p - 1)
        ref = basis.basis_derivatives(kn, p, span, t, 1)[:, 1]
        assert np.array_equal(first, span[:, None] - p + np.arange(p + 1))
        assert np.abs(d - ref).max() <= 1e-14 * np.abs(ref).max()


def test_fairing_rows_of_both_paths_agree():
    """Order 1 (compiled, eq. 2.9) and A2.3 on a periodic space with multiple knots."""
    rng = np.random.default_rng(7)
    brk = np.sort(np.concatenate([[0.0], rng.uniform(0.01, 0.99, 9)]))
    knots = space.periodic_knots(brk, rng.integers(1, 6, brk.size), 6)
    space.forget()
    F, cols = space.fairing_rows(knots, 6, 1)
    left, width, _ = space.span_table(knots, 6)
    t = (left[:, None] + width[:, None] * space._gauss(6)[None]).ravel()
    span = basis.find_span(knots, 6, t, space.n_ctrl(knots, 6) + 6)
    d = basis.basis_derivatives(knots, 6, span, t, 1)[:, 1]
    w = np.sqrt((width[:, None] * np.polynomial.legendre.leggauss(6)[1][None] / 2).ravel())
    assert np.array_equal(cols, (span[:, None] - 6 + np.arange(7)) % space.n_ctrl(knots, 6))
    assert np.abs(F - d * w[:, None]).max() <= 1e-14 * np.abs(F).max()
    # and the Gram matrices are those of these rows
    G = space.fairing_gram(knots, 6, 1)
    Fs = F.reshape(-1, 6, 7)
    assert np.allclose(G, np.matmul(Fs.transpose(0, 2, 1), Fs), rtol=0, atol=1e-13 * np.abs(G).max())


def test_a_fill_does_not_reuse_an_earlier_fills_rows():
    """Poison the rows kept by a first fill (same keys, NaN values): a second fill of
    the same hole must compute its own and give the first fill's surface bit for bit."""
    hole = ellipsoid_ngon(4)
    fill = get("polar")
    first = fill(hole)[0][0].cpw.copy()
    assert space._FAIR_CACHE.get("key") is not None          # the ellipsoid cap is faired
    for cache, item in ((space._FAIR_CACHE, "rows"), (space._BASIS_CACHE, "value")):
        if cache.get(item) is not None:
            cache[item] = tuple(np.full_like(a, np.nan) if a.dtype.kind == "f" else a
                                for a in cache[item])
    if space._FAIR_CACHE.get("gram") is not None:
        space._FAIR_CACHE["gram"] = np.full_like(space._FAIR_CACHE["gram"], np.nan)
    again = fill(hole)[0][0].cpw
    assert np.array_equal(again, first)
    space.forget()
    assert not space._FAIR_CACHE and not space._BASIS_CACHE
