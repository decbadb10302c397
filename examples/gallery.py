"""Regenerate the README gallery: the pictures in ``docs/img/``.

Run from the repository root::

    .venv/bin/python examples/gallery.py            # writes docs/img/*.png (beside examples/)
    .venv/bin/python examples/gallery.py OUTDIR     # or into another directory

It draws, with :func:`trispline_cad.preview.render`,

* ``demo_shaded.png``    — the demo part: a smooth terrain surface, shaded with its exact normals;
* ``demo_zebra.png``     — its zebra stripes (continuous: the spline is C¹);
* ``demo_curvature.png`` — its mean and Gaussian curvature (they jump across the triangles' edges);
* ``zebra_c1_vs_c0.png`` — the zebra stripes of the spline beside those of its C⁰ twin (same values
  and slopes at every node, the cell twists dropped): the stripes break along the edges;
* ``recursion_vs_global.png`` — contours of Franke's function with 1 % noise on 33 × 33 nodes: the
  paper's recursion carries the noise across the grid (the surface rings), the global method does not.

The pictures are reduced to a 256-colour palette to keep the repository small; the script prints
every file and its size.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image
from trispline_cad.preview import c0_twin, render

from trispline_core import TriSpline, interpolate

SIZE = (700, 500)
HALF = (350, 420)  # one side of a comparison picture


def terrain(x, y):
    """A smooth demo part: two hills, a hollow and a gentle slope."""
    return (
        0.55 * np.exp(-((x - 0.9) ** 2 + (y - 1.0) ** 2) / 0.18)
        + 0.35 * np.exp(-((x - 2.1) ** 2 + (y - 0.6) ** 2) / 0.12)
        - 0.25 * np.exp(-((x - 1.9) ** 2 + (y - 1.5) ** 2) / 0.08)
        + 0.08 * x
    )


def franke(x, y):
    """Franke's test function on the unit square."""
    return (
        0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
        + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
        + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
        - 0.2 * np.exp(-((9 * x - 4) ** 2) - (9 * y - 7) ** 2)
    )


def _save(images: list[Image.Image], out: Path) -> Path:
    """Join ``images`` side by side, reduce to a palette and write ``out`` atomically."""
    width = sum(im.width for im in images)
    joined = Image.new("RGB", (width, max(im.height for im in images)), "white")
    left = 0
    for im in images:
        joined.paste(im, (left, 0))
        left += im.width
    palette = joined.quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    small = joined.quantize(palette=palette, dither=Image.Dither.FLOYDSTEINBERG)
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=out.parent)
    os.close(fd)
    try:
        small.save(tmp, optimize=True)
        os.chmod(tmp, 0o644)
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return out


def _picture(work: Path, spline, **options) -> Image.Image:
    """One rendered picture, read back as an RGB image."""
    path = work / "picture.png"
    render(spline, path, **options)
    with Image.open(path) as im:
        return im.convert("RGB")


DOCS_IMG = Path(__file__).resolve().parent.parent / "docs" / "img"


def main(outdir: str | os.PathLike = DOCS_IMG) -> list[Path]:
    """Draw every picture into ``outdir``; returns the paths written."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    written = []
    x = np.linspace(0.0, 3.0, 25)
    y = np.linspace(0.0, 2.0, 17)
    demo = TriSpline(x, y, terrain(x[:, None], y[None, :]))
    with tempfile.TemporaryDirectory() as work:
        work = Path(work)
        for name, style, title in (
            ("demo_shaded.png", "shaded", "demo part: C¹ trispline, 24 × 16 cells"),
            ("demo_zebra.png", "zebra", "zebra stripes from the exact normals (C¹: continuous)"),
            ("demo_curvature.png", "curvature", None),
        ):
            size = (700, 380) if style == "curvature" else SIZE
            written.append(_save([_picture(work, demo, style=style, size=size, title=title)], outdir / name))

        twin = c0_twin(demo)
        sides = [
            _picture(work, surface, style="zebra", size=(350, 290), dpi=70, title=title)
            for surface, title in ((demo, "C¹ spline (recursion twists)"), (twin, "C⁰ twin (twists dropped)"))
        ]
        written.append(_save(sides, outdir / "zebra_c1_vs_c0.png"))

        n = np.linspace(0.0, 1.0, 33)
        rng = np.random.default_rng(2001)
        f = franke(n[:, None], n[None, :])
        noisy = f + 0.01 * np.ptp(f) * rng.standard_normal(f.shape)
        recursion = TriSpline(n, n, noisy)
        stable, _ = interpolate(n, n, noisy, method="global")
        sides = [
            _picture(work, surface, style="contours", size=HALF, dpi=70, title=title)
            for surface, title in ((recursion, "recursion: the noise rings"), (stable, "global method, same data"))
        ]
        written.append(_save(sides, outdir / "recursion_vs_global.png"))
        print(f"recursion on noisy Franke data: max |twist| = {np.abs(recursion.sxy).max():.3g}")

    total = 0
    for path in written:
        size = path.stat().st_size
        total += size
        with Image.open(path) as im:
            print(f"{path}  {im.width}×{im.height}  {size / 1024:.1f} KiB")
    print(f"total {total / 1024:.1f} KiB in {len(written)} files")
    return written


if __name__ == "__main__":
    main(*sys.argv[1:2])
