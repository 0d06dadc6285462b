"""Every drawing of the registry, on the committed results, passes the figure check.

The studies are expensive; a chapter's :class:`~driveline.studies.Study` is
read back here from what its notebook wrote (``data/results/<name>_<key>.csv``,
``<name>_claims.csv`` and the settings in ``<name>_settings.json``:
:func:`driveline.studies.read_study`). Each drawing is called as its notebook
calls it (:func:`_calls`) and handed to
:func:`driveline.plotting.check.figure_problems`.

"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd
import pytest

from driveline import REPO_ROOT, plotting
from driveline.plotting.check import figure_problems
from driveline.studies import REGISTRY, Chapter, Study, read_study

RESULTS = REPO_ROOT / "data" / "results"


class _Sweep:
    """A stand-in for a sweep object a drawing reads through ``to_frame()``."""

    def __init__(self, frame: pd.DataFrame) -> None:
        self.frame = frame

    def to_frame(self) -> pd.DataFrame:
        return self.frame


def _read(folder: Path, fname: str) -> pd.DataFrame:
    return pd.read_csv(folder / fname)


def committed_study(c: Chapter, folder: Path = RESULTS) -> Study:
    """The chapter's study as its notebook left it in ``folder``: frames, claims and settings
    (:func:`driveline.studies.read_study`), with the solver objects a drawing reads stood in for."""
    study = read_study(c.name, c.results, folder)
    if c.name == "fig14":
        # the NS of the paper's working model drawn beneath: fig08's upward NS sweep on the same grid
        f8 = _read(folder, "fig08_sweep.csv")
        study.objects["ns"] = _Sweep(f8[(f8["method"] == "NS") & (f8["direction"] == "up")])
    return study


def _calls(c: Chapter, drawing: str, study: Study, folder: Path) -> list[tuple[str, tuple, dict]]:
    """(what, args, kwargs) of each call of ``drawing`` in the chapter's notebook."""
    if drawing == "maps.rattle_map":
        points = [(0.825, 251.53, "Fig. 9a, 10a"), (1.0, 251.53, "Fig. 9b, 10b")]
        st = study.settings
        return [("paper_map", (study.frames["paper_map"],),
                 {"points": points, "title": "the paper's driveline (Model III, NS)",
                  "load": st.get("paper_map_load"), "order": st.get("paper_map_order")}),
                ("second_map", (study.frames["second_map"],),
                 {"x": "speed_rpm", "title": "two gear pairs: the idle pair (exact solver)",
                  "load": st.get("second_map_load"), "order": st.get("second_map_order")})]
    if drawing == "effect.exact_reference":
        from driveline.studies import Study, effect

        f8 = Study("fig08", {"sweep": _read(folder, "fig08_sweep.csv")}, pd.DataFrame(), {})
        return [("with the NS beneath", (study,), {"smoothed": effect.paper_ns_sweep(f8)})]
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



#: the unsmoothed chapter's times [s] in the build whose cost panel failed the check (a decade's label at
#: the top of the log axis touched the panel's title): (model, N, seconds); the exact branch has no N
UNSMOOTHED_TIMES = [("unsmoothed", 6, 5.81), ("unsmoothed", 8, 5.98), ("unsmoothed", 10, 8.01),
                    ("unsmoothed", 12, 9.17), ("unsmoothed", 16, 15.3), ("unsmoothed", 24, 59.8),
                    ("Model III", 8, 1.30), ("Model III", 10, 2.53), ("Model III", 12, 4.75), ("exact", None, 85.8)]


def _with_times(name: str, study: Study, factor: float) -> Study:
    """The committed study with measured times: the unsmoothed chapter's of that build, or the effect
    chapter's committed cost table, each scaled by ``factor`` (another machine)."""
    if name == "unsmoothed":
        study.frames["timing"] = pd.DataFrame([{"model": m, "harmonics": N, "seconds": t * factor}
                                               for m, N, t in UNSMOOTHED_TIMES])
    else:
        cost = study.frames["cost"].copy()
        cost["seconds"] = cost["seconds"] * factor
        study.frames["cost"] = cost
    return study


@pytest.mark.parametrize("factor", [0.3, 1.0, 1.17, 11.7])
@pytest.mark.parametrize(("name", "drawing"), [("unsmoothed", "unsmoothed.hbm_without_smoothing"),
                                               ("effect", "effect.smoothing_effect")],
                         ids=["unsmoothed", "effect"])
def test_a_drawing_of_measured_times_passes_the_check_whatever_the_machine(name, drawing, factor):
    """The times are this build's machine's, and they move the axes' ticks: the drawings that plot them
    must pass the check with another machine's (the times scaled)."""
    c = next(ch for ch in REGISTRY if ch.name == name)
    assert drawing in c.drawings
    fig = plotting.drawing(drawing)(_with_times(name, committed_study(c), factor))
    try:
        problems = figure_problems(fig)
    finally:
        plt.close(fig)
    assert not problems, "\n".join(problems)
