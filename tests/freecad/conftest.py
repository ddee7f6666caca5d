"""FreeCAD tests: put FreeCAD's Python modules on ``sys.path``.

The folder holding ``FreeCAD.so`` is taken from the Debian package
(``dpkg -L libfreecad-python3-0.20``), else from a glob over the usual
install places, else ``/usr/lib/freecad-python3/lib``.
"""
import glob
import os
import subprocess
import sys

DEFAULT_LIB = "/usr/lib/freecad-python3/lib"


def freecad_lib():
    """The folder that holds FreeCAD.so (str)."""
    try:
        out = subprocess.run(["dpkg", "-L", "libfreecad-python3-0.20"], capture_output=True,
                             text=True, timeout=30).stdout
        hits = [line for line in out.splitlines() if line.endswith("/FreeCAD.so")]
    except (OSError, subprocess.SubprocessError):
        hits = []
    hits += glob.glob("/usr/lib/freecad*/lib/FreeCAD.so") + glob.glob("/usr/local/lib/freecad*/lib/FreeCAD.so")
    return os.path.dirname(hits[0]) if hits else DEFAULT_LIB


_LIB = freecad_lib()
if _LIB not in sys.path:
    sys.path.append(_LIB)

import FreeCAD  # noqa: E402,F401  (fail early with a clear ImportError)
import Part  # noqa: E402,F401
