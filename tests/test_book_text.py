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
