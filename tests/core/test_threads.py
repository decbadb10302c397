"""Four threads evaluating one TriSpline at once, under every numba threading layer.

numba's ``workqueue`` layer aborts the process on concurrent parallel launches; the
evaluation kernels serialise their launches under it (trispline_core/evaluator/kernels.py).
Each run is a subprocess, since numba picks its layer once per process.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

SCRIPT = r"""
import threading
import numba
import numpy as np
from trispline_core import TriSpline
x = np.linspace(0, 1, 101)
s = TriSpline(x, x, np.sin(3 * x[:, None]) * np.cos(2 * x[None, :]))
q = np.random.default_rng(0).uniform(0, 1, (2, 100_000))
ref = s(q[0], q[1]), s.grid(q[0, :200], q[1, :300]), s.value_and_gradient(q[0], q[1])
failures = []
start = threading.Barrier(4)
def work():
    try:
        start.wait()
        for _ in range(15):
            assert np.array_equal(s(q[0], q[1]), ref[0])
            assert np.array_equal(s.grid(q[0, :200], q[1, :300]), ref[1])
            assert np.array_equal(s.value_and_gradient(q[0], q[1]), ref[2])
    except BaseException as exc:
        failures.append(repr(exc))
threads = [threading.Thread(target=work) for _ in range(4)]
for t in threads:
    t.start()
for t in threads:
    t.join()
print(numba.threading_layer(), failures)
assert not failures
"""


@pytest.mark.parametrize("layer", ["workqueue", "default"])
def test_four_threads_evaluate_at_once(layer):
    env = dict(os.environ, NUMBA_THREADING_LAYER=layer, NUMBA_NUM_THREADS="2")
    done = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    if layer == "workqueue":
        assert done.stdout.startswith("workqueue")


EXIT_SCRIPT = r"""
import numba
import numpy as np
import trispline_core
x = np.linspace(0, 1, 60)
z = np.sin(3 * x[:, None]) * np.cos(2 * x[None, :])
z = z + 0.01 * np.random.default_rng(1).standard_normal(z.shape)
s, report = trispline_core.smooth(x, x, z, smoothing="auto")
assert np.isfinite(s(0.3, 0.7))
print(numba.threading_layer())
"""


def _run(script, **env):
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_THREADING_LAYER")} | env
    return subprocess.run(
        [sys.executable, "-c", script],
        env=dict(env, NUMBA_NUM_THREADS="2"),
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_smoothing_fit_exits_and_never_runs_on_tbb():
    """Issue 24 item 5: with Debian's libtbb12 numba picked TBB and processes hung at exit;
    trispline_core chooses OpenMP, else workqueue (a hang fails here by the timeout)."""
    done = _run(EXIT_SCRIPT)
    assert done.returncode == 0, done.stderr[-2000:]
    layer = done.stdout.strip().splitlines()[-1]
    assert layer in ("omp", "workqueue"), layer


def test_the_users_threading_layer_wins():
    done = _run(EXIT_SCRIPT, NUMBA_THREADING_LAYER="workqueue")
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip().splitlines()[-1] == "workqueue"


def test_the_layer_priority_never_reaches_tbb():
    script = (
        "import trispline_core, numba.core.config as c; "
        "p = list(c.THREADING_LAYER_PRIORITY); print(p); assert p.index('workqueue') < p.index('tbb')"
    )
    done = _run(script)
    assert done.returncode == 0, done.stderr[-2000:]
    done = _run(
        "import trispline_core, numba.core.config as c; print(' '.join(c.THREADING_LAYER_PRIORITY))",
        NUMBA_THREADING_LAYER_PRIORITY="tbb workqueue omp",
    )
    assert done.stdout.split() == ["tbb", "workqueue", "omp"], done.stderr[-2000:]
