"""driveline: the reproducible companion of a paper on smoothed gear backlash.

Paper: "Effect and feasibility analysis of the smoothening functions for
clearance-type nonlinearity in a practical driveline system". SI units
throughout (m, rad, N, N m, kg m^2, s); see each function's docstring.

Layers (imports go from a layer to the ones below it only):

* core: ``params``, ``smoothing``, ``_kernels``, ``system``, ``assembly``
  (systems from components; the paper's ``Driveline``), ``systemfile``;
* ``response``: any periodic solution -> time histories, statistics, tables;
* solvers: ``linear``, ``continuation``, ``hbm``, ``ns`` (siblings: neither
  imports the other);
* ``studies``: the paper's figures and tables, and their registry;
* repro: ``claims``, ``regression``, ``cache``, ``report``, ``cli``;
  ``plotting`` draws the studies' tables.
"""

from ._paths import REPO_ROOT, results_path
from .params import DrivelineParams, load_paper_table
from .smoothing import Cubic, ExactBacklash, ForceLaw, ModelI, ModelII, ModelIII, OneSidedContact, SmoothingModel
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
from .assembly import (
    AssembledSystem,
    Assembly,
    Clearance,
    Contact,
    Drag,
    Driveline,
    Inertia,
    Load,
    Mesh,
    Shaft,
)
from . import response, linear, continuation, hbm, ns, exact, spectra
from . import claims, studies, report, tables, systemfile, rattle, parallel

__version__ = "0.2.0"

__all__ = [
    "REPO_ROOT",
    "results_path",
    "DrivelineParams",
    "load_paper_table",
    "ForceLaw",
    "SmoothingModel",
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
]
