"""Speed of trispline_cad.mesh.to_mesh, and the size of what export writes.

    python benchmarks/bench_mesh.py            # everything (about half a minute)
    python benchmarks/bench_mesh.py mesh       # to_mesh timings only
    python benchmarks/bench_mesh.py files      # file sizes / write times only
    python benchmarks/bench_mesh.py memory     # peak memory per vertex (sets MAX_MESH_VERTICES)

Mesh: Franke's function on a 1000×1000-cell grid (the target: samples=2, i.e.
4 004 001 vertices and 8 000 000 triangles, in at most 2 s), open surface and
closed solid; median and best of several runs, numba kernels warmed up first.
The time includes trimesh's construction, which hashes the vertex and face
arrays once for its cache (blake2b unless the optional xxhash is installed).

Files: the demo-sized solid (24×16 cells) written as STEP with and without
pcurves, BREP, and the sampled mesh as STL/PLY/GLB/3MF.

Memory: each job, a whole ``trispline build`` of a closed solid at samples=2
into one mesh format (reading, fitting, to_mesh, the printed volume, the
write), runs in a fresh subprocess and reports its peak resident set
(``VmHWM`` in /proc/self/status).  The growth from 1e5 to 1e6 vertices, per
vertex, of the costliest format sets ``trispline_cad.mesh.MESH_BYTES_PER_VERTEX``
and so ``MAX_MESH_VERTICES``.  Then the target job, 1000×1000 cells with a base
(4 M vertices, 8 M triangles), in every format against the 2 GB target, and once
as before (3MF with trimesh's own mass properties for the printed volume: its
(F, 3, 3) triangles, cross products and temporaries, about 850 B per vertex).
"""

from __future__ import annotations

import os
import pathlib
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from trispline_cad.files import export
from trispline_cad.mesh import to_mesh

from trispline_core import TriSpline


def franke(x, y):
    return (
        0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
        + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
        + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
        - 0.2 * np.exp(-((9 * x - 4) ** 2) - (9 * y - 7) ** 2)
    )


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
    to_mesh(spline_on(4, 4), samples=1)  # warm the kernels
    print(
        f"to_mesh on 1000×1000 cells (Franke), seconds: wall median / best of 5, CPU median "
        f"(load average {os.getloadavg()[0]:.1f})"
    )
    for samples in (1, 2):
        for base in (None, -1.0):
            times, cpu = timed(lambda: to_mesh(s, base=base, samples=samples), 5)
            probe = to_mesh(s, base=base, samples=samples)
            kind = "solid" if base is not None else "surface"
            print(
                f"  samples={samples} {kind:7s}: {statistics.median(times):6.3f} / {min(times):6.3f}, "
                f"CPU {statistics.median(cpu):6.3f}   "
                f"({len(probe.vertices):,} vertices, {len(probe.faces):,} triangles)"
            )
            del probe
    small = spline_on(100, 100)
    solid = to_mesh(small, base=-1.0, samples=2)
    exact = small.integral() + 1.0
    print(
        f"  volume check, 100×100 cells, samples=2: relative error {abs(solid.volume - exact) / exact:.2e}, "
        f"watertight={solid.is_watertight}"
    )


def bench_files() -> None:
    from trispline_cad.brep import make_solid
    from trispline_cad.cli import demo_grid_path
    from trispline_cad.grids import load_grid

    s = TriSpline(*load_grid(demo_grid_path()))
    solid = make_solid(s, 0.0)
    mesh = to_mesh(s, base=0.0, samples=2)
    print(
        f"files for the demo grid ({s.cells[0]}×{s.cells[1]} cells, {2 * s.cells[0] * s.cells[1] + 5} faces; "
        f"mesh {len(mesh.vertices):,} vertices): size, write time"
    )
    with tempfile.TemporaryDirectory() as folder:
        folder = pathlib.Path(folder)
        jobs = [
            ("demo.step", solid, {}),
            ("demo_nopcurves.step", solid, {"pcurves": False}),
            ("demo.brep", solid, {}),
        ] + [(f"demo.{ext}", mesh, {}) for ext in ("stl", "ply", "glb", "3mf")]
        for name, obj, options in jobs:
            start = time.perf_counter()
            path = export(obj, folder / name, **options)
            took = time.perf_counter() - start
            print(f"  {name:22s} {path.stat().st_size / 1024:9.1f} KB  {took:6.3f} s")


_MEMORY_JOB = """
import sys, tempfile, pathlib
import numpy as np
from trispline_cad.cli import main
cells, ext = int(sys.argv[1]), sys.argv[2]
if sys.argv[3:] == ["before"]:                   # the volume as trimesh integrates it
    import trimesh
    from trispline_cad.mesh import SampledMesh
    SampledMesh.mass_properties = trimesh.Trimesh.mass_properties
with tempfile.TemporaryDirectory() as folder:
    folder = pathlib.Path(folder)
    x = np.linspace(0, 1, cells + 1)
    np.savez(folder / "g.npz", x=x, y=x, z=np.sin(3 * x[:, None]) * np.cos(2 * x[None, :]))
    assert main(["build", str(folder / "g.npz"), "-o", str(folder / ("m" + ext)), "--base", "-2",
                 "--samples", "2", "--quiet"]) == 0
for line in open("/proc/self/status"):
    if line.startswith("VmHWM:"):
        print(int(line.split()[1]) * 1024)
"""


#: The peak memory issue 16 asks of a mesh job of 1000×1000 cells with a base.
TARGET_BYTES = 2e9


def _peak(cells: int, ext: str, *extra: str) -> tuple[int, float]:
    """Peak resident bytes and wall seconds of one ``trispline build`` job in a fresh process."""
    start = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", _MEMORY_JOB, str(cells), ext, *extra], check=True, capture_output=True, text=True
    ).stdout
    return int(out), time.perf_counter() - start


def _solid_vertices(cells: int) -> int:
    return (2 * cells + 1) ** 2 + 4 * (2 * cells + 1) - 3


def bench_memory() -> None:
    from trispline_cad.files import MESH_FORMATS as formats
    from trispline_cad.mesh import MAX_MESH_VERTICES, MESH_BYTES_PER_VERTEX, mesh_memory

    print(
        "peak resident memory (VmHWM) of a whole `trispline build GRID -o OUT --base -2 --samples 2` "
        "in a fresh process: total MB, and the cost per added vertex from 1e5 to 1e6 vertices"
    )
    worst, fixed = 0.0, 0.0
    for ext in formats:
        (v0, p0), (v1, p1) = ((_solid_vertices(cells), _peak(cells, ext)[0]) for cells in (158, 500))
        slope = (p1 - p0) / (v1 - v0)
        if slope > worst:
            worst, fixed = slope, p0 - slope * v0
        print(
            f"  {ext[1:]:4s}: {p0 / 1e6:6.0f} MB at {v0:,} vertices, {p1 / 1e6:6.0f} MB at {v1:,}; "
            f"{slope:5.0f} B per vertex ({p1 / v1:5.0f} B per vertex in all at 1e6)"
        )
    print(
        f"  largest: {worst:.0f} B per vertex beyond {fixed / 1e9:.2f} GB; MESH_BYTES_PER_VERTEX = "
        f"{MESH_BYTES_PER_VERTEX}, MAX_MESH_VERTICES = {MAX_MESH_VERTICES:,} (estimated peak "
        f"{mesh_memory(MAX_MESH_VERTICES) / 1e9:.1f} GB)"
    )
    cells = 1000
    print(
        f"the target job: {cells}×{cells} cells, {_solid_vertices(cells):,} vertices, "
        f"peak against {TARGET_BYTES / 1e9:.0f} GB (ratio = peak / target, at most 1)"
    )
    jobs = [(ext, ()) for ext in formats] + [(".3mf", ("before",))]
    for ext, extra in jobs:
        peak, took = _peak(cells, ext, *extra)
        label = ext[1:] + (" before (trimesh's mass properties)" if extra else "")
        print(f"  {label:40s} {peak / 1e9:5.2f} GB  ratio {peak / TARGET_BYTES:4.2f}  ({took:4.1f} s)")


def main(argv: list[str]) -> None:
    print(f"python {platform.python_version()}, numpy {np.__version__}, {os.cpu_count()} cores")
    what = set(argv) or {"mesh", "files", "memory"}
    if "mesh" in what:
        bench_mesh()
    if "files" in what:
        bench_files()
    if "memory" in what:
        bench_memory()


if __name__ == "__main__":
    main(sys.argv[1:])
