"""driveline: the reproducible companion of a paper on smoothed gear backlash.

Paper: "Effect and feasibility analysis of the smoothening functions for
clearance-type nonlinearity in a practical driveline system". SI units
throughout (m, rad, N, N m, kg m^2, s); see each function's docstring.
"""

from ._paths import REPO_ROOT, results_path
from .params import DrivelineParams, load_paper_table
from .smoothing import ExactBacklash, ModelI, ModelII, ModelIII, SmoothingModel
from . import claims, report, studies
from . import continuation, hbm, ns, spectra
from .system import (
    ClearanceOscillator,
    Driveline,
    DuffingOscillator,
    Excitation,
    LinearSystem,
    MechanicalSystem,
)

__version__ = "0.1.0"

__all__ = [
    "REPO_ROOT",
    "results_path",
    "DrivelineParams",
    "load_paper_table",
    "SmoothingModel",
    "ExactBacklash",
    "ModelI",
    "ModelII",
    "ModelIII",
    "Excitation",
    "MechanicalSystem",
    "Driveline",
    "ClearanceOscillator",
    "DuffingOscillator",
    "LinearSystem",
]
