"""trispline_core is the mathematics only: it must never import the CAD stack."""

from __future__ import annotations

import subprocess
import sys


def test_core_does_not_import_cad_packages():
    code = (
        "import sys, numpy as np\n"
        "from trispline_core import TriSpline\n"
        "s = TriSpline([0, 1, 2], [0, 1], np.zeros((3, 2)))\n"
        "s(0.5, 0.5); s.bicubic_control_points(); s.integral()\n"
        "bad = [m for m in ('OCP', 'cadquery', 'build123d', 'trimesh', 'matplotlib', 'trispline_cad')\n"
        "       if m in sys.modules]\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_core_sources_name_no_cad_package():
    import pathlib

    import trispline_core

    for path in pathlib.Path(trispline_core.__file__).parent.rglob("*.py"):
        text = path.read_text()
        for name in (
            "import OCP",
            "from OCP",
            "import cadquery",
            "from cadquery",
            "build123d",
            "import trimesh",
            "trispline_cad",
        ):
            assert name not in text, f"{path.name} mentions {name!r}"
