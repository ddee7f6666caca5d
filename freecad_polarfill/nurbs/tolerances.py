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
SINGULAR_TWIST_SHARE = 0.5  #: at a flat (singular) Coons patch corner, share of the twist budget above which the averaged twist's limit deviation is balanced between the two edges (methods/coons/twist.balance_singular), and above which the balanced one's marks the corner data incompatible: the twist is then imposed on a stretch SINGULAR_TWIST_STRETCH long and its deviation reported (twist_unmet)
SINGULAR_TWIST_STRETCH = 1e-3  #: parameter length (on a half, corner at 0, side midpoint at 1) of the stretch next to an incompatible flat corner where the Coons twist compatibility is left unmet (reported)
KINK_PLANE_DEG = 45.0  #: at a nearly flat hole corner, angle (degrees) between the plane of the two edge tangents (a Coons patch corner's tangent plane) and a neighbour's tangent plane above which the corner is a kink and its sides are joined across it (methods/coons/merge.kink_flags)
KINK_MIN_SINE = 0.1  #: smallest sine between a kink's crease direction (in both tangent planes) and either edge tangent for the crease join (methods/coons/merge.crease_join)
KINK_TURN_DEG = 20.0  #: largest turn (degrees) of the boundary's tangent at a hole corner for it to count as a kink (nearly flat; methods/coons/merge.kink_flags)
PLANE_DEGENERATE_SINE = 1e-8  #: sine between an edge tangent and a Coons cross derivative under which their plane is undefined (the flat corner itself) and the twist compatibility's angle check skips the sample (methods/coons/compat.angles)
FLAT_CREASE_DEG = 1e-2  #: at a flat hole corner, angle (degrees) between the two neighbours' normals above which it is creased and joined before the other flat corners (methods/coons/merge.join_flat; fitted jets of one surface at a seam agree within 1e-3)
PROMISE_G0_RTOL = 1e-7  #: G0 (relative to the hole size) every fill promises on every edge (issue 4; promises.unmet reports an edge above it)
PROMISE_G1_POLAR_DEG = 2e-3  #: G1 (degrees) a polar cap promises on every edge (issue 4); the Coons methods promise their angular_tolerance
PROMISE_G2_REL = 1e-3  #: relative cross-boundary normal curvature difference a G2 polar cap promises on every edge, and the corner curvature mismatch above which its blend is reported (issue 4)
PROMISE_POLE_SPREAD = 1e-3  #: relative spread of K and H on the ring 1e-4 around a polar pole that a cap promises (issue 4)
PROMISE_FOLD_DEG = 90.0  #: turn (degrees) of a fill's normal between neighbouring interior samples (freecad/metrics_faces.fold_angle) above which the face folds (its Jacobian changes sign) and promises.unmet reports it
CORNER_STALL_RTOL = 1e-9  #: |B_o'| at a u-break of a polar cap's boundary row (relative to its largest value at the breaks) under which the break is a hole corner where the boundary stalls (methods/polar/hermite.hold_corner_slopes; the bench corners read 1e-12 .. 1e-14, a side's interior break 1e-2 or more)
