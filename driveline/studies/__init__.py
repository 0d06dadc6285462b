"""The paper's figures and tables as functions that return tables, one module per book part.

=====================  ======================================================
module                 chapters
=====================  ======================================================
``model``              the model and its readings; Fig. 2b
``smoothing``          Figs 3-6: the smoothing functions
``hbm_sweeps``         Figs 7 and 13: harmonic balance sweeps
``hbm_vs_ns``          Figs 8-12 and the NS accuracy: HBM against NS
``feasibility_study``  Tables 3 and 4, Fig. 14: when the HBM converges, under which procedure, and
                       where Table 4's thresholds come from
``mechanism``          why it fails: every stop of natural stepping put to separating tests, the
                       stability changes classified, Hill against the monodromy
``stops``              (no chapter of its own) the separating tests of a stop, used by the two above
``cusps``              (no chapter of its own) the fold curves of Model III in eps2, for Table 4
``effect``             beyond the paper: the backlash solved exactly, and what each smoothing costs
``unsmoothed``         beyond the paper: harmonic balance without smoothing, against the exact branch
``maps``               beyond the paper: rattle maps of the paper's driveline and of one from a file
=====================  ======================================================

Each study returns a :class:`~driveline.studies.Study`: named DataFrames (the numbers behind
the figure), a "paper vs this book" claims table, and the settings it used.
The notebooks call one study, :meth:`Study.write` its numbers to
``data/results/``, and hand it to :mod:`driveline.plotting`. The tests call
the same functions, so what the book shows is what is tested.
:data:`REGISTRY` lists every chapter once.

Units in every frame: SI; new tables carry the unit in the column name
(``rho_m``, ``F_N``), sweep tables in ``attrs["units"]``.
"""

from ._base import BranchGap, Study, branch_gap, branch_values, crossings, impact_bands, read_study
from .cusps import fold_curves, fold_cusps
from .effect import SETTINGS, exact_reference, observed_order, smoothing_convergence, smoothing_effect
from .feasibility_study import (
    BASE,
    MODELS,
    PROCEDURES,
    Procedure,
    eps2_bisection,
    feasibility,
    fig14_eps2_accuracy,
    paper_table3,
    paper_table4,
    procedure_map,
    table3_feasibility,
    table4_min_eps2,
)
from .hbm_sweeps import comparison_grid, contact_loss_eps2, fig07_model_sweeps, fig13_eps2_effect
from .hbm_vs_ns import (
    fig08_hbm_vs_ns,
    fig09_time_histories,
    fig10_mesh_force,
    fig11_spectra_delta2,
    fig12_spectra_force,
    ns_accuracy,
    operating_points,
)
from .maps import rattle_maps
from .mechanism import failure_diagnosis, why_hbm_fails
from .model import fig02_mesh_force, model_summary
from .registry import REGISTRY, Chapter, chapter
from .smoothing import fig03_unit_steps, fig04_model3_order, fig05_model3_eps2, fig06_model_comparison
from .unsmoothed import fold_origins, hbm_without_smoothing

__all__ = [
    "Study", "read_study", "BranchGap", "branch_gap", "branch_values", "crossings", "impact_bands",
    "REGISTRY", "Chapter", "chapter",
    "model_summary", "fig02_mesh_force",
    "fig03_unit_steps", "fig04_model3_order", "fig05_model3_eps2", "fig06_model_comparison",
    "fig07_model_sweeps", "fig13_eps2_effect", "contact_loss_eps2", "comparison_grid",
    "fig08_hbm_vs_ns", "operating_points", "fig09_time_histories", "fig10_mesh_force",
    "fig11_spectra_delta2", "fig12_spectra_force", "ns_accuracy",
    "MODELS", "Procedure", "BASE", "PROCEDURES", "feasibility", "procedure_map", "eps2_bisection",
    "paper_table3", "paper_table4", "table3_feasibility", "table4_min_eps2", "fig14_eps2_accuracy",
    "failure_diagnosis", "why_hbm_fails",
    "exact_reference", "smoothing_convergence", "smoothing_effect", "SETTINGS", "observed_order",
    "rattle_maps", "hbm_without_smoothing", "fold_origins", "fold_curves", "fold_cusps",
]
