"""Polar G2 caps (Shi et al. 2013, "Polar NURBS surface with curvature continuity").

Modules (one concept each):

* ``space``      periodic spline spaces: knots, collocation, exact change of basis, fits
* ``conditions`` Condition 1 (G1) and Condition 2 (G2, eq. 5 / 9) at the pole (§4)
* ``construct``  a G2 polar surface from pole, frame, alpha, beta, L, M, R (§5)
* ``reform``     reform a polar surface to G2 at its pole (§6), two strategies
* ``taylor``     piecewise Taylor form of the jets: fast repeated evaluation, all sides at once
* ``join``       boundary jets -> periodic B_o, B_v, B_vv (SYSP11 + DESIGN.md corners)
* ``breaks``     where the boundary data need u-knots (corners, blend ends, jet knots)
* ``hermite``    radial Hermite interpolation of pole and boundary data
* ``quartic``    the pole's fourth-order term made a quartic form (ring curvature ~ v^3)
* ``fill``       hole filling ``fill(hole, **options) -> (surfaces, report)`` (§7)
"""
