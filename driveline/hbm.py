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

from . import _kernels, _stability, linear, response
from . import _validate as _v
from ._newton import MESSAGES as NEWTON_MESSAGES
from ._newton import newton
from .continuation import MAX_STEPS, STEP_MIN, TURNED_BACK, pseudo_arclength
from .continuation import MESSAGES as PATH_MESSAGES
from .system import MechanicalSystem

__all__ = ["HarmonicBalance", "HBMResult", "HBMSweep", "Sweep", "solve", "sweep", "default_n_time",
           "RESULT_STATUS", "SWEEP_STATUS"]

#: HBMResult.status: what each value means (the words of the docstring and the messages)
RESULT_STATUS = {**NEWTON_MESSAGES, 5: "the amplitude homotopy did not reach full amplitude"}

#: HBMSweep.status: what each value means
SWEEP_STATUS = {
    0: "reached the end of the range; every point converged from its neighbour",
    1: "reached the end of the range, with failed points skipped or restarts (see failures)",
    2: "stopped: the continuation step fell below h_min",
    3: "stopped: the maximum number of continuation steps was reached",
    4: "stopped: the branch turned back and left the range through its start",
    5: "stopped: the start point did not converge",
    6: "stopped at the first point that did not converge (stop_on_failure)",
}


def default_n_time(harmonics: int) -> int:
    """Default samples per period: the power of two >= 64 N (at least 256)."""
    return max(256, 2 ** math.ceil(math.log2(64 * harmonics)))


def _check_int(name: str, value: Any, minimum: int, hint: str) -> int:
    return _v.integer(name, value, minimum, hint=hint)


def _check_omega_bar(omega_bar: Any) -> float:
    return _v.positive_float("omega_bar", omega_bar)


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
            _v.fail("system", "a system of the protocol (M, C, K, excitation, omega_ref, elements, "
                    "outputs, ...)", type(system).__name__,
                    "derive from driveline.system.System, e.g. dl.Driveline(p)")
        N = _check_int("harmonics", harmonics, 1, "pass the number of harmonics, e.g. harmonics=6")
        nu = _check_int("nu", nu, 1, "pass nu=1 for period-1 responses, 2 for period-2, ...")
        if n_time is None:
            n_time = default_n_time(N)
        n_time = _check_int("n_time", n_time, 2 * N + 1, f"pass at least 2N+1 = {2 * N + 1} samples")
        if n_time & (n_time - 1):
            _v.fail("n_time", "a power of two", n_time, f"e.g. n_time={2 ** math.ceil(math.log2(n_time))}")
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
                _v.fail("harmonics", f">= {kk} (the excitation has harmonic {j}, harmonic {kk} of "
                        "omega/nu)", N)
            F1[:, 2 * kk - 1] += amp.real
            F1[:, 2 * kk] += -amp.imag
        self.F_mean = F0.ravel()
        self.F_harm = F1.ravel()
        self.f_scale = float(np.linalg.norm(self.F_mean + self.F_harm)) or 1.0
        xs = np.asarray(system.x_scale, dtype=float)
        if xs.shape != (self.ndof,) or not np.all(xs > 0):
            _v.fail("system.x_scale", f"{self.ndof} positive numbers", xs)
        self.scale = np.repeat(xs, self.nc)
        # the nonlinear elements: deflections w = D x, forces D^T k g(w)
        self._Del = np.asarray(system.element_directions, dtype=float)
        self._kel = np.asarray(system.element_stiffness, dtype=float)
        self._kernels = [(int(k), np.ascontiguousarray(kp, dtype=float)) for k, kp in
                         (e.law.kernel for e in system.elements)]
        self._nl_dofs = tuple(system.nonlinear_dofs)
        self._blocks = [(i, j) for i in self._nl_dofs for j in self._nl_dofs
                        if np.any(self._Del[:, i] * self._Del[:, j])]
        self._aft_tables()
        # Hill's method: the constant parts of its quadratic eigenproblem
        self._MinvI = np.kron(np.linalg.inv(M), I)
        self._CI = np.kron(C, I)
        self._MD = np.kron(M, self.D)

    # -- the alternating frequency-time transforms, by FFT --------------------------
    def _aft_tables(self) -> None:
        """Tables for ``P diag(j) E`` (the Jacobian block of a force whose derivative at the
        samples is j) from the cosine and sine sums ``C_m = mean(j cos(m tau))`` and
        ``S_m = mean(j sin(m tau))``, m = -2N..2N: the block is ``C_{k-l} + C_{k+l}``
        (row cos k, column cos l), ``S_{k+l} - S_{k-l}`` (cos k, sin l),
        ``S_{k+l} + S_{k-l}`` (sin k, cos l), ``C_{k-l} - C_{k+l}`` (sin k, sin l),
        ``C_l``, ``S_l`` in the mean row and ``2 C_k``, ``2 S_k`` in the mean column.
        The sums are exact DFT sums for any m, so the block is exact even when
        2N exceeds n_time / 2."""
        nc, N = self.nc, self.N
        tau = 2 * np.pi * np.arange(self.n_time) / self.n_time
        m = np.arange(2 * N + 1)
        # rows 0..2N: C_m; rows 2N+1..4N+1: S_m
        self._CS = np.vstack([np.cos(np.outer(m, tau)), np.sin(np.outer(m, tau))]) / self.n_time

        def C(mm: int) -> tuple[int, float]:
            return abs(mm), 1.0

        def S(mm: int) -> tuple[int, float]:
            return 2 * N + 1 + abs(mm), (1.0 if mm >= 0 else -1.0)

        def coefficient(r: int) -> tuple[str, int]:
            return ("mean", 0) if r == 0 else (("cos", (r + 1) // 2) if r % 2 else ("sin", r // 2))

        rows = np.zeros((4, nc, nc), dtype=int)
        coefs = np.zeros((4, nc, nc))
        for r in range(nc):
            tr, k = coefficient(r)
            for c in range(nc):
                tc, l = coefficient(c)
                if tr == "mean":
                    entries = [(C(l), 1.0)] if tc != "sin" else [(S(l), 1.0)]
                elif tc == "mean":
                    entries = [(C(k), 2.0)] if tr == "cos" else [(S(k), 2.0)]
                elif (tr, tc) == ("cos", "cos"):
                    entries = [(C(k - l), 1.0), (C(k + l), 1.0)]
                elif (tr, tc) == ("cos", "sin"):
                    entries = [(S(k + l), 1.0), (S(k - l), -1.0)]
                elif (tr, tc) == ("sin", "cos"):
                    entries = [(S(k + l), 1.0), (S(k - l), 1.0)]
                else:
                    entries = [(C(k - l), 1.0), (C(k + l), -1.0)]
                for t, ((row, sign), f) in enumerate(entries):
                    rows[t, r, c], coefs[t, r, c] = row, sign * f
        self._th = list(zip(coefs, rows))

    #: above this size (nc * n_time) the FFT forms of synthesis and analysis beat the products
    _FFT_TRANSFORM = 65536

    def _synthesis(self, coef: NDArray[np.float64]) -> NDArray[np.float64]:
        """Samples at the n_time instants of the trigonometric polynomials in the rows of ``coef``."""
        if self.nc * self.n_time <= self._FFT_TRANSFORM:
            return coef @ self.E.T
        nt, N = self.n_time, self.N
        spec = np.zeros((coef.shape[0], nt // 2 + 1), dtype=complex)
        spec[:, 0] = coef[:, 0] * nt
        spec[:, 1:N + 1] = (coef[:, 1::2] - 1j * coef[:, 2::2]) * (0.5 * nt)
        return np.fft.irfft(spec, n=nt, axis=1)

    def _analysis(self, samples: NDArray[np.float64]) -> NDArray[np.float64]:
        """Coefficients ``[a_0, a_1, b_1, ...]`` of the rows of ``samples`` (``samples @ P.T``)."""
        if self.nc * self.n_time <= self._FFT_TRANSFORM:
            return samples @ self.P.T
        spec = np.fft.rfft(samples, axis=1) / self.n_time
        out = np.empty((samples.shape[0], self.nc))
        out[:, 0] = spec[:, 0].real
        out[:, 1::2] = 2.0 * spec[:, 1:self.N + 1].real
        out[:, 2::2] = -2.0 * spec[:, 1:self.N + 1].imag
        return out

    def _product_block(self, j: NDArray[np.float64]) -> NDArray[np.float64]:
        """``P diag(j) E`` (nc x nc) from the 2(2N+1) cosine and sine sums of ``j``
        (by one real FFT when n_time > 4N and the sizes are large, else by a product)."""
        if self.n_time > 4 * self.N and self.nc * self.n_time > self._FFT_TRANSFORM:
            F = np.fft.rfft(j)[: 2 * self.N + 1] / self.n_time
            T = np.concatenate([F.real, -F.imag])
        else:
            T = self._CS @ j
        (c1, r1), (c2, r2), (c3, r3), (c4, r4) = self._th
        return c1 * T[r1] + c2 * T[r2] + c3 * T[r3] + c4 * T[r4]

    # -- helpers ----------------------------------------------------------------
    def omega(self, omega_bar: float) -> float:
        """Excitation circular frequency [rad/s]."""
        return omega_bar * self.system.omega_ref

    def Omega(self, omega_bar: float) -> float:
        """Fundamental of the expansion, omega / nu [rad/s]."""
        return self.omega(omega_bar) / self.nu

    def linear_operator(self, omega_bar: float) -> NDArray[np.float64]:
        """The linear part L(Omega) = K + Omega C D + Omega^2 M D^2 (Kronecker form)."""
        W = self.Omega(omega_bar)
        return self._LK + W * self._LC + W * W * self._LM

    def time_samples(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """x at the n_time AFT instants, shape (ndof, n_time), from coefficients z (physical)."""
        return self._synthesis(z.reshape(self.ndof, self.nc))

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
        W = self.Omega(omega_bar)
        Cz, Mz = self._LC @ z, self._LM @ z
        R = self._LK @ z + W * Cz + (W * W) * Mz - self.F_mean - amp * self.F_harm
        nc = self.nc
        if self._kernels:
            # element deflections at the samples, the laws there, projected back (AFT)
            Wd = self._synthesis(self._Del @ z.reshape(self.ndof, nc))
            g = np.empty_like(Wd)
            dg = np.empty_like(Wd)
            for e, (kind, kp) in enumerate(self._kernels):
                _kernels._evaluate(kind, kp, Wd[e], g[e], dg[e])
            fc = self._Del.T @ self._analysis(self._kel[:, None] * g)
            for i in self._nl_dofs:
                R[i * nc:(i + 1) * nc] += fc[i]
        if not jacobian:
            return R, None, None, None
        J = self._LK + W * self._LC + (W * W) * self._LM
        if self._kernels:
            blocks = [self._product_block(self._kel[e] * dg[e]) for e in range(len(self._kernels))]
            for i, j in self._blocks:
                Jij = J[i * nc:(i + 1) * nc, j * nc:(j + 1) * nc]
                for e, B in enumerate(blocks):
                    f = self._Del[e, i] * self._Del[e, j]
                    if f != 0.0:
                        Jij += f * B
        dW = self.system.omega_ref / self.nu
        return R, J, (Cz + 2.0 * W * Mz) * dW, -self.F_harm

    # -- scaled problem used by Newton and the continuation ---------------------
    def scaled(self, omega_bar: float | None = None, amp: float | None = None):
        """Residual in scaled unknowns ``u = z / scale`` and scaled residual ``R / f_scale``.

        Returns a function ``f(u, lam) -> (r, dr/du, dr/dlam)``; ``lam`` is
        omega_bar if ``omega_bar`` is None, else the amplitude factor.
        """
        s, fs = self.scale, self.f_scale

        def fun(u: NDArray, lam: float, jacobian: bool = True):
            w = lam if omega_bar is None else omega_bar
            a = (1.0 if amp is None else amp) if omega_bar is None else lam
            R, J, dw, da = self.residual(u * s, w, a, jacobian)
            if not jacobian:
                return R / fs, None, None
            return R / fs, J * s[None, :] / fs, (dw if omega_bar is None else da) / fs

        return fun

    # -- initial guesses -----------------------------------------------------------
    def linear_guess(self, omega_bar: float, amp: float = 1.0) -> NDArray[np.float64]:
        """Coefficients of the linearised system (elements linearised at ``system.x_ref``).

        See :func:`driveline.linear.periodic_response`; for the driveline the
        reference state is the gear pressed on its driving flank.
        """
        return linear.periodic_response(self.system, omega_bar, self.N, self.nu, amp).ravel()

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
        D1 = self._CI + 2.0 * W * self._MD
        n = self.size
        # first-order form in [Y, sY]: the mass M (x) I is invertible, so a
        # standard eigenproblem of size 2n
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -self._MinvI @ J0
        A[n:, n:] = -self._MinvI @ D1
        s = sla.eigvals(A, overwrite_a=True, check_finite=False)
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
        ``[a_0, a_1, b_1, ..., a_N, b_N]`` per coordinate, in the coordinates'
        units (driveline: rad, m, rad).
    omega_bar, omega : float
        Normalised and circular [rad/s] excitation frequency.
    harmonics, nu, n_time : int
        The discretisation; ``n_time`` is the number of AFT samples per period used.
    success : bool
        ``status == 0``.
    status : int
        0 converged: relative residual below tolerance; 1 maximum number of
        Newton iterations reached; 2 line search could not reduce the
        residual; 3 Jacobian is singular; 4 residual or Jacobian is not
        finite; 5 the amplitude homotopy did not reach full amplitude (see
        :data:`RESULT_STATUS`).
    message : str
    iterations, nfev, njev : int
        Newton iterations and residual/Jacobian evaluations (all stages).
    residual : float
        ``||R|| / ||F||`` at the returned coefficients.
    floquet_exponents : ndarray or None
        Hill's exponents [1/s], if stability was computed.
    stable : bool or None
        The criterion of :mod:`driveline._stability` on the exponents (None if
        not computed).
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
    def system(self) -> MechanicalSystem:
        return self.hb.system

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
        """x(t) [coordinate units], shape (ndof, t.size)."""
        return self.hb.evaluate(self.coefficients.ravel(), np.atleast_1d(t), self.omega_bar)

    def velocity(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """x'(t) [coordinate units / s], shape (ndof, t.size)."""
        Z = self.coefficients @ self.hb.D.T * self.hb.Omega(self.omega_bar)
        return self.hb.evaluate(Z.ravel(), np.atleast_1d(t), self.omega_bar)

    # -- the response-module protocol ----------------------------------------------
    def samples(self, n_points: int = 4096) -> tuple[NDArray, NDArray, NDArray]:
        """``(t, x, v)`` at ``n_points`` equally spaced instants of one period (endpoint excluded).

        The trigonometric polynomials are evaluated by an inverse FFT (exact at
        the instants) and kept, so statistics of the same solution reuse them.
        """
        n_points = _check_int("n_points", n_points, 2 * self.harmonics + 1, "pass more points")
        t = np.arange(n_points) * self.period / n_points
        N = self.harmonics
        if N >= n_points / 2:
            return t, self(t), self.velocity(t)
        Z = self.coefficients
        out = []
        for C in (Z, Z @ self.hb.D.T * self.hb.Omega(self.omega_bar)):
            spec = np.zeros((C.shape[0], n_points // 2 + 1), dtype=complex)
            spec[:, 0] = C[:, 0] * n_points
            spec[:, 1:N + 1] = (C[:, 1::2] - 1j * C[:, 2::2]) * (0.5 * n_points)
            out.append(np.fft.irfft(spec, n=n_points, axis=1))
        return t, out[0], out[1]

    def extremes(self, combination: NDArray[np.float64], samples: tuple | None = None,
                 n_points: int = 4096) -> tuple[float, float]:
        """(min, max) of ``combination . x(t)`` over a period, refined by a parabola through
        the three samples around each sampled extreme (the response is a smooth
        trigonometric polynomial, so this is accurate to far below 1e-9 relative).
        ``samples`` (from :meth:`samples`) saves evaluating them again."""
        X = (samples if samples is not None else self.samples(n_points))[1]
        n_points = X.shape[1]
        x = np.asarray(combination, dtype=float) @ X
        out = []
        for sign in (1.0, -1.0):
            i = int(np.argmin(sign * x))
            y0, y1, y2 = x[i - 1], x[i], x[(i + 1) % n_points]
            den = y0 - 2 * y1 + y2
            out.append(y1 - 0.125 * (y2 - y0) ** 2 / den if den != 0 else y1)
        return out[0], out[1]

    def time_history(self, n_points: int = 4096) -> pd.DataFrame:
        """One period at ``n_points`` instants (endpoint excluded): ``t`` [s] and every output.

        For the driveline: ``delta1`` [rad], ``delta2`` [m], ``delta3`` [rad],
        ``F_gu`` [N]. The extremes of the samples differ from the true ones by
        less than 1e-6 relative for 4096 points; :meth:`stats` refines them.
        """
        t, X, V = self.samples(n_points)
        return response.time_history(_Sampled(self, t, X, V))

    def stats(self) -> dict[str, Any]:
        """The sweep-table statistics of this solution (see :func:`driveline.response.stats`)."""
        return response.stats(self)

    def row(self) -> dict[str, Any]:
        """One row of a sweep table (see :func:`driveline.response.row`)."""
        return response.row(self)


@dataclass
class _Sampled:
    """A solution with its samples fixed (to pass a chosen sampling to the response module)."""

    solution: Any
    t: NDArray
    X: NDArray
    V: NDArray

    @property
    def system(self):
        return self.solution.system

    def samples(self):
        return self.t, self.X, self.V


def _stability_of(hb: HarmonicBalance, out: HBMResult) -> None:
    s = hb.hill_exponents(out.coefficients.ravel(), out.omega_bar)
    out.floquet_exponents = s
    out.stable = _stability.stable_exponents(s, hb.Omega(out.omega_bar))


def _kinked(system: MechanicalSystem) -> bool:
    """True when a law of the system is kinked (its slope jumps, or switches over less than
    1/1000 of its clearance: :attr:`ForceLaw.kinked`)."""
    return any(e.law.kinked for e in system.elements)


def _margin(out: HBMResult) -> float:
    """Largest real part of the exponents per unit of the fundamental (< TOL: stable)."""
    return float(np.max(out.floquet_exponents.real)) / out.hb.Omega(out.omega_bar)


def _stability_along(hb: HarmonicBalance, pts: list[HBMResult], segments: list[int],
                     mode: str = "adaptive", max_skip: int = 8, safety: float = 4.0) -> int:
    """Hill stability of every point of a branch; returns how many points were evaluated.

    ``mode="every"`` evaluates Hill's exponents at every point. ``"adaptive"``
    evaluates them at the ends of every segment and, in between, skips points
    only while the stability margin (the largest real part of the exponents
    per unit of Omega) is so far from 0 that, changing ``safety`` times faster
    than it did between the last two evaluations, it could not reach 0 within
    the skip (at most ``max_skip`` points). When two evaluated points disagree,
    every point between them is evaluated, so a change of stability is located
    at the resolution of the branch's points. A skipped point gets the verdict
    of its evaluated neighbours (which agree) and no ``floquet_exponents``.
    """
    n = len(pts)
    if mode == "every":
        for q in pts:
            _stability_of(hb, q)
        return n
    done: set[int] = set()

    def evaluate(i: int) -> None:
        if i not in done:
            _stability_of(hb, pts[i])
            done.add(i)

    starts = [i for i in range(n) if i == 0 or segments[i] != segments[i - 1]]
    ends = starts[1:] + [n]
    for a, b in zip(starts, ends):
        evaluate(a)
        evaluate(b - 1)
        i, prev = a, None
        while i < b - 1:
            m = _margin(pts[i])
            rate = abs(m - _margin(pts[prev])) / (i - prev) if prev is not None else math.inf
            skip = 1 if rate == math.inf else int(np.clip(abs(m - _stability.TOL) / (safety * rate + 1e-300),
                                                          1, max_skip))
            j = min(i + skip, b - 1)
            evaluate(j)
            if pts[j].stable != pts[i].stable:
                for k in range(i + 1, j):
                    evaluate(k)
            for k in range(i + 1, j):
                if k not in done:
                    pts[k].stable = pts[i].stable
            prev, i = i, j
    return len(done)


def _result(hb: HarmonicBalance, u: NDArray, omega_bar: float, nres, stability: bool,
            status: int | None = None, message: str | None = None, counters=(0, 0, 0)) -> HBMResult:
    z = u * hb.scale
    with np.errstate(over="ignore", invalid="ignore"):  # a non-finite state is reported by its status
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
        _stability_of(hb, out)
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
        For example ``dl.Driveline(p)`` (Model III from the parameters).
    omega_bar : float
        Excitation frequency normalised by ``system.omega_ref`` (> 0).
    harmonics : int
        Number of harmonics N (>= 1).
    nu : int
        Sub-harmonic index (>= 1).
    n_time : int, optional
        AFT samples per period (power of two >= 2N+1); default :func:`default_n_time`.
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
        Never raises on non-convergence: check ``success``, ``status`` and ``message``.
    """
    omega_bar = _check_omega_bar(omega_bar)
    tol = _v.real("tol", tol, positive=True)
    max_iter = _check_int("max_iter", max_iter, 1, "pass the Newton iterations per solve")
    hb = HarmonicBalance(system, harmonics, nu, n_time)
    fun = hb.scaled(omega_bar=omega_bar)
    f = lambda u, jac=True: fun(u, 1.0, jac)[:2]  # noqa: E731
    if guess is not None:
        z0 = guess.coefficients.ravel() if isinstance(guess, HBMResult) else np.asarray(guess, float).ravel()
        if z0.size != hb.size:
            _v.fail("guess", f"{hb.size} coefficients (ndof * (2N+1))", f"{z0.size} coefficients")
        nres = newton(f, z0 / hb.scale, tol, max_iter)
        if nres.success or not homotopy:
            return _result(hb, nres.x, omega_bar, nres, stability)
    nres = newton(f, hb.linear_guess(omega_bar) / hb.scale, tol, max_iter)
    if nres.success or not homotopy:
        return _result(hb, nres.x, omega_bar, nres, stability)
    counters = (nres.iterations, nres.nfev, nres.njev)
    # homotopy in the excitation amplitude, from the static solution
    static = newton(lambda u, jac=True: fun(u, 0.0, jac)[:2], hb.linear_guess(omega_bar, amp=0.0) / hb.scale,
                    tol, max_iter)
    if not static.success:
        return _result(hb, static.x, omega_bar, static, stability, status=5,
                       message=f"{RESULT_STATUS[5]}: the static solution failed ({static.message})",
                       counters=counters)
    # a short line search in the homotopy's corrector: where the full step does not
    # help, a shorter continuation step does, at a fraction of the cost
    path = pseudo_arclength(fun, static.x, 0.0, (0.0, 1.0), tol=tol, h0=0.05, h_max=0.2,
                            max_steps=2000, max_halvings=4)
    # the continuation evaluates residual and Jacobian together
    it = counters[0] + static.iterations + path.iterations
    nf = counters[1] + static.nfev + path.nfev
    nj = counters[2] + static.njev + path.njev
    if path.reached_end:
        end = newton(f, path.u[-1], tol, max_iter)
        return _result(hb, end.x, omega_bar, end, stability, counters=(it, nf, nj))
    return _result(hb, path.u[-1], omega_bar, nres, stability, status=5,
                   message=f"{RESULT_STATUS[5]}: {path.message}", counters=(it, nf, nj))


@dataclass
class HBMSweep:
    """A frequency sweep by harmonic balance (see :func:`sweep`).

    Attributes
    ----------
    points : list of HBMResult
        Accepted solutions in the order of the path (omega_bar may turn back at folds).
    success : bool
        ``status == 0``.
    status : int
        0 reached the end of the range; every point converged from its
        neighbour. 1 reached the end of the range, with failed points skipped
        or restarts (see ``failures``). 2 stopped: the continuation step fell
        below h_min. 3 stopped: the maximum number of continuation steps was
        reached. 4 stopped: the branch turned back and left the range through
        its start. 5 stopped: the start point did not converge. 6 stopped at
        the first point that did not converge (``stop_on_failure``). See
        :data:`SWEEP_STATUS`.
    message : str
    folds : list of float
        omega_bar where the path turned (pseudo-arclength only).
    settings : dict
        Every setting used, ``n_time`` included.
    failures : list of dict
        Every point that did not converge, in the order met: ``omega_bar``,
        ``status`` (an :class:`HBMResult` status, or for a continuation failure
        2-4 as above), ``message``, ``residual`` (NaN when not evaluated).
    segments : list of int
        For each point, the stretch of the path it belongs to: a restart or a
        skipped point starts a new one (plots and comparisons never join
        across segments).
    """

    points: list[HBMResult]
    success: bool
    status: int
    message: str
    folds: list[float] = field(default_factory=list)
    settings: dict[str, Any] = field(default_factory=dict)
    failures: list[dict[str, Any]] = field(default_factory=list)
    segments: list[int] = field(default_factory=list)
    system: Any = field(default=None, repr=False)

    def to_frame(self) -> pd.DataFrame:
        """One row per solution point: the columns of :func:`driveline.response.columns`
        (for the driveline those of the shared design, SI units in
        ``attrs["units"]``) plus ``segment``."""
        segments = self.segments if self.segments else [0] * len(self.points)
        return response.frame(self.system, self.points, extra={"segment": segments})

    def at(self, omega_bar: float, tol: float | None = None, max_iter: int = 20) -> list[HBMResult]:
        """Every solution of the branch at one frequency, solved there, never interpolated.

        Each pair of consecutive points of one segment whose omega_bar brackets
        ``omega_bar`` (a fold lies between two points only when both lie on the
        same side, so no pair brackets across a fold) gives one sheet: the
        coefficients interpolated between the pair are the guess, Newton at
        fixed ``omega_bar`` the answer. Sheets that do not converge are left
        out; the list is empty where the branch does not exist.
        """
        w = _check_omega_bar(omega_bar)
        tol = self.settings.get("tol", 1e-10) if tol is None else tol
        segs = self.segments if self.segments else [0] * len(self.points)
        out: list[HBMResult] = [q for q in self.points if q.omega_bar == w]
        for i in range(len(self.points) - 1):
            if segs[i + 1] != segs[i]:
                continue
            a, b = self.points[i], self.points[i + 1]
            if not min(a.omega_bar, b.omega_bar) < w < max(a.omega_bar, b.omega_bar):
                continue
            s = (w - a.omega_bar) / (b.omega_bar - a.omega_bar)
            guess = ((1 - s) * a.coefficients + s * b.coefficients).ravel()
            hb = a.hb
            fun = hb.scaled(omega_bar=w)
            nres = newton(lambda u, jac=True: fun(u, 1.0, jac)[:2], guess / hb.scale, tol, max_iter)
            if nres.success:
                out.append(_result(hb, nres.x, w, nres, a.stable is not None))
        return out


#: the former name of :class:`HBMSweep`
Sweep = HBMSweep

#: continuation status -> sweep status
_FROM_PATH = {STEP_MIN: 2, MAX_STEPS: 3, TURNED_BACK: 4}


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
    stability: bool | str = True,
    max_steps: int = 5000,
    h_min: float = 1e-6,
    h_max: float | None = None,
    restart: bool = False,
    stop_on_failure: bool = False,
    progress: Callable[[float], None] | None = None,
) -> HBMSweep:
    """Frequency sweep of the periodic response by harmonic balance.

    Parameters
    ----------
    system : MechanicalSystem
    omega_bar : (float, float)
        The range ``(low, high)``, 0 < low < high.
    harmonics, nu
        As in :func:`solve`.
    n_time : int, optional
        AFT samples per period. Default: :func:`default_n_time`, doubled and
        the sweep repeated (up to four times the default, see
        :data:`AUTO_N_TIME`) when the path does not reach the end of the
        range; ``settings["n_time_tried"]`` lists each attempt's samples and
        status, ``settings["n_time"]`` the one returned.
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
    stability : bool or {"auto", "adaptive", "every"}
        Hill stability of every point. ``"adaptive"``: the exponents are
        evaluated wherever the stability could change (see
        :func:`_stability_along`; every change is located at the branch's
        resolution). ``"every"``: at every point. ``True`` (default) is
        ``"auto"``: adaptive, unless a backlash law switches over less than
        1/1000 of its clearance (Models I and II at the paper's sigma_g, the
        exact backlash), whose Jacobian is kinked on the scale of the samples
        and whose Hill exponents can jump at a single point: then every point.
        ``False``: none. ``settings["hill_evaluations"]`` counts the
        evaluations.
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
        (status 1). Without it (default) the arclength sweep stops (status
        2-4) and natural stepping keeps the last converged guess.
    stop_on_failure : bool
        Natural stepping: stop at the first point that does not converge (status 6).
    progress : callable, optional
        Called with the current omega_bar after every accepted point.

    Returns
    -------
    HBMSweep
    """
    method = _v.choice("method", method, ("arclength", "natural"))
    stability_mode = _v.choice("stability", {True: "auto", False: "none"}.get(stability, stability),
                               ("auto", "adaptive", "every", "none"))
    if stability_mode == "auto":
        stability_mode = "every" if _kinked(system) else "adaptive"
    stability = stability_mode != "none"
    try:
        lo, hi = (float(v) for v in omega_bar)
    except (TypeError, ValueError):
        _v.fail("omega_bar", "a pair (low, high)", omega_bar)
    for w in (lo, hi):
        _check_omega_bar(w)
    if not lo < hi:
        _v.fail("omega_bar", "a range (low, high) with low < high", (lo, hi),
                "pass direction='down' to sweep downwards")
    direction = _v.choice("direction", direction, ("up", "down"))
    w0, w1 = (lo, hi) if direction == "up" else (hi, lo)
    step = _v.real("step", 0.005 if step is None else step, positive=True)
    tol = _v.real("tol", tol, positive=True)
    max_iter = _check_int("max_iter", max_iter, 1, "pass the Newton iterations per point")
    args = (system, w0, w1, lo, hi, harmonics, nu, method, direction, step, tol, max_iter, stability,
            stability_mode, max_steps, h_min, h_max, restart, stop_on_failure, progress)
    if n_time is not None:
        return _sweep_once(HarmonicBalance(system, harmonics, nu, n_time), *args)
    # the default samples, doubled (twice at most) while the path does not reach the end of
    # the range: coarse sampling of a sharp force can put corners into the branch
    tried = []
    base = default_n_time(_check_int("harmonics", harmonics, 1, "pass the number of harmonics"))
    for factor in AUTO_N_TIME:
        out = _sweep_once(HarmonicBalance(system, harmonics, nu, factor * base), *args)
        tried.append({"n_time": factor * base, "status": out.status})
        if out.status in (0, 1):
            break
    out.settings["n_time_tried"] = tried
    return out


#: the factors on :func:`default_n_time` that a sweep with ``n_time=None`` tries in turn
AUTO_N_TIME = (1, 2, 4)


def _sweep_once(hb: HarmonicBalance, system, w0, w1, lo, hi, harmonics, nu, method, direction, step, tol,
                max_iter, stability, stability_mode, max_steps, h_min, h_max, restart, stop_on_failure,
                progress) -> HBMSweep:
    """One sweep at the samples of ``hb`` (see :func:`sweep`)."""
    settings = dict(omega_bar=(lo, hi), direction=direction, harmonics=hb.N, nu=hb.nu,
                    n_time=hb.n_time, method=method, step=step, tol=tol, max_iter=max_iter, h_min=h_min,
                    h_max=h_max, restart=restart)
    first = solve(system, w0, harmonics, nu, hb.n_time, tol=tol, stability=False)
    if not first.success:
        return HBMSweep([], False, 5, f"{SWEEP_STATUS[5]} (omega_bar = {w0}): {first.message}",
                        settings=settings, system=system,
                        failures=[{"omega_bar": w0, "status": first.status, "message": first.message,
                                   "residual": first.residual}])
    if method == "natural":
        out = _natural_sweep(hb, first, w0, w1, step, tol, max_iter, progress, settings,
                             restart, stop_on_failure)
        if stability and out.points:
            settings["hill_evaluations"] = _stability_along(hb, out.points, out.segments, stability_mode)
        return out
    fun = hb.scaled()
    sign = 1.0 if w1 > w0 else -1.0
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
        pts += [_accepted(hb, u, lam, it, False) for u, lam, it in zip(path.u, path.lam, path.iters)]
        segments += [segments[-1] + 1 if segments else 0] * len(path.u)
        if path.reached_end or not restart or path.status == TURNED_BACK:
            break
        w_fail = path.lam[-1]
        failures.append({"omega_bar": float(w_fail), "status": _FROM_PATH[path.status],
                         "message": path.message, "residual": math.nan})
        start = None
        for k in range(1, 21):
            w_try = w_fail + sign * k * step
            if (w_try - w1) * sign > 0:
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
    if stability and pts:
        settings["hill_evaluations"] = _stability_along(hb, pts, segments, stability_mode)
    if path.reached_end:
        status = 1 if failures else 0
        message = SWEEP_STATUS[status] + (
            f": {len(failures)} failed attempts between omega_bar = {failures[0]['omega_bar']:.4g} and "
            f"{failures[-1]['omega_bar']:.4g}" if failures else "")
    else:
        status = _FROM_PATH[path.status]
        message = (f"{SWEEP_STATUS[status]}: {path.message}" if status == 2
                   else f"{SWEEP_STATUS[status]} (at omega_bar = {path.lam[-1]:.6g})")
    return HBMSweep(pts, status == 0, status, message, folds=folds, settings=settings,
                    failures=failures, segments=segments, system=system)


def _accepted(hb: HarmonicBalance, u: NDArray, lam: float, iters: int, stability: bool) -> HBMResult:
    """HBMResult of a point accepted by the continuation."""
    res = HBMResult(hb=hb, coefficients=(u * hb.scale).reshape(hb.ndof, hb.nc), omega_bar=float(lam),
                    success=True, status=0, message=RESULT_STATUS[0], iterations=int(iters))
    R, _, _, _ = hb.residual(res.coefficients.ravel(), res.omega_bar, jacobian=False)
    res.residual = float(np.linalg.norm(R) / hb.f_scale)
    if stability:
        _stability_of(hb, res)
    return res


def _natural_sweep(hb, first, w0, w1, step, tol, max_iter, progress, settings,
                   restart, stop_on_failure=False) -> HBMSweep:
    n = int(math.floor(abs(w1 - w0) / step + 1e-9))
    grid = w0 + np.sign(w1 - w0) * step * np.arange(n + 1)
    if abs(grid[-1] - w1) > 1e-12:
        grid = np.append(grid, w1)
    settings["grid_points"] = len(grid)
    pts = [first]
    segments = [0]
    failures = []
    last = first
    stopped = False
    for w in grid[1:]:
        fun = hb.scaled(omega_bar=float(w))
        nres = newton(lambda u, jac=True: fun(u, 1.0, jac)[:2], last.coefficients.ravel() / hb.scale, tol, max_iter)
        if nres.success:
            last = _result(hb, nres.x, float(w), nres, False)
        elif restart:
            fresh = solve(hb.system, float(w), hb.N, hb.nu, hb.n_time, tol=tol, stability=False)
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
                stopped = True
                break
    if stopped:
        status = 6
        message = f"{SWEEP_STATUS[6]}: omega_bar = {failures[-1]['omega_bar']:.6g} ({failures[-1]['message']})"
    else:
        status = 1 if failures else 0
        missing = len(grid) - len(pts)
        message = SWEEP_STATUS[status] + (f": {missing} of {len(grid)} points missing, {len(failures)} "
                                          f"failures from the previous point, {len(failures) - missing} of "
                                          "them recovered by a fresh solve" if failures else "")
    return HBMSweep(pts, status == 0, status, message, settings=settings, failures=failures,
                    segments=segments, system=hb.system)
