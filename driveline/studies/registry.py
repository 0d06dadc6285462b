"""The one registry of the book's chapters: study, notebook, results files, tests.

``python -m driveline list``, the reproduction report's chapter links and
the README's table are all generated from :data:`REGISTRY` (a test fails when
the README differs from :func:`markdown_table`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import pandas as pd

from . import effect, feasibility_study, hbm_sweeps, hbm_vs_ns, maps, mechanism, model, smoothing, unsmoothed
from ._base import Study

__all__ = ["Chapter", "REGISTRY", "chapter", "chapters", "frame", "markdown_table"]


@dataclass(frozen=True)
class Chapter:
    """One chapter of the book.

    Attributes
    ----------
    name : str
        Short name: the CLI's argument and the prefix of its results files.
    paper : str
        What of the paper it reproduces ("Fig. 7").
    title : str
        The chapter in a few words.
    part : str
        Book part (``driveline.studies.<part>`` holds the study).
    notebook : str
        File stem in ``book/``.
    study : callable
        The library function that computes it (returns a :class:`~driveline.studies.Study`).
    results : tuple of str
        The keys of the frames it writes (``data/results/<name>_<key>.csv``;
        ``claims`` is always written too).
    tests : tuple of str
        The test modules that check it.
    drawings : tuple of str
        Its figures: names ``"<module>.<function>"`` of :mod:`driveline.plotting`
        (the module named as the study's, the function as the study or the
        figure), resolved by :func:`driveline.plotting.drawing`.
    """

    name: str
    paper: str
    title: str
    part: str
    notebook: str
    study: Callable[..., Study]
    results: tuple[str, ...]
    tests: tuple[str, ...]
    drawings: tuple[str, ...] = ()

    @property
    def function(self) -> str:
        return f"studies.{self.study.__name__}"

    @property
    def result_files(self) -> list[str]:
        return [f"{self.name}_{k}.csv" for k in (*self.results, "claims")]


REGISTRY: tuple[Chapter, ...] = (
    Chapter("model", "Eq. (1), Tables 1-2, Eq. (3), 47.6 Hz", "the model and its readings", "model",
            "model", model.model_summary, ("modes", "literal_damping"),
            ("tests/test_params.py", "tests/test_system.py"),
            drawings=()),
    Chapter("fig02", "Fig. 2b", "the expected mesh force", "model", "fig02_mesh_force",
            model.fig02_mesh_force, ("force",), ("tests/test_smoothing.py",),
            drawings=("model.fig02_mesh_force",)),
    Chapter("fig03", "Fig. 3", "the two smoothed unit steps", "smoothing", "fig03_unit_steps",
            smoothing.fig03_unit_steps, ("curves", "steepness"), ("tests/test_smoothing.py",),
            drawings=("smoothing.fig03_unit_steps",)),
    Chapter("fig04", "Fig. 4", "Model III against its order n", "smoothing", "fig04_model3_order",
            smoothing.fig04_model3_order, ("curves", "eps1"), ("tests/test_smoothing.py",),
            drawings=("smoothing.fig04_model3_order",)),
    Chapter("fig05", "Fig. 5", "Model III against eps2", "smoothing", "fig05_model3_eps2",
            smoothing.fig05_model3_eps2, ("curves", "eps1"), ("tests/test_smoothing.py",),
            drawings=("smoothing.fig05_model3_eps2",)),
    Chapter("fig06", "Fig. 6", "Models I, II and III compared", "smoothing", "fig06_model_comparison",
            smoothing.fig06_model_comparison, ("full", "left", "right", "overshoot"),
            ("tests/test_smoothing.py",),
            drawings=("smoothing.fig06_model_comparison",)),
    Chapter("fig07", "Fig. 7", "the three models under harmonic balance", "hbm_sweeps", "fig07_hbm_models",
            hbm_sweeps.fig07_model_sweeps, ("sweep", "failures"), ("tests/test_hbm.py", "tests/test_studies.py"),
            drawings=("hbm_sweeps.fig07_model_sweeps",)),
    Chapter("fig13", "Fig. 13", "the effect of eps2", "hbm_sweeps", "fig13_eps2_effect",
            hbm_sweeps.fig13_eps2_effect, ("sweep", "contact_loss"), ("tests/test_hbm.py", "tests/test_studies.py"),
            drawings=("hbm_sweeps.fig13_eps2_effect",)),
    Chapter("ns_accuracy", "NS accuracy (step refinement)", "the numerical simulation", "hbm_vs_ns",
            "ns_method", hbm_vs_ns.ns_accuracy, ("refinement",), ("tests/test_ns.py",),
            drawings=("hbm_vs_ns.ns_accuracy",)),
    Chapter("fig08", "Fig. 8", "harmonic balance against numerical simulation", "hbm_vs_ns",
            "fig08_hbm_vs_ns", hbm_vs_ns.fig08_hbm_vs_ns, ("sweep", "timing", "failures"),
            ("tests/test_ns.py", "tests/test_studies.py"),
            drawings=("hbm_vs_ns.fig08_hbm_vs_ns",)),
    Chapter("fig09", "Fig. 9", "relative displacements in time", "hbm_vs_ns", "fig09_time_histories",
            hbm_vs_ns.fig09_time_histories, ("time",), ("tests/test_ns.py",),
            drawings=("hbm_vs_ns.fig09_time_histories",)),
    Chapter("fig10", "Fig. 10", "the mesh force in time", "hbm_vs_ns", "fig10_mesh_force",
            hbm_vs_ns.fig10_mesh_force, ("time", "peaks"), ("tests/test_ns.py",),
            drawings=("hbm_vs_ns.fig10_mesh_force",)),
    Chapter("fig11", "Fig. 11", "spectra of delta2", "hbm_vs_ns", "fig11_spectra_delta2",
            hbm_vs_ns.fig11_spectra_delta2, ("spectrum",), ("tests/test_ns.py", "tests/test_studies.py"),
            drawings=("hbm_vs_ns.fig11_spectra_delta2",)),
    Chapter("fig12", "Fig. 12", "spectra of the mesh force", "hbm_vs_ns", "fig12_spectra_force",
            hbm_vs_ns.fig12_spectra_force, ("spectrum",), ("tests/test_ns.py", "tests/test_studies.py"),
            drawings=("hbm_vs_ns.fig12_spectra_force",)),
    Chapter("table3", "Table 3", "which models let the harmonic balance converge, under which procedure",
            "feasibility_study", "table3_feasibility", feasibility_study.table3_feasibility,
            ("map", "pattern", "timing"), ("tests/test_studies.py", "tests/test_feasibility.py"),
            drawings=("feasibility_study.table3_feasibility", "feasibility_study.table3_sigma")),
    Chapter("table4", "Table 4", "the smallest feasible eps2, by bisection, per procedure; where the thresholds "
            "come from", "feasibility_study", "table4_min_eps2", feasibility_study.table4_min_eps2,
            ("bisection", "min_eps2", "timing", "cusps", "fold_curves", "stops_below", "threshold_vs_step",
             "offset_order"),
            ("tests/test_studies.py", "tests/test_feasibility.py", "tests/test_table4_mechanism.py",
             "tests/test_folds.py"),
            drawings=("feasibility_study.table4_min_eps2",)),
    Chapter("fig14", "Fig. 14", "the cost of a larger eps2", "feasibility_study", "fig14_eps2_accuracy",
            feasibility_study.fig14_eps2_accuracy, ("sweep", "accuracy", "min_eps2"),
            ("tests/test_studies.py", "tests/test_feasibility.py"),
            drawings=("feasibility_study.fig14_eps2_accuracy",)),
    Chapter("why", "Sect. 5, the open question", "why the harmonic balance fails", "mechanism",
            "why_hbm_fails", mechanism.why_hbm_fails,
            ("folds", "crossing_changes", "bifurcations", "grazing", "sheets", "failures", "events", "reversal",
             "sweep", "at_fold", "stops",
             "stop_summary", "hill_check", "hill_refinement", "exact_folds", "timing"),
            ("tests/test_feasibility.py", "tests/test_mechanism.py", "tests/test_hill.py"),
            drawings=("mechanism.why_hbm_fails",)),
    Chapter("exact", "beyond the paper: Eq. (4) unsmoothed", "the backlash solved exactly", "effect",
            "exact_reference", effect.exact_reference, ("sweep", "check", "timing", "uniqueness"),
            ("tests/test_exact.py", "tests/test_effect.py", "tests/test_uniqueness.py"),
            drawings=("effect.exact_reference",)),
    Chapter("convergence", "beyond the paper: eps2 -> 0, sigma_g -> infinity, N -> infinity",
            "the smoothed models converging to the exact solution", "effect", "smoothing_convergence",
            effect.smoothing_convergence, ("ns", "orders"), ("tests/test_effect.py",),
            drawings=("effect.smoothing_convergence",)),
    Chapter("effect", "beyond the paper: the paper's title question", "what each smoothing costs",
            "effect", "effect_of_smoothing", effect.smoothing_effect, ("accuracy", "profiles", "truncation", "timing", "cost"),
            ("tests/test_effect.py",),
            drawings=("effect.smoothing_effect",)),
    Chapter("unsmoothed", "beyond the paper: Sect. 5, an analytical formulation for HBM",
            "harmonic balance without smoothing", "unsmoothed", "hbm_without_smoothing",
            unsmoothed.hbm_without_smoothing,
            ("sweep", "summary", "exact_events", "exact_folds", "folds", "origins", "points", "accuracy", "window",
             "timing"), ("tests/test_hbm_exact.py", "tests/test_exact_branch.py", "tests/test_unsmoothed.py"),
            drawings=("unsmoothed.hbm_without_smoothing",)),
    Chapter("rattle", "beyond the paper: your own driveline", "rattle maps from system files", "maps",
            "rattle_maps", maps.rattle_maps, ("paper_map", "second_map", "timing"),
            ("tests/test_rattle.py", "tests/test_assembly.py", "tests/test_systemfile.py"),
            drawings=("maps.rattle_map",)),
)


def chapter(name: str) -> Chapter:
    """The chapter of a name such as ``"fig07"`` (``ValueError`` listing the valid names).

    Parameters
    ----------
    name : str
        The chapter's short name, such as ``"fig07"``.

    Returns
    -------
    Chapter
        The chapter of a name such as ``"fig07"`` (``ValueError`` listing the valid names).
    """
    for c in REGISTRY:
        if c.name == name:
            return c
    raise ValueError(f"name must be one of {', '.join(c.name for c in REGISTRY)}, got {name!r}")


def chapters(names: Sequence[str] | None = None) -> list[Chapter]:
    """The chapters of some names, in the order given (default every chapter, in the book's order).

    Parameters
    ----------
    names : sequence of str, optional
        Short names such as ``"fig07"``.

    Returns
    -------
    list of Chapter
        One per name.

    Raises
    ------
    ValueError
        For a name that is not a chapter's (the message lists them all).
    """
    if names is None:
        return list(REGISTRY)
    known = {c.name: c for c in REGISTRY}
    bad = [n for n in names if n not in known]
    if bad:
        raise ValueError(f"chapters must be chapter names ({', '.join(known)}), got {bad}")
    return [known[n] for n in names]


def frame() -> pd.DataFrame:
    """The registry as a table: name, paper, notebook, library, results, tests.

    Returns
    -------
    DataFrame
        The registry as a table: name, paper, notebook, library, results, tests.
    """
    return pd.DataFrame([{"name": c.name, "paper": c.paper, "notebook": f"book/{c.notebook}.ipynb",
                          "library": c.function, "results": f"data/results/{c.name}_*.csv",
                          "tests": ", ".join(c.tests)} for c in REGISTRY])


def markdown_table() -> str:
    """The README's table of where each figure comes from.

    Returns
    -------
    str
        The README's table of where each figure comes from.
    """
    lines = ["| paper | notebook | library | results (`data/results/`) | tests |", "|---|---|---|---|---|"]
    for c in REGISTRY:
        tests = ", ".join(f"`{t}`" for t in c.tests)
        lines.append(f"| {c.paper} | `book/{c.notebook}.ipynb` | `{c.function}` | `{c.name}_*.csv` | {tests} |")
    return "\n".join(lines)
