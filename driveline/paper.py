"""The paper's driveline (Eq. 1, Tables 1-2): one :class:`~driveline.assembly.Assembly`.

:func:`paper_assembly` describes it by its components (four inertias, the
clutch damper, the drive shaft, the unloaded gear pair, three drags and the
engine torque); :class:`Driveline` is that assembly reduced, the
:class:`~driveline.assembly.AssembledSystem` every chapter of the book
solves, with the paper's names for its coordinates and outputs and its linear
analysis (natural frequencies, modal damping). The generic builder in
:mod:`driveline.assembly` knows nothing of the paper; the same driveline as a
system file is ``data/paper/driveline.toml``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _validate as _v
from .assembly import AssembledSystem, Assembly, Drag, Inertia, Load, Mesh, Shaft
from .params import DrivelineParams
from .smoothing import ModelIII, SmoothingModel
from .system import Output

__all__ = ["paper_assembly", "Driveline"]


def paper_assembly(params: DrivelineParams, backlash: SmoothingModel) -> Assembly:
    """The driveline of Eq. (1) as an :class:`~driveline.assembly.Assembly`: four inertias, the clutch damper and the
    drive shaft, the unloaded gear pair, three drags and the engine torque (Tables 1-2, Eq. 2).

    The reduced coordinates are named as the paper's: ``delta1`` (the clutch
    damper's twist), ``delta2`` (the mesh deflection rho_u) and ``delta3``
    (the drive shaft's twist). The unloaded gear's coordinate turns backwards
    (rho = R_iu theta_ie + R_ou theta_ou), so its drag acts in that
    coordinate's positive sense: a drag of ``-T_Du``.

    Parameters
    ----------
    params : DrivelineParams
        The driveline's parameters.
    backlash : SmoothingModel
        The law of the unloaded gear pair (a smoothing model or the exact backlash).

    Returns
    -------
    Assembly
        The driveline of Eq. (1) as an :class:`~driveline.assembly.Assembly`: four inertias, the clutch
        damper and the drive shaft, the unloaded gear pair, three drags and the engine torque (Tables 1-2,
        Eq. 2).
    """
    p = params
    return Assembly(
        name="the paper's driveline (Tables 1-2)",
        inertias=(Inertia("flywheel", p.I_f), Inertia("input", p.I_ie), Inertia("unloaded", p.I_ou),
                  Inertia("vehicle", p.I_ve)),
        shafts=(Shaft("delta1", ("flywheel", "input"), p.k_f, p.cf),
                Shaft("delta3", ("input", "vehicle"), p.k_ve, p.cve)),
        meshes=(Mesh("delta2", ("input", "unloaded"), (p.R_iu, p.R_ou), p.k_g, backlash, p.cg, "F_gu"),),
        drags=(Drag("input", p.T_Di), Drag("unloaded", -p.T_Du), Drag("vehicle", p.T_Dve)),
        loads=(Load("flywheel", p.T_m, {1: p.T_p1 * np.exp(1j * p.phi_p1)} if p.T_p1 > 0 else {}),),
        reference_frequency=p.f_N,
        coordinates=("delta1", "delta2", "delta3"),
        source=p.source,
    )


class Driveline(AssembledSystem):
    """The paper's 4-DOF driveline (Eq. 1) in relative coordinates: :func:`paper_assembly`, reduced.

    The absolute angles theta = (theta_f, theta_ie, theta_ou, theta_ve) [rad]
    give delta1 = theta_f - theta_ie [rad], delta2 = rho_u = R_iu theta_ie +
    R_ou theta_ou [m], delta3 = theta_ie - theta_ve [rad]; the motion that
    changes none of them is the rigid-body mode, eliminated exactly by the
    assembly's reduction (K and C annihilate it, the mesh force does no work on
    it, so its equation only sets the rigid-body acceleration). The imbalance
    of Eq. (3) (0.12 N m) only accelerates the rigid body and enters the
    reduced equations as a constant inertial load.

    Parameters
    ----------
    params : DrivelineParams
        The physical parameters (SI), the one source of b, sigma_g, eps2 and n.
    backlash : SmoothingModel or model class, optional
        The backlash model of the mesh. Default: Model III built from the
        parameters (``params.smoothing_model(ModelIII)``, the paper's working
        model). A class (``dl.ModelI``) is built from the parameters the same
        way. A model instance must agree with the parameters (its ``b``, and
        ``sigma``, ``eps2``, ``n`` where it has them); a contradiction is a
        ``ValueError`` naming both values.

    Attributes
    ----------
    M, C, K : ndarray, shape (3, 3)
        Reduced mass, damping and stiffness; rows/columns in the order
        (delta1 [rad], delta2 [m], delta3 [rad]). K holds k_f and k_ve only;
        the mesh stiffness is the nonlinear element ``"delta2"`` (force ``F_gu``).
    excitation : Excitation
        Reduced generalised force (engine torque, drag torques, and the
        inertial load of the rigid-body acceleration).
    omega_ref : float
        ``2 pi f_N`` [rad/s].
    """

    def __init__(self, params: DrivelineParams, backlash: SmoothingModel | type | None = None) -> None:
        if not isinstance(params, DrivelineParams):
            _v.fail("params", "a DrivelineParams", type(params).__name__,
                    "use dl.DrivelineParams.paper() or its replace()")
        if backlash is None:
            backlash = params.smoothing_model(ModelIII)
        elif isinstance(backlash, type):
            backlash = params.smoothing_model(backlash)
        if not isinstance(backlash, SmoothingModel):
            _v.fail("backlash", "a backlash model (dl.ModelIII, dl.ModelI, dl.ModelII, dl.ExactBacklash) "
                    "or one of those classes", backlash,
                    "the solvers evaluate the mesh through the model's compiled kernel")
        conflicts = params.model_conflicts(backlash)
        if conflicts:
            raise ValueError(
                "; ".join(conflicts) + ": parameters have one source; build the model from them, "
                f"e.g. Driveline(p.replace(...), dl.{type(backlash).__name__})")
        self.params = params
        self.backlash = backlash
        super().__init__(paper_assembly(params, backlash))

    @property
    def T(self) -> NDArray[np.float64]:
        """theta = T (delta1, delta2, delta3, q): the reduction's transformation (q the rigid motion)."""
        return self._T

    @property
    def outputs(self) -> tuple[Output, ...]:
        """delta1 (max, mean, min), delta2 (max, mean, min, RMS), delta3, and F_gu (max, min as ``force_*``)."""
        e = np.eye(3)
        return (
            Output("delta1", "rad", combination=e[0], statistics=("max", "mean", "min")),
            Output("delta2", "m", combination=e[1]),
            Output("delta3", "rad", combination=e[2], statistics=()),
            Output("F_gu", "N", element=0, statistics=("max", "min"), stem="force"),
        )

    # -- the mesh -------------------------------------------------------------
    def mesh_force(self, rho: ArrayLike) -> NDArray[np.float64]:
        """Gear mesh force F_gu = k_g delta(rho) [N] (stiffness part; > 0 on the driving flank)."""
        return self.params.k_g * self.backlash.delta(rho)

    # -- linear analysis ------------------------------------------------------
    def modal_damping_ratios(self, engaged: bool = True) -> NDArray[np.float64]:
        """Damping ratios phi^T C phi / (2 omega phi^T M phi) of the undamped modes [-].

        Modes of zero frequency get ``nan``.
        """
        w2, V = self.undamped_modes(engaged)
        w = np.sqrt(w2)
        num = np.einsum("ij,ik,kj->j", V, self.C, V)
        den = 2.0 * w * np.einsum("ij,ik,kj->j", V, self.M, V)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(w > 0, num / den, np.nan)

    def modal_damping_for(self, zeta: float = 0.05, engaged: bool = False) -> dict[str, float]:
        """The c_f, c_ve that give ``zeta`` on both low elastic modes (c_g kept).

        Solves the 2x2 linear system of the two lowest elastic modes' modal
        damping for (c_f, c_ve). For the paper's parameters it returns a
        negative c_f: a literal 5 % on both modes is not physical.

        Returns
        -------
        dict
            ``c_f`` [N m s/rad], ``c_ve`` [N m s/rad], and the two mode
            frequencies ``f1``, ``f2`` [Hz] used.
        """
        w2, V = self.undamped_modes(engaged)
        order = np.argsort(w2)
        elastic = [i for i in order if w2[i] > 0][:2]
        A, rhs = [], []
        p = self.params
        for i in elastic:
            v = V[:, i]
            A.append([v[0] ** 2, v[2] ** 2])  # c_f acts on delta1, c_ve on delta3
            rhs.append(2 * zeta * np.sqrt(w2[i]) * (v @ self.M @ v) - p.cg * v[1] ** 2)
        c_f, c_ve = np.linalg.solve(np.array(A), np.array(rhs))
        f = np.sqrt(w2[elastic]) / (2 * np.pi)
        return {"c_f": float(c_f), "c_ve": float(c_ve), "f1": float(f[0]), "f2": float(f[1])}
