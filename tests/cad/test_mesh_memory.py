"""The mesh limit matches the measured memory (benchmarks/bench_mesh.py memory) and refuses up front."""

from __future__ import annotations

import numpy as np
import pytest
from trispline_cad import mesh as mesh_module
from trispline_cad.mesh import MAX_MESH_VERTICES, MESH_BYTES_PER_VERTEX, mesh_memory, to_mesh

from trispline_core import TriSpline


def test_limit_keeps_the_largest_admitted_job_within_8_gb():
    assert MESH_BYTES_PER_VERTEX >= 296  # measured (GLB), bench_mesh.py memory
    assert 7e9 <= mesh_memory(MAX_MESH_VERTICES) <= 8.2e9


def test_refusal_is_up_front_and_gives_the_estimate(monkeypatch):
    """1000×1000 cells at samples=5 (25 M vertices; estimated 8 GB) are refused before anything
    is sampled, with the estimated memory."""
    x = np.linspace(0.0, 1.0, 1001)
    s = TriSpline(x, x, x[:, None] + 2 * x[None, :])

    def sampled(*args, **kwargs):
        raise AssertionError("the surface was sampled before the size was checked")

    monkeypatch.setattr(s, "value_and_gradient", sampled)
    with pytest.raises(
        ValueError,
        match=r"would have 25,\d{3},\d{3} vertices, more than MAX_MESH_VERTICES "
        r"= 24,000,000: it would need about 8 GB of memory .* within about 8 GB",
    ):
        to_mesh(s, base=-1.0, samples=5)
    monkeypatch.undo()
    assert len(to_mesh(TriSpline(x[:11], x[:11], s.z[:11, :11]), samples=3).vertices) == 31**2


def test_refusal_message_uses_the_estimate(monkeypatch):
    x = np.linspace(0.0, 1.0, 5)
    s = TriSpline(x, x, x[:, None] * x[None, :])
    monkeypatch.setattr(mesh_module, "MAX_MESH_VERTICES", 100)
    monkeypatch.setattr(mesh_module, "MESH_BYTES_PER_VERTEX", 1e7)
    with pytest.raises(
        ValueError,
        match=r"289 vertices, more than MAX_MESH_VERTICES = 100: it would need about "
        r"3 GB .* within about 1 GB",
    ):
        to_mesh(s, samples=4)
