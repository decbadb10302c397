"""Generate the bundled demo grid ``plugin/trispline_cad/data/demo_grid.npz``.

The grid is a smooth "hill and valley" height field in millimetres over a
100 mm × 60 mm plate, sampled on 24 × 16 cells with deliberately uneven
spacing along x (the spline allows it).  ``trispline demo`` builds the C¹
spline of these samples and writes an exact STEP solid, an STL and a preview.

Run from the repository root::

    python examples/make_demo_data.py

The output is deterministic (no randomness), about 7 KB.
"""

from __future__ import annotations

import pathlib

import numpy as np

OUT = pathlib.Path(__file__).resolve().parents[1] / "plugin" / "trispline_cad" / "data" / "demo_grid.npz"


def height(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Smooth test surface (mm): a hill, a shallow valley and a gentle tilt."""
    hill = 14.0 * np.exp(-((x - 35.0) ** 2 + (y - 36.0) ** 2) / (2 * 14.0**2))
    valley = -5.0 * np.exp(-((x - 75.0) ** 2) / (2 * 10.0**2) - ((y - 20.0) ** 2) / (2 * 16.0**2))
    waves = 1.5 * np.sin(2 * np.pi * x / 100.0) * np.cos(np.pi * y / 60.0)
    return 10.0 + hill + valley + waves + 0.03 * x


def make_grid() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The nodes (uneven in x, even in y) and the samples ``z[i, j] = height(x[i], y[j])``."""
    t = np.linspace(0.0, 1.0, 25)
    x = 100.0 * (t + 0.06 * np.sin(2 * np.pi * t))  # strictly increasing: 1 - 0.06·2π > 0
    y = np.linspace(0.0, 60.0, 17)
    z = height(x[:, None], y[None, :])
    return x, y, z


def main() -> None:
    x, y, z = make_grid()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT, x=x, y=y, z=z)
    print(
        f"wrote {OUT} ({OUT.stat().st_size} bytes): {x.size - 1}×{y.size - 1} cells, "
        f"z in [{z.min():.3f}, {z.max():.3f}]"
    )


if __name__ == "__main__":
    main()
