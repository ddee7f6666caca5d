"""Pure numpy/scipy NURBS kernel (no FreeCAD).

Public names (tests outside the project rely on them): ``Curve``, ``Surface``,
``product``, ``make_compatible``.
"""
from .curve import Curve  # noqa: F401
from .surface import Surface  # noqa: F401
from .product import product  # noqa: F401
from .compat import make_compatible  # noqa: F401
