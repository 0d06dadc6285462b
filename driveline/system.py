"""Mechanical systems in the form every solver takes.

The **system protocol** (:class:`MechanicalSystem`): a system of ``ndof``
second-order equations

    M x'' + C x' + K x + f_nl(x) = f(t),
    f(t) = f_0 + sum_k Re(F_k exp(i k omega t)),

with constant matrices ``M``, ``C``, ``K``, a displacement-dependent nonlinear
force ``f_nl`` with its Jacobian, the excitation harmonics ``(f_0, {k: F_k})``
and a reference frequency ``omega_ref`` [rad/s] so that
``omega = omega_bar * omega_ref``. The HBM and the time integration use
nothing else.

Three systems implement it:

* :class:`Driveline`: the paper's 4-DOF driveline (Eq. 1) reduced exactly to
  the relative coordinates delta1 = theta_f - theta_ie,
  delta2 = rho_u = R_iu theta_ie + R_ou theta_ou, delta3 = theta_ie - theta_ve;
* :class:`ClearanceOscillator`: one DOF with a backlash spring;
* :class:`LinearSystem`: any linear M, C, K with harmonic forcing.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Protocol, runtime_checkable

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from . import _kernels
from .params import DrivelineParams
from .smoothing import SmoothingModel

__all__ = [
    "Excitation",
    "MechanicalSystem",
    "Driveline",
    "ClearanceOscillator",
    "LinearSystem",
]


@dataclass(frozen=True)
class Excitation:
    """Periodic forcing ``f(t) = mean + sum_k Re(harmonics[k] exp(i k omega t))``.

    Attributes
    ----------
    mean : ndarray, shape (ndof,)
        Constant part of the generalised force.
    harmonics : mapping int -> complex ndarray, shape (ndof,)
        Complex amplitude of harmonic k >= 1 (of the excitation frequency omega).
    """

    mean: NDArray[np.float64]
    harmonics: Mapping[int, NDArray[np.complex128]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        mean = np.asarray(self.mean, dtype=float)
        if mean.ndim != 1 or not np.all(np.isfinite(mean)):
            raise ValueError("Excitation.mean must be a finite 1-D array")
        harm = {}
        for k, amp in self.harmonics.items():
            if int(k) != k or k < 1:
                raise ValueError(f"harmonic indices must be integers >= 1, got {k!r}")
            a = np.asarray(amp, dtype=complex)
            if a.shape != mean.shape or not np.all(np.isfinite(a)):
                raise ValueError(
                    f"harmonic {k} amplitude must be finite with shape {mean.shape}, got {a.shape}"
                )
            harm[int(k)] = a
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "harmonics", harm)

    @property
    def max_harmonic(self) -> int:
        """Highest harmonic index present (0 for a constant force)."""
        return max(self.harmonics, default=0)

    def __call__(self, t: ArrayLike, omega: float) -> NDArray[np.float64]:
        """f(t) at times ``t`` [s] for excitation frequency ``omega`` [rad/s]; shape (ndof, *t.shape)."""
        t = np.asarray(t, dtype=float)
        out = np.multiply.outer(self.mean, np.ones_like(t))
        for k, amp in self.harmonics.items():
            phase = np.exp(1j * k * omega * t)
            out = out + np.real(np.multiply.outer(amp, phase))
        return out


@runtime_checkable
class MechanicalSystem(Protocol):
    """What a solver needs of a system (see the module docstring).

    Attributes
    ----------
    ndof : int
    M, C, K : ndarray, shape (ndof, ndof)
    excitation : Excitation
    omega_ref : float
        Reference circular frequency [rad/s]; ``omega = omega_bar * omega_ref``.
    dof_names : tuple of str

    Optional members a solver uses when present: ``scalar_nonlinearity``
    (the nonlinear force as ``stiffness * g(x[dof])`` with ``g`` a compiled
    kernel of :mod:`driveline._kernels`; the time integrator needs it),
    ``nonlinear_force_and_jacobian(x)`` (both at once, for speed), ``nonlinear_dofs`` (the
    DOFs on which f_nl acts and depends; default all), ``x_scale`` (a
    characteristic size per DOF, for scaling the unknowns; default 1) and
    ``x_ref`` (a static reference state at which the linearised guess is
    taken; default 0).
    """

    ndof: int
    M: NDArray[np.float64]
    C: NDArray[np.float64]
    K: NDArray[np.float64]
    excitation: Excitation
    omega_ref: float
    dof_names: tuple[str, ...]

    def nonlinear_force(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """f_nl(x) for ``x`` of shape (ndof, ...); same shape."""
        ...

    def nonlinear_jacobian(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """d f_nl / d x for ``x`` of shape (ndof, ...); shape (ndof, ndof, ...)."""
        ...


def _check_x(x: ArrayLike, ndof: int) -> NDArray[np.float64]:
    arr = np.asarray(x)
    if not np.iscomplexobj(arr):
        arr = arr.astype(float, copy=False)
    if arr.shape[:1] != (ndof,):
        raise ValueError(f"x must have shape ({ndof}, ...), got {arr.shape}")
    return arr


class Driveline:
    """The paper's 4-DOF driveline (Eq. 1) in relative coordinates.

    The absolute angles theta = (theta_f, theta_ie, theta_ou, theta_ve) [rad]
    are written as ``theta = T y`` with ``y = (delta1, delta2, delta3, q)``:
    delta1 = theta_f - theta_ie [rad], delta2 = rho_u = R_iu theta_ie +
    R_ou theta_ou [m], delta3 = theta_ie - theta_ve [rad], and q = theta_ie
    the rigid-body coordinate. The fourth column of T is the rigid-body mode
    (K and C annihilate it, the mesh force does no work on it), so the q
    equation only sets the rigid-body acceleration; eliminating q exactly
    (a Schur complement of the transformed mass matrix) gives the 3-DOF system
    solved here. The imbalance of Eq. (3) (0.12 N m) only accelerates the rigid
    body and enters the reduced equations as a constant inertial load.

    Parameters
    ----------
    params : DrivelineParams
        The physical parameters (SI).
    backlash : SmoothingModel
        Any object with ``delta(rho)`` and ``delta_prime(rho)``; its ``b`` must
        match ``params.b``.

    Attributes
    ----------
    M, C, K : ndarray, shape (3, 3)
        Reduced mass, damping and stiffness; rows/columns in the order
        (delta1 [rad], delta2 [m], delta3 [rad]). K holds k_f and k_ve only;
        the mesh stiffness is in :meth:`nonlinear_force`.
    excitation : Excitation
        Reduced generalised force (engine torque, drag torques, and the
        inertial load of the rigid-body acceleration).
    omega_ref : float
        ``2 pi f_N`` [rad/s].
    """

    ndof = 3
    dof_names = ("delta1", "delta2", "delta3")
    nonlinear_dofs = (1,)
    dof_units = ("rad", "m", "rad")

    def __init__(self, params: DrivelineParams, backlash: SmoothingModel) -> None:
        if not isinstance(params, DrivelineParams):
            raise ValueError(f"params must be a DrivelineParams, got {type(params).__name__}")
        if not (hasattr(backlash, "delta") and hasattr(backlash, "delta_prime")):
            raise ValueError(
                "backlash must have delta(rho) and delta_prime(rho), for example "
                "dl.ModelIII(b=p.b, eps2=p.eps2, n=p.n)"
            )
        b = getattr(backlash, "b", params.b)
        if not np.isclose(b, params.b, rtol=1e-12, atol=0.0):
            raise ValueError(f"backlash.b = {b!r} m differs from params.b = {params.b!r} m")
        self.params = params
        self.backlash = backlash
        self.omega_ref = params.omega_N
        p = params
        # theta = T y, y = (delta1, delta2, delta3, q)
        T = np.array(
            [
                [1.0, 0.0, 0.0, 1.0],
                [0.0, 0.0, 0.0, 1.0],
                [0.0, 1.0 / p.R_ou, 0.0, -p.R_iu / p.R_ou],
                [0.0, 0.0, -1.0, 1.0],
            ]
        )
        self.T = T
        M4, C4, K4 = self.full_matrices()
        Mt, Ct, Kt = T.T @ M4 @ T, T.T @ C4 @ T, T.T @ K4 @ T
        # the rigid-body column must be annihilated exactly (up to rounding)
        assert np.allclose(Ct[:, 3], 0.0, atol=1e-9 * np.abs(Ct).max())
        assert np.allclose(Kt[:, 3], 0.0, atol=1e-9 * np.abs(Kt).max())
        Mrr, Mrq, Mqq = Mt[:3, :3], Mt[:3, 3], Mt[3, 3]
        self._Mrq_over_Mqq = Mrq / Mqq
        self.M = Mrr - np.outer(Mrq, Mrq) / Mqq
        self.C = Ct[:3, :3].copy()
        self.K = Kt[:3, :3].copy()
        # generalised forces: Q = T^T (T_E(t) - drag)
        drag = np.array([0.0, p.T_Di, -p.T_Du, p.T_Dve])
        engine_mean = np.array([p.T_m, 0.0, 0.0, 0.0])
        engine_1 = np.array([p.T_p1 * np.exp(1j * p.phi_p1), 0.0, 0.0, 0.0])
        self.excitation = Excitation(
            mean=self._reduce_force(T.T @ (engine_mean - drag)),
            harmonics={1: self._reduce_force(T.T @ engine_1)} if p.T_p1 > 0 else {},
        )

    @property
    def x_ref(self) -> NDArray[np.float64]:
        """Static state with the gear pressed on its driving flank [rad, m, rad].

        The solution of the mean load with the mesh linearised as
        k_g (rho - b/2); the HBM starts its linearised guess from it.
        """
        K = self.linear_stiffness(engaged=True)
        rhs = self.excitation.mean.copy()
        rhs[1] += self.params.k_g * 0.5 * self.params.b
        return np.linalg.solve(K, rhs)

    @property
    def x_scale(self) -> NDArray[np.float64]:
        """Characteristic size of each coordinate [rad, m, rad], used to scale the unknowns."""
        p = self.params
        return np.array(
            [max(abs(self.excitation.mean[0]) / p.k_f, 1e-3), 0.5 * p.b,
             max(abs(self.excitation.mean[2]) / p.k_ve, 1e-3)]
        )

    def _reduce_force(self, Q: NDArray) -> NDArray:
        """Eliminate the rigid-body equation: Q_r - (M_rq / M_qq) Q_q."""
        return Q[:3] - self._Mrq_over_Mqq * Q[3]

    # -- the full model of Eq. (1) -------------------------------------------
    def full_matrices(self) -> tuple[NDArray, NDArray, NDArray]:
        """M, C, K of Eq. (1b-1d) in absolute coordinates (4x4, SI)."""
        p = self.params
        M = np.diag([p.I_f, p.I_ie, p.I_ou, p.I_ve])
        cf, cve, cg = p.cf, p.cve, p.cg
        C = np.array(
            [
                [cf, -cf, 0.0, 0.0],
                [-cf, cf + cg * p.R_iu**2 + cve, cg * p.R_iu * p.R_ou, -cve],
                [0.0, cg * p.R_iu * p.R_ou, cg * p.R_ou**2, 0.0],
                [0.0, -cve, 0.0, cve],
            ]
        )
        K = np.array(
            [
                [p.k_f, -p.k_f, 0.0, 0.0],
                [-p.k_f, p.k_f + p.k_ve, 0.0, -p.k_ve],
                [0.0, 0.0, 0.0, 0.0],
                [0.0, -p.k_ve, 0.0, p.k_ve],
            ]
        )
        return M, C, K

    def full_nonlinear_force(self, theta: ArrayLike) -> NDArray[np.float64]:
        """f_n(theta) of Eq. (1e) [N m], including the drag torques; shape (4, ...)."""
        p = self.params
        th = _check_x(theta, 4)
        F = self.mesh_force(p.R_iu * th[1] + p.R_ou * th[2])
        return np.stack(
            [
                np.zeros_like(F),
                p.R_iu * F + p.T_Di,
                p.R_ou * F - p.T_Du,
                np.full_like(F, p.T_Dve),
            ]
        )

    def full_excitation(self, t: ArrayLike, omega: float) -> NDArray[np.float64]:
        """T_E(t) of Eqs. (1f, 2) [N m]; shape (4, *t.shape)."""
        p = self.params
        t = np.asarray(t, dtype=float)
        TE = p.T_m + p.T_p1 * np.cos(omega * t + p.phi_p1)
        z = np.zeros_like(TE)
        return np.stack([TE, z, z, z])

    def to_relative(self, theta: ArrayLike) -> NDArray[np.float64]:
        """(delta1, delta2, delta3) from absolute angles theta (shape (4, ...))."""
        p = self.params
        th = _check_x(theta, 4)
        return np.stack([th[0] - th[1], p.R_iu * th[1] + p.R_ou * th[2], th[1] - th[3]])

    # -- the mesh -------------------------------------------------------------
    def mesh_force(self, rho: ArrayLike) -> NDArray[np.float64]:
        """Gear mesh force F_gu = k_g delta(rho) [N] (stiffness part; > 0 on the driving flank)."""
        return self.params.k_g * self.backlash.delta(rho)

    def nonlinear_force(self, x: ArrayLike) -> NDArray[np.float64]:
        """f_nl(x) = (0, F_gu(delta2), 0) [N m, N, N m]."""
        x = _check_x(x, 3)
        out = np.zeros_like(x)
        out[1] = self.mesh_force(x[1])
        return out

    def nonlinear_jacobian(self, x: ArrayLike) -> NDArray[np.float64]:
        """d f_nl / d x: only entry (1, 1), k_g delta'(delta2); shape (3, 3, ...)."""
        x = _check_x(x, 3)
        J = np.zeros((3, 3) + x.shape[1:])
        J[1, 1] = self.params.k_g * self.backlash.delta_prime(x[1])
        return J

    def nonlinear_force_and_jacobian(self, x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(:meth:`nonlinear_force`, :meth:`nonlinear_jacobian`) in one evaluation of the backlash."""
        x = _check_x(x, 3)
        d, dp = self.backlash.delta_and_prime(x[1])
        f = np.zeros_like(x)
        f[1] = self.params.k_g * d
        J = np.zeros((3, 3) + x.shape[1:])
        J[1, 1] = self.params.k_g * dp
        return f, J

    @property
    def scalar_nonlinearity(self) -> tuple[int, float, int, NDArray[np.float64]]:
        """(dof, stiffness, kernel kind, kernel parameters): f_nl[dof] = k_g delta(x[dof]).

        The compiled time integrator (:mod:`driveline.ns`) evaluates the mesh
        force through this, with the same kernel as :meth:`mesh_force`.
        """
        kind, params = self.backlash.kernel
        return 1, self.params.k_g, kind, params

    # -- linear analysis ------------------------------------------------------
    def linear_stiffness(self, engaged: bool = True) -> NDArray[np.float64]:
        """Reduced stiffness with the mesh engaged (k_g on delta2) or free."""
        K = self.K.copy()
        if engaged:
            K[1, 1] += self.params.k_g
        return K

    def natural_frequencies(self, engaged: bool = True) -> NDArray[np.float64]:
        """Undamped natural frequencies of the reduced system [Hz], ascending.

        Parameters
        ----------
        engaged : bool
            True: teeth in contact (mesh stiffness k_g acting). False: the
            unloaded gear floats in its backlash; its mode has frequency 0.
        """
        w2 = sla.eigh(self.linear_stiffness(engaged), self.M, eigvals_only=True)
        return np.sqrt(np.clip(w2, 0.0, None)) / (2.0 * np.pi)

    def modal_damping_ratios(self, engaged: bool = True) -> NDArray[np.float64]:
        """Damping ratios phi^T C phi / (2 omega phi^T M phi) of the undamped modes [-].

        Modes of zero frequency get ``nan``.
        """
        w2, V = sla.eigh(self.linear_stiffness(engaged), self.M)
        w = np.sqrt(np.clip(w2, 0.0, None))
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
        w2, V = sla.eigh(self.linear_stiffness(engaged), self.M)
        order = np.argsort(w2)
        elastic = [i for i in order if w2[i] > 1e-6 * w2.max()][:2]
        A, rhs = [], []
        p = self.params
        for i in elastic:
            v = V[:, i]
            A.append([v[0] ** 2, v[2] ** 2])  # c_f acts on delta1, c_ve on delta3
            rhs.append(2 * zeta * np.sqrt(w2[i]) * (v @ self.M @ v) - p.cg * v[1] ** 2)
        c_f, c_ve = np.linalg.solve(np.array(A), np.array(rhs))
        f = np.sqrt(w2[elastic]) / (2 * np.pi)
        return {"c_f": float(c_f), "c_ve": float(c_ve), "f1": float(f[0]), "f2": float(f[1])}


class ClearanceOscillator:
    """One DOF with a clearance spring: ``m x'' + c x' + k delta(x) = F_0 + F_1 cos(omega t)``.

    Parameters
    ----------
    m : float
        Mass [kg] (> 0).
    c : float
        Viscous damping [N s/m] (>= 0).
    k : float
        Contact stiffness [N/m] (> 0).
    backlash : SmoothingModel
        Backlash model; ``delta`` in m.
    F0, F1 : float
        Mean and first-harmonic force [N].
    phase : float
        Phase of the harmonic force [rad].
    omega_ref : float, optional
        Reference frequency [rad/s]; default the contact frequency sqrt(k/m).
    """

    ndof = 1
    dof_names = ("x",)
    nonlinear_dofs = (0,)

    def __init__(
        self,
        m: float,
        c: float,
        k: float,
        backlash: SmoothingModel,
        F0: float = 0.0,
        F1: float = 1.0,
        phase: float = 0.0,
        omega_ref: float | None = None,
    ) -> None:
        for name, v, strict in (("m", m, True), ("k", k, True), ("c", c, False)):
            if not np.isfinite(v) or (v <= 0 if strict else v < 0):
                raise ValueError(f"{name} must be {'> 0' if strict else '>= 0'} and finite, got {v!r}")
        for name, v in (("F0", F0), ("F1", F1), ("phase", phase)):
            if not np.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v!r}")
        self.m, self.c, self.k, self.backlash = float(m), float(c), float(k), backlash
        self.M = np.array([[self.m]])
        self.C = np.array([[self.c]])
        self.K = np.zeros((1, 1))
        self.excitation = Excitation(
            mean=np.array([F0]), harmonics={1: np.array([F1 * np.exp(1j * phase)])}
        )
        self.omega_ref = float(omega_ref) if omega_ref is not None else float(np.sqrt(k / m))
        if not self.omega_ref > 0:
            raise ValueError(f"omega_ref must be > 0, got {omega_ref!r}")

    @property
    def scalar_nonlinearity(self) -> tuple[int, float, int, NDArray[np.float64]]:
        """(dof, stiffness, kernel kind, kernel parameters) of f_nl = k delta(x)."""
        kind, params = self.backlash.kernel
        return 0, self.k, kind, params

    def nonlinear_force(self, x: ArrayLike) -> NDArray[np.float64]:
        x = _check_x(x, 1)
        return self.k * self.backlash.delta(x)

    def nonlinear_jacobian(self, x: ArrayLike) -> NDArray[np.float64]:
        x = _check_x(x, 1)
        return (self.k * self.backlash.delta_prime(x[0]))[None, None]


class LinearSystem:
    """A linear system ``M x'' + C x' + K x = f(t)`` (no nonlinear force).

    Parameters
    ----------
    M, C, K : array_like, shape (ndof, ndof)
        Mass (symmetric positive definite), damping and stiffness.
    excitation : Excitation
        The forcing.
    omega_ref : float
        Reference frequency [rad/s] (> 0).
    """

    def __init__(
        self,
        M: ArrayLike,
        C: ArrayLike,
        K: ArrayLike,
        excitation: Excitation,
        omega_ref: float = 1.0,
    ) -> None:
        M, C, K = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (M, C, K))
        n = M.shape[0]
        for name, a in (("M", M), ("C", C), ("K", K)):
            if a.shape != (n, n) or not np.all(np.isfinite(a)):
                raise ValueError(f"{name} must be a finite ({n}, {n}) array, got shape {a.shape}")
        try:
            np.linalg.cholesky(0.5 * (M + M.T))
        except np.linalg.LinAlgError:
            raise ValueError("M must be symmetric positive definite") from None
        if excitation.mean.shape != (n,):
            raise ValueError(f"excitation must act on {n} DOFs, got {excitation.mean.shape}")
        if not (np.isfinite(omega_ref) and omega_ref > 0):
            raise ValueError(f"omega_ref must be > 0 and finite, got {omega_ref!r}")
        self.M, self.C, self.K = M, C, K
        self.ndof = n
        self.dof_names = tuple(f"x{i + 1}" for i in range(n))
        self.nonlinear_dofs: tuple[int, ...] = ()
        self.excitation = excitation
        self.omega_ref = float(omega_ref)

    @property
    def scalar_nonlinearity(self) -> tuple[int, float, int, NDArray[np.float64]]:
        """No nonlinear force."""
        return 0, 0.0, _kernels.NONE, np.zeros(4)

    def nonlinear_force(self, x: ArrayLike) -> NDArray[np.float64]:
        return np.zeros_like(_check_x(x, self.ndof))

    def nonlinear_jacobian(self, x: ArrayLike) -> NDArray[np.float64]:
        x = _check_x(x, self.ndof)
        return np.zeros((self.ndof, self.ndof) + x.shape[1:])

    def harmonic_response(self, omega: float) -> dict[int, NDArray[np.complex128]]:
        """Exact steady state: ``{0: K^-1 f_0, k: (K - (k w)^2 M + i k w C)^-1 F_k}``."""
        out: dict[int, NDArray[np.complex128]] = {}
        if np.any(self.excitation.mean):
            out[0] = np.linalg.solve(self.K, self.excitation.mean).astype(complex)
        else:
            out[0] = np.zeros(self.ndof, dtype=complex)
        for k, F in self.excitation.harmonics.items():
            w = k * omega
            out[k] = np.linalg.solve(self.K - w**2 * self.M + 1j * w * self.C, F)
        return out


class DuffingOscillator:
    """``m x'' + c x' + k x + gamma x^3 = F cos(omega t)``: the cubic test system.

    Its one-harmonic balance has the classical amplitude-frequency relation
    ``A^2 [(k - m w^2 + 3/4 gamma A^2)^2 + (c w)^2] = F^2`` (see
    :meth:`one_harmonic_residual`), with folds for a hardening spring.

    Parameters
    ----------
    m, k : float
        Mass and linear stiffness (> 0).
    c : float
        Damping (>= 0).
    gamma : float
        Cubic stiffness (finite).
    F : float
        Forcing amplitude (finite).
    """

    ndof = 1
    dof_names = ("x",)
    nonlinear_dofs = (0,)

    def __init__(self, m: float = 1.0, c: float = 0.05, k: float = 1.0, gamma: float = 1.0,
                 F: float = 0.3) -> None:
        for name, v in (("m", m), ("k", k)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be > 0 and finite, got {v!r}")
        if not (np.isfinite(c) and c >= 0):
            raise ValueError(f"c must be >= 0 and finite, got {c!r}")
        for name, v in (("gamma", gamma), ("F", F)):
            if not np.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v!r}")
        self.m, self.c, self.k, self.gamma, self.F = float(m), float(c), float(k), float(gamma), float(F)
        self.M, self.C, self.K = np.array([[m]]), np.array([[c]]), np.array([[k]])
        self.excitation = Excitation(mean=np.zeros(1), harmonics={1: np.array([F + 0j])})
        self.omega_ref = float(np.sqrt(k / m))

    @property
    def scalar_nonlinearity(self) -> tuple[int, float, int, NDArray[np.float64]]:
        """(dof, stiffness, kernel kind, kernel parameters) of f_nl = gamma x^3."""
        return 0, self.gamma, _kernels.CUBIC, np.zeros(4)

    def nonlinear_force(self, x: ArrayLike) -> NDArray[np.float64]:
        x = _check_x(x, 1)
        return self.gamma * x**3

    def nonlinear_jacobian(self, x: ArrayLike) -> NDArray[np.float64]:
        x = _check_x(x, 1)
        return (3.0 * self.gamma * x[0] ** 2)[None, None]

    def one_harmonic_residual(self, amplitude: ArrayLike, omega: ArrayLike) -> NDArray[np.float64]:
        """``A^2 [(k - m w^2 + 3/4 gamma A^2)^2 + (c w)^2] / F^2 - 1``: zero on the one-harmonic curve."""
        A, w = np.asarray(amplitude, dtype=float), np.asarray(omega, dtype=float)
        return A**2 * ((self.k - self.m * w**2 + 0.75 * self.gamma * A**2) ** 2 + (self.c * w) ** 2) / self.F**2 - 1.0
