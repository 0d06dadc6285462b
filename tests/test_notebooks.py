"""The chapter notebooks as a reader reruns them: a tagged parameters cell first, used by the study
call, equal to the study's defaults (so the book shows the defaults and `run -p` changes them)."""

import inspect
import re

import pytest

from driveline import REPO_ROOT
from driveline.cli import parameters_cell
from driveline.studies.registry import REGISTRY

NOT_PARAMETERS = {"params", "workers"}  # the paper's parameters object; the machine's cores


@pytest.mark.parametrize("chapter", REGISTRY, ids=lambda c: c.name)
def test_every_chapter_begins_with_its_parameters(chapter):
    import nbformat  # here, not at the top: its import takes seconds, which every worker's collection would pay

    nb = nbformat.read(REPO_ROOT / "book" / f"{chapter.notebook}.ipynb", as_version=4)
    code = [i for i, c in enumerate(nb.cells) if c.cell_type == "code"]
    tagged = [i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", [])]
    assert tagged == code[:1], f"{chapter.notebook}: the first code cell must be the one tagged 'parameters'"
    _, values = parameters_cell(nb)
    sig = inspect.signature(chapter.study)
    defaults = {k: p.default for k, p in sig.parameters.items() if k not in NOT_PARAMETERS}
    assert values == defaults, f"{chapter.notebook}: the parameters cell must show the study's defaults"
    # and the study is called with them
    name = chapter.study.__name__
    calls = [c.source for c in nb.cells if c.cell_type == "code" and re.search(rf"studies\.{name}\(", c.source)]
    assert calls, f"{chapter.notebook} never calls studies.{name}"
    for k in values:
        assert re.search(rf"\b{k}={k}\b", calls[0]), f"{chapter.notebook}: studies.{name} is not given {k}"
