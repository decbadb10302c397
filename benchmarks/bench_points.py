"""Surfaces through 3-D point grids: trispline next to CadQuery's and OCC's B-spline surfaces.

Run: ``python benchmarks/bench_points.py [--plot docs/img/points.png] [--closed 153]``

Three analytic surfaces, sampled on nonuniform grids of points:

* ``torus patch``  — a quarter of a torus (R = 3, r = 1), 24 × 18 points, jittered parameters;
* ``closed tube``  — a flared, wavy tube closed around (a seam), 16 × 32 points;
* ``wing``         — a tapered, twisted NACA 0012 section, 20 × 24 points.

For each, three surfaces through the same points:

* ``trispline``   — ``TriSpline(u, v, P, method="global", periodic=...)`` over
  :func:`~trispline_core.grid_parameters` and :func:`~trispline_cad.brep.points.make_point_shell`
  (one exact cubic triangle per face; the tube's seam closed);
* ``approx``      — CadQuery ``Face.makeSplineApprox(points)`` (its defaults: tol 1e-2, degree 1–3);
* ``interpolate`` — OCC ``GeomAPI_PointsToBSplineSurface.Interpolate`` (C² bicubic, not closed).

and prints: node error (largest distance from a point to the surface), G1 angle (the
largest angle between the normals of two faces along a shared edge, and across the
tube's seam, where the peers' surface meets itself), deviation from the true surface
(on a 10× finer parameter lattice: exact for torus and tube, the distance to 10⁶ samples
of the true wing), faces, build time and STEP size.  Ratios are to trispline.

``--closed N`` adds the speed of closed grids at size (issue 23 item 4): a torus of N × N
points closed both ways and the tube of N × N points closed around (on chord-length
parameters, uneven around this wavy tube, and on uniform ones), fitted with
``interpolate(u, v, P, method="global", periodic=...)`` next to scipy's per-coordinate
bicubic (``RectBivariateSpline`` on the same parameters, three coordinates, not closed),
then the exact solid (torus) or shell (tube) built with one face per triangle and with one
per cell (``faces="cell"``) and its STEP file written, each timed after a warm-up fit
(numba compiled).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np
from scipy.spatial import cKDTree

from trispline_core import TriSpline, grid_parameters

R, r = 3.0, 1.0


# ----------------------------------------------------------------------------- the surfaces
def _jitter(t, rng, amount=0.3):
    t = t.copy()
    t[1:-1] += amount * rng.uniform(-1, 1, t.size - 2) * (t[1] - t[0])
    return t


def torus(a, c):
    return np.stack([(R + r * np.cos(c)) * np.cos(a), (R + r * np.cos(c)) * np.sin(a), r * np.sin(c)], -1)


def tube(a, c):
    rad = 1 + 0.3 * a + 0.1 * np.sin(3 * c) * a
    return np.stack([rad * np.cos(c), rad * np.sin(c), 4 * a], -1)


def _naca(t):
    """NACA 0012 half thickness at chord position t in [0, 1] (closed trailing edge)."""
    return 0.6 * (0.2969 * np.sqrt(t) - 0.1260 * t - 0.3516 * t**2 + 0.2843 * t**3 - 0.1036 * t**4)


def wing(a, c):
    """a: span 0..1; c: around the section 0..1 (upper surface TE→LE, then lower LE→TE)."""
    t = np.abs(1 - 2 * c)  # chord position, cosine-like spacing from the grid
    t = 0.5 * (1 - np.cos(np.pi * t))
    yz = np.where(c < 0.5, 1, -1) * _naca(t)
    chord = 1.0 - 0.4 * a
    twist = np.radians(6) * a
    xs, zs = chord * (t - 0.25), chord * yz
    return np.stack([xs * np.cos(twist) + zs * np.sin(twist), 5 * a, -xs * np.sin(twist) + zs * np.cos(twist)], -1)


def cases(seed: int = 0):
    rng = np.random.default_rng(seed)
    a, c = _jitter(np.linspace(0, np.pi / 2, 24), rng), _jitter(np.linspace(0, np.pi / 2, 18), rng)
    A, C = np.meshgrid(a, c, indexing="ij")
    yield "torus patch", torus(A, C), (False, False), torus, (0, np.pi / 2, 0, np.pi / 2), "exact"
    a, c = _jitter(np.linspace(0, 1, 16), rng), np.r_[_jitter(np.linspace(0, 2 * np.pi, 32), rng)[:-1], 2 * np.pi]
    A, C = np.meshgrid(a, c, indexing="ij")
    P = tube(A, C)
    P[:, -1] = P[:, 0]
    yield "closed tube", P, (False, True), tube, (0, 1, 0, 2 * np.pi), "exact"
    a, c = np.linspace(0, 1, 20), np.linspace(0, 1, 24)
    A, C = np.meshgrid(a, c, indexing="ij")
    yield "wing", wing(A, C), (False, False), wing, (0, 1, 0, 1), "samples"


def true_distance(name, truth, bounds, Q):
    """Distance of points Q (..., 3) to the true surface."""
    if name == "torus patch":
        return np.abs(np.hypot(np.hypot(Q[..., 0], Q[..., 1]) - R, Q[..., 2]) - r)
    a, c = np.meshgrid(np.linspace(bounds[0], bounds[1], 700), np.linspace(bounds[2], bounds[3], 1500), indexing="ij")
    tree = cKDTree(truth(a, c).reshape(-1, 3))
    return tree.query(Q.reshape(-1, 3))[0].reshape(Q.shape[:-1])


# ----------------------------------------------------------------------------- the measurements
def step_size(shape) -> int:
    """Bytes of the STEP file that ``trispline_cad.files.export`` writes (pcurves included)."""
    from trispline_cad.files import export

    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "shape.step")
        export(shape, path)
        return os.path.getsize(path)


def worst_edge_angle(shape) -> float:
    """Largest angle between the normals of the two faces at 5 points of each shared edge."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d, BRepAdaptor_Surface
    from OCP.BRepLProp import BRepLProp_SLProps
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD
    from OCP.TopExp import TopExp
    from OCP.TopoDS import TopoDS
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape

    emap = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, emap)
    worst = 0.0
    for k in range(1, emap.Extent() + 1):
        faces = list(emap.FindFromIndex(k))
        if len(faces) != 2:
            continue
        edge = TopoDS.Edge_s(emap.FindKey(k))
        normals = []
        for f in faces:
            face = TopoDS.Face_s(f)
            pc, ad = BRepAdaptor_Curve2d(edge, face), BRepAdaptor_Surface(face)
            sign = 1.0 if face.Orientation() == TopAbs_FORWARD else -1.0
            ns = []
            for t in np.linspace(pc.FirstParameter(), pc.LastParameter(), 5):
                p = pc.Value(float(t))
                nv = BRepLProp_SLProps(ad, p.X(), p.Y(), 1, 1e-9).Normal()
                ns.append(sign * np.array([nv.X(), nv.Y(), nv.Z()]))
            normals.append(np.array(ns))
        worst = max(worst, float(np.arccos(np.clip(np.sum(normals[0] * normals[1], axis=1), -1, 1)).max()))
    return worst


def surface_samples(surface, lattice: int = 10):
    """Points and unit normals of a Geom surface on a lattice of its parameter box."""
    from OCP.GeomLProp import GeomLProp_SLProps

    u0, u1, v0, v1 = surface.Bounds()
    us, vs = np.linspace(u0, u1, lattice), np.linspace(v0, v1, lattice)
    pts, nrm = np.empty((lattice, lattice, 3)), np.empty((lattice, lattice, 3))
    for i, u in enumerate(us):
        for j, v in enumerate(vs):
            pr = GeomLProp_SLProps(surface, float(u), float(v), 1, 1e-9)
            p = pr.Value()
            pts[i, j] = p.X(), p.Y(), p.Z()
            if pr.IsNormalDefined():
                n = pr.Normal()
                nrm[i, j] = n.X(), n.Y(), n.Z()
            else:
                nrm[i, j] = np.nan
    return pts, nrm


def node_error(surface, P) -> float:
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.gp import gp_Pnt

    worst = 0.0
    for p in P.reshape(-1, 3):
        proj = GeomAPI_ProjectPointOnSurf(gp_Pnt(*map(float, p)), surface)
        worst = max(worst, proj.LowerDistance() if proj.NbPoints() else np.inf)
    return worst


def seam_angle(surface, closed_v: bool) -> float:
    """Angle between the normals of a single-face surface at its two v ends (where it meets itself)."""
    if not closed_v:
        return float("nan")
    from OCP.GeomLProp import GeomLProp_SLProps

    u0, u1, v0, v1 = surface.Bounds()
    worst = 0.0
    for u in np.linspace(u0, u1, 9):
        n0 = GeomLProp_SLProps(surface, float(u), v0, 1, 1e-9).Normal()
        n1 = GeomLProp_SLProps(surface, float(u), v1, 1, 1e-9).Normal()
        c = n0.X() * n1.X() + n0.Y() * n1.Y() + n0.Z() * n1.Z()
        worst = max(worst, float(np.arccos(np.clip(c, -1, 1))))
    return worst


def run_trispline(name, P, periodic, truth, bounds):
    from trispline_cad.brep.points import make_point_shell

    start = time.perf_counter()
    u, v = grid_parameters(P)
    s = TriSpline(u, v, P, method="global", periodic=periodic)
    shell = make_point_shell(s)
    seconds = time.perf_counter() - start
    uq, vq = np.meshgrid(np.linspace(0, 1, 10 * len(u)), np.linspace(0, 1, 10 * len(v)), indexing="ij")
    dev = float(true_distance(name, truth, bounds, s(uq, vq)).max())
    nodes = float(np.linalg.norm(s(u[:, None], v[None, :]) - P, axis=-1).max())
    m, n = s.cells
    return dict(
        nodes=nodes,
        g1=worst_edge_angle(shell),
        dev=dev,
        faces=2 * m * n,
        seconds=seconds,
        step=step_size(shell),
        shape=shell,
        spline=s,
    )


def _peer(name, P, periodic, truth, bounds, build):
    from OCP.BRep import BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace

    start = time.perf_counter()
    surface = build(P)
    face = BRepBuilderAPI_MakeFace(surface, 1e-6).Face()
    seconds = time.perf_counter() - start
    pts, _ = surface_samples(BRep_Tool.Surface_s(face), 10 * max(P.shape[:2]))
    return dict(
        nodes=node_error(surface, P),
        g1=seam_angle(surface, periodic[1]),
        dev=float(true_distance(name, truth, bounds, pts).max()),
        faces=1,
        seconds=seconds,
        step=step_size(face),
        shape=face,
    )


def _points_array(P):
    from OCP.gp import gp_Pnt
    from OCP.TColgp import TColgp_Array2OfPnt

    arr = TColgp_Array2OfPnt(1, P.shape[0], 1, P.shape[1])
    for i in range(P.shape[0]):
        for j in range(P.shape[1]):
            arr.SetValue(i + 1, j + 1, gp_Pnt(*map(float, P[i, j])))
    return arr


def build_interpolate(P):
    from OCP.GeomAPI import GeomAPI_PointsToBSplineSurface

    api = GeomAPI_PointsToBSplineSurface()
    api.Interpolate(_points_array(P))
    return api.Surface()


def build_approx(P):
    import cadquery as cq
    from OCP.BRep import BRep_Tool

    face = cq.Face.makeSplineApprox([[cq.Vector(*map(float, p)) for p in row] for row in P])
    return BRep_Tool.Surface_s(face.wrapped)


def plot(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    views = {"torus patch": (35, -40), "closed tube": (20, 15), "wing": (12, -58)}
    fig = plt.figure(figsize=(13, 5.2))
    for k, (name, res) in enumerate(results.items()):
        ax = fig.add_subplot(1, 3, k + 1, projection="3d")
        s = res["trispline"]["spline"]
        uq, vq = np.meshgrid(np.linspace(0, 1, 80), np.linspace(0, 1, 80), indexing="ij")
        Q = s(uq, vq)
        ax.plot_surface(Q[..., 0], Q[..., 1], Q[..., 2], color="#c6dbef", linewidth=0, antialiased=True, shade=True)
        u, v = s.x, s.y
        t = np.linspace(0, 1, 40)
        lines = [s(np.full_like(t, a), t) for a in u] + [s(t, np.full_like(t, b)) for b in v]
        for i in range(len(u) - 1):  # the diagonals: every face is a cubic triangle
            for j in range(len(v) - 1):
                lines.append(s(u[i] + (u[i + 1] - u[i]) * t[::4], v[j] + (v[j + 1] - v[j]) * t[::4]))
        for e in lines:
            ax.plot(e[:, 0], e[:, 1], e[:, 2], color="#08306b", lw=0.35)
        if any(s.periodic):  # the shared seam
            e = s(t, np.zeros_like(t)) if s.periodic[1] else s(np.zeros_like(t), t)
            ax.plot(e[:, 0], e[:, 1], e[:, 2], color="#cb181d", lw=2.0, zorder=10)
        ts, ap, ip = (res[key]["dev"] for key in ("trispline", "approx", "interpolate"))
        seam = "  (red: the closed seam, G1)" if any(s.periodic) else ""
        ax.set_title(
            f"{name}: {len(u)}×{len(v)} points, {res['trispline']['faces']} exact faces{seam}\n"
            f"max deviation from the true surface {ts:.1e}\n"
            f"(makeSplineApprox {ap:.1e}, OCC Interpolate {ip:.1e})",
            fontsize=8.5,
        )
        ax.set_box_aspect(np.ptp(Q.reshape(-1, 3), axis=0))
        ax.view_init(*views.get(name, (30, -60)))
        ax.set_axis_off()
    fig.subplots_adjust(left=0, right=1, top=0.86, bottom=0, wspace=0)
    fig.savefig(path, dpi=100)
    print(f"wrote {path}")


def closed_speed(n: int) -> None:
    """Fit, build and write closed grids of ``n × n`` points; print seconds and ratios."""
    from scipy.interpolate import RectBivariateSpline
    from trispline_cad.brep.points import make_point_shell, make_point_solid
    from trispline_cad.files import export

    from trispline_core import interpolate

    def grid(kind, size):
        a = np.linspace(0, 2 * np.pi, size)
        A, C = np.meshgrid(a, a, indexing="ij")
        if kind == "torus":
            P, periodic, parameters = torus(A, C), (True, True), "uniform"
            P[-1], P[:, -1] = P[0], P[:, 0]
        else:  # the wavy tube: chord-length parameters are uneven around it, uniform ones are not
            P, periodic = tube(A / (2 * np.pi), C), (False, True)
            parameters = "chord" if kind == "tube" else "uniform"
            P[:, -1] = P[:, 0]
        return P, periodic, parameters

    kinds = ("torus", "tube", "tube (uniform)")
    for kind in kinds:  # warm-up: compile the kernels
        P, periodic, parameters = grid(kind, 9)
        interpolate(*grid_parameters(P, parameters), P, method="global", periodic=periodic)
    print(f"\nclosed grids of {n} × {n} points (seconds; ratio = trispline / scipy)")
    print(
        f"{'surface':15s} {'closed':>6s} {'fit':>8s} {'scipy':>8s} {'ratio':>7s} {'solver':>7s} "
        f"{'faces':>8s} {'build':>7s} {'write':>7s} {'STEP MB':>8s}"
    )
    for kind in kinds:
        P, periodic, parameters = grid(kind, n)
        u, v = grid_parameters(P, parameters)
        start = time.perf_counter()
        s, report = interpolate(u, v, P, method="global", periodic=periodic)
        fit = time.perf_counter() - start
        start = time.perf_counter()
        for c in range(3):
            RectBivariateSpline(u, v, P[..., c], kx=3, ky=3, s=0)
        peer = time.perf_counter() - start
        closed = "uv" if all(periodic) else "v"
        for faces in ("triangle", "cell"):
            start = time.perf_counter()
            shape = make_point_solid(s, faces=faces) if all(periodic) else make_point_shell(s, faces=faces)
            build = time.perf_counter() - start
            with tempfile.TemporaryDirectory() as folder:
                path = os.path.join(folder, f"{kind}.step")
                start = time.perf_counter()
                export(shape, path)
                write = time.perf_counter() - start
                size = os.path.getsize(path)
            print(
                f"{kind:15s} {closed:>6s} {fit:8.2f} {peer:8.3f} {fit / peer:7.0f} {report.solver:>7s} "
                f"{faces:>8s} {build:7.2f} {write:7.2f} {size / 1e6:8.1f}"
            )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plot", help="write a picture of the three trispline surfaces to this PNG")
    parser.add_argument("--closed", type=int, metavar="N", help="also time closed grids of N × N points (e.g. 153)")
    args = parser.parse_args(argv)
    from OCP.Message import Message, Message_Gravity

    for printer in Message.DefaultMessenger_s().Printers():  # the STEP writer's chatter
        printer.SetTraceLevel(Message_Gravity.Message_Fail)
    results = {}
    header = (
        f"{'surface':12s} {'method':12s} {'node err':>9s} {'G1 angle':>9s} {'deviation':>10s} "
        f"{'dev/ts':>7s} {'faces':>6s} {'seconds':>8s} {'STEP KB':>8s}"
    )
    print(header)
    for name, P, periodic, truth, bounds, _ in cases():
        res = {"points": P}
        res["trispline"] = run_trispline(name, P, periodic, truth, bounds)
        res["approx"] = _peer(name, P, periodic, truth, bounds, build_approx)
        res["interpolate"] = _peer(name, P, periodic, truth, bounds, build_interpolate)
        base = res["trispline"]["dev"]
        for method in ("trispline", "approx", "interpolate"):
            q = res[method]
            print(
                f"{name:12s} {method:12s} {q['nodes']:9.1e} {q['g1']:9.1e} {q['dev']:10.2e} "
                f"{q['dev'] / base:7.2f} {q['faces']:6d} {q['seconds']:8.3f} {q['step'] / 1e3:8.0f}"
            )
        results[name] = res
    print(
        "G1 angle: radians between neighbouring faces' normals along shared edges (trispline), or "
        "across the seam where a single-face surface meets itself (closed tube; nan: no seam)"
    )
    if args.plot:
        plot(results, args.plot)
    if args.closed:
        closed_speed(args.closed)


if __name__ == "__main__":
    main()
