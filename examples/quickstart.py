"""Quickstart: interpolate grid data with a C¹ triangular spline and evaluate it (no CAD).

Run:  python examples/quickstart.py [OUTDIR]

Writes OUTDIR/quickstart.csv (default ``./out``): a fine resampling of the
surface with its value and gradient, and prints what the spline reproduces.
"""

import sys
from pathlib import Path

import numpy as np

from trispline_core import TriSpline


def main(outdir: Path) -> None:
    # --- the three lines -------------------------------------------------------
    x = np.linspace(0.0, 2.0, 21)  # 21 nodes along x (20 cells)
    y = np.linspace(0.0, 1.0, 11)  # 11 nodes along y (10 cells)
    z = np.sin(np.pi * x[:, None]) * np.cos(np.pi * y[None, :])  # z[i, j] = f(x[i], y[j])
    s = TriSpline(x, y, z)
    print(s)

    # --- evaluation: values and derivatives --------------------------------------
    xq, yq = 0.37, 0.61
    exact = np.sin(np.pi * xq) * np.cos(np.pi * yq)
    print(f"S({xq}, {yq})       = {float(s(xq, yq)):+.6f}   (f = {exact:+.6f})")
    print(
        f"dS/dx               = {float(s(xq, yq, nu=(1, 0))):+.6f}   "
        f"(f_x = {np.pi * np.cos(np.pi * xq) * np.cos(np.pi * yq):+.6f})"
    )
    print(
        f"dS/dy               = {float(s(xq, yq, nu=(0, 1))):+.6f}   "
        f"(f_y = {-np.pi * np.sin(np.pi * xq) * np.sin(np.pi * yq):+.6f})"
    )
    print(
        f"d2S/dxdy            = {float(s(xq, yq, nu=(1, 1))):+.6f}   "
        f"(f_xy = {-(np.pi**2) * np.cos(np.pi * xq) * np.sin(np.pi * yq):+.6f})"
    )

    # the spline interpolates the data at every node
    print(f"max |S - z| at the nodes: {np.abs(s.grid(x, y) - z).max():.1e}")

    # on a fine grid, values and gradient in one pass
    xf = np.linspace(0.0, 2.0, 81)
    yf = np.linspace(0.0, 1.0, 41)
    X, Y = np.meshgrid(xf, yf, indexing="ij")
    value, sx, sy = s.value_and_gradient(X, Y)
    err = np.abs(value - np.sin(np.pi * X) * np.cos(np.pi * Y)).max()
    print(f"max |S - f| on an 81x41 grid: {err:.1e}")
    print(f"integral of S over the grid: {s.integral():+.3e} (exact 0)")

    outdir.mkdir(parents=True, exist_ok=True)
    path = outdir / "quickstart.csv"
    table = np.column_stack([X.ravel(), Y.ravel(), value.ravel(), sx.ravel(), sy.ravel()])
    np.savetxt(path, table, delimiter=",", header="x,y,S,dS_dx,dS_dy", comments="", fmt="%.9g")
    print(f"wrote {path} ({len(table)} rows)")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out"))
