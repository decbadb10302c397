"""``trispline build`` on measured data: the spline grid for the tolerance, scattered point files."""

from __future__ import annotations

import re

import numpy as np
import pytest
from trispline_cad import read_step
from trispline_cad.cli import main
from trispline_cad.files import is_valid


def _dem(tmp_path, step: int = 1):
    from matplotlib import cbook

    d = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = d["elevation"].astype(float)[::step, ::step]
    x, y = np.arange(z.shape[0]) * 92.6 * step, np.arange(z.shape[1]) * 74.4 * step
    path = tmp_path / "dem.npz"
    np.savez(path, x=x, y=y, z=z)
    return path, (x, y, z)


def _run(capsys, argv) -> str:
    assert main([str(a) for a in argv]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    return out[0]


def _number(line: str, pattern: str) -> float:
    match = re.search(pattern, line)
    assert match, (pattern, line)
    return float(match.group(1))


def test_the_default_command_on_a_real_dem_writes_a_valid_compact_solid(capsys, tmp_path):
    path, (x, y, z) = _dem(tmp_path)
    line = _run(capsys, ["build", path, "-o", tmp_path / "dem.step", "--base", "0"])
    assert "spline grid " in line and "the coarsest evenly spaced grid within RMS" in line
    tolerance = _number(line, r"\(tolerance RMS ([0-9.e+-]+)\)")
    assert tolerance == pytest.approx(0.01 * np.ptp(z), rel=1e-2)
    assert _number(line, r"deviation at the data RMS ([0-9.e+-]+)") <= tolerance
    faces = _number(line, r", ([0-9,]+) faces".replace("[0-9,]+", "[0-9]+"))
    assert faces < 20_000
    shape = read_step(tmp_path / "dem.step")
    assert is_valid(shape)


def test_an_exact_dem_solid_within_a_tolerance(capsys, tmp_path):
    path, (x, y, z) = _dem(tmp_path, 2)
    line = _run(
        capsys, ["build", path, "-o", tmp_path / "e.step", "--base", "0", "--surface", "exact", "--tolerance", "2%"]
    )
    assert line.split(": ", 1)[1].startswith("exact solid")
    m, n = (int(v) for v in re.search(r"spline grid (\d+)×(\d+) cells", line).groups())
    assert 2 * m * n <= 20_000
    assert _number(line, r"deviation at the data RMS ([0-9.e+-]+)") <= 0.02 * np.ptp(z) * (1 + 1e-9)
    assert is_valid(read_step(tmp_path / "e.step"))


def test_grid_options(capsys, tmp_path):
    path, (x, y, z) = _dem(tmp_path, 4)
    line = _run(capsys, ["build", path, "-o", tmp_path / "a.stl", "--grid", "30x40"])
    assert "spline grid 30×40 cells (30×40 cells, as asked)" in line
    line = _run(capsys, ["build", path, "-o", tmp_path / "b.stl", "--grid", "data", "--smoothing", "auto"])
    assert f"spline grid {len(x) - 1}×{len(y) - 1} cells" in line
    assert main(["build", str(path), "-o", str(tmp_path / "c.stl"), "--grid", "coarse"]) == 2
    assert "--grid: must be auto, data, compact, cells MxN" in capsys.readouterr().err
    assert main(["build", str(path), "-o", str(tmp_path / "d.stl"), "--tolerance", "-1%"]) == 2
    assert "--tolerance: must be a number > 0" in capsys.readouterr().err
    assert main(["build", str(path), "-o", str(tmp_path / "e.stl"), "--columns", "a,b,c"]) == 2
    assert "--columns applies to scattered points" in capsys.readouterr().err


def _scattered(tmp_path, n=8000):
    rng = np.random.default_rng(5)
    x, y = rng.uniform(0, 100, n), rng.uniform(0, 80, n)
    z = 20 + 5 * np.sin(x / 15) * np.cos(y / 12) + 0.05 * rng.standard_normal(n)
    return x, y, z


def test_scattered_text_points_to_a_solid(capsys, tmp_path):
    x, y, z = _scattered(tmp_path)
    path = tmp_path / "survey.xyz"
    np.savetxt(path, np.c_[x, y, z], fmt="%.4f")
    line = _run(capsys, ["build", path, "-o", tmp_path / "s.step", "--base", "0", "--preview", tmp_path / "s.png"])
    assert "spline grid" in line and "deviation at the data RMS" in line
    assert is_valid(read_step(tmp_path / "s.step"))
    assert (tmp_path / "s.png").stat().st_size > 10_000
    assert main(["build", str(path), "-o", str(tmp_path / "t.step"), "--grid", "data"]) == 2
    assert "scattered points have no data grid" in capsys.readouterr().err


def test_las_points_ground_class_by_default(capsys, tmp_path):
    laspy = pytest.importorskip("laspy")
    x, y, z = _scattered(tmp_path, 6000)
    header = laspy.LasHeader(point_format=3, version="1.2")
    header.scales = np.array([0.001, 0.001, 0.001])
    header.offsets = np.array([0.0, 0.0, 0.0])
    las = laspy.LasData(header)
    las.x, las.y, las.z = x, y, z
    cls = np.full(x.size, 2, dtype=np.uint8)
    cls[::5] = 5  # vegetation, 100 m up: left out by the class filter
    las.z = np.where(cls == 5, z + 100.0, z)
    las.classification = cls
    path = tmp_path / "cloud.las"
    las.write(path)
    line = _run(capsys, ["build", path, "-o", tmp_path / "c.stl", "--base", "0"])
    assert "mesh" in line
    assert _number(line, r"deviation at the data RMS ([0-9.e+-]+)") < 1.0  # the vegetation is not in it
