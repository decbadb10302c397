"""A bump that meets two flat neighbours tangentially: prescribed boundary slopes (build123d).

Run:  python examples/prescribed_slopes.py [OUTDIR]

The paper's recursion starts from boundary data on the bottom line
``y = y[0]`` (∂S/∂x and the twist ∂²S/∂x∂y) and on the left line ``x = x[0]``
(∂S/∂y and the twist).  Passing them with ``boundary=`` prescribes the slopes
there instead of estimating them from the data.  Along the bottom line the
cross slope ∂S/∂y is the corner value ``boundary['sy_left'][0]`` carried
along by the twists (``S01(i,0) = S01(i-1,0) + h_i (S11(i,0) + S11(i-1,0)) / 2``),
and between two nodes the patch's cross slope is a blend of the node slopes
and the twist; so zero twists and zero corner slopes make ∂S/∂y = 0 on the
whole bottom edge and ∂S/∂x = 0 on the whole left edge, not only at the
nodes.  The surface then joins flat plates along those edges with a
tangent-continuous seam.

The script prints the slopes measured on the edges (prescribed vs. the
``'auto'`` estimate), builds the part in build123d algebra mode, and writes
OUTDIR/prescribed_slopes.step (default ``./out``).
"""

import sys
from pathlib import Path

import numpy as np
from build123d import Align, Box, Pos
from trispline_cad import TriSpline, TriSplineSolid, export

LENGTH, WIDTH = 40.0, 30.0  # the bump's footprint [mm], from the origin
LEVEL = 5.0  # height of the flat neighbours [mm]
BUMP = 8.0  # height of the bump above them [mm]
BASE = 0.0  # z of the flat bottom [mm]
PLATE = 15.0  # width of the neighbouring plates [mm]


def bump_data():
    """Heights on a nonuniform grid: LEVEL on the left and bottom lines, rising smoothly."""
    rng = np.random.default_rng(3)
    x = np.sort(np.r_[0.0, rng.uniform(0, LENGTH, 9), LENGTH])
    y = np.sort(np.r_[0.0, rng.uniform(0, WIDTH, 7), WIDTH])
    gx = np.sin(0.5 * np.pi * x / LENGTH) ** 2  # 0 with zero slope at x = 0
    gy = np.sin(0.5 * np.pi * y / WIDTH) ** 2
    return x, y, LEVEL + BUMP * gx[:, None] * gy[None, :]


def edge_slopes(s: TriSpline) -> tuple[float, float]:
    """max |∂S/∂y| on the bottom edge and max |∂S/∂x| on the left edge, nodes and between."""
    xs = np.linspace(s.x[0], s.x[-1], 801)
    ys = np.linspace(s.y[0], s.y[-1], 801)
    bottom = np.abs(s(xs, s.y[0], nu=(0, 1))).max()
    left = np.abs(s(s.x[0], ys, nu=(1, 0))).max()
    return float(bottom), float(left)


def main(outdir: Path) -> None:
    x, y, z = bump_data()
    flat = dict(
        sx_bottom=np.zeros_like(x),  # ∂S/∂x along the bottom line (S is LEVEL there)
        sxy_bottom=np.zeros_like(x),  # twist on the bottom line: ∂S/∂y stays 0 along it
        sy_left=np.zeros_like(y),  # ∂S/∂y along the left line
        sxy_left=np.zeros_like(y),
    )  # twist on the left line: ∂S/∂x stays 0 along it
    prescribed = TriSpline(x, y, z, boundary=flat)
    estimated = TriSpline(x, y, z)  # boundary="auto": slopes estimated from z

    print(f"{prescribed}")
    print("max cross slope on the edges   bottom |dS/dy|   left |dS/dx|")
    for name, s in (("prescribed (boundary=...)", prescribed), ("estimated ('auto')", estimated)):
        b, l = edge_slopes(s)
        print(f"  {name:28s} {b:14.2e}   {l:12.2e}")
    xs = np.linspace(0, LENGTH, 801)
    print(f"max |S - LEVEL| on the bottom edge: {np.abs(prescribed(xs, 0.0) - LEVEL).max():.1e} mm")

    # algebra mode: two flat plates and the bump, fused into one solid
    thickness = LEVEL - BASE
    left_plate = Pos(-PLATE, -PLATE, BASE) * Box(PLATE, WIDTH + PLATE, thickness, align=Align.MIN)
    bottom_plate = Pos(0, -PLATE, BASE) * Box(LENGTH, PLATE, thickness, align=Align.MIN)
    part = left_plate + bottom_plate + TriSplineSolid(prescribed, base=BASE)

    solids = part.solids()
    expected = prescribed.integral() - BASE * LENGTH * WIDTH + thickness * PLATE * (WIDTH + PLATE + LENGTH)
    print(
        f"part: {len(solids)} solid, valid={solids[0].is_valid}, {len(part.faces())} faces, "
        f"volume {part.volume:.3f} mm^3 (expected {expected:.3f})"
    )

    outdir.mkdir(parents=True, exist_ok=True)
    path = export(part, outdir / "prescribed_slopes.step")
    print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out"))
