"""The README's Python blocks run, in order, as one script (in a temporary directory)."""

from __future__ import annotations

import os
import pathlib
import re

import pytest

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run(tmp_path, monkeypatch):
    pytest.importorskip("OCP")
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
    assert len(blocks) >= 2
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile("\n".join(blocks), str(README), "exec"), namespace)
    assert os.path.getsize(tmp_path / "part.step") > 0


def test_readme_commands_match_ci():
    text = README.read_text(encoding="utf-8")
    first_block = re.search(r"```bash\n(.*?)```", text, flags=re.S).group(1).strip().splitlines()
    assert len(first_block) == 2 and "trispline demo" in first_block[0]
    ci = (README.parent / ".ci" / "run").read_text()
    assert first_block[1] in ci, "CI must run the README's test command"
