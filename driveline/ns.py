"""Numerical simulation: time integration to the periodic steady state.

The reduced equations ``M x'' + C x' + K x + f_nl(x) = f(t)`` are integrated
with the classical fourth-order Runge-Kutta scheme at a fixed step, compiled
by numba; the nonlinear force is the sum over the system's nonlinear
elements, each evaluated by its compiled kernel of ``driveline._kernels``
(the same code the harmonic balance evaluates). The
step is a fixed fraction of the period of the stiffest mode (the 4.2 kHz
contact mode of the unloaded gear), ``points_per_mode`` steps per period of
that mode, rounded so that a whole number of steps spans the excitation
period: the samples fall exactly on the period, as the spectra need.

The steady state is reached in one of two ways, both judged by the same
criterion, the change of the state over one excitation period (a Poincare
section), scaled per coordinate, below ``rtol``:

``method="periods"``
    integrate whole periods until the criterion holds (or ``max_periods``);
``method="shooting"`` (default)
    Newton's method on the Poincare map, with the exact derivative of the
    discrete map (the tangent of the Runge-Kutta steps); the orbit found is
    accepted only if its Floquet multipliers show it stable (an attractor,
    the state plain integration would reach), and the period that meets the
    criterion is the one returned (its states are recorded during the
    tangent's integration: the same to the bit as a plain period from the
    same state, so it is not integrated again). Otherwise the solver falls
    back to ``"periods"``. This reaches the same steady state in a few periods'
    work instead of hundreds (the 11.7 Hz mode is damped at 1.2 %).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import scipy.linalg as sla
from numba import njit
from numpy.typing import NDArray

from . import _kernels, _stability, linear, response
from . import _validate as _v
from .response import Status
from .system import MechanicalSystem

__all__ = ["NSResult", "NSSweep", "steady_state", "periodic_orbit", "sweep", "integrate", "reference_period", "default_steps",
           "RESULT_STATUS", "SWEEP_STATUS"]

# --------------------------------------------------------------------------
# the compiled stepping kernel
# --------------------------------------------------------------------------
@njit(cache=True)
def _forcing(t, f0, fc, fs, kh, omega, cs, sn, F):
    """F = f(t), the excitation at one instant: each harmonic's cosine and sine evaluated once (cs, sn
    are work arrays), then every coordinate's sum in the order of the harmonics."""
    for j in range(kh.size):
        arg = kh[j] * omega * t
        cs[j] = math.cos(arg)
        sn[j] = math.sin(arg)
    for i in range(f0.size):
        s = f0[i]
        for j in range(kh.size):
            s += fc[j, i] * cs[j] + fs[j, i] * sn[j]
        F[i] = s


@njit(cache=True)
def _accel(x, v, F, Minv, C, K, Del, kel, kinds, kp, a, dg, rhs):
    """a = M^-1 (F - C v - K x - f_nl(x)) with F = f(t) from :func:`_forcing`; dg[e] = k_e g_e'(w_e)
    for the tangent (rhs is a work array)."""
    n = x.size
    for i in range(n):
        s = F[i]
        for j in range(n):
            s -= C[i, j] * v[j] + K[i, j] * x[j]
        rhs[i] = s
    for e in range(kinds.size):
        w = 0.0
        for j in range(n):
            w += Del[e, j] * x[j]
        g, dge = _kernels.backlash(kinds[e], w, kp[e, 0], kp[e, 1], kp[e, 2], kp[e, 3])
        for j in range(n):
            rhs[j] -= Del[e, j] * kel[e] * g
        dg[e] = kel[e] * dge
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += Minv[i, j] * rhs[j]
        a[i] = s


@njit(cache=True)
def _tangent_apply(Z, dg, Minv, C, K, Del, out, tmp, w):
    """out = A Z, A = [[0, I], [-Minv (K + sum_e dg_e d_e d_e^T), -Minv C]] (tmp, w are work arrays).

    Every entry is summed in the same order as a column-by-column product; the columns are the
    innermost loop, so that the compiler runs them several at once."""
    n = Minv.shape[0]
    m = Z.shape[1]
    for i in range(n):
        for c in range(m):
            out[i, c] = Z[n + i, c]
    for k in range(n):
        for c in range(m):
            tmp[k, c] = 0.0
        for j in range(n):
            Kkj = K[k, j]
            Ckj = C[k, j]
            for c in range(m):
                tmp[k, c] += Kkj * Z[j, c] + Ckj * Z[n + j, c]
    for e in range(dg.size):
        for c in range(m):
            w[c] = 0.0
        for j in range(n):
            d = Del[e, j]
            for c in range(m):
                w[c] += d * Z[j, c]
        for k in range(n):
            f = dg[e] * Del[e, k]
            for c in range(m):
                tmp[k, c] += f * w[c]
    for i in range(n):
        for c in range(m):
            out[n + i, c] = 0.0
        for k in range(n):
            mik = Minv[i, k]
            for c in range(m):
                out[n + i, c] -= mik * tmp[k, c]


@njit(cache=True)
def _run(y0, t0, h, nsteps, Minv, C, K, f0, fc, fs, kh, omega, Del, kel, kinds, kp,
         record, tangent, Y, Phi):
    """RK4 from state y0 at t0 over nsteps of size h.

    record: store the state at the start of every step in Y[:, i] (and the end in Y[:, nsteps]).
    tangent: propagate Phi (2n x 2n, start from identity) with the exact derivative of the steps.
    Returns the final state (and fills Y, Phi); stops early if the state is not finite. The
    excitation is evaluated three times a step (the two middle stages share their instant).
    """
    n = Minv.shape[0]
    ne = kinds.size
    y = y0.copy()
    a1, a2, a3, a4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    g1, g2, g3, g4 = np.empty(ne), np.empty(ne), np.empty(ne), np.empty(ne)
    xs, vs, rhs = np.empty(n), np.empty(n), np.empty(n)
    v2, v3, v4 = np.empty(n), np.empty(n), np.empty(n)
    F1, F2, F4 = np.empty(n), np.empty(n), np.empty(n)
    cs, sn = np.empty(kh.size), np.empty(kh.size)
    m = 2 * n
    if tangent:
        for i in range(m):
            for j in range(m):
                Phi[i, j] = 1.0 if i == j else 0.0
    D1, D2, D3, D4 = np.empty((m, m)), np.empty((m, m)), np.empty((m, m)), np.empty((m, m))
    Zs = np.empty((m, m))
    tmp, wv = np.empty((n, m)), np.empty(m)
    for step in range(nsteps):
        t = t0 + step * h
        if record:
            for i in range(m):
                Y[i, step] = y[i]
        x = y[:n]
        v = y[n:]
        _forcing(t, f0, fc, fs, kh, omega, cs, sn, F1)
        _accel(x, v, F1, Minv, C, K, Del, kel, kinds, kp, a1, g1, rhs)
        for i in range(n):
            xs[i] = x[i] + 0.5 * h * v[i]
            vs[i] = v[i] + 0.5 * h * a1[i]
            v2[i] = vs[i]
        _forcing(t + 0.5 * h, f0, fc, fs, kh, omega, cs, sn, F2)
        _accel(xs, vs, F2, Minv, C, K, Del, kel, kinds, kp, a2, g2, rhs)
        for i in range(n):
            xs[i] = x[i] + 0.5 * h * v2[i]
            vs[i] = v[i] + 0.5 * h * a2[i]
            v3[i] = vs[i]
        _accel(xs, vs, F2, Minv, C, K, Del, kel, kinds, kp, a3, g3, rhs)
        for i in range(n):
            xs[i] = x[i] + h * v3[i]
            vs[i] = v[i] + h * a3[i]
            v4[i] = vs[i]
        _forcing(t + h, f0, fc, fs, kh, omega, cs, sn, F4)
        _accel(xs, vs, F4, Minv, C, K, Del, kel, kinds, kp, a4, g4, rhs)
        if tangent:
            _tangent_apply(Phi, g1, Minv, C, K, Del, D1, tmp, wv)
            for i in range(m):
                for j in range(m):
                    Zs[i, j] = Phi[i, j] + 0.5 * h * D1[i, j]
            _tangent_apply(Zs, g2, Minv, C, K, Del, D2, tmp, wv)
            for i in range(m):
                for j in range(m):
                    Zs[i, j] = Phi[i, j] + 0.5 * h * D2[i, j]
            _tangent_apply(Zs, g3, Minv, C, K, Del, D3, tmp, wv)
            for i in range(m):
                for j in range(m):
                    Zs[i, j] = Phi[i, j] + h * D3[i, j]
            _tangent_apply(Zs, g4, Minv, C, K, Del, D4, tmp, wv)
            for i in range(m):
                for j in range(m):
                    Phi[i, j] += h / 6.0 * (D1[i, j] + 2.0 * D2[i, j] + 2.0 * D3[i, j] + D4[i, j])
        ok = True
        for i in range(n):
            y[i] = x[i] + h / 6.0 * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i])
            y[n + i] = v[i] + h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i])
            if not (math.isfinite(y[i]) and math.isfinite(y[n + i])):
                ok = False
        if not ok:
            return y
    if record:
        for i in range(m):
            Y[i, nsteps] = y[i]
    return y


# --------------------------------------------------------------------------
# the system, prepared for the kernel
# --------------------------------------------------------------------------
class _Prepared:
    """The arrays the kernel needs, from a system of the protocol."""

    def __init__(self, system: MechanicalSystem) -> None:
        if not isinstance(system, MechanicalSystem):
            _v.fail("system", "a system of the protocol (M, C, K, excitation, omega_ref, elements, "
                    "outputs, ...)", type(system).__name__,
                    "derive from driveline.system.System, e.g. dl.Driveline(p)")
        self.system = system
        self.M = np.asarray(system.M, dtype=float)
        self.Minv = np.linalg.inv(self.M)
        self.C = np.ascontiguousarray(system.C, dtype=float)
        self.K = np.ascontiguousarray(system.K, dtype=float)
        self.n = self.M.shape[0]
        ne = len(system.elements)
        self.Del = np.ascontiguousarray(np.asarray(system.element_directions, dtype=float).reshape(ne, self.n))
        self.kel = np.asarray(system.element_stiffness, dtype=float).reshape(ne)
        kernels = [e.law.kernel for e in system.elements]
        self.kinds = np.array([k for k, _ in kernels], dtype=np.int64)
        self.kp = np.array([np.asarray(p, dtype=float) for _, p in kernels]).reshape(ne, 4)
        ex = system.excitation
        ks = sorted(ex.harmonics)
        self.kh = np.array(ks, dtype=float) if ks else np.zeros(0)
        self.f0 = np.asarray(ex.mean, dtype=float)
        self.fc = np.array([ex.harmonics[k].real for k in ks]).reshape(len(ks), self.n)
        self.fs = np.array([-ex.harmonics[k].imag for k in ks]).reshape(len(ks), self.n)
        self.x_scale = np.asarray(system.x_scale, dtype=float)
        # the stiffest mode, with every element's stiffness fully engaged
        Kc = self.K + (self.Del.T * np.abs(self.kel)) @ self.Del
        w2 = sla.eigh(Kc, self.M, eigvals_only=True) if np.allclose(self.M, self.M.T) else np.abs(
            np.linalg.eigvals(self.Minv @ Kc))
        self.f_max = float(np.sqrt(max(np.max(w2), 0.0)) / (2 * np.pi))

    def run(self, y0, t0, h, nsteps, omega, record=False, tangent=False):
        m = 2 * self.n
        Y = np.empty((m, nsteps + 1)) if record else np.empty((m, 1))
        Phi = np.empty((m, m))
        y = _run(np.asarray(y0, dtype=float), float(t0), float(h), int(nsteps), self.Minv, self.C,
                 self.K, self.f0, self.fc, self.fs, self.kh, float(omega), self.Del, self.kel,
                 self.kinds, self.kp, record, tangent, Y, Phi)
        return y, (Y if record else None), (Phi if tangent else None)


def default_steps(system: MechanicalSystem, omega_bar: float, points_per_mode: int = 48,
                  multiple: int = 8) -> int:
    """Steps per excitation period: ``points_per_mode`` per period of the stiffest mode.

    Parameters
    ----------
    system : MechanicalSystem
        The system (any :class:`~driveline.system.MechanicalSystem`).
    omega_bar : float
        The excitation frequency over f_N, or the range swept (from, to).
    points_per_mode : int, optional
        RK4 steps per period of the stiffest (contact) mode; default ``48``.
    multiple : int, optional
        The steps are rounded up to a multiple of this; default ``8``.

    Returns
    -------
    int
        Steps per excitation period: ``points_per_mode`` per period of the stiffest mode.
    """
    prep = system if isinstance(system, _Prepared) else _Prepared(system)
    T = 2 * math.pi / (omega_bar * prep.system.omega_ref)
    n = max(int(math.ceil(T * prep.f_max * points_per_mode)), 64)
    return int(math.ceil(n / multiple) * multiple)


def integrate(system: MechanicalSystem, y0: NDArray, t_span: tuple[float, float], omega_bar: float,
              steps: int) -> tuple[NDArray, NDArray]:
    """Plain fixed-step integration (for tests and references): times and states (2n, steps+1).

    Parameters
    ----------
    system : MechanicalSystem
        The system (any :class:`~driveline.system.MechanicalSystem`).
    y0 : ndarray
        The state (x, v) at the start.
    t_span : tuple[float, float]
        The times [s] from and to.
    omega_bar : float
        The excitation frequency over f_N, or the range swept (from, to).
    steps : int
        The number of RK4 steps.

    Returns
    -------
    tuple[ndarray, ndarray]
        Plain fixed-step integration (for tests and references): times and states (2n, steps+1).
    """
    prep = _Prepared(system)
    t0, t1 = t_span
    h = (t1 - t0) / steps
    _, Y, _ = prep.run(y0, t0, h, steps, omega_bar * system.omega_ref, record=True)
    return t0 + h * np.arange(steps + 1), Y


def reference_period(system: MechanicalSystem, y0: NDArray, omega_bar: float, rtol: float = 1e-13,
                     max_step_per_period: int | None = 5000) -> dict[str, Any]:
    """One excitation period by an adaptive integrator (scipy's DOP853), with every crossing of a
    breakpoint of a piecewise-linear law located as an event: an independent reference.

    Parameters
    ----------
    system : MechanicalSystem
        Any system of the protocol; its elements' laws are evaluated by their
        compiled kernels, and the breakpoints of the piecewise-linear ones
        (:meth:`~driveline.smoothing.ForceLaw.pieces`) are the events.
    y0 : ndarray, shape (2 ndof,)
        The state at t = 0.
    omega_bar : float
    rtol : float
        Relative tolerance (the absolute one is ``rtol * 1e-5``).
    max_step_per_period : int or None
        The step is at most ``1 / max_step_per_period`` of the period (None: no limit).

    Returns
    -------
    dict
        ``y`` (the state after the period), ``events`` (sorted event times [s]),
        ``T`` (the period [s]), ``seconds`` (wall time), ``success``.
    """
    from scipy.integrate import solve_ivp

    prep = _Prepared(system)
    n = prep.n
    Minv = prep.Minv
    MC, MK = Minv @ prep.C, Minv @ prep.K
    w = _v.positive_float("omega_bar", omega_bar) * system.omega_ref
    T = 2 * math.pi / w
    f0 = Minv @ prep.f0
    harm = [(int(k), Minv @ system.excitation.harmonics[k]) for k in sorted(system.excitation.harmonics)]
    els = [(prep.Del[e], prep.kel[e], Minv @ prep.Del[e], int(prep.kinds[e]), prep.kp[e])
           for e in range(prep.kinds.size)]

    def f(t, y):
        x, v = y[:n], y[n:]
        a = f0
        for k, Fk in harm:
            a = a + (Fk * np.exp(1j * (k * w) * t)).real
        a = a - MC @ v - MK @ x
        for d, k, md, kind, kp in els:
            g, _ = _kernels.backlash(kind, float(d @ x), kp[0], kp[1], kp[2], kp[3])
            a = a - k * g * md
        return np.concatenate([v, a])

    events = []
    for e, el in enumerate(system.elements):
        try:
            breaks = el.law.pieces()[0]
        except ValueError:   # a smooth law: no events
            continue
        events += [lambda t, y, d=prep.Del[e], c=float(c): d @ y[:n] - c for c in breaks]
    t0 = time.perf_counter()
    sol = solve_ivp(f, (0, T), np.asarray(y0, dtype=float), method="DOP853", rtol=rtol, atol=rtol * 1e-5,
                    events=events or None, max_step=T / max_step_per_period if max_step_per_period else np.inf)
    ev = np.sort(np.concatenate(sol.t_events)) if events else np.zeros(0)
    return {"y": sol.y[:, -1], "events": ev, "T": T, "seconds": time.perf_counter() - t0, "success": sol.success}


# --------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------
#: NSResult.status: the statuses it can return (:class:`driveline.response.Status`) and their words
RESULT_STATUS = {
    Status.CONVERGED: "periodic steady state reached",
    Status.MAX_ITER: "the shooting iterations ran out (periodic_orbit)",
    Status.MAX_PERIODS: "no steady state within max_periods",
    Status.NON_FINITE: "the state became non-finite",
}

#: NSSweep.status: what each value means
SWEEP_STATUS = response.POINT_SWEEP_STATUS


@dataclass
class NSResult(response.PeriodicResult):
    """Periodic steady state by time integration (scipy-style result; the fields of
    :class:`driveline.response.PeriodicResult`).

    Attributes
    ----------
    t : ndarray, shape (nu * steps,)
        Times of the returned periods [s] (the last nu periods; endpoint excluded).
    y : ndarray, shape (2 ndof, nu * steps)
        States (displacements then velocities) at those times.
    omega_bar : float
    success : bool
    status : Status
        0 periodic steady state reached; 6 no steady state within max_periods;
        4 the state became non-finite; 1 the shooting iterations ran out
        (:func:`periodic_orbit` only; see :data:`RESULT_STATUS`).
    message : str
    iterations : int
        Newton iterations of the shooting (0 when plain periods reached the state).
    periods : int
        Excitation periods integrated (each shooting iteration integrates one).
    nfev, njev : int
        Periods integrated (evaluations of the period map), and of them those with the tangent (the
        discrete monodromy).
    residual : float
        Scaled change of the state over the last period (the Poincare residual).
    steps_per_period : int
    method : str
        ``"shooting"`` or ``"periods"``: how the steady state was reached.
    multipliers : ndarray or None
        Eigenvalues of the discrete monodromy matrix (shooting only).
    stable : bool or None
        The criterion of ``driveline._stability`` on the multipliers.
    elapsed : float
        Wall time [s].
    settings : dict
        The settings of :func:`steady_state`.
    """

    system: Any = field(repr=False)
    t: NDArray[np.float64] = field(repr=False)
    y: NDArray[np.float64] = field(repr=False)
    omega_bar: float
    success: bool
    status: Status
    message: str
    iterations: int
    periods: int
    residual: float
    steps_per_period: int
    nu: int = 1
    method: str = "periods"
    multipliers: NDArray[np.complex128] | None = None
    stable: bool | None = None
    nfev: int = 0
    njev: int = 0
    elapsed: float = 0.0
    settings: dict[str, Any] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self._set_multipliers(self.multipliers)

    @property
    def poincare_residual(self) -> float:
        """The Poincare residual (``residual``)."""
        return self.residual

    @property
    def start_state(self) -> NDArray[np.float64]:
        """The periodic state at t = 0 (where a neighbouring point's integration starts)."""
        return self.y[:, 0].copy()

    # -- the response-module protocol ----------------------------------------------
    def samples(self) -> tuple[NDArray, NDArray, NDArray]:
        """``(t, x, v)`` at the integration steps of the returned period(s) (endpoint excluded)."""
        n = self.system.ndof
        return self.t, self.y[:n], self.y[n:]

    def extremes(self, combination: NDArray[np.float64], samples: tuple | None = None) -> tuple[float, float]:
        """(min, max) of ``combination . x(t)``, refined between steps by cubic Hermite interpolation
        (the steps are the samples; ``samples`` is accepted for the common protocol)."""
        n = self.system.ndof
        c = np.asarray(combination, dtype=float)
        x, v = c @ self.y[:n], c @ self.y[n:]
        h = self.t[1] - self.t[0]
        out = []
        for sign in (-1.0, 1.0):
            best = float(np.max(sign * x))
            idx = np.nonzero((sign * v[:-1] > 0) & (sign * v[1:] <= 0))[0]
            if idx.size:
                p = _hermite_extrema(x[idx], x[idx + 1], v[idx] * h, v[idx + 1] * h)
                if p.size:
                    best = max(best, float(np.max(sign * p)))
            out.append(sign * best)
        return out[0], out[1]

    def harmonics(self, column: str, n_harmonics: int) -> tuple[NDArray, NDArray]:
        """Amplitude and phase of the harmonics of one period of ``column`` (e.g. ``"delta2"``)."""
        th = self.time_history()
        steps = self.steps_per_period * self.nu
        return response.harmonics_of_samples(th[column].to_numpy()[:steps], n_harmonics)


def _hermite_extrema(x0: NDArray, x1: NDArray, v0: NDArray, v1: NDArray) -> NDArray:
    """The values at the stationary points in [0, 1] of the cubic Hermite interpolants
    p(s) = H(x0, v0, x1, v1; s) of many steps at once (``v`` already times the step).

    p'(s) = a s^2 + b s + c; its real roots, by the cancellation-free quadratic formula (a linear
    p' where a = 0, none where a = b = 0), every root in [0, 1] evaluated; returned flat, in no
    particular order."""
    a = 6 * x0 + 3 * v0 - 6 * x1 + 3 * v1
    b = -6 * x0 - 4 * v0 + 6 * x1 - 2 * v1
    c = v0
    roots = []
    quad = a != 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = b * b - 4.0 * a * c
        ok = quad & (disc >= 0.0)
        sq = np.sqrt(np.where(ok, disc, 0.0))
        q = -0.5 * (b + np.where(b >= 0.0, sq, -sq))
        roots.append(np.where(ok & (q != 0.0), q / a, np.nan))
        roots.append(np.where(ok & (q != 0.0), c / q, np.where(ok, 0.0, np.nan)))  # q = 0: b = c = 0
        lin = ~quad & (b != 0.0)
        roots.append(np.where(lin, -c / b, np.nan))
    r = np.stack(roots)
    take = np.isfinite(r) & (r >= 0.0) & (r <= 1.0)
    k = np.nonzero(take)
    r = r[k]
    x0, x1, v0, v1 = x0[k[1]], x1[k[1]], v0[k[1]], v1[k[1]]
    return ((2 * r**3 - 3 * r**2 + 1) * x0 + (r**3 - 2 * r**2 + r) * v0
            + (-2 * r**3 + 3 * r**2) * x1 + (r**3 - r**2) * v1)


def _scaled_norm(r: NDArray, prep: _Prepared, omega: float) -> float:
    scale = np.concatenate([prep.x_scale, prep.x_scale * omega])
    return float(np.max(np.abs(r) / scale))


def _check_positive_int(name: str, value: Any) -> int:
    return _v.integer(name, value, 1)


def steady_state(
    system: MechanicalSystem,
    omega_bar: float,
    y0: NDArray | None = None,
    steps_per_period: int | None = None,
    points_per_mode: int = 48,
    rtol: float = 1e-7,
    max_periods: int = 3000,
    method: str = "shooting",
    max_shooting: int = 12,
    nu: int = 1,
) -> NSResult:
    """Integrate to the periodic steady state at one frequency.

    Parameters
    ----------
    system : MechanicalSystem
        Any system of the protocol (its elements are evaluated by their compiled kernels).
    omega_bar : float
        Normalised excitation frequency (> 0).
    y0 : ndarray, optional
        Start state ``(x, v)`` at t = 0; default the periodic solution of the
        system linearised with the teeth in contact.
    steps_per_period : int, optional
        Fixed RK4 steps per excitation period; default :func:`default_steps`.
    points_per_mode : int
        Steps per period of the stiffest mode, for the default step count.
    rtol : float
        Tolerance on the change of the scaled state over one period (> 0).
    max_periods : int
        Periods before giving up (``success=False``).
    method : {"shooting", "periods"}
        See the module docstring.
    max_shooting : int
        Newton iterations before shooting falls back to plain periods.
    nu : int
        Periods returned (and the period of the sought response, in excitation periods).

    Returns
    -------
    NSResult
        Never raises on non-convergence or divergence: check ``success``.
    """
    t_start = time.perf_counter()
    w = _v.positive_float("omega_bar", omega_bar)
    rtol = _v.real("rtol", rtol, positive=True)
    max_periods = _check_positive_int("max_periods", max_periods)
    max_shooting = _check_positive_int("max_shooting", max_shooting)
    nu = _check_positive_int("nu", nu)
    method = _v.choice("method", method, ("shooting", "periods"))
    prep = _Prepared(system)
    if steps_per_period is None:
        steps_per_period = default_steps(prep, w, points_per_mode)
    steps_per_period = _check_positive_int("steps_per_period", steps_per_period)
    omega = w * system.omega_ref
    T = 2 * math.pi * nu / omega
    N = steps_per_period * nu
    h = T / N
    y = linear.initial_state(system, w) if y0 is None else _v.state("y0", y0, prep.n)
    periods = shooting = nfev = njev = 0
    mult = None
    used = "periods"
    y_start = y.copy()
    settings = {"steps_per_period": steps_per_period, "rtol": rtol, "max_periods": max_periods,
                "method": method, "max_shooting": max_shooting, "nu": nu}

    def result(Y_, ok_, status_, msg_, res_, mult_=None) -> NSResult:
        return NSResult(system, h * np.arange(Y_.shape[1]), Y_, w, ok_, status_, msg_, shooting, periods, res_,
                        steps_per_period, nu, used, mult_, None, nfev, njev, time.perf_counter() - t_start,
                        settings)

    if method == "shooting":
        for _ in range(max_shooting):
            # the states are recorded as well: the period that converges is the returned one
            yT, Yp, Phi = prep.run(y, 0.0, h, N, omega, record=True, tangent=True)
            periods += nu
            nfev += 1
            njev += 1
            if not np.all(np.isfinite(yT)):
                break
            r = yT - y
            res_p = _scaled_norm(r, prep, omega)
            if res_p <= rtol:
                mult = np.linalg.eigvals(Phi)
                break
            try:
                dy = np.linalg.solve(Phi - np.eye(2 * prep.n), -r)
            except np.linalg.LinAlgError:
                break
            y = y + dy
            shooting += 1
        if mult is not None and _stability.stable_multipliers(mult):
            # the converged period is its own verification: a plain period from the same state gives the
            # same states to the bit (the kernel's state arithmetic does not depend on the tangent), so it
            # is not integrated again
            used = "shooting"
            return result(Yp[:, :N], True, Status.CONVERGED,
                          f"{RESULT_STATUS[Status.CONVERGED]} ({used}, {periods} periods)", res_p, mult)
        else:
            # not an attractor, or no convergence: plain periods from the start state
            y, mult = y_start.copy(), None
    # plain periods until the criterion holds on two consecutive periods (the
    # transient of a lightly damped mode can pass through a small change once)
    below = 0
    res = math.inf
    Y = None
    while periods < max_periods or Y is None:
        yT, Y, _ = prep.run(y, 0.0, h, N, omega, record=True)
        periods += nu
        nfev += 1
        if not np.all(np.isfinite(yT)):
            return result(np.empty((2 * prep.n, 0)), False, Status.NON_FINITE,
                          f"{RESULT_STATUS[Status.NON_FINITE]} after {periods} periods", math.nan)
        res = _scaled_norm(yT - y, prep, omega)
        y = yT
        below = below + 1 if res <= rtol else 0
        if below >= 2:
            break
    if res <= rtol:
        return result(Y[:, :N], True, Status.CONVERGED,
                      f"{RESULT_STATUS[Status.CONVERGED]} ({used}, {periods} periods)", res, mult)
    return result(Y[:, :N], False, Status.MAX_PERIODS,
                  f"{RESULT_STATUS[Status.MAX_PERIODS]} = {max_periods}: the state still changes by {res:.2g} "
                  f"(scaled) over a period, tolerance {rtol:g}", res, mult)


def periodic_orbit(system: MechanicalSystem, omega_bar: float, y0: NDArray, steps_per_period: int | None = None,
                   points_per_mode: int = 48, rtol: float = 1e-9, max_shooting: int = 20) -> NSResult:
    """The periodic orbit of the discrete map nearest ``y0``, stable or not, with its monodromy's multipliers.

    Newton's method on the Poincare map (as the shooting of
    :func:`steady_state`), but without the filter that keeps only attractors:
    an unstable orbit (the middle sheet of a fold, say) is returned too. Its
    multipliers are the eigenvalues of the discrete map's derivative, to set
    against another method's (Hill's for the harmonic balance).

    Parameters
    ----------
    system : MechanicalSystem
    omega_bar : float
        Normalised excitation frequency (> 0).
    y0 : ndarray, shape (2 ndof,)
        Start state (displacements then velocities) at t = 0, e.g. another
        method's orbit.
    steps_per_period, points_per_mode
        As in :func:`steady_state`.
    rtol : float
        Tolerance on the scaled change of the state over one period (> 0).
    max_shooting : int
        Newton iterations.

    Returns
    -------
    NSResult
        ``method`` ``"shooting (any stability)"``; ``multipliers`` and
        ``stable`` of the converged orbit; status 0, 1 (the iterations ran
        out) or 4 (non-finite). Never raises on non-convergence.
    """
    t_start = time.perf_counter()
    w = _v.positive_float("omega_bar", omega_bar)
    rtol = _v.real("rtol", rtol, positive=True)
    max_shooting = _check_positive_int("max_shooting", max_shooting)
    prep = _Prepared(system)
    steps = default_steps(prep, w, points_per_mode) if steps_per_period is None else steps_per_period
    steps = _check_positive_int("steps_per_period", steps)
    y = _v.state("y0", y0, prep.n)
    omega = w * system.omega_ref
    h = 2 * math.pi / omega / steps
    settings = {"steps_per_period": steps, "rtol": rtol, "max_shooting": max_shooting}
    res, mult, status = math.inf, None, Status.MAX_ITER
    Yp = None
    for it in range(max_shooting + 1):
        # the states recorded as well: the converged period is the one returned (see steady_state)
        yT, Yp, Phi = prep.run(y, 0.0, h, steps, omega, record=True, tangent=True)
        if not (np.all(np.isfinite(yT)) and np.all(np.isfinite(Phi))):
            status = Status.NON_FINITE
            break
        res = _scaled_norm(yT - y, prep, omega)
        if res <= rtol:
            status, mult = Status.CONVERGED, np.linalg.eigvals(Phi)
            break
        if it == max_shooting:
            break
        # least squares: a singular shooting matrix (a multiplier at +1) stalls, it does not raise
        y = y + np.linalg.lstsq(Phi - np.eye(2 * prep.n), -(yT - y), rcond=None)[0]
    Y = Yp[:, :steps] if status == Status.CONVERGED else np.empty((2 * prep.n, 0))
    msg = RESULT_STATUS[status] + (f" after {it} iterations; scaled residual {res:.2g}, tolerance {rtol:g}"
                                   if status != Status.NON_FINITE else "")
    return NSResult(system, h * np.arange(Y.shape[1]), Y, w, status == Status.CONVERGED, status, msg, it,
                    it + 1, res, steps, 1, "shooting (any stability)", mult, None, it + 1, it + 1,
                    time.perf_counter() - t_start, settings)


# --------------------------------------------------------------------------
# sweeps
# --------------------------------------------------------------------------
@dataclass
class NSSweep(response.PointSweep):
    """A frequency sweep by time integration (a :class:`driveline.response.PointSweep`).

    Attributes
    ----------
    points : list of NSResult
        One per requested omega_bar, in the order swept.
    direction : str
    elapsed : float
        Wall time [s].
    settings : dict
        The frequencies and the settings passed to :func:`steady_state`.
    success : bool
        ``status == 0``.
    status : int
        0 every point reached its steady state; 1 some points did not reach a
        steady state (see ``failures``). See :data:`SWEEP_STATUS`.
    message : str
    failures : list of Failure
        The points that did not converge.

    ``to_frame()``: one row per converged point (``stable`` from the shooting
    multipliers when available; ``iterations``: shooting iterations).
    """


def _solve_point(system: MechanicalSystem, kwargs: dict[str, Any], omega_bar: float,
                 previous: NSResult | None) -> NSResult:
    """One point of a sweep, from the previous steady state when there is one."""
    return steady_state(system, omega_bar, y0=None if previous is None else previous.start_state, **kwargs)


def sweep(
    system: MechanicalSystem,
    omega_bar: NDArray | list[float],
    direction: str = "up",
    executor: Any = None,
    progress: Callable[[float], None] | None = None,
    **kwargs: Any,
) -> NSSweep:
    """Steady states over a set of frequencies (the driver :func:`driveline.response.point_sweep`).

    Parameters
    ----------
    system : MechanicalSystem
    omega_bar : array_like
        The frequencies (positive).
    direction : {"up", "down", "independent"}
        ``"up"``/``"down"``: in increasing/decreasing order, each point started
        from the previous steady state (the physical sweep, which follows one
        branch through hysteresis). ``"independent"``: each point from the
        default start, through ``executor`` when given.
    executor : concurrent.futures.Executor, optional
        For ``"independent"``: anything with ``map`` (a process pool, a
        distributed client's executor). Default: in this process.
    progress : callable, optional
        Called with omega_bar after each point.
    **kwargs
        Passed to :func:`steady_state` (rtol, steps_per_period, method, ...).

    Returns
    -------
    NSSweep
    """
    w = response.frequencies(omega_bar)
    if "y0" in kwargs:
        _v.fail("y0", "left out of a sweep (it chooses its own start states)", "a start state")
    pts, elapsed = response.point_sweep(functools.partial(_solve_point, system, kwargs), w, direction,
                                        executor, progress)
    return NSSweep(pts, direction, elapsed, {"omega_bar": w.tolist(), **kwargs}, system=system)
