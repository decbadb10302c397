"""A relief from a picture: a PNG heightmap becomes a smooth plaque (STEP and 3MF), the way makers use it.

Run::

    .venv/bin/python examples/heightmap_relief.py [OUTDIR]

The script first draws a 16-bit grey PNG (white is high; your own picture works the same), then reads it with
:func:`trispline_cad.grids.load_grid` — 100 mm wide, white 3 mm high, the picture's top row is the northern edge, so
the plaque seen from above looks like the picture — fits it with the global method and GCV smoothing (a picture's
grey levels are quantised, which the interpolating recursion would turn into ripples), and writes a solid on a
2 mm base.  ``surface="auto"`` picks B-spline faces for a grid this size; the summary says which and why.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image
from trispline_cad import export, load_grid, to_mesh
from trispline_cad.brep import choose_surface, make_brep

from trispline_core import smooth

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")
out.mkdir(parents=True, exist_ok=True)

# --- a picture: a ring and a dot, top-left brighter (rows run top to bottom, as in any image)
rows, cols = 64, 96
r, c = np.mgrid[0:rows, 0:cols]
ring = np.exp(-(((np.hypot(r - 32, c - 48) - 20) / 4.0) ** 2))
dot = np.exp(-((np.hypot(r - 16, c - 20) / 6.0) ** 2))
grey = np.clip(0.8 * ring + 0.6 * dot, 0, 1)
picture = out / "relief.png"
Image.fromarray(np.round(grey * 65535).astype(np.uint16)).save(picture)

# --- the plaque
x, y, z = load_grid(picture, size=100.0, z_scale=3.0)  # 100 mm wide, white = 3 mm
s, report = smooth(x, y, z)
surface, why = choose_surface(s)
solid = make_brep(s, base=-2.0, surface=surface, tolerance=0.01)
export(solid, out / "relief.step")
export(to_mesh(s, base=-2.0), out / "relief.3mf")
north = y[-1]
print(f"{picture.name}: {cols}×{rows} pixels -> x in [0, {x[-1]:g}] mm, y in [0, {north:g}] mm (top row = north)")
print(f"fit: smoothing λ = {report.smoothing:.3g} (GCV), overshoot {100 * report.overshoot:.2f} % of the height range")
print(
    f"relief.step: {surface} solid ({why})"
    + ("" if solid.deviation is None else f", deviation {solid.deviation:.2g} mm")
)
print(f"relief.3mf: a mesh sampled from the same spline -> {out}")
