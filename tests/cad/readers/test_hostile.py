"""Hostile grid files (issue 24): every reader refuses them by name, with the field or line and the fix.

Each case makes its file here, from bytes or with the writers the readers expect (tifffile, Pillow,
numpy), and states the message it must get.  Every refusal is a ValueError naming the file; none is an
"unexpected" error of the command line; the ones that declare huge sizes are refused before anything
of that size is allocated (tracemalloc's peak stays small).
"""

from __future__ import annotations

import struct
import tracemalloc
import zlib

import numpy as np
import pytest
import tifffile
from PIL import Image
from trispline_cad.cli import main
from trispline_cad.readers import _base, arrays, load_grid

SCALE, TIEPOINT, TRANSFORM, GEOKEYS, NODATA = 33550, 33922, 34264, 34735, 42113
SHORT, LONG, DOUBLE = 3, 4, 12
_PACK = {SHORT: "H", LONG: "I", DOUBLE: "d"}


# --------------------------------------------------------------------------- file makers


def raw_tiff(tags: dict[int, tuple[int, list]], data: bytes = b"") -> bytes:
    """A little-endian classic TIFF: header, ``data`` at byte 8, one image directory of ``tags``
    (code → (type, values)), longer values after it."""
    ifd = 8 + len(data) + len(data) % 2
    after = ifd + 2 + 12 * len(tags) + 4
    entries, extra = b"", b""
    for code in sorted(tags):
        kind, values = tags[code]
        payload = struct.pack(f"<{len(values)}{_PACK[kind]}", *values)
        if len(payload) <= 4:
            field = payload.ljust(4, b"\0")
        else:
            field = struct.pack("<I", after + len(extra))
            extra += payload
        entries += struct.pack("<HHI", code, kind, len(values)) + field
    body = data + b"\0" * (ifd - 8 - len(data))
    return b"II*\0" + struct.pack("<I", ifd) + body + struct.pack("<H", len(tags)) + entries + b"\0" * 4 + extra


def strip_tiff(width, height, *, bits=8, fmt=1, spp=1, photometric=1, data=None, **more) -> bytes:
    """One uncompressed strip of ``data`` (zeros of the declared size by default)."""
    data = bytes(width * height * spp * max(bits // 8, 1)) if data is None else data
    tags = {
        256: (LONG, [width]),
        257: (LONG, [height]),
        258: (SHORT, [bits]),
        259: (SHORT, [1]),
        262: (SHORT, [photometric]),
        273: (LONG, [8]),
        277: (SHORT, [spp]),
        278: (LONG, [height]),
        279: (LONG, [max(len(data), 1)]),
        339: (SHORT, [fmt]),
    }
    tags.update({int(code[1:]): value for code, value in more.items()})
    return raw_tiff(tags, data)


def geotiff(path, rows, *, nodata=None, scale=(1.0, 1.0), tie=(0.0, 0.0), transform=None):
    tags = []
    if transform is not None:
        tags.append((TRANSFORM, "d", 16, tuple(transform)))
    else:
        tags += [(SCALE, "d", 3, (scale[0], scale[1], 0.0)), (TIEPOINT, "d", 6, (0, 0, 0, tie[0], tie[1], 0))]
    if nodata is not None:
        tags.append((NODATA, "s", 0, nodata, True))
    tifffile.imwrite(path, rows, extratags=tags)
    return path


def good_tiff(tmp_path) -> bytes:
    return geotiff(tmp_path / "source.tif", np.ones((6, 5), np.float32)).read_bytes()


def png_bytes(rows) -> bytes:
    import io

    buffer = io.BytesIO()
    Image.fromarray(np.asarray(rows, dtype=np.uint8)).save(buffer, format="png")
    return buffer.getvalue()


def png_declaring(width, height) -> bytes:
    """A valid small PNG whose image header (IHDR, CRC fixed) declares ``width × height``."""
    data = bytearray(png_bytes(np.zeros((2, 2))))
    struct.pack_into(">II", data, 16, width, height)
    struct.pack_into(">I", data, 29, zlib.crc32(bytes(data[12:29])))
    return bytes(data)


def asc_text(**fields) -> str:
    header = {"ncols": 3, "nrows": 2, "xllcorner": 0, "yllcorner": 0, "cellsize": 1, **fields}
    return "".join(f"{k} {v}\n" for k, v in header.items() if v is not None)


def npy_header(shape, descr="<f8") -> bytes:
    import io

    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(buffer, {"descr": descr, "fortran_order": False, "shape": shape})
    return buffer.getvalue()


def write(name, content):
    """A maker writing ``content`` (bytes, str, or a function of tmp_path giving either) as ``name``."""

    def make(tmp_path):
        value = content(tmp_path) if callable(content) else content
        path = tmp_path / name
        (path.write_text if isinstance(value, str) else path.write_bytes)(value)
        return path

    return make


def save(name, writer):
    """A maker calling ``writer(path)``."""

    def make(tmp_path):
        path = tmp_path / name
        writer(path)
        return path

    return make


FIX_NODATA = r"gdal_edit.py -a_nodata VALUE file\) or remove it \(gdal_edit.py -unsetnodata file\)"
HUGE = 8.0 * 5000 * 4000 * 58000  # 1.16e12 float64 samples: 8.44 TiB

CASES = {
    # ESRI ASCII grids: header numbers that are not finite, not whole or absurd, named with their line
    "asc ncols inf": (
        write("inf.asc", asc_text(ncols="inf") + "1 2 3\n"),
        r"line 1: header field ncols = inf must be a whole number >= 2",
    ),
    "asc ncols nan": (write("nan.asc", asc_text(ncols="nan")), r"line 1: header field ncols = nan must be a whole"),
    "asc ncols -inf": (write("minf.asc", asc_text(ncols="-inf")), r"ncols = -inf must be a whole number >= 2"),
    "asc nrows 1e300": (
        write("absurd.asc", asc_text(nrows="1e300")),
        r"line 2: header field nrows = 1e300 is more than the limit of 20,000,000 nodes; resample",
    ),
    "asc xllcorner inf": (
        write("corner.asc", asc_text(xllcorner="inf") + "1 2 3\n4 5 6\n"),
        r"line 3: header field xllcorner = inf must be a finite position",
    ),
    "asc yllcenter nan": (
        write("centre.asc", asc_text(yllcorner=None, yllcenter="nan") + "1 2 3\n4 5 6\n"),
        r"header field yllcenter = nan must be a finite position",
    ),
    "asc cellsize inf": (write("cell.asc", asc_text(cellsize="inf")), r"cellsize = inf must be a positive cell size"),
    "asc cellsize nan": (write("celln.asc", asc_text(cellsize="nan")), r"cellsize = nan must be a positive cell"),
    "asc far corner overflows": (
        write("far.asc", asc_text(xllcorner="1e308", cellsize="1e308") + "1 2 3\n4 5 6\n"),
        r"far corner at \(inf, .*cell size or corner out of range",
    ),
    "asc header truncated": (write("cut.asc", "ncols 3\nnrows"), r"line 2: header field 'nrows' needs one number"),
    "asc no data": (write("empty.asc", asc_text()), r"promises nrows × ncols = 2 × 3 = 6 values, the file holds 0"),
    "asc too many values": (
        write("more.asc", asc_text() + "1 2 3\n4 5 6\n7\n"),
        r"promises nrows × ncols = 2 × 3 = 6 values, line 8 holds more",
    ),
    "asc windows infinity": (write("win.asc", asc_text() + "1 2 3\n4 1.#INF 6\n"), r"line 7: '1.#INF' is not a number"),
    # GeoTIFF NODATA the pixels cannot hold (tifffile warned, then int(inf) overflowed)
    "int16 nodata inf": (
        save("ndinf.tif", lambda p: geotiff(p, np.ones((3, 3), np.int16), nodata="inf")),
        r"GDAL_NODATA tag 'inf' is not a value its int16 pixels can hold \(-32768 to 32767\), "
        r"so which cells are voids is unclear; set one the pixels can hold \(" + FIX_NODATA,
    ),
    "int16 nodata nan": (
        save("ndnan.tif", lambda p: geotiff(p, np.ones((3, 3), np.int16), nodata="nan")),
        r"GDAL_NODATA tag 'nan' is not a value its int16 pixels can hold",
    ),
    "uint8 nodata 256": (
        save("nd256.tif", lambda p: geotiff(p, np.ones((3, 3), np.uint8), nodata="256")),
        r"GDAL_NODATA tag '256' is not a value its uint8 pixels can hold \(0 to 255\)",
    ),
    "int16 nodata 1.5": (
        save("ndhalf.tif", lambda p: geotiff(p, np.ones((3, 3), np.int16), nodata="1.5")),
        r"GDAL_NODATA tag '1.5' is not a value its int16 pixels",
    ),
    "float32 nodata 1e39": (
        save("nd39.tif", lambda p: geotiff(p, np.ones((3, 3), np.float32), nodata="1e39")),
        r"GDAL_NODATA tag '1e39' is not a value its float32 pixels can hold "
        r"\(beyond ±3.40282e\+38\)",
    ),
    "bool nodata 2": (
        save("ndbool.tif", lambda p: geotiff(p, np.ones((3, 3), bool), nodata="2")),
        r"GDAL_NODATA tag '2' is not a value its bool pixels can hold \(0 to 1\)",
    ),
    # TIFF truncated in its header, its directory, its strips
    "tiff cut in header": (
        write("cut6.tif", lambda t: good_tiff(t)[:6]),
        r"truncated inside its header \(6 bytes; a TIFF header takes 8\); copy the file again",
    ),
    "bigtiff cut in header": (
        write("cut12.tif", b"II+\0\x08\0\0\0\0\0\0\0"),
        r"truncated inside its header \(12 bytes; a BigTIFF header takes 16\)",
    ),
    "tiff directory beyond the end": (
        write("far.tif", b"II*\0\xff\xff\xff\x00" + bytes(30)),
        r"truncated or corrupt: its header puts the first image directory at byte "
        r"16,777,215, beyond the file's 38 bytes",
    ),
    "tiff cut in directory": (
        write("cutifd.tif", lambda t: strip_tiff(4, 4)[:40]),
        r"truncated inside its first image directory \(10 entries from byte 24; the file has "
        r"40 bytes\)",
    ),
    "tiff cut in strip": (
        write("cutstrip.tif", lambda t: good_tiff(t)[:-40]),  # tifffile puts the pixels last
        r"truncated: strip 1 of 1 spans bytes 352–472 but the file ends at 432; copy the file again",
    ),
    "tiff strip bytes too few": (
        write("short.tif", strip_tiff(4, 4, data=bytes(8))),
        r"truncated or corrupt: its uncompressed strips hold 8 B but its pixels need 16 B",
    ),
    "tiff tag values cut off": (
        write(
            "tags.tif",
            lambda t: strip_tiff(4, 4, bits=32, fmt=3, t33550=(DOUBLE, [1, 1, 0]), t33922=(DOUBLE, [0] * 6))[:-40],
        ),
        r"truncated: the values of its tag 33922 \(ModelTiepointTag\) lie at bytes 246–294, "
        r"beyond the file's 254 bytes",
    ),
    "tiff strips missing": (
        write("strips.tif", strip_tiff(4, 4, t278=(LONG, [1]))),
        r"its image needs 4 strips but lists 1 offsets and 1 byte counts: a corrupt file",
    ),
    # declared sizes beyond the memory limit, refused from the tags (the 8.45 TiB MemoryError)
    "1.16e12 samples": (
        write("huge.tif", strip_tiff(4000, 5000, bits=64, fmt=3, spp=58000, data=bytes(8))),
        r"its first image declares 5000 × 4000 × 58000 samples of float64 = 8.44 TiB, more than the "
        r"reading limit of .* \(MAX_READ_BYTES: a quarter of this machine's memory\)",
    ),
    "2^40 samples per tile": (
        write(
            "tile.tif",
            strip_tiff(
                4,
                4,
                bits=64,
                fmt=3,
                t322=(LONG, [1 << 20]),
                t323=(LONG, [1 << 20]),
                t324=(LONG, [8]),
                t325=(LONG, [128]),
            ),
        ),
        r"one tile declares 1048576 × 1048576 samples of float64 = 8 TiB, more than the reading "
        r"limit .*gdal_translate -co TILED=YES",
    ),
    "1e12 pixels": (
        write("wide.tif", strip_tiff(1_000_000, 1_000_000, data=bytes(8))),
        r"a raster of 1,000,000 × 1,000,000 pixels = 1,000,000,000,000 nodes, more than the limit",
    ),
    # sample formats that are not heights, or that tifffile cannot read, named as such
    "complex float samples": (
        save("cf.tif", lambda p: tifffile.imwrite(p, np.ones((3, 3), np.complex64))),
        r"unsupported sample format: complex floating-point samples \(SampleFormat 6\) are not "
        r"heights; .*gdal_translate -ot Float32",
    ),
    "complex integer samples": (
        write("ci.tif", strip_tiff(4, 4, bits=16, fmt=5)),
        r"unsupported sample format: complex integer samples \(SampleFormat 5\)",
    ),
    "1-bit signed samples": (
        write("s1.tif", strip_tiff(8, 4, bits=1, fmt=2)),
        r"unsupported sample format: 1-bit signed integer samples \(SampleFormat 2, "
        r"BitsPerSample 1\)",
    ),
    "8-bit float samples": (
        write("f8.tif", strip_tiff(4, 4, bits=8, fmt=3)),
        r"unsupported sample format: 8-bit floating-point samples",
    ),
    "volume": (write("vol.tif", strip_tiff(4, 4, t32997=(LONG, [3]))), r"a volume TIFF \(3 slices\)"),
    "cmyk heightmap": (
        write("cmyk.tif", strip_tiff(4, 4, spp=4, photometric=5)),
        r"photometric interpretation is SEPARATED, not grey or RGB; save it as a grey picture",
    ),
    "nine samples": (write("nine.tif", strip_tiff(4, 4, spp=9, photometric=1)), r"an image with 9 samples per pixel"),
    # georeferencing that is not finite
    "pixel scale nan": (
        save("snan.tif", lambda p: geotiff(p, np.ones((3, 3), np.float32), scale=(np.nan, 1.0))),
        r"pixel size nan × 1; the pixel scale must be nonzero and finite",
    ),
    "tie point inf": (
        save("tinf.tif", lambda p: geotiff(p, np.ones((3, 3), np.float32), tie=(np.inf, 0.0))),
        r"corner at \(inf, 0\); the tie point \(or transformation\) must be finite",
    ),
    "transformation nan": (
        save(
            "tnan.tif",
            lambda p: geotiff(p, np.ones((3, 3), np.float32), transform=[1, 0, 0, np.nan, 0, -1, 0, 0] + [0] * 8),
        ),
        r"corner at \(nan, 0\)",
    ),
    # PNG
    "png cut in header": (
        write("cut.png", lambda t: png_bytes(np.zeros((3, 3)))[:20]),
        r"truncated inside its header \(20 bytes",
    ),
    "png cut in pixels": (
        write("cutpix.png", lambda t: png_bytes(np.random.default_rng(0).integers(0, 255, (64, 64)))[:-300]),
        r"truncated: its pixel data ends early",
    ),
    "png 1e10 pixels": (
        write("bomb.png", png_declaring(100_000, 100_000)),
        r"an image of more than the limit of 20,000,000 nodes",
    ),
    "png 1e8 pixels": (
        write("wide.png", png_declaring(10_000, 10_000)),
        r"a raster of 10,000 × 10,000 pixels = 100,000,000 nodes, more than the limit",
    ),
    # arrays
    "npy cut in header": (write("cut.npy", lambda t: npy_header((3, 3))[:20]), r"array 'z' is not a valid .npy array"),
    "npy 1e10 values": (
        write("huge.npy", npy_header((100_000, 100_000))),
        r"array 'z' declares shape \(100000, 100000\) = 10,000,000,000 values, more than the limit",
    ),
    "npy complex": (
        write("c.npy", npy_header((3, 3), "<c16") + bytes(144)),
        r"array 'z' must be real numbers, got dtype complex128",
    ),
    "npy objects": (write("o.npy", npy_header((3, 3), "|O") + bytes(72)), r"array 'z' holds Python objects"),
    "npy cut in data": (write("cutdata.npy", npy_header((40, 40)) + bytes(100)), r"corrupt or truncated .npy data"),
    "npz not a zip": (write("junk.npz", b"PK\x03\x04 not really"), r"not a valid .npz archive"),
    "npz member not npy": (
        save("member.npz", lambda p: _zip(p, {"x.npy": b"abc", "y.npy": b"", "z.npy": b""})),
        r"array 'x' is not a valid .npy array",
    ),
    "csv nan": (write("nan.csv", "1,2\nnan,3\n"), r"`z` must be finite; z\[1, 0\] = nan"),
    "csv ragged": (write("ragged.csv", "1,2,3\n4,5\n"), r"line 2 has 2 values but the first row has 3"),
    "csv binary": (write("bin.csv", b"\xff\xfe\x00\x01"), r"not a UTF-8 text file"),
}


def _zip(path, members):
    import zipfile

    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)


@pytest.mark.parametrize("case", CASES)
def test_hostile_grid_files_are_refused_by_name(tmp_path, case):
    make, message = CASES[case]
    path = make(tmp_path)
    tracemalloc.start()
    try:
        with pytest.raises(ValueError) as caught:
            load_grid(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    text = str(caught.value)
    assert text.startswith(f"{str(path)!r}: "), text
    assert "unexpected" not in text
    assert caught.match(message)
    assert peak < 64 << 20, f"{peak / 2**20:.0f} MiB allocated before refusing"  # nothing of the declared size


@pytest.mark.parametrize(
    "case",
    [
        "asc ncols inf",
        "int16 nodata inf",
        "tiff cut in header",
        "1.16e12 samples",
        "complex integer samples",
        "png 1e10 pixels",
        "bool nodata 2",
    ],
)
def test_the_command_line_reports_them_as_input_errors(tmp_path, capsys, case):
    make, message = CASES[case]
    path = make(tmp_path)
    assert main(["build", str(path), "-o", str(tmp_path / "out.stl")]) == 2
    err = capsys.readouterr().err
    assert "trispline: error: " in err and "unexpected" not in err
    assert not (tmp_path / "out.stl").exists()


def test_the_memory_limit_refuses_what_a_tiff_declares_before_reading(tmp_path, monkeypatch):
    path = geotiff(tmp_path / "dem.tif", np.ones((20, 30), np.float64))
    assert load_grid(path)[2].shape == (30, 20)
    monkeypatch.setattr(_base, "MAX_READ_BYTES", 4000)
    with pytest.raises(
        ValueError,
        match=r"dem.tif.*declares 20 × 30 samples of float64 = 4.69 KiB, more than the "
        r"reading limit of 3.91 KiB",
    ):
        load_grid(path)


def test_the_memory_limit_scales_with_the_machine(monkeypatch):
    import os
    import pathlib

    assert _base.MAX_READ_BYTES == _base._machine_memory() // 4
    monkeypatch.setattr(os, "sysconf", lambda name: {"SC_PAGE_SIZE": 4096, "SC_PHYS_PAGES": 1 << 20}[name])
    limits = {"max": 4 << 30, "1073741824": 1 << 30, "": 4 << 30}
    for text, expected in limits.items():
        monkeypatch.setattr(pathlib.Path, "read_text", lambda self, text=text: text + "\n")
        assert _base._machine_memory() == expected  # physical memory, or a smaller cgroup limit


def test_a_csv_line_beyond_the_limit_is_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(arrays, "MAX_CSV_LINE", 10)
    (tmp_path / "long.csv").write_text("1,2\n" + ",".join(["1"] * 8) + "\n")
    with pytest.raises(ValueError, match=r"long.csv.*line 2 is longer than 10 characters"):
        load_grid(tmp_path / "long.csv")


def test_tifffile_complaints_accompany_the_error(tmp_path):
    """What tifffile logs about a file (here: one strip offset for three planes) is added to the
    reader's message, not printed on its own."""
    path = tmp_path / "planes.tif"
    path.write_bytes(strip_tiff(4, 4, spp=3, photometric=2, data=bytes(48), t284=(SHORT, [2])))
    with pytest.raises(
        ValueError,
        match=r"planes.tif.*needs 3 strips but lists 1 offsets.*"
        r"\(tifffile: .*incorrect StripByteCounts",
    ):
        load_grid(path)


@pytest.mark.skipif(__import__("shutil").which("gdal_edit.py") is None, reason="needs GDAL's gdal_edit.py")
def test_the_advice_for_a_nodata_the_pixels_cannot_hold_works(tmp_path):
    import subprocess

    rows = np.arange(9, dtype=np.int16).reshape(3, 3)
    rows[0, 0] = -32768
    for advice, voids in ((["-a_nodata", "-32768"], 1), (["-unsetnodata"], 0)):
        path = geotiff(tmp_path / f"nd{voids}.tif", rows, nodata="inf")
        with pytest.raises(ValueError, match=re_escape(" ".join(["gdal_edit.py", advice[0]]))):
            load_grid(path)
        subprocess.run(["gdal_edit.py", *advice, str(path)], check=True)
        assert np.isnan(load_grid(path)[2]).sum() == voids


def re_escape(text):
    import re

    return re.escape(text)
