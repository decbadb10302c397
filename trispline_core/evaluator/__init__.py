"""The spline object: TriSpline (evaluation, exact polynomials), its kernels, and its geometry for CAD."""
