"""Every ```python block of docs/*.md and docs/algorithms/*.md runs.

The blocks of one page run in order in one namespace (a page is a script told in pieces), in a temporary
working directory, with matplotlib's Agg backend. A block fenced as ```python no-run is shown, not run (used
sparingly, for commands that need a cluster or take minutes). Blocks in other languages (```bash, ```text) are
not run.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parent.parent / "docs"
PAGES = sorted(list(DOCS.glob("*.md")) + list(DOCS.glob("algorithms/*.md")))
FENCE = re.compile(r"^```python([^\n]*)\n(.*?)^```\s*$", re.S | re.M)


def python_blocks(text: str) -> list[tuple[int, str]]:
    """``(line number, code)`` of the runnable python blocks of a Markdown text."""
    out = []
    for m in FENCE.finditer(text):
        if "no-run" in m.group(1):
            continue
        out.append((text.count("\n", 0, m.start()) + 2, m.group(2)))
    return out


def test_block_parser():
    text = ("x\n```python\na = 1\n```\n```python no-run\nboom()\n```\n```bash\nls\n```\n"
            "```python\nb = a\n```\n")
    blocks = python_blocks(text)
    assert [code for _, code in blocks] == ["a = 1\n", "b = a\n"] and blocks[0][0] == 3


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(DOCS)) for p in PAGES])
def test_page_code_blocks_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    import matplotlib

    matplotlib.use("Agg")
    ns: dict = {"__name__": f"docs_{page.stem}"}
    for line, code in python_blocks(page.read_text(encoding="utf-8")):
        try:
            exec(compile(code, f"{page.relative_to(DOCS.parent)}:{line}", "exec"), ns)
        except Exception as exc:  # name the page and line of the failing block
            raise AssertionError(f"{page.name}, block at line {line} failed: {type(exc).__name__}: "
                                 f"{exc}") from exc
    import matplotlib.pyplot as plt

    plt.close("all")


def test_docs_exist():
    for name in ("index.md", "tutorial.md", "ablations.md", "api.md", "reproduction.md"):
        assert (DOCS / name).exists(), f"docs/{name} is missing"
    assert (DOCS / "img" / "overview.png").exists()
    assert os.path.getsize(DOCS / "img" / "overview.png") > 10_000


def test_api_reference_is_up_to_date():
    """docs/api.md is generated from the docstrings (``python docs/make_api.py``): regenerate it and
    compare, so a renamed module or an edited summary line cannot leave the reference stale."""
    import importlib.util

    docs = Path(__file__).resolve().parents[1] / "docs"
    spec = importlib.util.spec_from_file_location("_make_api", docs / "make_api.py")
    make_api = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_api)
    assert make_api.render() == (docs / "api.md").read_text(encoding="utf-8"), \
        "docs/api.md is stale: run python docs/make_api.py and commit docs/api.md"
