"""``trispline build --method auto`` (the default): the recursion on smooth data, smoothing where it rings."""

from __future__ import annotations

import importlib
import importlib.util
import pathlib
import re
import warnings

import numpy as np
import pytest

from trispline_core import RecursionRingingWarning, TriSpline, fit, interpolate
from trispline_core.scheme.ringing import RINGING_THRESHOLD

cli = importlib.import_module("trispline_cad.cli")
parts = importlib.import_module("trispline_cad.parts")
main = cli.main
EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
PARAMETERS = ("z", "sx", "sy", "sxy")


def franke(x, y):
    return (
        0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
        + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
        + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
        - 0.2 * np.exp(-((9 * x - 4) ** 2) - (9 * y - 7) ** 2)
    )


def _grid(tmp_path, name, noise=0.0, n=41):
    g = np.linspace(0.0, 1.0, n)
    h = np.linspace(0.0, 1.0, n - 4)
    z = franke(g[:, None], h[None, :])
    z = z + noise * np.ptp(z) * np.random.default_rng(7).standard_normal(z.shape)
    path = tmp_path / f"{name}.npz"
    np.savez(path, x=g, y=h, z=z)
    return path, (g, h, z)


@pytest.fixture
def fits(monkeypatch):
    """The splines and reports the CLI fitted, in order (a spy on ``parts.plan_grid_part``, which
    the CLI calls for grids)."""
    seen = []
    plan_grid_part = parts.plan_grid_part

    def spy(*args, **kwargs):
        plan = plan_grid_part(*args, **kwargs)
        seen.append((plan.spline, plan.report))
        return plan

    monkeypatch.setattr(parts, "plan_grid_part", spy)
    return seen


def _summary(capsys, argv) -> str:
    assert main([str(a) for a in argv]) == 0
    captured = capsys.readouterr()
    lines = captured.out.splitlines()
    assert len(lines) == 1, captured.out
    return lines[0]


def _overshoot_percent(line: str) -> float:
    match = re.search(r"overshoot (\d+\.\d+)% of the data range", line)
    assert match, line
    return float(match.group(1))


def test_the_default_is_auto_and_help_says_so(capsys):
    args = cli.build_parser().parse_args(["build", "g.npz", "-o", "s.stl"])
    assert args.method == "auto" and args.smoothing is None
    assert main(["build", "--help"]) == 0
    assert "'auto' (default)" in capsys.readouterr().out


def test_default_on_smooth_data_is_the_recursion_bit_for_bit(capsys, tmp_path, fits):
    path, (x, y, z) = _grid(tmp_path, "smooth")
    line = _summary(capsys, ["build", path, "-o", tmp_path / "s.stl"])
    ((spline, report),) = fits
    with warnings.catch_warnings():
        warnings.simplefilter("error", RecursionRingingWarning)
        paper = TriSpline(x, y, z)
    assert report.method == "recursion"
    for name in PARAMETERS:
        assert np.array_equal(getattr(spline, name), getattr(paper, name)), name
    assert "method recursion" in line and "λ" not in line
    assert _overshoot_percent(line) == pytest.approx(100 * paper.overshoot(), abs=0.006)
    assert _overshoot_percent(line) < 100 * RINGING_THRESHOLD


def test_default_on_noisy_data_smooths_and_stays_in_range(capsys, tmp_path, fits):
    path, (x, y, z) = _grid(tmp_path, "noisy", noise=0.01)
    with pytest.warns(RecursionRingingWarning):
        ringing = TriSpline(x, y, z).overshoot()
    assert ringing > RINGING_THRESHOLD  # the recursion rings on these data
    line = _summary(capsys, ["build", path, "-o", tmp_path / "n.stl"])
    ((spline, report),) = fits
    assert report.method == "smoothing" and report.smoothing_by == "gcv" and report.smoothing > 0
    assert spline.overshoot(data=z) <= 0.02
    np.testing.assert_allclose(report.residuals + spline.z, z, rtol=0, atol=1e-12)  # fitted to the data as read
    assert "method smoothing" in line and f"the recursion overshot the data range by {ringing:.1%}" in line
    assert f"smoothing λ = {report.smoothing:.3g}" in line
    assert _overshoot_percent(line) <= 2.0
    assert _overshoot_percent(line) == pytest.approx(100 * spline.overshoot(data=z), abs=0.006)


def test_the_fallback_shows_no_python_warning(capsys, tmp_path):
    path, _ = _grid(tmp_path, "noisy", noise=0.01)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert main(["build", str(path), "-o", str(tmp_path / "n.stl"), "-q"]) == 0
    assert not [w for w in caught if issubclass(w.category, RecursionRingingWarning)]
    assert capsys.readouterr().err == ""


def test_method_recursion_is_kept_on_noisy_data_and_warns_in_one_line(capsys, tmp_path, fits):
    path, (x, y, z) = _grid(tmp_path, "noisy", noise=0.01)
    assert main(["build", str(path), "-o", str(tmp_path / "r.stl"), "--method", "recursion"]) == 0
    captured = capsys.readouterr()
    ((spline, _),) = fits
    with pytest.warns(RecursionRingingWarning):
        paper = TriSpline(x, y, z)
    for name in PARAMETERS:
        assert np.array_equal(getattr(spline, name), getattr(paper, name)), name
    err = captured.err.splitlines()
    assert len(err) == 1 and err[0].startswith("trispline: warning: ") and "--method auto" in err[0]
    assert "method recursion" in captured.out
    assert _overshoot_percent(captured.out) == pytest.approx(100 * paper.overshoot(), abs=0.006)


def test_method_global_and_smoothing_as_before(capsys, tmp_path, fits):
    path, (x, y, z) = _grid(tmp_path, "noisy", noise=0.01, n=21)
    line = _summary(capsys, ["build", path, "-o", tmp_path / "g.stl", "--method", "global"])
    assert fits[-1][1].method == "global" and fits[-1][1].smoothing_by == "none"
    reference, _ = interpolate(x, y, z, method="global")
    for name in PARAMETERS:
        np.testing.assert_allclose(getattr(fits[-1][0], name), getattr(reference, name), rtol=1e-9, atol=1e-9)
    assert "method global" in line and "λ" not in line and "recursion overshot" not in line
    line = _summary(capsys, ["build", path, "-o", tmp_path / "a.stl", "--method", "global", "--smoothing", "auto"])
    assert fits[-1][1].smoothing > 0 and "smoothing λ = " in line and "(GCV)" in line
    line = _summary(capsys, ["build", path, "-o", tmp_path / "b.stl", "--smoothing", "auto"])  # implies global
    assert fits[-1][1].method == "smoothing" and fits[-1][1].smoothing > 0 and "recursion overshot" not in line


def test_preview_uses_the_same_default(capsys, tmp_path, fits):
    path, _ = _grid(tmp_path, "noisy", noise=0.01)
    line = _summary(capsys, ["preview", path, "-o", tmp_path / "p.png"])
    assert fits[-1][1].method == "smoothing" and "recursion overshot" in line


def _example(name):
    spec = importlib.util.spec_from_file_location(f"_example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _example_grids():
    yield "demo_grid", tuple(np.load(cli.demo_grid_path())[k] for k in "xyz")
    yield "terrain_plaque", _example("terrain_plaque").terrain()
    knob = _example("knob")
    g = np.linspace(-knob.RADIUS, knob.RADIUS, 13)
    yield "knob", (g, g, knob.dome_height(g[:, None], g[None, :]))
    yield "prescribed_slopes", _example("prescribed_slopes").bump_data()
    gallery = _example("gallery")
    x, y = np.linspace(0.0, 3.0, 25), np.linspace(0.0, 2.0, 17)
    yield "gallery", (x, y, gallery.terrain(x[:, None], y[None, :]))
    x, y = np.linspace(0.0, 2.0, 21), np.linspace(0.0, 1.0, 11)  # quickstart.py
    yield "quickstart", (x, y, np.sin(np.pi * x[:, None]) * np.cos(np.pi * y[None, :]))


def test_silent_on_the_demo_grid_and_the_examples_grids():
    for name, (x, y, z) in _example_grids():
        with warnings.catch_warnings():
            warnings.simplefilter("error", RecursionRingingWarning)
            s = TriSpline(x, y, z)
        assert s.overshoot() < RINGING_THRESHOLD, name
        spline, report = fit(x, y, z, method="auto")
        assert report.method == "recursion" and report.summary().startswith("method recursion"), name
        for p in PARAMETERS:
            assert np.array_equal(getattr(spline, p), getattr(s, p)), (name, p)
