"""Engine tests run without FreeCAD: the kernel and methods must not need it.

Any FreeCAD folder is removed from ``sys.path`` and ``import FreeCAD`` must
then fail; otherwise collection stops with a message.  (When pytest is run on
``tests/`` as a whole and a FreeCAD test module was imported first, FreeCAD is
already loaded; then the check is skipped with a warning, and
``test_layering.py`` still checks the import graph in a clean subprocess.)
"""
import os
import sys
import warnings

import pytest


def _is_freecad_path(p):
    """True for a sys.path entry that provides FreeCAD's modules."""
    p = str(p)
    if os.path.exists(os.path.join(p, "FreeCAD.so")) or os.path.exists(os.path.join(p, "FreeCAD.pyd")):
        return True
    low = p.lower()
    return "freecad" in low and ("/lib" in low or "/mod" in low) and "polarfill" not in low


if "FreeCAD" in sys.modules:
    warnings.warn("FreeCAD was imported before the engine tests; run "
                  "`python3 -m pytest tests/engine` on its own for the no-FreeCAD check")
else:
    sys.path[:] = [p for p in sys.path if not _is_freecad_path(p)]
    try:
        import FreeCAD  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.exit("tests/engine: `import FreeCAD` succeeded after removing FreeCAD paths "
                    f"from sys.path (found at {sys.modules['FreeCAD'].__file__}); "
                    "engine tests must run without FreeCAD: unset PYTHONPATH", returncode=3)
