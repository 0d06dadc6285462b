"""The book's figures: one module per module of :mod:`driveline.studies`, with the same names.

==========================  ==============================================================
module                      drawings (each named as the study it draws)
==========================  ==============================================================
``model``                   ``fig02_mesh_force``
``smoothing``               ``fig03_unit_steps``, ``fig04_model3_order``, ``fig05_model3_eps2``,
                            ``fig06_model_comparison``
``hbm_sweeps``              ``fig07_model_sweeps``, ``fig13_eps2_effect``
``hbm_vs_ns``               ``fig08_hbm_vs_ns``, ``fig09_time_histories``, ``fig10_mesh_force``,
                            ``fig11_spectra_delta2``, ``fig12_spectra_force``, ``ns_accuracy``
``feasibility_study``       ``table3_feasibility``, ``table3_sigma``, ``table4_min_eps2``,
                            ``fig14_eps2_accuracy``
``mechanism``               ``why_hbm_fails``
``stops``                   none yet (the stop-mechanism tests are tables)
``cusps``                   none (the fold cusps are tables of the Table 4 chapter)
``effect``                  ``exact_reference``, ``smoothing_convergence``, ``smoothing_effect``
``unsmoothed``              ``hbm_without_smoothing``
``maps``                    ``rattle_map`` (of a map's table: the book and the command line)
==========================  ==============================================================

Plotting never computes and reads nothing: a drawing takes a study (or a
table) and draws it. The registry (:data:`driveline.studies.REGISTRY`) names
each chapter's drawings beside its study; :func:`drawing` resolves such a
name. The style and the page fitting are in ``driveline.plotting._style``. One's own sweep (any
solver's table, any system) is drawn by :func:`sweep_response`, which no chapter uses.
"""

from __future__ import annotations

from typing import Callable

from . import (
    cusps,
    effect,
    feasibility_study,
    hbm_sweeps,
    hbm_vs_ns,
    maps,
    mechanism,
    model,
    smoothing,
    stops,
    unsmoothed,
)
from ._style import (
    DPI,
    MM,
    PAGE_WIDTH,
    fit_page,
    for_the_page,
    show_claims,
    use_book_style,
)
from .effect import exact_reference, smoothing_convergence, smoothing_effect
from .feasibility_study import (
    fig14_eps2_accuracy,
    table3_feasibility,
    table3_sigma,
    table4_min_eps2,
)
from .hbm_sweeps import fig07_model_sweeps, fig13_eps2_effect
from .hbm_vs_ns import (
    fig08_hbm_vs_ns,
    fig09_time_histories,
    fig10_mesh_force,
    fig11_spectra_delta2,
    fig12_spectra_force,
    ns_accuracy,
)
from .maps import rattle_map
from .mechanism import why_hbm_fails
from .model import fig02_mesh_force
from .smoothing import (
    fig03_unit_steps,
    fig04_model3_order,
    fig05_model3_eps2,
    fig06_model_comparison,
)
from .sweep import sweep_response
from .unsmoothed import hbm_without_smoothing

#: the drawing modules, in the order of the studies
MODULES = (model, smoothing, hbm_sweeps, hbm_vs_ns, feasibility_study, mechanism, stops, cusps, effect, unsmoothed,
           maps)

__all__ = ["DPI", "MM", "PAGE_WIDTH", "MODULES", "drawing", "fit_page", "for_the_page", "show_claims",
           "use_book_style",
           # the drawings (every name of the modules' __all__; tests/test_plotting.py checks)
           "fig02_mesh_force", "fig03_unit_steps", "fig04_model3_order", "fig05_model3_eps2", "fig06_model_comparison", "fig07_model_sweeps", "fig13_eps2_effect", "fig08_hbm_vs_ns", "fig09_time_histories", "fig10_mesh_force", "fig11_spectra_delta2", "fig12_spectra_force", "ns_accuracy", "table3_feasibility", "table3_sigma", "table4_min_eps2", "fig14_eps2_accuracy", "why_hbm_fails", "exact_reference", "smoothing_convergence", "smoothing_effect", "hbm_without_smoothing", "rattle_map",
           # one's own sweep (not a chapter's drawing)
           "sweep_response"]


def drawing(name: str) -> Callable:
    """The drawing function of a registry name such as ``"hbm_sweeps.fig07_model_sweeps"``.

    Parameters
    ----------
    name : str
        ``"<module>.<drawing>"``, as the registry names it.

    Returns
    -------
    Callable
        The drawing function of a registry name such as ``"hbm_sweeps.fig07_model_sweeps"``.
    """
    mod, _, fn = name.partition(".")
    known = {m.__name__.rsplit(".", 1)[-1]: m for m in MODULES}
    if mod not in known or fn not in known[mod].__all__:
        raise ValueError("name must be '<module>.<drawing>' of driveline.plotting ("
                         + ", ".join(f"{k}.{f}" for k, m in known.items() for f in m.__all__) + f"), got {name!r}")
    return getattr(known[mod], fn)
