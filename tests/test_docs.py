"""The documentation names only files that exist, and every page of docs/ can be reached.

Checked in README.md and docs/*.md:

* every relative Markdown link and image (``[text](path)``, ``![alt](path)``) points at an existing file or folder,
  relative to the page, and a ``#anchor`` on a Markdown page at one of its headings (GitHub's slugs);
* every repository path in inline code (`` `trispline_core/fitting/solvers.py` ``, `` `benchmarks/bench_core.py` ``
  inside a command, `` `tests/....py::test_name` ``) exists, relative to the repository root: a word is such a path
  when it has a ``/`` and starts with a folder of the repository, or names a ``.py`` or ``.md`` file;
* every docs/*.md is linked from docs/index.md or the README.
"""

from __future__ import annotations

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: Folders of the repository that paths in the docs start with (outputs such as ``demo_out/`` are not among them).
REPO_FOLDERS = ("trispline_core", "plugin", "tests", "benchmarks", "examples", "docs", ".ci")

_FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)
_LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_CODE = re.compile(r"`([^`\n]+)`")
_PATH = re.compile(r"[\w.-]+(?:/[\w.-]+)+/?")
_HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*#*\s*$", re.M)


def pages() -> list[pathlib.Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _prose(text: str) -> str:
    """The page without its fenced code blocks (commands there name example inputs, not repository files)."""
    return _FENCE.sub("", text)


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, markup and punctuation dropped, spaces to hyphens."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # links keep their text
    text = text.replace("`", "").strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(page: pathlib.Path) -> set[str]:
    seen: dict[str, int] = {}
    result = set()
    for heading in _HEADING.findall(_prose(page.read_text(encoding="utf-8"))):
        base = slug(heading)
        n = seen.get(base, 0)
        seen[base] = n + 1
        result.add(base if n == 0 else f"{base}-{n}")
    return result


def links(page: pathlib.Path) -> list[str]:
    """The relative link targets of a page (external links and e-mail addresses left out)."""
    return [
        t
        for t in _LINK.findall(_prose(page.read_text(encoding="utf-8")))
        if not re.match(r"[a-z][a-z0-9+.-]*:", t, re.I)
    ]


def link_problems(page: pathlib.Path) -> list[str]:
    problems = []
    for target in links(page):
        path, _, anchor = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if not file.exists():
            problems.append(f"{page.name}: link to {target!r}: no such file")
        elif anchor and file.suffix == ".md" and anchor not in anchors(file):
            problems.append(f"{page.name}: link to {target!r}: no heading with that anchor in {file.name}")
    return problems


def code_paths(page: pathlib.Path) -> list[str]:
    """Repository paths named in the page's inline code."""
    found = []
    for span in _CODE.findall(_prose(page.read_text(encoding="utf-8"))):
        for word in span.split():
            word = word.strip("()[],;:'\"")
            name = word.split("::")[0]
            if "*" in name or "<" in name or not _PATH.fullmatch(name):
                continue
            if name.split("/")[0] in REPO_FOLDERS or name.endswith((".py", ".md")):
                found.append(word)
    return found


def path_problems(page: pathlib.Path) -> list[str]:
    problems = []
    for word in code_paths(page):
        name, _, test = word.partition("::")
        file = ROOT / name
        if not file.exists():
            problems.append(f"{page.name}: `{word}`: no such file or folder in the repository")
        elif test and not re.search(rf"^\s*def {re.escape(test)}\(", file.read_text(encoding="utf-8"), re.M):
            problems.append(f"{page.name}: `{word}`: {name} has no {test}")
    return problems


@pytest.mark.parametrize("page", pages(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_links_point_at_files_that_exist(page):
    assert link_problems(page) == []


@pytest.mark.parametrize("page", pages(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_paths_in_code_exist(page):
    assert path_problems(page) == []


def test_every_docs_page_is_linked_from_the_index_or_the_readme():
    linked = set()
    for page in (ROOT / "README.md", ROOT / "docs" / "index.md"):
        for target in links(page):
            path = target.partition("#")[0]
            if path:
                linked.add((page.parent / path).resolve())
    orphans = [
        p.name for p in sorted((ROOT / "docs").glob("*.md")) if p.name != "index.md" and p.resolve() not in linked
    ]
    assert orphans == [], f"docs pages linked from neither docs/index.md nor README.md: {orphans}"


def test_the_checks_catch_wrong_paths(tmp_path, monkeypatch):
    """A moved file, a wrong link, a missing anchor or test: each is reported (so the tests above can fail)."""
    page = tmp_path / "page.md"
    page.write_text(
        "# Title\n\n## A section\n\n"
        "See `trispline_core/scheme/_basis.py`, `python benchmarks/bench_none.py --all`,\n"
        "`tests/core/scheme/test_recursion.py::test_no_such_test`, `fitting/global_fit.py` and\n"
        "[the scheme](scheme.md), [a section](#a-section), [nothing](#no-section),\n"
        "![a picture](img/none.png), <https://example.org> [web](https://example.org/x.md).\n"
        "Not paths: `demo_out/demo.step`, `data/*.npz`, `s.grid`, `1/ℓ_e`.\n\n"
        "```bash\ntrispline build terrain/none.npz -o examples/none.step\n```\n",
        encoding="utf-8",
    )
    assert sorted(path_problems(page)) == sorted(
        [
            "page.md: `trispline_core/scheme/_basis.py`: no such file or folder in the repository",
            "page.md: `benchmarks/bench_none.py`: no such file or folder in the repository",
            "page.md: `tests/core/scheme/test_recursion.py::test_no_such_test`: "
            "tests/core/scheme/test_recursion.py has no test_no_such_test",
            "page.md: `fitting/global_fit.py`: no such file or folder in the repository",
        ]
    )
    assert sorted(link_problems(page)) == sorted(
        [
            "page.md: link to 'scheme.md': no such file",
            "page.md: link to '#no-section': no heading with that anchor in page.md",
            "page.md: link to 'img/none.png': no such file",
        ]
    )
    assert slug("Why `--surface auto` switches at 5 000 faces") == "why---surface-auto-switches-at-5-000-faces"
    assert (
        slug("Noisy data: the recursion, the global method, smoothing")
        == "noisy-data-the-recursion-the-global-method-smoothing"
    )
