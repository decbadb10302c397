"""Smaller STEP files of exact B-reps: the geometry OCC's writer repeats, written once.

OCC's STEP writer writes every geometric entity once per use: each pcurve gets
its own 2-D B-spline curve, two ``CARTESIAN_POINT``\\ s and its own parametric
representation context, although the exact mode's 3 × 2 m n pcurves are five
segments of the unit square; every surface writes its 16 poles although the
boundary rows are the edge curves' poles and the neighbours'.  Measured on the
exact solid of 20 × 20 cells (``benchmarks/bench_occ.py``): 4.1 KB per face, of
which the points are 2.1 KB and the pcurves with their contexts 1.3 KB.

:func:`compact_step` rewrites a written file: geometric entities with the same
text (after their own references are merged) become one entity, referenced from
every use (STEP Part 21 allows any instance to be referenced many times); then
the entities are renumbered and written one per line without spaces.  Topology
(vertices, edges, loops, faces, shells) is never merged, and numbers are kept
digit for digit, so the model read back is the same B-rep.
"""

from __future__ import annotations

import os
import pathlib
import re

__all__ = ["compact_step", "MERGEABLE"]

#: Entity types that are pure geometry or representation: equal text means equal meaning.
MERGEABLE = frozenset({
    "CARTESIAN_POINT", "DIRECTION", "VECTOR", "LINE", "CIRCLE", "ELLIPSE",
    "B_SPLINE_CURVE_WITH_KNOTS", "B_SPLINE_SURFACE_WITH_KNOTS", "BEZIER_CURVE", "BEZIER_SURFACE",
    "DEFINITIONAL_REPRESENTATION", "PCURVE", "AXIS2_PLACEMENT_2D", "AXIS2_PLACEMENT_3D", "PLANE",
})

_ENTITY = re.compile(r"\s*#(\d+)\s*=\s*", re.S)
_END = re.compile(r"'(?:[^']|'')*'|(;)(?=\s*(?:#|$))")
_TOKEN = re.compile(r"('(?:[^']|'')*')|#(\d+)|\s+")
_TYPE = re.compile(r"[A-Z_0-9]+")


_SPACE = str.maketrans("", "", " \t\r\n")
_REF = re.compile(r"#(\d+)")


def _plain(body: str) -> bool:
    """Whether ``body``'s strings are all empty (``''``): then no ``#`` or space is inside a string."""
    return "'" not in body.replace("''", "")


def _normalised(body: str) -> str:
    """``body`` without whitespace outside strings."""
    if _plain(body):
        return body.translate(_SPACE)
    return _TOKEN.sub(lambda m: m.group(0) if m.group(1) or m.group(2) else "", body)


def _mergeable(body: str) -> bool:
    if body.startswith("("):          # a complex instance: only the 2-D parametric context
        return "PARAMETRIC_REPRESENTATION_CONTEXT" in body and "GLOBAL_UNCERTAINTY" not in body
    kind = _TYPE.match(body)
    return kind is not None and kind.group(0) in MERGEABLE


def compact_step(path: str | os.PathLike, *, in_place: bool = False) -> tuple[int, int]:
    """Rewrite the STEP file at ``path`` with repeated geometry written once; return (bytes before, after).

    The file is replaced atomically (written next to it, then renamed), or with
    ``in_place`` overwritten where it is (for a staging file that nobody reads yet, so
    that no second scratch file can be left behind by a kill).  A file
    this function does not recognise as one ``DATA`` section of ``#n = ...;``
    entities is left as it is.
    """
    path = pathlib.Path(path)
    text = path.read_text(encoding="latin-1")
    before = len(text.encode("latin-1"))
    head, sep, rest = text.partition("\nDATA;")
    del text
    data, sep2, tail = rest.partition("\nENDSEC;")
    del rest
    if not sep or not sep2:
        return before, before
    bodies: dict[int, str] = {}
    order: list[int] = []
    start = 0
    for end in _ends(data):
        match = _ENTITY.match(data, start, end)
        if match is None:
            return before, before
        ident = int(match.group(1))
        bodies[ident] = _normalised(data[match.end():end])
        order.append(ident)
        start = end + 1
    del data

    canonical: dict[int, int] = {}
    seen: dict[str, int] = {}

    def resolve(ident: int) -> int:
        """The representative of ``ident`` (geometry: the first with the same text)."""
        done = canonical.get(ident)
        if done is not None:
            return done
        body = bodies[ident]
        if not _mergeable(body):
            canonical[ident] = ident
            return ident
        canonical[ident] = ident                 # no cycles in geometry; guards a malformed file
        key = _rewrite(body, resolve)
        rep = seen.setdefault(key, ident)
        bodies[ident] = key
        canonical[ident] = rep
        return rep

    for ident in order:
        resolve(ident)
    tmp = path if in_place else path.with_name(path.name + ".compact")
    with open(tmp, "w", encoding="latin-1", newline="\n") as out:
        out.write(head + "\nDATA;\n")
        for ident in order:
            if canonical[ident] == ident:
                body = bodies[ident]
                out.write(f"#{ident}={body if _mergeable(body) else _rewrite(body, resolve)};\n")
        out.write("ENDSEC;" + tail)
    if not in_place:
        os.replace(tmp, path)
    return before, path.stat().st_size


def _ends(data: str):
    """Offsets of the ``;`` that end the entities of a DATA section (outside strings)."""
    for match in _END.finditer(data):
        if match.group(1) is not None:
            yield match.start(1)


def _rewrite(body: str, resolve) -> str:
    """``body`` with every reference ``#n`` replaced by ``#resolve(n)``."""
    if "#" not in body:
        return body
    if _plain(body):
        return _REF.sub(lambda m: f"#{resolve(int(m.group(1)))}", body)
    return _TOKEN.sub(lambda m: m.group(0) if m.group(2) is None else f"#{resolve(int(m.group(2)))}", body)
