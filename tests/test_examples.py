"""Every script in examples/ runs as a user would run it, and writes what it says."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"

CASES = {
    "quickstart.py": ["quickstart.csv"],
    "knob.py": ["knob.step", "knob.stl"],
    "terrain_plaque.py": ["terrain_plaque.step", "terrain_plaque.stl"],
    "prescribed_slopes.py": ["prescribed_slopes.step"],
    "duct_through_points.py": ["duct.step", "ring.step"],
    "heightmap_relief.py": ["relief.png", "relief.step", "relief.3mf"],
    "gallery.py": [
        "demo_shaded.png",
        "demo_zebra.png",
        "demo_curvature.png",
        "zebra_c1_vs_c0.png",
        "recursion_vs_global.png",
    ],
}


def test_every_example_is_covered():
    scripts = {p.name for p in EXAMPLES.glob("*.py")} - {"make_demo_data.py"}
    assert scripts == set(CASES)


@pytest.mark.parametrize("script", sorted(CASES))
def test_example_runs(script, tmp_path):
    pytest.importorskip("OCP")
    env = dict(os.environ, MPLBACKEND="Agg")
    run = subprocess.run(
        [sys.executable, str(EXAMPLES / script), str(tmp_path)], capture_output=True, text=True, env=env, timeout=600
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.strip(), "an example says what it did"
    for name in CASES[script]:
        path = tmp_path / name
        assert path.is_file() and path.stat().st_size > 0, name
    assert "skipped" not in run.stdout, run.stdout  # e.g. a fillet OCC refused, or a gallery picture


def test_demo_data_generator_is_reproducible():
    import runpy

    import numpy as np

    grid = runpy.run_path(str(EXAMPLES / "make_demo_data.py"))["make_grid"]()
    bundled = np.load(pathlib.Path(__file__).resolve().parents[1] / "plugin/trispline_cad/data/demo_grid.npz")
    for key, fresh in zip(("x", "y", "z"), grid):
        # to the last bits only: numpy's exp and sin differ by an ulp between CPUs (SIMD paths)
        np.testing.assert_allclose(bundled[key], fresh, rtol=1e-14, atol=0)
