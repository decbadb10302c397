"""Tests of trispline_cad.readers.arrays through load_grid: height grids from .npz, .npy and .csv files, safely."""

from __future__ import annotations

import numpy as np
import pytest
from trispline_cad.readers import MAX_NODES, load_grid

from ..conftest import grid_data


def test_load_grid_formats_agree(tmp_path):
    x, y, z = grid_data(seed=3)
    np.savez_compressed(tmp_path / "g.npz", x=x, y=y, z=z)
    np.save(tmp_path / "g.npy", z)
    np.savetxt(tmp_path / "g.csv", z, delimiter=",", fmt="%.17g")
    gx, gy, gz = load_grid(tmp_path / "g.npz")
    np.testing.assert_array_equal(gx, x)
    np.testing.assert_array_equal(gz, z)
    for name in ("g.npy", "g.csv"):
        nx, ny, nz = load_grid(tmp_path / name, dx=0.25, dy=3)
        np.testing.assert_array_equal(nz, z)
        np.testing.assert_allclose(nx, 0.25 * np.arange(7))
        np.testing.assert_allclose(ny, 3 * np.arange(6))


def test_load_grid_csv_rows_run_along_x(tmp_path):
    (tmp_path / "z.csv").write_text("1, 2, 3\n\n4, 5, 6\n")
    x, y, z = load_grid(tmp_path / "z.csv")
    assert x.tolist() == [0.0, 1.0] and y.tolist() == [0.0, 1.0, 2.0]
    assert z[1, 0] == 4.0 and z[0, 2] == 3.0


def test_load_grid_refuses_huge_declared_shapes_before_reading(tmp_path):
    path = tmp_path / "huge.npy"
    with open(path, "wb") as handle:  # a header that promises 10¹⁰ values, no data
        np.lib.format.write_array_header_1_0(
            handle, {"descr": "<f8", "fortran_order": False, "shape": (100_000, 100_000)}
        )
    with pytest.raises(ValueError, match=f"declares shape \\(100000, 100000\\).*limit of {MAX_NODES:,}"):
        load_grid(path)
    truncated = tmp_path / "short.npy"
    np.save(truncated, np.ones((40, 40)))
    truncated.write_bytes(truncated.read_bytes()[:500])
    with pytest.raises(ValueError, match="short.npy.*corrupt or truncated"):
        load_grid(truncated)


def test_load_grid_validation_messages(tmp_path):
    np.save(tmp_path / "z.npy", np.ones((3, 3)))
    for bad in (0, -1.0, float("inf")):
        with pytest.raises(ValueError, match="`dx` must be a positive finite number"):
            load_grid(tmp_path / "z.npy", dx=bad)
    for bad in ("1", True):
        with pytest.raises(TypeError, match="`dx` must be a real number"):
            load_grid(tmp_path / "z.npy", dx=bad)
    with pytest.raises(ValueError, match="`dy` must be a positive finite number"):
        load_grid(tmp_path / "z.npy", dy=0)
    np.save(tmp_path / "row.npy", np.ones((1, 4)))
    with pytest.raises(ValueError, match="`x` needs at least 2 nodes"):
        load_grid(tmp_path / "row.npy")
    np.save(tmp_path / "cube.npy", np.ones((2, 2, 2)))
    with pytest.raises(ValueError, match="array 'z' must be 2-D, got shape \\(2, 2, 2\\)"):
        load_grid(tmp_path / "cube.npy")
    (tmp_path / "empty.csv").write_text("\n\n")
    with pytest.raises(ValueError, match="empty.csv.*holds no numbers"):
        load_grid(tmp_path / "empty.csv")
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00\x01")
    with pytest.raises(ValueError, match="not a UTF-8 text file"):
        load_grid(tmp_path / "bin.csv")
    (tmp_path / "inf.csv").write_text("1, 2\ninf, 3\n")
    with pytest.raises(ValueError, match="`z` must be finite; z\\[1, 0\\] = inf"):
        load_grid(tmp_path / "inf.csv")
    junk = tmp_path / "junk.npy"
    junk.write_bytes(b"not numpy at all")
    with pytest.raises(ValueError, match="junk.npy.*not a valid .npy array"):
        load_grid(junk)


def test_load_grid_accepts_a_csv_with_a_byte_order_mark(tmp_path):
    """Excel's "CSV UTF-8" starts with a BOM."""
    path = tmp_path / "bom.csv"
    path.write_bytes("\ufeff1,2,3\n4,5,6\n".encode("utf-8"))
    x, y, z = load_grid(path)
    np.testing.assert_array_equal(z, [[1, 2, 3], [4, 5, 6]])
