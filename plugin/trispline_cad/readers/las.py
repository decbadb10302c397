"""LAS and LAZ point clouds (:func:`open_las`) through laspy (lazrs decompresses LAZ).

The class filter (``classes``):

* ``"auto"`` (default) — ground (ASPRS class 2) when the file has any class-2 point, else every
  point.  Whether it has is known only at the end of the file, so a file without ground points is
  read twice (the first pass yields nothing);
* ``None`` — every point; an int or a sequence of ints — those classes.

What the filter left out is said in a :class:`~._base.ReaderNote`; when it leaves nothing, the
error lists the classes the file has and how to choose them.  The header is checked before any
point is read: scales nonzero and finite, offsets finite, coordinates within range, and (for
uncompressed LAS) the point records inside the file.
"""

from __future__ import annotations

import math
import pathlib
from collections.abc import Callable, Iterator

import numpy as np

from ._base import ReaderNote, fail, note, one_line

__all__ = ["open_las", "ASPRS_CLASSES", "GROUND"]

#: The ASPRS standard point classes (LAS 1.4, table 17), for messages.
ASPRS_CLASSES = {
    0: "never classified",
    1: "unclassified",
    2: "ground",
    3: "low vegetation",
    4: "medium vegetation",
    5: "high vegetation",
    6: "building",
    7: "low point (noise)",
    8: "model key-point",
    9: "water",
    10: "rail",
    11: "road surface",
    12: "overlap",
    13: "wire guard",
    14: "wire conductor",
    15: "transmission tower",
    16: "wire connector",
    17: "bridge deck",
    18: "high noise",
}
#: The ground class, kept by ``classes="auto"``.
GROUND = 2


def _laspy():
    try:
        import laspy
    except ImportError:  # a dependency; a broken install still says what to do
        raise ImportError("reading LAS/LAZ files needs laspy and lazrs: pip install laspy lazrs") from None
    return laspy


def _errors(laspy) -> tuple[type[BaseException], ...]:
    """What laspy and lazrs raise on a bad file (lazrs' LazrsError is a RuntimeError)."""
    return (
        laspy.errors.LaspyException,
        ValueError,
        OSError,
        EOFError,
        RuntimeError,
        KeyError,
        IndexError,
        OverflowError,
        TypeError,
    )


def class_list(counts: np.ndarray) -> str:
    """``'1 (unclassified): 5,000, 6 (building): 3,000'`` for the nonzero counts by class."""
    return ", ".join(f"{c} ({ASPRS_CLASSES.get(c, 'user class')}): {int(counts[c]):,}" for c in np.flatnonzero(counts))


def _no_decompressor(path: pathlib.Path, why: str) -> ValueError:
    return fail(path, f"a compressed LAZ file, and no LAZ decompressor is installed ({why}): pip install lazrs")


def _classes_text(classes: tuple[int, ...]) -> str:
    """``'class 9 (water)'``, ``'classes 1 (unclassified) and 6 (building)'``."""
    names = [f"{c} ({ASPRS_CLASSES.get(c, 'user class')})" for c in classes]
    if len(names) == 1:
        return f"class {names[0]}"
    return f"classes {', '.join(names[:-1])} and {names[-1]}"


def _check_header(path: pathlib.Path, header) -> None:
    if header.point_count == 0:
        raise fail(path, "holds no points (its header's point count is 0)")
    for axis, scale, offset in zip("xyz", header.scales, header.offsets):
        if not (math.isfinite(scale) and scale != 0):
            raise fail(
                path,
                f"header field {axis} scale = {scale:g} must be a nonzero finite number: a corrupt "
                "header, copy the file again",
            )
        if not math.isfinite(offset):
            raise fail(
                path, f"header field {axis} offset = {offset:g} must be finite: a corrupt header, copy the file again"
            )
        if not math.isfinite(abs(scale) * 2.0**31 + abs(offset)) or abs(scale) * 2.0**31 + abs(offset) > 1e100:
            raise fail(
                path,
                f"header fields {axis} scale = {scale:g} and offset = {offset:g} put coordinates "
                "beyond ±1e100: a corrupt header, copy the file again",
            )


def open_las(path: pathlib.Path, *, classes, chunk_points: int) -> tuple[int, Callable]:
    """The file's point count and a function of a progress bar yielding ``(x, y, z)`` blocks of
    the points ``classes`` keeps (see the module docstring)."""
    laspy = _laspy()
    errors = _errors(laspy)
    try:
        with laspy.open(path) as reader:
            header = reader.header
    except errors as exc:
        why = one_line(exc)
        if "LazBackend" in why:
            raise _no_decompressor(path, why) from None
        if "empty" in why or "small" in why:
            raise fail(path, f"truncated inside its header ({why}); copy the file again") from None
        raise fail(path, f"not a readable LAS/LAZ file ({why})") from None
    _check_header(path, header)
    if header.are_points_compressed and not laspy.LazBackend.detect_available():
        raise _no_decompressor(path, "laspy finds no LAZ backend")
    total, record = header.point_count, header.point_format.size
    if not header.are_points_compressed:
        size = path.stat().st_size
        complete = max(0, size - header.offset_to_point_data) // record
        if complete < total:
            raise fail(
                path,
                f"truncated: its header declares {total:,} points of {record} bytes from byte "
                f"{header.offset_to_point_data:,}, the file holds {complete:,} complete points; "
                "copy the file again",
            )
    wanted = None if classes is None else (GROUND,) if classes == "auto" else tuple(classes)

    def passes(bar) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        read = 0
        try:
            with laspy.open(path) as reader:
                for points in reader.chunk_iterator(chunk_points):
                    kinds = np.asarray(points.classification)
                    x, y, z = np.asarray(points.x), np.asarray(points.y), np.asarray(points.z)
                    read += len(kinds)
                    bar.update(len(kinds))
                    yield kinds, x, y, z
        except errors as exc:
            if "LazBackend" in one_line(exc):
                raise _no_decompressor(path, one_line(exc)) from None
            raise fail(
                path,
                f"corrupt or truncated point data after point {read:,} of {total:,} "
                f"({one_line(exc)}); copy the file again",
            ) from None
        if read < total:
            raise fail(
                path, f"truncated: its header declares {total:,} points, the file holds {read:,}; copy the file again"
            )

    def chunks(bar) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        counts = np.zeros(256, dtype=np.int64)
        kept = 0
        for kinds, x, y, z in passes(bar):
            counts += np.bincount(kinds, minlength=256)[:256]
            if wanted is not None:
                mask = np.isin(kinds, wanted)
                x, y, z = x[mask], y[mask], z[mask]
            kept += len(x)
            if len(x):
                yield x, y, z
        has_classes = bool(counts[2:].any())
        if classes == "auto" and kept == 0:
            bar.reset(total)
            bar.set_description(f"{path.name} (no ground points: every point)")
            for _, x, y, z in passes(bar):
                yield x, y, z
            if has_classes:
                note(
                    path,
                    f"no ground (class 2) points, so all {total:,} points are kept: classes "
                    f"{class_list(counts)}; choose with classes=(…)",
                    ReaderNote,
                )
            return
        if kept == 0:
            present = tuple(int(c) for c in np.flatnonzero(counts))
            raise fail(
                path,
                f"no points of {_classes_text(wanted)}: its {total:,} points are of classes "
                f"{class_list(counts)}; "
                f"choose among them with classes={present if len(present) > 1 else present[0]!r}, "
                "or classes=None for every point",
            )
        if kept < total:
            kind = "ground points (class 2)" if classes == "auto" else f"points of {_classes_text(wanted)}"
            left = counts.copy()
            left[list(wanted)] = 0
            note(
                path,
                f"kept {kept:,} {kind} of {total:,}; left out classes {class_list(left)}; "
                "classes=None keeps every point",
                ReaderNote,
            )

    return total, chunks
