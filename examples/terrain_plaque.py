"""A terrain relief plaque with four counterbored mounting holes (CadQuery), to STEP and STL.

Run:  python examples/terrain_plaque.py [OUTDIR]

A synthetic terrain (a few Gaussian hills and a little fine-grained roughness)
on a 36 × 24 cell grid becomes an exact C¹ spline solid (1 728 trimmed Bézier
faces) on a flat base; CadQuery drills the holes.  Writes
OUTDIR/terrain_plaque.step and OUTDIR/terrain_plaque.stl (default ``./out``).
"""

import sys
import time
from pathlib import Path

import cadquery as cq
import numpy as np
import trispline_cad  # noqa: F401  (registers cq.Workplane.trispline)
from scipy.ndimage import gaussian_filter
from trispline_cad import TriSpline, export

LENGTH, WIDTH = 120.0, 80.0  # plaque footprint [mm]
MARGIN_HEIGHT = 6.0  # terrain height at the flat margin [mm]
HOLE_INSET = 8.0  # hole centres from the plaque edges [mm]

# (x, y, width, height) of the hills [mm]
HILLS = [(-25.0, 10.0, 14.0, 9.0), (15.0, -8.0, 18.0, 7.0), (30.0, 18.0, 10.0, 5.0), (-5.0, -20.0, 9.0, 4.0)]


def terrain(seed: int = 7):
    """Grid and heights: hills + roughness, fading to a flat margin at the edges."""
    x = np.linspace(-LENGTH / 2, LENGTH / 2, 37)
    y = np.linspace(-WIDTH / 2, WIDTH / 2, 25)
    X, Y = np.meshgrid(x, y, indexing="ij")
    hills = sum(h * np.exp(-((X - cx) ** 2 + (Y - cy) ** 2) / (2 * w**2)) for cx, cy, w, h in HILLS)
    # roughness: correlated over about a cell (white noise would make any
    # interpolant ring), 0.15 mm rms, faded out towards the margin
    rng = np.random.default_rng(seed)
    rough = gaussian_filter(rng.normal(size=X.shape), 1.0)
    rough *= 0.15 / rough.std()
    fade = (np.sin(np.pi * (X / LENGTH + 0.5)) * np.sin(np.pi * (Y / WIDTH + 0.5))) ** 2
    return x, y, MARGIN_HEIGHT + (hills + rough) * fade


def build_plaque(spline: TriSpline) -> cq.Workplane:
    plaque = cq.Workplane("XY").trispline(spline, base=0.0)
    # counterbores cut from a plane just above the corners, so that they start
    # above the (nearly flat) margin and reach 2.5 mm into it
    above = MARGIN_HEIGHT + 1.0
    return (
        plaque.copyWorkplane(cq.Workplane("XY", origin=(0, 0, above)))
        .rect(LENGTH - 2 * HOLE_INSET, WIDTH - 2 * HOLE_INSET, forConstruction=True)
        .vertices()
        .cboreHole(4.5, 9.0, above - MARGIN_HEIGHT + 2.5, clean=False)
    )


def main(outdir: Path) -> None:
    outdir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    x, y, z = terrain()
    spline = TriSpline(x, y, z)
    fine = spline.grid(np.linspace(x[0], x[-1], 481), np.linspace(y[0], y[-1], 321))
    print(f"{spline}; data {z.min():.2f}..{z.max():.2f} mm, surface {fine.min():.2f}..{fine.max():.2f} mm")
    plaque = build_plaque(spline)
    solid = plaque.val()
    print(
        f"plaque: valid={solid.isValid()}, {len(solid.Faces())} faces, "
        f"volume {solid.Volume() / 1000:.1f} cm^3, built in {time.perf_counter() - t0:.1f} s"
    )
    for name in ("terrain_plaque.step", "terrain_plaque.stl"):
        path = export(plaque, outdir / name)
        print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out"))
