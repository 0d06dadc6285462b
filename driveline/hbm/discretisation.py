"""The harmonic balance discretisation of a system: operators, residual, Jacobians, Hill's matrix.

For any system of the protocol (:class:`driveline.system.MechanicalSystem`)
the periodic response is sought as

    x(t) = a_0 + sum_{k=1}^{N} a_k cos(k Omega t) + b_k sin(k Omega t),
    Omega = omega / nu,  omega = omega_bar * omega_ref,

with nu the sub-harmonic index (nu = 1: the excitation period). The unknowns
are the real coefficients, stored per degree of freedom as
``[a_0, a_1, b_1, ..., a_N, b_N]``. The linear part is exact in the frequency
domain. The nonlinear force is taken to the frequency domain in one of two
ways (``aft``), with its Jacobian, so that the residual's derivatives with
respect to the coefficients and to omega_bar are analytic (no finite
differences inside the solver):

``"sampled"``
    the alternating frequency-time scheme: the laws evaluated at ``n_time``
    equally spaced instants of one period and projected back by the DFT
    (any law; a kinked one is integrated with the sampling's error);
``"exact"``
    for piecewise-linear laws (the exact backlash, a one-sided contact):
    every crossing of a breakpoint located in the period and the force's
    Fourier coefficients integrated in closed form over each interval
    (``driveline._pwfourier``); no sampling, no smoothing parameter, and
    grazing reported;
``"auto"`` (default)
    ``"exact"`` when every law of the system is piecewise linear, else
    ``"sampled"``.

Both give the Jacobian block of an element from the cosine and sine sums of
its stiffness along the period through one table
(``driveline._pwfourier.product_block``).

Newton works in scaled unknowns (each DOF divided by the system's
``x_scale``) with the residual divided by the norm of the forcing, so the
convergence criterion ``residual <= tol`` is relative.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from .. import _kernels, _pwfourier, linear
from .. import _validate as _v
from ..system import MechanicalSystem
from . import _compiled

__all__ = ["HarmonicBalance", "default_n_time", "coefficients_of_samples", "resize", "AFT", "piecewise_linear",
           "HILL_FAMILY_TOL"]

#: how the nonlinear force reaches the frequency domain (see the module docstring)
AFT = ("auto", "sampled", "exact")


def piecewise_linear(system: MechanicalSystem) -> bool:
    """True when every nonlinear element of the system has a piecewise-linear law (``law.pieces()``).

    Parameters
    ----------
    system : MechanicalSystem
        The system.

    Returns
    -------
    bool
        Whether the analytical projection applies (False for a linear system).
    """
    if not system.elements:
        return False
    for e in system.elements:
        try:
            e.law.pieces()
        except ValueError:
            return False
    return True


def default_n_time(harmonics: int) -> int:
    """Default samples per period: the power of two >= 64 N (at least 256).

    Parameters
    ----------
    harmonics : int
        The number of harmonics N of the harmonic balance.

    Returns
    -------
    int
        Default samples per period: the power of two >= 64 N (at least 256).
    """
    return max(256, 2 ** math.ceil(math.log2(64 * harmonics)))


def check_harmonics(harmonics: Any) -> int:
    """The number of harmonics N, validated (an integer >= 1)."""
    return _v.integer("harmonics", harmonics, 1, hint="pass the number of harmonics, e.g. harmonics=6")


def resize(coefficients: NDArray[np.float64], harmonics: int) -> NDArray[np.float64]:
    """The series ``[a_0, a_1, b_1, ...]`` of each row at another number of harmonics: truncated, or padded
    with zero harmonics.

    Parameters
    ----------
    coefficients : ndarray, shape (ndof, 2 N0 + 1)
        The series at N0 harmonics.
    harmonics : int
        N (>= 0).

    Returns
    -------
    ndarray, shape (ndof, 2 N + 1)
        A new array.
    """
    C = np.atleast_2d(np.asarray(coefficients, dtype=float))
    N = _v.integer("harmonics", harmonics, 0)
    out = np.zeros((C.shape[0], 2 * N + 1))
    m = min(C.shape[1], 2 * N + 1)
    out[:, :m] = C[:, :m]
    return out


def coefficients_of_samples(X: NDArray[np.float64], harmonics: int) -> NDArray[np.float64]:
    """``[a_0, a_1, b_1, ..., a_N, b_N]`` of each row of ``X``, sampled uniformly over one period
    (endpoint excluded): the truncated Fourier series in the harmonic balance's layout.

    Parameters
    ----------
    X : ndarray, shape (rows, m)
        Samples; ``m >= 2 harmonics + 1``.
    harmonics : int
        N.

    Returns
    -------
    ndarray
        ``[a_0, a_1, b_1, ..., a_N, b_N]`` of each row of ``X``, sampled uniformly over one period (endpoint
        excluded): the truncated Fourier series in the harmonic balance's layout.
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    N = check_harmonics(harmonics)
    m = X.shape[1]
    if m < 2 * N + 1:
        _v.fail("X", f"at least 2N+1 = {2 * N + 1} samples per row", f"{m} samples")
    F = np.fft.rfft(X, axis=1) / m
    Z = np.empty((X.shape[0], 2 * N + 1))
    Z[:, 0] = F[:, 0].real
    Z[:, 1::2] = 2 * F[:, 1:N + 1].real
    Z[:, 2::2] = -2 * F[:, 1:N + 1].imag
    return Z


#: two Hill eigenvalues are members of one family when ``(s1 - s2) T / (2 pi)`` lies within this of a nonzero
#: multiple of i (their multipliers agree to about this fraction of a turn)
HILL_FAMILY_TOL = 5e-3


def _select_exponents(s: NDArray[np.complex128], Y: NDArray[np.complex128], ndof: int, N: int,
                      Omega: float) -> NDArray[np.complex128]:
    """The 2 ndof Floquet exponents among Hill's eigenvalues ``s`` (eigenvectors' coefficient halves ``Y``,
    layout ``[a_0, a_1, b_1, ...]`` per DOF): by the eigenvectors' centroid, one per family
    (:meth:`HarmonicBalance.hill_exponents`)."""
    Y = Y.reshape(ndof, 2 * N + 1, -1)
    a, b = Y[:, 1::2, :], Y[:, 2::2, :]
    e_pos = np.sum(np.abs(0.5 * (a - 1j * b)) ** 2, axis=0)   # energy at harmonic +k, k = 1..N
    e_neg = np.sum(np.abs(0.5 * (a + 1j * b)) ** 2, axis=0)   # at -k
    total = np.sum(np.abs(Y[:, 0, :]) ** 2, axis=0) + e_pos.sum(axis=0) + e_neg.sum(axis=0)
    k = np.arange(1, N + 1)[:, None]
    centroid = ((k * e_pos).sum(axis=0) - (k * e_neg).sum(axis=0)) / np.where(total > 0, total, 1.0)
    # most centred first; among equals, nearest the real axis
    order = np.lexsort((np.abs(s.imag), np.round(np.abs(centroid), 9)))
    cycles = 1.0 / Omega   # T / (2 pi)
    out: list[complex] = []
    for i in order:
        x = s[i]
        for y in out:
            d = (x - y) * cycles
            m = round(d.imag)
            if m != 0 and abs(d - 1j * m) < HILL_FAMILY_TOL and abs((x - np.conj(y)) * cycles) >= HILL_FAMILY_TOL:
                break   # a shifted member of an accepted family (not its conjugate): the same multiplier
        else:
            out.append(complex(x))
            if len(out) == 2 * ndof:
                break
    return np.array(out, dtype=complex)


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
        default :func:`default_n_time` (the exact projection does not use them
        for the residual; :meth:`time_samples` does).
    aft : {"auto", "sampled", "exact"}
        How the nonlinear force reaches the frequency domain (see the module
        docstring); ``self.aft`` is the one used.
    """

    def __init__(
        self, system: MechanicalSystem, harmonics: int, nu: int = 1, n_time: int | None = None,
        aft: str = "auto",
    ) -> None:
        if not isinstance(system, MechanicalSystem):
            _v.fail("system", "a system of the protocol (M, C, K, excitation, omega_ref, elements, "
                    "outputs, ...)", type(system).__name__,
                    "derive from driveline.system.System, e.g. dl.Driveline(p)")
        N = check_harmonics(harmonics)
        nu = _v.integer("nu", nu, 1, hint="pass nu=1 for period-1 responses, 2 for period-2, ...")
        if n_time is None:
            n_time = default_n_time(N)
        n_time = _v.integer("n_time", n_time, 2 * N + 1, hint=f"pass at least 2N+1 = {2 * N + 1} samples")
        if n_time & (n_time - 1):
            _v.fail("n_time", "a power of two", n_time, f"e.g. n_time={2 ** math.ceil(math.log2(n_time))}")
        aft = _v.choice("aft", aft, AFT)
        pwl = piecewise_linear(system)
        if aft == "exact" and not pwl:
            _v.fail("aft", "'sampled' or 'auto' for this system (the exact projection needs piecewise-linear "
                    "laws, such as dl.ExactBacklash or dl.OneSidedContact)", aft)
        self.aft = "exact" if aft == "exact" or (aft == "auto" and pwl) else "sampled"
        self.system, self.N, self.nu, self.n_time = system, N, nu, n_time
        self.ndof = system.ndof
        self.nc = 2 * N + 1
        self.size = self.ndof * self.nc
        k = np.arange(1, N + 1)
        # derivative operator on the coefficients of one DOF, for Omega = 1
        D = np.zeros((self.nc, self.nc))
        for kk in k:
            D[2 * kk - 1, 2 * kk] = kk
            D[2 * kk, 2 * kk - 1] = -kk
        self.D = D
        self.D2 = D @ D
        M, C, K = (np.asarray(a, dtype=float) for a in (system.M, system.C, system.K))
        eye = np.eye(self.nc)
        self._LK = np.kron(K, eye)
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
        # the laws' pieces, checked once (continuity, shapes) for the exact projection
        self._pieces = [_pwfourier._law(*e.law.pieces()) for e in system.elements] if self.aft == "exact" else []
        # the compiled residual's operands when there is no element, or no Jacobian to assemble
        self._Del = np.ascontiguousarray(self._Del.reshape(-1, self.ndof))
        self._no_forces = np.zeros((self._Del.shape[0], self.nc))
        self._no_blocks = np.zeros((self._Del.shape[0], self.nc, self.nc))
        # the last element projection (:meth:`_projection`): coefficients' bytes, forces, blocks, projections
        self._last: tuple[bytes, NDArray, NDArray | None, list] | None = None
        # Hill's method: the constant parts of its quadratic eigenproblem
        self._MinvI = np.kron(np.linalg.inv(M), eye)
        self._CI = np.kron(C, eye)
        self._MD = np.kron(M, self.D)

    def __reduce__(self) -> tuple[type, tuple[Any, ...]]:
        """Pickled as its arguments and rebuilt by ``__init__`` (the same arithmetic, so the same arrays
        to the bit): a result or a sweep that carries the discretisation stays small in the results cache
        and between processes (its operators and AFT matrices are derived, up to megabytes at large
        ``n_time``)."""
        return type(self), (self.system, self.N, self.nu, self.n_time, self.aft)

    # -- the alternating frequency-time transforms ------------------------------------
    @functools.cached_property
    def E(self) -> NDArray[np.float64]:
        """Coefficients -> samples at the n_time instants (n_time x nc)."""
        tau = 2 * np.pi * np.arange(self.n_time) / self.n_time
        k = np.arange(1, self.N + 1)
        E = np.empty((self.n_time, self.nc))
        E[:, 0] = 1.0
        E[:, 1::2] = np.cos(np.outer(tau, k))
        E[:, 2::2] = np.sin(np.outer(tau, k))
        return E

    @functools.cached_property
    def P(self) -> NDArray[np.float64]:
        """Samples -> coefficients (nc x n_time; exact for trigonometric polynomials of order < n_time/2)."""
        P = self.E.T * (2.0 / self.n_time)
        P[0] /= 2.0
        return P

    @functools.cached_property
    def _CS(self) -> NDArray[np.float64]:
        """Rows 0..2N: ``cos(m tau_j) / n_time``; rows 2N+1..4N+1: ``sin(m tau_j) / n_time`` (the DFT
        sums of a sampled stiffness, exact for any m)."""
        tau = 2 * np.pi * np.arange(self.n_time) / self.n_time
        m = np.arange(2 * self.N + 1)
        return np.vstack([np.cos(np.outer(m, tau)), np.sin(np.outer(m, tau))]) / self.n_time

    @functools.cached_property
    def _aft_weights(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The compiled AFT's operands (:func:`driveline.hbm._compiled.aft_sampled`), contiguous: ``E``
        transposed, ``P`` and ``_CS``."""
        return tuple(np.ascontiguousarray(a) for a in (self.E.T, self.P, self._CS))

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
        """``P diag(j) E`` (nc x nc): ``driveline._pwfourier.product_block`` of the 2(2N+1)
        DFT sums of the samples ``j`` (by one real FFT when n_time > 4N and the sizes are large,
        else by a product)."""
        if self.n_time > 4 * self.N and self.nc * self.n_time > self._FFT_TRANSFORM:
            F = np.fft.rfft(j)[: 2 * self.N + 1] / self.n_time
            T = np.concatenate([F.real, -F.imag])
        else:
            T = self._CS @ j
        return _pwfourier.block(T.reshape(2, 2 * self.N + 1), self.N, self.N)

    def element_projection(self, z: NDArray[np.float64], jacobian: bool = True
                           ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None, list]:
        """The coefficients of every element's force and, with ``jacobian``, their derivatives.

        Parameters
        ----------
        z : ndarray, shape (ndof * (2N+1),)
            Coefficients [DOF units].
        jacobian : bool

        Returns
        -------
        forces : ndarray, shape (n_elements, 2N+1)
            Coefficients of ``k_e g_e(w_e(t))`` [force units].
        blocks : ndarray, shape (n_elements, 2N+1, 2N+1), or None
            ``blocks[e] = d forces[e] / d (coefficients of w_e)``.
        projections : list
            The exact projections (``driveline._pwfourier.PiecewiseProjection``: crossings,
            grazing) of each element, empty for the sampled AFT.
        """
        Zw = self._Del @ z.reshape(self.ndof, self.nc)
        if self.aft == "exact":
            forces = np.empty_like(Zw)
            projections = []
            for e, (b, s, o) in enumerate(self._pieces):
                pr = _pwfourier._project(np.ascontiguousarray(Zw[e]), self.N, b, s, o, self.N, 1e-9)
                projections.append(pr)
                forces[e] = self._kel[e] * pr.force
            return forces, self._exact_blocks(projections) if jacobian else None, projections
        # the deflections at the samples, the laws there, projected back (AFT): one compiled pass per
        # element while the products are the cheaper transform, else by FFT
        if self.nc * self.n_time <= self._FFT_TRANSFORM:
            n_el = len(self._kernels)
            forces = np.empty((n_el, self.nc))
            sums = np.empty((n_el, 2 * self.nc))
            ET, P, CS = self._aft_weights
            for e, (kind, kp) in enumerate(self._kernels):
                _compiled.aft_sampled(kind, kp, self._kel[e], Zw[e], ET, P, CS, forces[e], sums[e], jacobian)
            blocks = np.empty((n_el, self.nc, self.nc)) if jacobian else None
            if blocks is not None:
                for e in range(n_el):
                    blocks[e] = _pwfourier.block(sums[e].reshape(2, self.nc), self.N, self.N)
            return forces, blocks, []
        Wd = self._synthesis(Zw)
        g = np.empty_like(Wd)
        dg = np.empty_like(Wd)
        for e, (kind, kp) in enumerate(self._kernels):
            _kernels._evaluate(kind, kp, Wd[e], g[e], dg[e])
        forces = self._analysis(self._kel[:, None] * g)
        blocks = np.stack([self._product_block(self._kel[e] * dg[e]) for e in range(len(self._kernels))]) \
            if jacobian else None
        return forces, blocks, []

    def _exact_blocks(self, projections: list) -> NDArray[np.float64]:
        """The exact projections' blocks (``k_e B(s_e)`` of each element's stiffness sums)."""
        blocks = np.empty((len(projections), self.nc, self.nc))
        for e, pr in enumerate(projections):
            blocks[e] = self._kel[e] * _pwfourier.block(pr.sums, self.N, self.N)
        return blocks

    def _projection(self, z: NDArray[np.float64], jacobian: bool
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None, list]:
        """:meth:`element_projection` of ``z``, the last one remembered: a solver evaluates the residual
        at the point it accepts, then its result (the residual's norm, the grazing) and the sweep's step
        control ask for the same coefficients again. The projections depend on ``z`` alone (not on the
        frequency), so an equal ``z`` (the same bytes) gets the same arrays, computed once
        (:meth:`_remembered`). Internal: the arrays are shared, and only the residual and :meth:`grazing`
        read them."""
        key = z.tobytes()
        out = self._remembered(key, jacobian)
        if out is None:
            out = self.element_projection(z, jacobian)
            self._last = (key, *out)
        return out

    def _remembered(self, key: bytes, jacobian: bool
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None, list] | None:
        """The last projection (forces, blocks, projections) when it was of the coefficients whose bytes
        are ``key`` and has what is asked for, else None; the exact projection's blocks come from its
        stiffness sums when a Jacobian is asked for later."""
        last = self._last
        if last is None or last[0] != key:
            return None
        forces, blocks, projections = last[1], last[2], last[3]
        if not jacobian or blocks is not None:
            return forces, blocks, projections
        if self.aft == "exact":
            blocks = self._exact_blocks(projections)
            self._last = (key, forces, blocks, projections)
            return forces, blocks, projections
        return None

    def grazing(self, z: NDArray[np.float64]) -> dict[str, float | bool] | None:
        """How near the solution ``z`` is to a tangential contact, by the exact projection.

        Returns
        -------
        dict or None
            ``grazing`` (bool), ``min_rate`` (the slowest crossing, relative to
            the deflection's RMS rate), ``near_miss`` (the closest extremum that
            does not cross, relative to its RMS amplitude), ``min_depth`` (the
            shallowest excursion across), over every element; None for the
            sampled AFT, which cannot tell.
        """
        if self.aft != "exact":
            return None
        _, _, prs = self._projection(np.asarray(z, dtype=np.float64), jacobian=False)
        return {"grazing": any(p.grazing for p in prs), "min_rate": min(p.min_rate for p in prs),
                "near_miss": min(p.near_miss for p in prs), "min_depth": min(p.min_depth for p in prs)}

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
        # the compiled assembly takes float arrays and numbers (an integer z would not type)
        z = np.asarray(z, dtype=np.float64)
        W, amp = float(self.Omega(omega_bar)), float(amp)
        if self._kernels:
            forces, blocks, _ = self._projection(z, jacobian)
            if blocks is None:
                blocks = self._no_blocks
        else:
            forces, blocks = self._no_forces, self._no_blocks
        R, J, dR = _compiled.hb_residual(z, W, amp, self._LK, self._LC, self._LM, self.F_mean, self.F_harm,
                                        self._Del, forces, blocks, jacobian)
        if not jacobian:
            return R, None, None, None
        return R, J, dR * (self.system.omega_ref / self.nu), -self.F_harm

    # -- scaled problem used by Newton and the continuation ---------------------
    def scaled(self, omega_bar: float | None = None, amp: float | None = None):
        """Residual in scaled unknowns ``u = z / scale`` and scaled residual ``R / f_scale``.

        Returns a function ``f(u, lam) -> (r, dr/du, dr/dlam)``; ``lam`` is
        omega_bar if ``omega_bar`` is None, else the amplitude factor. For the
        sampled AFT by products it is one compiled call (``_scaled_sampled``),
        the numbers of :meth:`residual` scaled, to the bit.
        """
        s, fs = self.scale, self.f_scale
        fused = self._fused

        def fun(u: NDArray, lam: float, jacobian: bool = True):
            w = lam if omega_bar is None else omega_bar
            a = (1.0 if amp is None else amp) if omega_bar is None else lam
            if fused is not None:
                return self._scaled_sampled(fused, u * s, w, a, jacobian, omega_bar is None)
            R, J, dw, da = self.residual(u * s, w, a, jacobian)
            if not jacobian:
                return R / fs, None, None
            J *= s[None, :]       # (J s) / fs, in place: J is this call's own
            J /= fs
            return R / fs, J, (dw if omega_bar is None else da) / fs

        return fun

    @functools.cached_property
    def _fused(self) -> tuple | None:
        """The operands of the compiled scaled residual (:func:`driveline.hbm._compiled.scaled_sampled`)
        when it applies: the sampled AFT by products (not the FFT forms), with elements; else None."""
        if self.aft != "sampled" or not self._kernels or self.nc * self.n_time > self._FFT_TRANSFORM:
            return None
        kinds = np.array([k for k, _ in self._kernels], dtype=np.int64)
        kparams = np.ascontiguousarray(np.stack([kp for _, kp in self._kernels]), dtype=np.float64)
        return (kinds, kparams, self._kel, *self._aft_weights,
                *_pwfourier._block_tables(self.N, self.N, self.nc))

    def _scaled_sampled(self, ops: tuple, z: NDArray[np.float64], omega_bar: float, amp: float, jacobian: bool,
                        omega_lam: bool) -> tuple[NDArray, NDArray | None, NDArray | None]:
        """:meth:`scaled`'s function in one compiled call for the sampled AFT: the residual of
        :meth:`residual` at ``z`` (with the projection remembered as :meth:`_projection` remembers it),
        scaled; the same numbers to the bit (tested), without a dozen small array operations."""
        W, amp = float(self.Omega(omega_bar)), float(amp)
        key = z.tobytes()
        n_el = len(self._kernels)
        known = self._remembered(key, jacobian)
        if known is not None:
            project, forces, blocks = False, known[0], known[1] if jacobian else self._no_blocks
            sums, Zw = self._no_forces, self._no_forces
        else:
            project = True
            Zw = self._Del @ z.reshape(self.ndof, self.nc)
            forces = np.empty((n_el, self.nc))
            sums = np.empty((n_el, 2 * self.nc))
            blocks = np.empty((n_el, self.nc, self.nc)) if jacobian else self._no_blocks
        r, J, d = _compiled.scaled_sampled(project, *ops[:3], Zw, *ops[3:], forces, sums, blocks, z, W, amp,
                                           self._LK, self._LC, self._LM, self.F_mean, self.F_harm, self._Del,
                                           self.scale, self.f_scale, self.system.omega_ref / self.nu,
                                           omega_lam, jacobian)
        if project:
            self._last = (key, forces, blocks if jacobian else None, [])
        return (r, J, d) if jacobian else (r, None, None)

    # -- initial guesses -----------------------------------------------------------
    def linear_guess(self, omega_bar: float, amp: float = 1.0) -> NDArray[np.float64]:
        """Coefficients of the linearised system (elements linearised at ``system.x_ref``).

        See :func:`driveline.linear.periodic_response`; for the driveline the
        reference state is the gear pressed on its driving flank.
        """
        return linear.periodic_response(self.system, omega_bar, self.N, self.nu, amp).ravel()

    # -- stability (Hill's method) --------------------------------------------------
    def hill_exponents(self, z: NDArray[np.float64], omega_bar: float) -> NDArray[np.complex128]:
        """Floquet exponents by Hill's method [1/s]: one per family, selected by its eigenvector.

        The perturbation ``y = exp(s t) sum_k Y_k e^{i k Omega t}`` of the
        periodic solution gives the quadratic eigenproblem
        ``(J0 + s Delta1 + s^2 Delta2) Y = 0`` with J0 the HBM Jacobian,
        Delta1 = C (x) I + 2 Omega M (x) D and Delta2 = M (x) I. Each true
        exponent appears as a family ``lambda + i k Omega`` whose members'
        eigenvectors are the same harmonics shifted by ``-k``; the truncation
        resolves the members whose eigenvectors lie in the central harmonics.

        Selection: the eigenvalues are taken in the order of their
        eigenvector's *centroid* (the energy-weighted mean harmonic index
        ``sum k |c_k|^2 / sum |c_k|^2`` over the complex amplitudes ``c_k``,
        k = -N..N; 0 for the centred member, shifted by one per member), each
        accepted unless it is ``lambda + i k Omega`` (k != 0, within
        :data:`HILL_FAMILY_TOL` of a period's phase) of one already accepted
        and not that one's conjugate, until 2 ndof are taken: one multiplier
        per family, none twice.

        The centroid, unlike the eigenvector's share in the harmonic 0
        (Lazarus and Thomas, 2010), keeps a fold's member (its eigenvector
        sits in the harmonics +-1, centroid 0); the family test removes the
        second member of a family whose exponent's imaginary part is near
        ``Omega / 2`` (both members' centroids near +-1/2), which the
        eigenvalues nearest the real axis used to return twice (on the
        paper's driveline at N = 8, omega_bar = 1, ``|mu|`` = 0.981 four times,
        the 0.73 pair once). ``tests/test_hill.py`` checks the selection on a
        linear system, a Duffing oscillator's three sheets and the driveline
        against the monodromy along the HBM orbit itself.
        """
        return self.select_exponents(*self.hill_spectrum(z, omega_bar), omega_bar)

    def select_exponents(self, s: NDArray[np.complex128], V: NDArray[np.complex128],
                         omega_bar: float) -> NDArray[np.complex128]:
        """The 2 ndof Floquet exponents among Hill's eigenvalues ``s`` (eigenvectors ``V``, as
        :meth:`hill_spectrum` returns them), selected as :meth:`hill_exponents` says."""
        return _select_exponents(s, V[:self.size], self.ndof, self.N, self.Omega(omega_bar))

    def hill_spectrum(self, z: NDArray[np.float64], omega_bar: float, vectors: bool = True) -> Any:
        """All eigenvalues of Hill's problem [1/s] (and its eigenvectors), unselected.

        The quadratic eigenproblem of :meth:`hill_exponents` in its first-order
        form ``[Y, sY]`` (the mass ``M (x) I`` is invertible): a standard
        eigenproblem of size ``2 ndof (2N + 1)``, whose ``2 ndof (2N + 1)``
        eigenvalues hold every family ``lambda + i k Omega`` the truncation
        resolves and the spurious members at its edge.

        Parameters
        ----------
        z : ndarray
            The coefficients of the periodic solution (``ndof (2N + 1)``).
        omega_bar : float
            Its dimensionless excitation frequency.
        vectors : bool, optional
            Return the eigenvectors too (default); without them the
            eigenvalues alone are computed, several times faster.

        Returns
        -------
        s : ndarray of complex
            The eigenvalues [1/s].
        V : ndarray of complex, shape (2 ndof (2N + 1), s.size)
            The eigenvectors (columns; the first half is ``Y``); only when
            ``vectors`` is true.
        """
        _, J0, _, _ = self.residual(z, omega_bar)
        W = self.Omega(omega_bar)
        D1 = self._CI + 2.0 * W * self._MD
        n = self.size
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -self._MinvI @ J0
        A[n:, n:] = -self._MinvI @ D1
        if not vectors:
            return sla.eigvals(A, overwrite_a=True, check_finite=False)
        return sla.eig(A, overwrite_a=True, check_finite=False)

    # -- results ---------------------------------------------------------------------
    def evaluate(self, z: NDArray[np.float64], t: NDArray[np.float64], omega_bar: float) -> NDArray:
        """x(t) [DOF units] at times t [s] from coefficients z; shape (ndof, t.size)."""
        W = self.Omega(omega_bar)
        k = np.arange(1, self.N + 1)
        ph = np.outer(k, W * np.asarray(t, dtype=float))
        Z = z.reshape(self.ndof, self.nc)
        return Z[:, :1] + Z[:, 1::2] @ np.cos(ph) + Z[:, 2::2] @ np.sin(ph)
