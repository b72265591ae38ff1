"""The README's and the docs' Python examples run as written, and the README links to the
docs that exist."""

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]


def _blocks(page) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(), re.S)


#: the pages that hold Python examples: each is run
CODE_PAGES = [p for p in PAGES if _blocks(p)]


def test_the_api_and_drake_pages_hold_python_examples():
    assert {p.name for p in CODE_PAGES} >= {"api.md", "drake.md"}


@pytest.mark.parametrize("page", CODE_PAGES, ids=lambda p: p.name)
def test_python_blocks_run(page):
    namespace: dict = {}
    for block in _blocks(page):
        exec(compile(block, str(page), "exec"), namespace)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_relative_links_point_at_files(page):
    for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", page.read_text()):
        assert (page.parent / target).exists(), f"{page.name}: {target}"


def test_readme_quick_start_names_the_two_commands():
    text = README.read_text()
    assert "make demo" in text and "make test" in text
