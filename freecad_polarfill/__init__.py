"""PolarFill: n-sided hole filling with polar G2 caps and rational Coons patches.

Layering: ``gui -> freecad adapter / api -> methods -> nurbs``.  Importing this
package (and :mod:`freecad_polarfill.nurbs`, :mod:`freecad_polarfill.methods`)
never imports FreeCAD.
"""
from .errors import PolarFillError  # noqa: F401

__version__ = "0.1.0"
