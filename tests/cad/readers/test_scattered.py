"""Tests of trispline_cad.readers.scattered (and .columns): scattered points from text columns and arrays,
the rule telling them from height grids, chunks, notes and every refusal.

LAS/LAZ files are in test_las.py.  Every file is made here, small.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from trispline_cad.readers import (
    MIN_POINTS,
    ReaderNote,
    ScatteredPoints,
    _base,
    holds_points,
    holds_scattered,
    iter_scattered,
    load_grid,
    load_points,
    load_scattered,
)


def cloud(n=20, seed=0):
    """``n`` points of ``z = x + 10 y`` (an asymmetric plane: swapped columns give another function)."""
    rng = np.random.default_rng(seed)
    x = np.round(rng.uniform(100, 200, n), 3)
    y = np.round(rng.uniform(-50, 50, n), 3)
    return x, y, x + 10 * y


def lines(x, y, z, sep=",", fmt="{:.3f}"):
    return "".join(sep.join(fmt.format(v) for v in row) + "\n" for row in zip(x, y, z))


# --------------------------------------------------------------------------- text columns


def test_text_files_with_and_without_headers_and_any_delimiter(tmp_path):
    x, y, z = cloud()
    files = {
        "h.csv": "x,y,z\n" + lines(x, y, z),
        "plain.xyz": lines(x, y, z, sep=" "),
        "tabs.txt": "X\tY\tZ\n" + lines(x, y, z, sep="\t"),  # names in any case
        "semi.csv": "z;y;x\n" + lines(z, y, x, sep=";"),  # columns found by name
        "pipes.txt": "# exported\n\n" + lines(x, y, z, sep="|"),
        "spaces.xyz": "".join(f"  {a:.3f}   {b:.3f}\t{c:.3f}  # ok\n" for a, b, c in zip(x, y, z)),
        "crlf.csv": ("x,y,z\n" + lines(x, y, z)).replace("\n", "\r\n"),
        "quoted.csv": '"x","y","z"\n' + "".join(f'"{a:.3f}","{b:.3f}","{c:.3f}"\n' for a, b, c in zip(x, y, z)),
    }
    for name, text in files.items():
        (tmp_path / name).write_text(text)
        points = load_scattered(tmp_path / name)
        assert isinstance(points, ScatteredPoints), name
        for got, want in zip(points, (x, y, z)):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-9, err_msg=name)
            assert got.dtype == np.float64 and got.flags.c_contiguous
    (tmp_path / "bom.csv").write_bytes("\ufeffx,y,z\n".encode() + lines(x, y, z).encode())
    np.testing.assert_allclose(load_scattered(tmp_path / "bom.csv").z, z)


def test_columns_by_name_or_index_and_text_columns_left_alone(tmp_path):
    x, y, z = cloud()
    body = "".join(f"{i},{a:.3f},{b:.3f},{c:.3f},tree {i}\n" for i, (a, b, c) in enumerate(zip(x, y, z)))
    (tmp_path / "survey.csv").write_text("id,east,north,height,description\n" + body)
    for columns in (("east", "north", "height"), ("EAST", "North", "height"), (1, 2, 3), ("east", 2, "height")):
        got = load_scattered(tmp_path / "survey.csv", columns=columns)
        np.testing.assert_allclose(got.x, x)
        np.testing.assert_allclose(got.z, z)
    (tmp_path / "noheader.txt").write_text(body.replace(",", " "))
    np.testing.assert_allclose(load_scattered(tmp_path / "noheader.txt", columns=(1, 2, 3)).y, y)
    swapped = load_scattered(tmp_path / "survey.csv", columns=("north", "east", "height"))
    np.testing.assert_allclose(swapped.x, y)
    (tmp_path / "given.txt").write_text(lines(x, y, z, sep=":"))
    np.testing.assert_allclose(load_scattered(tmp_path / "given.txt", delimiter=":").x, x)


@pytest.mark.parametrize("chunk", [1, 3, 7, 1000])
def test_chunks_of_any_size_give_the_same_points_and_name_lines_across_chunks(tmp_path, chunk):
    x, y, z = cloud(25)
    text = "# header comment\nx y z\n" + lines(x, y, z, sep=" ").replace("\n", "\n# between\n", 5)
    path = tmp_path / "c.xyz"
    path.write_text(text)
    parts = list(iter_scattered(path, chunk_points=chunk))
    assert all(len(p.x) for p in parts) and len(parts) <= -(-text.count("\n") // chunk)
    np.testing.assert_allclose(np.concatenate([p.x for p in parts]), x)
    bad = text.splitlines()
    bad[20] = bad[20].split()[0] + " oops " + bad[20].split()[2]
    path.write_text("\n".join(bad) + "\n")
    with pytest.raises(ValueError, match=r"c.xyz': line 21, column 2 \(y, 'y'\): 'oops' is not a number"):
        load_scattered(path, chunk_points=chunk)


def test_a_non_number_on_line_1234_is_named_with_its_line_and_column(tmp_path):
    x, y, z = cloud(2000)
    rows = ("x,y,z\n" + lines(x, y, z)).splitlines()
    rows[1233] = rows[1233].rsplit(",", 1)[0] + ",12..5"
    path = tmp_path / "big.csv"
    path.write_text("\n".join(rows) + "\n")
    with pytest.raises(ValueError, match=r"big.csv': line 1234, column 3 \(z, 'z'\): '12..5' is not a number$"):
        load_scattered(path, chunk_points=500)


@pytest.mark.parametrize(
    "text, message",
    [
        ("x,y,z\n1,2,3\n4,5\n", r"line 3 has 2 fields, the columns chosen need 3"),
        (
            "x;y;z\n1,5;2,5;3,5\n",
            r"line 2, column 1 \(x, 'x'\): '1,5' is not a number; a decimal comma\? trispline reads "
            r"decimal points",
        ),
        ("x,y,z\n1,2,nan\n", r"line 2, column 3 \(z, 'z'\): nan is not finite; remove or fix that point"),
        ("1 2 3\n4 5 6\n7 inf 9\n", r"line 3, column 2 \(y\): inf is not finite"),
        ("1 2 3\n4 5 1e999\n", r"line 2, column 3 \(z\): inf is not finite"),
        ("1 2 3\n4 5 1_000\n", r"line 2, column 3 \(z\): '1_000' is not a number"),
        ("", r"the file is empty; scattered points are lines of x, y, z"),
        ("# only\n\n# comments\n", r"holds no data lines \(only comments or blank lines\)"),
        ("x,y,z\n", r"holds a header \(line 1\) but no data lines"),
        ("x,y,z\n1,2,3\n4,5,6\n", r"holds only 2 points; at least 6 are needed"),
        (
            "id,east,north,height\n1,2,3,4\n",
            r"its header \('id', 'east', 'north', 'height'\) has no columns named x, y and "
            r"z; say which hold x, y and z: columns=\(x, y, z\) with names of the header "
            r"or 0-based indices",
        ),
        ("1 2 3 4 5\n6 7 8 9 10\n", r"line 1 has 5 columns and no header names them; say which hold x, y and z"),
        ("1,2\n3,4\n", r"line 1 has 2 columns; scattered points need three \(x, y, z\), separated by ','"),
        ("x,x,y,z\n1,2,3,4\n", r"its header \('x', 'x', 'y', 'z'\) has no columns named x, y and z"),
    ],
)
def test_text_refusals_name_the_line_column_and_fix(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=r"bad.csv': " + message):
        load_scattered(path)


def test_the_advice_of_the_column_messages_works(tmp_path):
    x, y, z = cloud()
    (tmp_path / "a.csv").write_text(
        "id,east,north,height\n" + "".join(f"{i},{a},{b},{c}\n" for i, (a, b, c) in enumerate(zip(x, y, z)))
    )
    with pytest.raises(ValueError, match=r"columns=\(x, y, z\) with names of the header or 0-based indices"):
        load_scattered(tmp_path / "a.csv")
    np.testing.assert_allclose(load_scattered(tmp_path / "a.csv", columns=("east", "north", "height")).z, z)
    np.testing.assert_allclose(load_scattered(tmp_path / "a.csv", columns=(1, 2, 3)).z, z)
    (tmp_path / "b.txt").write_text("".join(f"{i} {a} {b} {c} 0\n" for i, (a, b, c) in enumerate(zip(x, y, z))))
    with pytest.raises(ValueError, match=r"e.g. columns=\(1, 2, 3\) for 'id x y z ...'"):
        load_scattered(tmp_path / "b.txt")
    np.testing.assert_allclose(load_scattered(tmp_path / "b.txt", columns=(1, 2, 3)).y, y)


def test_column_choices_that_do_not_fit_the_file(tmp_path):
    (tmp_path / "h.csv").write_text("x,y,z\n" + lines(*cloud()))
    (tmp_path / "n.xyz").write_text(lines(*cloud(), sep=" "))
    with pytest.raises(ValueError, match=r"h.csv': its header \('x', 'y', 'z'\) has no column 'h' for z"):
        load_scattered(tmp_path / "h.csv", columns=("x", "y", "h"))
    with pytest.raises(
        ValueError,
        match=r"n.xyz': columns names 'x' but the file has no header line; give 0-based "
        r"indices \(0 to 2\), e.g. columns=\(0, 1, 2\)",
    ):
        load_scattered(tmp_path / "n.xyz", columns=("x", "y", "z"))
    with pytest.raises(
        ValueError,
        match=r"columns asks for column index 3 for z, but line 1 has 3 columns "
        r"\(indices 0 to 2\)",
    ):
        load_scattered(tmp_path / "n.xyz", columns=(0, 1, 3))
    (tmp_path / "bin.txt").write_bytes(b"1 2 3\n\x00\x01\x02")
    with pytest.raises(ValueError, match=r"bin.txt': not a text file \(it holds NUL bytes: binary data\)"):
        load_scattered(tmp_path / "bin.txt")


@pytest.mark.parametrize(
    "options, error, message",
    [
        ({"columns": "xyz"}, ValueError, r"`columns` must be three column names or 0-based indices"),
        ({"columns": (0, 1)}, ValueError, r"`columns` must be three column names"),
        ({"columns": (0, 1, 1)}, ValueError, r"`columns` must name three different columns"),
        ({"columns": (0, 1, -1)}, ValueError, r"`columns` for z must be a 0-based index >= 0, got -1"),
        ({"columns": (0, 1, 2.0)}, TypeError, r"`columns` for z must be a name \(str\) or a 0-based index \(int\)"),
        ({"columns": (True, 1, 2)}, TypeError, r"`columns` for x must be a name"),
        ({"delimiter": ",,"}, ValueError, r"`delimiter` must be one character"),
        ({"delimiter": "."}, ValueError, r"`delimiter` must be one character"),
        ({"delimiter": 44}, TypeError, r"`delimiter` must be one character"),
        ({"classes": "ground"}, TypeError, r"`classes` must be 'auto', None, a class number or a sequence of them"),
        ({"classes": (2, 256)}, ValueError, r"`classes` must hold class numbers from 0 to 255"),
        ({"classes": (2.0,)}, TypeError, r"`classes` must hold class numbers \(ints 0 to 255"),
        ({"classes": ()}, ValueError, r"`classes` is empty"),
        ({"bbox": (0, 0, 1)}, ValueError, r"`bbox` must be \(xmin, ymin, xmax, ymax\)"),
        ({"bbox": (0, 0, np.nan, 1)}, ValueError, r"`bbox\[2\]` must be finite"),
        ({"bbox": (1, 0, 0, 1)}, ValueError, r"with xmin < xmax and ymin < ymax"),
        ({"bbox": (0, 0, "1", 1)}, TypeError, r"`bbox\[2\]` must be a real number"),
        ({"chunk_points": 0}, ValueError, r"`chunk_points` must be an int >= 1, got 0"),
        ({"chunk_points": 1.5}, TypeError, r"`chunk_points` must be an int >= 1"),
        ({"chunk_points": True}, TypeError, r"`chunk_points` must be an int >= 1"),
        ({"progress": "yes"}, TypeError, r"`progress` must be True, False or None"),
    ],
)
def test_option_refusals(tmp_path, options, error, message):
    (tmp_path / "p.xyz").write_text(lines(*cloud(), sep=" "))
    with pytest.raises(error, match=message):
        iter_scattered(tmp_path / "p.xyz", **options)  # refused at once, before iterating


def test_options_a_format_does_not_take_are_refused(tmp_path):
    (tmp_path / "p.xyz").write_text(lines(*cloud(), sep=" "))
    np.save(tmp_path / "p.npy", np.column_stack(cloud()))
    with pytest.raises(ValueError, match=r"p.xyz': classes applies to LAS/LAZ files, not to .xyz: do not give classes"):
        load_scattered(tmp_path / "p.xyz", classes=2)
    with pytest.raises(
        ValueError,
        match=r"p.npy': columns applies to text files \(.xyz, .txt, .csv\); delimiter "
        r"applies to text files .*do not give columns/delimiter",
    ):
        load_scattered(tmp_path / "p.npy", columns=(0, 1, 2), delimiter=",")
    with pytest.raises(
        ValueError,
        match=r"p.png': unknown extension '.png' for scattered points; choose one of "
        r"\.xyz, \.txt, \.csv, \.npy, \.npz, \.las, \.laz",
    ):
        (tmp_path / "p.png").write_bytes(b"")
        load_scattered(tmp_path / "p.png")
    with pytest.raises(ValueError, match=r"none.xyz': no such file"):
        load_scattered(tmp_path / "none.xyz")
    with pytest.raises(ValueError, match=r"is a directory, not a file"):
        load_scattered(tmp_path)


# --------------------------------------------------------------------------- arrays


def test_arrays_of_points(tmp_path):
    x, y, z = cloud()
    np.save(tmp_path / "f8.npy", np.column_stack([x, y, z]))
    np.save(tmp_path / "f4.npy", np.column_stack([x, y, z]).astype(np.float32))
    np.save(tmp_path / "i.npy", np.column_stack([x, y, z]).astype(np.int32))
    np.save(tmp_path / "fortran.npy", np.asfortranarray(np.column_stack([x, y, z])))
    np.savez(tmp_path / "one.npz", points=np.column_stack([x, y, z]))
    np.savez_compressed(tmp_path / "xyz.npz", x=x, y=y, z=z)
    for name in ("f8.npy", "fortran.npy", "one.npz", "xyz.npz"):
        got = load_scattered(tmp_path / name, chunk_points=7)
        for a, b in zip(got, (x, y, z)):
            np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(load_scattered(tmp_path / "f4.npy").y, y.astype(np.float32).astype(float))
    assert load_scattered(tmp_path / "i.npy").x.dtype == np.float64


def test_array_refusals(tmp_path):
    x, y, z = cloud()
    np.save(tmp_path / "four.npy", np.ones((10, 4)))
    np.save(tmp_path / "wide.npy", np.ones((3, 10)))
    np.save(tmp_path / "c.npy", np.ones((10, 3), complex))
    np.save(tmp_path / "s.npy", np.zeros(10, dtype=[("x", "f8"), ("y", "f8"), ("z", "f8")]))
    cases = {
        "four.npy": r"array 'points' has shape \(10, 4\); scattered points are an \(N, 3\) array, one row \(x, y, z\) "
        r"per point \(a height grid is read by load_grid\)",
        "wide.npy": r"array 'points' has shape \(3, 10\): scattered points are \(N, 3\), one row \(x, y, z\) per "
        r"point; save its transpose \(a.T\)",
        "c.npy": r"array 'points' must be real numbers, got dtype complex128",
        "s.npy": r"array 'points' must be real numbers, got dtype .*; "
        r"save np.column_stack\(\[a\['x'\], a\['y'\], a\['z'\]\]\)",
    }
    for name, message in cases.items():
        with pytest.raises(ValueError, match=f"{name}': {message}"):
            load_scattered(tmp_path / name)
    bad = np.column_stack([x, y, z])
    bad[13, 1] = np.nan
    np.save(tmp_path / "nan.npy", bad)
    with pytest.raises(
        ValueError,
        match=r"nan.npy': points\[13\] = \(.*, nan, .*\): its y is not finite; "
        r"remove or fix",
    ):
        load_scattered(tmp_path / "nan.npy", chunk_points=5)
    np.save(tmp_path / "cut.npy", bad)
    (tmp_path / "cut.npy").write_bytes((tmp_path / "cut.npy").read_bytes()[:-8])
    with pytest.raises(
        ValueError,
        match=r"cut.npy': truncated: its header declares 20 points \(608 bytes with the "
        r"header\), the file has 600 bytes",
    ):
        load_scattered(tmp_path / "cut.npy")
    np.savez(tmp_path / "len.npz", x=x, y=y[:-1], z=z)
    with pytest.raises(ValueError, match=r"len.npz': the arrays x, y, z must have equal lengths, got x: 20, y: 19"):
        load_scattered(tmp_path / "len.npz")
    z_inf = z.copy()
    z_inf[4] = np.inf
    np.savez(tmp_path / "inf.npz", x=x, y=y, z=z_inf)
    with pytest.raises(ValueError, match=r"inf.npz': z\[4\] = inf: its z is not finite"):
        load_scattered(tmp_path / "inf.npz")
    np.savez(tmp_path / "grid.npz", x=np.arange(3.0), y=np.arange(4.0), z=np.ones((3, 4)))
    with pytest.raises(
        ValueError,
        match=r"grid.npz': holds a height grid \(x, y 1-D, z 2-D\), not scattered points: "
        r"read it with load_grid",
    ):
        load_scattered(tmp_path / "grid.npz")
    np.savez(tmp_path / "pgrid.npz", points=np.ones((3, 4, 3)))
    with pytest.raises(ValueError, match=r"pgrid.npz': holds a grid of 3-D points .*read it with load_points"):
        load_scattered(tmp_path / "pgrid.npz")
    np.savez(tmp_path / "two.npz", a=np.ones((5, 3)), b=np.ones(5))
    with pytest.raises(
        ValueError,
        match=r"two.npz': an .npz of scattered points holds one \(N, 3\) array, or exactly "
        r"the 1-D arrays x, y, z of equal length; it holds 'a', 'b'",
    ):
        load_scattered(tmp_path / "two.npz")


def test_the_whole_file_must_hold_points_spanning_an_area(tmp_path):
    x, y, z = cloud(8)
    np.save(tmp_path / "line.npy", np.column_stack([np.full(8, 3.0), y, z]))
    with pytest.raises(ValueError, match=r"line.npy': all its 8 points have x = 3; scattered points must span an area"):
        load_scattered(tmp_path / "line.npy")
    np.save(tmp_path / "few.npy", np.column_stack([x, y, z])[: MIN_POINTS - 1])
    with pytest.raises(ValueError, match=r"few.npy': holds only 5 points; at least 6 are needed"):
        load_scattered(tmp_path / "few.npy")


def test_bbox_keeps_the_points_inside_and_says_so(tmp_path):
    x, y, z = cloud(200)
    np.save(tmp_path / "p.npy", np.column_stack([x, y, z]))
    box = (120.0, -20.0, 180.0, 30.5)
    inside = (x >= box[0]) & (x <= box[2]) & (y >= box[1]) & (y <= box[3])
    with pytest.warns(
        ReaderNote,
        match=rf"p.npy': kept the {inside.sum()} of its 200 points inside bbox "
        r"\(xmin, ymin, xmax, ymax\) = \(120, -20, 180, 30.5\)",
    ):
        got = load_scattered(tmp_path / "p.npy", bbox=box, chunk_points=17)
    np.testing.assert_array_equal(got.x, x[inside])
    np.testing.assert_array_equal(got.z, z[inside])
    edge = (float(x.min()), float(y.min()), float(x.max()), float(y.max()))
    with warnings.catch_warnings():
        warnings.simplefilter("error", ReaderNote)  # bounds included: nothing dropped, no note
        assert len(load_scattered(tmp_path / "p.npy", bbox=edge).x) == 200
    with pytest.raises(
        ValueError,
        match=r"p.npy': none of the 200 points read lie inside bbox \(xmin, ymin, xmax, "
        r"ymax\) = \(0, 0, 1, 1\); they span x 1.*, y -4.*",
    ):
        load_scattered(tmp_path / "p.npy", bbox=(0, 0, 1, 1))


def test_iteration_is_lazy_but_the_header_is_checked_at_once(tmp_path):
    np.save(tmp_path / "bad.npy", np.ones((4, 4)))
    with pytest.raises(ValueError, match="has shape"):
        iter_scattered(tmp_path / "bad.npy")  # no next() needed
    x, y, z = cloud(30)
    np.save(tmp_path / "p.npy", np.column_stack([x, y, z]))
    chunks = iter_scattered(tmp_path / "p.npy", chunk_points=10)
    first = next(chunks)
    np.testing.assert_array_equal(first.x, x[:10])
    chunks.close()  # stopping early is fine


def test_a_progress_bar_on_request(tmp_path, capsys):
    np.save(tmp_path / "p.npy", np.column_stack(cloud(30)))
    load_scattered(tmp_path / "p.npy", progress=True, chunk_points=10)
    assert "p.npy" in capsys.readouterr().err
    load_scattered(tmp_path / "p.npy", progress=False, chunk_points=10)
    load_scattered(tmp_path / "p.npy", chunk_points=10)  # default: only on a terminal, after 1 s
    assert capsys.readouterr().err == ""


def test_load_scattered_refuses_to_keep_more_than_the_memory_limit(tmp_path, monkeypatch):
    x, y, z = cloud(100)
    (tmp_path / "p.xyz").write_text(lines(x, y, z, sep=" "))
    monkeypatch.setattr(_base, "MAX_READ_BYTES", 32 * 50)
    with pytest.raises(
        ValueError,
        match=r"p.xyz': the 60 points kept so far take = 1.88 KiB, more than the reading "
        r"limit of 1.56 KiB .*read it in chunks with iter_scattered, or keep fewer "
        r"points with bbox= or classes=",
    ):
        load_scattered(tmp_path / "p.xyz", chunk_points=20)
    assert sum(len(c.x) for c in iter_scattered(tmp_path / "p.xyz", chunk_points=20)) == 100  # the advice works
    with pytest.warns(ReaderNote, match="inside bbox"):
        assert len(load_scattered(tmp_path / "p.xyz", bbox=(100, -50, 140, 50)).x) < 50  # so does the other


# --------------------------------------------------------------------------- points or grid?


def test_holds_scattered_decides_from_extension_shape_and_first_lines(tmp_path):
    x, y, z = cloud()
    make = {
        "a.xyz": lambda p: p.write_text(lines(x, y, z, sep=" ")),
        "a.txt": lambda p: p.write_text("whatever"),
        "a.las": lambda p: p.write_bytes(b""),
        "n3.npy": lambda p: np.save(p, np.ones((20, 3))),
        "n33.npy": lambda p: np.save(p, np.ones((3, 3))),  # ambiguous: (N, 3) wins
        "n4.npy": lambda p: np.save(p, np.ones((20, 4))),
        "t3.npy": lambda p: np.save(p, np.ones((3, 20))),
        "v.npy": lambda p: np.save(p, np.ones(20)),
        "pts.npz": lambda p: np.savez(p, points=np.ones((20, 3))),
        "any.npz": lambda p: np.savez(p, cloud=np.ones((20, 3))),
        "xyz1.npz": lambda p: np.savez(p, x=x, y=y, z=z),
        "xyz2.npz": lambda p: np.savez(p, x=x, y=y[:-1], z=z),  # 1-D of two lengths: a (bad) grid
        "grid.npz": lambda p: np.savez(p, x=np.arange(3.0), y=np.arange(4.0), z=np.ones((3, 4))),
        "pgrid.npz": lambda p: np.savez(p, points=np.ones((3, 4, 3))),
        "two.npz": lambda p: np.savez(p, a=np.ones((20, 3)), b=np.ones((20, 3))),
        "four.npz": lambda p: np.savez(p, a=np.ones((20, 4))),
        "header.csv": lambda p: p.write_text("x,y,z\n" + lines(x, y, z)),
        "three.csv": lambda p: p.write_text(lines(x, y, z)),  # ambiguous: three columns are points
        "four.csv": lambda p: p.write_text(lines(x, y, z, fmt="{},1")),
        "empty.csv": lambda p: p.write_text(""),
        "a.png": lambda p: p.write_bytes(b""),
    }
    expected = {
        "a.xyz": True,
        "a.txt": True,
        "a.las": True,
        "n3.npy": True,
        "n33.npy": True,
        "n4.npy": False,
        "t3.npy": False,
        "v.npy": False,
        "pts.npz": True,
        "any.npz": True,
        "xyz1.npz": True,
        "xyz2.npz": False,
        "grid.npz": False,
        "pgrid.npz": False,
        "two.npz": False,
        "four.npz": False,
        "header.csv": True,
        "three.csv": True,
        "four.csv": False,
        "empty.csv": False,
        "a.png": False,
    }
    for name, write in make.items():
        write(tmp_path / name)
    assert {name: holds_scattered(tmp_path / name) for name in make} == expected
    assert not holds_scattered(tmp_path / "missing.xyz") and not holds_scattered(tmp_path)
    assert holds_points(tmp_path / "pgrid.npz") and not holds_points(tmp_path / "pts.npz")  # one rule for both


def test_the_ambiguous_cases_read_as_the_caller_asks(tmp_path):
    """A (N, 3) .npy or a three-column .csv routes to the points, but load_grid still reads it as a grid."""
    z = np.arange(24.0).reshape(8, 3) + np.array([0.0, 0.5, 0.25])
    np.save(tmp_path / "g.npy", z)
    np.savetxt(tmp_path / "g.csv", z, delimiter=",")
    for name in ("g.npy", "g.csv"):
        assert holds_scattered(tmp_path / name)
        np.testing.assert_array_equal(load_grid(tmp_path / name)[2], z)
        points = load_scattered(tmp_path / name, chunk_points=3)
        np.testing.assert_array_equal(np.column_stack(points), z)


def test_grid_readers_point_to_the_scattered_reader(tmp_path):
    x, y, z = cloud()
    (tmp_path / "pts.csv").write_text("x,y,z\n" + lines(x, y, z))
    with pytest.raises(
        ValueError,
        match=r"pts.csv': line 1, column 1: 'x' is not a number; a header line: scattered "
        r"points \(x, y, z columns\) are read by load_scattered",
    ):
        load_grid(tmp_path / "pts.csv")
    np.savez(tmp_path / "one.npz", points=np.column_stack([x, y, z]))
    with pytest.raises(
        ValueError,
        match=r"one.npz': an .npz grid must hold exactly the arrays 'x', 'y', 'z'; missing "
        r".*; it holds scattered points \(an \(N, 3\) array\): read them with "
        r"load_scattered",
    ):
        load_grid(tmp_path / "one.npz")
    with pytest.raises(ValueError, match=r"one.npz': `points` has shape \(20, 3\): scattered points, not a grid"):
        load_points(tmp_path / "one.npz")
    np.savez(tmp_path / "xyz.npz", x=x, y=y, z=z)
    with pytest.raises(
        ValueError,
        match=r"xyz.npz': its 'z' is 1-D \(shape \(20,\)\): scattered points x, y, z, not a "
        r"grid .*read them with load_scattered",
    ):
        load_grid(tmp_path / "xyz.npz")
    assert len(load_scattered(tmp_path / "pts.csv").x) == len(load_scattered(tmp_path / "one.npz").x) == 20


def test_a_header_after_many_comment_lines_is_found(tmp_path):
    x, y, z = cloud()
    path = tmp_path / "long.xyz"
    path.write_text("# exported by a scanner\n" * 10_000 + "x y z\n" + lines(x, y, z, sep=" "))  # 240 KB first
    np.testing.assert_allclose(load_scattered(path).z, z)
    path.write_text("# exported by a scanner\n" * 50_000 + lines(x, y, z, sep=" "))  # beyond 1 MiB
    with pytest.raises(ValueError, match=r"long.xyz': holds no data lines \(only comments or blank lines\)"):
        load_scattered(path)
