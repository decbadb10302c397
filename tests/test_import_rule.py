"""The import rule of both packages: nothing private is imported across folders.

A private module (``_name.py``) belongs to its folder, and a private name (``_name``)
to the folder of the module that defines it.  A module may import them from its own
folder, or from a folder it lies in (a package's private modules serve its subfolders,
as ``trispline_core/_validation.py`` serves ``fitting/``), never from a sibling or a
subfolder: what another folder needs is public in its module.  Checked on the source
files' syntax trees (every ``import`` and ``from … import``, inside functions too).
"""

from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = {"trispline_core": ROOT / "trispline_core", "trispline_cad": ROOT / "plugin" / "trispline_cad"}


def _private(part: str) -> bool:
    return part.startswith("_") and not (part.startswith("__") and part.endswith("__"))


def _inside(folder: tuple[str, ...], owner: tuple[str, ...]) -> bool:
    return folder[: len(owner)] == owner


def violations(module: str, is_package: bool, source: str) -> list[str]:
    """The private imports across folders in ``source``, the text of ``module`` (dotted name)."""
    parts = tuple(module.split("."))
    folder = parts if is_package else parts[:-1]  # the package the module lies in
    found = []

    def check(target: tuple[str, ...], names: list[str], line: int) -> None:
        if target[0] not in PACKAGES:  # other libraries: their business
            return
        for k, part in enumerate(target):
            if _private(part) and not _inside(folder, target[:k]):
                found.append(f"{module}:{line} imports the private module {'.'.join(target[: k + 1])}")
                return
        for name in names:  # a private name belongs to its module's folder
            owner = target if _is_package(target) else target[:-1]
            if _private(name) and not _is_submodule(target, name) and not _inside(folder, owner):
                found.append(f"{module}:{line} imports the private name {name} from {'.'.join(target)}")
            elif _private(name) and _is_submodule(target, name) and not _inside(folder, target):
                found.append(f"{module}:{line} imports the private module {'.'.join(target)}.{name}")

    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                check(tuple(alias.name.split(".")), [], node.lineno)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = folder[: len(folder) - (node.level - 1)]
                target = base + (tuple(node.module.split(".")) if node.module else ())
            else:
                target = tuple(node.module.split("."))
            check(target, [alias.name for alias in node.names], node.lineno)
    return found


def _path(target: tuple[str, ...]) -> pathlib.Path | None:
    root = PACKAGES.get(target[0])
    return None if root is None else root.joinpath(*target[1:])


def _is_package(target: tuple[str, ...]) -> bool:
    path = _path(target)
    return path is not None and (path / "__init__.py").exists()


def _is_submodule(target: tuple[str, ...], name: str) -> bool:
    path = _path(target)
    return path is not None and ((path / f"{name}.py").exists() or (path / name / "__init__.py").exists())


def _modules():
    for package, root in PACKAGES.items():
        for file in sorted(root.rglob("*.py")):
            rel = file.relative_to(root).with_suffix("").parts
            is_package = rel[-1] == "__init__"
            name = ".".join((package,) + (rel[:-1] if is_package else rel))
            yield name, is_package, file


@pytest.mark.parametrize("package", list(PACKAGES))
def test_no_module_imports_a_private_name_from_another_folder(package):
    found = [
        v
        for name, is_package, file in _modules()
        if name.split(".")[0] == package
        for v in violations(name, is_package, file.read_text(encoding="utf-8"))
    ]
    assert not found, "private imports across folders:\n" + "\n".join(found)


@pytest.mark.parametrize(
    "module, source, bad",
    [
        ("trispline_cad.files", "from .brep._step import compact_step", "private module trispline_cad.brep._step"),
        (
            "trispline_cad.adapters._shared",
            "from trispline_core._validation import as_float_array",
            "private module trispline_core._validation",
        ),
        (
            "trispline_cad.adapters.cadquery",
            "from ..brep.exact import _build_exact",
            "private name _build_exact from trispline_cad.brep.exact",
        ),
        ("trispline_cad.cli", "from .readers import _base", "private module trispline_cad.readers._base"),
        ("trispline_cad.mesh", "import trispline_core._validation", "private module trispline_core._validation"),
        (
            "trispline_cad.brep.exact",
            "def f():\n    from ..readers._base import fail\n",
            "private module trispline_cad.readers._base",
        ),
    ],
)
def test_the_rule_flags_private_imports_across_folders(module, source, bad):
    assert any(bad in v for v in violations(module, False, source))


@pytest.mark.parametrize(
    "module, source",
    [
        ("trispline_cad.brep.thicken", "from .exact import _build_exact"),  # the same folder
        ("trispline_cad.brep.thicken", "from ._builder import line_edge"),
        ("trispline_core.fitting.problem", "from .._validation import as_float_array"),  # a folder it lies in
        ("trispline_cad.readers.images", "from . import _base"),
        ("trispline_cad.cli", "import numpy._core"),  # another library's business
        ("trispline_cad.brep.exact", "from ..shapes import occ_shape"),
    ],
)
def test_the_rule_lets_public_and_same_folder_imports_through(module, source):
    assert violations(module, False, source) == []
