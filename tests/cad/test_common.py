"""Tests of trispline_cad._common: the helpers every CAD module shares."""

from __future__ import annotations

import numpy as np
import pytest
from trispline_cad._common import atomic_output, check_count, refined_axis


def files(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_atomic_output_replaces_only_on_success(tmp_path):
    target = tmp_path / "a.txt"
    with atomic_output(target) as tmp:
        assert tmp.parent == tmp_path and tmp != target
        tmp.write_text("complete")
        assert not target.exists()
    assert target.read_text() == "complete" and files(tmp_path) == ["a.txt"]
    with pytest.raises(RuntimeError, match="boom"):
        with atomic_output(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert target.read_text() == "complete" and files(tmp_path) == ["a.txt"]
    with pytest.raises(OSError, match="nothing was written"):
        with atomic_output(tmp_path / "b.txt"):
            pass
    assert files(tmp_path) == ["a.txt"]


def test_refined_axis_keeps_every_node():
    nodes = np.array([0.0, 0.3, 1.0, 2.5])
    out = refined_axis(nodes, 4)
    assert out.size == 3 * 4 + 1
    np.testing.assert_array_equal(out[::4], nodes)
    assert np.all(np.diff(out) > 0)


@pytest.mark.parametrize("bad, error", [(0, ValueError), (-2, ValueError), (2.0, TypeError), (True, TypeError)])
def test_check_count(bad, error):
    with pytest.raises(error, match="`n` must be an integer >= 1"):
        check_count(bad, "n")
