"""Fill methods on kernel objects only (no FreeCAD).

Each method is a function ``fill(hole, **options) -> (surfaces, report)`` with
``hole`` a :class:`freecad_polarfill.hole.Hole`, ``surfaces`` a list of
:class:`freecad_polarfill.nurbs.Surface` and ``report`` a dict of the method's
own figures (degrees, control points, residuals, ...).
"""
from ..errors import PolarFillError

METHODS = ("polar", "coons", "piegl")


def get(method):
    """The fill function of a method name ('polar', 'coons' or 'piegl')."""
    if method == "polar":
        from .polar.fill import fill
        return fill
    if method == "coons":
        from .coons.fill import fill
        return fill
    if method == "piegl":
        from .coons.fill import fill_piegl
        return fill_piegl
    raise PolarFillError(f"unknown method {method!r}; use one of {', '.join(METHODS)}")
