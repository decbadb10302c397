"""Scattered points in text columns (``.xyz``, ``.txt``, ``.csv``): :func:`open_columns`.

* Lines that are blank or start with ``#`` are skipped, and so is anything after a ``#``.
* The delimiter is sniffed from the first data line unless given: ``;`` if the line has one (then a
  decimal comma is named as such), else ``,`` or ``|``, else a tab if the fields hold no spaces, else
  any run of whitespace.
* A header is the first line when it has a name where the next line has a number (``x,y,z``,
  ``id east north height``); quotes around names are dropped.
* The columns are chosen by ``columns=(x, y, z)``, names of the header (any case) or 0-based
  indices; without it, a header's ``x``, ``y`` and ``z`` columns, or the only three columns.  Only
  the chosen columns must be numbers (a description column may hold text).

The data are parsed by numpy's C reader (``numpy.loadtxt``) in blocks of ``chunk_points`` lines;
when a block fails, the first bad line is found by halving the block and named with its column.
"""

from __future__ import annotations

import itertools
import pathlib
import re
import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import NamedTuple

import numpy as np

from ._base import fail, is_number

__all__ = ["open_columns", "csv_holds_scattered", "TextLayout", "sniff"]

_DELIMITERS = (";", ",", "|", "\t")
_SNIFF_BYTES = 1 << 16
_SNIFF_LIMIT = 1 << 20  # how far the header and first data line are looked for
_DECIMAL_COMMA = re.compile(r"^[+-]?\d+,\d+$")


class TextLayout(NamedTuple):
    """How a text file of columns is laid out, from its first lines."""

    delimiter: str | None  #: None: any whitespace
    names: tuple[str, ...] | None  #: the header's column names, or None without a header
    width: int  #: fields on the first data line
    skip: int  #: lines before the first data line (comments, blank lines, the header)
    first_data_line: int  #: its number (1-based)


def _strip_comment(line: str) -> str:
    return line.split("#", 1)[0].strip()


def _split(line: str, delimiter: str | None) -> list[str]:
    text = _strip_comment(line)
    fields = text.split(delimiter) if delimiter else text.split()
    return [field.strip().strip('"').strip("'").strip() for field in fields]


def _sniff_delimiter(line: str) -> str | None:
    """``;``, ``,`` or ``|`` if the line has one (in that order), a tab if it has tabs and no spaces
    between its fields, else None (any whitespace)."""
    text = _strip_comment(line)
    found = next((d for d in _DELIMITERS if d in text), None)
    if found == "\t" and " " in text:
        return None
    return found


def _numberish(token: str) -> bool:
    """A number, or one written with a decimal comma (so that such a line is not taken for a header)."""
    return is_number(token) or bool(_DECIMAL_COMMA.match(token))


def _reads(token: str) -> bool:
    """True when numpy's reader (not Python's float: ``1_000``) reads ``token`` as a number."""
    try:
        np.loadtxt([token], dtype=float, ndmin=1, comments=None)
    except ValueError:
        return False
    return True


def _first_lines(path: pathlib.Path, count: int = 2) -> list[tuple[int, str]]:
    """Up to ``count`` (number, line) pairs of lines that hold something, from the first MiB."""
    with open(path, "rb") as raw:
        if b"\x00" in raw.read(_SNIFF_BYTES):
            raise fail(path, "not a text file (it holds NUL bytes: binary data)")
    found: list[tuple[int, str]] = []
    seen = ""
    with open(path, encoding="utf-8-sig", errors="replace", newline=None) as handle:
        for number, line in enumerate(iter(lambda: handle.readline(_SNIFF_LIMIT), ""), start=1):
            seen = seen or line.strip()
            if _strip_comment(line):
                found.append((number, line))
                if len(found) == count:
                    break
            if handle.tell() > _SNIFF_LIMIT:
                break
    if not seen:
        raise fail(path, "the file is empty; scattered points are lines of x, y, z")
    return found


def sniff(path: pathlib.Path, delimiter: str | None = None) -> TextLayout:
    """The layout of a text file of columns: delimiter, header names, width and where the data start."""
    found = _first_lines(path)
    if not found:
        raise fail(
            path,
            "holds no data lines (only comments or blank lines) in its first MiB; scattered points "
            "are lines of x, y, z",
        )
    (first_number, first), second = found[0], (found[1] if len(found) > 1 else None)
    if delimiter is None:
        delimiter = _sniff_delimiter(second[1] if second else first)
    tokens = _split(first, delimiter)
    if second is not None:
        following = _split(second[1], delimiter)
        header = any(not _numberish(a) and _numberish(b) for a, b in zip(tokens, following))
    else:
        header = not any(_numberish(t) for t in tokens)
    if header:
        if second is None:
            raise fail(path, f"holds a header (line {first_number}) but no data lines")
        width = len(_split(second[1], delimiter))
        return TextLayout(delimiter, tuple(tokens), width, second[0] - 1, second[0])
    return TextLayout(delimiter, None, len(tokens), first_number - 1, first_number)


def csv_holds_scattered(path: pathlib.Path) -> bool:
    """A ``.csv`` holds scattered points when it has a header, or exactly three columns of numbers."""
    try:
        layout = sniff(path)
    except (ValueError, OSError):
        return False
    return layout.names is not None or layout.width == 3


def _choose(path: pathlib.Path, layout: TextLayout, columns: Sequence[str | int] | None) -> tuple[int, int, int]:
    """The 0-based indices of the x, y and z columns."""
    names = layout.names
    shown = ", ".join(repr(n) for n in names) if names else ""
    how = "say which hold x, y and z: columns=(x, y, z) with names of the header or 0-based indices"
    if columns is None:
        if names is not None:
            lower = [n.lower() for n in names]
            if all(lower.count(axis) == 1 for axis in "xyz"):
                return lower.index("x"), lower.index("y"), lower.index("z")
            if layout.width == 3:
                return 0, 1, 2
            raise fail(path, f"its header ({shown}) has no columns named x, y and z; {how}")
        if layout.width == 3:
            return 0, 1, 2
        if layout.width < 3:
            raise fail(
                path,
                f"line {layout.first_data_line} has {layout.width} column"
                f"{'s' if layout.width != 1 else ''}; scattered points need three (x, y, z)"
                + ("" if layout.delimiter is None else f", separated by {layout.delimiter!r}"),
            )
        raise fail(
            path,
            f"line {layout.first_data_line} has {layout.width} columns and no header names them; "
            f"{how} (e.g. columns=(1, 2, 3) for 'id x y z ...')",
        )
    chosen = []
    for role, column in zip("xyz", columns):
        if isinstance(column, str):
            if names is None:
                raise fail(
                    path,
                    f"columns names {column!r} but the file has no header line; give 0-based "
                    f"indices (0 to {layout.width - 1}), e.g. columns=(0, 1, 2)",
                )
            matches = [i for i, n in enumerate(names) if n.lower() == column.lower()]
            if len(matches) != 1:
                raise fail(
                    path,
                    f"its header ({shown}) has {'no' if not matches else 'several'} column "
                    f"{column!r} for {role}; {how}",
                )
            chosen.append(matches[0])
        else:
            if not 0 <= column < layout.width:
                raise fail(
                    path,
                    f"columns asks for column index {column} for {role}, but line "
                    f"{layout.first_data_line} has {layout.width} columns (indices 0 to "
                    f"{layout.width - 1})",
                )
            chosen.append(column)
    return tuple(chosen)


class _Parser(NamedTuple):
    path: pathlib.Path
    delimiter: str | None
    columns: tuple[int, int, int]
    labels: tuple[str, str, str]

    def parse(self, lines: list[str]) -> np.ndarray:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "input contained no data"
            return np.loadtxt(
                lines, dtype=float, delimiter=self.delimiter, usecols=self.columns, comments="#", ndmin=2, quotechar='"'
            )

    def first_failure(self, lines: list[str]) -> int:
        """The index of the first line of ``lines`` that numpy cannot read (halving the block)."""
        lo, hi = 0, len(lines)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            try:
                self.parse(lines[lo:mid])
            except ValueError:
                hi = mid
            else:
                lo = mid
        return lo

    def explain(self, line: str, number: int) -> ValueError:
        """The error naming what is wrong with ``line`` (number ``number``)."""
        fields = _split(line, self.delimiter)
        need = max(self.columns) + 1
        if len(fields) < need:
            return fail(
                self.path,
                f"line {number} has {len(fields)} field{'s' if len(fields) != 1 else ''}, "
                f"the columns chosen need {need}",
            )
        for column, label in zip(self.columns, self.labels):
            token = fields[column]
            if not _reads(token):
                hint = ""
                if _DECIMAL_COMMA.match(token):
                    hint = (
                        "; a decimal comma? trispline reads decimal points: replace the commas in numbers "
                        "by points (and separate the columns by ';', tabs or spaces)"
                    )
                return fail(
                    self.path, f"line {number}, column {column + 1} ({label}): {token[:40]!r} is not a number{hint}"
                )
        return fail(self.path, f"line {number} cannot be read: {line.strip()[:60]!r}")

    def data_line(self, lines: list[str], row: int) -> int:
        """The index in ``lines`` of data row ``row`` (lines with nothing but comments are not rows)."""
        seen = -1
        for index, line in enumerate(lines):
            if _strip_comment(line):
                seen += 1
                if seen == row:
                    return index
        raise AssertionError("row beyond the block")


def open_columns(
    path: pathlib.Path, *, columns: Sequence[str | int] | None, delimiter: str | None, chunk_points: int
) -> tuple[int, Callable[..., Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]]]:
    """The file's size in bytes and a function of a progress bar yielding ``(x, y, z)`` blocks."""
    layout = sniff(path, delimiter)
    chosen = _choose(path, layout, columns)
    labels = tuple(f"{role}, {layout.names[c]!r}" if layout.names else role for role, c in zip("xyz", chosen))
    parser = _Parser(path, layout.delimiter, chosen, labels)

    def chunks(bar) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        with open(path, encoding="utf-8-sig", errors="surrogateescape", newline=None) as handle:
            before = layout.skip  # lines before the current block
            for _ in itertools.islice(handle, layout.skip):
                pass
            while lines := list(itertools.islice(handle, chunk_points)):
                try:
                    data = parser.parse(lines)
                except ValueError:
                    index = parser.first_failure(lines)
                    raise parser.explain(lines[index], before + index + 1) from None
                finite = np.isfinite(data)
                if not finite.all():
                    row, column = np.argwhere(~finite)[0]
                    number = before + parser.data_line(lines, row) + 1
                    raise fail(
                        path,
                        f"line {number}, column {chosen[column] + 1} ({labels[column]}): "
                        f"{data[row, column]} is not finite; remove or fix that point",
                    )
                bar.update(sum(map(len, lines)))
                before += len(lines)
                if len(data):
                    yield data[:, 0].copy(), data[:, 1].copy(), data[:, 2].copy()

    return path.stat().st_size, chunks
