"""Named tolerances, in one place.

All comparisons in the kernel, the methods and the analysis use these names.
"""

#: Two parameter values closer than this are the same knot.
KNOT_TOL = 1e-12
#: Smallest admissible weight of a rational control point.
MIN_WEIGHT = 1e-14
#: Relative tolerance of exact (symbolic) algorithms, checked by the tests.
EXACT_RTOL = 1e-12
#: Distance under which two points (model units, relative to size) coincide.
POINT_TOL = 1e-9
#: Default tolerance of least-squares fits, relative to the size of the data.
FIT_RTOL = 1e-7
#: Angle (radians) under which two directions are parallel.
ANGLE_TOL = 1e-10
VERTEX_RTOL = 1e-6  #: distance (relative to the hole size) under which two hole vertices are the same
SINGULAR_RTOL = 1e-20  #: |S_u x S_v|^2 / (|S_u|^2 |S_v|^2) under which a surface point is singular (analysis)
PROJECT_RTOL = 1e-12  #: tangential residual (relative to size) under which a closest-point projection has converged (metrics)
DERIVATIVE_RTOL = 1e-9  #: |S_u| (relative to size / parameter span) under which a first partial counts as zero, the normal undefined (metrics)
JACOBIAN_RTOL = 1e-5  #: sigma_min/sigma_max of [S_u S_v] under which a sample is a singular point of the parameterisation (metrics skip it; curvature error ~ eps/ratio^2)
INNER_END_RTOL = 1e-6  #: relative residual of a Coons inner cross derivative's end vector off its tangent 3-space above which the inner curves are degenerate (below: jets' fit error at a joined midpoint, absorbed; G1 cost ~ this angle in radians)
KINK_RTOL = 1e-7  #: jump of the k-th derivative of sampled jets at a pcurve knot (relative to the data) times h^k above which the fit keeps a knot there (freecad/jet_sample.py)
CORNER_JACOBIAN_RTOL = 1e-2  #: at a hole corner sample (an edge end), sigma_min/sigma_max of the fill's [S_u S_v] under which the sample is the fill's singular corner point (metrics skip it: a construction error e in S_uu . n reaches the curvature as e / ratio^2)
EDGE_FOLLOW_RTOL = 6e-8  #: distance (relative to the hole size) of a pcurve's image from the edge's 3D curve above which the fitted jets follow the 3D curve (freecad/jet_sample.py; 0.6 of the G0 bar 1e-7 x size)
