"""The model chapter and Fig. 2b: the driveline's modes, damping readings and the exact backlash force."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..cache import cached
from ..claims import claims_frame, verdict
from ..paper import Driveline
from ..params import DrivelineParams
from ..smoothing import ExactBacklash
from ._base import Study, paper_params

__all__ = ["model_summary", "fig02_mesh_force", "reduced_tables"]


@cached
def model_summary(params: DrivelineParams | None = None) -> Study:
    """Natural frequencies, modal damping, the Eq. (3) residual, and the damping readings.

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    sys = Driveline(p)
    f_eng = sys.natural_frequencies(engaged=True)
    f_free = sys.natural_frequencies(engaged=False)
    z_eng = sys.modal_damping_ratios(engaged=True)
    z_free = sys.modal_damping_ratios(engaged=False)
    modes = pd.DataFrame(
        {
            "mode": [1, 2, 3],
            "f_engaged_Hz": f_eng,
            "zeta_engaged": z_eng,
            "f_free_Hz": f_free,
            "zeta_free": z_free,
        }
    )
    literal = [
        {"modes": "engaged", **sys.modal_damping_for(p.zeta, engaged=True)},
        {"modes": "free", **sys.modal_damping_for(p.zeta, engaged=False)},
    ]
    damping = pd.DataFrame(literal)
    f_N = float(f_eng[np.argmin(np.abs(f_eng - p.f_N))])
    rows = [
        verdict(
            "eq3_balance",
            p.eq3_residual(),
            note="residual T_m - (T_Di + T_Dve + T_Du R_iu/R_ou); it only accelerates the rigid body",
        ),
        verdict("omega_N", f_N, note="middle mode of the engaged reduced model"),
    ]
    return Study("model", {"modes": modes, "literal_damping": damping}, claims_frame(rows),
                 {"params": p})


@cached
def fig02_mesh_force(params: DrivelineParams | None = None, num: int = 801) -> Study:
    """The exact backlash force k_g delta(rho) of Eq. (4) over rho in [-2b, 2b].

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    num : int, optional
        Number of points of the curves; default ``801``.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    rho = np.linspace(-2 * p.b, 2 * p.b, num)
    F = p.k_g * ExactBacklash(b=p.b).delta(rho)
    return Study("fig02", {"force": pd.DataFrame({"rho_m": rho, "F_N": F})}, claims_frame([]),
                 {"b_m": p.b, "k_g_N_per_m": p.k_g})


def reduced_tables(system: Driveline) -> list[tuple[pd.DataFrame, str]]:
    """The reduced model's matrices and forces as captioned tables (the model chapter shows them).

    Parameters
    ----------
    system : Driveline
        The paper's driveline in relative coordinates.

    Returns
    -------
    list of (DataFrame, str)
        The mass matrix, the damping matrix and the generalised forces (mean and first harmonic's
        modulus), each with its caption (units).
    """
    names = list(system.dof_names)
    idx = pd.Index(names, name="reduced coordinate")
    forces = pd.DataFrame({"mean": system.excitation.mean,
                           "|first harmonic|": np.abs(system.excitation.harmonics[1])}, index=idx)
    return [(pd.DataFrame(system.M, index=idx, columns=names), "reduced mass matrix [kg m², kg m, kg]"),
            (pd.DataFrame(system.C, index=idx, columns=names),
             "reduced damping matrix (SI: N m s/rad, N s/m and their products)"),
            (forces, "reduced generalised forces [N m, N, N m]")]
