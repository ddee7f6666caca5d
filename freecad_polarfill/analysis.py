"""Continuity metrics on kernel objects (G0, G1, G2, pole, weights): the public names.

No FreeCAD here; :mod:`freecad_polarfill.freecad.metrics` applies the same
definitions (DESIGN.md "Quality metrics") to Part faces and reuses the maths.
One concept a module:

* :mod:`.analysis_geometry` -- normals, normal curvature, angles, ``g2_rel``
  on derivative arrays;
* :mod:`.analysis_project` -- closest points on a surface (start grid,
  Gauss-Newton, projected Newton);
* :mod:`.analysis_pole` -- pole detection and the curvature spread on rings
  around it, minimum weight;
* :mod:`.analysis_boundary` -- G0/G1/G2 of a surface side against a
  neighbour's jets.

Every name below stays importable from here (``analysis.pole_spread`` ...).
"""
from .analysis_boundary import boundary_deviation  # noqa: F401
from .analysis_geometry import (angle_deg, curvatures, g2_relative, jacobian_ratio,  # noqa: F401
                                nanmax, net_points, net_size, normal_curvature, partials,
                                rowdot, unit_normal)
from .analysis_pole import (POLE_RINGS, SIDES, check_side, find_pole, min_weight,  # noqa: F401
                            pole_side, pole_spread, ring_parameters, ring_spread, rings_around,
                            side_row, translated)
from .analysis_project import (NEWTON_ITERATIONS, NEWTON_MAX_STEP,  # noqa: F401
                               PROJECT_ITERATIONS, closed_directions, closest_points,
                               grid_start, parameter_box, partial_scale, project)

# former private names, kept for callers that reached in
_partials, _cart, _size, _box, _nanmax = partials, net_points, net_size, parameter_box, nanmax
