"""Pure numpy/scipy NURBS kernel (no FreeCAD).

Public names (tests outside the project rely on them): ``Curve``, ``Surface``,
``product``, ``make_compatible``.
"""
from .curve import Curve  # noqa: F401
