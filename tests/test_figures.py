"""Every drawing of the registry, on the committed results, passes the figure check.

The studies are expensive; a chapter's :class:`~driveline.studies.Study` is
rebuilt here from what its notebook committed (``data/results/<name>_<key>.csv``
and ``<name>_claims.csv``) and the settings its drawings read, derived from
those frames, from the study's defaults (the committed results are the
studies at their defaults: the parameters cells show them, tested) and from
the paper's parameters. Each drawing is called as its notebook calls it
(:data:`CALLS`) and handed to :func:`driveline.plotting.check.figure_problems`.

Timings are not committed (they belong to the machine); the effect chapter's
figure plots accuracy against the time of each sweep, so it is checked here
on ``tests/data/effect_timing.csv``, one build's timings kept as a test input
(the book test checks the figures on a build's own results too).
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any, Callable

import matplotlib.pyplot as plt
import pandas as pd
import pytest

from driveline import REPO_ROOT, plotting
from driveline.paper import Driveline
from driveline.params import DrivelineParams
from driveline.plotting.check import figure_problems
from driveline.studies import PROCEDURES, REGISTRY, Chapter, Study
from driveline.studies.feasibility_study import TABLE4_PROCEDURES

RESULTS = REPO_ROOT / "data" / "results"
TIMING = Path(__file__).parent / "data" / "effect_timing.csv"


def _defaults(fn: Callable) -> dict[str, Any]:
    return {k: p.default for k, p in inspect.signature(fn).parameters.items()
            if p.default is not inspect.Parameter.empty}


def _natural(procedures) -> list[str]:
    """The natural-stepping procedures without restarts (the band of the Table 4 panels)."""
    return [q.label for q in procedures if q.method == "natural" and not q.restart]


def _settings(c: Chapter, frames: dict[str, pd.DataFrame]) -> dict[str, Any]:
    """The settings the chapter's drawings read, derived (see the module's docstring)."""
    p = DrivelineParams.paper()
    d = _defaults(c.study)
    paper = {"b_m": p.b, "n": p.n, "eps2_m": p.eps2}
    if c.name == "fig03":
        return {"sigma_per_m": d["sigma"] if d["sigma"] is not None else p.sigma_g}
    if c.name == "fig04":
        return {"n_values": list(d["n_values"]), "eps2_m": d["eps2"]}
    if c.name == "fig05":
        return {"eps2_values_m": list(d["eps2_values"]), "n": d["n"] if d["n"] is not None else p.n}
    if c.name == "fig06":
        sigmas = [float(col[len("F_I_s"):-len("_N")]) for col in frames["full"] if col.startswith("F_I_s")]
        return {**paper, "sigmas_per_m": sigmas}
    if c.name in ("fig07", "fig13", "fig08"):
        return {**paper, "harmonics": d["harmonics"]}
    if c.name in ("fig09", "fig10", "fig11", "fig12"):
        unit = next((col[len("amp_ns_"):] for col in frames.get("spectrum", pd.DataFrame())
                     if col.startswith("amp_ns_")), None)
        return {**paper, "omega_bars": list(d["omega_bars"]), "unit": unit}
    if c.name == "table3":
        from driveline.studies import paper_table3

        return {"natural": _natural(PROCEDURES),
                "paper_table3": [[m, N, ok] for (m, N), ok in paper_table3().items()]}
    if c.name in ("table4", "fig14"):
        return {**paper, "natural": _natural(TABLE4_PROCEDURES)}
    if c.name == "why":
        m3 = Driveline(p).backlash
        return {**paper, "figure_harmonics": list(d["figure_harmonics"]), "B1_m": m3.B1, "B2_m": m3.B2}
    if c.name == "convergence":
        w = d["hbm_omega_bar"]
        return {**paper, "hbm_omega_bar": w,
                "contact_harmonic": float(Driveline(p).natural_frequencies(True)[-1] / (w * p.f_N))}
    return paper


class _Sweep:
    """A stand-in for a sweep object a drawing reads through ``to_frame()``."""

    def __init__(self, frame: pd.DataFrame) -> None:
        self.frame = frame

    def to_frame(self) -> pd.DataFrame:
        return self.frame


def _read(folder: Path, fname: str) -> pd.DataFrame:
    return pd.read_csv(folder / fname)


def committed_study(c: Chapter, folder: Path = RESULTS) -> Study:
    """The chapter's study as its notebook left it in ``folder`` (frames whose file is there)."""
    frames = {k: _read(folder, f"{c.name}_{k}.csv") for k in c.results if (folder / f"{c.name}_{k}.csv").exists()}
    if c.name == "effect" and "timing" not in frames and TIMING.exists():
        frames["timing"] = pd.read_csv(TIMING)
    objects = {}
    if c.name == "fig14":
        # the NS of the paper's working model drawn beneath: fig08's upward NS sweep on the same grid
        f8 = _read(folder, "fig08_sweep.csv")
        objects["ns"] = _Sweep(f8[(f8["method"] == "NS") & (f8["direction"] == "up")])
    claims = pd.read_csv(folder / f"{c.name}_claims.csv", keep_default_na=False)
    return Study(c.name, frames, claims, _settings(c, frames), objects)


def _calls(c: Chapter, drawing: str, study: Study, folder: Path) -> list[tuple[str, tuple, dict]]:
    """(what, args, kwargs) of each call of ``drawing`` in the chapter's notebook."""
    if drawing == "maps.rattle_map":
        points = [(0.825, 251.53, "Fig. 9a, 10a"), (1.0, 251.53, "Fig. 9b, 10b")]
        return [("paper_map", (study.frames["paper_map"],),
                 {"points": points, "title": "the paper's driveline (Model III, NS)"}),
                ("second_map", (study.frames["second_map"],),
                 {"x": "speed_rpm", "title": "two gear pairs: the idle pair (exact solver)"})]
    if drawing == "effect.exact_reference":
        f8 = _read(folder, "fig08_sweep.csv")
        ns_up = f8[f8["case"] == "NS up"].assign(case="NS, Model III (eps2 = 1e-5 mm)")
        return [("with the NS beneath", (study,), {"smoothed": ns_up})]
    return [("", (study,), {})]


CASES = [(c, d) for c in REGISTRY for d in c.drawings]


def check_chapter(c: Chapter, drawing: str, folder: Path = RESULTS) -> list[str]:
    """The figure check's findings for one drawing of a chapter, on the results in ``folder``."""
    study = committed_study(c, folder)
    fn = plotting.drawing(drawing)
    problems = []
    for what, args, kwargs in _calls(c, drawing, study, folder):
        fig = fn(*args, **kwargs)
        try:
            problems += [f"{drawing}{f' ({what})' if what else ''}: {p}" for p in figure_problems(fig)]
        finally:
            plt.close(fig)
    return problems


@pytest.mark.parametrize(("chapter", "drawing"), CASES, ids=[d for _, d in CASES])
def test_every_drawing_passes_the_figure_check(chapter, drawing):
    problems = check_chapter(chapter, drawing)
    assert not problems, "\n".join(problems)
