"""The book's markdown as a reader meets it: every ``$`` paired, no prose set as math (``prose_math``)."""

import json

import pytest
from prose_math import formulas, is_prose, markdown_problems, running_words

from driveline import REPO_ROOT

BOOK = REPO_ROOT / "book"


def _markdown() -> list[tuple[str, str]]:
    """(where, text) of every markdown cell of the chapters and of every page of book/*.md."""
    out = [(p.name, p.read_text()) for p in sorted(BOOK.glob("*.md"))]
    for nb in sorted(BOOK.glob("*.ipynb")):
        cells = json.loads(nb.read_text())["cells"]
        out += [(f"{nb.name}, cell {i}", "".join(c["source"])) for i, c in enumerate(cells)
                if c["cell_type"] == "markdown"]
    return out


def test_the_rule_tells_formulas_from_prose():
    assert not is_prose(r"RI = \frac{1}{T}\sum_{i\,\in\,\text{impacts of one period}} \tfrac12\, m_e v_i^2")
    assert not is_prose(r"|\delta_{2,\min} - \delta_{2,\min}^{exact}| \quad \mathrm{the\ mean\ power}")
    assert not is_prose(r"\operatorname{sign}(x)\,\max(\varepsilon_2, \sigma_g)")
    assert is_prose("the mean power of the relative motion")
    assert running_words(r"\text{a b c} x_{max} + the") == ["max", "the"]


def test_a_display_formula_inside_a_paragraph_is_caught():
    """The rattle index definition as it was: ``$$`` right after a line of text pairs as two ``$``."""
    old = ("there is no standard one:\n$$\nRI = \\frac{1}{T} m_e v_i^2,\n$$\nthe mean power of the relative "
           "motion brought into the contacts: $v_i$ is the\napproach velocity")
    problems = markdown_problems(old)
    assert any("prose set as math (the, mean, power" in p for p in problems), problems
    assert any("unpaired" in p for p in problems), problems
    fixed = old.replace(":\n$$", ":\n\n$$").replace(",\n$$\n", ",\n$$\n\n")
    assert markdown_problems(fixed) == []
    found, _ = formulas(fixed)
    assert found[0].strip().startswith("RI =") and "v_i" in found


def test_an_unpaired_dollar_is_caught():
    assert any("unpaired" in p for p in markdown_problems("a cost of $5 and a formula $x$"))
    assert markdown_problems("`$HOME` in code, \\$ escaped, and $x$") == []


@pytest.mark.parametrize(("where", "text"), _markdown(), ids=[w for w, _ in _markdown()])
def test_the_markdown_has_no_prose_set_as_math(where, text):
    problems = markdown_problems(text)
    assert not problems, f"{where}:\n" + "\n".join(problems)


#: the widest code line a chapter may have (the content column holds 88 columns of code, book/_static/driveline.css)
CODE_COLUMNS = 88


def _wide_code_lines(folder=BOOK) -> list[str]:
    """Every code line of the notebooks of ``folder`` wider than :data:`CODE_COLUMNS`: notebook, cell, line."""
    out = []
    for nb in sorted(folder.glob("*.ipynb")):
        cells = json.loads(nb.read_text())["cells"]
        for i, c in enumerate(cells):
            if c["cell_type"] != "code":
                continue
            for k, line in enumerate("".join(c["source"]).splitlines(), 1):
                if len(line) > CODE_COLUMNS:
                    out.append(f"{nb.name}, cell {i}, line {k}: {len(line)} characters: {line[:60]}...")
    return out


@pytest.mark.slow
def test_the_width_check_reports_each_offender(tmp_path):
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("x" * 200), nbformat.v4.new_code_cell("a = 1\n" + "b" * 89)]
    nbformat.write(nb, tmp_path / "wide.ipynb")
    assert _wide_code_lines(tmp_path) == [f"wide.ipynb, cell 1, line 2: 89 characters: {'b' * 60}..."]


def test_no_chapter_code_line_is_wider_than_the_column():
    wide = _wide_code_lines()
    assert not wide, f"{len(wide)} code lines wider than {CODE_COLUMNS} characters:\n" + "\n".join(wide)
