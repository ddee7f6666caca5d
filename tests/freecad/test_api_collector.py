"""api.fill_hole pauses Python's cyclic collector while it fills and restores it after."""
import sys
if "/usr/lib/freecad-python3/lib" not in sys.path:
    sys.path.append("/usr/lib/freecad-python3/lib")
import gc  # noqa: E402
import os  # noqa: E402

import pytest  # noqa: E402

Part = pytest.importorskip("Part")

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _hole_shapes import sphere_ngon_shell  # noqa: E402

from freecad_polarfill import api, collector  # noqa: E402
from freecad_polarfill.errors import PolarFillError  # noqa: E402


@pytest.fixture(scope="module")
def hole():
    return api.find_holes(sphere_ngon_shell(4))[0]


@pytest.mark.parametrize("method", ["polar", "coons"])
def test_fill_runs_with_the_collector_paused_and_restores_it(hole, method, monkeypatch):
    seen = []
    real = collector.paused

    def spy():
        seen.append(gc.isenabled())
        return real()
    monkeypatch.setattr(collector, "paused", spy)
    from freecad_polarfill.freecad import convert
    inner = []
    to_part = convert.surface_to_part
    monkeypatch.setattr(convert, "surface_to_part",
                        lambda s: inner.append(gc.isenabled()) or to_part(s))
    r = api.fill_hole(hole, method=method)
    assert seen == [True] and inner and not any(inner)      # converted while paused
    assert gc.isenabled() and r.faces and all(f.isValid() for f in r.faces)


def test_a_failed_fill_restores_the_collector(hole):
    with pytest.raises(PolarFillError):
        api.fill_hole(hole, method="polar", radial_degree=2)
    assert gc.isenabled()
