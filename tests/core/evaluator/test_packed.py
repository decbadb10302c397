"""Scattered evaluation reads the node parameters packed per node (``TriSpline._packed``):
bit for bit the results of the kernels on the four separate arrays, for every derivative,
scalar and vector values, uniform and uneven grids, inside and outside (extrapolation),
on nodes, edges and diagonals, and NaN."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from trispline_core import TriSpline
from trispline_core.evaluator import kernels as K
from trispline_core.evaluator.spline import DERIVATIVES

from ..conftest import random_axis


def _spline(rng, uniform: bool, dims: int | None, m=23, n=17):
    if uniform:
        x, y = np.linspace(-1.0, 2.0, m + 1), np.linspace(0.5, 1.5, n + 1)
    else:
        x, y = random_axis(rng, m, start=-1.0, span=3.0), random_axis(rng, n, start=0.5, span=1.0)
    shape = (m + 1, n + 1) if dims is None else (m + 1, n + 1, dims)
    z, sx, sy, sxy = (rng.normal(size=shape) for _ in range(4))
    return TriSpline(x, y, z, sx, sy, sxy)


def _points(rng, s, count=4000):
    x0, x1, y0, y1 = s.bounds
    xq = rng.uniform(x0 - 0.3, x1 + 0.3, count)
    yq = rng.uniform(y0 - 0.3, y1 + 0.3, count)
    # nodes, node lines, cell diagonals and the far corners, where the cell and triangle rules decide
    i = rng.integers(0, s.x.size, 300)
    j = rng.integers(0, s.y.size, 300)
    xq[:300], yq[:300] = s.x[i], s.y[j]
    c = rng.integers(0, s.x.size - 1, 300)
    d = rng.integers(0, s.y.size - 1, 300)
    w = rng.uniform(0, 1, 300)
    xq[300:600] = s.x[c] + w * (s.x[c + 1] - s.x[c])
    yq[300:600] = s.y[d] + w * (s.y[d + 1] - s.y[d])
    xq[600:620] = np.nan
    yq[620:640] = np.inf
    xq[640:660] = -1e300
    return xq, yq


def _old_values(s, xq, yq, nu):
    outs = []
    for z, sx, sy, sxy in s._parts:
        out = np.empty(xq.size)
        K.evaluate(s.x, s.y, z, sx, sy, sxy, xq, yq, nu[0], nu[1], s._uniform[0], s._uniform[1], out)
        outs.append(out)
    return outs[0] if not s.value_shape else np.stack(outs, axis=-1)


def _old_gradient(s, xq, yq):
    outs = []
    for z, sx, sy, sxy in s._parts:
        out = np.empty((3, xq.size))
        K.evaluate_with_gradient(s.x, s.y, z, sx, sy, sxy, xq, yq, s._uniform[0], s._uniform[1], out)
        outs.append(out)
    return outs[0] if not s.value_shape else np.stack(outs, axis=-1)


def _same_bits(a, b):
    assert a.shape == b.shape and a.dtype == b.dtype
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.mark.parametrize("uniform", [True, False])
@pytest.mark.parametrize("dims", [None, 1, 3])
def test_packed_evaluation_is_the_separate_arrays_bit_for_bit(rng, uniform, dims):
    s = _spline(rng, uniform, dims)
    assert s._uniform == (uniform, uniform)
    xq, yq = _points(rng, s)
    for nu in DERIVATIVES:
        _same_bits(s(xq, yq, nu=nu, extrapolate=True), _old_values(s, xq, yq, nu))
    _same_bits(s.value_and_gradient(xq, yq, extrapolate=True), _old_gradient(s, xq, yq))
    assert s._packed_parts is not None  # the packed path was taken


def test_packed_layout(rng):
    s = _spline(rng, False, 2, m=5, n=4)
    packed = s._packed()
    assert len(packed) == 2 and packed is s._packed()  # built once
    for r, p in enumerate(packed):
        assert p.shape == (6, 5, 4) and p.flags.c_contiguous and p.dtype == np.float64
        for a, name in enumerate(("z", "sx", "sy", "sxy")):
            _same_bits(p[..., a], np.ascontiguousarray(getattr(s, name)[..., r]))


def test_packed_copy_is_a_cache_not_state(rng):
    s = _spline(rng, True, None, m=6, n=5)
    xq, yq = _points(rng, s, 700)
    before = s(xq, yq, extrapolate=True)
    t = pickle.loads(pickle.dumps(s))
    assert t._packed_parts is None
    _same_bits(t(xq, yq, extrapolate=True), before)
    u = TriSpline(s.x, s.y, s.z, s.sx, s.sy, s.sxy)  # a new spline packs its own
    _same_bits(u(xq, yq, extrapolate=True), before)


def test_packed_kernels_on_a_big_uneven_grid(rng):
    """Cells far apart in memory (a grid bigger than the caches) and points in random order."""
    x = random_axis(rng, 700, span=5.0)
    y = random_axis(rng, 300, start=-2.0, span=1.0)
    z, sx, sy, sxy = (rng.normal(size=(701, 301)) for _ in range(4))
    s = TriSpline(x, y, z, sx, sy, sxy)
    xq, yq = rng.uniform(0, 5, 50_000), rng.uniform(-2, -1, 50_000)
    for nu in ((0, 0), (1, 1)):
        _same_bits(s(xq, yq, nu=nu), _old_values(s, xq, yq, nu))
    _same_bits(s.value_and_gradient(xq, yq), _old_gradient(s, xq, yq))
    assert s._packed_parts is not None


def test_small_calls_on_big_grids_do_not_pack(rng):
    """Packing is a copy of the parameters: a call too small to repay it uses the separate
    arrays; a big call packs, and from then on every call reads the packed copy (same bits)."""
    s = _spline(rng, False, None, m=79, n=63)  # 5120 nodes
    xq, yq = _points(rng, s, 800)
    few = [s(xq[:300], yq[:300], nu=nu, extrapolate=True) for nu in DERIVATIVES]
    grad = s.value_and_gradient(xq[:300], yq[:300], extrapolate=True)
    assert s._packed_parts is None
    s(xq, yq, extrapolate=True)  # 800 · 16 >= 5120: packs
    assert s._packed_parts is not None
    for nu, before in zip(DERIVATIVES, few):
        _same_bits(s(xq[:300], yq[:300], nu=nu, extrapolate=True), before)
    _same_bits(s.value_and_gradient(xq[:300], yq[:300], extrapolate=True), grad)
    t = _spline(rng, True, 3, m=79, n=63)
    t.value_and_gradient(xq, yq, extrapolate=True)
    assert t._packed_parts is not None and len(t._packed_parts) == 3


def test_the_parameters_are_read_only_so_no_cache_goes_stale():
    """The evaluator keeps packed and contiguous copies of z, sx, sy, sxy: changing them in place
    would leave those stale (a silently wrong surface), so they are read-only, also after
    pickling; the caller's own arrays stay writeable."""
    from trispline_core import interpolate

    x = np.linspace(0, 1, 21)
    z = np.add.outer(np.sin(x), x**2)
    s, _ = interpolate(x, x, z)
    s(np.random.default_rng(0).uniform(0, 1, 10_000), 0.5)  # big enough to pack
    for spline in (s, pickle.loads(pickle.dumps(s)), TriSpline(x, x, z)):
        for name in ("z", "sx", "sy", "sxy"):
            with pytest.raises(ValueError, match="read-only"):
                getattr(spline, name)[0, 0] = 1.0
    z[0, 0] = 2.0  # the caller's array is untouched
    assert s.z[0, 0] != 2.0


@pytest.mark.parametrize("count", [0, 1, 7, 8, 9, 4095, 4096, 4097, 2 * 4096 + 11])
def test_packed_kernels_at_chunk_and_prefetch_edges(rng, count):
    """The packed kernels run in chunks and locate cells some points ahead (the ring of
    prefetched cells): every count around those lengths gives the separate arrays' bits."""
    s = _spline(rng, False, None, m=40, n=30)
    xq, yq = _points(rng, s, max(count, 700))
    xq, yq = (
        np.ascontiguousarray(xq[-count:] if count else xq[:0]),
        np.ascontiguousarray(yq[-count:] if count else yq[:0]),
    )
    xq[: min(count, 3)] = np.nan  # non-finite points at the start of the first chunk, too
    (p,) = s._packed()
    ux, uy = s._uniform
    for nu in ((0, 0), (1, 0), (0, 2)):
        out = np.empty(count)
        K.evaluate_packed(s.x, s.y, p, xq, yq, nu[0], nu[1], ux, uy, out)
        _same_bits(out, _old_values(s, xq, yq, nu))
    out = np.empty((3, count))
    K.evaluate_with_gradient_packed(s.x, s.y, p, xq, yq, ux, uy, out)
    _same_bits(out, _old_gradient(s, xq, yq))
