"""driveline: the reproducible companion of a paper on smoothed gear backlash.

Paper: "Effect and feasibility analysis of the smoothening functions for
clearance-type nonlinearity in a practical driveline system". SI units
throughout (m, rad, N, N m, kg m^2, s); see each function's docstring.

The package is layered (the physics; the response of any solution; what the
solvers share; the solvers ``hbm``, ``ns`` and ``exact``, siblings; the
paper's studies; the book's figures, tables and report; the command line):
the layers and their modules are the table in ``book/design.md``, which
``tests/test_layers.py`` reads and checks every import against.
"""

__version__ = "0.3.0"

from . import (
                        claims,
                        continuation,
                        exact,
                        hbm,
                        linear,
                        ns,
                        parallel,
                        rattle,
                        report,
                        response,
                        studies,
                        systemfile,
                        tables,
)
from .assembly import AssembledSystem, Assembly, Clearance, Contact, Drag, Inertia, Load, Mesh, Shaft
from .paper import Driveline, paper_assembly
from .params import DrivelineParams, load_paper_table
from .paths import REPO_ROOT, results_path
from .smoothing import (
                        BACKLASH_MODELS,
                        Cubic,
                        ExactBacklash,
                        ForceLaw,
                        ModelI,
                        ModelII,
                        ModelIII,
                        OneSidedContact,
                        SmoothingModel,
)
from .system import (
                        ClearanceOscillator,
                        DuffingOscillator,
                        Excitation,
                        LinearSystem,
                        MechanicalSystem,
                        NonlinearElement,
                        Output,
                        System,
)

__all__ = [
    "__version__",
    "REPO_ROOT",
    "results_path",
    "DrivelineParams",
    "load_paper_table",
    "ForceLaw",
    "SmoothingModel",
    "BACKLASH_MODELS",
    "ExactBacklash",
    "ModelI",
    "ModelII",
    "ModelIII",
    "Cubic",
    "OneSidedContact",
    "Excitation",
    "NonlinearElement",
    "Output",
    "MechanicalSystem",
    "System",
    "Driveline",
    "paper_assembly",
    "ClearanceOscillator",
    "DuffingOscillator",
    "LinearSystem",
    "Assembly",
    "AssembledSystem",
    "Inertia",
    "Shaft",
    "Mesh",
    "Contact",
    "Clearance",
    "Drag",
    "Load",
    "response",
    "linear",
    "continuation",
    "hbm",
    "ns",
    "exact",
    "claims",
    "studies",
    "report",
    "tables",
    "systemfile",
    "rattle",
    "parallel",
]


def __getattr__(name: str):
    """``dl.plotting``, imported when first asked for (matplotlib is not needed to solve)."""
    if name == "plotting":
        import importlib

        return importlib.import_module(".plotting", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
