"""The book's strict build: a notebook's error fails it.

In a file of its own (not in tests/test_book.py, whose tests share one build of the whole book), so
that pytest-xdist, which hands out tests file by file, runs it in another process beside that build.
"""

import shutil

import pytest
from test_book import BOOK, _build

pytestmark = pytest.mark.book


def test_a_failing_cell_fails_the_build(tmp_path):
    """The strict configuration really turns a notebook error into a failed build."""
    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(BOOK / "_config.yml", src / "_config.yml")
    shutil.copytree(BOOK / "_ext", src / "_ext")  # the book's own extension, which the configuration loads
    (src / "_toc.yml").write_text("format: jb-book\nroot: intro\nchapters:\n  - file: broken\n")
    (src / "intro.md").write_text("# Intro\n")
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("# Broken"), nbformat.v4.new_code_cell("1 / 0")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, src / "broken.ipynb")
    # beside the compute step, as make book runs: the failed build stops it (build_book returns only
    # when both ended)
    res = _build(src, tmp_path / "out", tmp_path / "results")
    assert res.returncode != 0
    assert "ZeroDivisionError" in res.stdout + res.stderr
