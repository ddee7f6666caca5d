"""The joined boundary data B_o, B_v, B_vv do not depend on the jets' transversal parameterisation.

join.Boundary moves the free B_v to the corner vectors by components along
``n x T`` and ``T`` that are linear in t: B_v is then a function of the point,
the normal and the edge direction alone (where a neighbour is smooth across a
knot of its jets, so is B_v).  A correction of the coefficients (mu, lambda)
of ``-mu D + lambda C'`` linear in t instead depends on the length of D along
the side: on this hole it moved B_v by 12 % of its size when D was rescaled by
a factor varying along the side (main a7a9a68).
"""
import numpy as np
import pytest

from freecad_polarfill.hole import Hole, Side
from freecad_polarfill.methods.polar.join import Boundary

from polar_cases import interp


def _paraboloid_hole(n, a=0.08, b=0.03, radius=3.0, bend=0.02, sigma=None):
    """n-gon hole in ``z = a x^2 + b y^2`` (scale.paraboloid_hole's jets, in closed form),
    side k's neighbour bent by ``bend k d_k^2`` (d_k the distance to the side's line: the
    same points and normals along the side, another curvature across it), so that the
    corners' B_v leave the free direction.

    Neighbour ``S(t, s) = F(p(t) + s sigma(t) nu)``, ``F(x, y) = (x, y, f)``, p the planar
    side, nu its inward unit normal: ``D = sigma (nu, grad f . nu)``,
    ``E = sigma^2 (0, 0, nu^T Hess f nu + 2 bend k)``; ``sigma`` rescales the transversal parameter
    along the side (the same surface, tangent planes and second fundamental forms).
    """
    ang = 0.3 + 2 * np.pi * np.arange(n) / n
    verts = radius * np.c_[np.cos(ang), np.sin(ang)]
    s = (lambda t: np.ones_like(t)) if sigma is None else sigma
    sides = []
    for k in range(n):
        A, B = verts[k], verts[(k + 1) % n]
        tan = (B - A) / np.linalg.norm(B - A)
        nu = np.array([-tan[1], tan[0]])                    # inward: the loop turns left

        def p(t, A=A, B=B):
            return A + t[:, None] * (B - A)

        def C(t, p=p):
            x, y = p(t).T
            return np.c_[x, y, a * x * x + b * y * y]

        def D(t, p=p, nu=nu):
            x, y = p(t).T
            return s(t)[:, None] * np.c_[np.tile(nu, (t.size, 1)), 2 * a * x * nu[0] + 2 * b * y * nu[1]]

        def E(t, nu=nu, k=k):
            e = 2 * a * nu[0] ** 2 + 2 * b * nu[1] ** 2 + 2 * bend * k
            return (s(t) ** 2)[:, None] * np.c_[np.zeros((t.size, 2)), np.full(t.size, e)]
        sides.append(Side(interp(C), interp(D), interp(E), name=f"side{k}", exact=False))
    return Hole(sides)


@pytest.mark.parametrize("n", [3, 5])
def test_boundary_data_do_not_depend_on_the_transversal_speed(n):
    rng = np.random.default_rng(7)
    a, b = rng.uniform(0.3, 0.8, 2)
    plain = _paraboloid_hole(n)
    scaled = _paraboloid_hole(n, sigma=lambda t: 1.0 + a * t + b * t * t)
    O = np.array([0.1, -0.05, 0.0])                    # near the paraboloid's vertex
    u = np.sort(rng.uniform(0, 1, 400))
    d0, d1 = Boundary(plain, O)(u), Boundary(scaled, O)(u)      # (3, k, 3) each
    for q, name in enumerate(("B_o", "B_v", "B_vv")):
        scale = np.abs(d0[q]).max()
        assert np.abs(d1[q] - d0[q]).max() <= 1e-9 * scale, name
    # the corners move B_v off the free direction (the move is what the test is about)
    assert max(abs(c["direction_deg"]) for c in Boundary(plain, O).corners) > 1.0
    # the rescaled D really is another parameterisation: its length varies along every side
    t = np.linspace(0, 1, 5)
    ratio = np.linalg.norm(scaled.sides[0].D(t), axis=1) / np.linalg.norm(plain.sides[0].D(t), axis=1)
    assert ratio.max() - ratio.min() > 0.3
