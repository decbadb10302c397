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
