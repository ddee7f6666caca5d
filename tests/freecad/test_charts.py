"""bench/charts.py: the pole-curvature data behind Shi Fig. 7, the PNG, the RESULTS links."""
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

import charts  # noqa: E402


def test_ring_curvature_before_and_after_reform():
    from freecad_polarfill.methods.polar.reform import reform_polar_g2
    before = charts.non_g2_polar()
    after, rep = reform_polar_g2(before)
    _, kb = charts.ring_curvature(before)
    _, ka = charts.ring_curvature(after)
    spread_b, spread_a = np.ptp(kb, axis=1), np.ptp(ka, axis=1)
    # not G2: K depends on the direction however close to the pole
    assert spread_b.min() > 0.1
    # G2 after reformation: the spread shrinks linearly with v (rings 1e-1, 1e-2, 1e-3)
    assert spread_a[0] > spread_a[1] > spread_a[2] and spread_a[2] < 1e-3
    k_pole = rep["L"] * rep["R"] - rep["M"] ** 2
    assert np.abs(ka[-1] - k_pole).max() < 1e-3


def test_pole_chart_png_and_links(tmp_path):
    plt = charts.pyplot()
    if plt is None:
        pytest.skip("matplotlib not installed (bench only)")
    png = tmp_path / "img" / "pole_curvature.png"
    png.parent.mkdir()
    spread = charts.pole_curvature_chart(plt, str(png))
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20000
    assert min(spread["before"]) > 0.1 and max(spread["after"][1:]) < 1e-2
    md = tmp_path / "RESULTS.md"
    text = charts.link_section([str(png), str(tmp_path / "img" / "edge_curvature_box_corner.png")],
                               str(md))
    assert "- [pole_curvature](img/pole_curvature.png): Gaussian curvature" in text
    assert "(img/edge_curvature_box_corner.png)" in text and text.endswith("(box_corner)\n")
