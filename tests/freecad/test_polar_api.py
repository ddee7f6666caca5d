"""API of the polar surfaces: make_polar_surface and reform_polar_g2 on Part objects."""
import sys
if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

Part = pytest.importorskip("Part")
import FreeCAD  # noqa: E402

from freecad_polarfill import api  # noqa: E402
from freecad_polarfill.errors import PolarFillError  # noqa: E402


def test_make_and_reform_polar_surface():
    s = api.make_polar_surface(FreeCAD.Vector(1, 2, 3), FreeCAD.Vector(0, 0, 1), 2.0,
                               0.5, -0.25, direction=FreeCAD.Vector(1, 0, 0))
    assert isinstance(s, Part.BSplineSurface)
    assert s.toShape().isValid()
    p = s.value(0.3, 0.0)
    assert (p - FreeCAD.Vector(1, 2, 3)).Length < 1e-12
    k = s.curvature(0.1, 1e-3, "Max"), s.curvature(0.1, 1e-3, "Min")
    assert np.allclose(sorted(np.abs(k)), [0.25, 0.5], atol=5e-3)
    r = api.reform_polar_g2(s, keep_control_points=True)
    assert r.NbUPoles == s.NbUPoles and r.NbVPoles == s.NbVPoles
    assert (r.value(0.7, 0.5) - s.value(0.7, 0.5)).Length < 1e-9   # already G2: unchanged


def test_bad_input():
    with pytest.raises(PolarFillError):
        api.reform_polar_g2("not a surface")
    with pytest.raises(PolarFillError):
        api.make_polar_surface((0, 0, 0), (0, 0, 1), -1.0, 0.1, 0.1)
