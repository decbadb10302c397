"""The spline object: TriSpline (fitting entry point, evaluation, exact polynomials) and its kernels."""
