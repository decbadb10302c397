"""Measured-data benchmark (issue 12): trispline against scipy and csaps, side by side, in one run.

Usage: python benchmarks/bench_measured.py [--quick] [--plot docs/img/measured.png]

1. hold-out on a real DEM (matplotlib's sample ``jacksboro_fault_dem``, 344×403 nodes,
   3 arc-seconds): fit on every second node, RMS (m) at all the other nodes, fit time,
   and the surface's excursion beyond the data range on a grid 4× finer than the fit's;
2. Franke + 1 % noise on 257² nodes: max and RMS error against the true Franke on 1001²;
3. voids: three NaN discs (radius 8 nodes) in the DEM; RMS inside the voids;
4. scale: smoothing='auto' against csaps' NdGridCubicSmoothingSpline (fit + evaluation
   at the nodes) on 257², 501² and 1001² nodes (``--quick``: not 1001²), each in its own
   subprocess, with its peak RSS;
5. units: the DEM in metres and in kilometres (x, y and z), max difference of the
   surfaces relative to the data range.

csaps is a benchmark-only extra (``pip install -e .[bench]``).  A method that refuses
(size limits, NaN) is printed as refused with the first words of its message; the run
goes on.  The plot (``--plot``, default docs/img/measured.png) shows the hold-out RMS
per method and the time against N.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import scipy
from scipy.interpolate import CloughTocher2DInterpolator, RectBivariateSpline

import trispline_core
from trispline_core import fit, smooth

try:
    import csaps
except ImportError:  # benchmark-only extra
    csaps = None

REPO = Path(__file__).resolve().parent.parent
#: metres per degree of latitude (the DEM's spacing is 3 arc-seconds)
M_PER_DEG = 111_320.0


# --------------------------------------------------------------------------- data


def franke(x, y):
    return (
        0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
        + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
        + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
        - 0.2 * np.exp(-((9 * x - 4) ** 2) - (9 * y - 7) ** 2)
    )


def noisy_franke(nodes: int, seed: int = 0):
    x = y = np.linspace(0, 1, nodes)
    F = franke(*np.meshgrid(x, y, indexing="ij"))
    sigma = 0.01 * np.ptp(F)
    return x, y, F + sigma * np.random.default_rng(seed).standard_normal(F.shape), sigma


def dem():
    """x (rows, m), y (columns, m), elevation (m) of matplotlib's jacksboro_fault_dem."""
    from matplotlib import cbook

    d = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = d["elevation"].astype(float)
    lat = np.radians(0.5 * (float(d["ymin"]) + float(d["ymax"])))
    hx = float(d["dy"]) * M_PER_DEG  # rows run along latitude
    hy = float(d["dx"]) * M_PER_DEG * np.cos(lat)  # columns along longitude
    return np.arange(z.shape[0]) * hx, np.arange(z.shape[1]) * hy, z


# --------------------------------------------------------------------------- methods


def short(exc: BaseException, width: int = 90) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: " + (text if len(text) <= width else text[: width - 1] + "…")


def _trispline(**kw):
    def fitted(x, y, z, sigma):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            s, report = fit(x, y, z, **kw)
        notes = []
        if report.smoothing_by != "none":
            notes.append(f"λ={report.smoothing:.3g}")
        notes.append(report.solver)
        notes += [f"warns {type(w.message).__name__}" for w in caught]
        return s.grid, ", ".join(notes)

    return fitted


def _rbs(smooth: bool):
    def fit(x, y, z, sigma):
        r = RectBivariateSpline(x, y, z, s=z.size * sigma**2 if smooth else 0)
        return r, ""

    return fit


def _ct(x, y, z, sigma):
    X, Y = np.meshgrid(x, y, indexing="ij")
    ok = np.isfinite(z)
    ct = CloughTocher2DInterpolator(np.c_[X[ok], Y[ok]], z[ok])
    return (lambda a, b: ct(a[:, None], b[None, :])), ""


def _csaps(x, y, z, sigma):
    if csaps is None:
        raise ImportError("csaps is not installed (pip install -e .[bench])")
    sp = csaps.NdGridCubicSmoothingSpline([x, y], z)
    return (lambda a, b: sp([a, b])), _smooth_note(sp)


def _smooth_note(sp) -> str:
    """csaps' automatic smoothing parameters p (0: least squares line, 1: interpolation), per axis."""
    ps = np.atleast_1d(sp.smooth)
    return "p=" + "/".join(f"1−{1 - p:.2g}" if p > 0.999 else f"{p:.3g}" for p in ps)


METHODS = {
    "trispline recursion": _trispline(method="recursion"),
    "trispline global": _trispline(method="global"),
    "trispline auto": _trispline(method="global", smoothing="auto"),
    "scipy RBS s=0": _rbs(False),
    "scipy RBS s=Nσ²": _rbs(True),
    "scipy CloughTocher": _ct,
    "csaps NdGrid auto": _csaps,
}


def run(names, x, y, z, sigma=0.0):
    """{name: (evaluator or None, seconds, note or refusal)} for the methods ``names``."""
    out = {}
    for name in names:
        t0 = time.perf_counter()
        try:
            ev, note = METHODS[name](x, y, z, sigma)
            out[name] = (ev, time.perf_counter() - t0, note)
        except (ValueError, ImportError, MemoryError) as exc:
            out[name] = (None, time.perf_counter() - t0, "refused: " + short(exc))
        print(f"    {'ran' if out[name][0] is not None else 'refused'} {name:20s} {out[name][1]:8.2f} s", flush=True)
    return out


def refined(t: np.ndarray, k: int) -> np.ndarray:
    """``t`` with k − 1 equally spaced points inserted in each interval."""
    s = np.linspace(0, 1, k + 1)[:-1]
    return np.r_[(t[:-1, None] + np.diff(t)[:, None] * s[None, :]).ravel(), t[-1]]


def rms(a) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


# --------------------------------------------------------------------------- sections


def holdout(results: dict) -> None:
    x, y, z = dem()
    print(
        f"\n1. hold-out on the real DEM (jacksboro_fault_dem, {z.shape[0]}×{z.shape[1]} nodes, spacing "
        f"{x[1]:.1f} m × {y[1]:.1f} m, elevation {z.min():.0f}–{z.max():.0f} m)"
    )
    m, n = 2 * ((z.shape[0] - 1) // 2) + 1, 2 * ((z.shape[1] - 1) // 2) + 1
    x, y, z = x[:m], y[:n], z[:m, :n]  # odd sizes: the subsample spans the grid
    xs, ys, zs = x[::2], y[::2], z[::2, ::2]
    held = np.ones(z.shape, bool)
    held[::2, ::2] = False
    print(
        f"   cropped to {m}×{n}; fit on z[::2, ::2] ({zs.shape[0]}×{zs.shape[1]} = {zs.size} nodes), "
        f"RMS at the other {held.sum()} nodes; excursion beyond the fitted data's range on a 4× finer grid"
    )
    names = [
        "trispline recursion",
        "trispline global",
        "trispline auto",
        "scipy RBS s=0",
        "scipy CloughTocher",
        "csaps NdGrid auto",
    ]
    fits = run(names, xs, ys, zs)
    xf, yf = refined(xs, 4), refined(ys, 4)
    lo, hi = zs.min(), zs.max()
    rows = {}
    for name, (ev, sec, note) in fits.items():
        if ev is None:
            rows[name] = None
            continue
        err = rms((ev(x, y) - z)[held])
        fine = ev(xf, yf)
        below = max(0.0, lo - np.nanmin(fine)) / (hi - lo) * 100
        above = max(0.0, np.nanmax(fine) - hi) / (hi - lo) * 100
        rows[name] = (err, sec, below, above)
    ref = rows.get("scipy RBS s=0")
    print(f"   {'method':20s} {'RMS m':>9s} {'/bicubic':>8s} {'fit s':>8s} {'below %':>8s} {'above %':>8s}  notes")
    for name, (ev, sec, note) in fits.items():
        r = rows[name]
        if r is None:
            print(f"   {name:20s} {'—':>9s} {'':8s} {sec:8.2f} {'':8s} {'':8s}  {note}")
            continue
        ratio = f"{r[0] / ref[0]:8.2f}" if ref else f"{'':8s}"
        print(f"   {name:20s} {r[0]:9.3f} {ratio} {r[1]:8.2f} {r[2]:8.2f} {r[3]:8.2f}  {note}")
    results["holdout"] = {k: v[0] for k, v in rows.items() if v is not None}


def noisy(results: dict) -> None:
    x, y, z, sigma = noisy_franke(257)
    xe = np.linspace(0, 1, 1001)
    fe = franke(xe[:, None], xe[None, :])
    print(f"\n2. Franke + 1 % noise (σ = {sigma:.4g}, seed 0) on 257² nodes; error against the true Franke on 1001²")
    fits = run(list(METHODS), x, y, z, sigma)
    rows = {}
    for name, (ev, sec, note) in fits.items():
        if ev is not None:
            e = ev(xe, xe) - fe
            rows[name] = (float(np.nanmax(np.abs(e))), rms(e[np.isfinite(e)]), sec)
    ref = rows.get("scipy RBS s=Nσ²")
    print(
        f"   {'method':20s} {'max err':>10s} {'/RBS σ':>7s} {'RMS err':>10s} {'/RBS σ':>7s} {'fit s':>8s}  notes "
        "(ratios to scipy RBS s=Nσ², given the true σ)"
    )
    for name, (ev, sec, note) in fits.items():
        if name not in rows:
            print(f"   {name:20s} {'—':>10s} {'':7s} {'—':>10s} {'':7s} {sec:8.2f}  {note}")
            continue
        mx, r, _ = rows[name]
        q = (f"{mx / ref[0]:7.2f}", f"{r / ref[1]:7.2f}") if ref else ("", "")
        print(f"   {name:20s} {mx:10.3e} {q[0]:>7s} {r:10.3e} {q[1]:>7s} {sec:8.2f}  {note}")
    results["noisy"] = rows


def voids(results: dict) -> None:
    x, y, z = dem()
    rng = np.random.default_rng(12)
    I, J = np.meshgrid(np.arange(z.shape[0]), np.arange(z.shape[1]), indexing="ij")
    mask = np.zeros(z.shape, bool)
    for _ in range(3):
        ci, cj = rng.integers(20, z.shape[0] - 20), rng.integers(20, z.shape[1] - 20)
        mask |= (I - ci) ** 2 + (J - cj) ** 2 <= 8**2
    zn = z.copy()
    zn[mask] = np.nan
    print(
        f"\n3. voids: 3 NaN discs of radius 8 nodes (seed 12) in the full DEM, {mask.sum()} of {z.size} nodes; "
        "RMS inside the voids against the removed elevations"
    )
    fits = run(["trispline global", "trispline auto", "scipy CloughTocher"], x, y, zn)
    rows = {}
    for name, (ev, sec, note) in fits.items():
        if ev is not None:
            rows[name] = rms((ev(x, y) - z)[mask])
    ref = rows.get("scipy CloughTocher")
    print(f"   {'method':20s} {'RMS m':>9s} {'/CT':>6s} {'fit s':>8s}  notes")
    for name, (ev, sec, note) in fits.items():
        if name not in rows:
            if "must be finite" in note:  # the validation of z, before NaN voids existed
                note = "not supported yet — " + note
            print(f"   {name:20s} {'—':>9s} {'':6s} {sec:8.2f}  {note}")
            continue
        q = f"{rows[name] / ref:6.2f}" if ref else ""
        print(f"   {name:20s} {rows[name]:9.3f} {q:>6s} {sec:8.2f}  {note}")
    results["voids"] = rows


def _worker(method: str, nodes: int) -> None:
    """One timing in a fresh process: prints a JSON line with seconds, peak RSS and the note."""
    x, y, z, _ = noisy_franke(nodes, seed=1)
    if method == "trispline":
        w = np.linspace(0, 1, 33)  # compile the numba kernels outside the timing
        try:
            smooth(w, w, franke(w[:, None], w[None, :]))[0].grid(w, w)
        except ValueError:
            pass
    base = _reset_peak()
    t0 = time.perf_counter()
    try:
        if method == "trispline":
            s, report = smooth(x, y, z)
            s.grid(x, y)
            note = f"λ={report.smoothing:.3g}"
        else:
            sp = csaps.NdGridCubicSmoothingSpline([x, y], z)
            sp([x, y])
            note = _smooth_note(sp)
        sec = time.perf_counter() - t0
    except (ValueError, MemoryError) as exc:
        sec, note = None, "refused: " + short(exc, 70)
    peak = _peak_kb()
    print(json.dumps(dict(seconds=sec, peak_mb=peak / 1024, growth_mb=(peak - base) / 1024, note=note)))


def _status_kb(key: str) -> int | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(key + ":"):
                return int(line.split()[1])
    except OSError:
        pass
    return None


def _reset_peak() -> int:
    """Reset the peak-RSS mark (Linux: clear_refs 5 resets VmHWM); the RSS now, in KiB."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        pass
    now = _status_kb("VmRSS")
    return now if now is not None else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def _peak_kb() -> int:
    """Peak RSS since :func:`_reset_peak` (VmHWM), else ``ru_maxrss`` (peak of the whole process), in KiB."""
    hwm = _status_kb("VmHWM")
    return hwm if hwm is not None else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def scale(results: dict, quick: bool) -> None:
    sizes = (257, 501) if quick else (257, 501, 1001)
    print(
        f"\n4. scale: smoothing='auto' vs csaps NdGridCubicSmoothingSpline, Franke + 1 % noise, fit + "
        f"evaluation at the nodes, one subprocess each (peak = VmHWM after a reset, i.e. the peak RSS during "
        f"the fit; growth = peak − RSS before the fit){'; --quick: no 1001²' if quick else ''}"
    )
    print(f"   {'nodes':>7s} {'method':10s} {'seconds':>9s} {'peak MB':>8s} {'growth MB':>9s} {'tri/csaps':>9s}  notes")
    out = {}
    for n in sizes:
        row = {}
        for method in ("trispline", "csaps"):
            if method == "csaps" and csaps is None:
                row[method] = dict(seconds=None, peak_mb=0, growth_mb=0, note="csaps not installed")
                continue
            try:
                proc = subprocess.run(
                    [sys.executable, __file__, "--worker", method, str(n)],
                    capture_output=True,
                    text=True,
                    timeout=3600,
                    cwd=REPO,
                )
                row[method] = json.loads(proc.stdout.strip().splitlines()[-1])
            except subprocess.TimeoutExpired:
                row[method] = dict(seconds=None, peak_mb=0, growth_mb=0, note="timed out after 3600 s")
            except (IndexError, json.JSONDecodeError):
                tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
                row[method] = dict(seconds=None, peak_mb=0, growth_mb=0, note=f"failed: {tail[:80]}")
        for method in ("trispline", "csaps"):
            r = row[method]
            sec = f"{r['seconds']:9.2f}" if r["seconds"] is not None else f"{'—':>9s}"
            ratio = ""
            if method == "trispline" and r["seconds"] is not None and row["csaps"]["seconds"]:
                ratio = f"{r['seconds'] / row['csaps']['seconds']:9.1f}"
            print(
                f"   {n:5d}² {method:10s} {sec} {r['peak_mb']:8.0f} {r['growth_mb']:9.0f} {ratio:>9s}  {r['note']}",
                flush=True,
            )
        out[n] = row
    results["scale"] = out


def units(results: dict) -> None:
    x, y, z = dem()
    c = 1e-3  # metres → kilometres, for x, y and z
    print(
        "\n5. units: the DEM in metres and in kilometres (x, y and z); max |S_m − 1000·S_km| / range(z) "
        "on a 2× finer grid (target ≤ 1e-6)"
    )
    print(f"   {'case':28s} {'diff/range':>10s} {'λ (m)':>10s} {'λ (km)':>10s} {'fit s (m, km)':>14s}")
    lam_m = _units_case("auto, full DEM", x, y, z, "auto", c)
    # a fixed λ: the one 'auto' chose in metres, else 1e-8
    lam = lam_m if lam_m else 1e-8
    if _units_case(f"λ={lam:.3g}, full DEM", x, y, z, lam, c) is None:
        _units_case(f"λ={lam:.3g}, z[::2, ::2]", x[::2], y[::2], z[::2, ::2], lam, c)
    results["units"] = lam_m


def _units_case(label, x, y, z, lam, c):
    """Prints one row; the λ chosen in metres, or None when refused."""
    try:
        t0 = time.perf_counter()
        sm, rm = smooth(x, y, z, smoothing=lam)
        t1 = time.perf_counter()
        sk, rk = smooth(x * c, y * c, z * c, smoothing=lam)
        t2 = time.perf_counter()
    except ValueError as exc:
        print(f"   {label:28s} refused: {short(exc, 70)}")
        return None
    xf, yf = refined(x, 2), refined(y, 2)
    diff = np.abs(sm.grid(xf, yf) - sk.grid(xf * c, yf * c) / c).max() / np.ptp(z)
    print(f"   {label:28s} {diff:10.2e} {rm.smoothing:10.3g} {rk.smoothing:10.3g} {t1 - t0:6.1f}, {t2 - t1:6.1f}")
    return rm.smoothing


# --------------------------------------------------------------------------- plot


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.4))
    hold = results.get("holdout", {})
    names = list(hold)
    a.barh(
        range(len(names)), [hold[k] for k in names], color=["C0" if k.startswith("trispline") else "C7" for k in names]
    )
    a.set_yticks(range(len(names)), [k.replace("trispline ", "tri ") for k in names], fontsize=8)
    for k, name in enumerate(names):
        a.text(hold[name], k, f" {hold[name]:.1f}", va="center", fontsize=7)
    a.invert_yaxis()
    a.set_xscale("log")
    a.set_xlim(1, 300)
    a.set_xlabel("hold-out RMS (m), DEM, fit on every 2nd node")
    missing = [k for k in ("trispline auto",) if k not in hold]
    if missing:
        a.set_title("not run: " + ", ".join(missing), fontsize=8)
    sc = results.get("scale", {})
    for method, style in (("trispline", "o-C0"), ("csaps", "s-C7")):
        pts = [(n * n, r[method]["seconds"]) for n, r in sc.items() if r[method]["seconds"] is not None]
        if pts:
            b.loglog(
                *zip(*pts, strict=True),
                style[:-2],
                color=style[-2:],
                label=f"{'trispline auto' if method == 'trispline' else 'csaps NdGrid'}",
            )
        else:
            b.plot([], [], style[:-2], color=style[-2:], label=f"{method}: refused at every size")
    b.set_xlabel("nodes")
    b.set_ylabel("fit + evaluation (s)")
    b.set_xscale("log")
    b.set_yscale("log")
    b.legend(fontsize=8)
    b.set_title("Franke + 1 % noise, smoothing", fontsize=9)
    fig.suptitle(f"bench_measured.py, {datetime.date.today().isoformat()}", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    print(f"\nplot written to {path} ({path.stat().st_size // 1024} KB)")


# --------------------------------------------------------------------------- main


def header() -> None:
    try:
        rev = subprocess.run(
            ["git", "describe", "--always", "--dirty"], cwd=REPO, capture_output=True, text=True
        ).stdout.strip()
    except OSError:
        rev = "?"
    print(f"bench_measured.py  {datetime.datetime.now().isoformat(timespec='seconds')}")
    print(
        f"machine: {platform.platform()}, {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} CPUs; Python {platform.python_version()}"
    )
    print(
        f"trispline {trispline_core.__version__} (git {rev}), numpy {np.__version__}, scipy {scipy.__version__}, "
        f"csaps {getattr(csaps, '__version__', 'not installed')}; "
        f"AUTO_MAX_NODES = {getattr(trispline_core, 'AUTO_MAX_NODES', 'none')}"
    )


def main(argv) -> None:
    if argv[:1] == ["--worker"]:
        _worker(argv[1], int(argv[2]))
        return
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="skip the 1001² timing")
    p.add_argument("--plot", type=Path, default=REPO / "docs/img/measured.png")
    args = p.parse_args(argv)
    header()
    results: dict = {}
    t0 = time.perf_counter()
    holdout(results)
    noisy(results)
    voids(results)
    scale(results, args.quick)
    units(results)
    plot(results, args.plot)
    print(f"total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
