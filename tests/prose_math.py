"""Prose set as math: the rule the markdown test and the browser test share.

A formula holds *running words* when its TeX source, with the contents of
``\\text{}``, ``\\mathrm{}``, ``\\operatorname{}`` (and their kin, see
:data:`TEXT_COMMANDS`) and every command name (``\\varepsilon``) taken out,
still holds :data:`WORDS` or more words of three or more letters: a ``$``
pair that enclosed a sentence ("the mean power of the relative motion"), not
a formula. In the markdown, read by the book's own parser (MyST with the
extensions of ``book/_config.yml``), every ``$`` must also be paired: a text
that still holds one (outside code, not escaped as ``\\$``) is reported.
A ``$$`` on the line right after a line of text is no display formula for
that parser but two ``$``: the formula swallows the prose after it, which the
running-words rule then finds.
"""

from __future__ import annotations

import re

#: commands whose argument is text, not math
TEXT_COMMANDS = ("text", "mathrm", "operatorname", "textrm", "textit", "textbf", "mbox", "mathit", "mathbf",
                 "mathsf", "mathtt", "label", "tag")

#: a formula holds running words when this many words of three or more letters remain
WORDS = 3

_WORD = re.compile(r"[A-Za-z]{3,}")


def _strip_text_commands(tex: str) -> str:
    """``tex`` without the text commands and their (balanced) braced arguments."""
    out, i = [], 0
    pat = re.compile(r"\\(" + "|".join(TEXT_COMMANDS) + r")\*?\s*\{")
    while True:
        m = pat.search(tex, i)
        if not m:
            out.append(tex[i:])
            return "".join(out)
        out.append(tex[i:m.start()])
        depth, j = 1, m.end()
        while j < len(tex) and depth:
            depth += {"{": 1, "}": -1}.get(tex[j], 0)
            j += 1
        i = j


def running_words(tex: str) -> list[str]:
    """The words of three or more letters a formula's TeX source holds outside text commands."""
    bare = _strip_text_commands(tex)
    bare = re.sub(r"\\[A-Za-z]+", " ", bare)  # command names: \varepsilon, \frac, \max
    return _WORD.findall(bare)


def is_prose(tex: str) -> bool:
    """True when the formula holds running words (see the module's docstring)."""
    return len(running_words(tex)) >= WORDS


def _parser():
    """The book's markdown parser: MyST's, with the extensions of ``book/_config.yml``."""
    import yaml
    from markdown_it.renderer import RendererHTML
    from myst_parser.config.main import MdParserConfig
    from myst_parser.parsers.mdit import create_md_parser

    from driveline import REPO_ROOT

    cfg = yaml.safe_load((REPO_ROOT / "book" / "_config.yml").read_text())
    exts = set(cfg.get("parse", {}).get("myst_enable_extensions", []))
    return create_md_parser(MdParserConfig(enable_extensions=exts), RendererHTML)


_PARSER = None


def formulas(md: str) -> tuple[list[str], list[str]]:
    """The formulas of a markdown text as the book's parser reads them, and its unpaired ``$``.

    Parameters
    ----------
    md : str
        A markdown cell or page (MyST).

    Returns
    -------
    tuple of (list of str, list of str)
        The TeX sources of its formulas (display and inline), and one
        sentence per text that still holds a ``$`` (one the parser did not pair).
    """
    global _PARSER
    if _PARSER is None:
        _PARSER = _parser()
    found, problems = [], []

    def walk(tokens):
        for t in tokens:
            if t.type.startswith("math") or t.type == "amsmath":
                found.append(t.content)
            elif t.type == "text" and "$" in t.content:
                problems.append(f"an unpaired '$' in {' '.join(t.content.split())[:120]!r}")
            if t.children:
                walk(t.children)

    walk(_PARSER.parse(md.replace("\\$", "\ue000")))  # an escaped dollar is no delimiter
    return found, problems


def markdown_problems(md: str) -> list[str]:
    """Unpaired ``$`` and formulas holding running words in a markdown text, one sentence each."""
    found, problems = formulas(md)
    for tex in found:
        if is_prose(tex):
            words = running_words(tex)
            problems.append(f"prose set as math ({', '.join(words[:6])}{' ...' if len(words) > 6 else ''}): "
                            f"${' '.join(tex.split())[:160]}$")
    return problems
