"""Multi-harmonic balance with the alternating frequency-time (AFT) scheme.

For any system of the protocol (:class:`driveline.system.MechanicalSystem`)
the periodic response is sought as

    x(t) = a_0 + sum_{k=1}^{N} a_k cos(k Omega t) + b_k sin(k Omega t),
    Omega = omega / nu,  omega = omega_bar * omega_ref,

with nu the sub-harmonic index (nu = 1: the excitation period). The unknowns
are the real coefficients, stored per degree of freedom as
``[a_0, a_1, b_1, ..., a_N, b_N]``. The linear part is exact in the frequency
domain; the nonlinear force is evaluated at ``n_time`` equally spaced
instants of one period and projected back (AFT), and so is its Jacobian, so
the residual's derivatives with respect to the coefficients and to omega_bar
are analytic (no finite differences inside the solver).

Newton works in scaled unknowns (each DOF divided by the system's
``x_scale``, when it has one) with the residual divided by the norm of the
forcing, so the convergence criterion ``residual <= tol`` is relative.

Entry points: :func:`solve` (one frequency, finding the solution on its own
by a homotopy in the excitation amplitude) and :func:`sweep` (continuation in
omega_bar, see :mod:`driveline.continuation`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import pandas as pd
import scipy.linalg as sla
from numpy.typing import NDArray

from . import spectra
from ._newton import newton
from .system import MechanicalSystem

__all__ = ["HarmonicBalance", "HBMResult", "solve", "sweep", "default_n_time"]


def default_n_time(harmonics: int) -> int:
    """Default samples per period: the power of two >= 64 N (at least 256)."""
    return max(256, 2 ** math.ceil(math.log2(64 * harmonics)))


def _check_int(name: str, value: Any, minimum: int, hint: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}; {hint}")
    return int(value)


def _check_omega_bar(omega_bar: Any) -> float:
    try:
        w = float(omega_bar)
    except (TypeError, ValueError):
        raise ValueError(f"omega_bar must be a positive number, got {omega_bar!r}") from None
    if not (math.isfinite(w) and w > 0):
        raise ValueError(f"omega_bar must be a positive finite number, got {omega_bar!r}")
    return w


class HarmonicBalance:
    """The HBM discretisation of one system: operators, residual and Jacobians.

    Parameters
    ----------
    system : MechanicalSystem
        The system (reduced driveline, oscillator, linear test system...).
    harmonics : int
        Number of harmonics N (>= 1).
    nu : int
        Sub-harmonic index (>= 1): harmonics of omega / nu.
    n_time : int, optional
        Time samples per period for the AFT: a power of two >= 2N + 1;
        default :func:`default_n_time`.
    """

    def __init__(
        self, system: MechanicalSystem, harmonics: int, nu: int = 1, n_time: int | None = None
    ) -> None:
        if not isinstance(system, MechanicalSystem):
            raise ValueError(
                "system must implement the system protocol (M, C, K, excitation, omega_ref, "
                "nonlinear_force, nonlinear_jacobian), e.g. dl.Driveline(p, backlash)"
            )
        N = _check_int("harmonics", harmonics, 1, "pass the number of harmonics, e.g. harmonics=6")
        nu = _check_int("nu", nu, 1, "pass nu=1 for period-1 responses, 2 for period-2, ...")
        if n_time is None:
            n_time = default_n_time(N)
        n_time = _check_int("n_time", n_time, 2 * N + 1, f"pass at least 2N+1 = {2 * N + 1} samples")
        if n_time & (n_time - 1):
            raise ValueError(f"n_time must be a power of two, got {n_time}; e.g. n_time={2 ** math.ceil(math.log2(n_time))}")
        self.system, self.N, self.nu, self.n_time = system, N, nu, n_time
        self.ndof = system.ndof
        self.nc = 2 * N + 1
        self.size = self.ndof * self.nc
        tau = 2 * np.pi * np.arange(n_time) / n_time
        k = np.arange(1, N + 1)
        E = np.empty((n_time, self.nc))
        E[:, 0] = 1.0
        E[:, 1::2] = np.cos(np.outer(tau, k))
        E[:, 2::2] = np.sin(np.outer(tau, k))
        self.E = E  # coefficients -> samples
        P = E.T * (2.0 / n_time)
        P[0] /= 2.0
        self.P = P  # samples -> coefficients (exact for trig polynomials of order < n_time/2)
        # derivative operator on the coefficients of one DOF, for Omega = 1
        D = np.zeros((self.nc, self.nc))
        for kk in k:
            D[2 * kk - 1, 2 * kk] = kk
            D[2 * kk, 2 * kk - 1] = -kk
        self.D = D
        self.D2 = D @ D
        M, C, K = (np.asarray(a, dtype=float) for a in (system.M, system.C, system.K))
        I = np.eye(self.nc)
        self._LK = np.kron(K, I)
        self._LC = np.kron(C, self.D)
        self._LM = np.kron(M, self.D2)
        # forcing: harmonic j of omega is harmonic j*nu of Omega
        ex = system.excitation
        F0 = np.zeros((self.ndof, self.nc))
        F0[:, 0] = ex.mean
        F1 = np.zeros((self.ndof, self.nc))
        for j, amp in ex.harmonics.items():
            kk = j * nu
            if kk > N:
                raise ValueError(
                    f"the excitation has harmonic {j} (harmonic {kk} of omega/nu); "
                    f"pass harmonics >= {kk}"
                )
            F1[:, 2 * kk - 1] += amp.real
            F1[:, 2 * kk] += -amp.imag
        self.F_mean = F0.ravel()
        self.F_harm = F1.ravel()
        self.f_scale = float(np.linalg.norm(self.F_mean + self.F_harm)) or 1.0
        xs = getattr(system, "x_scale", None)
        xs = np.ones(self.ndof) if xs is None else np.asarray(xs, dtype=float)
        if xs.shape != (self.ndof,) or not np.all(xs > 0):
            raise ValueError(f"system.x_scale must be {self.ndof} positive numbers, got {xs!r}")
        self.scale = np.repeat(xs, self.nc)
        self._blocks = self._nonzero_blocks()

    # -- helpers ----------------------------------------------------------------
    def omega(self, omega_bar: float) -> float:
        """Excitation circular frequency [rad/s]."""
        return omega_bar * self.system.omega_ref

    def Omega(self, omega_bar: float) -> float:
        """Fundamental of the expansion, omega / nu [rad/s]."""
        return self.omega(omega_bar) / self.nu

    def _nonzero_blocks(self) -> list[tuple[int, int]]:
        """Jacobian blocks that can be nonzero: pairs of the system's ``nonlinear_dofs``
        (all DOFs if the system does not say)."""
        dofs = getattr(self.system, "nonlinear_dofs", None)
        dofs = tuple(range(self.ndof)) if dofs is None else tuple(dofs)
        self._nl_dofs = dofs
        return [(i, j) for i in dofs for j in dofs]

    def linear_operator(self, omega_bar: float) -> NDArray[np.float64]:
        """The linear part L(Omega) = K + Omega C D + Omega^2 M D^2 (Kronecker form)."""
        W = self.Omega(omega_bar)
        return self._LK + W * self._LC + W * W * self._LM

    def time_samples(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """x at the n_time AFT instants, shape (ndof, n_time), from coefficients z (physical)."""
        return z.reshape(self.ndof, self.nc) @ self.E.T

    def residual(
        self, z: NDArray[np.float64], omega_bar: float, amp: float = 1.0, jacobian: bool = True
    ) -> tuple[NDArray, NDArray | None, NDArray | None, NDArray | None]:
        """Residual and its derivatives in physical units.

        Parameters
        ----------
        z : ndarray, shape (ndof * (2N+1),)
            Coefficients [DOF units].
        omega_bar : float
            Normalised excitation frequency.
        amp : float
            Factor on the harmonic part of the forcing (the mean is kept);
            1 is the physical problem, 0 the static one (homotopy parameter).
        jacobian : bool
            Also return the derivatives.

        Returns
        -------
        R : ndarray
            ``L z + f_nl(z) - F_mean - amp F_harm`` [force units].
        dR_dz : ndarray or None
            Jacobian with respect to z.
        dR_domega_bar : ndarray or None
        dR_damp : ndarray or None
        """
        L = self.linear_operator(omega_bar)
        X = self.time_samples(z)
        both = getattr(self.system, "nonlinear_force_and_jacobian", None)
        if jacobian and both is not None:
            fnl, Jt = both(X)
        else:
            fnl = self.system.nonlinear_force(X)
            Jt = self.system.nonlinear_jacobian(X) if jacobian else None
        R = L @ z - self.F_mean - amp * self.F_harm
        nc = self.nc
        for i in self._nl_dofs:
            R[i * nc:(i + 1) * nc] += self.P @ fnl[i]
        if not jacobian:
            return R, None, None, None
        J = L.copy()
        for i, j in self._blocks:
            J[i * nc:(i + 1) * nc, j * nc:(j + 1) * nc] += self.P @ (Jt[i, j][:, None] * self.E)
        W = self.Omega(omega_bar)
        dW = self.system.omega_ref / self.nu
        dL = (self._LC + 2.0 * W * self._LM) * dW
        return R, J, dL @ z, -self.F_harm

    # -- scaled problem used by Newton and the continuation ---------------------
    def scaled(self, omega_bar: float | None = None, amp: float | None = None):
        """Residual in scaled unknowns ``u = z / scale`` and scaled residual ``R / f_scale``.

        Returns a function ``f(u, lam) -> (r, dr/du, dr/dlam)``; ``lam`` is
        omega_bar if ``omega_bar`` is None, else the amplitude factor.
        """
        s, fs = self.scale, self.f_scale

        def fun(u: NDArray, lam: float):
            w = lam if omega_bar is None else omega_bar
            a = (1.0 if amp is None else amp) if omega_bar is None else lam
            R, J, dw, da = self.residual(u * s, w, a)
            return R / fs, J * s[None, :] / fs, (dw if omega_bar is None else da) / fs

        return fun

    # -- initial guesses -----------------------------------------------------------
    def linear_guess(self, omega_bar: float, amp: float = 1.0) -> NDArray[np.float64]:
        """Coefficients of the linearised system (nonlinear force linearised at x = x_ref).

        The nonlinear force is replaced by its tangent at the static reference
        state ``system.x_ref`` (if the system has one, else 0), which for the
        driveline is the gear pressed on its driving flank.
        """
        x0 = np.asarray(getattr(self.system, "x_ref", np.zeros(self.ndof)), dtype=float)
        f0 = self.system.nonlinear_force(x0[:, None])[:, 0]
        K0 = self.system.nonlinear_jacobian(x0[:, None])[:, :, 0]
        L = self.linear_operator(omega_bar) + np.kron(K0, np.eye(self.nc))
        rhs = self.F_mean + amp * self.F_harm
        # f_nl(x) ~ f0 + K0 (x - x0): move the constant part to the right-hand side
        c = np.zeros((self.ndof, self.nc))
        c[:, 0] = f0 - K0 @ x0
        rhs = rhs - c.ravel()
        try:
            return np.linalg.solve(L, rhs)
        except np.linalg.LinAlgError:
            return np.linalg.lstsq(L, rhs, rcond=None)[0]

    # -- stability (Hill's method) --------------------------------------------------
    def hill_exponents(self, z: NDArray[np.float64], omega_bar: float) -> NDArray[np.complex128]:
        """Floquet exponents by Hill's method [1/s]: the 2 ndof eigenvalues closest to the real axis.

        The perturbation ``y = exp(s t) sum_k Y_k e^{i k Omega t}`` of the
        periodic solution gives the quadratic eigenproblem
        ``(J0 + s Delta1 + s^2 Delta2) Y = 0`` with J0 the HBM Jacobian,
        Delta1 = C (x) I + 2 Omega M (x) D and Delta2 = M (x) I.
        """
        _, J0, _, _ = self.residual(z, omega_bar)
        W = self.Omega(omega_bar)
        I = np.eye(self.nc)
        M = np.asarray(self.system.M, dtype=float)
        C = np.asarray(self.system.C, dtype=float)
        D1 = np.kron(C, I) + 2.0 * W * np.kron(M, self.D)
        n = self.size
        # first-order form in [Y, sY]: the mass M (x) I is invertible, so a
        # standard eigenproblem of size 2n
        D2inv = np.kron(np.linalg.inv(M), I)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-D2inv @ J0, -D2inv @ D1]])
        s = np.linalg.eigvals(A)
        order = np.argsort(np.abs(s.imag))
        return s[order[: 2 * self.ndof]]

    # -- results ---------------------------------------------------------------------
    def evaluate(self, z: NDArray[np.float64], t: NDArray[np.float64], omega_bar: float) -> NDArray:
        """x(t) [DOF units] at times t [s] from coefficients z; shape (ndof, t.size)."""
        W = self.Omega(omega_bar)
        k = np.arange(1, self.N + 1)
        ph = np.outer(k, W * np.asarray(t, dtype=float))
        Z = z.reshape(self.ndof, self.nc)
        return Z[:, :1] + Z[:, 1::2] @ np.cos(ph) + Z[:, 2::2] @ np.sin(ph)


@dataclass
class HBMResult:
    """A harmonic balance solution at one frequency (scipy-style result).

    Attributes
    ----------
    coefficients : ndarray, shape (ndof, 2N+1)
        ``[a_0, a_1, b_1, ..., a_N, b_N]`` per DOF [DOF units: rad, m, rad].
    omega_bar, omega : float
        Normalised and circular [rad/s] excitation frequency.
    harmonics, nu, n_time : int
        The discretisation.
    success : bool
    status : int
        0 converged; 1 maximum iterations; 2 line search failed; 3 singular
        Jacobian; 4 non-finite values; 5 homotopy did not reach full amplitude.
    message : str
    iterations, nfev, njev : int
        Newton iterations and residual/Jacobian evaluations (all stages).
    residual : float
        ``||R|| / ||F||`` at the returned coefficients.
    floquet_exponents : ndarray or None
        Hill's exponents [1/s], if stability was computed.
    stable : bool or None
        All exponents with real part < 0 (up to 1e-6 Omega).
    """

    hb: HarmonicBalance = field(repr=False)
    coefficients: NDArray[np.float64]
    omega_bar: float
    success: bool
    status: int
    message: str
    iterations: int = 0
    nfev: int = 0
    njev: int = 0
    residual: float = math.nan
    floquet_exponents: NDArray[np.complex128] | None = None
    stable: bool | None = None

    @property
    def omega(self) -> float:
        return self.hb.omega(self.omega_bar)

    @property
    def harmonics(self) -> int:
        return self.hb.N

    @property
    def nu(self) -> int:
        return self.hb.nu

    @property
    def n_time(self) -> int:
        return self.hb.n_time

    @property
    def period(self) -> float:
        """Response period nu 2 pi / omega [s]."""
        return self.nu * 2 * math.pi / self.omega

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """x(t) [DOF units], shape (ndof, t.size)."""
        return self.hb.evaluate(self.coefficients.ravel(), np.atleast_1d(t), self.omega_bar)

    def time_history(self, n_points: int = 4096) -> pd.DataFrame:
        """One period sampled at ``n_points`` instants (endpoint excluded).

        Columns: ``t`` [s], every DOF (for the driveline ``delta1`` [rad],
        ``delta2`` [m], ``delta3`` [rad]) and, if the system has a mesh,
        ``F_gu`` [N]. The extremes of the returned F_gu differ from the true
        ones by less than ``1e-6`` relative for the default 4096 points (the
        response is a trigonometric polynomial of order N; see :meth:`stats`,
        which refines them).
        """
        n_points = _check_int("n_points", n_points, 2 * self.harmonics + 1, "pass more points")
        t = np.arange(n_points) * self.period / n_points
        x = self(t)
        data = {"t": t}
        for name, row in zip(self.hb.system.dof_names, x):
            data[name] = row
        if hasattr(self.hb.system, "mesh_force"):
            data["F_gu"] = self.hb.system.mesh_force(x[1])
        return pd.DataFrame(data)

    def _refined_extremes(self, dof: int, n_points: int = 4096) -> tuple[float, float]:
        """Min and max of one DOF over a period, refined by a parabola through the
        three samples around each sampled extreme (the response is a smooth
        trigonometric polynomial, so this is accurate to far below 1e-9 relative)."""
        t = np.arange(n_points) * self.period / n_points
        x = self(t)[dof]
        out = []
        for sign in (1.0, -1.0):
            i = int(np.argmin(sign * x))
            y0, y1, y2 = x[i - 1], x[i], x[(i + 1) % n_points]
            den = y0 - 2 * y1 + y2
            out.append(y1 - 0.125 * (y2 - y0) ** 2 / den if den != 0 else y1)
        return out[0], out[1]

    def stats(self) -> dict[str, Any]:
        """The sweep-table columns of this solution (see :func:`driveline.spectra.period_stats`)."""
        return spectra.solution_stats(self.hb.system, self.time_history(),
                                      self._refined_extremes(0), self._refined_extremes(1))

    def row(self) -> dict[str, Any]:
        """One row of a sweep table."""
        row = {"omega_bar": self.omega_bar}
        row.update(self.stats())
        row.update(converged=self.success, stable=self.stable, iterations=self.iterations,
                   residual=self.residual)
        return row


def _result(hb: HarmonicBalance, u: NDArray, omega_bar: float, nres, stability: bool,
            status: int | None = None, message: str | None = None, counters=(0, 0, 0)) -> HBMResult:
    z = u * hb.scale
    R, _, _, _ = hb.residual(z, omega_bar, jacobian=False)
    res = float(np.linalg.norm(R) / hb.f_scale)
    it, nf, nj = counters
    out = HBMResult(
        hb=hb, coefficients=z.reshape(hb.ndof, hb.nc), omega_bar=omega_bar,
        success=nres.success if status is None else status == 0,
        status=nres.status if status is None else status,
        message=nres.message if message is None else message,
        iterations=it + nres.iterations, nfev=nf + nres.nfev, njev=nj + nres.njev, residual=res,
    )
    if stability and out.success:
        s = hb.hill_exponents(z, omega_bar)
        out.floquet_exponents = s
        out.stable = bool(np.all(s.real < 1e-6 * hb.Omega(omega_bar)))
    return out


def solve(
    system: MechanicalSystem,
    omega_bar: float,
    harmonics: int = 6,
    nu: int = 1,
    n_time: int | None = None,
    guess: NDArray[np.float64] | HBMResult | None = None,
    tol: float = 1e-10,
    max_iter: int = 40,
    homotopy: bool = True,
    stability: bool = True,
) -> HBMResult:
    """Periodic response at one frequency by harmonic balance.

    Parameters
    ----------
    system : MechanicalSystem
        For example ``dl.Driveline(p, dl.ModelIII(b=p.b, eps2=p.eps2, n=p.n))``.
    omega_bar : float
        Excitation frequency normalised by ``system.omega_ref`` (> 0).
    harmonics : int
        Number of harmonics N (>= 1).
    nu : int
        Sub-harmonic index (>= 1).
    n_time : int, optional
        AFT samples per period (power of two >= 2N+1); default 64 N rounded up.
    guess : ndarray or HBMResult, optional
        Initial coefficients (shape (ndof, 2N+1) or flat). Without one, Newton
        starts from the linearised solution and, if that fails and
        ``homotopy`` is True, the solution is continued from the static one
        (excitation amplitude 0) to full amplitude by pseudo-arclength.
    tol : float
        Tolerance on ``||R|| / ||F||``.
    max_iter : int
        Newton iterations per solve.
    homotopy : bool
        Allow the amplitude homotopy.
    stability : bool
        Compute Hill's Floquet exponents of the solution.

    Returns
    -------
    HBMResult
        Never raises on non-convergence: check ``success`` and ``message``.
    """
    omega_bar = _check_omega_bar(omega_bar)
    hb = HarmonicBalance(system, harmonics, nu, n_time)
    fun = hb.scaled(omega_bar=omega_bar)
    f = lambda u: fun(u, 1.0)[:2]  # noqa: E731
    if guess is not None:
        z0 = guess.coefficients.ravel() if isinstance(guess, HBMResult) else np.asarray(guess, float).ravel()
        if z0.size != hb.size:
            raise ValueError(f"guess must have {hb.size} coefficients (ndof * (2N+1)), got {z0.size}")
        nres = newton(f, z0 / hb.scale, tol, max_iter)
        if nres.success or not homotopy:
            return _result(hb, nres.x, omega_bar, nres, stability)
    nres = newton(f, hb.linear_guess(omega_bar) / hb.scale, tol, max_iter)
    if nres.success or not homotopy:
        return _result(hb, nres.x, omega_bar, nres, stability)
    counters = (nres.iterations, nres.nfev, nres.njev)
    # homotopy in the excitation amplitude, from the static solution
    from .continuation import pseudo_arclength

    static = newton(lambda u: fun(u, 0.0)[:2], hb.linear_guess(omega_bar, amp=0.0) / hb.scale,
                    tol, max_iter)
    if not static.success:
        return _result(hb, static.x, omega_bar, static, stability, status=5,
                       message=f"homotopy: the static solution failed ({static.message})",
                       counters=counters)
    path = pseudo_arclength(fun, static.x, 0.0, (0.0, 1.0), tol=tol, h0=0.05, h_max=0.2,
                            max_steps=2000)
    # the continuation evaluates residual and Jacobian together
    it = counters[0] + static.iterations + path.iterations
    nf = counters[1] + static.nfev + path.nfev
    nj = counters[2] + static.njev + path.nfev
    if path.reached_end:
        end = newton(f, path.u[-1], tol, max_iter)
        return _result(hb, end.x, omega_bar, end, stability, counters=(it, nf, nj))
    return _result(hb, path.u[-1], omega_bar, nres, stability, status=5,
                   message=f"homotopy did not reach full amplitude: {path.message}",
                   counters=(it, nf, nj))


@dataclass
class Sweep:
    """A frequency sweep by harmonic balance (see :func:`sweep`).

    Attributes
    ----------
    points : list of HBMResult
        Accepted solutions in the order of the path (omega_bar may turn back at folds).
    success : bool
        The path reached the end of the requested range.
    status : int
        0 reached the end; 1 step size fell below its minimum; 2 maximum
        number of steps; 3 the start point did not converge.
    message : str
    folds : list of float
        omega_bar where the path turned (pseudo-arclength only).
    settings : dict
        Every setting used.
    """

    points: list[HBMResult]
    success: bool
    status: int
    message: str
    folds: list[float] = field(default_factory=list)
    settings: dict[str, Any] = field(default_factory=dict)
    failures: list[dict[str, Any]] = field(default_factory=list)
    segments: list[int] | None = None

    def to_frame(self) -> pd.DataFrame:
        """One row per solution point; columns as in DESIGN.md (SI units), plus
        ``segment``: the stretch of the path a point belongs to (a restart after
        a failure starts a new one; plots do not join segments)."""
        rows = [p.row() for p in self.points]
        df = pd.DataFrame(rows, columns=FRAME_COLUMNS)
        df["segment"] = self.segments if self.segments is not None else 0
        return df


FRAME_COLUMNS = [
    "omega_bar", "delta1_max", "delta1_mean", "delta1_min", "delta2_max", "delta2_mean",
    "delta2_min", "delta2_rms", "force_max", "force_min", "regime", "converged", "stable",
    "iterations", "residual",
]


def sweep(
    system: MechanicalSystem,
    omega_bar: tuple[float, float] = (0.5, 1.5),
    harmonics: int = 6,
    nu: int = 1,
    n_time: int | None = None,
    method: str = "arclength",
    direction: str = "up",
    step: float | None = None,
    tol: float = 1e-10,
    max_iter: int = 8,
    stability: bool = True,
    max_steps: int = 5000,
    h_min: float = 1e-6,
    h_max: float | None = None,
    restart: bool = False,
    stop_on_failure: bool = False,
    progress: Callable[[float], None] | None = None,
) -> Sweep:
    """Frequency sweep of the periodic response by harmonic balance.

    Parameters
    ----------
    system : MechanicalSystem
    omega_bar : (float, float)
        The range ``(low, high)``, 0 < low < high.
    harmonics, nu, n_time
        As in :func:`solve`.
    method : {"arclength", "natural"}
        ``"arclength"``: pseudo-arclength continuation with step control, fold
        passage. ``"natural"``: fixed omega_bar steps of size ``step``, each
        started from the previous solution (a failed point is recorded in
        ``failures`` and skipped).
    direction : {"up", "down"}
        Sweep from low to high or from high to low.
    step : float, optional
        Initial (arclength) or fixed (natural) step in omega_bar; default 0.005.
    tol, max_iter
        Newton tolerance on ``||R||/||F||`` and iterations per point.
    stability : bool
        Hill's exponents at every point.
    max_steps : int
        Maximum continuation steps.
    h_min, h_max : float
        Limits of the arclength step, measured in the scaled unknowns (each
        coordinate divided by ``system.x_scale``) and omega_bar; ``h_max``
        defaults to 10 * step.
    restart : bool
        On a failure, try a fresh :func:`solve` (linearised guess, then the
        amplitude homotopy) a step further on, up to 20 steps, and continue
        from the first success; the skipped range is listed in ``failures``
        and the sweep's ``success`` stays False. Without it (default) the
        sweep stops (arclength) or keeps the last converged guess (natural).
    stop_on_failure : bool
        Natural stepping: stop at the first point that does not converge.
    progress : callable, optional
        Called with the current omega_bar after every accepted point.

    Returns
    -------
    Sweep
    """
    if method not in ("arclength", "natural"):
        raise ValueError(f"method must be 'arclength' or 'natural', got {method!r}")
    try:
        lo, hi = (float(v) for v in omega_bar)
    except (TypeError, ValueError):
        raise ValueError(f"omega_bar must be a pair (low, high), got {omega_bar!r}") from None
    for w in (lo, hi):
        _check_omega_bar(w)
    if not lo < hi:
        raise ValueError(
            f"omega_bar range ({lo}, {hi}) is empty or reversed; pass (low, high) with low < high "
            "and direction='down' to sweep downwards"
        )
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    w0, w1 = (lo, hi) if direction == "up" else (hi, lo)
    step = 0.005 if step is None else float(step)
    if not (step > 0 and math.isfinite(step)):
        raise ValueError(f"step must be > 0, got {step!r}")
    hb = HarmonicBalance(system, harmonics, nu, n_time)
    settings = dict(omega_bar=(lo, hi), direction=direction, harmonics=hb.N, nu=hb.nu,
                    n_time=hb.n_time, method=method, step=step, tol=tol, max_iter=max_iter, h_min=h_min, h_max=h_max,
                    restart=restart)
    first = solve(system, w0, harmonics, nu, hb.n_time, tol=tol, stability=stability)
    if not first.success:
        return Sweep([], False, 3, f"start point omega_bar = {w0} did not converge: {first.message}",
                     settings=settings)
    if method == "natural":
        return _natural_sweep(hb, first, w0, w1, step, tol, max_iter, stability, progress, settings,
                              restart, stop_on_failure)
    from .continuation import pseudo_arclength

    fun = hb.scaled()
    direction = 1.0 if w1 > w0 else -1.0
    h_max = h_max if h_max is not None else 10 * step
    pts: list[HBMResult] = []
    failures: list[dict[str, Any]] = []
    folds: list[float] = []
    segments: list[int] = []
    start, w_start = first, w0
    while True:
        path = pseudo_arclength(
            fun, start.coefficients.ravel() / hb.scale, w_start, (w_start, w1), tol=tol, h0=step,
            h_min=h_min, h_max=h_max, max_steps=max_steps, max_iter=max_iter, target_iter=4,
            progress=progress,
        )
        folds += path.folds
        pts += [_accepted(hb, u, lam, it, stability) for u, lam, it in zip(path.u, path.lam, path.iters)]
        segments += [segments[-1] + 1 if segments else 0] * len(path.u)
        if path.reached_end or not restart or path.status == 3:
            break
        w_fail = path.lam[-1]
        failures.append({"omega_bar": float(w_fail), "status": path.status, "message": path.message,
                         "residual": math.nan})
        start = None
        for k in range(1, 21):
            w_try = w_fail + direction * k * step
            if (w_try - w1) * direction > 0:
                break
            r = solve(system, w_try, harmonics, nu, hb.n_time, guess=pts[-1], tol=tol,
                      stability=False)
            if r.success:
                start, w_start = r, w_try
                break
            failures.append({"omega_bar": float(w_try), "status": r.status, "message": r.message,
                             "residual": r.residual})
        if start is None:
            break
    ok = path.reached_end and not failures
    if failures and path.reached_end:
        status, message = 4, (f"reached the end after restarts; {len(failures)} failed attempts "
                              f"between omega_bar = {failures[0]['omega_bar']:.4g} and "
                              f"{failures[-1]['omega_bar']:.4g}")
    else:
        status, message = path.status, path.message
    return Sweep(pts, ok, status, message, folds=folds, settings=settings, failures=failures,
                 segments=segments)


def _accepted(hb: HarmonicBalance, u: NDArray, lam: float, iters: int, stability: bool) -> HBMResult:
    """HBMResult of a point accepted by the continuation."""
    res = HBMResult(hb=hb, coefficients=(u * hb.scale).reshape(hb.ndof, hb.nc), omega_bar=float(lam),
                    success=True, status=0, message="converged", iterations=int(iters))
    R, _, _, _ = hb.residual(res.coefficients.ravel(), res.omega_bar, jacobian=False)
    res.residual = float(np.linalg.norm(R) / hb.f_scale)
    if stability:
        s = hb.hill_exponents(res.coefficients.ravel(), res.omega_bar)
        res.floquet_exponents = s
        res.stable = bool(np.all(s.real < 1e-6 * hb.Omega(res.omega_bar)))
    return res


def _natural_sweep(hb, first, w0, w1, step, tol, max_iter, stability, progress, settings,
                   restart, stop_on_failure=False) -> Sweep:
    n = int(math.floor(abs(w1 - w0) / step + 1e-9))
    grid = w0 + np.sign(w1 - w0) * step * np.arange(n + 1)
    if abs(grid[-1] - w1) > 1e-12:
        grid = np.append(grid, w1)
    pts = [first]
    segments = [0]
    failures = []
    last = first
    for w in grid[1:]:
        fun = hb.scaled(omega_bar=float(w))
        nres = newton(lambda u: fun(u, 1.0)[:2], last.coefficients.ravel() / hb.scale, tol, max_iter)
        if nres.success:
            last = _result(hb, nres.x, float(w), nres, stability)
        elif restart:
            fresh = solve(hb.system, float(w), hb.N, hb.nu, hb.n_time, tol=tol, stability=stability)
            if fresh.success:
                failures.append({"omega_bar": float(w), "status": nres.status,
                                 "message": "from the previous point: " + nres.message
                                 + "; recovered by a fresh solve", "residual": nres.residual})
                last = fresh
        if nres.success or (restart and last.omega_bar == float(w)):
            pts.append(last)
            segments.append(len(failures))
            if progress is not None:
                progress(float(w))
        else:
            failures.append({"omega_bar": float(w), "status": nres.status, "message": nres.message,
                             "residual": nres.residual})
            if stop_on_failure:
                break
    ok = not failures
    missing = len(grid) - len(pts)
    msg = ("all points converged" if ok else
           f"{missing} of {len(grid)} points did not converge ({len(failures)} failures from the previous point)")
    return Sweep(pts, ok, 0 if ok else 1, msg, settings=settings, failures=failures,
                 segments=segments)
