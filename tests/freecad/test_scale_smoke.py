"""Smoke test of the scale study (bench/scale.py): synthetic holes, exponents, the table."""
import os
import sys

_LIB = "/usr/lib/freecad-python3/lib"
if _LIB not in sys.path:
    sys.path.append(_LIB)
_BENCH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                      "bench")
if _BENCH not in sys.path:
    sys.path.insert(0, _BENCH)

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import scale  # noqa: E402


@pytest.mark.parametrize("sides, ctrl", [(3, 10), (7, 40)])
def test_paraboloid_hole_jets(sides, ctrl):
    hole = scale.paraboloid_hole(sides, ctrl)
    a, b = scale.PARABOLOID
    assert hole.n == sides
    assert max(c.gap for c in hole.corners()) < 1e-12
    t = np.linspace(0, 1, 57)
    for s in hole.sides:
        assert s.C.n_ctrl == s.D.n_ctrl == s.E.n_ctrl == ctrl
        c, d, e = (x[:, 0] for x in s.jet(t, 0))
        x, y, z = c.T
        tol = 2e-3 if ctrl == 10 else 2e-5         # cubic interpolation error, O(h^4)
        assert np.abs(z - (a * x * x + b * y * y)).max() < tol
        n = np.c_[-2 * a * x, -2 * b * y, np.ones_like(x)]
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        assert np.abs(np.einsum("ij,ij->i", d, n)).max() < 10 * tol     # D tangent
        # hole.py orientation: C' x D along the upward normal
        assert (np.einsum("ij,ij->i", s.normal(t), n) > 0.99).all()
        # E . n = II(D, D) of the graph: (D_xy^T Hess D_xy) / sqrt(1 + |grad f|^2)
        ii = (2 * a * d[:, 0] ** 2 + 2 * b * d[:, 1] ** 2) * n[:, 2]
        assert np.abs(np.einsum("ij,ij->i", e, n) - ii).max() < 10 * tol


def test_growth_exponent():
    x = np.array([3.0, 6.0, 12.0])
    assert scale.growth_exponent(x, 2.5 * x ** 1.5) == pytest.approx(1.5, abs=1e-12)
    assert np.isnan(scale.growth_exponent([3.0], [1.0]))
    assert np.isnan(scale.growth_exponent([4.0, 4.0], [1.0, 2.0]))


def test_tiny_study_table_and_exponents(tmp_path):
    rows = scale.study([3, 4], [10, 20], ["polar"], repeat=1)
    assert [(r["sides"], r["ctrl"]) for r in rows] == [(3, 10), (3, 20), (4, 10), (4, 20)]
    assert all(r["error"] == "" and r["seconds"] > 0 and r["peak_mib"] > 0.01 for r in rows)
    exps = scale.exponents(rows)["polar"]
    assert (exps["at_ctrl"], exps["at_sides"]) == (20, 4)
    assert all(np.isfinite(exps[k]) for k in ("time_vs_sides", "mem_vs_sides", "time_vs_ctrl"))
    # more sides, more memory: the cap's u-direction carries every side
    assert exps["mem_vs_sides"] > 0
    text = scale.format_report(rows, {"polar": exps}, "## header")
    assert text.startswith("## header") and text.count("\n| polar | ") == 5
    out = tmp_path / "SCALE.md"
    assert scale.main(["--sides", "3", "--ctrl", "10", "--methods", "polar", "--repeat", "1",
                       "--out", str(out)]) == 0
    assert "| polar | 3 | 10 | " in out.read_text()
