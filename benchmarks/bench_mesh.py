"""Speed of trispline_cad.mesh.to_mesh, and the size of what export writes.

    python benchmarks/bench_mesh.py            # everything (about half a minute)
    python benchmarks/bench_mesh.py mesh       # to_mesh timings only
    python benchmarks/bench_mesh.py files      # file sizes / write times only

Mesh: Franke's function on a 1000×1000-cell grid (the target: samples=2, i.e.
4 004 001 vertices and 8 000 000 triangles, in at most 2 s), open surface and
closed solid; median and best of several runs, numba kernels warmed up first.
The time includes trimesh's construction, which hashes the vertex and face
arrays once for its cache (blake2b unless the optional xxhash is installed).

Files: the demo-sized solid (24×16 cells) written as STEP with and without
pcurves, BREP, and the sampled mesh as STL/PLY/GLB/3MF.
"""

from __future__ import annotations

import os
import pathlib
import platform
import statistics
import sys
import tempfile
import time

import numpy as np
from trispline_cad.files import export
from trispline_cad.mesh import to_mesh

from trispline_core import TriSpline


def franke(x, y):
    return (0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
            + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
            + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
            - 0.2 * np.exp(-(9 * x - 4) ** 2 - (9 * y - 7) ** 2))


def spline_on(cells_x: int, cells_y: int) -> TriSpline:
    x = np.linspace(0, 1, cells_x + 1)
    y = np.linspace(0, 1, cells_y + 1)
    return TriSpline(x, y, franke(x[:, None], y[None, :]))


def timed(function, repeat: int) -> tuple[list[float], list[float]]:
    """Wall-clock and CPU seconds of ``repeat`` calls (CPU time shows the work when
    other processes share the cores)."""
    wall, cpu = [], []
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = function()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
        del result
    return wall, cpu


def bench_mesh() -> None:
    s = spline_on(1000, 1000)
    to_mesh(spline_on(4, 4), samples=1)                  # warm the kernels
    print(f"to_mesh on 1000×1000 cells (Franke), seconds: wall median / best of 5, CPU median "
          f"(load average {os.getloadavg()[0]:.1f})")
    for samples in (1, 2):
        for base in (None, -1.0):
            times, cpu = timed(lambda: to_mesh(s, base=base, samples=samples), 5)
            probe = to_mesh(s, base=base, samples=samples)
            kind = "solid" if base is not None else "surface"
            print(f"  samples={samples} {kind:7s}: {statistics.median(times):6.3f} / {min(times):6.3f}, "
                  f"CPU {statistics.median(cpu):6.3f}   "
                  f"({len(probe.vertices):,} vertices, {len(probe.faces):,} triangles)")
            del probe
    small = spline_on(100, 100)
    solid = to_mesh(small, base=-1.0, samples=2)
    exact = small.integral() + 1.0
    print(f"  volume check, 100×100 cells, samples=2: relative error {abs(solid.volume - exact) / exact:.2e}, "
          f"watertight={solid.is_watertight}")


def bench_files() -> None:
    from trispline_cad.brep import make_solid
    from trispline_cad.cli import demo_grid_path
    from trispline_cad.grids import load_grid
    s = TriSpline(*load_grid(demo_grid_path()))
    solid = make_solid(s, 0.0)
    mesh = to_mesh(s, base=0.0, samples=2)
    print(f"files for the demo grid ({s.cells[0]}×{s.cells[1]} cells, {2 * s.cells[0] * s.cells[1] + 5} faces; "
          f"mesh {len(mesh.vertices):,} vertices): size, write time")
    with tempfile.TemporaryDirectory() as folder:
        folder = pathlib.Path(folder)
        jobs = [("demo.step", solid, {}), ("demo_nopcurves.step", solid, {"pcurves": False}),
                ("demo.brep", solid, {})] + [(f"demo.{ext}", mesh, {}) for ext in ("stl", "ply", "glb", "3mf")]
        for name, obj, options in jobs:
            start = time.perf_counter()
            path = export(obj, folder / name, **options)
            took = time.perf_counter() - start
            print(f"  {name:22s} {path.stat().st_size / 1024:9.1f} KB  {took:6.3f} s")


def main(argv: list[str]) -> None:
    print(f"python {platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} cores")
    what = set(argv) or {"mesh", "files"}
    if "mesh" in what:
        bench_mesh()
    if "files" in what:
        bench_files()


if __name__ == "__main__":
    main(sys.argv[1:])
