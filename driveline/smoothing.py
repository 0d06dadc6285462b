"""The backlash function delta(rho) of Eq. (4) and its three smoothed models.

Every model is a small frozen object with

``delta(rho)``
    the mesh deflection [m] as a function of the relative displacement
    ``rho`` [m] of the gear pair (Eq. 4 and its smoothed forms), and
``delta_prime(rho)``
    its exact derivative d delta / d rho [-],

both vectorised over numpy arrays. The mesh force ``F_gu = k_g delta(rho)``
lives in :mod:`driveline.system`; the solvers only ever call these two methods.

================  ==========  =====================================================
class             paper       switch
================  ==========  =====================================================
ExactBacklash     Eq. (4)     none (piecewise linear, kinks at +-b/2)
ModelI            Eq. (6)     U1(x) = (tanh(sigma x) + 1) / 2
ModelII           Eq. (7)     U2(x) = ((2/pi) arctan(sigma x) + 1) / 2
ModelIII          Eqs. (8-9)  polynomial of order n between B1 and B2; Eq. (8)
                              piecewise (``sigma=None``) or Eq. (9c) with tanh
                              switches of steepness ``sigma``
================  ==========  =====================================================

Beside the backlash models: :class:`OneSidedContact` (a spring that acts
only past a gap on one side, piecewise linear) and :class:`Cubic` (the
Duffing test law).
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _kernels as _k
from . import _validate as _v

__all__ = [
    "ForceLaw",
    "SmoothingModel",
    "Cubic",
    "OneSidedContact",
    "ExactBacklash",
    "ModelI",
    "ModelII",
    "ModelIII",
    "BACKLASH_MODELS",
    "step_tanh",
    "step_tanh_prime",
    "step_arctan",
    "step_arctan_prime",
]


def _finite_array(rho: ArrayLike, name: str = "rho") -> NDArray[np.float64]:
    return _v.finite_array(name, rho)


def _check_positive(name: str, value: float) -> float:
    return _v.real(name, value, positive=True)


def step_tanh(x: ArrayLike, sigma: float) -> NDArray[np.float64]:
    """Smoothed unit step U1(x) = (tanh(sigma x) + 1)/2 of Eq. (6a).

    Parameters
    ----------
    x : ArrayLike
        Where to evaluate (an array).
    sigma : float
        The steepness sigma [1/m] of the smoothed step.

    Returns
    -------
    ndarray
        Smoothed unit step U1(x) = (tanh(sigma x) + 1)/2 of Eq. (6a).
    """
    return _k.evaluate_step(_k.STEP_TANH, sigma, x)[0]


def step_tanh_prime(x: ArrayLike, sigma: float) -> NDArray[np.float64]:
    """dU1/dx = (sigma/2) sech^2(sigma x).

    Parameters
    ----------
    x : ArrayLike
        Where to evaluate (an array).
    sigma : float
        The steepness sigma [1/m] of the smoothed step.

    Returns
    -------
    ndarray
        dU1/dx = (sigma/2) sech^2(sigma x).
    """
    return _k.evaluate_step(_k.STEP_TANH, sigma, x)[1]


def step_arctan(x: ArrayLike, sigma: float) -> NDArray[np.float64]:
    """Smoothed unit step U2(x) = ((2/pi) arctan(sigma x) + 1)/2 of Eq. (7a).

    Parameters
    ----------
    x : ArrayLike
        Where to evaluate (an array).
    sigma : float
        The steepness sigma [1/m] of the smoothed step.

    Returns
    -------
    ndarray
        Smoothed unit step U2(x) = ((2/pi) arctan(sigma x) + 1)/2 of Eq. (7a).
    """
    return _k.evaluate_step(_k.STEP_ARCTAN, sigma, x)[0]


def step_arctan_prime(x: ArrayLike, sigma: float) -> NDArray[np.float64]:
    """dU2/dx = sigma / (pi (1 + (sigma x)^2)).

    Parameters
    ----------
    x : ArrayLike
        Where to evaluate (an array).
    sigma : float
        The steepness sigma [1/m] of the smoothed step.

    Returns
    -------
    ndarray
        dU2/dx = sigma / (pi (1 + (sigma x)^2)).
    """
    return _k.evaluate_step(_k.STEP_ARCTAN, sigma, x)[1]


class ForceLaw(ABC):
    """A nonlinear force law: an element of stiffness k exerts ``k g(w)`` at deflection w.

    ``g`` and its exact derivative are evaluated by a compiled kernel
    (``driveline._kernels``): subclasses say which (:attr:`kernel`), and the
    same kernel serves the vectorised evaluation here, the harmonic balance and
    the time integrator's stepping loop.

    Attributes
    ----------
    key : str
        Short identifier used in result tables (``"I"``, ``"II"``, ``"III"``,
        ``"exact"``, ``"cubic"``); tables and studies select on it, never on
        ``label``.
    label : str
        Name for figures and tables.
    """

    key: str = ""
    label: str = ""

    @property
    @abstractmethod
    def kernel(self) -> tuple[int, NDArray[np.float64]]:
        """(kind, four parameters) of the compiled kernel that evaluates this law."""

    @property
    def half_gap(self) -> float | None:
        """Half the clearance [m] of a backlash law (contact at +-half_gap); None otherwise."""
        return None

    @property
    def kinked(self) -> bool:
        """True when the law's slope jumps (or switches over less than 1/1000 of its clearance):
        the harmonic balance then evaluates Hill's stability at every point."""
        return False

    def pieces(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(breakpoints, slopes, offsets)`` of a piecewise-linear law: on the i-th interval
        between the sorted breakpoints, ``g(w) = slopes[i] w + offsets[i]``.

        Only piecewise-linear laws have pieces (the exact solver needs them);
        a smooth law raises ``ValueError``.
        """
        _v.fail(f"the law {self.label or type(self).__name__}", "piecewise linear (for example "
                "dl.ExactBacklash)", type(self).__name__,
                "the exact solver switches between linear pieces; solve a smoothed law with hbm or ns")

    def parameters(self) -> dict[str, Any]:
        """The law's own parameters by name (the fields it was built from)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)} if \
            dataclasses.is_dataclass(self) else {}

    def delta_and_prime(self, rho: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(g(rho), g'(rho))`` in one evaluation."""
        kind, params = self.kernel
        return _k.evaluate(kind, params, _finite_array(rho))

    def delta(self, rho: ArrayLike) -> NDArray[np.float64]:
        """g(rho): for a backlash model the mesh deflection delta(rho) [m] at relative displacement rho [m]."""
        return self.delta_and_prime(rho)[0]

    def delta_prime(self, rho: ArrayLike) -> NDArray[np.float64]:
        """Exact derivative g'(rho) [-]."""
        return self.delta_and_prime(rho)[1]


class SmoothingModel(ForceLaw):
    """Interface of a backlash model: ``delta(rho)`` [m] and ``delta_prime(rho)`` [-].

    Every backlash model has a total backlash ``b`` [m]; contact is at
    ``rho = +-b/2``.
    """

    b: float

    @property
    def half_gap(self) -> float:
        """b/2 [m]."""
        return 0.5 * self.b

    @property
    def switch_width(self) -> float:
        """Width [m] over which the model's stiffness changes from 0 to k_g at a contact point."""
        return 0.0

    @property
    def kinked(self) -> bool:
        return self.switch_width < 1e-3 * self.half_gap


@dataclass(frozen=True)
class Cubic(ForceLaw):
    """The cubic law g(w) = w^3 (the Duffing oscillator's spring; no clearance)."""

    key = "cubic"
    label = "cubic"

    @property
    def kernel(self) -> tuple[int, NDArray[np.float64]]:
        return _k.CUBIC, np.zeros(4)


@dataclass(frozen=True)
class OneSidedContact(ForceLaw):
    """A spring that acts only past a gap, on one side: ``g(w) = w - gap`` for ``w > gap``
    (``side = +1``) or ``g(w) = w + gap`` for ``w < -gap`` (``side = -1``), 0 otherwise.

    Parameters
    ----------
    gap : float
        The free travel before contact [the deflection's unit] (>= 0).
    side : {+1, -1}
        Which way the deflection closes the gap.
    """

    gap: float
    side: int = 1
    key = "contact"
    label = "one-sided contact"

    def __post_init__(self) -> None:
        _v.real("gap", self.gap, nonnegative=True)
        if self.side not in (1, -1):
            _v.fail("side", "+1 or -1 (the direction in which the deflection closes the gap)", self.side)

    @property
    def kernel(self) -> tuple[int, NDArray[np.float64]]:
        return _k.ONE_SIDED, _params(self.gap, float(self.side))

    @property
    def kinked(self) -> bool:
        return True

    def pieces(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Free (0) and in contact (slope 1), on the side of ``side``."""
        if self.side > 0:
            return np.array([self.gap]), np.array([0.0, 1.0]), np.array([0.0, -self.gap])
        return np.array([-self.gap]), np.array([1.0, 0.0]), np.array([self.gap, 0.0])


def _params(*values: float) -> NDArray[np.float64]:
    out = np.zeros(4)
    out[: len(values)] = values
    return out


@dataclass(frozen=True)
class ExactBacklash(SmoothingModel):
    """The discontinuous-stiffness backlash of Eq. (4).

    Parameters
    ----------
    b : float
        Total backlash [m] (> 0); contact at rho = +-b/2.

    Notes
    -----
    ``delta_prime`` is 0 inside the clearance and 1 in contact; at rho = +-b/2
    exactly, where the derivative does not exist, it returns 1.
    """

    b: float
    key = "exact"
    label = "exact (Eq. 4)"

    def __post_init__(self) -> None:
        _check_positive("b", self.b)

    @property
    def kernel(self) -> tuple[int, NDArray[np.float64]]:
        return _k.EXACT, _params(0.5 * self.b)

    def pieces(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Contact on the back flank (g = w + b/2), no contact (0), on the driving flank (w - b/2)."""
        h = 0.5 * self.b
        return np.array([-h, h]), np.array([1.0, 0.0, 1.0]), np.array([h, 0.0, -h])


class _SwitchedBacklash(SmoothingModel):
    """Eq. (5) with the unit step replaced by a smooth step U (Models I and II).

    delta = theta_r2 + theta_r1 U(theta_r1) - theta_r2 U(theta_r2), with
    theta_r1 = rho - b/2 and theta_r2 = rho + b/2 (Eqs. 6c, 7c).
    """

    b: float
    sigma: float
    _kind: int = -1

    def __post_init__(self) -> None:
        _check_positive("b", self.b)
        _check_positive("sigma", self.sigma)

    @property
    def kernel(self) -> tuple[int, NDArray[np.float64]]:
        return self._kind, _params(0.5 * self.b, self.sigma)

    @property
    def switch_width(self) -> float:
        """1 / sigma [m], the scale of the tanh or arctan switch."""
        return 1.0 / self.sigma


@dataclass(frozen=True)
class ModelI(_SwitchedBacklash):
    """Model I of Eq. (6): tanh switches U1(x) = (tanh(sigma x) + 1)/2.

    Parameters
    ----------
    b : float
        Total backlash [m] (> 0).
    sigma : float
        Steepness sigma_g of the switch [1/m] (> 0); the paper uses 1e10.
    """

    b: float
    sigma: float
    key = "I"
    label = "Model I (tanh)"
    _kind = _k.TANH


@dataclass(frozen=True)
class ModelII(_SwitchedBacklash):
    """Model II of Eq. (7): arctan switches U2(x) = ((2/pi) arctan(sigma x) + 1)/2.

    Parameters
    ----------
    b : float
        Total backlash [m] (> 0).
    sigma : float
        Steepness sigma_g of the switch [1/m] (> 0); the paper uses 1e10.
    """

    b: float
    sigma: float
    key = "II"
    label = "Model II (arctan)"
    _kind = _k.ARCTAN


@dataclass(frozen=True)
class ModelIII(SmoothingModel):
    """Model III of Eqs. (8-9): a polynomial of order n joins the gap to contact.

    Between B1 and B2 (and mirrored between -B2 and -B1) the deflection is
    ``alpha (rho - B1)^n``, tangent to ``rho - b/2`` at B2, with
    ``B2 = b/2 + eps2``, ``B1 = B2 - n eps2``, ``eps1 = b/2 - B1 = (n-1) eps2``,
    ``alpha = eps2 / (n eps2)^n``.

    Parameters
    ----------
    b : float
        Total backlash [m] (> 0).
    eps2 : float
        Smoothing distance beyond b/2 [m] (> 0, and (n-1) eps2 < b/2 so that B1 > 0).
    n : int
        Polynomial order, even and >= 2 (an odd order makes delta < 0 for rho
        just above B1).
    sigma : float or None
        ``None`` (default): the piecewise form of Eq. (8). A positive value
        [1/m]: the form of Eq. (9c), the pieces joined by tanh switches
        U3(x) = (tanh(sigma x) + 1)/2 of that steepness (the paper: 1e10).

    Notes
    -----
    The polynomial is evaluated as ``eps2 * ((rho - B1) / (n eps2))^n``, which
    equals ``alpha (rho - B1)^n`` but never forms ``alpha`` (about 1e126 for the
    paper's n = 20, eps2 = 1e-8 m).
    """

    b: float
    eps2: float
    n: int
    sigma: float | None = None
    key = "III"
    label = "Model III (polynomial)"

    def __post_init__(self) -> None:
        _check_positive("b", self.b)
        _check_positive("eps2", self.eps2)
        n = _v.integer("n", self.n, 2, even=True,
                       hint="an odd n makes delta negative between B1 and B2")
        object.__setattr__(self, "n", n)
        limit = self.eps2_limit(self.b, n)
        if not self.eps2 < limit:
            _v.fail("eps2", f"< b/(2(n-1)) = {limit:.3g} m for b = {self.b:g} m and n = {n} "
                    "(so that B1 = b/2 - (n-1) eps2 > 0)", self.eps2,
                    "pass a smaller eps2 or a smaller n")
        if self.sigma is not None:
            _check_positive("sigma", self.sigma)

    @staticmethod
    def eps2_limit(b: float, n: int) -> float:
        """The bound on eps2 [m]: Model III needs ``eps2 < b / (2 (n - 1))`` (so that
        ``B1 = b/2 - (n-1) eps2 > 0``: the polynomial starts inside the clearance).

        The one statement of Model III's domain; parameters, system files,
        studies and figures ask it here.
        """
        return b / (2 * (n - 1))

    # -- derived quantities (Eqs. 8b-8e) -----------------------------------
    @property
    def B2(self) -> float:
        """End of the polynomial, ``b/2 + eps2`` [m]."""
        return 0.5 * self.b + self.eps2

    @property
    def B1(self) -> float:
        """Start of the polynomial, ``B2 - n eps2`` [m]."""
        return self.B2 - self.n * self.eps2

    @property
    def eps1(self) -> float:
        """Smoothing distance before b/2, ``b/2 - B1 = (n-1) eps2`` [m]."""
        return 0.5 * self.b - self.B1

    @property
    def switch_width(self) -> float:
        """eps1 [m]: the polynomial starts this far before b/2."""
        return self.eps1

    @property
    def alpha(self) -> float:
        """Polynomial coefficient ``eps2 / (B2 - B1)^n`` [m^(1-n)] (may overflow to inf)."""
        with np.errstate(over="ignore"):
            return float(np.exp(math.log(self.eps2) - self.n * math.log(self.n * self.eps2)))

    # -- the two forms ----------------------------------------------------------
    @property
    def kernel(self) -> tuple[int, NDArray[np.float64]]:
        if self.sigma is None:
            return _k.POLY, _params(0.5 * self.b, self.eps2, self.n)
        return _k.POLY_SWITCHED, _params(0.5 * self.b, self.eps2, self.n, self.sigma)

    def delta_piecewise(self, rho: ArrayLike) -> NDArray[np.float64]:
        """delta(rho) [m] from the piecewise definition, Eq. (8a)."""
        return _k.evaluate(_k.POLY, _params(0.5 * self.b, self.eps2, self.n), _finite_array(rho))[0]

    def delta_prime_piecewise(self, rho: ArrayLike) -> NDArray[np.float64]:
        """d delta / d rho [-] from Eq. (8a)."""
        return _k.evaluate(_k.POLY, _params(0.5 * self.b, self.eps2, self.n), _finite_array(rho))[1]

    def _switched(self, rho: ArrayLike, sigma: float | None):
        if sigma is None:
            sigma = self.sigma if self.sigma is not None else 1e10
        _check_positive("sigma", sigma)
        return _k.evaluate(_k.POLY_SWITCHED, _params(0.5 * self.b, self.eps2, self.n, float(sigma)),
                           _finite_array(rho))

    def delta_switched(self, rho: ArrayLike, sigma: float | None = None) -> NDArray[np.float64]:
        """delta(rho) [m] from Eq. (9c), the pieces joined by tanh switches.

        Parameters
        ----------
        rho : array_like
            Relative displacement [m].
        sigma : float, optional
            Switch steepness [1/m]; default ``self.sigma``, else 1e10.
        """
        return self._switched(rho, sigma)[0]

    def delta_prime_switched(self, rho: ArrayLike, sigma: float | None = None) -> NDArray[np.float64]:
        """Exact derivative of :meth:`delta_switched` [-]."""
        return self._switched(rho, sigma)[1]


#: the backlash models by key (the ``key`` of each class): the one table of model names
BACKLASH_MODELS: dict[str, type[SmoothingModel]] = {
    m.key: m for m in (ExactBacklash, ModelI, ModelII, ModelIII)}
