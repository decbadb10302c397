"""Surfaces through grids of 3-D points: a duct closed around its axis, and a ring as a solid.

Run::

    .venv/bin/python examples/duct_through_points.py [OUTDIR]

A duct whose cross-section turns from an ellipse into a circle along a bent axis is given
as rings of points (like measured sections).  ``cq.Workplane.trisurface`` puts the exact
C¹ surface through every point — one cubic triangle per face, closed around the duct
without a crease at the seam — and writes it as STEP.  A ring (a torus-like surface closed
in both directions) becomes a solid, which is fused with a mounting block.
"""

from __future__ import annotations

import sys
from pathlib import Path

import cadquery as cq
import numpy as np
import trispline_cad  # noqa: F401  (registers cq.Workplane.trisurface)

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")
out.mkdir(parents=True, exist_ok=True)

# --- a duct: 12 sections along a bent axis, 24 points around each (the last repeats the first)
s = np.linspace(0.0, 1.0, 12)[:, None]
t = np.linspace(0.0, 2 * np.pi, 25)[None, :]
a, b = 30 - 10 * s, 15 + 5 * s  # semi-axes: ellipse 30 × 15 -> circle 20 × 20
centre_x, centre_z = 40 * s**2, 120 * s  # the axis bends towards +x
points = np.stack(np.broadcast_arrays(centre_x + a * np.cos(t), b * np.sin(t), centre_z), axis=-1)
points[:, -1] = points[:, 0]
duct = cq.Workplane().trisurface(points, periodic=(False, True))
shell = duct.val()
cq.exporters.export(duct, str(out / "duct.step"))
print(
    f"duct: {len(shell.Faces())} exact faces through {points.shape[0]}×{points.shape[1] - 1} points, "
    f"valid={shell.isValid()}, area {shell.Area():.1f} mm² -> {out / 'duct.step'}"
)

# --- a ring closed in both directions: a solid through every point (evenly spaced parameters)
u = np.linspace(0.0, 2 * np.pi, 25)[:, None]
v = np.linspace(0.0, 2 * np.pi, 13)[None, :]
R, r = 25.0, 4.0 + 1.5 * np.cos(3 * u)  # a ring whose tube swells three times
ring_points = np.stack(
    [(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u), r * np.sin(v) + 0 * u], axis=-1
)
ring_points[-1], ring_points[:, -1] = ring_points[0], ring_points[:, 0]
ring = cq.Workplane().trisurface(ring_points, periodic=(True, True))
part = ring.union(cq.Workplane().center(R, 0).box(12, 12, 8))
cq.exporters.export(part, str(out / "ring.step"))
print(
    f"ring: solid of {len(ring.val().Faces())} faces, volume {ring.val().Volume():.1f} mm³; "
    f"with its block {part.val().Volume():.1f} mm³, valid={part.val().isValid()} -> {out / 'ring.step'}"
)
