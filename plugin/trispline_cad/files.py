"""Writing shapes and meshes to files, atomically: :func:`export`, :func:`read_step`, :func:`read_brep`.

The file extension picks the format.  The formats are one table,
:data:`WRITERS` (extension → what it takes, its writer, a description): STEP,
BREP (from an OCC shape), STL, PLY, GLB, 3MF, OBJ (from a mesh, or an OCC
shape meshed first).  :data:`FORMATS`, the dispatch of :func:`export` and the
``trispline`` command's help all come from it.

Every write goes to a temporary file in the destination directory which is
renamed over the destination (``os.replace``) only once it is complete; on any
failure the temporary is removed, so a destination is either untouched or
complete, never partial.  Under :func:`trispline_cad.termination.handle_termination`
(the ``trispline`` command) OCC's STEP and BREP writers run in a child process, so
that Ctrl-C, SIGTERM and SIGHUP stop a write at once and leave no temporary; a
temporary left by a killed process (SIGKILL) is removed by a later write into the
same directory.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import pathlib
import zipfile
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .checks import check_positive
from .outputs import atomic_output, check_destination
from .shapes import occ_shape, shape_or_mesh
from .termination import run_isolated

# OCP and trimesh take seconds to import; the table of writers below is what the command
# line needs to parse its arguments and print --help, so each function imports them itself.
if TYPE_CHECKING:
    import trimesh
    from OCP.TopoDS import TopoDS_Shape

__all__ = [
    "export",
    "read_step",
    "read_brep",
    "shape_to_mesh",
    "is_valid",
    "WRITERS",
    "Writer",
    "FORMATS",
    "SHAPE_FORMATS",
    "MESH_FORMATS",
]

PathLike = str | os.PathLike


# --------------------------------------------------------------------------- meshing shapes


def face_triangulations(shape: TopoDS_Shape, deflection: float, angular_deflection: float):
    """Mesh ``shape`` (``BRepMesh_IncrementalMesh``, stored on it) and yield ``(nodes, corners)``
    per face: the nodes ``(k, 3)`` in place, the triangles ``(t, 3)`` as 0-based node indices,
    counter-clockwise seen from outside (the face's orientation applied)."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.TopAbs import TopAbs_FACE, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location
    from OCP.TopoDS import TopoDS

    BRepMesh_IncrementalMesh(shape, float(deflection), False, float(angular_deflection), True)
    explorer = TopExp_Explorer(shape, TopAbs_FACE)
    while explorer.More():
        face = TopoDS.Face_s(explorer.Current())
        explorer.Next()
        location = TopLoc_Location()
        tri = BRep_Tool.Triangulation_s(face, location)
        if tri is None:
            continue
        trsf = location.Transformation()
        nodes = np.array([tri.Node(i).Transformed(trsf).Coord() for i in range(1, tri.NbNodes() + 1)])
        corners = (
            np.array([tri.Triangle(i).Get() for i in range(1, tri.NbTriangles() + 1)], dtype=np.int64).reshape(-1, 3)
            - 1
        )
        if face.Orientation() == TopAbs_REVERSED:
            corners = corners[:, ::-1]
        yield nodes, corners


def shape_to_mesh(shape: Any, deflection: float | None = None, angular_deflection: float = 0.3) -> trimesh.Trimesh:
    """Triangulate a shape (``BRepMesh_IncrementalMesh``) into one merged trimesh.

    Parameters
    ----------
    shape : TopoDS_Shape, CadQuery or build123d shape, Workplane, builder …
        Any form :func:`trispline_cad.shapes.occ_shape` takes; its faces'
        triangulations are computed (and stored on the OCC shape).
    deflection : float, optional
        Linear deflection (the largest distance between a triangle and its face);
        default 1e-3 of the bounding-box diagonal.
    angular_deflection : float, optional
        Angular deflection in radians.

    Returns
    -------
    trimesh.Trimesh
        Vertices on the faces' shared edges are merged, so a closed solid gives
        a watertight mesh.
    """
    import trimesh

    shape = occ_shape(shape, "shape", "to mesh")
    if deflection is None:
        from OCP.Bnd import Bnd_Box
        from OCP.BRepBndLib import BRepBndLib

        box = Bnd_Box()
        BRepBndLib.Add_s(shape, box)
        if box.IsVoid():
            raise ValueError("`obj` has no geometry to mesh")
        x0, y0, z0, x1, y1, z1 = box.Get()
        deflection = 1e-3 * math.dist((x0, y0, z0), (x1, y1, z1)) or 1e-3
    vertices, faces, offset = [], [], 0
    for nodes, corners in face_triangulations(shape, deflection, angular_deflection):
        vertices.append(nodes)
        faces.append(corners + offset)
        offset += len(nodes)
    if not faces:
        raise ValueError("`obj` has no faces to mesh")
    mesh = trimesh.Trimesh(np.concatenate(vertices), np.concatenate(faces), process=False)
    mesh.merge_vertices(digits_vertex=max(0, -int(math.floor(math.log10(deflection))) + 2))
    return mesh


# --------------------------------------------------------------------------- writers


@contextlib.contextmanager
def _quiet_occ():
    """Silence OCC's messenger (the STEP translator's statistics on stdout) for the block."""
    from OCP.Message import Message, Message_Gravity

    printers = list(Message.DefaultMessenger_s().Printers())
    levels = [p.GetTraceLevel() for p in printers]
    for p in printers:
        p.SetTraceLevel(Message_Gravity.Message_Fail)
    try:
        yield
    finally:
        for p, level in zip(printers, levels):
            p.SetTraceLevel(level)


def _write_step(shape: TopoDS_Shape, tmp: pathlib.Path, *, pcurves: bool, compact: bool = True) -> None:
    """OCC's STEP writer (AP214, pcurves or not) into memory, compacted by
    :func:`.stepfiles.compact_step_bytes` and written to ``tmp`` once; with ``compact`` False,
    OCC's writer straight to ``tmp`` (the benchmark's and the tests' 'before')."""
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.Interface import Interface_Static
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Controller, STEPControl_Writer

    STEPControl_Controller.Init_s()  # registers the write.* parameters
    saved_mode = Interface_Static.IVal_s("write.surfacecurve.mode")
    saved_schema = Interface_Static.CVal_s("write.step.schema")
    try:
        Interface_Static.SetCVal_s("write.step.schema", "AP214IS")
        Interface_Static.SetIVal_s("write.surfacecurve.mode", 1 if pcurves else 0)

        def write() -> None:
            with _quiet_occ():
                writer = STEPControl_Writer()
                if writer.Transfer(shape, STEPControl_AsIs) != IFSelect_RetDone:
                    raise ValueError("the STEP translator could not transfer the shape")
                if not compact:
                    if writer.Write(str(tmp)) != IFSelect_RetDone:
                        raise OSError(f"the STEP writer failed to write {str(tmp)!r}")
                    return
                stream = io.BytesIO()
                if writer.WriteStream(stream) != IFSelect_RetDone:
                    raise OSError(f"the STEP writer failed to write {str(tmp)!r}")
                del writer
            from .stepfiles import compact_step_bytes

            raw = stream.getvalue()
            del stream
            data = compact_step_bytes(raw)  # OCC's repeated geometry once: 4.2 -> 1.6 KB per exact face
            with open(tmp, "wb") as handle:
                handle.write(raw if data is None else data)

        if compact:
            from .stepfiles import load_kernels

            load_kernels()  # here, not once in every forked child
        run_isolated(write)  # a signal can interrupt it (see run_isolated)
    finally:
        Interface_Static.SetIVal_s("write.surfacecurve.mode", saved_mode)
        if saved_schema:
            Interface_Static.SetCVal_s("write.step.schema", saved_schema)


def _write_brep(shape: TopoDS_Shape, tmp: pathlib.Path) -> None:
    from OCP.BRepTools import BRepTools

    def write() -> None:
        if not BRepTools.Write_s(shape, str(tmp)):
            raise OSError(f"BRepTools could not write {str(tmp)!r}")

    run_isolated(write)


def _write_3mf(mesh: trimesh.Trimesh, tmp: pathlib.Path, batch: int = 65536) -> None:
    """3MF core specification: one object, one build item, units of millimetre."""
    content_types = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
        '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
        '<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
        "</Types>"
    )
    rels = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
        '<Relationship Target="/3D/3dmodel.model" Id="rel0" '
        'Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>'
        "</Relationships>"
    )
    vertices = np.asarray(mesh.vertices, dtype=float)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=5) as archive:
        archive.writestr("[Content_Types].xml", content_types)
        archive.writestr("_rels/.rels", rels)
        with archive.open("3D/3dmodel.model", "w") as model:
            model.write(
                b'<?xml version="1.0" encoding="UTF-8"?>\n'
                b'<model unit="millimeter" xml:lang="en-US" '
                b'xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">'
                b'<resources><object id="1" type="model"><mesh><vertices>'
            )
            for start in range(0, len(vertices), batch):
                chunk = vertices[start : start + batch]
                model.write((('<vertex x="%r" y="%r" z="%r"/>' * len(chunk)) % tuple(chunk.ravel().tolist())).encode())
            model.write(b"</vertices><triangles>")
            for start in range(0, len(faces), batch):
                chunk = faces[start : start + batch]
                model.write(
                    (('<triangle v1="%d" v2="%d" v3="%d"/>' * len(chunk)) % tuple(chunk.ravel().tolist())).encode()
                )
            model.write(b'</triangles></mesh></object></resources><build><item objectid="1"/></build></model>')


def _write_obj(mesh: trimesh.Trimesh, tmp: pathlib.Path, batch: int = 65536) -> None:
    """Wavefront OBJ text: ``v`` lines (``repr`` digits: exact), ``vn`` the mesh's vertex normals
    (the exact ones of :func:`~trispline_cad.mesh.to_mesh`), ``f v//vn`` 1-based; no units."""
    vertices = np.asarray(mesh.vertices, dtype=float)
    normals = np.asarray(mesh.vertex_normals, dtype=float)
    faces = np.asarray(mesh.faces, dtype=np.int64) + 1
    with open(tmp, "w", encoding="ascii", newline="\n") as handle:
        handle.write(f"# trispline: {len(vertices)} vertices, {len(faces)} triangles\n")
        for prefix, rows in (("v", vertices), ("vn", normals)):
            line = f"{prefix} %r %r %r\n"
            for start in range(0, len(rows), batch):
                chunk = rows[start : start + batch]
                handle.write((line * len(chunk)) % tuple(chunk.ravel().tolist()))
        for start in range(0, len(faces), batch):
            chunk = np.repeat(faces[start : start + batch], 2, axis=1)
            handle.write(("f %d//%d %d//%d %d//%d\n" * len(chunk)) % tuple(chunk.ravel().tolist()))


_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])


def _write_stl(mesh: trimesh.Trimesh, tmp: pathlib.Path, batch: int = 1 << 16) -> None:
    """Binary STL, streamed in batches of triangles straight from the vertex and face arrays.

    The bytes trimesh's encoder writes (a zero 80-byte header, the face count, per
    triangle its unit normal, three corners in float32 and a zero attribute; a
    degenerate triangle gets a zero normal), without its whole-mesh (F, 3, 3)
    triangles, cross products, normals and three copies of the file in memory.
    """
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    records = np.zeros(min(batch, len(faces)), dtype=_STL_RECORD)
    with open(tmp, "wb") as handle:
        handle.write(bytes(80) + np.array(len(faces), dtype="<u4").tobytes())
        for start in range(0, len(faces), batch):
            corners = vertices[faces[start : start + batch]]  # (k, 3, 3)
            normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 1])
            scale = np.sqrt(np.dot(normals * normals, [1.0, 1.0, 1.0]))  # as trimesh.util.unitize
            valid = scale > 100 * np.finfo(np.float64).resolution
            scale[valid] **= -1
            normals *= scale[:, None]
            normals[~valid] = 0.0  # trimesh pads with zeros
            out = records[: len(corners)]
            out["normal"] = normals
            out["corners"] = corners
            handle.write(out.tobytes())


def _trimesh_writer(file_type: str) -> Callable[[trimesh.Trimesh, pathlib.Path], None]:
    """A writer that lets trimesh encode ``file_type``."""

    def write(mesh: trimesh.Trimesh, tmp: pathlib.Path) -> None:
        data = mesh.export(file_type=file_type)
        with open(tmp, "wb") as handle:
            handle.write(data.encode() if isinstance(data, str) else data)

    write.__name__ = f"_write_{file_type}"
    return write


class Writer(NamedTuple):
    """One output format of :func:`export`."""

    #: ``"shape"``: written from an OCC shape; ``"mesh"``: from a triangle mesh
    #: (an OCC shape is meshed first with :func:`shape_to_mesh`).
    takes: str
    #: ``write(obj, tmp, **options)`` writes the whole file ``tmp``.
    write: Callable[..., None]
    #: What the format is, for documentation and the command line's help.
    description: str
    #: Keyword options of :func:`export` that this writer uses.
    options: tuple[str, ...] = ()


#: The output formats by lower-case extension: what :func:`export` accepts and
#: how it writes it, and what the ``trispline`` command offers.
WRITERS: dict[str, Writer] = {
    ".step": Writer("shape", _write_step, "STEP AP214 (STEPControl)", ("pcurves",)),
    ".stp": Writer("shape", _write_step, "STEP AP214 (STEPControl)", ("pcurves",)),
    ".brep": Writer("shape", _write_brep, "OCC native B-rep (BRepTools)"),
    ".stl": Writer("mesh", _write_stl, "binary STL (written here, in batches)"),
    ".ply": Writer("mesh", _trimesh_writer("ply"), "binary PLY (trimesh)"),
    ".glb": Writer("mesh", _trimesh_writer("glb"), "binary glTF (trimesh)"),
    ".3mf": Writer("mesh", _write_3mf, "3MF core, one object in millimetres (written here)"),
    ".obj": Writer("mesh", _write_obj, "Wavefront OBJ text with vertex normals, exact digits (written here)"),
}
#: Every extension :func:`export` understands.
FORMATS = tuple(WRITERS)
#: Extensions written from an OCC shape only.
SHAPE_FORMATS = tuple(ext for ext, w in WRITERS.items() if w.takes == "shape")
#: Extensions written from a triangle mesh (an OCC shape is meshed first).
MESH_FORMATS = tuple(ext for ext, w in WRITERS.items() if w.takes == "mesh")


def export(obj: Any, path: PathLike, *, pcurves: bool = True, deflection: float | None = None) -> pathlib.Path:
    """Write a shape or mesh to ``path``; the extension picks the format.

    Parameters
    ----------
    obj : TopoDS_Shape, CadQuery Workplane or Shape, build123d shape, part or builder, or trimesh.Trimesh
        What to write: any form :func:`trispline_cad.shapes.occ_shape` takes (a
        Workplane or list holding several shapes is written as one compound), or a
        mesh.  STEP and BREP need a shape; the mesh formats take a mesh as is (pass
        :func:`trispline_cad.mesh.to_mesh`'s exact samples) or mesh a shape with
        :func:`shape_to_mesh`.
    path : str or os.PathLike
        Destination; its extension (case-insensitive) is one of :data:`FORMATS`.
    pcurves : bool, optional
        STEP only: if False, sets ``write.surfacecurve.mode`` to 0 so that the
        edges' 2-D curves on the faces (pcurves) are left out; the file is
        smaller and readers rebuild them.  The previous value is restored.
    deflection : float, optional
        Linear deflection used when a shape is meshed for a mesh format
        (:func:`shape_to_mesh`; default 1e-3 of its bounding-box diagonal);
        ignored otherwise.

    Returns
    -------
    pathlib.Path
        ``path``, now complete.

    Raises
    ------
    ValueError
        Unknown extension (the message lists :data:`FORMATS`), ``path`` a
        directory or in a missing directory, bad ``deflection``, a null or
        empty shape, a mesh without faces.
    TypeError
        ``obj`` is neither a shape nor a mesh, or a mesh was given for STEP/BREP.
    OSError
        The directory is not writable or the writer failed.  In every failure
        no file is left at ``path`` (an existing file there is left untouched).

    Examples
    --------
    >>> import cadquery as cq, tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "box.step"
    >>> export(cq.Workplane().box(1, 2, 3), out).name
    'box.step'
    """
    import trimesh

    path, suffix = check_destination(path, FORMATS)
    if not isinstance(pcurves, bool):
        raise TypeError(f"`pcurves` must be True or False, got {pcurves!r}")
    if deflection is not None:
        deflection = check_positive(deflection, "deflection")

    writer = WRITERS[suffix]
    data: Any = shape_or_mesh(obj, "obj", "to export")
    if isinstance(data, trimesh.Trimesh) and writer.takes == "shape":
        raise TypeError(
            f"a trimesh.Trimesh cannot be written as {suffix}; pass an OCC "
            "shape (make_shell / make_solid) or choose one of " + ", ".join(MESH_FORMATS)
        )
    options = {name: value for name, value in (("pcurves", pcurves),) if name in writer.options}
    with atomic_output(path) as tmp:
        if writer.takes == "mesh" and not isinstance(data, trimesh.Trimesh):
            data = shape_to_mesh(data, deflection)
        if isinstance(data, trimesh.Trimesh):
            _check_finite_mesh(data, suffix)
        writer.write(data, tmp, **options)
    return path


def _check_finite_mesh(mesh: trimesh.Trimesh, suffix: str) -> None:
    """ValueError unless every vertex is finite in 32-bit floats (STL, PLY and GLB store those)."""
    vertices = np.asarray(mesh.vertices)
    worst = float(np.abs(vertices).max()) if vertices.size else 0.0
    if not np.isfinite(vertices).all() or not worst < float(np.finfo(np.float32).max):
        raise ValueError(
            f"the mesh's coordinates reach {worst:.3g}, beyond what a {suffix} mesh holds "
            "(32-bit floats, up to 3.4e+38); "
            "nothing written: rescale the grid or choose a nearer base"
        )


# --------------------------------------------------------------------------- readers


def _existing_file(path: PathLike) -> pathlib.Path:
    path = pathlib.Path(os.fspath(path))
    if not path.exists():
        raise ValueError(f"{str(path)!r}: no such file")
    if not path.is_file():
        raise ValueError(f"{str(path)!r} is not a file")
    return path


def read_step(path: PathLike) -> TopoDS_Shape:
    """Read a STEP file into one OCC shape (a compound if it holds several roots).

    Raises
    ------
    ValueError
        Missing file, not STEP, or nothing transferable in it.
    """
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_Reader

    path = _existing_file(path)
    reader = STEPControl_Reader()
    if reader.ReadFile(str(path)) != IFSelect_RetDone:
        raise ValueError(f"{str(path)!r} could not be read as STEP")
    if reader.TransferRoots() == 0:
        raise ValueError(f"{str(path)!r} holds no shape that could be transferred")
    shape = reader.OneShape()
    if shape.IsNull():
        raise ValueError(f"{str(path)!r} holds no shape")
    return shape


def read_brep(path: PathLike) -> TopoDS_Shape:
    """Read an OCC ``.brep`` file.

    Raises
    ------
    ValueError
        Missing file or not a readable BREP.
    """
    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.TopoDS import TopoDS_Shape

    path = _existing_file(path)
    shape = TopoDS_Shape()
    if not BRepTools.Read_s(shape, str(path), BRep_Builder()) or shape.IsNull():
        raise ValueError(f"{str(path)!r} could not be read as BREP")
    return shape


def is_valid(shape: Any) -> bool:
    """``BRepCheck_Analyzer(shape).IsValid()`` of any form :func:`trispline_cad.shapes.occ_shape` takes."""
    from OCP.BRepCheck import BRepCheck_Analyzer

    return bool(BRepCheck_Analyzer(occ_shape(shape, "shape", "to check")).IsValid())
