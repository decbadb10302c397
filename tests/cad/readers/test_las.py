"""Tests of trispline_cad.readers.las: LAS/LAZ point clouds, the class filter, and every refusal.

Every file is written here by laspy itself (LAZ through lazrs), a few hundred points.
"""

from __future__ import annotations

import struct
import warnings

import numpy as np
import pytest
from trispline_cad.readers import ReaderNote, holds_scattered, iter_scattered, load_scattered

laspy = pytest.importorskip("laspy")


def write_las(path, n=300, classes=None, point_format=3, version="1.2", seed=0):
    """``n`` points of ``z = x + 10 y`` on 1 cm coordinates; returns the exact coordinates written."""
    rng = np.random.default_rng(seed)
    header = laspy.LasHeader(point_format=point_format, version=version)
    header.scales = [0.01, 0.01, 0.01]
    header.offsets = [500_000.0, 4_000_000.0, 0.0]
    las = laspy.LasData(header)
    x = np.round(500_000 + rng.uniform(0, 100, n), 2)
    y = np.round(4_000_000 + rng.uniform(0, 100, n), 2)
    las.x, las.y, las.z = x, y, np.round(x - 500_000 + 10 * (y - 4_000_000), 2)
    if classes is not None:
        las.classification = np.asarray(classes, dtype=np.uint8)
    las.write(path)
    return np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)


def mixed(n=300):
    """Classes 1 (unclassified), 2 (ground), 6 (building) in turn."""
    return np.array([1, 2, 6] * (n // 3), dtype=np.uint8)


@pytest.mark.parametrize("name", ["c.las", "c.laz"])
def test_ground_is_kept_by_default_with_a_note(tmp_path, name):
    classes = mixed()
    x, y, z = write_las(tmp_path / name, classes=classes)
    with pytest.warns(
        ReaderNote,
        match=rf"{name}': kept 100 ground points \(class 2\) of 300; left out classes "
        r"1 \(unclassified\): 100, 6 \(building\): 100; classes=None keeps every "
        r"point",
    ):
        got = load_scattered(tmp_path / name, chunk_points=64)
    ground = classes == 2
    np.testing.assert_array_equal(got.x, x[ground])
    np.testing.assert_array_equal(got.y, y[ground])
    np.testing.assert_array_equal(got.z, z[ground])
    with warnings.catch_warnings():
        warnings.simplefilter("error", ReaderNote)
        assert len(load_scattered(tmp_path / name, classes=None).x) == 300  # every point, no note
    with pytest.warns(ReaderNote, match=r"kept 200 points of classes 1 \(unclassified\) and 6 \(building\) of 300"):
        assert len(load_scattered(tmp_path / name, classes=(1, 6)).x) == 200
    assert holds_scattered(tmp_path / name)


def test_without_ground_every_point_is_kept(tmp_path):
    write_las(tmp_path / "roofs.laz", classes=np.array([1, 6, 6] * 100))
    with pytest.warns(
        ReaderNote,
        match=r"roofs.laz': no ground \(class 2\) points, so all 300 points are kept: "
        r"classes 1 \(unclassified\): 100, 6 \(building\): 200; choose with classes=",
    ):
        points = load_scattered(tmp_path / "roofs.laz", chunk_points=50)
    assert len(points.x) == 300
    write_las(tmp_path / "raw.las", classes=np.zeros(300))  # never classified
    with warnings.catch_warnings():
        warnings.simplefilter("error", ReaderNote)
        assert len(load_scattered(tmp_path / "raw.las").x) == 300


def test_las_14_extended_classes_and_chunks(tmp_path):
    classes = np.array([64, 2, 200] * 100)
    x, _, _ = write_las(tmp_path / "new.laz", classes=classes, point_format=6, version="1.4")
    with pytest.warns(ReaderNote, match=r"kept 100 points of class 200 \(user class\) of 300"):
        assert len(load_scattered(tmp_path / "new.laz", classes=200).x) == 100
    with pytest.warns(ReaderNote):
        got = np.concatenate([c.x for c in iter_scattered(tmp_path / "new.laz", classes=(64, 200), chunk_points=7)])
    np.testing.assert_array_equal(got, x[classes != 2])


def test_classes_that_leave_nothing_say_which_the_file_has_and_the_advice_works(tmp_path):
    write_las(tmp_path / "c.las", classes=mixed())
    with pytest.raises(
        ValueError,
        match=r"c.las': no points of class 9 \(water\): its 300 points are of classes "
        r"1 \(unclassified\): 100, 2 \(ground\): 100, 6 \(building\): 100; choose "
        r"among them with classes=\(1, 2, 6\), or classes=None for every point",
    ):
        load_scattered(tmp_path / "c.las", classes=9)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ReaderNote)  # every point kept: no note
        assert len(load_scattered(tmp_path / "c.las", classes=(1, 2, 6)).x) == 300
    with pytest.raises(ValueError, match=r"no points of classes 9 \(water\) and 17 \(bridge deck\)"):
        load_scattered(tmp_path / "c.las", classes=(9, 17))


def test_bbox_on_a_cloud(tmp_path):
    x, y, _ = write_las(tmp_path / "c.laz", classes=mixed())
    box = (500_020.0, 4_000_010.0, 500_070.0, 4_000_090.0)
    with pytest.warns(ReaderNote) as notes:
        got = load_scattered(tmp_path / "c.laz", bbox=box, classes=None)
    inside = (x >= box[0]) & (x <= box[2]) & (y >= box[1]) & (y <= box[3])
    np.testing.assert_array_equal(got.x, x[inside])
    assert "inside bbox (xmin, ymin, xmax, ymax) = (500020, 4000010, 500070, 4000090)" in str(notes[0].message)
    with pytest.raises(
        ValueError,
        match=r"none of the 300 points read lie inside bbox .*; they span x 5000.* to "
        r"5000.*, y 40000.* to 40000",
    ):
        load_scattered(tmp_path / "c.laz", bbox=(0, 0, 1, 1), classes=None)


def test_damaged_clouds_are_named(tmp_path):
    write_las(tmp_path / "good.las", n=50)
    write_las(tmp_path / "good.laz", n=50)
    good, packed = (tmp_path / "good.las").read_bytes(), (tmp_path / "good.laz").read_bytes()
    cases = {
        "cut.las": (
            good[:-100],
            r"truncated: its header declares 50 points of 34 bytes from byte 227, the file holds "
            r"47 complete points; copy the file again",
        ),
        "cut.laz": (packed[:-40], r"corrupt or truncated point data after point 0 of 50 \(.*\); copy the file again"),
        "head.las": (good[:100], r"truncated inside its header"),
        "empty.las": (b"", r"truncated inside its header"),
        "sign.las": (b"LASX" + good[4:], r"not a readable LAS/LAZ file \(Invalid file signature"),
        "format.las": (good[:104] + bytes([99]) + good[105:], r"not a readable LAS/LAZ file"),
    }
    for what, offset, value, message in (
        ("x scale", 131, 0.0, r"header field x scale = 0 must be a nonzero finite"),
        ("y scale", 139, np.nan, r"header field y scale = nan must be a nonzero"),
        ("z offset", 171, np.inf, r"header field z offset = inf must be finite"),
        (
            "x huge",
            131,
            1e95,
            r"header fields x scale = 1e\+95 and offset = 500000 "
            r"put coordinates beyond ±1e100",
        ),
    ):
        data = bytearray(good)
        struct.pack_into("<d", data, offset, value)
        cases[what.replace(" ", "_") + ".las"] = (bytes(data), message)
    for name, (data, message) in cases.items():
        (tmp_path / name).write_bytes(data)
        with pytest.raises(ValueError, match=f"{name}': {message}"):
            load_scattered(tmp_path / name, classes=None)
    laspy.LasData(laspy.LasHeader(point_format=3, version="1.2")).write(tmp_path / "none.las")
    with pytest.raises(ValueError, match=r"none.las': holds no points \(its header's point count is 0\)"):
        load_scattered(tmp_path / "none.las")
    write_las(tmp_path / "few.las", n=5)
    with pytest.raises(ValueError, match=r"few.las': holds only 5 points; at least 6 are needed"):
        load_scattered(tmp_path / "few.las")


def test_a_missing_laz_decompressor_is_named(tmp_path, monkeypatch):
    write_las(tmp_path / "c.laz", n=20)
    original = laspy.open

    def no_backend(source, *args, **kwargs):
        kwargs["laz_backend"] = ()
        return original(source, *args, **kwargs)

    monkeypatch.setattr(laspy, "open", no_backend)
    with pytest.raises(
        ValueError,
        match=r"c.laz': a compressed LAZ file, and no LAZ decompressor is installed .*: "
        r"pip install lazrs",
    ):
        load_scattered(tmp_path / "c.laz")


def test_the_same_points_from_every_format(tmp_path):
    """One cloud written as LAS, LAZ, CSV, XYZ, NPY and NPZ reads back as the same points."""
    x, y, z = write_las(tmp_path / "c.las", classes=np.full(300, 2))
    write_las(tmp_path / "c.laz", classes=np.full(300, 2))
    (tmp_path / "c.csv").write_text("x,y,z\n" + "".join(f"{a:.2f},{b:.2f},{c:.2f}\n" for a, b, c in zip(x, y, z)))
    (tmp_path / "c.xyz").write_text("".join(f"{a:.2f} {b:.2f} {c:.2f}\n" for a, b, c in zip(x, y, z)))
    np.save(tmp_path / "c.npy", np.column_stack([x, y, z]))
    np.savez(tmp_path / "c.npz", x=x, y=y, z=z)
    for name in ("c.las", "c.laz", "c.csv", "c.xyz", "c.npy", "c.npz"):
        got = load_scattered(tmp_path / name, chunk_points=64)
        for a, b in zip(got, (x, y, z)):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-6, err_msg=name)
