"""The ``trispline`` command: grids in, exact CAD solids, meshes and pictures out.

::

    trispline build INPUT --output OUT [--base Z] [--surface exact|bspline] [--method auto|recursion|global] ...
    trispline demo [--outdir DIR]
    trispline preview INPUT --output PNG [--style shaded|zebra|curvature|contours]

Every error in the input is reported as one line ``trispline: error: …`` on
stderr with exit status 2 (1 for an unexpected failure; ``--debug`` shows the
traceback instead), and no output file is left behind: every output is written
to a hidden temporary beside it, and all of them are moved in place only when
the whole command has succeeded.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.resources
import math
import os
import pathlib
import re
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING

import numpy as np

from .checks import MAX_BASE
from .files import FORMATS, MESH_FORMATS, SHAPE_FORMATS, WRITERS, export
from .outputs import check_destination, staged_name
from .readers import (
    GRID_READERS,
    MAX_NODES,
    SCATTERED_READERS,
    ReaderNote,
    holds_points,
    holds_scattered,
    load_grid,
    load_points,
    load_scattered,
)
from .termination import Terminated, handle_termination

if TYPE_CHECKING:
    from trispline_core import FitReport, TriSpline

    from .parts import Plan

# The command line parses its arguments and prints --help without importing numba,
# OpenCascade or CadQuery (seconds); the fitting and B-rep modules are imported by the
# commands themselves.  These copies of their constants are checked against them by
# tests/cad/test_cli.py::test_the_clis_copies_of_core_constants_agree.
_FIT_METHODS = ("auto", "recursion", "global")  # trispline_core.FIT_METHODS
_RINGING_THRESHOLD = 0.05  # trispline_core.RINGING_THRESHOLD
_SURFACES = ("auto", "exact", "bspline")  # trispline_cad.brep.SURFACES
_FACES = ("triangle", "cell")  # trispline_cad.brep.exact.FACES
_AUTO_EXACT_FACES = 5_000  # trispline_cad.brep.AUTO_EXACT_FACES
_FIT_SHARE = 0.8  # trispline_cad.parts.FIT_SHARE

__all__ = ["main", "build_parser", "EXIT_USAGE", "EXIT_FAILURE"]

#: Exit status for bad input (files, options, values).
EXIT_USAGE = 2
#: Exit status for an unexpected failure.
EXIT_FAILURE = 1

_PROG = "trispline"
#: ``--method`` choices: those of :func:`trispline_core.fit` (``auto`` the default).
_METHODS = _FIT_METHODS
_DEMO_BASE = 0.0

_INPUT_HELP = (
    "input grid, by extension: "
    + "; ".join(f"{ext}: {reader.description}" for ext, reader in GRID_READERS.items())
    + ".  For .npy, .csv and images the nodes are evenly spaced by --dx/--dy (default 1) or, for images, "
    "--size.  Rasters (.tif, .asc, .png) are north-up: their first row is the northern edge, y increases "
    f"northwards (--flip-y for files the other way round).  At most {MAX_NODES:,} nodes.  Scattered points, "
    "by extension: " + "; ".join(f"{ext}: {reader.description}" for ext, reader in SCATTERED_READERS.items())
)
_OUTPUT_HELP = (
    f"output file; its extension picks the type: {'/'.join(SHAPE_FORMATS)} (exact OCC B-rep) "
    f"or {'/'.join(MESH_FORMATS)} (triangle mesh sampled from the exact patches)"
)
#: The outputs that take ``--no-pcurves`` (the writers with the ``pcurves`` option).
_PCURVE_FORMATS = tuple(ext for ext, writer in WRITERS.items() if "pcurves" in writer.options)
#: :func:`~trispline_cad.brep.exact.check_exact_size`'s refusal, worded for the command line.
_TOO_MANY_FACES = (
    "an exact B-rep of {m}×{n} cells has {faces:,} faces, more than the limit of {limit:,}; "
    f"use --surface bspline or a mesh output ({', '.join(MESH_FORMATS)})"
)


#: The options that take a number (possibly negative).
_NUMERIC_OPTIONS = (
    "--dx",
    "--dy",
    "--smoothing",
    "--base",
    "--tolerance",
    "--samples",
    "--z-scale",
    "--curvature",
    "--bbox",
)
#: A negative number as float() reads it; argparse's own test (``-5``, ``-.5``) misses ``-1e-3`` and ``-inf``
#: and then takes the number for an option ("expected one argument").
_NEGATIVE_NUMBER = re.compile(
    r"-(\d+\.?\d*|\.\d+)(e[+-]?\d+)?%?|-(inf|infinity|nan)|-[\d.][^\s]*,[^\s]*", re.IGNORECASE
)  # the last: a list such as --bbox -10,-5,10,5


def _join_negative_numbers(argv: list[str]) -> list[str]:
    """``--base -1e-3`` as ``--base=-1e-3`` for every numeric option (or an unambiguous prefix of one)."""
    out, k = [], 0
    while k < len(argv):
        token = argv[k]
        if token == "--":
            return out + argv[k:]
        numeric = (
            token.startswith("--")
            and "=" not in token
            and len(token) > 2
            and sum(name.startswith(token) for name in _NUMERIC_OPTIONS) == 1
        )
        if numeric and k + 1 < len(argv) and _NEGATIVE_NUMBER.fullmatch(argv[k + 1]):
            out.append(f"{token}={argv[k + 1]}")
            k += 2
        else:
            out.append(token)
            k += 1
    return out


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``trispline: error: …``), exit status 2, and negative numbers
    with exponents (``--base -1e-3``) as option values."""

    def parse_known_args(self, args=None, namespace=None):
        args = sys.argv[1:] if args is None else args
        return super().parse_known_args(_join_negative_numbers(list(args)), namespace)

    def error(self, message: str):
        raise _UsageError(f"{message} (see '{self.prog} --help')")


class _UsageError(Exception):
    pass


def _smoothing(text: str):
    if text == "auto":
        return "auto"
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number >= 0 or 'auto', got {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be a number >= 0 or 'auto', got {text!r}")
    return value


def _tolerance(text: str) -> str | float:
    """``--tolerance``: a number > 0 (units of z) or a percentage of the data's z range, ``1%``."""
    body = text.strip()
    try:
        value = float(body[:-1] if body.endswith("%") else body)
    except ValueError:
        value = float("nan")
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(
            f"must be a number > 0 (units of z) or a percentage of the data's z range such as 1%, got {text!r}"
        )
    return body if body.endswith("%") else value


_CELLS = re.compile(r"\s*(\d+)\s*[x×]\s*(\d+)\s*", re.IGNORECASE)


def _grid(text: str):
    """``--grid``: auto, data, compact, MxN (cells) or xR (the data grid refined R times)."""
    word = text.strip().lower()
    if word in ("auto", "data", "compact"):
        return word
    if re.fullmatch(r"x\d+", word) and int(word[1:]) >= 1:
        return ("x", int(word[1:]))
    match = _CELLS.fullmatch(word)
    if match and int(match.group(1)) >= 2 and int(match.group(2)) >= 2:
        return (int(match.group(1)), int(match.group(2)))
    raise argparse.ArgumentTypeError(
        f"must be auto, data, compact, cells MxN (e.g. 120x140, at least 2x2) or xR "
        f"(the data grid refined R times, e.g. x2), got {text!r}"
    )


def _classes(text: str):
    """``--classes``: all, auto, or LAS class numbers separated by commas."""
    word = text.strip().lower()
    if word in ("all", "none"):
        return None
    if word == "auto":
        return "auto"
    try:
        values = tuple(int(v) for v in word.split(","))
    except ValueError:
        values = ()
    if not values or any(not 0 <= v <= 255 for v in values):
        raise argparse.ArgumentTypeError(
            f"must be auto, all, or LAS class numbers 0-255 separated by commas (e.g. 2 or 2,9), got {text!r}"
        )
    return values


def _bbox(text: str):
    """``--bbox``: XMIN,YMIN,XMAX,YMAX."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if (
        len(values) != 4
        or not all(math.isfinite(v) for v in values)
        or values[0] >= values[2]
        or values[1] >= values[3]
    ):
        raise argparse.ArgumentTypeError(f"must be XMIN,YMIN,XMAX,YMAX with XMIN < XMAX and YMIN < YMAX, got {text!r}")
    return values


def _columns(text: str):
    """``--columns``: three names or 0-based indices of the x, y, z columns, separated by commas."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 3 or not all(parts):
        raise argparse.ArgumentTypeError(
            f"must name three columns (x, y, z) by name or 0-based index, separated by "
            f"commas (e.g. east,north,height or 1,2,3), got {text!r}"
        )
    return tuple(int(p) if p.isdigit() else p for p in parts)


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return value


def _finite_nonneg(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number >= 0, got {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    if abs(value) > MAX_BASE:
        raise argparse.ArgumentTypeError(
            f"must lie within ±{MAX_BASE:g} (the solid's walls and volume must stay finite), got {text!r}"
        )
    return value


def _nonzero(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a nonzero number, got {text!r}") from None
    if not (math.isfinite(value) and value != 0):
        raise argparse.ArgumentTypeError(f"must be a nonzero finite number, got {text!r}")
    return value


_SIZE = re.compile(r"\s*([^x×]+?)\s*(?:[x×]\s*([^x×]+?)\s*)?", re.IGNORECASE)


def _extent(text: str) -> float | tuple[float, float]:
    """``--size``: ``W`` or ``WxH``, positive numbers."""
    match = _SIZE.fullmatch(text)
    try:
        if match is None:
            raise ValueError
        values = [float(v) for v in match.groups() if v is not None]
    except ValueError:
        values = []
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(
            f"must be WIDTH or WIDTHxHEIGHT, positive numbers in model units (e.g. 100 or 100x60), got {text!r}"
        )
    return values[0] if len(values) == 1 else (values[0], values[1])


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``trispline`` command (for ``--help`` and tests)."""
    common = _Parser(add_help=False)
    common.add_argument(
        "--quiet", "-q", action="store_true", help="print nothing but errors; never show a progress bar"
    )
    common.add_argument(
        "--debug",
        action="store_true",
        help="show the full traceback of any error, bad input included (for bug reports)",
    )

    fit = _Parser(add_help=False)
    fit.add_argument("input", metavar="INPUT", help=_INPUT_HELP)
    fit.add_argument(
        "--dx", type=_positive, help="node spacing along x for .npy/.csv input and heightmap images (default 1)"
    )
    fit.add_argument(
        "--dy", type=_positive, help="node spacing along y for .npy/.csv input and heightmap images (default 1)"
    )
    fit.add_argument(
        "--flip-y",
        action="store_true",
        help="mirror the grid north-south (y -> y0 + y1 - y): for files whose first row is the "
        "southern edge, e.g. a DEM saved from an array with row 0 at the smallest y",
    )
    fit.add_argument(
        "--z-scale",
        type=_nonzero,
        metavar="H",
        help="heightmap images (.png, .tif without geo tags): the height of full white in model "
        "units (default 1; black is 0; negative puts white lowest)",
    )
    fit.add_argument(
        "--size",
        type=_extent,
        metavar="W[xH]",
        help="heightmap images: the x extent in model units, first to last pixel centre (y by the "
        "aspect ratio), or WxH; default one unit per pixel",
    )
    fit.add_argument(
        "--method",
        choices=_METHODS,
        default="auto",
        help="how the node derivatives are found: 'recursion' (the paper's scheme, exact on "
        "smooth data, rings on noisy or measured grids), 'global' (energy-minimising fit) or "
        "'auto' (default): the recursion, unless its surface overshoots the data range by more "
        f"than {100 * _RINGING_THRESHOLD:g} %%; then the global fit with --smoothing auto",
    )
    fit.add_argument(
        "--smoothing",
        type=_smoothing,
        metavar="LAMBDA|auto",
        help="smoothing weight of the global fit, or 'auto' (GCV); with --method auto it "
        "selects the global fit directly; --method recursion takes none",
    )
    fit.add_argument(
        "--grid",
        type=_grid,
        default="auto",
        metavar="auto|data|compact|MxN|xR",
        help="the spline's grid: 'auto' (default): the data grid when its exact part has at most "
        f"{_AUTO_EXACT_FACES} faces (and for meshes), else 'compact': the coarsest evenly spaced "
        "grid within --tolerance at the data; 'data'; MxN cells; xR: the data grid refined R "
        "times (accuracy between the nodes; with --curvature on terrain)",
    )
    fit.add_argument(
        "--tolerance",
        type=_tolerance,
        default="1%",
        metavar="T|P%",
        help="how far the part may be from the data (--norm; default RMS 1%% of the data's z range): "
        f"chooses the compact grid (which takes {100 * _FIT_SHARE:g}%% of it when B-spline faces "
        f"follow) and bounds the B-spline faces' deviation from the spline (the other "
        f"{100 - 100 * _FIT_SHARE:g}%%)",
    )
    fit.add_argument(
        "--norm",
        choices=("rms", "max"),
        default="rms",
        help="how --tolerance is measured at the data: root mean square (default) or largest deviation",
    )
    fit.add_argument(
        "--curvature",
        type=_finite_nonneg,
        default=0.0,
        metavar="C",
        help="weight of the curvature energy beside the third-derivative one on a spline grid of its "
        "own (e.g. --grid x3 --curvature 6 on terrain)",
    )
    points = fit.add_argument_group("scattered points (.xyz, .txt, .las, .laz; .csv/.npy/.npz of x, y, z columns)")
    points.add_argument(
        "--columns",
        type=_columns,
        metavar="X,Y,Z",
        help="text points: the x, y, z columns by name or 0-based index (default: x, y, z by header, "
        "else the first three)",
    )
    points.add_argument(
        "--classes",
        type=_classes,
        default="auto",
        metavar="auto|all|C[,C…]",
        help="LAS/LAZ points: the classes kept (default auto: ground, class 2, when the file has any)",
    )
    points.add_argument(
        "--bbox",
        type=_bbox,
        metavar="XMIN,YMIN,XMAX,YMAX",
        help="keep only the points inside this box (bounds included)",
    )

    parser = _Parser(
        prog=_PROG,
        description="C¹ triangular splines (Li & Wang 2001) on rectangular "
        "grids, as exact STEP/BREP solids, meshes and pictures.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    build = sub.add_parser(
        "build",
        parents=[fit, common],
        help="spline a grid and write a solid, surface or mesh",
        description="Spline a grid and write it.  Without --base the output is the "
        "surface (an OCC shell, or an open mesh); with --base a closed solid "
        "down to the plane z = BASE.",
    )
    build.add_argument("--output", "-o", required=True, metavar="OUT", help=_OUTPUT_HELP)
    build.add_argument(
        "--base",
        type=_finite,
        metavar="Z",
        help="close the surface into a solid with a flat base at z = Z (below the surface)",
    )
    build.add_argument(
        "--surface",
        choices=_SURFACES,
        help=f"B-rep outputs: 'auto' (default: exact up to {_AUTO_EXACT_FACES} faces, B-spline "
        "beyond; the summary says which), 'exact' (one trimmed Bézier face per triangle) or "
        "'bspline' (B-spline faces within --tolerance)",
    )
    build.add_argument(
        "--faces",
        choices=_FACES,
        default="triangle",
        help="exact B-rep: one trimmed Bézier face per triangle ('triangle', default) or one trimmed "
        "B-spline face per cell ('cell': half the faces, the same surface)",
    )
    build.add_argument("--mode", dest="renamed_mode", help=argparse.SUPPRESS)  # refused with the new name
    build.add_argument("--samples", type=int, metavar="N", help="mesh outputs: sub-intervals per cell edge (default 2)")
    build.add_argument(
        "--no-pcurves",
        action="store_true",
        help="STEP outputs: leave out the 2-D curves on the faces (exact files about 13 %% smaller; "
        "readers rebuild them)",
    )
    build.add_argument("--preview", metavar="PNG", help="also write a shaded picture to this .png file")
    points = build.add_argument_group("grids of 3-D points (an .npz holding only 'points', shape (m+1, n+1, 3))")
    points.add_argument(
        "--periodic",
        choices=("u", "v", "uv"),
        help="close the surface along the first index (u), the second (v) or both (uv: a "
        "solid); the closed direction's last row must repeat its first",
    )
    points.add_argument(
        "--parameters",
        choices=("chord", "centripetal", "uniform"),
        help="parameters of the points (default chord length; uniform with --periodic uv, the "
        "only ones a doubly closed grid interpolates on)",
    )

    demo = sub.add_parser(
        "demo",
        parents=[common],
        help="run everything on the bundled example grid",
        description="Spline the bundled example grid and write DIR/demo.step (exact "
        "solid), DIR/demo.stl (mesh) and DIR/demo.png (picture).",
    )
    demo.add_argument(
        "--outdir",
        default="trispline_demo",
        metavar="DIR",
        help="directory for the three files (created if missing; default trispline_demo)",
    )

    preview = sub.add_parser(
        "preview",
        parents=[fit, common],
        help="draw a picture of the spline",
        description="Spline a grid and draw it to a PNG file.",
    )
    preview.add_argument("--output", "-o", required=True, metavar="PNG", help="the .png file to write")
    preview.add_argument(
        "--style",
        default="shaded",
        choices=("shaded", "zebra", "curvature", "contours"),
        help="shaded 3-D view (default), zebra stripes, curvature map or contour lines",
    )
    return parser


# --------------------------------------------------------------------------- progress


class _Progress:
    """A tqdm bar over the stages of a command: on a terminal only, never with --quiet."""

    def __init__(self, stages: int, quiet: bool):
        from tqdm import tqdm

        show = not quiet and sys.stderr.isatty()
        self.bar = tqdm(
            total=stages,
            disable=not show,
            file=sys.stderr,
            leave=False,
            unit="step",
            bar_format="{desc:<28}{bar}| {n_fmt}/{total_fmt} [{elapsed}]",
        )

    @contextlib.contextmanager
    def stage(self, description: str) -> Iterator[None]:
        self.bar.set_description_str(description)
        yield
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


def _say(quiet: bool, text: str) -> None:
    if not quiet:
        print(text)


def _size(path: pathlib.Path) -> str:
    size = path.stat().st_size
    for unit in ("B", "KB", "MB"):
        if size < 1024 or unit == "MB":
            return f"{size:.0f} {unit}" if unit == "B" else f"{size:.1f} {unit}"
        size /= 1024
    return f"{size} B"


# --------------------------------------------------------------------------- work


def _notes(notes, quiet: bool) -> None:
    """Reader notes as one ``trispline: note:`` line each; other warnings as they are."""
    for note in notes:
        if not issubclass(note.category, ReaderNote):
            warnings.showwarning(note.message, note.category, note.filename, note.lineno)
        elif not quiet:
            print(f"{_PROG}: note: {note.message}", file=sys.stderr)


def _spline(args, progress: _Progress, mesh: bool = False) -> tuple[TriSpline, FitReport, Plan]:
    """Read the input (a grid, or scattered points) and fit the spline the part needs
    (:mod:`trispline_cad.parts`: the spline grid, the fit and the surface for ``--tolerance``)."""
    suffix = pathlib.Path(args.input).suffix.lower()
    if pathlib.Path(args.input).is_file() and suffix not in GRID_READERS and suffix not in SCATTERED_READERS:
        raise ValueError(
            f"{str(args.input)!r}: unknown input extension {suffix or '(none)'!r}; grids: "
            f"{', '.join(GRID_READERS)}; scattered points: {', '.join(SCATTERED_READERS)}"
        )
    scattered = holds_scattered(args.input)
    if not scattered:
        for option, value in (("--columns", args.columns), ("--bbox", args.bbox)):
            if value is not None:
                raise ValueError(
                    f"{option} applies to scattered points (.xyz, .txt, .las, .laz, or x, y, z columns), "
                    f"not to the grid {args.input}"
                )
        if args.classes != "auto":
            raise ValueError(f"--classes applies to LAS/LAZ points, not to the grid {args.input}")
    with (
        progress.stage("reading points" if scattered else "reading grid"),
        warnings.catch_warnings(record=True) as notes,
    ):
        warnings.simplefilter("always", ReaderNote)
        if scattered:
            for option, value in (
                ("--dx", args.dx),
                ("--dy", args.dy),
                ("--z-scale", args.z_scale),
                ("--size", args.size),
            ):
                if value is not None:
                    raise ValueError(
                        f"{option} applies to grids and images, not to the scattered points of {args.input}"
                    )
            if args.flip_y:
                raise ValueError(f"--flip-y applies to grids and images, not to the scattered points of {args.input}")
            if args.method != "auto":
                raise ValueError(
                    f"--method {args.method} applies to grids; scattered points are fitted by least "
                    "squares (--smoothing, --grid)"
                )
            data = load_scattered(
                args.input,
                columns=args.columns,
                classes=args.classes,
                bbox=args.bbox,
                progress=not args.quiet and sys.stderr.isatty(),
            )
        else:
            data = load_grid(
                args.input, dx=args.dx, dy=args.dy, flip_y=args.flip_y, z_scale=args.z_scale, size=args.size
            )
    _notes(notes, args.quiet)
    x, y, z = data
    from trispline_core import RecursionRingingWarning  # numba and OCC only once the input was read

    from .parts import plan_grid_part, plan_scattered_part

    with progress.stage("fitting spline"):
        if scattered:
            plan = plan_scattered_part(
                x,
                y,
                z,
                tolerance=args.tolerance,
                norm=args.norm,
                grid=args.grid,
                surface=getattr(args, "surface", None) or "auto",
                smoothing=args.smoothing,
                mesh=mesh,
                faces=getattr(args, "faces", "triangle"),
            )
        else:
            voids = int(np.isnan(z).any(axis=2).sum() if z.ndim == 3 else np.isnan(z).sum())
            if voids and args.smoothing is None and args.method != "auto":  # the core's refusal, in CLI words
                what, fix = (
                    ("the recursion needs every node", "--method auto or --method global --smoothing auto")
                    if args.method == "recursion"
                    else ("--method global without --smoothing interpolates every node", "--smoothing auto (or a λ)")
                )
                raise ValueError(
                    f"the grid has {voids:,} void{'s' * (voids > 1)} (NODATA or NaN) and {what}; use {fix} to fill them"
                )
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", RecursionRingingWarning)
                plan = plan_grid_part(
                    x,
                    y,
                    z,
                    tolerance=args.tolerance,
                    norm=args.norm,
                    grid=args.grid,
                    surface=getattr(args, "surface", None) or "auto",
                    method=args.method,
                    smoothing=args.smoothing,
                    curvature=args.curvature,
                    mesh=mesh,
                    faces=getattr(args, "faces", "triangle"),
                )
            if any(issubclass(w.category, RecursionRingingWarning) for w in caught) and not args.quiet:
                print(
                    f"{_PROG}: warning: the recursion's surface overshoots the data range by "
                    f"{plan.report.overshoot:.1%} (it rings on noisy or measured grids); use --method auto or "
                    "--method global --smoothing auto",
                    file=sys.stderr,
                )
            for w in caught:
                if not issubclass(w.category, RecursionRingingWarning):
                    warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    if not args.quiet:
        for note in plan.notes:
            print(f"{_PROG}: note: {note}", file=sys.stderr)
    return plan.spline, plan.report, plan


def _face_count(shape) -> int:
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedMapOfShape

    faces = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, faces)
    return faces.Extent()


def _volume(shape) -> float:
    """Volume by adaptive integration (relative error 1e-7): OCC's default Gauss
    rule is off by 1e-4 on B-spline faces."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props, 1e-7)
    return props.Mass()


def _deviation_text(plan: Plan, shape) -> str:
    """The spline grid and the part's deviation at the data, for the summary line."""
    m, n = plan.spline.cells
    rms, largest = plan.report.rms, plan.report.max_deviation
    extra = ""
    if shape is not None and getattr(shape, "data_deviation", None) is not None:
        rms, largest = shape.data_deviation
        extra = f"; B-spline faces within {shape.deviation:.3g} of the spline"
    tol = f"{plan.norm.upper() if plan.norm == 'rms' else 'max'} {plan.tolerance:.3g}"
    return (
        f"spline grid {m}×{n} cells ({plan.grid_why}); deviation at the data RMS {rms:.3g}, max {largest:.3g} "
        f"(tolerance {tol}){extra}"
    )


def _make_brep(spline: TriSpline, base, surface: str, tolerance, check=None, faces: str = "triangle"):
    """The OCC shape (:func:`trispline_cad.brep.make_brep`) and a description of it."""
    from . import brep
    from .brep.exact import check_exact_size

    if surface == "exact":
        check_exact_size(spline, _TOO_MANY_FACES, faces)
    shape = brep.make_brep(
        spline, base, surface, brep.DEFAULT_TOLERANCE if tolerance is None else tolerance, check=check, faces=faces
    )
    if surface == "exact":
        return shape, "exact " + ("shell" if base is None else "solid")
    return shape, "B-spline " + ("surface" if base is None else "solid")


@contextlib.contextmanager
def _all_or_nothing() -> Iterator[Callable[[pathlib.Path], pathlib.Path]]:
    """Stage a command's outputs; publish them all only if the whole command succeeds.

    ``stage(final)`` returns a hidden path beside ``final`` (same extension, so the
    writers pick the same format).  When the block ends without error every staged
    file is renamed onto its final name; if it fails, the staged files are removed
    and files that already existed under the final names are left untouched.
    """
    staged: list[tuple[pathlib.Path, pathlib.Path]] = []

    def stage(final: pathlib.Path) -> pathlib.Path:
        tmp = staged_name(final)
        staged.append((tmp, final))
        return tmp

    try:
        yield stage
        for tmp, final in staged:
            os.replace(tmp, final)
    except BaseException:
        for tmp, _ in staged:
            with contextlib.suppress(OSError):
                tmp.unlink()
        raise


def _build(args) -> int:
    if args.renamed_mode is not None:
        raise ValueError(f"--mode is now --surface (auto, exact or bspline): use --surface {args.renamed_mode}")
    output, suffix = check_destination(args.output, FORMATS)
    preview = None
    if args.preview is not None:
        try:
            preview, _ = check_destination(args.preview, (".png",))
        except ValueError as exc:
            raise ValueError(f"--preview: {exc}") from None
    if holds_points(args.input):
        return _build_points(args, output, suffix, preview)
    for option, value in (("--periodic", args.periodic), ("--parameters", args.parameters)):
        if value is not None:
            raise ValueError(
                f"{option} applies to grids of 3-D points (an .npz holding only 'points'), not "
                f"to the height grid {args.input}"
            )
    if suffix in MESH_FORMATS:
        if args.surface is not None:
            raise ValueError(f"--surface applies to B-rep outputs ({', '.join(SHAPE_FORMATS)}), not to {suffix} meshes")
    elif args.samples is not None:
        raise ValueError(f"--samples applies to mesh outputs ({', '.join(MESH_FORMATS)}), not to {suffix}")
    if args.no_pcurves and suffix not in _PCURVE_FORMATS:
        raise ValueError(f"--no-pcurves applies to STEP outputs ({', '.join(_PCURVE_FORMATS)}), not to {suffix}")
    if args.samples is not None and args.samples < 1:
        raise ValueError(f"--samples must be an integer >= 1, got {args.samples}")

    progress = _Progress(5 if preview else 4, args.quiet)
    mesh = suffix in MESH_FORMATS
    try:
        with _all_or_nothing() as stage:
            spline, report, plan = _spline(args, progress, mesh=mesh)
            if not mesh:
                surface = plan.surface
                with progress.stage(f"building {surface} B-rep"):
                    obj, kind = _make_brep(spline, args.base, surface, plan.bspline_tolerance, plan.check, args.faces)
                what = f"{kind}, {_face_count(obj)} faces"
                if (args.surface or "auto") == "auto":
                    what += f" (--surface auto: {plan.surface_why})"
                if args.base is not None:  # exact: from the spline; B-spline: measured
                    if surface == "exact":
                        from trispline_core.evaluator.geometry import solid_volume

                        vol = solid_volume(spline, args.base)
                    else:
                        from .brep.bspline import bspline_solid_volume

                        vol = bspline_solid_volume(obj, args.base)
                    what += f", volume {vol:.9g}"
            else:
                from .mesh import to_mesh

                with progress.stage("sampling mesh"):
                    obj = to_mesh(spline, base=args.base, samples=2 if args.samples is None else args.samples)
                what = (
                    f"{'closed' if args.base is not None else 'open'} mesh, {len(obj.vertices):,} "
                    f"vertices, {len(obj.faces):,} triangles"
                )
                if args.base is not None:
                    what += f", volume {obj.volume:.9g}"
            with progress.stage(f"writing {output.name}"):
                export(obj, stage(output), **({"pcurves": False} if args.no_pcurves else {}))
            if preview is not None:  # the part as written (a huge mesh: drawn from its spline)
                from .preview import MAX_DRAWN_TRIANGLES, render

                with progress.stage("drawing preview"):
                    drawn = obj if not mesh or len(obj.faces) <= MAX_DRAWN_TRIANGLES else spline
                    render(drawn, stage(preview), style="shaded", footprint=plan.footprint)
    finally:
        progress.close()
    _say(
        args.quiet,
        f"{output}: {what}; {_deviation_text(plan, obj if not mesh else None)}; "
        f"{report.summary(deviation=False)}; {_size(output)}",
    )
    if preview is not None:
        _say(args.quiet, f"{preview}: preview; {_size(preview)}")
    return 0


def _build_points(args, output: pathlib.Path, suffix: str, preview) -> int:
    """``trispline build points.npz``: the exact surface through a grid of 3-D points."""
    given = [
        (name, value)
        for name, value in (
            ("--base", args.base),
            ("--dx", args.dx),
            ("--dy", args.dy),
            ("--z-scale", args.z_scale),
            ("--size", args.size),
            ("--samples", args.samples),
        )
        if value is not None
    ]
    given += [("--flip-y", True)] if args.flip_y else []
    given += [(f"--surface {args.surface}", True)] if args.surface == "bspline" else []
    given += [("--method recursion", True)] if args.method == "recursion" else []
    if given:
        extra = " (close it in both directions, --periodic uv, for a solid)" if given[0][0] == "--base" else ""
        raise ValueError(
            f"{given[0][0]} does not apply to a grid of 3-D points: its surface is built exactly "
            f"by the global fit{extra}"
        )
    if args.no_pcurves and suffix not in _PCURVE_FORMATS:
        raise ValueError(f"--no-pcurves applies to STEP outputs ({', '.join(_PCURVE_FORMATS)}), not to {suffix}")
    from trispline_core import ClosedGridWarning, fit, grid_parameters
    from trispline_core.fitting.problem import close_data

    from .brep.points import make_point_shell, make_point_solid

    periodic = (args.periodic in ("u", "uv"), args.periodic in ("v", "uv"))
    kind = args.parameters or ("uniform" if all(periodic) else "chord")
    progress = _Progress(5 if preview else 4, args.quiet)
    try:
        with _all_or_nothing() as stage:
            with progress.stage("reading points"):
                points = load_points(args.input)
            points = close_data(points, periodic, array="points", axes=("u", "v"))
            with progress.stage("fitting spline"):
                u, v = grid_parameters(points, kind)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", ClosedGridWarning)  # said below, in the summary
                    spline, report = fit(u, v, points, method="global", periodic=periodic, smoothing=args.smoothing)
            with progress.stage("building exact B-rep"):
                build = make_point_solid if all(periodic) else make_point_shell
                shape = build(spline, faces=args.faces)
            what = f"exact {'solid' if all(periodic) else 'shell'}, {_face_count(shape)} faces"
            if all(periodic):
                what += f", volume {_volume(shape):.9g}"
            with progress.stage(f"writing {output.name}"):
                export(shape, stage(output), **({"pcurves": False} if args.no_pcurves else {}))
            if preview is not None:
                from .preview import render

                with progress.stage("drawing preview"):
                    render(shape, stage(preview), style="shaded")
    finally:
        progress.close()
    closed = f", closed along {args.periodic}" if args.periodic else ""
    if args.smoothing is not None:
        fitted = f"smoothing λ = {report.smoothing:.3g}"
    elif report.method == "smoothing":  # a closed grid without an exact C¹ interpolant
        fitted = (
            f"least squares in the C¹ space (no exact C¹ interpolant on these parameters), largest deviation "
            f"{report.max_deviation:.3g} at the points"
        )
        if not args.quiet:
            print(f"{_PROG}: warning: {report.fallback}; --parameters uniform interpolates", file=sys.stderr)
    else:
        fitted = "interpolating"
    _say(
        args.quiet,
        f"{output}: {what}; through {points.shape[0]}×{points.shape[1]} points{closed}; "
        f"{kind} parameters, {fitted}; {_size(output)}",
    )
    if preview is not None:
        _say(args.quiet, f"{preview}: preview; {_size(preview)}")
    return 0


def _preview(args) -> int:
    from .preview import render

    output, _ = check_destination(args.output, (".png",))
    progress = _Progress(3, args.quiet)
    try:
        spline, report, plan = _spline(args, progress)
        with progress.stage(f"drawing {args.style}"):
            render(spline, output, style=args.style, footprint=plan.footprint)
    finally:
        progress.close()
    _say(
        args.quiet,
        f"{output}: {args.style} preview; {_deviation_text(plan, None)}; "
        f"{report.summary(deviation=False)}; {_size(output)}",
    )
    return 0


def demo_grid_path() -> pathlib.Path:
    """The bundled example grid (``trispline_cad/data/demo_grid.npz``)."""
    return pathlib.Path(str(importlib.resources.files("trispline_cad") / "data" / "demo_grid.npz"))


def _demo(args) -> int:
    from trispline_core import TriSpline
    from trispline_core.evaluator.geometry import solid_volume

    from . import brep
    from .mesh import to_mesh
    from .preview import render

    outdir = pathlib.Path(args.outdir)
    if outdir.exists() and not outdir.is_dir():
        raise ValueError(f"--outdir {str(outdir)!r} exists and is not a directory")
    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OSError(exc.errno, f"cannot create --outdir {str(outdir)!r}: {exc.strerror}") from None
    step, stl, png = (
        check_destination(outdir / name, (pathlib.Path(name).suffix,))[0]
        for name in ("demo.step", "demo.stl", "demo.png")
    )
    progress = _Progress(5, args.quiet)
    try:
        with _all_or_nothing() as stage:
            with progress.stage("reading example grid"):
                x, y, z = load_grid(demo_grid_path())
            with progress.stage("fitting spline"):
                spline = TriSpline(x, y, z)
            with progress.stage("building exact solid"):
                solid = brep.make_solid(spline, _DEMO_BASE)
                export(solid, stage(step))
            with progress.stage("sampling mesh"):
                mesh = to_mesh(spline, base=_DEMO_BASE, samples=2)
                export(mesh, stage(stl))
            with progress.stage("drawing preview"):
                render(spline, stage(png), style="shaded", title="trispline demo")
    finally:
        progress.close()
    m, n = spline.cells
    x0, x1, y0, y1 = spline.bounds
    exact = solid_volume(spline, _DEMO_BASE)
    say = lambda text: _say(args.quiet, text)
    say(f"demo grid: {m}×{n} cells, x in [{x0:g}, {x1:g}], y in [{y0:g}, {y1:g}], base z = {_DEMO_BASE:g}")
    say(
        f"{step}: exact solid, {_face_count(solid)} faces, volume {_volume(solid):.9g} "
        f"(exact {exact:.9g}); {_size(step)}"
    )
    say(
        f"{stl}: closed mesh, {len(mesh.vertices):,} vertices, {len(mesh.faces):,} triangles, "
        f"volume {mesh.volume:.9g}; {_size(stl)}"
    )
    say(f"{png}: shaded preview; {_size(png)}")
    return 0


_COMMANDS = {"build": _build, "demo": _demo, "preview": _preview}


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``trispline`` command; return its exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, :data:`EXIT_USAGE` (2) for bad input, :data:`EXIT_FAILURE`
        (1) for an unexpected error, 130 on Ctrl-C, ``128 + signum`` on SIGTERM
        or SIGHUP (no staged file is left behind).  Errors are one line on stderr,
        ``trispline: error: …``; with ``--debug`` every error re-raises (traceback).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    termination = contextlib.ExitStack()  # SIGTERM/SIGHUP unwind like Ctrl-C; handlers restored below
    termination.enter_context(handle_termination())
    try:
        args = build_parser().parse_args(argv)
        return _COMMANDS[args.command](args)
    except Terminated as exc:  # staged files are removed on the way up
        with contextlib.suppress(OSError):
            print(f"{_PROG}: {exc}", file=sys.stderr)
        return exc.status
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else 0
    except KeyboardInterrupt:
        print(f"{_PROG}: interrupted", file=sys.stderr)
        return 130
    except (_UsageError, ValueError, TypeError, OSError) as exc:
        if debug and not isinstance(exc, _UsageError):
            raise
        print(f"{_PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:
        if debug:
            raise
        print(
            f"{_PROG}: error: unexpected {type(exc).__name__}: {_one_line(exc)} (run with --debug for the traceback)",
            file=sys.stderr,
        )
        return EXIT_FAILURE
    finally:
        termination.close()


if __name__ == "__main__":
    sys.exit(main())
