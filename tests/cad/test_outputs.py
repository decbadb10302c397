"""Tests of trispline_cad.outputs (atomic writes) and trispline_cad.checks (number checks)."""

from __future__ import annotations

import pytest
from trispline_cad.checks import check_count
from trispline_cad.outputs import atomic_output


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


@pytest.mark.parametrize("bad, error", [(0, ValueError), (-2, ValueError), (2.0, TypeError), (True, TypeError)])
def test_check_count(bad, error):
    with pytest.raises(error, match="`n` must be an integer >= 1"):
        check_count(bad, "n")
