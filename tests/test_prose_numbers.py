"""Every number a chapter's prose states comes from somewhere a reader can check.

A number in a chapter's Markdown is accepted when it is

* structural: a whole number up to 16 (N = 6-12, figure and section numbers);
* the paper's: a number of ``data/paper/*.toml`` (its parameters, tables, statements);
* a setting of the chapter: a literal of one of its code cells (the parameters), or a number of
  the settings its study wrote (``data/results/<chapter>_settings.json``, procedure labels included),
  in SI or in mm, um, 1/mm or per cent;
* a number of the chapter's claims table (``<chapter>_claims.csv``: what the chapter shows below
  its findings); or
* checked here: :data:`CHECKED` recomputes it from the library or from the chapter's results, and
  the test fails when the prose no longer says what they give.

Measured numbers belong in the findings cells the library formats from the tables; prose that
states one must be listed in :data:`CHECKED` with the computation that gives it.
"""

from __future__ import annotations

import json
import math
import re
from typing import Callable

import numpy as np
import pandas as pd
import pytest

from driveline.paths import DATA_DIR, REPO_ROOT
from driveline.studies.registry import REGISTRY

BOOK = REPO_ROOT / "book"
RESULTS = DATA_DIR / "results"
NUM = re.compile(r"(?<![\w.\-])(\d+(?:\.\d+)?(?:e[-+]?\d+)?)(?![\w]|\.\d)")
#: the unit scales under which a setting (SI) may be stated: m, mm, um, 1/mm, per cent
SCALES = (1.0, 1e3, 1e6, 1e-3, 100.0)


def _prose(markdown: str) -> str:
    """The running text of a Markdown cell: no code, roles, links, headings, indices or exponents."""
    md = re.sub(r"```.*?```", " ", markdown, flags=re.S)
    md = re.sub(r"\{[a-z:-]+\}`[^`]*`", " ", md)
    md = re.sub(r"`[^`]*`", " ", md)
    md = re.sub(r"\]\([^)]*\)", "]", md)
    md = re.sub(r"^#.*$", " ", md, flags=re.M)
    md = re.sub(r"\\(?:mathrm|text|operatorname|label)\{[^}]*\}", " ", md)
    md = re.sub(r"(?:_|\^)(?:\{[^}]*\}|-?\d)", " ", md)
    return md


def numbers_of_prose(markdown: str) -> list[str]:
    """The numeric tokens of a Markdown cell's running text, as written."""
    return NUM.findall(_prose(markdown))


def _numbers(text: str) -> set[float]:
    return {float(t) for t in NUM.findall(text)}


def _shown_as(token: str, value: float) -> bool:
    """Whether ``value`` (in some unit scale) is ``token`` at the token's precision."""
    x = float(token)
    for s in SCALES:
        w = value * s
        if not math.isfinite(w):
            continue
        if math.isclose(w, x, rel_tol=1e-9, abs_tol=0.0):
            return True
        if "e" not in token and "." in token:
            digits = len(token.split(".")[1])
            if round(w, digits) == x:
                return True
    return False


def _paper_numbers() -> set[float]:
    out: set[float] = set()
    for f in (DATA_DIR / "paper").glob("*.toml"):
        out |= _numbers(f.read_text())
    return out


def _paper(name: str) -> float:
    from driveline import DrivelineParams

    return float(getattr(DrivelineParams.paper(), name))


def _engaged_mode(i: int) -> float:
    import driveline as dl

    return float(dl.Driveline(dl.DrivelineParams.paper()).natural_frequencies(True)[i])


def _damping(i: int) -> float:
    import driveline as dl

    return float(dl.Driveline(dl.DrivelineParams.paper()).modal_damping_ratios(True)[i])


#: (chapter, token) -> the computation the prose's number states
CHECKED: dict[tuple[str, str], Callable[[], float]] = {
    # the mean mesh force carries the unloaded gear's drag: T_Du / R_ou [N]
    ("model", "56.2"): lambda: _paper("T_Du") / _paper("R_ou"),
    ("fig13_eps2_effect", "56"): lambda: round(_paper("T_Du") / _paper("R_ou")),
    # the paper's eps2 = 1e-5 read in metres: (n - 1) eps2 [mm]
    ("model", "0.19"): lambda: (_paper("n") - 1) * 1e-5 * 1e3,
    # Model III's eps1 = (n - 1) eps2 at the paper's eps2 [um]
    ("fig06_model_comparison", "0.19"): lambda: (_paper("n") - 1) * _paper("eps2") * 1e6,
    # the mesh stiffness k_g = 2.7 x 10^8 N/m
    ("fig02_mesh_force", "2.7"): lambda: _paper("k_g") / 1e8,
    # the slowest mode of the engaged driveline [Hz] and its damping ratio [%]
    ("ns_method", "11.7"): lambda: _engaged_mode(0),
    ("ns_method", "1.2"): lambda: 100 * _damping(0),
    # Model III's limit b / (2 (n - 1)) for the paper's n [mm], and the cusps' start fraction
    ("table4_min_eps2", "2.63e-3"): lambda: float(f"{_model3_limit() * 1e3:.3g}"),
    ("table4_min_eps2", "0.7"): lambda: _default("driveline.studies.cusps", "fold_curves", "start_fraction"),
    # the NS grid of the paper: 101 frequencies
    ("exact_reference", "101"): lambda: _grid_points(),
    ("effect_of_smoothing", "101"): lambda: _grid_points(),
    # the book's default NS step: RK4 steps per period of the contact mode
    ("effect_of_smoothing", "48"): lambda: _default("driveline.ns", "default_steps", "points_per_mode"),
}


def _model3_limit() -> float:
    from driveline.smoothing import ModelIII

    return float(ModelIII.eps2_limit(_paper("b"), int(_paper("n"))))


def _default(module: str, function: str, parameter: str) -> float:
    import importlib
    import inspect

    fn = getattr(importlib.import_module(module), function)
    fn = getattr(fn, "uncached", fn)
    return float(inspect.signature(fn).parameters[parameter].default)


def _grid_points() -> float:
    from driveline.studies import effect

    return float(len(effect.GRID))


def _chapters():
    return [c for c in (REGISTRY.values() if isinstance(REGISTRY, dict) else REGISTRY)
            if (BOOK / f"{c.notebook}.ipynb").exists()]


def _allowed(ch) -> tuple[set[float], list[float]]:
    cells = json.loads((BOOK / f"{ch.notebook}.ipynb").read_text())["cells"]
    exact: set[float] = _paper_numbers()
    scaled: list[float] = []
    for c in cells:
        if c["cell_type"] == "code":
            scaled += list(_numbers("".join(c["source"])))
    sfile = RESULTS / f"{ch.name}_settings.json"
    if sfile.exists():
        scaled += list(_numbers(sfile.read_text()))
    cfile = RESULTS / f"{ch.name}_claims.csv"
    if cfile.exists():
        claims = pd.read_csv(cfile, keep_default_na=False)
        for col in ("paper", "ours", "note", "tolerance"):
            if col in claims:
                exact |= _numbers(" ".join(claims[col].astype(str)))
    return exact, scaled


def unexplained(ch) -> list[str]:
    """The numbers of a chapter's prose that nothing accounts for (see the module docstring)."""
    exact, scaled = _allowed(ch)
    cells = json.loads((BOOK / f"{ch.notebook}.ipynb").read_text())["cells"]
    bad = []
    for c in cells:
        if c["cell_type"] != "markdown":
            continue
        for t in numbers_of_prose("".join(c["source"])):
            x = float(t)
            if x == int(x) and x <= 16 and "e" not in t:
                continue
            if (ch.notebook, t) in CHECKED:
                continue
            if any(_shown_as(t, v) for v in exact) or any(_shown_as(t, v) for v in scaled):
                continue
            bad.append(t)
    return bad


@pytest.mark.parametrize("ch", _chapters(), ids=lambda c: c.name)
def test_every_number_of_a_chapter_s_prose_is_accounted_for(ch):
    bad = unexplained(ch)
    assert not bad, (f"{ch.notebook}.ipynb states numbers that neither the paper, the chapter's settings nor "
                     f"its claims table hold, and that CHECKED does not recompute: {bad}; format them from "
                     "the tables in a findings cell, or add the computation to CHECKED")


@pytest.mark.parametrize("key", sorted(CHECKED), ids=lambda k: f"{k[0]}:{k[1]}")
def test_each_checked_number_is_what_its_computation_gives(key):
    notebook, token = key
    cells = json.loads((BOOK / f"{notebook}.ipynb").read_text())["cells"]
    prose = [t for c in cells if c["cell_type"] == "markdown" for t in numbers_of_prose("".join(c["source"]))]
    assert token in prose, f"{notebook}.ipynb no longer states {token}: remove it from CHECKED"
    value = CHECKED[key]()
    assert np.isfinite(value) and _shown_as(token, value) or float(token) == value, \
        f"{notebook}.ipynb states {token}, the computation gives {value:.6g}"


def test_the_prose_scan_reads_numbers_as_a_reader_does():
    md = ("At 0.855 and 1e-3 mm, N = 12, eps2 $10^{-5}$, $B_1$, `code 99`, {doc}`fig14`, "
          "[a](x/123.csv), a 2.7$\\times10^8$ N/m jump.\n# Heading 77")
    assert numbers_of_prose(md) == ["0.855", "1e-3", "12", "10", "2.7"]
    assert _shown_as("0.86", 0.8597) and _shown_as("1.5", 1.5e-3) and not _shown_as("0.86", 0.8549)
