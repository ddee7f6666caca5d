"""HeightField.offsets: the height field's signed distances alone, as quadric.follow
reports after its step (the same figure as HeightField.distance to rounding)."""
import numpy as np
import pytest

from freecad_polarfill.methods.polar import pole_height, quadric


def _random_field(rng, deg):
    ex = pole_height._exponents(deg)
    X0, Y0, N0 = np.linalg.qr(rng.normal(size=(3, 3)))[0].T
    return pole_height.HeightField(rng.normal(size=3), X0, Y0, N0, 1.7,
                                   rng.normal(size=len(ex)), (0.0, 0.0), 5.0)


@pytest.mark.parametrize("deg, seed", [(2, 0), (4, 1), (6, 2), (6, 3), (7, 4)])
def test_offsets_are_the_distances_to_rounding(deg, seed):
    rng = np.random.default_rng(seed)
    field = _random_field(rng, deg)
    P = field.c + rng.uniform(-1.5, 1.5, size=(41, 5, 3))
    d, _ = field.distance(P, normals=False)
    o = field.offsets(P)
    # the defining formula, term by term: rho (z - F) / sqrt(1 + |grad F|^2)
    q = field.local(P).reshape(-1, 3)
    F, Fx, Fy = (pole_height._monomials(q[:, 0], q[:, 1], field.ex, *e) @ field.coef
                 for e in ((0, 0), (1, 0), (0, 1)))
    want = field.rho * (q[:, 2] - F) / np.sqrt(1 + Fx ** 2 + Fy ** 2)
    scale = np.abs(d).max()
    assert o.shape == (41, 5)
    assert np.abs(o - d).max() <= 1e-13 * scale
    assert np.abs(o.ravel() - want).max() <= 1e-12 * scale
    assert field.offsets(P[3, 2]).shape == () and abs(field.offsets(P[3, 2]) - d[3, 2]) <= 1e-13 * scale


def test_follow_reports_the_height_field_distance_after_its_step(monkeypatch):
    """follow's figure after the step (a height field: HeightField.offsets at the moved
    samples) is the fresh distance of the returned rows at the same samples, to rounding."""
    from math import comb
    from freecad_polarfill.methods.polar import space
    rng = np.random.default_rng(7)
    ex = pole_height._exponents(6)
    coef = np.zeros(len(ex))
    # a gentle saddle with small cubic and quartic terms over the unit disc (scaled units)
    for (i, j), c in {(2, 0): 0.3, (0, 2): -0.2, (3, 0): 0.05, (1, 2): -0.04, (2, 2): 0.02}.items():
        coef[np.flatnonzero((ex[:, 0] == i) & (ex[:, 1] == j))[0]] = c
    field = pole_height.HeightField(np.zeros(3), np.eye(3)[0], np.eye(3)[1], np.eye(3)[2], 1.0,
                                    coef, (0.0, 0.0), 2.0)
    m = 12
    knots = np.arange(-6, m + 7) / m
    t = np.arange(m) / m * 2 * np.pi
    ring = np.c_[np.cos(t), np.sin(t)] + 0.01 * rng.normal(size=(m, 2))
    rows = np.zeros((m, 7, 4))
    rows[..., 3] = 1.0
    s = np.linspace(0, 1, 7)
    xy = s[None, :, None] * ring[:, None, :]                          # radial lines
    rows[..., :2] = xy
    Fv = field.partials(xy[..., 0].ravel(), xy[..., 1].ravel(), 0)[0].reshape(m, 7)
    rows[..., 2] = Fv + 0.02 * s * (1 - s) * 4                      # off the graph inside
    out, before, after = quadric.follow(rows, field, knots)
    assert out.shape[1] == 9 and after < before
    tt = space.sample_params(knots, 6, quadric.FOLLOW_PER_SPAN)
    B, cols = space.design_rows(knots, 6, tt)
    v = quadric.FOLLOW_V
    Bv = np.array([comb(8, i) * v ** i * (1 - v) ** (8 - i) for i in range(9)]).T
    P = np.einsum("kj,kjrd->krd", B, np.einsum("ri,mid->mrd", Bv, out[..., :3])[cols])
    fresh = float(np.abs(field.distance(P, normals=False)[0]).max())
    print("before", before, "after", after, "fresh", fresh)
    assert abs(after - fresh) <= 1e-12 * fresh
