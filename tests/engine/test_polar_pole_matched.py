"""A cap that follows a height field gets its fourth-order pole term from the field.

``quadric.follow`` on a :class:`pole_height.HeightField` first moves the normal parts
of radial rows 3 and 4 so that the radial curves lie on the field to order v^4 at the
pole (:func:`pole_height.match_pole`): the cap's quartic term is then the field's, a
quartic form by construction, whatever the tangential part of S_vvv is.  So the
quartic correction of :mod:`quartic` (fitted before, against the z4 that match_pole
then replaces) leaves no trace in the pole figures or the distance from the field:
the fill may skip it on such caps (3-8 ms of the bench's saddle and bumpy holes).
"""
import numpy as np
import pytest

from freecad_polarfill.analysis_pole import pole_spread
from freecad_polarfill.methods import get

from polar_cases import edge_metrics
from test_polar_pole_height import _graph_distance, graph_hole


@pytest.mark.parametrize("n", [4, 6])
def test_quartic_correction_leaves_no_trace_on_a_matched_pole(n):
    hole = graph_hole(n)
    caps = [get("polar")(hole, pole_quartic=q) for q in (True, False)]
    (S1,), rep1 = caps[0]
    (S0,), rep0 = caps[1]
    assert rep1["pole_model"] == rep0["pole_model"] == "height"
    assert rep1["degrees"] == rep0["degrees"] == (6, 8)
    sp1, sp0 = (pole_spread(S, "v0")["spread_rel"] for S in (S1, S0))
    print(n, "pole spread with / without the correction", sp1, sp0,
          "residual", rep1["pole_quartic_residual"])
    for r in (1e-2, 1e-3, 1e-4):                    # the field's O(v) spread, both ways
        assert abs(sp1[r] - sp0[r]) <= 0.01 * sp0[r]
    assert sp0[1e-4] <= 1e-3 and sp0[1e-4] < sp0[1e-3] < sp0[1e-2]
    d1, d0 = _graph_distance(S1), _graph_distance(S0)
    assert abs(d1 - d0) <= 0.01 * d0 and d0 < 1e-3 * hole.size()
    # boundary rows untouched by either: the same edge figures
    e1, e0 = (np.array(edge_metrics(S, hole, rep["pole"], trim=0.01)) for S, rep in
              ((S1, rep1), (S0, rep0)))
    assert np.allclose(e1, e0, rtol=1e-6, atol=1e-12)
    assert S0.weights.min() > 0
