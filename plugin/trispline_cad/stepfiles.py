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
:func:`compact_step_bytes` does it to the bytes OCC's writer leaves in memory, so that
:func:`trispline_cad.files.export` writes a STEP file once (issue 23, item 6): compiled,
0.14× the CPU time of the regular expressions it replaces at 100 × 100 exact cells
(``benchmarks/bench_occ.py --step 100``), with the same bytes; those regular expressions
(:func:`_compact_text`) stay as its reference and its fallback for files it does not handle.
"""

from __future__ import annotations

import os
import pathlib
import re

import numpy as np

from trispline_core.compiled import njit

__all__ = ["compact_step", "compact_step_bytes", "load_kernels", "MERGEABLE"]

#: Entity types that are pure geometry or representation: equal text means equal meaning.
MERGEABLE = frozenset(
    {
        "CARTESIAN_POINT",
        "DIRECTION",
        "VECTOR",
        "LINE",
        "CIRCLE",
        "ELLIPSE",
        "B_SPLINE_CURVE_WITH_KNOTS",
        "B_SPLINE_SURFACE_WITH_KNOTS",
        "BEZIER_CURVE",
        "BEZIER_SURFACE",
        "DEFINITIONAL_REPRESENTATION",
        "PCURVE",
        "AXIS2_PLACEMENT_2D",
        "AXIS2_PLACEMENT_3D",
        "PLANE",
    }
)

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
    if body.startswith("("):  # a complex instance: only the 2-D parametric context
        return "PARAMETRIC_REPRESENTATION_CONTEXT" in body and "GLOBAL_UNCERTAINTY" not in body
    kind = _TYPE.match(body)
    return kind is not None and kind.group(0) in MERGEABLE


def compact_step(path: str | os.PathLike, *, in_place: bool = False) -> tuple[int, int]:
    """Rewrite the STEP file at ``path`` with repeated geometry written once; return (bytes before, after).

    The file is replaced atomically (written next to it, then renamed), or with
    ``in_place`` overwritten where it is (for a staging file that nobody reads yet, so
    that no second scratch file can be left behind by a kill).  A file
    this function does not recognise as one ``DATA`` section of ``#n = ...;``
    entities is left as it is.  :func:`compact_step_bytes` does the same to a file's
    bytes in memory (the one pass of :func:`trispline_cad.files.export`).
    """
    path = pathlib.Path(path)
    raw = path.read_bytes()
    before = len(raw)
    compact = compact_step_bytes(raw)
    del raw
    if compact is None:
        return before, before
    tmp = path if in_place else path.with_name(path.name + ".compact")
    with open(tmp, "wb") as out:
        out.write(compact)
    if not in_place:
        os.replace(tmp, path)
    return before, path.stat().st_size


def compact_step_bytes(raw: bytes) -> bytes | None:
    """The compacted bytes of the STEP file ``raw`` (see :func:`compact_step`), or None if ``raw``
    is not recognised as one ``DATA`` section of ``#n = ...;`` entities.

    Compiled (:func:`_scan`, :func:`_merge`): 84 MB of OCC's output at 100 × 100 exact cells
    in well under a second where the regular expressions of :func:`_compact_text` took
    about 10 s.  A file outside what the compiled path handles exactly (non-ASCII
    whitespace, an unterminated string, a dangling or repeated entity number, ...) goes
    through :func:`_compact_text`, which gives the same bytes wherever both apply.
    """
    begin = raw.find(b"\nDATA;")
    end = raw.find(b"\nENDSEC;", begin + 6) if begin >= 0 else -1
    if end < 0:
        return None
    fast = _compact_data(raw, begin + 6, end)
    if fast is None:
        text = _compact_text(raw.decode("latin-1"))
        return None if text is None else text.encode("latin-1")
    view = memoryview(raw)
    return b"".join((view[:begin], b"\nDATA;\n", fast, view[end + 1 :]))


def _compact_text(text: str) -> str | None:
    """:func:`compact_step_bytes` by regular expressions, on the file's text (latin-1): the
    reference of the compiled path, and its fallback."""
    head, sep, rest = text.partition("\nDATA;")
    del text
    data, sep2, tail = rest.partition("\nENDSEC;")
    del rest
    if not sep or not sep2:
        return None
    bodies: dict[int, str] = {}
    order: list[int] = []
    start = 0
    for end in _ends(data):
        match = _ENTITY.match(data, start, end)
        if match is None:
            return None
        ident = int(match.group(1))
        bodies[ident] = _normalised(data[match.end() : end])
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
        canonical[ident] = ident  # no cycles in geometry; guards a malformed file
        key = _rewrite(body, resolve)
        rep = seen.setdefault(key, ident)
        bodies[ident] = key
        canonical[ident] = rep
        return rep

    for ident in order:
        resolve(ident)
    out = [head, "\nDATA;\n"]
    for ident in order:
        if canonical[ident] == ident:
            body = bodies[ident]
            out.append(f"#{ident}={body if _mergeable(body) else _rewrite(body, resolve)};\n")
    out.append("ENDSEC;" + tail)
    return "".join(out)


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


# --------------------------------------------------------------------------- the compiled path
#
# The same algorithm as _compact_text on the DATA section's bytes, in two kernels: _scan
# splits the entities (``#n = body;``), normalises their bodies (no whitespace outside
# strings) and finds their references; _merge resolves the geometry depth first in the
# order _compact_text's recursion does (so that the first of equal texts is the same one),
# merges equal texts through a hash table (compared byte for byte) and writes the section.
# Either returns a negative status where _compact_text would not run the same way; then
# that is used.

_WS = np.zeros(256, np.bool_)
_WS[[0x20, 0x09, 0x0D, 0x0A]] = True  # what both paths remove
_CLASS = np.zeros(256, np.uint8)  # 1 space, 2 quote, 3 ';', 4 digit, 5 '#'
_CLASS[_WS] = 1
_CLASS[ord("'")], _CLASS[ord(";")], _CLASS[ord("#")] = 2, 3, 5
_CLASS[ord("0") : ord("9") + 1] = 4
_EXOTIC = [bytes([c]) for c in (0x0B, 0x0C, 0x1C, 0x1D, 0x1E, 0x1F, 0x85, 0xA0)]  # Python's \s beyond ASCII's
_TYPECHAR = np.zeros(256, np.bool_)  # [A-Z_0-9]
_TYPECHAR[[ord(c) for c in "ABCDEFGHIJKLMNOPQRSTUVWXYZ_0123456789"]] = True
_NAMES = sorted(MERGEABLE)
_NAME_TABLE = np.zeros((len(_NAMES), max(map(len, _NAMES))), np.uint8)
_NAME_LENGTHS = np.array([len(n) for n in _NAMES], np.int64)
for _i, _n in enumerate(_NAMES):
    _NAME_TABLE[_i, : len(_n)] = np.frombuffer(_n.encode(), np.uint8)
_QUOTE, _HASH, _SEMI, _EQ, _OPEN = ord("'"), ord("#"), ord(";"), ord("="), ord("(")


@njit(cache=True, nogil=True)
def _scan(data, hashes, ws, cls, typechar, names, name_lengths):
    """Entities of ``data`` (holding ``hashes`` '#'): (status, norm, idents, starts, ends, kinds, ref_first,
    ref_pos, ref_len, ref_val, count, refs, norm length).  kinds: 0 not mergeable, 1 mergeable, 2 a complex
    instance (decided by the caller)."""
    n = data.size
    norm = np.empty(n, np.uint8)
    cap = hashes + 1  # every entity and every reference has its '#'
    idents = np.empty(cap, np.int64)
    starts = np.empty(cap, np.int64)
    ends = np.empty(cap, np.int64)
    kinds = np.zeros(cap, np.uint8)
    ref_first = np.empty(cap + 1, np.int64)
    rcap = hashes + 1
    ref_pos = np.empty(rcap, np.int64)
    ref_len = np.empty(rcap, np.int64)
    ref_val = np.empty(rcap, np.int64)
    count = 0
    refs = 0
    m = 0
    pos = 0
    empty = (
        np.int64(0),
        norm,
        idents,
        starts,
        ends,
        kinds,
        ref_first,
        ref_pos,
        ref_len,
        ref_val,
        np.int64(0),
        np.int64(0),
        np.int64(0),
    )
    while True:
        while pos < n and ws[data[pos]]:
            pos += 1
        if pos == n:
            break
        # the header: '#', digits, whitespace, '=', whitespace (as _ENTITY)
        if data[pos] != _HASH:
            return (np.int64(-2),) + empty[1:]
        pos += 1
        ident = 0
        digits = 0
        while pos < n and 48 <= data[pos] <= 57:
            ident = ident * 10 + (data[pos] - 48)
            digits += 1
            pos += 1
            if digits > 12:
                return (np.int64(-3),) + empty[1:]
        if digits == 0:
            return (np.int64(-2),) + empty[1:]
        while pos < n and ws[data[pos]]:
            pos += 1
        if pos == n or data[pos] != _EQ:
            return (np.int64(-2),) + empty[1:]
        pos += 1
        while pos < n and ws[data[pos]]:
            pos += 1
        # the body, up to the ';' outside strings that whitespace and '#' or the end follow (as _END),
        # without whitespace outside strings, and its references '#' digits (as _REF / _TOKEN) on the way
        start = m
        if count == cap:
            return (np.int64(-5),) + empty[1:]
        ref_first[count] = refs
        quoted = False
        closed = False
        hash_at = -1  # the '#' of a reference being read, in norm
        value = 0
        while pos < n:
            c = data[pos]
            pos += 1
            if quoted:
                norm[m] = c
                m += 1
                if c == _QUOTE:
                    quoted = False
                continue
            k = cls[c]
            if k == 1:  # whitespace: dropped, a reference goes on
                continue
            if hash_at >= 0:
                if k == 4:  # a digit of the reference
                    value = value * 10 + (c - 48)
                    norm[m] = c
                    m += 1
                    if m - hash_at > 13:
                        return (np.int64(-3),) + empty[1:]
                    continue
                if m - hash_at > 1:  # '#' and digits: a reference
                    if refs == rcap:
                        return (np.int64(-5),) + empty[1:]
                    ref_pos[refs] = hash_at
                    ref_len[refs] = m - hash_at
                    ref_val[refs] = value
                    refs += 1
                hash_at = -1
            if k == 3:  # ';'
                look = pos
                while look < n and ws[data[look]]:
                    look += 1
                if look == n or data[look] == _HASH:
                    closed = True
                    break
            elif k == 2:
                quoted = True
            elif k == 5:
                hash_at = m
                value = 0
            norm[m] = c
            m += 1
        if hash_at >= 0 and m - hash_at > 1:
            if refs == rcap:
                return (np.int64(-5),) + empty[1:]
            ref_pos[refs] = hash_at
            ref_len[refs] = m - hash_at
            ref_val[refs] = value
            refs += 1
        if not closed:  # an unterminated string or entity
            return (np.int64(-4),) + empty[1:]
        idents[count] = ident
        starts[count] = start
        ends[count] = m
        # the kind (as _mergeable): a complex instance, or the leading [A-Z_0-9]+ among the names
        if start < m and norm[start] == _OPEN:
            kinds[count] = 2
        else:
            t = start
            while t < m and typechar[norm[t]]:
                t += 1
            length = t - start
            for a in range(names.shape[0]):
                if name_lengths[a] == length:
                    same = True
                    for b in range(length):
                        if names[a, b] != norm[start + b]:
                            same = False
                            break
                    if same:
                        kinds[count] = 1
                        break
        count += 1
    ref_first[count] = refs
    return (
        np.int64(0),
        norm,
        idents,
        starts,
        ends,
        kinds,
        ref_first,
        ref_pos,
        ref_len,
        ref_val,
        np.int64(count),
        np.int64(refs),
        np.int64(m),
    )


@njit(cache=True, nogil=True, inline="always")
def _put_int(out, o, value):
    """Write ``value`` (≥ 0) in decimal at ``out[o:]``; return the new end."""
    digits = 1
    v = value
    while v >= 10:
        v //= 10
        digits += 1
    for d in range(digits):
        out[o + digits - 1 - d] = 48 + value % 10
        value //= 10
    return o + digits


@njit(cache=True, nogil=True, inline="always")
def _body(out, o, norm, s, e, r0, r1, ref_pos, ref_len, ref_val, canon, index):
    """Write the body ``norm[s:e]`` with its references replaced by their representatives."""
    p = s
    for r in range(r0, r1):
        q = ref_pos[r]
        while p < q:  # byte loops: the pieces are short
            out[o] = norm[p]
            o += 1
            p += 1
        out[o] = _HASH
        o = _put_int(out, o + 1, canon[index[ref_val[r]]])
        p = q + ref_len[r]
    while p < e:
        out[o] = norm[p]
        o += 1
        p += 1
    return o


@njit(cache=True, nogil=True)
def _merge(norm, idents, starts, ends, kinds, ref_first, ref_pos, ref_len, ref_val, count, refs, size):
    """The compacted DATA section (status, bytes, length); status < 0: a dangling or repeated number."""
    top = 0
    for e in range(count):
        top = max(top, idents[e])
    for r in range(refs):
        top = max(top, ref_val[r])
    if top > 4 * count + (1 << 20):  # sparse numbers: the dictionaries of _compact_text
        return np.int64(-8), norm[:0], np.int64(0)
    index = np.full(top + 1, -1, np.int64)
    for e in range(count):
        if index[idents[e]] >= 0:
            return np.int64(-6), norm[:0], np.int64(0)
        index[idents[e]] = e
    for r in range(refs):
        if index[ref_val[r]] < 0:
            return np.int64(-7), norm[:0], np.int64(0)
    # room for every body, its '#n=' and ';\n', and references that grow to 13 digits
    room = size + count * 16 + refs * 14 + 16
    keys = np.empty(room, np.uint8)
    key_start = np.zeros(count, np.int64)
    key_end = np.zeros(count, np.int64)
    canon = idents.copy()
    state = np.zeros(count, np.uint8)  # 0 new, 1 being resolved, 2 resolved
    width = 1
    while width < 2 * count + 2:
        width *= 2
    table = np.full(2 * width, -1, np.int64)  # per slot: the key's hash, then its entity (one cache line)
    stack = np.empty(count + 1, np.int64)
    cursor = np.empty(count + 1, np.int64)
    o = 0
    for first in range(count):
        if state[first] != 0:
            continue
        if kinds[first] != 1:
            state[first] = 2
            continue
        depth = 0
        stack[0] = first
        cursor[0] = ref_first[first]
        state[first] = 1
        while depth >= 0:
            t = stack[depth]
            c = cursor[depth]
            if c < ref_first[t + 1]:
                cursor[depth] = c + 1
                j = index[ref_val[c]]
                if state[j] == 0:
                    if kinds[j] == 1:
                        depth += 1
                        stack[depth] = j
                        cursor[depth] = ref_first[j]
                        state[j] = 1
                    else:
                        state[j] = 2
                continue
            # every reference resolved: the key, then the first entity with the same key
            k0 = o
            o = _body(
                keys,
                o,
                norm,
                starts[t],
                ends[t],
                ref_first[t],
                ref_first[t + 1],
                ref_pos,
                ref_len,
                ref_val,
                canon,
                index,
            )
            h = np.uint64(14695981039346656037)
            for b in range(k0, o):
                h = (h ^ np.uint64(keys[b])) * np.uint64(1099511628211)
            hk = np.int64(h >> np.uint64(1))  # ≥ 0: -1 marks an empty slot
            slot = np.int64(h & np.uint64(width - 1))
            rep = -1
            while table[2 * slot + 1] >= 0:
                other = table[2 * slot + 1]
                if table[2 * slot] == hk and key_end[other] - key_start[other] == o - k0:
                    same = True
                    a0 = key_start[other]
                    for b in range(o - k0):
                        if keys[a0 + b] != keys[k0 + b]:
                            same = False
                            break
                    if same:
                        rep = other
                        break
                slot = (slot + 1) & (width - 1)
            if rep >= 0:
                canon[t] = idents[rep]
                o = k0  # the key is not kept
            else:
                table[2 * slot] = hk
                table[2 * slot + 1] = t
                key_start[t] = k0
                key_end[t] = o
            state[t] = 2
            depth -= 1
    out = np.empty(room, np.uint8)
    w = 0
    for e in range(count):
        if canon[e] != idents[e]:
            continue
        out[w] = _HASH
        w = _put_int(out, w + 1, idents[e])
        out[w] = _EQ
        w += 1
        if kinds[e] == 1:
            for b in range(key_start[e], key_end[e]):
                out[w] = keys[b]
                w += 1
        else:
            w = _body(
                out,
                w,
                norm,
                starts[e],
                ends[e],
                ref_first[e],
                ref_first[e + 1],
                ref_pos,
                ref_len,
                ref_val,
                canon,
                index,
            )
        out[w] = _SEMI
        out[w + 1] = 10
        w += 2
    return np.int64(0), out, np.int64(w)


def _compact_data(raw: bytes, begin: int, end: int) -> bytes | None:
    """The compacted DATA section ``raw[begin:end]`` (what follows ``DATA;`` up to ``ENDSEC;``), or None:
    use _compact_text."""
    if any(raw.find(c, begin, end) >= 0 for c in _EXOTIC):
        return None
    array = np.frombuffer(raw, np.uint8)[begin:end]
    status, norm, idents, starts, ends, kinds, ref_first, ref_pos, ref_len, ref_val, count, refs, size = _scan(
        array, raw.count(b"#", begin, end), _WS, _CLASS, _TYPECHAR, _NAME_TABLE, _NAME_LENGTHS
    )
    if status < 0:
        return None
    for e in np.flatnonzero(kinds[:count] == 2).tolist():  # complex instances: the 2-D context only
        body = norm[starts[e] : ends[e]].tobytes()
        kinds[e] = b"PARAMETRIC_REPRESENTATION_CONTEXT" in body and b"GLOBAL_UNCERTAINTY" not in body
    status, out, length = _merge(
        norm, idents, starts, ends, kinds, ref_first, ref_pos, ref_len, ref_val, count, refs, size
    )
    if status < 0:
        return None
    return out[:length].tobytes()


def load_kernels() -> None:
    """Load (or compile, the first time on a machine) the compiled path: about 0.3 s once a process.
    :func:`trispline_cad.files.export` calls it before it forks a writer, so that every
    write's child has them already."""
    _compact_data(b"\n#1=CARTESIAN_POINT('',(0.));", 0, 29)
