"""A control knob with a smooth dome top (CadQuery), exported to STEP and STL.

Run:  python examples/knob.py [OUTDIR]

The dome is an exact C¹ triangular-spline solid (one trimmed bicubic Bézier
face per triangle) built by ``Workplane.trispline``; ordinary CadQuery
operations then shape it: intersect with a cylinder, cut grip flutes, drill
the shaft hole and fillet the edges.  Writes OUTDIR/knob.step and
OUTDIR/knob.stl (default ``./out``).
"""

import sys
import time
from pathlib import Path

import cadquery as cq
import numpy as np
import trispline_cad  # noqa: F401  (registers cq.Workplane.trispline)
from trispline_cad import export

RADIUS = 15.0  # knob radius [mm]
SIDE = 12.0  # height of the cylindrical side [mm]
DOME = 4.0  # extra height of the dome at the centre [mm]
SHAFT = 6.0  # shaft hole diameter [mm]


def dome_height(x, y):
    """Height of the top: a smooth dome, flat-ish at the rim, lowest in the grid corners."""
    r2 = (x**2 + y**2) / RADIUS**2
    return SIDE + DOME * (1.0 - r2) * (1.0 + 0.3 * r2)


class _Rim(cq.Selector):
    """Curved edges above the bottom: where the dome meets the cylindrical side."""

    def filter(self, objectList):
        return [e for e in objectList if e.geomType() != "LINE" and e.Center().z > 1.0]


def _try_fillet(knob: cq.Workplane, what: str, radius: float, select) -> cq.Workplane:
    """Fillet the selected edges; keep the unfilleted part if OCC cannot."""
    try:
        result = select(knob).fillet(radius)
        if result.val().isValid():
            return result
        print(f"  ({what} fillet skipped: OCC returned an invalid solid)")
    except Exception as exc:
        print(f"  ({what} fillet skipped: {exc})")
    return knob


def build_knob() -> cq.Workplane:
    # the grid covers the square around the knob; the cylinder trims it round
    x = y = np.linspace(-RADIUS, RADIUS, 13)
    z = dome_height(x[:, None], y[None, :])
    body = cq.Workplane("XY").trispline(x, y, z, base=0.0)

    cylinder = cq.Workplane("XY").circle(RADIUS).extrude(SIDE + DOME + 1.0)
    knob = body.intersect(cylinder)

    # round the rim where the dome meets the side: the fillet rolls across the
    # tangent-continuous (C¹) seams between the spline's faces
    knob = _try_fillet(knob, "rim", 1.0, lambda k: k.faces("%CYLINDER").edges(_Rim()))

    # twenty grip flutes around the side
    flutes = cq.Workplane("XY").polarArray(RADIUS + 0.6, 0, 360, 20).circle(1.2).extrude(0.8 * SIDE)
    knob = knob.cut(flutes)

    # the shaft hole from below
    knob = knob.faces("<Z").workplane().hole(SHAFT, depth=0.75 * SIDE)

    # soften the outer bottom edges (the largest-radius arcs of the bottom face)
    knob = _try_fillet(
        knob, "bottom", 0.8, lambda k: k.faces("<Z").edges(cq.selectors.RadiusNthSelector(0, directionMax=True))
    )
    return knob


def main(outdir: Path) -> None:
    outdir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    knob = build_knob()
    solid = knob.val()
    faces = len(solid.Faces())
    print(
        f"knob: valid={solid.isValid()}, {faces} faces, volume {solid.Volume():.1f} mm^3, "
        f"built in {time.perf_counter() - t0:.1f} s"
    )
    for name in ("knob.step", "knob.stl"):
        path = export(knob, outdir / name)
        print(f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out"))
