"""Tests of trispline_cad.readers (geotiff, esri, images) through load_grid: GeoTIFF, ESRI ASCII grids,
PNG/TIFF heightmaps.

Every fixture is made here, tiny.  Orientation is checked on the asymmetric plane
``z = x + 10 y``: a raster that came out mirrored north–south, mirrored east–west or
transposed gives another function (or another shape), so each of those bugs fails.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import tifffile
from PIL import Image
from trispline_cad.readers import GRID_FORMATS, RasterNote, _base, load_grid

# GeoTIFF tags: ModelPixelScale, ModelTiepoint, ModelTransformation, GeoKeyDirectory, GDAL_NODATA.
SCALE, TIEPOINT, TRANSFORM, GEOKEYS, NODATA = 33550, 33922, 34264, 34735, 42113


def plane(x, y):
    return x + 10 * y


def geotiff(
    path,
    rows,
    *,
    scale=(2.0, 3.0),
    tie=(100.0, 200.0),
    nodata=None,
    point=False,
    geographic=False,
    transform=None,
    dtype=np.float32,
    tie_pixel=(0.0, 0.0),
):
    """Write ``rows`` (row 0 = north) as a GeoTIFF with the given georeferencing tags."""
    tags = []
    if transform is not None:
        tags.append((TRANSFORM, "d", 16, tuple(transform)))
    else:
        if scale is not None:
            tags.append((SCALE, "d", 3, (scale[0], scale[1], 0.0)))
        if tie is not None:
            tags.append((TIEPOINT, "d", 6, (*tie_pixel, 0.0, tie[0], tie[1], 0.0)))
    keys = [(1024, 0, 1, 2 if geographic else 1)] + ([(1025, 0, 1, 2)] if point else [])
    directory = [1, 1, 0, len(keys)] + [v for key in keys for v in key]
    tags.append((GEOKEYS, "H", len(directory), tuple(directory)))
    if nodata is not None:
        tags.append((NODATA, "s", 0, nodata, True))
    tifffile.imwrite(path, np.asarray(rows, dtype=dtype), extratags=tags)
    return path


def north_up(x_centres, y_centres_north_to_south, f=plane):
    """The rows of a north-up raster of ``f``: row r at y_centres[r], column c at x_centres[c]."""
    return f(np.asarray(x_centres)[None, :], np.asarray(y_centres_north_to_south)[:, None])


# --------------------------------------------------------------------------- GeoTIFF


def test_geotiff_north_is_plus_y_and_nodes_are_pixel_centres(tmp_path):
    cols, rows = 5, 4
    xc = 100 + 2.0 * (np.arange(cols) + 0.5)  # pixel is area (the default): centres
    yc = 200 - 3.0 * (np.arange(rows) + 0.5)  # row 0 is the northern edge
    path = geotiff(tmp_path / "dem.tif", north_up(xc, yc))
    x, y, z = load_grid(path)
    np.testing.assert_allclose(x, xc)
    np.testing.assert_allclose(y, yc[::-1])  # increasing: south to north
    assert z.shape == (cols, rows) and z.dtype == np.float64
    np.testing.assert_allclose(z, plane(x[:, None], y[None, :]))
    assert z[0, -1] > z[0, 0]  # north (+y) is higher on z = x + 10 y


def test_geotiff_pixel_is_point_puts_nodes_on_the_tie_points(tmp_path):
    xc = 100 + 2.0 * np.arange(4)
    yc = 200 - 3.0 * np.arange(3)
    x, y, z = load_grid(geotiff(tmp_path / "p.tif", north_up(xc, yc), point=True))
    assert x[0] == 100.0 and y[-1] == 200.0
    np.testing.assert_allclose(z, plane(x[:, None], y[None, :]))


def test_geotiff_scale_and_tie_point_come_from_the_tags(tmp_path):
    xc = -50 + 0.25 * (np.arange(6) + 0.5)
    yc = 7 - 0.5 * (np.arange(3) + 0.5)
    x, y, _ = load_grid(geotiff(tmp_path / "s.tif", north_up(xc, yc), scale=(0.25, 0.5), tie=(-50.0, 7.0)))
    np.testing.assert_allclose(np.diff(x), 0.25)
    np.testing.assert_allclose(np.diff(y), 0.5)
    assert (x[0], y[-1]) == pytest.approx((-49.875, 6.75))
    # the tie point may be any raster point: here the corner of pixel (column 2, row 1)
    x2, y2, z2 = load_grid(
        geotiff(tmp_path / "t.tif", north_up(xc, yc), scale=(0.25, 0.5), tie=(-49.5, 6.5), tie_pixel=(2.0, 1.0))
    )
    np.testing.assert_allclose(x2, x)
    np.testing.assert_allclose(y2, y)


def test_geotiff_whose_tags_say_south_up_is_read_as_the_tags_say(tmp_path):
    yc = 200 + 3.0 * (np.arange(4) + 0.5)  # negative y scale: rows run south to north
    xc = 100 + 2.0 * (np.arange(3) + 0.5)
    x, y, z = load_grid(geotiff(tmp_path / "south.tif", north_up(xc, yc), scale=(2.0, -3.0)))
    np.testing.assert_allclose(y, yc)
    np.testing.assert_allclose(z, plane(x[:, None], y[None, :]))


def test_geotiff_axis_aligned_transformation_and_rotated_refused(tmp_path):
    xc = 10 + 2.0 * (np.arange(3) + 0.5)
    yc = 50 - 1.0 * (np.arange(4) + 0.5)
    matrix = [2.0, 0, 0, 10.0, 0, -1.0, 0, 50.0, 0, 0, 0, 0, 0, 0, 0, 1]
    x, y, z = load_grid(geotiff(tmp_path / "t.tif", north_up(xc, yc), transform=matrix))
    np.testing.assert_allclose(x, xc)
    np.testing.assert_allclose(z, plane(x[:, None], y[None, :]))
    matrix[1] = 0.1
    with pytest.raises(ValueError, match=r"r\.tif.*rotated or sheared.*gdalwarp"):
        load_grid(geotiff(tmp_path / "r.tif", north_up(xc, yc), transform=matrix))


def test_geotiff_nodata_cells_are_nan_voids_in_the_right_place(tmp_path):
    xc = 100 + 2.0 * (np.arange(5) + 0.5)
    yc = 200 - 3.0 * (np.arange(4) + 0.5)
    rows = north_up(xc, yc)
    rows[0, 1] = -9999  # the northern row, second column
    x, y, z = load_grid(geotiff(tmp_path / "v.tif", rows, nodata="-9999"))
    assert np.isnan(z).sum() == 1 and np.isnan(z[1, -1])
    # float32 NODATA as GDAL writes it is compared in float32; NaN pixels are voids too
    low = np.float32(-3.4028234663852886e38)
    rows = north_up(xc, yc).astype(np.float32)
    rows[3, 0], rows[2, 4] = low, np.nan
    _, _, z = load_grid(geotiff(tmp_path / "f.tif", rows, nodata="-3.40282346638529e+38"))
    assert np.isnan(z).sum() == 2 and np.isnan(z[0, 0]) and np.isnan(z[4, 1])
    rows = np.full((3, 3), -32768, dtype=np.int16)
    rows[1, 1] = 12
    _, _, z = load_grid(geotiff(tmp_path / "i.tif", rows, nodata="-32768", dtype=np.int16))
    assert np.isfinite(z).sum() == 1 and z[1, 1] == 12.0


def test_geotiff_refusals_name_the_file_and_the_fix(tmp_path):
    rows = north_up([1.0, 2.0, 3.0], [3.0, 2.0])
    with pytest.raises(ValueError, match=r"all.tif.*every cell is a void \(GDAL_NODATA = 7\)"):
        load_grid(geotiff(tmp_path / "all.tif", np.full((3, 3), 7.0), nodata="7"))
    with pytest.raises(ValueError, match=r"notie.tif.*no ModelTiepointTag"):
        load_grid(geotiff(tmp_path / "notie.tif", rows, tie=None))
    with pytest.raises(ValueError, match=r"gcp.tif.*no ModelPixelScaleTag.*gdalwarp"):
        load_grid(geotiff(tmp_path / "gcp.tif", rows, scale=None))
    with pytest.raises(ValueError, match=r"zero.tif.*pixel scale must be nonzero"):
        load_grid(geotiff(tmp_path / "zero.tif", rows, scale=(0.0, 1.0)))
    with pytest.raises(ValueError, match=r"nd.tif.*GDAL_NODATA tag 'none' is not a number"):
        load_grid(geotiff(tmp_path / "nd.tif", rows, nodata="none"))
    bands = np.zeros((4, 5, 3), dtype=np.float32)
    with pytest.raises(ValueError, match=r"bands.tif.*3 bands.*gdal_translate -b 1"):
        load_grid(geotiff(tmp_path / "bands.tif", bands))
    good = geotiff(tmp_path / "good.tif", rows)
    for option in ({"dx": 2.0}, {"z_scale": 2.0}, {"size": 10.0}):
        with pytest.raises(
            ValueError, match=f"good.tif.*carries its own x, y and heights; do not give {next(iter(option))}"
        ):
            load_grid(good, **option)
    inf = rows.copy()
    inf[0, 0] = np.inf
    with pytest.raises(ValueError, match=r"inf.tif.*`z` must be finite; z\[0, 1\] = inf"):
        load_grid(geotiff(tmp_path / "inf.tif", inf))
    (tmp_path / "junk.tif").write_bytes(b"II*\x00garbage")
    with pytest.raises(ValueError, match=r"junk.tif.*truncated or corrupt: its header puts the first image directory"):
        load_grid(tmp_path / "junk.tif")


def test_geotiff_in_degrees_gets_a_note(tmp_path):
    rows = north_up([1.0, 2.0, 3.0], [3.0, 2.0])
    with pytest.warns(RasterNote, match="degrees of longitude and latitude"):
        load_grid(geotiff(tmp_path / "deg.tif", rows, geographic=True))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RasterNote)
        load_grid(geotiff(tmp_path / "m.tif", rows))


def test_flip_y_mirrors_north_south_on_the_same_nodes(tmp_path):
    xc = 100 + 2.0 * (np.arange(5) + 0.5)
    yc = 200 - 3.0 * (np.arange(4) + 0.5)
    path = geotiff(tmp_path / "dem.tif", north_up(xc, yc))
    x, y, z = load_grid(path)
    fx, fy, fz = load_grid(path, flip_y=True)
    np.testing.assert_array_equal(fx, x)
    np.testing.assert_allclose(fy, y)
    np.testing.assert_array_equal(fz, z[:, ::-1])
    assert fz[0, 0] > fz[0, -1]  # now the south is higher
    np.save(tmp_path / "z.npy", z)  # and on arrays: on uneven nodes, the mirror image
    nx, ny, nz = load_grid(tmp_path / "z.npy", flip_y=True, dy=0.5)
    np.testing.assert_array_equal(nz, z[:, ::-1])
    np.savez(tmp_path / "u.npz", x=x, y=np.array([0.0, 1.0, 3.0, 7.0]), z=z)
    _, uy, uz = load_grid(tmp_path / "u.npz", flip_y=True)
    np.testing.assert_allclose(uy, [0.0, 4.0, 6.0, 7.0])
    np.testing.assert_array_equal(uz, z[:, ::-1])
    with pytest.raises(TypeError, match="`flip_y` must be True or False"):
        load_grid(path, flip_y="yes")


# --------------------------------------------------------------------------- ESRI ASCII


def asc(path, body, **header):
    fields = {"ncols": 4, "nrows": 3, "xllcorner": 1000, "yllcorner": 2000, "cellsize": 10, **header}
    text = "".join(f"{k} {v}\n" for k, v in fields.items() if v is not None) + body
    path.write_text(text)
    return path


def asc_rows(cols=4, rows=3, x0=1005.0, y_top=2025.0, cell=10.0):
    xs = x0 + cell * np.arange(cols)
    ys = y_top - cell * np.arange(rows)
    data = north_up(xs, ys)
    return "\n".join(" ".join(f"{v:g}" for v in row) for row in data) + "\n"


def test_asc_first_row_is_north_and_corner_means_pixel_centres(tmp_path):
    x, y, z = load_grid(asc(tmp_path / "g.asc", asc_rows()))
    np.testing.assert_allclose(x, [1005, 1015, 1025, 1035])
    np.testing.assert_allclose(y, [2005, 2015, 2025])
    np.testing.assert_allclose(z, plane(x[:, None], y[None, :]))
    x, y, z = load_grid(
        asc(
            tmp_path / "c.asc",
            asc_rows(x0=1000, y_top=2020),
            xllcorner=None,
            yllcorner=None,
            xllcenter=1000,
            yllcenter=2000,
        )
    )
    np.testing.assert_allclose(x, [1000, 1010, 1020, 1030])
    np.testing.assert_allclose(z, plane(x[:, None], y[None, :]))


def test_asc_with_dx_dy_wrapped_rows_and_upper_case_names(tmp_path):
    xs = 1 + 2.0 * np.arange(3)
    ys = 7.5 - 5.0 * np.arange(2)
    values = north_up(xs, ys).ravel()
    body = " ".join(f"{v:g}" for v in values[:4]) + "\n" + " ".join(f"{v:g}" for v in values[4:]) + "\n"
    path = tmp_path / "w.asc"
    path.write_text("NCOLS 3\nNROWS 2\nXLLCORNER 0\nYLLCORNER 0\nDX 2\nDY 5\n" + body)
    x, y, z = load_grid(path)
    np.testing.assert_allclose(x, [1, 3, 5])
    np.testing.assert_allclose(y, [2.5, 7.5])
    np.testing.assert_allclose(z, plane(x[:, None], y[None, :]))


def test_asc_nodata_cells_are_voids(tmp_path):
    rows = asc_rows().splitlines()
    cells = rows[0].split()
    cells[2] = "-9999"
    rows[0] = " ".join(cells)
    x, y, z = load_grid(asc(tmp_path / "v.asc", "\n".join(rows) + "\n", NODATA_value=-9999))
    assert np.isnan(z).sum() == 1 and np.isnan(z[2, -1])
    assert np.isnan(load_grid(asc(tmp_path / "f.asc", "\n".join(rows) + "\n", NODATA_value="-9999.0"))[2][2, -1])
    _, _, z = load_grid(asc(tmp_path / "no.asc", "\n".join(rows) + "\n"))  # no NODATA_value: a height
    assert z[2, -1] == -9999


@pytest.mark.parametrize(
    "header, body, message",
    [
        ({"ncols": None}, None, r"the header lacks ncols"),
        ({"nrows": "three"}, None, r"line 2: header field 'nrows' needs one number, got 'three'"),
        ({"ncols": 4.5}, None, r"ncols = 4.5 must be a whole number >= 2"),
        ({"cellsize": -1}, None, r"cellsize = -1 must be a positive cell size"),
        ({"cellsize": None}, None, r"the header lacks cellsize \(or dx and dy\)"),
        ({"xllcenter": 3}, None, r"the header gives both xllcorner or xllcenter"),
        ({"colour": 3}, None, r"line 6: unknown header field 'colour'"),
        ({}, "1 2 3 4\n5 6 7 8\n", r"promises nrows × ncols = 3 × 4 = 12 values, the file holds 8"),
        ({}, "1 2 3 4\n5 6 x 8\n9 10 11 12\n", r"line 7: 'x' is not a number"),
    ],
)
def test_asc_malformed_headers_and_data_name_the_line_or_field(tmp_path, header, body, message):
    path = asc(tmp_path / "bad.asc", asc_rows() if body is None else body, **header)
    with pytest.raises(ValueError, match="bad.asc.*" + message):
        load_grid(path)


def test_asc_refusals(tmp_path):
    (tmp_path / "bin.asc").write_bytes(b"\xff\xfe\x00\x01")
    with pytest.raises(ValueError, match="bin.asc.*not a text file"):
        load_grid(tmp_path / "bin.asc")
    path = asc(tmp_path / "g.asc", asc_rows())
    with pytest.raises(ValueError, match="g.asc.*carries its own x, y and heights; do not give dx"):
        load_grid(path, dx=1.0)
    with pytest.raises(ValueError, match="row.asc.*nrows = 1 must be a whole number >= 2"):
        load_grid(asc(tmp_path / "row.asc", "1 2 3 4\n", nrows=1))
    with pytest.raises(ValueError, match="row.png.*a raster of 4 × 1 pixels; at least 2 × 2"):
        load_grid(picture(np.zeros((1, 4), dtype=np.uint8), tmp_path / "row.png"))


# --------------------------------------------------------------------------- heightmaps


def picture(rows_top_down, path, mode=None):
    Image.fromarray(np.asarray(rows_top_down), mode=mode).save(path)
    return path


def test_png_16_bit_top_row_is_north_white_is_z_scale(tmp_path):
    xs, ys = np.arange(5.0), np.arange(3.0)[::-1]  # picture row 0 = the top = largest y
    rows = (north_up(xs, ys) * 1000).astype(np.uint16)  # z = x + 10 y, in thousandths
    x, y, z = load_grid(picture(rows, tmp_path / "h.png"), z_scale=65.535)
    np.testing.assert_array_equal(x, xs)
    np.testing.assert_array_equal(y, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(z, plane(x[:, None], y[None, :]))
    full = np.full((2, 3), 65535, dtype=np.uint16)
    assert load_grid(picture(full, tmp_path / "white.png"), z_scale=2.5)[2].max() == 2.5


def test_png_8_bit_size_sets_the_extent(tmp_path):
    rows = np.zeros((3, 5), dtype=np.uint8)
    rows[0, -1] = 255  # top right: north-east
    path = picture(rows, tmp_path / "g.png")
    x, y, z = load_grid(path, size=40.0, z_scale=3.0)
    np.testing.assert_allclose(x, [0, 10, 20, 30, 40])
    np.testing.assert_allclose(y, [0, 10, 20])
    assert z[-1, -1] == 3.0 and z.sum() == 3.0
    x, y, _ = load_grid(path, size=(40.0, 5.0))
    np.testing.assert_allclose(y, [0, 2.5, 5])
    x, y, _ = load_grid(path, dx=0.5, dy=2)
    assert (x[-1], y[-1]) == (2.0, 4.0)
    with pytest.raises(ValueError, match="g.png.*give the image's size or its pixel spacing dx/dy, not both"):
        load_grid(path, size=4.0, dx=1.0)
    _, _, z = load_grid(path, flip_y=True, z_scale=-1.0)
    assert z[-1, 0] == -1.0  # mirrored; negative: white lowest


def test_colour_and_alpha_are_noted(tmp_path):
    rgb = np.zeros((2, 3, 3), dtype=np.uint8)
    rgb[..., 0] = 255
    with pytest.warns(RasterNote, match="luminance 0.299 R"):
        _, _, z = load_grid(picture(rgb, tmp_path / "red.png"))
    np.testing.assert_allclose(z, 0.299)
    grey = np.repeat(np.full((2, 3, 1), 51, dtype=np.uint8), 3, axis=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RasterNote)  # grey stored as RGB: exact, no note
        assert load_grid(picture(grey, tmp_path / "grey.png"))[2].max() == pytest.approx(0.2)
    la = np.zeros((2, 3, 2), dtype=np.uint8)
    with pytest.warns(RasterNote, match="alpha"):
        load_grid(picture(la, tmp_path / "la.png", mode=None))


def test_tiff_heightmaps_without_geo_tags(tmp_path):
    rows = np.array([[0, 65535, 0], [0, 0, 0]], dtype=np.uint16)  # white at the top centre
    tifffile.imwrite(tmp_path / "h.tif", rows)
    x, y, z = load_grid(tmp_path / "h.tif", z_scale=4.0)
    assert z.shape == (3, 2) and z[1, 1] == 4.0 and z.sum() == 4.0
    Image.fromarray(rows.astype(np.float32)).save(tmp_path / "lzw.tiff", compression="tiff_lzw")
    _, _, z = load_grid(tmp_path / "lzw.tiff")  # LZW: decoded by Pillow if tifffile cannot
    assert z[1, 1] == 65535.0


def test_heightmap_refusals(tmp_path):
    (tmp_path / "junk.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00" * 40)
    with pytest.raises(ValueError, match="junk.png.*not a readable PNG image"):
        load_grid(tmp_path / "junk.png")
    picture(np.zeros((2, 2), dtype=np.uint8), tmp_path / "real.png")
    (tmp_path / "fake.png").write_bytes(b"ncols 3\n")
    with pytest.raises(ValueError, match="fake.png.*not a PNG file"):
        load_grid(tmp_path / "fake.png")
    np.save(tmp_path / "z.npy", np.ones((3, 3)))
    with pytest.raises(ValueError, match="z.npy.*holds heights, not an image.*do not give z_scale"):
        load_grid(tmp_path / "z.npy", z_scale=2.0)
    with pytest.raises(ValueError, match="`z_scale` must be nonzero"):
        load_grid(tmp_path / "real.png", z_scale=0)
    with pytest.raises(ValueError, match="`size` must be a positive finite number"):
        load_grid(tmp_path / "real.png", size=-1.0)
    with pytest.raises(ValueError, match="`size` must be a width or a \\(width, height\\) pair"):
        load_grid(tmp_path / "real.png", size=(1.0, 2.0, 3.0))


def test_rasters_beyond_the_node_limit_are_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(_base, "MAX_NODES", 20)
    picture(np.zeros((5, 5), dtype=np.uint8), tmp_path / "big.png")
    with pytest.raises(ValueError, match="big.png.*5 × 5 pixels = 25 nodes, more than the limit of 20"):
        load_grid(tmp_path / "big.png")
    with pytest.raises(ValueError, match="big.asc.*25 nodes, more than the limit"):
        load_grid(asc(tmp_path / "big.asc", "", ncols=5, nrows=5))


def test_the_formats_table():
    assert GRID_FORMATS == (".npz", ".npy", ".csv", ".tif", ".tiff", ".asc", ".png")


# --------------------------------------------------------------------------- mutants of issue 24


def test_nodata_is_compared_in_the_pixels_own_type(tmp_path):
    """GDAL compares NODATA with pixels in the band's type.  Through float64, int64's 2**53 and 2**53 + 1
    (and uint64's largest values) would be one number, and the GDAL float32 literal would miss."""
    rows = np.array([[2**53, 2**53 + 1], [5, 6]], dtype=np.int64)
    _, _, z = load_grid(geotiff(tmp_path / "i64.tif", rows, nodata=str(2**53 + 1), dtype=np.int64))
    assert np.isnan(z).sum() == 1 and np.isnan(z[1, 1]) and z[0, 1] == 2.0**53
    top = np.iinfo(np.uint64).max
    rows = np.array([[top, top - 1], [5, 6]], dtype=np.uint64)
    _, _, z = load_grid(geotiff(tmp_path / "u64.tif", rows, nodata=str(top), dtype=np.uint64))
    assert np.isnan(z).sum() == 1 and np.isnan(z[0, 1])
    rows = np.ones((2, 2), dtype=np.float32)
    rows[0, 0] = -np.finfo(np.float32).max
    _, _, z = load_grid(geotiff(tmp_path / "f32.tif", rows, nodata="-3.40282346638529e+38"))  # as GDAL writes it
    assert np.isnan(z).sum() == 1 and np.isnan(z[0, 1])


def test_the_alpha_channel_is_the_last_sample_and_is_dropped(tmp_path):
    la = np.zeros((2, 3, 2), dtype=np.uint8)
    la[..., 0], la[..., 1] = 204, 51  # grey 0.8, alpha 0.2
    with pytest.warns(RasterNote, match="alpha"):
        _, _, z = load_grid(picture(la, tmp_path / "la.png"))
    np.testing.assert_allclose(z, 0.8)
    rgba = np.zeros((2, 3, 4), dtype=np.uint8)
    rgba[..., 0], rgba[..., 1], rgba[..., 2], rgba[..., 3] = 255, 0, 51, 102
    with pytest.warns(RasterNote, match="alpha"):
        _, _, z = load_grid(picture(rgba, tmp_path / "rgba.png"))
    np.testing.assert_allclose(z, 0.299 + 0.114 * 0.2)
