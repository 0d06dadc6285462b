"""Mechanical systems in the form every solver takes.

The **system protocol** (:class:`MechanicalSystem`): ``ndof`` second-order equations

    M x'' + C x' + K x + f_nl(x) = f(t),
    f(t) = f_0 + sum_k Re(F_k exp(i k omega t)),

with constant matrices ``M``, ``C``, ``K``, the excitation harmonics
``(f_0, {k: F_k})``, a reference frequency ``omega_ref`` [rad/s] so that
``omega = omega_bar * omega_ref``, and the nonlinear force as a tuple of
:class:`NonlinearElement`: element e has a deflection ``w_e = d_e . x`` (a
fixed combination of the coordinates), a stiffness ``k_e`` and a force law
``g_e`` (a compiled kernel of ``driveline._kernels``), and contributes

    f_nl(x) += d_e k_e g_e(d_e . x),    d f_nl / d x += k_e g_e'(w_e) d_e d_e^T.

The harmonic balance, the time integration and every other solver use these
members and nothing else. A system also names its **outputs**
(:class:`Output`: the coordinates, or combinations of them, and the force of
each element, with units and the statistics a sweep table shows), from which
:mod:`driveline.response` builds time histories and tables for any solver.

Systems here: :class:`ClearanceOscillator`, :class:`DuffingOscillator` and
:class:`LinearSystem`; all derive from :class:`System`, which implements the
element sums once. Systems assembled from components (inertias, shafts,
meshes, contacts), the paper's :class:`~driveline.paper.Driveline` among
them, are in :mod:`driveline.assembly`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _validate as _v
from .smoothing import Cubic, ForceLaw, SmoothingModel

__all__ = [
    "Excitation",
    "NonlinearElement",
    "Output",
    "MechanicalSystem",
    "System",
    "ClearanceOscillator",
    "DuffingOscillator",
    "LinearSystem",
]

#: statistics an output may ask for, in the order of the sweep table's columns
STATISTICS = ("max", "mean", "min", "rms")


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
            _v.fail("Excitation.mean", "a finite 1-D array", self.mean)
        harm = {}
        for k, amp in self.harmonics.items():
            _v.integer("harmonic index", k, 1, hint="harmonic k multiplies the excitation frequency")
            a = np.asarray(amp, dtype=complex)
            if a.shape != mean.shape or not np.all(np.isfinite(a)):
                _v.fail(f"harmonic {k} amplitude", f"finite with shape {mean.shape}",
                        f"an array of shape {a.shape}")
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


@dataclass(frozen=True)
class NonlinearElement:
    """One nonlinear force element: ``w = direction . x``, force ``stiffness * law(w)``.

    The generalised force on the coordinates is ``direction * stiffness *
    law.delta(w)`` (the element's force times the virtual work of each
    coordinate on ``w``).

    Attributes
    ----------
    name : str
        Identifier (``"mesh"``).
    direction : ndarray, shape (ndof,)
        The combination of the coordinates that is the element's deflection.
    stiffness : float
        Factor on the law [force unit per deflection unit].
    law : ForceLaw
        The law, evaluated by its compiled kernel (a backlash model, the cubic law...).
    deflection_unit, force_name, force_unit : str
        Unit of w, and name and unit of the element's force as an output.
    """

    name: str
    direction: NDArray[np.float64]
    stiffness: float
    law: ForceLaw
    deflection_unit: str = "m"
    force_name: str = "F"
    force_unit: str = "N"

    def __post_init__(self) -> None:
        d = _v.finite_array(f"element {self.name!r} direction", self.direction)
        if d.ndim != 1 or not np.any(d):
            _v.fail(f"element {self.name!r} direction", "a nonzero 1-D array over the coordinates",
                    self.direction)
        object.__setattr__(self, "direction", d)
        _v.real(f"element {self.name!r} stiffness", self.stiffness)
        if not isinstance(self.law, ForceLaw):
            _v.fail(f"element {self.name!r} law", "a force law with a compiled kernel (dl.ModelIII, "
                    "dl.ModelI, dl.ModelII, dl.ExactBacklash, dl.Cubic)", self.law,
                    "the solvers evaluate every law through its kernel")


@dataclass(frozen=True)
class Output:
    """A named output of a system: what a time history and a sweep table show.

    Either a linear combination of the coordinates (``combination``) or the
    force of a nonlinear element (``element``, its index).

    Attributes
    ----------
    name : str
        Column of a time history (``"delta2"``, ``"F_gu"``).
    unit : str
        Its SI unit.
    combination : ndarray or None
        Weights over the coordinates for a linear output.
    element : int or None
        Index into ``system.elements`` for an element force.
    statistics : tuple of str
        Which of ``"max", "mean", "min", "rms"`` the sweep table shows, as
        columns ``<stem>_<statistic>``.
    stem : str or None
        Prefix of those columns; default ``name``.
    """

    name: str
    unit: str
    combination: NDArray[np.float64] | None = None
    element: int | None = None
    statistics: tuple[str, ...] = STATISTICS
    stem: str | None = None

    def __post_init__(self) -> None:
        if (self.combination is None) == (self.element is None):
            _v.fail(f"output {self.name!r}", "either a combination of the coordinates or an element",
                    (self.combination, self.element))
        if self.combination is not None:
            object.__setattr__(self, "combination", _v.finite_array(f"output {self.name!r} combination",
                                                                     self.combination))
        for s in self.statistics:
            _v.choice(f"output {self.name!r} statistic", s, STATISTICS)
        if self.element is not None and set(self.statistics) - {"max", "min"}:
            _v.fail(f"output {self.name!r} statistics", "max and/or min for an element force",
                    self.statistics)

    @property
    def column_stem(self) -> str:
        return self.stem or self.name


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
    dof_names, dof_units : tuple of str
    elements : tuple of NonlinearElement
    outputs : tuple of Output
    x_scale : ndarray, shape (ndof,)
        A characteristic size of each coordinate, for scaling the unknowns.
    x_ref : ndarray, shape (ndof,)
        A static reference state at which the linearised guess is taken.
    """

    ndof: int
    M: NDArray[np.float64]
    C: NDArray[np.float64]
    K: NDArray[np.float64]
    excitation: Excitation
    omega_ref: float
    dof_names: tuple[str, ...]
    dof_units: tuple[str, ...]
    elements: tuple[NonlinearElement, ...]
    outputs: tuple[Output, ...]
    x_scale: NDArray[np.float64]
    x_ref: NDArray[np.float64]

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
        _v.fail("x", f"an array of shape ({ndof}, ...)", f"an array of shape {arr.shape}")
    return arr


class System:
    """Base of every system: the element sums, default outputs, scales and reference state.

    A subclass sets ``M``, ``C``, ``K``, ``excitation``, ``omega_ref``,
    ``dof_names``, ``dof_units`` and ``elements`` and calls
    ``_finish``, which checks them. It may override :attr:`outputs`,
    :attr:`x_scale` and :attr:`x_ref`.
    """

    ndof: int
    M: NDArray[np.float64]
    C: NDArray[np.float64]
    K: NDArray[np.float64]
    excitation: Excitation
    omega_ref: float
    dof_names: tuple[str, ...]
    dof_units: tuple[str, ...]
    elements: tuple[NonlinearElement, ...] = ()

    def _finish(self) -> None:
        n = self.M.shape[0]
        self.ndof = n
        for name in ("M", "C", "K"):
            a = np.atleast_2d(np.asarray(getattr(self, name), dtype=float))
            if a.shape != (n, n) or not np.all(np.isfinite(a)):
                _v.fail(name, f"a finite ({n}, {n}) array", f"an array of shape {a.shape}")
            setattr(self, name, a)
        try:
            np.linalg.cholesky(0.5 * (self.M + self.M.T))
        except np.linalg.LinAlgError:
            _v.fail("M", "symmetric positive definite", "a matrix that is not")
        if self.excitation.mean.shape != (n,):
            _v.fail("excitation", f"a force on {n} coordinates",
                    f"a force of shape {self.excitation.mean.shape}")
        self.omega_ref = _v.real("omega_ref", self.omega_ref, positive=True)
        if len(self.dof_names) != n or len(self.dof_units) != n:
            _v.fail("dof_names and dof_units", f"{n} names each", (self.dof_names, self.dof_units))
        self.elements = tuple(self.elements)
        for e in self.elements:
            if not isinstance(e, NonlinearElement):
                _v.fail("elements", "a tuple of NonlinearElement", e)
            if e.direction.shape != (n,):
                _v.fail(f"element {e.name!r} direction", f"an array of shape ({n},)", e.direction.shape)
        ne = len(self.elements)
        self._D = np.array([e.direction for e in self.elements]).reshape(ne, n)
        self._k = np.array([e.stiffness for e in self.elements], dtype=float)

    # -- the nonlinear elements ---------------------------------------------------
    @property
    def element_directions(self) -> NDArray[np.float64]:
        """The directions d_e as rows, shape (n_elements, ndof)."""
        return self._D

    @property
    def element_stiffness(self) -> NDArray[np.float64]:
        """The stiffness k_e of each element, shape (n_elements,)."""
        return self._k

    @property
    def nonlinear_dofs(self) -> tuple[int, ...]:
        """The coordinates the nonlinear force depends on and acts on."""
        return tuple(int(i) for i in np.nonzero(np.any(self._D != 0, axis=0))[0])

    def element_deflections(self, x: ArrayLike) -> NDArray[np.float64]:
        """w_e = d_e . x for every element; shape (n_elements, ...)."""
        x = _check_x(x, self.ndof)
        return np.tensordot(self._D, x, axes=(1, 0))

    def element_laws(self, w: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """g_e(w_e) and g_e'(w_e) for deflections of shape (n_elements, ...)."""
        g = np.empty_like(w, dtype=float)
        dg = np.empty_like(w, dtype=float)
        for i, e in enumerate(self.elements):
            g[i], dg[i] = e.law.delta_and_prime(w[i])
        return g, dg

    def element_forces(self, x: ArrayLike) -> NDArray[np.float64]:
        """The force k_e g_e(w_e) of every element; shape (n_elements, ...)."""
        w = self.element_deflections(x)
        g, _ = self.element_laws(w)
        return self._k.reshape((-1,) + (1,) * (w.ndim - 1)) * g

    def nonlinear_force_and_jacobian(self, x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """f_nl(x) and its Jacobian in one evaluation of the laws."""
        x = _check_x(x, self.ndof)
        w = self.element_deflections(x)
        g, dg = self.element_laws(w)
        kk = self._k.reshape((-1,) + (1,) * (x.ndim - 1))
        f = np.tensordot(self._D.T, kk * g, axes=(1, 0)) if self.elements else np.zeros_like(x)
        J = np.zeros((self.ndof, self.ndof) + x.shape[1:])
        for i, e in enumerate(self.elements):
            J += np.multiply.outer(np.outer(e.direction, e.direction), kk[i] * dg[i])
        return f, J

    def nonlinear_force(self, x: ArrayLike) -> NDArray[np.float64]:
        """f_nl(x) = sum_e d_e k_e g_e(d_e . x); same shape as x."""
        x = _check_x(x, self.ndof)
        if not self.elements:
            return np.zeros_like(x)
        w = self.element_deflections(x)
        g, _ = self.element_laws(w)
        return np.tensordot(self._D.T, self._k.reshape((-1,) + (1,) * (x.ndim - 1)) * g, axes=(1, 0))

    def nonlinear_jacobian(self, x: ArrayLike) -> NDArray[np.float64]:
        """d f_nl / d x; shape (ndof, ndof, ...)."""
        return self.nonlinear_force_and_jacobian(x)[1]

    def equivalent_mass(self, element: int = 0) -> float:
        """``1 / (d^T M^-1 d)`` of an element's deflection ``w = d . x``: the mass (or inertia) of
        its relative motion [kg for a mesh in m; kg m^2 for an angle]."""
        d = self.elements[element].direction
        return float(1.0 / (d @ np.linalg.solve(self.M, d)))

    # -- what solvers may use beyond the matrices -----------------------------------
    @property
    def outputs(self) -> tuple[Output, ...]:
        """Every coordinate (max, mean, min, RMS) and every element force (max, min)."""
        eye = np.eye(self.ndof)
        out = [Output(n, u, combination=eye[i]) for i, (n, u) in enumerate(zip(self.dof_names, self.dof_units))]
        out += [Output(e.force_name, e.force_unit, element=i, statistics=("max", "min"))
                for i, e in enumerate(self.elements)]
        return tuple(out)

    @property
    def regime_element(self) -> int | None:
        """The element whose clearance names the impact regime of a solution (the first with a gap)."""
        for i, e in enumerate(self.elements):
            if e.law.half_gap is not None:
                return i
        return None

    @property
    def x_scale(self) -> NDArray[np.float64]:
        """Characteristic size of each coordinate (default 1)."""
        return np.ones(self.ndof)

    @property
    def x_ref(self) -> NDArray[np.float64]:
        """Static reference state of the linearised guess (default 0)."""
        return np.zeros(self.ndof)


class ClearanceOscillator(System):
    """One DOF with a clearance spring: ``m x'' + c x' + k delta(x) = F_0 + F_1 cos(omega t + phase)``.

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

    dof_names = ("x",)
    dof_units = ("m",)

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
        self.m = _v.real("m", m, positive=True)
        self.c = _v.real("c", c, nonnegative=True)
        self.k = _v.real("k", k, positive=True)
        F0, F1, phase = (_v.real(n, v) for n, v in (("F0", F0), ("F1", F1), ("phase", phase)))
        self.backlash = backlash
        self.M = np.array([[self.m]])
        self.C = np.array([[self.c]])
        self.K = np.zeros((1, 1))
        self.excitation = Excitation(mean=np.array([F0]), harmonics={1: np.array([F1 * np.exp(1j * phase)])})
        self.omega_ref = float(np.sqrt(self.k / self.m)) if omega_ref is None else omega_ref
        self.elements = (NonlinearElement("contact", np.ones(1), self.k, backlash, "m", "F", "N"),)
        self._finish()

    @property
    def x_ref(self) -> NDArray[np.float64]:
        """Static state pressed on the flank the mean force pushes towards (the positive one for F0 = 0)."""
        F0 = self.excitation.mean[0]
        side = 1.0 if F0 >= 0 else -1.0
        return np.array([side * self.backlash.half_gap + F0 / self.k])


class LinearSystem(System):
    """A linear system ``M x'' + C x' + K x = f(t)`` (no nonlinear element).

    Parameters
    ----------
    M, C, K : array_like, shape (ndof, ndof)
        Mass (symmetric positive definite), damping and stiffness.
    excitation : Excitation
        The forcing.
    omega_ref : float
        Reference frequency [rad/s] (> 0).
    """

    def __init__(self, M: ArrayLike, C: ArrayLike, K: ArrayLike, excitation: Excitation,
                 omega_ref: float = 1.0) -> None:
        self.M, self.C, self.K = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (M, C, K))
        n = self.M.shape[0]
        self.dof_names = tuple(f"x{i + 1}" for i in range(n))
        self.dof_units = ("-",) * n
        self.excitation = excitation
        self.omega_ref = omega_ref
        self.elements = ()
        self._finish()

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


class DuffingOscillator(System):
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

    dof_names = ("x",)
    dof_units = ("m",)

    def __init__(self, m: float = 1.0, c: float = 0.05, k: float = 1.0, gamma: float = 1.0,
                 F: float = 0.3) -> None:
        self.m = _v.real("m", m, positive=True)
        self.k = _v.real("k", k, positive=True)
        self.c = _v.real("c", c, nonnegative=True)
        self.gamma = _v.real("gamma", gamma)
        self.F = _v.real("F", F)
        self.M, self.C, self.K = np.array([[self.m]]), np.array([[self.c]]), np.array([[self.k]])
        self.excitation = Excitation(mean=np.zeros(1), harmonics={1: np.array([self.F + 0j])})
        self.omega_ref = float(np.sqrt(self.k / self.m))
        self.elements = (NonlinearElement("cubic spring", np.ones(1), self.gamma, Cubic(), "m", "F_cubic", "N"),)
        self._finish()

    def one_harmonic_residual(self, amplitude: ArrayLike, omega: ArrayLike) -> NDArray[np.float64]:
        """``A^2 [(k - m w^2 + 3/4 gamma A^2)^2 + (c w)^2] / F^2 - 1``: zero on the one-harmonic curve."""
        A, w = np.asarray(amplitude, dtype=float), np.asarray(omega, dtype=float)
        return A**2 * ((self.k - self.m * w**2 + 0.75 * self.gamma * A**2) ** 2 + (self.c * w) ** 2) / self.F**2 - 1.0
