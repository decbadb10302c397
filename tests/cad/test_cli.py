"""Tests of the ``trispline`` command (trispline_cad.cli)."""

from __future__ import annotations

import importlib
import os
import pathlib
import re
import subprocess
import sys
import zipfile

import numpy as np
import pytest
import trimesh
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.TopAbs import TopAbs_SOLID
from OCP.TopExp import TopExp
from OCP.TopTools import TopTools_IndexedMapOfShape
from trispline_cad.files import is_valid, read_brep, read_step
from trispline_cad.grids import load_grid

from trispline_core import TriSpline, fit

from .conftest import grid_data

cli = importlib.import_module("trispline_cad.cli")
main = cli.main


def volume(shape) -> float:
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props, 1e-9)
    return props.Mass()


def solids(shape) -> int:
    found = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_SOLID, found)
    return found.Extent()


@pytest.fixture
def grid(tmp_path):
    x, y, z = grid_data()
    path = tmp_path / "grid.npz"
    np.savez(path, x=x, y=y, z=z)
    return path


@pytest.fixture
def out(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    return folder


def exact_volume(path, base):
    """The exact volume under the spline that the default ``--method auto`` fits (on this coarse
    6×5-cell grid the recursion overshoots by 5.2 %, so that is the smoothing fit)."""
    s, _ = fit(*load_grid(path), method="auto")
    x0, x1, y0, y1 = s.bounds
    return s.integral() - base * (x1 - x0) * (y1 - y0)


def fails(capsys, argv, folder, code=2):
    """Run main(argv), expecting one error line, no traceback and no new file in ``folder``."""
    before = sorted(os.listdir(folder))
    rc = main([str(a) for a in argv])
    captured = capsys.readouterr()
    assert rc == code
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("trispline: error: ")
    assert "Traceback" not in captured.err
    assert captured.out == ""
    assert sorted(os.listdir(folder)) == before
    return lines[0]


# --------------------------------------------------------------------------- build: outputs


def test_build_step_solid(capsys, grid, out):
    rc = main(["build", str(grid), "--output", str(out / "s.step"), "--base", "0"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "s.step: exact solid, 65 faces" in text and "6×5 cells" in text
    shape = read_step(out / "s.step")
    assert solids(shape) == 1 and is_valid(shape)
    assert volume(shape) == pytest.approx(exact_volume(grid, 0.0), rel=1e-7)
    assert sorted(os.listdir(out)) == ["s.step"]


def test_build_step_solid_with_a_face_per_cell(capsys, grid, out):
    """--faces cell: the same exact solid with one face per cell (30 + 5 instead of 60 + 5)."""
    rc = main(["build", str(grid), "--output", str(out / "c.step"), "--base", "0", "--faces", "cell"])
    assert rc == 0
    assert "c.step: exact solid, 35 faces" in capsys.readouterr().out
    shape = read_step(out / "c.step")
    assert solids(shape) == 1 and is_valid(shape)
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props, 1e-10)
    assert props.Mass() == pytest.approx(exact_volume(grid, 0.0), rel=1e-9)
    line = fails(capsys, ["build", grid, "-o", out / "d.step", "--faces", "cells"], out)
    assert "--faces" in line and "'cell'" in line


def test_build_brep_shell_without_base(capsys, grid, out):
    assert main(["build", str(grid), "-o", str(out / "s.brep"), "--quiet"]) == 0
    assert capsys.readouterr().out == ""
    shape = read_brep(out / "s.brep")
    assert solids(shape) == 0 and is_valid(shape)


def test_build_bspline_solid_with_preview(capsys, grid, out):
    rc = main(
        [
            "build",
            str(grid),
            "-o",
            str(out / "b.stp"),
            "--base",
            "1",
            "--surface",
            "bspline",
            "--tolerance",
            "1e-3",
            "--preview",
            str(out / "b.png"),
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "B-spline solid" in text and "deviation at the data" in text and "b.png: preview" in text
    shape = read_step(out / "b.stp")
    assert solids(shape) == 1 and is_valid(shape)
    area = np.ptp(grid_data()[0]) * np.ptp(grid_data()[1])
    assert abs(volume(shape) - exact_volume(grid, 1.0)) <= 1e-3 * area
    assert (out / "b.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("ext", ["stl", "ply", "glb"])
def test_build_mesh_solid(capsys, grid, out, ext):
    assert main(["build", str(grid), "-o", str(out / f"m.{ext}"), "--base", "0", "--samples", "3"]) == 0
    assert "closed mesh" in capsys.readouterr().out
    mesh = trimesh.load(out / f"m.{ext}", force="mesh")
    assert mesh.is_watertight
    assert len(mesh.vertices) == 19 * 16 + 2 * (18 + 15) + 1
    assert mesh.volume == pytest.approx(exact_volume(grid, 0.0), rel=1e-3)


def test_build_open_mesh_3mf(capsys, grid, out):
    assert main(["build", str(grid), "-o", str(out / "m.3mf")]) == 0
    assert "open mesh, 143 vertices, 240 triangles" in capsys.readouterr().out
    with zipfile.ZipFile(out / "m.3mf") as archive:
        assert archive.read("3D/3dmodel.model").count(b"<vertex ") == 13 * 11


def test_build_from_npy_and_csv_with_spacing(capsys, tmp_path, out):
    z = grid_data()[2]
    np.save(tmp_path / "z.npy", z)
    np.savetxt(tmp_path / "z.csv", z, delimiter=",")
    for name in ("z.npy", "z.csv"):
        rc = main(
            [
                "build",
                str(tmp_path / name),
                "-o",
                str(out / f"{name}.stl"),
                "--dx",
                "0.5",
                "--dy",
                "2",
                "--base",
                "0",
                "-q",
            ]
        )
        assert rc == 0
        mesh = trimesh.load(out / f"{name}.stl", force="mesh")
        np.testing.assert_allclose(mesh.bounds[:, :2], [[0, 0], [3.0, 10.0]], atol=1e-6)


def test_preview_command(capsys, grid, out):
    for style in ("shaded", "contours"):
        assert main(["preview", str(grid), "--output", str(out / f"{style}.png"), "--style", style]) == 0
        assert f"{style} preview" in capsys.readouterr().out
        assert (out / f"{style}.png").stat().st_size > 1000


def test_help_and_exit_codes(capsys):
    assert main(["--help"]) == 0
    text = capsys.readouterr().out
    assert "build" in text and "demo" in text and "preview" in text
    assert main(["build", "--help"]) == 0
    assert "one ROW per x node" in " ".join(capsys.readouterr().out.split())


# --------------------------------------------------------------------------- build: bad input


def test_missing_corrupt_and_truncated_input(capsys, tmp_path, grid, out):
    target = ["-o", out / "s.step"]
    assert "no such file" in fails(capsys, ["build", tmp_path / "none.npz", *target], out)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(np.random.default_rng(1).bytes(300))
    assert "not a valid .npz archive" in fails(capsys, ["build", junk, *target], out)
    cut = tmp_path / "cut.npz"
    cut.write_bytes(grid.read_bytes()[: grid.stat().st_size // 2])
    assert "cut.npz" in fails(capsys, ["build", cut, *target], out)
    assert "is a directory" in fails(capsys, ["build", tmp_path, *target], out)
    wrong = tmp_path / "grid.dat"
    wrong.write_text("1,2\n3,4\n")
    line = fails(capsys, ["build", wrong, *target], out)
    assert "unknown input extension '.dat'; grids: .npz" in line and "scattered points: .xyz" in line
    wrong = tmp_path / "grid.txt"  # .txt holds x, y, z columns
    wrong.write_text("1,2\n3,4\n")
    assert "line 1 has 2 columns; scattered points need three (x, y, z)" in fails(
        capsys, ["build", wrong, *target], out
    )


def test_wrong_shapes_nan_and_bad_axes(capsys, tmp_path, out):
    x, y, z = grid_data()
    cases = {
        "shape.npz": (dict(x=x, y=y, z=z[:-1]), "`z` must have shape (7, 6), got (6, 6)"),
        "nan.npz": (
            dict(x=x, y=y, z=np.where(np.arange(z.size).reshape(z.shape) == 9, np.nan, z)),
            "`z` must be finite; z[1, 3] = nan",
        ),
        "order.npz": (dict(x=x[[0, 2, 1, 3, 4, 5, 6]], y=y, z=z), "`x` must be strictly increasing; x[2]"),
        "extra.npz": (dict(x=x, y=y, z=z, w=z), "unexpected 'w'"),
        "missing.npz": (dict(x=x, z=z), "missing 'y'"),
        "text.npz": (dict(x=x, y=y, z=z.astype(str)), "array 'z' must be real numbers"),
        "flat.npz": (dict(x=x, y=y, z=z.ravel()), "array 'z' must be 2-D"),
    }
    for name, (arrays, message) in cases.items():
        np.savez(tmp_path / name, **arrays)
        line = fails(capsys, ["build", tmp_path / name, "-o", out / "s.stl"], out)
        assert message in line and name in line, line


def test_object_arrays_are_never_unpickled(capsys, tmp_path, out):
    x, y, z = grid_data()
    np.savez(tmp_path / "obj.npz", x=x, y=y, z=np.array([[1, "a"], [None, 2]], dtype=object))
    line = fails(capsys, ["build", tmp_path / "obj.npz", "-o", out / "s.stl"], out)
    assert "holds Python objects" in line


def test_csv_errors(capsys, tmp_path, out):
    (tmp_path / "text.csv").write_text("1, 2, 3\n4, five, 6\n")
    assert "line 2, column 2 (y): 'five' is not a number" in fails(
        capsys, ["build", tmp_path / "text.csv", "-o", out / "s.stl"], out
    )
    (tmp_path / "ragged.csv").write_text("1, 2, 3\n4, 5\n")  # three columns: x, y, z points
    assert "line 2 has 2 fields, the columns chosen need 3" in fails(
        capsys, ["build", tmp_path / "ragged.csv", "-o", out / "s.stl"], out
    )
    (tmp_path / "grid.csv").write_text("1, 2, 3, 4\n4, 5, 6\n")  # four columns: a height grid
    assert "line 2 has 3 values but the first row has 4" in fails(
        capsys, ["build", tmp_path / "grid.csv", "-o", out / "s.stl"], out
    )
    (tmp_path / "word.csv").write_text("1, 2, 3, 4\n4, five, 6, 7\n")
    assert "line 2, column 2: 'five' is not a number" in fails(
        capsys, ["build", tmp_path / "word.csv", "-o", out / "s.stl"], out
    )


def test_bad_outputs(capsys, tmp_path, grid, out):
    assert "unknown output extension '.iges'" in fails(capsys, ["build", grid, "-o", out / "s.iges"], out)
    (out / "dir.step").mkdir()
    assert "is a directory" in fails(capsys, ["build", grid, "-o", out / "dir.step"], out)
    assert "does not exist" in fails(capsys, ["build", grid, "-o", out / "no" / "s.step"], out)
    (out / "file").write_text("")
    assert "is not a directory" in fails(capsys, ["build", grid, "-o", out / "file" / "s.step"], out)
    args = ["build", grid, "-o", out / "a.stl", "--preview", out / "a.jpg"]
    assert "--preview: unknown output extension '.jpg'" in fails(capsys, args, out)


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_output_directory(capsys, tmp_path, grid):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        assert "is not writable" in fails(capsys, ["build", grid, "-o", locked / "s.step"], locked)
    finally:
        locked.chmod(0o700)


def test_directory_not_writable_even_for_root(capsys, grid):
    """sysfs refuses new files to everyone, root included: the case the chmod test cannot show as root."""
    sysfs = pathlib.Path("/sys")
    if not sysfs.is_dir():
        pytest.skip("needs a Linux /sys")
    assert "cannot write in directory '/sys'" in fails(capsys, ["build", grid, "-o", sysfs / "s.step"], sysfs)


def test_base_above_the_surface(capsys, grid, out):
    for name in ("s.step", "s.stl", "s.brep"):
        line = fails(capsys, ["build", grid, "-o", out / name, "--base", "3.5"], out)
        assert "`base` = 3.5 must lie below the surface" in line


def test_inconsistent_options(capsys, grid, out):
    assert "--samples applies to mesh outputs" in fails(
        capsys, ["build", grid, "-o", out / "s.step", "--samples", "3"], out
    )
    assert "--surface applies to B-rep outputs" in fails(
        capsys, ["build", grid, "-o", out / "s.stl", "--surface", "exact"], out
    )
    assert "--samples must be an integer >= 1, got 0" in fails(
        capsys, ["build", grid, "-o", out / "s.stl", "--samples", "0"], out
    )
    assert "needs method='global'" in fails(
        capsys, ["build", grid, "-o", out / "s.stl", "--method", "recursion", "--smoothing", "0.5"], out
    )
    assert "must be a number >= 0 or 'auto'" in fails(
        capsys, ["build", grid, "-o", out / "s.stl", "--smoothing", "lots"], out
    )
    assert "invalid choice: 'fast'" in fails(capsys, ["build", grid, "-o", out / "s.stl", "--method", "fast"], out)
    assert "must be a positive number" in fails(capsys, ["build", grid, "-o", out / "s.stl", "--dx", "-1"], out)
    assert "do not give dx/dy" in fails(capsys, ["build", grid, "-o", out / "s.stl", "--dx", "2"], out)
    assert "required: INPUT, --output" in fails(capsys, ["build"], out)
    assert "invalid choice: 'bake'" in fails(capsys, ["bake"], out)


def test_exact_brep_size_limit_is_checked_before_building(capsys, grid, out, monkeypatch):
    brep = importlib.import_module("trispline_cad.brep")
    monkeypatch.setattr(brep.exact, "MAX_EXACT_FACES", 50)
    built = []
    monkeypatch.setattr(brep, "make_solid", lambda *a: built.append(a))
    line = fails(capsys, ["build", grid, "-o", out / "s.step", "--base", "0", "--surface", "exact"], out)
    assert "60 faces, more than the limit of 50; use --surface bspline or a mesh output" in line
    assert built == []


def test_mode_auto_is_exact_on_small_grids_and_bspline_beyond_and_says_why(capsys, grid, out, monkeypatch):
    from trispline_cad import cli

    assert cli.main(["build", str(grid), "-o", str(out / "a.step"), "--base", "0"]) == 0, capsys.readouterr()
    said = capsys.readouterr()
    text = said.out + said.err
    assert "exact solid" in text and "--surface auto: 60 faces <= 5000" in text and "spline grid 6×5 cells" in text
    brep = importlib.import_module("trispline_cad.brep")
    monkeypatch.setattr(brep, "AUTO_EXACT_FACES", 50)  # the data grid's part is too big: a compact grid
    assert cli.main(["build", str(grid), "-o", str(out / "b.step"), "--base", "0", "--tolerance", "0.01"]) == 0
    text = capsys.readouterr().out
    assert "exact solid" in text and "the data grid's 6×5 cells would be 60 exact faces" in text
    cells = [int(v) for v in text.split("spline grid ")[1].split(" cells")[0].split("×")]
    assert 2 * cells[0] * cells[1] <= 50
    monkeypatch.setattr(brep, "AUTO_EXACT_FACES", 10)  # even the compact grid's: B-spline faces
    assert cli.main(["build", str(grid), "-o", str(out / "c.step"), "--base", "0", "--tolerance", "0.01"]) == 0
    text = capsys.readouterr().out
    assert "B-spline solid" in text and "exact faces would be more than 10" in text
    rms = float(text.split("deviation at the data RMS ")[1].split(",")[0])
    assert rms <= 0.01


def test_a_failure_after_writing_removes_the_written_files(capsys, grid, out, monkeypatch):
    preview = importlib.import_module("trispline_cad.preview")

    def broken(*args, **kwargs):
        raise ValueError("no room for pictures")

    monkeypatch.setattr(preview, "render", broken)
    line = fails(capsys, ["build", grid, "-o", out / "s.stl", "--preview", out / "s.png"], out)
    assert "no room for pictures" in line


def test_a_late_failure_keeps_the_users_existing_files(capsys, grid, out, monkeypatch):
    """All outputs are published together: a failing preview must not cost the old STL."""
    preview = importlib.import_module("trispline_cad.preview")
    (out / "keep.stl").write_text("OLD")
    (out / "keep.png").write_text("OLD PNG")

    def broken(*args, **kwargs):
        raise ValueError("no room for pictures")

    monkeypatch.setattr(preview, "render", broken)
    fails(capsys, ["build", grid, "-o", out / "keep.stl", "--preview", out / "keep.png"], out)
    assert (out / "keep.stl").read_text() == "OLD"
    assert (out / "keep.png").read_text() == "OLD PNG"


def test_unexpected_errors_one_line_or_traceback_with_debug(capsys, grid, out, monkeypatch):
    mesh = importlib.import_module("trispline_cad.mesh")

    def broken(*args, **kwargs):
        raise RuntimeError("kernel\npanic")

    monkeypatch.setattr(mesh, "to_mesh", broken)
    line = fails(capsys, ["build", grid, "-o", out / "s.stl"], out, code=1)
    assert line == ("trispline: error: unexpected RuntimeError: kernel panic (run with --debug for the traceback)")
    with pytest.raises(RuntimeError, match="kernel"):
        main(["build", str(grid), "-o", str(out / "s.stl"), "--debug"])
    assert os.listdir(out) == []


def test_progress_bar_only_on_a_terminal(monkeypatch):
    class Terminal:
        def isatty(self):
            return True

        def write(self, text):
            pass

        def flush(self):
            pass

    monkeypatch.setattr(sys, "stderr", Terminal())
    assert not cli._Progress(3, quiet=False).bar.disable
    assert cli._Progress(3, quiet=True).bar.disable
    monkeypatch.undo()
    assert cli._Progress(3, quiet=False).bar.disable  # pytest's stderr is no terminal


def test_demo_refuses_a_file_as_outdir(capsys, tmp_path):
    (tmp_path / "taken").write_text("")
    assert "exists and is not a directory" in fails(capsys, ["demo", "--outdir", tmp_path / "taken"], tmp_path)


# --------------------------------------------------------------------------- the real console script


@pytest.mark.slow
def test_demo_console_script(tmp_path):
    script = pathlib.Path(sys.executable).with_name("trispline")
    if not script.exists():
        pytest.skip("the trispline console script is not installed next to this Python")
    outdir = tmp_path / "demo"
    run = subprocess.run(
        [str(script), "demo", "--outdir", str(outdir)], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""  # no progress bar without a terminal
    for name in ("demo.step", "demo.stl", "demo.png"):
        assert str(outdir / name) in run.stdout
    assert "exact solid, 773 faces" in run.stdout
    assert sorted(os.listdir(outdir)) == ["demo.png", "demo.step", "demo.stl"]
    shape = read_step(outdir / "demo.step")
    assert solids(shape) == 1 and is_valid(shape)
    exact = TriSpline(*load_grid(cli.demo_grid_path())).integral()
    assert volume(shape) == pytest.approx(exact, rel=1e-7)
    mesh = trimesh.load(outdir / "demo.stl", force="mesh")
    assert mesh.is_watertight and mesh.volume == pytest.approx(exact, rel=1e-3)


def test_method_and_smoothing_are_passed_to_the_core_policy(capsys, grid, out, monkeypatch):
    seen = []
    import trispline_core

    policy = trispline_core.fit

    def recorder(x, y, z, **options):
        seen.append(options)
        result = policy(x, y, z, **options)
        seen.append(result[1])
        return result

    monkeypatch.setattr(trispline_core, "fit", recorder)  # the CLI imports it when it fits
    assert main(["build", str(grid), "-o", str(out / "a.stl"), "--method", "global", "--smoothing", "auto", "-q"]) == 0
    assert main(["build", str(grid), "-o", str(out / "b.stl"), "--method", "global", "--smoothing", "0.25", "-q"]) == 0
    assert main(["preview", str(grid), "-o", str(out / "c.png"), "-q"]) == 0
    assert seen[0::2] == [
        {"method": "global", "smoothing": "auto"},
        {"method": "global", "smoothing": 0.25},
        {"method": "auto", "smoothing": None},
    ]
    assert seen[1].smoothing_by == "gcv" and seen[3].smoothing == 0.25
    # preview's default --method auto: the recursion, then (it overshoots on this coarse grid) smoothing
    assert seen[5].method == "smoothing" and "recursion overshot" in seen[5].fallback


def test_build_step_without_pcurves_is_smaller_and_valid(capsys, grid, out):
    assert main(["build", str(grid), "-o", str(out / "with.step"), "--base", "-10", "-q"]) == 0
    assert main(["build", str(grid), "-o", str(out / "without.step"), "--base", "-10", "-q", "--no-pcurves"]) == 0
    assert (out / "without.step").stat().st_size < 0.8 * (out / "with.step").stat().st_size
    shape = read_step(out / "without.step")
    assert is_valid(shape)
    assert "--no-pcurves applies to STEP outputs" in fails(
        capsys, ["build", grid, "-o", out / "a.stl", "--no-pcurves"], out
    )


@pytest.mark.parametrize(
    "argv, value",
    [
        (["--base", "-1e-3"], -1e-3),
        (["--base", "-5"], -5.0),
        (["--base=-1e-3"], -1e-3),
        (["--base", "-1E+2"], -100.0),
        (["--base", "-.5e1"], -5.0),
        (["--bas", "-2e-1"], -0.2),
    ],
)
def test_negative_numbers_with_exponents_are_option_values(argv, value):
    args = cli.build_parser().parse_args(["build", "g.npz", "-o", "a.stl", *argv])
    assert args.base == value


@pytest.mark.parametrize(
    "option, message",
    [
        ("--tolerance", "must be a number > 0 (units of z) or a percentage"),
        ("--dx", "must be a positive number"),
        ("--dy", "must be a positive number"),
        ("--smoothing", "must be a number >= 0"),
        ("--samples", "invalid int value"),
        ("--base", "must be finite"),
    ],
)
def test_negative_numbers_reach_every_numeric_options_own_check(capsys, out, option, message):
    value = "-inf" if option == "--base" else "-1e-3"
    line = fails(capsys, ["build", "g.npz", "-o", out / "a.stl", option, value], out)
    assert message in line and "expected one argument" not in line


def test_every_numeric_option_is_listed_for_negative_numbers():
    numeric = {
        cli._positive,
        cli._finite,
        cli._smoothing,
        cli._nonzero,
        cli._tolerance,
        cli._finite_nonneg,
        cli._bbox,
        int,
    }
    parser = cli.build_parser()
    found = set()
    for sub in parser._subparsers._group_actions[0].choices.values():
        found |= {a.option_strings[0] for a in sub._actions if a.type in numeric}
    assert found == set(cli._NUMERIC_OPTIONS)


def test_negative_base_with_exponent_builds(grid, out):
    assert main(["build", str(grid), "-o", str(out / "a.stl"), "--base", "-1e1", "-q"]) == 0
    assert (out / "a.stl").stat().st_size > 0


@pytest.mark.parametrize("name", ["a.stl", "a.step", "a.ply", "a.3mf"])
def test_a_base_too_far_for_finite_geometry_is_refused(capsys, grid, out, name):
    line = fails(capsys, ["build", grid, "-o", out / name, "--base=-1e300"], out)
    assert "must lie within ±1e+100" in line


def test_a_base_too_far_is_refused_by_the_brep_api(small_spline):
    from trispline_cad.brep import make_solid

    with pytest.raises(ValueError, match=r"`base` = -1e\+300 is beyond ±1e\+100"):
        make_solid(small_spline, -1e300)


def test_the_clis_copies_of_core_constants_agree():
    from trispline_cad import brep, cli

    import trispline_core

    assert cli._FIT_METHODS == tuple(trispline_core.FIT_METHODS)
    assert cli._RINGING_THRESHOLD == trispline_core.RINGING_THRESHOLD
    assert cli._SURFACES == tuple(brep.SURFACES)
    assert cli._AUTO_EXACT_FACES == brep.AUTO_EXACT_FACES
    assert cli._FACES == tuple(brep.exact.FACES)


def test_help_and_argument_errors_import_neither_numba_nor_occ():
    import subprocess
    import sys

    code = (
        "import sys\nfrom trispline_cad.cli import main\n"
        "for argv in (['--help'], ['build', 'missing.npz', '-o', 'x.stl', '--base', 'abc'],\n"
        "             ['build', 'missing.tif', '-o', 'x.obj'], ['build', 'a.png', '-o', 'x.stl', '--size', 'x']):\n"
        "    try:\n        main(argv)\n    except SystemExit:\n        pass\n"
        "heavy = sorted(m for m in ('numba', 'OCP', 'cadquery', 'trimesh', 'trispline_core', 'tifffile', 'PIL')\n"
        "               if m in sys.modules)\n"
        "print('HEAVY', heavy)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert "HEAVY []" in out.stdout, out.stdout + out.stderr


def test_importing_the_package_before_cadquery_still_registers_the_workplane_method():
    import subprocess
    import sys

    code = "import trispline_cad\nimport cadquery as cq\nprint(hasattr(cq.Workplane, 'trispline'))\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.stdout.strip() == "True", out.stderr


# --------------------------------------------------------------------------- rasters and OBJ


def test_build_obj_solid(capsys, grid, out):
    assert main(["build", str(grid), "-o", str(out / "part.obj"), "--base", "0"]) == 0
    assert "part.obj: closed mesh" in capsys.readouterr().out
    mesh = trimesh.load(out / "part.obj", force="mesh", process=False)
    assert mesh.is_watertight
    assert mesh.volume == pytest.approx(exact_volume(grid, 0.0), rel=1e-3)
    assert sorted(os.listdir(out)) == ["part.obj"]


def _geotiff(path, rows, nodata=None):
    """A north-up GeoTIFF: 2 × 3 m pixels, the top-left corner at (500, 800), pixel is area."""
    tags = [(33550, "d", 3, (2.0, 3.0, 0.0)), (33922, "d", 6, (0, 0, 0, 500.0, 800.0, 0))]
    if nodata is not None:
        tags.append((42113, "s", 0, nodata, True))
    import tifffile

    tifffile.imwrite(path, np.asarray(rows, dtype=np.float32), extratags=tags)
    return path


def test_build_geotiff_comes_out_north_up(capsys, tmp_path, out):
    xc = 500 + 2.0 * (np.arange(6) + 0.5)
    yc = 800 - 3.0 * (np.arange(5) + 0.5)
    rows = xc[None, :] + 10 * yc[:, None] - 8000  # z = x + 10 y - 8000: north is higher
    dem = _geotiff(tmp_path / "dem.tif", rows)
    assert main(["build", str(dem), "-o", str(out / "dem.stl"), "--method", "recursion", "-q"]) == 0
    mesh = trimesh.load(out / "dem.stl", force="mesh")
    np.testing.assert_allclose(mesh.bounds[:, :2], [[501, 786.5], [511, 798.5]], rtol=1e-6)
    v = mesh.vertices  # a plane is reproduced: z = x + 10 y - 8000
    np.testing.assert_allclose(v[:, 2], v[:, 0] + 10 * v[:, 1] - 8000, atol=1e-3)
    assert main(["build", str(dem), "-o", str(out / "flip.stl"), "--flip-y", "--method", "recursion", "-q"]) == 0
    v = trimesh.load(out / "flip.stl", force="mesh").vertices
    np.testing.assert_allclose(v[:, 2], v[:, 0] + 10 * (786.5 + 798.5 - v[:, 1]) - 8000, atol=1e-3)


def test_build_asc_with_voids_fills_them_and_interpolation_is_refused(capsys, tmp_path, out):
    rows = np.add.outer(np.arange(5.0)[::-1], np.arange(6.0)) ** 2 / 10
    rows[2, 3] = -9999
    body = "\n".join(" ".join(f"{v:g}" for v in row) for row in rows)
    path = tmp_path / "dem.asc"
    path.write_text(f"ncols 6\nnrows 5\nxllcenter 0\nyllcenter 0\ncellsize 1\nNODATA_value -9999\n{body}\n")
    assert main(["build", str(path), "-o", str(out / "dem.stl"), "--base", "-1"]) == 0
    text = capsys.readouterr().out
    assert "method smoothing" in text and "smoothing λ = " in text and "1 void filled" in text
    line = fails(capsys, ["build", path, "-o", out / "r.stl", "--method", "recursion"], out)
    assert "1 void (NODATA or NaN) and the recursion needs every node; use --method auto" in line
    line = fails(capsys, ["build", path, "-o", out / "g.stl", "--method", "global"], out)
    assert "use --smoothing auto (or a λ) to fill them" in line
    bad = tmp_path / "bad.asc"
    bad.write_text("ncols 6\nnrows five\n")
    assert "bad.asc': line 2: header field 'nrows' needs one number, got 'five'" in fails(
        capsys, ["build", bad, "-o", out / "b.stl"], out
    )


def test_build_png_heightmap_with_size_and_z_scale(capsys, tmp_path, out):
    from PIL import Image

    picture = np.zeros((3, 5), dtype=np.uint16)
    picture[0, -1] = 65535  # the top right corner is white
    Image.fromarray(picture).save(tmp_path / "h.png")
    for flip, corner in ((False, [40.0, 20.0]), (True, [40.0, 0.0])):
        argv = [
            "build",
            str(tmp_path / "h.png"),
            "-o",
            str(out / "h.obj"),
            "--size",
            "40x20",
            "--z-scale",
            "3",
            "--method",
            "recursion",
            "-q",
        ] + (["--flip-y"] if flip else [])
        assert main(argv) == 0
        mesh = trimesh.load(out / "h.obj", force="mesh", process=False)
        np.testing.assert_allclose(mesh.bounds[:, :2], [[0, 0], [40, 20]])
        top = mesh.vertices[np.argmax(mesh.vertices[:, 2])]
        np.testing.assert_allclose(top, corner + [3.0])


def test_colour_notes_are_printed_unless_quiet(capsys, tmp_path, out):
    from PIL import Image

    rgb = np.zeros((3, 4, 3), dtype=np.uint8)
    rgb[1, 1] = (200, 10, 10)
    Image.fromarray(rgb).save(tmp_path / "c.png")
    assert main(["build", str(tmp_path / "c.png"), "-o", str(out / "c.stl")]) == 0
    err = capsys.readouterr().err
    assert "trispline: note: '" in err and "c.png': a colour image: its heights are the luminance" in err
    assert main(["build", str(tmp_path / "c.png"), "-o", str(out / "c.stl"), "-q"]) == 0
    assert capsys.readouterr().err == ""


def test_raster_option_and_input_errors(capsys, tmp_path, out):
    rows = np.arange(12.0).reshape(3, 4)
    dem = _geotiff(tmp_path / "dem.tif", rows)
    assert "dem.tif': a GeoTIFF carries its own x, y and heights; do not give z_scale" in fails(
        capsys, ["build", dem, "-o", out / "a.stl", "--z-scale", "2"], out
    )
    assert "must be WIDTH or WIDTHxHEIGHT" in fails(capsys, ["build", dem, "-o", out / "a.stl", "--size", "4x-1"], out)
    assert "must be a nonzero finite number, got '0'" in fails(
        capsys, ["build", dem, "-o", out / "a.stl", "--z-scale", "0"], out
    )
    for name, data in (
        ("junk.tif", b"II*\x00junk"),
        ("junk.png", b"\x89PNG\r\n\x1a\n" + bytes(30)),
        ("junk.asc", b"\xff\xfe"),
    ):
        (tmp_path / name).write_bytes(data)
        line = fails(capsys, ["build", tmp_path / name, "-o", out / "a.stl"], out)
        assert name in line


@pytest.mark.parametrize(
    "text, value", [("100", 100.0), ("100x60", (100.0, 60.0)), ("2.5X1e1", (2.5, 10.0)), ("100 × 60", (100.0, 60.0))]
)
def test_size_option(text, value):
    assert cli.build_parser().parse_args(["build", "a.png", "-o", "a.stl", "--size", text]).size == value


def test_negative_z_scale_is_an_option_value():
    args = cli.build_parser().parse_args(["build", "a.png", "-o", "a.stl", "--z-scale", "-2e-1"])
    assert args.z_scale == -0.2


def test_help_states_the_row_order():
    text = " ".join(cli.build_parser()._subparsers._group_actions[0].choices["build"].format_help().split())
    assert "their first row is the northern edge, y increases northwards" in text
    assert ".obj" in text and ".asc" in text and ".png" in text


def _tube_points(tmp_path, closed=True):
    turn = 2 * np.pi if closed else 1.9 * np.pi
    a, b = np.meshgrid(np.linspace(0, 1, 7), np.linspace(0, turn, 13), indexing="ij")
    P = np.stack([np.cos(b) * (1 + a), np.sin(b) * (1 + a), 4 * a], axis=-1)
    if closed:
        P[:, -1] = P[:, 0]
    path = tmp_path / "tube.npz"
    np.savez(path, points=P)
    return path, P


def test_build_points_writes_the_exact_surface_through_them(tmp_path, capsys):
    from OCP.BRepCheck import BRepCheck_Analyzer
    from trispline_cad import cli, read_step

    path, P = _tube_points(tmp_path)
    out = tmp_path / "tube.step"
    assert cli.main(["build", str(path), "-o", str(out), "--periodic", "v"]) == 0
    said = capsys.readouterr().out
    assert "exact shell, 144 faces; through 7×13 points, closed along v" in said
    shape = read_step(out)
    assert BRepCheck_Analyzer(shape).IsValid()
    torus = tmp_path / "torus.npz"
    a, b = np.meshgrid(np.linspace(0, 2 * np.pi, 13), np.linspace(0, 2 * np.pi, 9), indexing="ij")
    T = np.stack([(3 + np.cos(b)) * np.cos(a), (3 + np.cos(b)) * np.sin(a), np.sin(b)], axis=-1)
    T[-1], T[:, -1] = T[0], T[:, 0]
    np.savez(torus, points=T)
    assert cli.main(["build", str(torus), "-o", str(tmp_path / "torus.stl"), "--periodic", "uv"]) == 0
    assert "exact solid, 192 faces, volume" in capsys.readouterr().out
    # one face per cell: half the faces, the same solid
    cells = tmp_path / "torus_cells.step"
    assert cli.main(["build", str(torus), "-o", str(cells), "--periodic", "uv", "--faces", "cell"]) == 0
    assert "exact solid, 96 faces, volume" in capsys.readouterr().out
    assert BRepCheck_Analyzer(read_step(cells)).IsValid()


def test_build_points_on_an_uneven_closed_grid_fits_and_says_how_far_it_is(tmp_path, capsys):
    """A bottle with uneven angular steps has no exact C¹ interpolant on chord parameters (issue 24
    item 4): the summary names the least-squares fit's largest deviation, the warning the way to an
    interpolant, and following it (--parameters uniform) interpolates."""
    from trispline_cad import cli

    rng = np.random.default_rng(0)
    t = np.linspace(0, 2 * np.pi, 21)
    t[1:-1] += 0.05 * (2 * np.pi / 20) * rng.uniform(-1, 1, 19)
    h = np.linspace(0, 60, 21)
    r = 10 + 15 * np.sin(np.pi * h / 60) ** 2
    P = np.stack([r[None, :] * np.cos(t[:, None]), r[None, :] * np.sin(t[:, None]), np.broadcast_to(h, (21, 21))], -1)
    P[-1] = P[0]
    path = tmp_path / "bottle.npz"
    np.savez(path, points=P)
    assert cli.main(["build", str(path), "-o", str(tmp_path / "b.step"), "--periodic", "u"]) == 0
    said = capsys.readouterr()
    deviation = float(
        re.search(r"least squares in the C¹ space .*largest deviation ([0-9.e+-]+) at the points", said.out).group(1)
    )
    assert 0 < deviation < 1e-2
    assert "warning: the closed grid has no exact C¹ interpolant" in said.err and "--parameters uniform" in said.err
    assert (
        cli.main(["build", str(path), "-o", str(tmp_path / "u.step"), "--periodic", "u", "--parameters", "uniform"])
        == 0
    )
    said = capsys.readouterr()
    assert "uniform parameters, interpolating" in said.out and "warning" not in said.err


def test_build_points_refuses_what_does_not_apply(tmp_path, capsys):
    from trispline_cad import cli

    path, _ = _tube_points(tmp_path, closed=False)
    out = tmp_path / "t.step"
    for extra, message in (
        (["--base", "0"], "--base does not apply to a grid of 3-D points"),
        (["--surface", "bspline"], "--surface bspline does not apply"),
        (["--periodic", "v"], "periodic along v needs the last node column to repeat the first"),
    ):
        assert cli.main(["build", str(path), "-o", str(out)] + extra) == 2
        assert message in capsys.readouterr().err
        assert not out.exists()
    grid = tmp_path / "g.npz"
    np.savez(grid, x=np.arange(4.0), y=np.arange(3.0), z=np.zeros((4, 3)))
    assert cli.main(["build", str(grid), "-o", str(out), "--periodic", "u"]) == 2
    assert "--periodic applies to grids of 3-D points" in capsys.readouterr().err
    bad = tmp_path / "bad.npz"
    np.savez(bad, points=np.zeros((4, 3, 2)))
    assert cli.main(["build", str(bad), "-o", str(out)]) == 2
    assert "must have shape (m+1, n+1, 3)" in capsys.readouterr().err


def test_step_writing_is_quiet(tmp_path, capfd):
    """OCC's translator statistics must not reach the user's terminal."""
    from trispline_cad import cli

    path, _ = _tube_points(tmp_path)
    assert cli.main(["build", str(path), "-o", str(tmp_path / "q.step"), "--periodic", "v", "-q"]) == 0
    out, err = capfd.readouterr()
    assert "Statistics on Transfer" not in out + err and out == ""


def test_preview_shows_the_part_that_was_written(tmp_path, capsys, monkeypatch, grid, out):
    from OCP.TopoDS import TopoDS_Shape
    from trispline_cad import cli

    preview = importlib.import_module("trispline_cad.preview")
    drawn = []
    real = preview.render
    monkeypatch.setattr(preview, "render", lambda obj, path, **kw: (drawn.append(obj), real(obj, path, **kw))[1])
    assert (
        cli.main(["build", str(grid), "-o", str(out / "p.step"), "--base", "0", "--preview", str(out / "p.png")]) == 0
    )
    assert isinstance(drawn[-1], TopoDS_Shape) and (out / "p.png").stat().st_size > 0
    path, _ = _tube_points(tmp_path)
    assert (
        cli.main(["build", str(path), "-o", str(out / "t.step"), "--periodic", "v", "--preview", str(out / "t.png")])
        == 0
    )
    assert isinstance(drawn[-1], TopoDS_Shape) and "t.png: preview" in capsys.readouterr().out


def test_the_old_mode_flag_is_refused_with_its_new_name(capsys, grid, out):
    line = fails(capsys, ["build", grid, "-o", out / "s.step", "--mode", "bspline"], out)
    assert "--mode is now --surface (auto, exact or bspline): use --surface bspline" in line
    assert main(["build", "--help"]) == 0
    assert "--surface" in capsys.readouterr().out.replace("--mode", "")  # the help shows only the new name
