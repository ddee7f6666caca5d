"""The fit's check samples (freecad/jet_fit.py CHECK_SUBSTEPS: 4 of the 6 midpoints of a knot
interval): the error they measure is the fit's error between its samples, within a few
percent of the max over a dense set of parameters, on fitted holes of the bench."""
import sys

if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from scipy.interpolate import BSpline  # noqa: E402

import FreeCAD  # noqa: E402,F401
import Part  # noqa: E402,F401

from freecad_polarfill.freecad import holes, jet_fit, jet_sample, jets  # noqa: E402

import _hole_shapes as hs  # noqa: E402

HOLES = {"ellipsoid": lambda: hs.bench_hole("ellipsoid_hole"),
         "bspline_hexagon": hs.bspline_hexagon_hole,
         "sphere_pentagon": lambda: holes.find_holes(hs.sphere_ngon_shell(5))[0]}


@pytest.mark.parametrize("name", sorted(HOLES))
def test_check_error_is_the_dense_error(name, monkeypatch):
    """Per side and jet (C, D, E): the fit's check error is at most the max error over 4001
    parameters and at least 1 / 1.3 of it (measured 1.0-1.23 on the bench holes), and each
    side met its tolerance by the dense measure too (ratio < 1)."""
    got = hs.record_fit_sides(monkeypatch, jets)
    jets.engine_hole(HOLES[name]())
    x = np.linspace(0.0, 1.0, 4001)
    for sm, (kn, coef, err) in zip(got["samplers"], got["fits"]):
        y = jet_sample._sample_sides([sm], [x])[0]
        tol = jet_fit._batch_tolerances([y], jets.FIT_RTOL)[0]
        dense = np.sqrt(((BSpline(kn, coef, jets.FIT_DEGREE)(x) - y).reshape(-1, 3, 3) ** 2)
                        .sum(axis=2)).max(axis=0)
        big = dense > 1e-6 * tol                    # not at round-off
        assert (err <= dense * (1 + 1e-9) + 1e-300)[big].all(), (name, err, dense)
        assert (err >= dense / 1.3)[big].all(), (name, err, dense)
        assert (dense < tol).all(), (name, dense / tol)
