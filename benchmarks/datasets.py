"""Data the benchmarks share: the real DEM, Franke's function, GMT's ``surface`` as a peer."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile

import numpy as np

#: Metres per degree of latitude (the DEM's steps are in degrees).
M_PER_DEG = 111_320.0


def dem():
    """x (rows, m), y (columns, m), elevation (m) of matplotlib's sample ``jacksboro_fault_dem`` (344 × 403)."""
    from matplotlib import cbook

    d = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = d["elevation"].astype(float)
    lat = np.radians(0.5 * (float(d["ymin"]) + float(d["ymax"])))
    hx = float(d["dy"]) * M_PER_DEG  # rows run along latitude
    hy = float(d["dx"]) * M_PER_DEG * np.cos(lat)  # columns along longitude
    return np.arange(z.shape[0]) * hx, np.arange(z.shape[1]) * hy, z


def franke(x, y):
    return (
        0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
        + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
        + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
        - 0.2 * np.exp(-((9 * x - 4) ** 2) - (9 * y - 7) ** 2)
    )


def have_gmt() -> bool:
    return shutil.which("gmt") is not None


def gmt_surface(xp, yp, zp, x, y, tension: float = 0.0) -> np.ndarray:
    """GMT ``surface`` (minimum curvature with ``tension``) through the points, on the grid ``x × y``
    (evenly spaced), as an array ``(len(x), len(y))``."""
    hx, hy = x[1] - x[0], y[1] - y[0]
    with tempfile.TemporaryDirectory() as tmp:
        src, out = os.path.join(tmp, "in.xyz"), os.path.join(tmp, "out.nc")
        np.savetxt(src, np.c_[xp, yp, zp], fmt="%.10g")
        region = f"-R{x[0]:.10g}/{x[-1]:.10g}/{y[0]:.10g}/{y[-1]:.10g}"
        subprocess.run(
            ["gmt", "surface", src, region, f"-I{hx:.10g}/{hy:.10g}", f"-G{out}", f"-T{tension:g}", "-V0"],
            check=True,
            capture_output=True,
        )
        text = subprocess.run(["gmt", "grd2xyz", out], check=True, capture_output=True, text=True).stdout
    xyz = np.loadtxt(text.splitlines())
    grid = np.full((len(x), len(y)), np.nan)
    i = np.rint((xyz[:, 0] - x[0]) / hx).astype(int)
    j = np.rint((xyz[:, 1] - y[0]) / hy).astype(int)
    ok = (i >= 0) & (i < len(x)) & (j >= 0) & (j < len(y))
    grid[i[ok], j[ok]] = xyz[ok, 2]
    return grid


def rms(a) -> float:
    a = np.asarray(a, dtype=float)
    return float(np.sqrt(np.mean(a[np.isfinite(a)] ** 2)))
