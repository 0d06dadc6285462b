"""The exact solution of a piecewise-linear system: event-driven, in closed form, no time step.

For a system whose nonlinear elements have piecewise-linear laws (the exact
backlash of Eq. 4, :class:`driveline.smoothing.ExactBacklash`), the equations
are linear between the instants where an element's deflection crosses a
breakpoint of its law (a contact opens or closes). In each such *mode* the
first-order form ``y' = A y + b(t)``, ``y = (x, v)``, with harmonic forcing has
the closed-form solution

    q = V^-1 y,   q_j(t0 + tau) = e^{lam_j tau} (q_j(t0) - P_j(t0)) + P_j(t0 + tau),
    P_j(t) = sum_nu beta_{j,nu} e^{i nu t} / (i nu - lam_j),

(A = V diag(lam) V^-1, beta the modal amplitudes of the forcing terms
e^{i nu t}, nu = 0, +-omega, +-2 omega, ...; a mode with lam = 0, the floating
gear, takes its constant forcing as the secular term beta_{j,0} tau). Each
event is located by sampling the closed form on a grid finer than the fastest
mode, bracketing every sign change of the distance to the boundary and every
extremum that reaches past it, and refining the root by Brent's method to
near machine precision; the mode then switches. The mesh stiffness switches
at the events; its damping acts always (the reading of the book).

The periodic steady state is found by Newton's method on the exact period
map (shooting). Its derivative, the monodromy matrix, is the product of the
segments' transition matrices ``V e^{lam tau} V^-1`` and the saltation
matrices ``I + (f+ - f-) n^T / (n^T f-)`` at the events (the identity for the
continuous force laws here, computed all the same); its eigenvalues are the
Floquet multipliers of the exact orbit. Grazing (an event with vanishing
relative velocity, or an extremum that touches a boundary) is reported, and
an accumulation of events beyond ``max_events`` per period (chattering)
stops the solver with a status.

A period map is one compiled call (``_march``) over the modes prepared
so far, stacked: each segment's start, event search, closed-form end state,
transition and omega-sensitivity, and each event's saltation; a mode the
orbit enters for the first time (its eigen-decomposition, in NumPy) is
prepared between two such calls.
"""

from __future__ import annotations

import cmath
import functools
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import pandas as pd
import scipy.linalg as sla
from numba import njit
from numpy.typing import NDArray

from . import _stability, linear, response
from . import _validate as _v
from .continuation import MarginStep
from .response import Status
from .system import MechanicalSystem

__all__ = ["ExactResult", "ExactSweep", "ExactBranch", "ShootingProblem", "steady_state", "sweep", "branch",
           "period_map", "verify", "VERIFY_TOL", "RESULT_STATUS", "SWEEP_STATUS"]

#: ExactResult.status: the statuses it can return (:class:`driveline.response.Status`) and their words
RESULT_STATUS = {
    Status.CONVERGED: "periodic steady state reached",
    Status.MAX_ITER: "shooting did not converge within max_iter",
    Status.CHATTERING: "chattering: more events in one period than max_events",
    Status.NON_FINITE: "the state became non-finite",
    Status.UNVERIFIED: "the converged orbit failed its verification",
}

#: ExactSweep.status: what each value means
SWEEP_STATUS = response.POINT_SWEEP_STATUS


#: a stiffness (as a squared frequency) or damping rate below this fraction of the system's own
#: scale, in mass-normalised coordinates, is zero: what rounding leaves of an exact zero
_RIGID_TOL = 1e-13


def _rigid_motions(M: NDArray, K: NDArray, C: NDArray) -> tuple[NDArray, NDArray] | None:
    """The motions of a regime that no stiffness and no damping hold, and their complement.

    In the mass-normalised coordinates ``L^-1 x`` (``M = L L^T``) the stiffness and damping
    are symmetric; a rigid motion is a common null vector of both (to rounding, below
    ``_RIGID_TOL`` of the largest squared frequency and of the largest of the damping rate and
    the fastest frequency). Returns ``(R, Q)``: the rigid motions ``R`` (n x m) and a complement
    ``Q`` (n x (n - m)), both mass-orthonormal and mass-orthogonal to each other, or None when
    there is no rigid motion (the regime's matrix ``A`` is then diagonalisable).
    """
    L = np.linalg.cholesky(M)
    Li = np.linalg.inv(L)
    Kt = Li @ K @ Li.T
    Ct = Li @ C @ Li.T
    wk, Zk = np.linalg.eigh(0.5 * (Kt + Kt.T))
    k_scale = float(np.max(np.abs(wk), initial=0.0))
    free = Zk[:, np.abs(wk) <= _RIGID_TOL * k_scale]
    if not free.shape[1]:
        return None
    c_scale = max(float(np.max(np.abs(np.linalg.eigvalsh(0.5 * (Ct + Ct.T))), initial=0.0)),
                  math.sqrt(k_scale))
    wc, Zc = np.linalg.eigh(free.T @ (0.5 * (Ct + Ct.T)) @ free)
    r = free @ Zc[:, np.abs(wc) <= _RIGID_TOL * c_scale]
    if not r.shape[1]:
        return None
    wp, Zp = np.linalg.eigh(np.eye(M.shape[0]) - r @ r.T)
    q = Zp[:, wp > 0.5]
    return Li.T @ r, Li.T @ q


class _Mode:
    """One linear regime: every element on one piece of its law.

    Its closed form is modal: ``y = V q`` with ``q' = lam q + beta(t)``. Where a part of the
    system moves freely in this regime, held by no stiffness and no damping (a flywheel and a
    gear between a clutch spring and an open backlash), ``A`` is not diagonalisable: each such
    rigid motion is a Jordan pair of the zero eigenvalue, ``a' = adot + beta_a``,
    ``adot' = beta_adot``, whose position row is marked by ``jp`` (the index of its rate's row;
    -1 elsewhere) and carries the terms ``c_adot tau`` and ``beta_adot tau^2 / 2``. The rigid
    motions are split off exactly (:func:`_rigid_motions`) and the rest is diagonalised.
    """

    def __init__(self, ex: "_Exact", pieces: tuple[int, ...]) -> None:
        n = ex.n
        K = ex.K.copy()
        offset = np.zeros(n)
        for e, i in enumerate(pieces):
            d, k = ex.D[e], ex.k[e]
            K += k * ex.slopes[e][i] * np.outer(d, d)
            offset -= k * ex.offsets[e][i] * d
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -ex.Minv @ K
        A[n:, n:] = -ex.Minv @ ex.C
        jp = np.full(2 * n, -1, dtype=np.int64)
        rigid = _rigid_motions(ex.M, K, ex.C)
        if rigid is None:
            # balance first (an exact diagonal scaling by powers of two): the eigenvectors of the
            # contact modes are then well conditioned (cond 5 instead of 7e4 for the driveline)
            Ab, (dsc, _) = sla.matrix_balance(A, permute=False, separate=True)
            lam, Vb = np.linalg.eig(Ab)
            scale = np.max(np.abs(lam))
            zero = np.abs(lam) < 1e-10 * scale
            lam = np.where(zero, 0.0, lam)
            V = dsc[:, None] * Vb
            Vinv = np.linalg.inv(Vb) / dsc[None, :]
        else:
            # x = R a + Q b (R^T M R = I, Q^T M Q = I, Q^T M R = 0, K R = C R = 0): the rigid
            # motions a are free of the rest, which is diagonalised in its own coordinates b
            R, Q = rigid
            m, nb = R.shape[1], 2 * Q.shape[1]
            lam_b = np.zeros(0, dtype=complex)
            Vbb = np.zeros((0, 0), dtype=complex)
            dsc = np.ones(0)
            if nb:
                Ared = np.zeros((nb, nb))
                Ared[:nb // 2, nb // 2:] = np.eye(nb // 2)
                Ared[nb // 2:, :nb // 2] = -Q.T @ K @ Q
                Ared[nb // 2:, nb // 2:] = -Q.T @ ex.C @ Q
                Ab, (dsc, _) = sla.matrix_balance(Ared, permute=False, separate=True)
                lam_b, Vbb = np.linalg.eig(Ab)
            scale = float(np.max(np.abs(lam_b), initial=0.0))
            zero_b = np.abs(lam_b) < 1e-10 * scale
            lam = np.concatenate([np.where(zero_b, 0.0, lam_b), np.zeros(2 * m)])
            zero = np.concatenate([zero_b, np.ones(2 * m, dtype=bool)])
            Vb = dsc[:, None] * Vbb
            V = np.zeros((2 * n, 2 * n), dtype=complex)
            V[:n, :nb] = Q @ Vb[:nb // 2]
            V[n:, :nb] = Q @ Vb[nb // 2:]
            V[:n, nb:nb + m] = R
            V[n:, nb + m:] = R
            Vinv = np.zeros((2 * n, 2 * n), dtype=complex)
            if nb:
                QM = Q.T @ ex.M
                Vinv[:nb] = (np.linalg.inv(Vbb) / dsc[None, :]) @ np.block(
                    [[QM, np.zeros_like(QM)], [np.zeros_like(QM), QM]])
            RM = R.T @ ex.M
            Vinv[nb:nb + m, :n] = RM
            Vinv[nb + m:, n:] = RM
            jp[nb:nb + m] = np.arange(nb + m, nb + 2 * m)
        self.pieces, self.A, self.lam, self.V = pieces, A, lam, V
        self.Vinv = Vinv
        self.zero = zero
        self.jp = jp
        self.K, self.offset = K, offset
        self.ax = ex.D @ V[:n]                       # element deflections from modal coordinates
        self.fastest = float(scale)
        g0 = np.zeros(2 * n)
        g0[n:] = ex.Minv @ (ex.f0 + offset)
        self.beta0 = self.Vinv @ g0
        self.beta = []                                # (k, amplitude of e^{i k omega t})
        for k, F in ex.harmonics:
            g = np.zeros(2 * n, dtype=complex)
            g[n:] = ex.Minv @ (0.5 * F)
            self.beta.append((k, self.Vinv @ g, self.Vinv @ np.conj(g)))
        self._omega = None

    def at_frequency(self, omega: float) -> None:
        """The particular solution's terms for this excitation frequency [rad/s]."""
        if self._omega == omega:
            return
        nus, cols, ks = [0.0], [], [0]
        lam = self.lam
        with np.errstate(divide="ignore", invalid="ignore"):
            P0 = np.where(self.zero, 0.0, -self.beta0 / np.where(self.zero, 1.0, lam))
        cols.append(P0)
        for k, bp, bm in self.beta:
            for kk, b in ((k, bp), (-k, bm)):
                nus.append(kk * omega)
                ks.append(kk)
                cols.append(b / (1j * kk * omega - lam))
        self.nu = np.array(nus)
        self.P = np.ascontiguousarray(np.array(cols).T)   # (2n, n_nu)
        pos = np.flatnonzero(self.jp >= 0)
        rate = self.jp[pos]
        inu = 1j * self.nu[1:]
        # a rigid motion's position also integrates its rate's particular solution: P_a += P_adot / (i nu)
        self.P[pos, 1:] += self.P[rate, 1:] / inu[None, :]
        # the omega-sensitivity's particular solution: the forcing beta e^{i k omega t} differentiated in
        # omega is beta (i k t) e^{i k omega t}, whose particular solution is P (i k) (t - 1/(i nu - lam))
        ik = 1j * np.array(ks, dtype=float)
        denom = 1j * self.nu[None, :] - lam[:, None]
        denom = np.where(ik[None, :] == 0, 1.0, denom)
        self._Sik = self.P * ik[None, :]
        self._Sik_d = self._Sik / denom
        # (a rigid position: the integral of its rate's, P_a (i k) (t - d) - P_adot (i k) d^2, d = 1/(i nu))
        self._Sik_d[pos, 1:] += self._Sik[rate, 1:] / inu[None, :] ** 2
        self.secular = np.where(self.zero, self.beta0, 0.0)
        self._omega = omega

    def start(self, t0: float, y0: NDArray) -> NDArray:
        """The homogeneous coefficients c of a segment starting at (t0, y0)."""
        return self.Vinv @ y0 - self.P @ np.exp(1j * self.nu * t0)

    def modal(self, c: NDArray, t0: float, tau: NDArray) -> tuple[NDArray, NDArray]:
        """Modal coordinates and their rates at t0 + tau (shapes (2n, m))."""
        tau = np.atleast_1d(tau)
        # (the outer products by broadcasting: np.outer's own arithmetic, without its dispatch)
        el = np.exp(self.lam[:, None] * tau[None, :])
        en = np.exp(1j * (self.nu[:, None] * (t0 + tau)[None, :]))
        q = c[:, None] * el + self.P @ en + self.secular[:, None] * tau[None, :]
        qd = (self.lam * c)[:, None] * el + (self.P * (1j * self.nu)) @ en + self.secular[:, None]
        pos = np.flatnonzero(self.jp >= 0)
        if pos.size:                                  # the rigid motions' c_adot tau + beta_adot tau^2 / 2
            rate = self.jp[pos]
            q[pos] += c[rate, None] * tau[None, :] + 0.5 * self.secular[rate, None] * tau[None, :] ** 2
            qd[pos] += c[rate, None] + self.secular[rate, None] * tau[None, :]
        return q, qd

    def state(self, c: NDArray, t0: float, tau: NDArray) -> tuple[NDArray, NDArray]:
        """The state y (2n, m) and its rate at t0 + tau."""
        q, qd = self.modal(c, t0, tau)
        return (self.V @ q).real, (self.V @ qd).real

    def deflection(self, c: NDArray, t0: float, tau: NDArray, e: int) -> tuple[NDArray, NDArray]:
        """Deflection w_e and its rate at t0 + tau."""
        q, qd = self.modal(c, t0, tau)
        return (self.ax[e] @ q).real, (self.ax[e] @ qd).real

    def transition(self, tau: float) -> NDArray:
        """The segment's transition matrix exp(A tau)."""
        pos = np.flatnonzero(self.jp >= 0)
        if not pos.size:
            return (self.V @ (np.exp(self.lam * tau)[:, None] * self.Vinv)).real
        E = np.diag(np.exp(self.lam * tau))
        E[pos, self.jp[pos]] = tau                    # a rigid motion's position gains its rate times tau
        return (self.V @ (E @ self.Vinv)).real


class _Exact:
    """A system prepared for the event-driven solution."""

    def __init__(self, system: MechanicalSystem) -> None:
        if not isinstance(system, MechanicalSystem):
            _v.fail("system", "a system of the protocol (M, C, K, excitation, omega_ref, elements, "
                    "outputs, ...)", type(system).__name__, "e.g. dl.Driveline(p, dl.ExactBacklash)")
        if not system.elements:
            _v.fail("system.elements", "at least one piecewise-linear element", "none",
                    "a linear system needs no event-driven solver")
        self.system = system
        self.n = system.ndof
        self.M, self.C, self.K = (np.asarray(a, dtype=float) for a in (system.M, system.C, system.K))
        self.Minv = np.linalg.inv(self.M)
        self.D = np.asarray(system.element_directions, dtype=float)
        self.k = np.asarray(system.element_stiffness, dtype=float)
        self.breaks, self.slopes, self.offsets = [], [], []
        for e in system.elements:
            b, s, o = e.law.pieces()
            self.breaks.append(np.asarray(b, dtype=float))
            self.slopes.append(np.asarray(s, dtype=float))
            self.offsets.append(np.asarray(o, dtype=float))
        ex = system.excitation
        self.f0 = np.asarray(ex.mean, dtype=float)
        self.harmonics = sorted((int(k), np.asarray(F, dtype=complex)) for k, F in ex.harmonics.items())
        self.x_scale = np.asarray(system.x_scale, dtype=float)
        self.v_ref = np.array([float(np.max(np.abs(b))) if b.size else 1.0 for b in self.breaks])
        self._modes: dict[tuple[int, ...], _Mode] = {}
        self._ids: dict[tuple[int, ...], int] = {}
        self.pieces_by_id: list[tuple[int, ...]] = []
        self._tables: tuple[NDArray, NDArray] | None = None
        self._stack: tuple[float, tuple] | None = None
        # the breakpoints padded into one array, for the compiled event search
        self._nbreaks = np.array([b.size for b in self.breaks], dtype=np.int64)
        self._breaks_pad = np.zeros((len(self.breaks), max(1, int(self._nbreaks.max(initial=0)))))
        for e, b in enumerate(self.breaks):
            self._breaks_pad[e, :b.size] = b

    def mode(self, pieces: tuple[int, ...]) -> _Mode:
        if pieces not in self._modes:
            self._modes[pieces] = _Mode(self, pieces)
            self._ids[pieces] = len(self.pieces_by_id)
            self.pieces_by_id.append(pieces)
            self._tables = self._stack = None
        return self._modes[pieces]

    def mode_id(self, pieces: tuple[int, ...]) -> int:
        """The index of a mode among those prepared (preparing it)."""
        self.mode(pieces)
        return self._ids[pieces]

    def tables(self) -> tuple[NDArray, NDArray]:
        """The prepared modes' pieces (modes x elements) and their neighbours across each boundary
        (modes x elements x (lower, upper): the index of the mode an event enters, -1 when it is not
        prepared yet), for the compiled march."""
        if self._tables is None:
            ne = len(self.breaks)
            pieces = np.array(self.pieces_by_id, dtype=np.int64).reshape(len(self.pieces_by_id), ne)
            nxt = np.full((len(self.pieces_by_id), ne, 2), -1, dtype=np.int64)
            for m, pc in enumerate(self.pieces_by_id):
                for e in range(ne):
                    for s_, d in enumerate((-1, 1)):
                        to = pc[:e] + (pc[e] + d,) + pc[e + 1:]
                        nxt[m, e, s_] = self._ids.get(to, -1)
            self._tables = (pieces, nxt)
        return self._tables

    def stacked(self, omega: float) -> tuple[NDArray, ...]:
        """Every prepared mode's closed form at this frequency [rad/s], stacked along a first axis in
        the order of :meth:`tables` (the arguments of the compiled march)."""
        if self._stack is None or self._stack[0] != omega:
            ms = [self._modes[pc] for pc in self.pieces_by_id]
            for m in ms:
                m.at_frequency(omega)

            # the samples of a segment follow its fastest eigenvalue or the highest forcing frequency
            nu_max = float(np.max(np.abs(ms[0].nu)))

            def cx(f):
                return np.ascontiguousarray(np.array([f(m) for m in ms], dtype=np.complex128))

            arrays = (cx(lambda m: m.lam), cx(lambda m: m.V), cx(lambda m: m.Vinv), cx(lambda m: m.P),
                      np.ascontiguousarray(ms[0].nu, dtype=float), cx(lambda m: m.secular),
                      cx(lambda m: m._Sik), cx(lambda m: m._Sik_d), cx(lambda m: m.ax),
                      np.array([max(m.fastest, nu_max) for m in ms]), np.array([m.K for m in ms]),
                      np.array([m.offset for m in ms]), np.array([m.jp for m in ms], dtype=np.int64))
            self._stack = (omega, arrays)
        return self._stack[1]

    def pieces_of(self, y: NDArray) -> tuple[int, ...]:
        """The piece of each element at state y (on a breakpoint: the side the velocity goes to)."""
        x, v = y[:self.n], y[self.n:]
        out = []
        for e in range(len(self.breaks)):
            w, wd = self.D[e] @ x, self.D[e] @ v
            b = self.breaks[e]
            i = int(np.searchsorted(b, w, side="right"))
            for j, bj in enumerate(b):
                if w == bj:
                    i = j + 1 if wd > 0 else j
            out.append(i)
        return tuple(out)


@dataclass
class _Event:
    t: float
    element: int
    boundary: float
    direction: int
    velocity: float


_EPS = 4 * np.finfo(float).eps

#: the screen of :func:`_rate_zeros` for two zeros of the rate between two samples: the smaller rate at
#: the samples below this many times the sample spacing times the larger second derivative (the rate
#: can change by about one such product over a sample; twice it, for the curvature of the second
#: derivative between samples)
PAIR_SCREEN = 2.0


@njit(cache=True)
def _deflection_at(tau, t0, lam, c, P, nu, sec, a, jp):
    """w, dw/dt, d2w/dt2 of one element at t0 + tau from the modal closed form (``jp``: the rigid
    motions' rate rows, :class:`_Mode`)."""
    m = lam.size
    nn = nu.size
    en = np.empty(nn, dtype=np.complex128)
    for v in range(nn):
        en[v] = cmath.exp(1j * nu[v] * (t0 + tau))
    w = 0.0
    wd = 0.0
    wdd = 0.0
    for j in range(m):
        el = cmath.exp(lam[j] * tau)
        q = c[j] * el + sec[j] * tau
        qd = lam[j] * c[j] * el + sec[j]
        qdd = lam[j] * lam[j] * c[j] * el
        p = jp[j]
        if p >= 0:
            q += c[p] * tau + 0.5 * sec[p] * tau * tau
            qd += c[p] + sec[p] * tau
            qdd += sec[p]
        for v in range(nn):
            iv = 1j * nu[v]
            q += P[j, v] * en[v]
            qd += P[j, v] * iv * en[v]
            qdd += P[j, v] * iv * iv * en[v]
        w += (a[j] * q).real
        wd += (a[j] * qd).real
        wdd += (a[j] * qdd).real
    return w, wd, wdd


@njit(cache=True)
def _deflection_grid(tau_max, m, t0, lam, c, P, nu, sec, a, jp):
    """w and dw/dt of one element at t0 + tau on the grid tau = linspace(0, tau_max, m)
    (:func:`_deflection_grid2` with the second derivative too)."""
    w, wd, _ = _deflection_grid2(tau_max, m, t0, lam, c, P, nu, sec, a, jp, False)
    return w, wd


@njit(cache=True)
def _deflection_grid2(tau_max, m, t0, lam, c, P, nu, sec, a, jp, second):
    """w, dw/dt and (with ``second``, else an empty array) d2w/dt2 of one element at t0 + tau on the
    grid tau = linspace(0, tau_max, m).

    The exponentials advance by one multiplication per sample (the grid is
    uniform); the drift of that recurrence, a few ulps per thousand samples,
    is far below what locating an event needs, and each event found is then
    refined by direct evaluation.
    """
    h = tau_max / (m - 1)
    nl, nn = lam.size, nu.size
    el = np.empty(nl, dtype=np.complex128)
    rl = np.empty(nl, dtype=np.complex128)
    cq = np.empty(nl, dtype=np.complex128)
    cqd = np.empty(nl, dtype=np.complex128)
    cqdd = np.empty(nl, dtype=np.complex128)
    for j in range(nl):
        el[j] = 1.0
        rl[j] = cmath.exp(lam[j] * h)
        cq[j] = a[j] * c[j]
        cqd[j] = a[j] * lam[j] * c[j]
        cqdd[j] = cqd[j] * lam[j]
    en = np.empty(nn, dtype=np.complex128)
    rn = np.empty(nn, dtype=np.complex128)
    pq = np.zeros(nn, dtype=np.complex128)
    pqd = np.zeros(nn, dtype=np.complex128)
    pqdd = np.zeros(nn, dtype=np.complex128)
    for v in range(nn):
        en[v] = cmath.exp(1j * nu[v] * t0)
        rn[v] = cmath.exp(1j * nu[v] * h)
        for j in range(nl):
            pq[v] += a[j] * P[j, v]
        pqd[v] = pq[v] * 1j * nu[v]
        pqdd[v] = pqd[v] * 1j * nu[v]
    s0 = 0.0
    for j in range(nl):
        s0 += (a[j] * sec[j]).real
    # the rigid motions' terms, s1 tau + s2 tau^2 (:class:`_Mode`)
    s1 = 0.0
    s2 = 0.0
    rigid = False
    for j in range(nl):
        p = jp[j]
        if p >= 0:
            rigid = True
            s1 += (a[j] * c[p]).real
            s2 += 0.5 * (a[j] * sec[p]).real
    w = np.empty(m)
    wd = np.empty(m)
    wdd = np.empty(m if second else 0)
    for i in range(m):
        q = 0.0
        qd = s0
        qdd = 2.0 * s2
        for j in range(nl):
            q += (cq[j] * el[j]).real
            qd += (cqd[j] * el[j]).real
            if second:
                qdd += (cqdd[j] * el[j]).real
            el[j] *= rl[j]
        for v in range(nn):
            q += (pq[v] * en[v]).real
            qd += (pqd[v] * en[v]).real
            if second:
                qdd += (pqdd[v] * en[v]).real
            en[v] *= rn[v]
        w[i] = q + s0 * (i * h)
        wd[i] = qd
        if second:
            wdd[i] = qdd
        if rigid:
            tau = i * h
            w[i] += s1 * tau + s2 * tau * tau
            wd[i] += s1 + 2.0 * s2 * tau
    return w, wd, wdd


@njit(cache=True)
def _g_at(tau, t0, lam, c, P, nu, sec, a, jp, level, side, rate):
    """g = side (level - w) and its derivative (rate = False), or g' and g'' (rate = True)."""
    w, wd, wdd = _deflection_at(tau, t0, lam, c, P, nu, sec, a, jp)
    if rate:
        return -side * wd, -side * wdd
    return side * (level - w), -side * wd


@njit(cache=True)
def _bracketed_root(lo, hi, t0, lam, c, P, nu, sec, a, jp, level, side, rate):
    """The root of g (or of g', with rate) in [lo, hi], where it changes sign: Newton's method
    safeguarded by bisection, to the resolution of double precision in tau."""
    flo, _ = _g_at(lo, t0, lam, c, P, nu, sec, a, jp, level, side, rate)
    fhi, _ = _g_at(hi, t0, lam, c, P, nu, sec, a, jp, level, side, rate)
    if flo == 0.0:
        return lo
    if fhi == 0.0:
        return hi
    x = 0.5 * (lo + hi)
    for _ in range(200):
        f, df = _g_at(x, t0, lam, c, P, nu, sec, a, jp, level, side, rate)
        if f == 0.0:
            return x
        if (f > 0.0) == (flo > 0.0):
            lo, flo = x, f
        else:
            hi = x
        step = -f / df if df != 0.0 else 0.0
        xn = x + step
        if not (lo < xn < hi) or df == 0.0:
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= 4e-16 * max(abs(x), 1e-300) or hi - lo <= 4e-16 * max(abs(hi), 1e-300):
            return xn
        x = xn
    return x


@njit(cache=True)
def _grid_point(k, m, tau_max):
    """``np.linspace(0.0, tau_max, m)[k]`` without the array: the same arithmetic (k times the step
    ``tau_max / (m - 1)``, the last point ``tau_max`` itself)."""
    if k >= m - 1:
        return tau_max
    h = tau_max / (m - 1)
    if h == 0.0:
        return (k / (m - 1)) * tau_max
    return k * h


@njit(cache=True)
def _sign(x):
    """``np.sign`` of a float (NaN for NaN, so that it differs from every sign, as ``np.sign`` does)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    if x == 0.0:
        return 0.0
    return math.nan


@njit(cache=True)
def _rate_extremum(lo, hi, t0, lam, c, P, nu, sec, a, jp):
    """The zero of the second derivative of ``w = a . q`` in [lo, hi], where it changes sign (the rate's
    extremum there), by bisection to the resolution of double precision."""
    flo = _deflection_at(lo, t0, lam, c, P, nu, sec, a, jp)[2]
    for _ in range(200):
        x = 0.5 * (lo + hi)
        if not lo < x < hi:
            break
        f = _deflection_at(x, t0, lam, c, P, nu, sec, a, jp)[2]
        if f == 0.0:
            return x
        if (f > 0.0) == (flo > 0.0):
            lo, flo = x, f
        else:
            hi = x
    return 0.5 * (lo + hi)


@njit(cache=True)
def _rate_zeros(tau_max, m, t0, lam, c, P, nu, sec, a, jp):
    """The values of ``w = a . q`` at both ends of a segment and at every zero of its rate inside it (the
    candidates for its extremes; :func:`_extreme_candidates` without the near-cusps)."""
    return _extreme_candidates(tau_max, m, t0, lam, c, P, nu, sec, a, jp, 0.0)[0]


@njit(cache=True)
def _extreme_candidates(tau_max, m, t0, lam, c, P, nu, sec, a, jp, reach_scale):
    """The values of ``w = a . q`` at both ends of a segment and at every zero of its rate inside it (the
    candidates for its extremes), and with ``reach_scale > 0`` the near-cusps, each with its reach.

    The grid of ``m`` samples: a sign change of the rate between two samples is refined to the
    resolution of double precision. Two zeros of the rate between the same two samples (a maximum and
    a minimum closer than a sample, as after a crossing left at a rate near zero,
    :data:`FRESH_SUBSAMPLES`) leave the rate's sign the same at both: they are found where the second
    derivative changes sign between the samples and the rate is small against what it can change over
    one (below :data:`PAIR_SCREEN` times the sample spacing times the larger second derivative), from
    the rate at its extremum there. Where that rate has not changed sign, the extremum of the rate is a
    near-cusp: the point where such a pair is about to be born. Its value is a candidate with a reach
    of ``|rate| reach_scale`` (0 for the ends and the zeros), so that ``distance + reach`` falls
    continuously to the distance of the pair born there.

    Returns
    -------
    values, reach : ndarray
    """
    x, xd, xdd = _deflection_grid2(tau_max, m, t0, lam, c, P, nu, sec, a, jp, True)
    out = np.empty(m + 1)
    reach = np.zeros(m + 1)
    out[0] = x[0]
    out[1] = x[m - 1]
    k = 2
    h = tau_max / (m - 1)
    for j in range(m - 1):
        lo, hi = _grid_point(j, m, tau_max), _grid_point(j + 1, m, tau_max)
        if k + 2 > out.size:
            grown, grown_r = np.empty(2 * out.size + 2), np.zeros(2 * out.size + 2)
            grown[:k], grown_r[:k] = out[:k], reach[:k]
            out, reach = grown, grown_r
        if _sign(xd[j]) != _sign(xd[j + 1]):
            s_ = _bracketed_root(lo, hi, t0, lam, c, P, nu, sec, a, jp, 0.0, -1.0, True)
            out[k] = _deflection_at(s_, t0, lam, c, P, nu, sec, a, jp)[0]
            k += 1
        elif (_sign(xdd[j]) != _sign(xdd[j + 1]) and xd[j] != 0.0
              and min(abs(xd[j]), abs(xd[j + 1])) < PAIR_SCREEN * h * max(abs(xdd[j]), abs(xdd[j + 1]))):
            sx = _rate_extremum(lo, hi, t0, lam, c, P, nu, sec, a, jp)
            wx, rx, _ = _deflection_at(sx, t0, lam, c, P, nu, sec, a, jp)
            if _sign(rx) != _sign(xd[j]):
                for b0, b1 in ((lo, sx), (sx, hi)):
                    s_ = _bracketed_root(b0, b1, t0, lam, c, P, nu, sec, a, jp, 0.0, -1.0, True)
                    out[k] = _deflection_at(s_, t0, lam, c, P, nu, sec, a, jp)[0]
                    k += 1
            elif reach_scale > 0.0:
                out[k] = wx
                reach[k] = abs(rx) * reach_scale
                k += 1
    return out[:k], reach[:k]


@njit(cache=True)
def _samples(tau, fastest):
    """Samples of a segment of length ``tau`` in a mode whose fastest eigenvalue is ``fastest``: one
    per 0.4 / |fastest|, at least 8."""
    return max(8, int(math.ceil(tau * fastest / 0.4)) + 1)


def _grid_size(mode: _Mode, tau: float) -> int:
    """:func:`_samples` of a segment of length ``tau`` in a mode (at its last frequency)."""
    return int(_samples(tau, max(mode.fastest, float(np.max(np.abs(mode.nu))))))


def _first_event(ex: _Exact, mode: _Mode, c: NDArray, t0: float, tau_max: float,
                 fresh: tuple[int, float] | None, touches: list) -> tuple[float, int, int] | None:
    """The first time tau in (0, tau_max] at which an element leaves its piece: (tau, element, side).

    The distance to each boundary of the piece, ``g = side (level - w)`` (> 0
    inside), is sampled on a grid of 0.4 / |fastest eigenvalue|; an event is a
    sample with g <= 0 (bracketed with the sample before it, or, on the
    boundary just crossed, ``fresh``, with the maximum of g after it) or a
    minimum of g between samples that reaches 0 (the minimum located first);
    every root is refined to the resolution of double precision. A minimum
    that stays within 1e-9 of the boundary's size without crossing is a
    grazing touch, recorded in ``touches``. The search is one compiled call
    (:func:`_event_search`).
    """
    fresh_e, fresh_level = (-1, 0.0) if fresh is None else (int(fresh[0]), float(fresh[1]))
    found, hit, e, side, tt = _event_search(
        tau_max, _grid_size(mode, tau_max), t0, mode.lam, c, mode.P, mode.nu, mode.secular, mode.jp,
        np.ascontiguousarray(mode.ax), ex._breaks_pad, ex._nbreaks, np.asarray(mode.pieces, dtype=np.int64),
        fresh_e, fresh_level)
    for row in tt:
        touches.append((float(row[0]), int(row[1]), float(row[2]), float(row[3])))
    return (float(hit), int(e), int(side)) if found else None


#: the finer grid of the first sample interval after a crossing, where :func:`_negative_rate` looks for a
#: point at which the deflection turns back towards the boundary it left
FRESH_SUBSAMPLES = 64


@njit(cache=True)
def _taylor_turn(h1, t0, lam, c, P, nu, sec, a, jp, level, side):
    """Where ``g``'s rate turns negative in (0, h1) by its Taylor estimate at 0 (``-g'(0) / g''(0)``,
    doubled until the rate there is negative), or 0.0 when the estimate gives none."""
    d1, d2 = _g_at(0.0, t0, lam, c, P, nu, sec, a, jp, level, side, True)
    if d2 < 0.0 and d1 > 0.0:
        ta = -d1 / d2
        while ta < h1:
            if _g_at(ta, t0, lam, c, P, nu, sec, a, jp, level, side, True)[0] < 0.0:
                return ta
            ta *= 2.0
    return 0.0


@njit(cache=True)
def _negative_rate(h1, t0, lam, c, P, nu, sec, a, jp, level, side):
    """A time in (0, h1) at which ``g``'s rate is negative, or 0.0 when none is found: first where the
    rate's Taylor estimate at 0 says it turns (``-g'(0) / g''(0)``, doubled until the rate is negative),
    then on :data:`FRESH_SUBSAMPLES` points of the interval."""
    ta = _taylor_turn(h1, t0, lam, c, P, nu, sec, a, jp, level, side)
    if ta > 0.0:
        return ta
    for j in range(1, FRESH_SUBSAMPLES):
        tj = h1 * j / FRESH_SUBSAMPLES
        if _g_at(tj, t0, lam, c, P, nu, sec, a, jp, level, side, True)[0] < 0.0:
            return tj
    return 0.0


@njit(cache=True)
def _event_search(tau_max, n_grid, t0, lam, c, P, nu, sec, jp, ax, breaks, nbreaks, pieces, fresh_e, fresh_level):
    """:func:`_first_event` compiled: (found, tau, element, side, touches (rows t, element, level, g)).

    The same steps in the same order as the search written with NumPy arrays (each sample's
    ``g = side (level - w)`` and rate, the first sample outside, the minima before it), so
    every event and touch is the same to the bit."""
    ne = nbreaks.size
    touch = np.empty((2 * ne * n_grid, 4))
    nt = 0
    found = False
    best, best_e, best_side = 0.0, -1, 0
    g = np.empty(n_grid)
    gd = np.empty(n_grid)
    for e in range(ne):
        i = pieces[e]
        a = ax[e]
        w_all, wd_all = _deflection_grid(tau_max, n_grid, t0, lam, c, P, nu, sec, a, jp)
        for s_ in range(2):
            side = -1 if s_ == 0 else 1
            idx = i - 1 if s_ == 0 else i
            if idx < 0 or idx >= nbreaks[e]:
                continue
            level = breaks[e, idx]
            for k in range(n_grid):
                g[k] = side * (level - w_all[k])
                gd[k] = -side * wd_all[k]
            is_fresh = fresh_e == e and fresh_level == level
            if is_fresh:
                g[0] = 0.0
            k_out = n_grid
            for k in range(n_grid - 1):
                if g[k + 1] <= 0.0:
                    k_out = k
                    break
            hit = 0.0
            have = False
            if is_fresh and k_out > 0 and gd[0] > 0 and gd[1] > 0:
                # a crossing left at a rate near zero (next to a grazing) can come back and leave again
                # within the first sample interval, as a parabola g'(0) tau + g''(0) tau^2 / 2 does: the
                # rate's two sign changes there are found from its Taylor estimate, and a minimum of g
                # that reaches the boundary is an event
                h1 = _grid_point(1, n_grid, tau_max)
                ta = _taylor_turn(h1, t0, lam, c, P, nu, sec, a, jp, level, side)
                if ta > 0.0:
                    smax = _bracketed_root(0.0, ta, t0, lam, c, P, nu, sec, a, jp, level, side, True)
                    smin = _bracketed_root(ta, h1, t0, lam, c, P, nu, sec, a, jp, level, side, True)
                    if _g_at(smin, t0, lam, c, P, nu, sec, a, jp, level, side, False)[0] <= 0.0:
                        hit = _bracketed_root(smax, smin, t0, lam, c, P, nu, sec, a, jp, level, side, False)
                        have = True
            # minima of g between samples, before the first sample outside
            for k in range(n_grid - 1):
                if have:
                    break
                if not (gd[k] < 0 and gd[k + 1] > 0):
                    continue
                if k >= k_out:
                    break
                sm = _bracketed_root(_grid_point(k, n_grid, tau_max), _grid_point(k + 1, n_grid, tau_max),
                                     t0, lam, c, P, nu, sec, a, jp, level, side, True)
                gm = _g_at(sm, t0, lam, c, P, nu, sec, a, jp, level, side, False)[0]
                if gm <= 0.0:
                    hit = _bracketed_root(_grid_point(k, n_grid, tau_max), sm, t0, lam, c, P, nu, sec, a, jp,
                                          level, side, False) if g[k] > 0 else sm
                    have = True
                    break
                if gm < 1e-9 * max(abs(level), 1e-300):
                    touch[nt, 0] = t0 + sm
                    touch[nt, 1] = e
                    touch[nt, 2] = level
                    touch[nt, 3] = gm
                    nt += 1
            if not have and k_out < n_grid:
                k = k_out
                lo = _grid_point(k, n_grid, tau_max)
                if is_fresh and k == 0:
                    # leaving the boundary just crossed and coming back within one sample:
                    # bracket from the maximum of g in between
                    h1 = _grid_point(1, n_grid, tau_max)
                    if gd[0] > 0 and gd[1] < 0:
                        lo = _bracketed_root(0.0, h1, t0, lam, c, P, nu, sec, a, jp, level, side, True)
                    elif gd[0] > 0:
                        # the rate positive at both samples and g below the boundary at the second: the
                        # rate fell below zero and rose again in between (a maximum, then a minimum past
                        # the boundary); a point of negative rate, from the rate's Taylor estimate or a
                        # finer grid, brackets the maximum
                        neg = _negative_rate(h1, t0, lam, c, P, nu, sec, a, jp, level, side)
                        if neg > 0.0:
                            lo = _bracketed_root(0.0, neg, t0, lam, c, P, nu, sec, a, jp, level, side, True)
                    if _g_at(lo, t0, lam, c, P, nu, sec, a, jp, level, side, False)[0] <= 0.0:
                        continue                             # never left: a grazing start
                glo = _g_at(lo, t0, lam, c, P, nu, sec, a, jp, level, side, False)[0]
                hit = _bracketed_root(lo, _grid_point(k + 1, n_grid, tau_max), t0, lam, c, P, nu, sec, a, jp,
                                      level, side, False) if glo > 0 else lo
                have = True
            if have and (not found or hit < best):
                found, best, best_e, best_side = True, hit, e, side
    return found, best, best_e, best_side, touch[:nt]


@njit(cache=True)
def _segment_end(lam, V, Vinv, P, nu, sec, Sik, Sikd, jp, c, e0, t, tau, monodromy, Phi, S):
    """The end of one segment of :func:`_march`: the state and its rate at t + tau, the monodromy and the
    omega-sensitivity carried through it, and whether the state is finite (``jp``: the rigid motions'
    rate rows, :class:`_Mode`)."""
    n2 = lam.size
    nn = nu.size
    el = np.empty(n2, dtype=np.complex128)
    for j in range(n2):
        el[j] = cmath.exp(lam[j] * tau)
    en = np.empty(nn, dtype=np.complex128)
    ien = np.empty(nn, dtype=np.complex128)
    for v in range(nn):
        en[v] = cmath.exp(1j * (nu[v] * (t + tau)))
        ien[v] = (1j * nu[v]) * en[v]
    q = np.empty(n2, dtype=np.complex128)
    qd = np.empty(n2, dtype=np.complex128)
    for j in range(n2):
        a1 = 0j
        a2 = 0j
        for v in range(nn):
            a1 += P[j, v] * en[v]
            a2 += P[j, v] * ien[v]
        q[j] = c[j] * el[j] + a1 + sec[j] * tau
        qd[j] = (lam[j] * c[j]) * el[j] + a2 + sec[j]
        p = jp[j]
        if p >= 0:
            q[j] += c[p] * tau + 0.5 * sec[p] * tau * tau
            qd[j] += c[p] + sec[p] * tau
    y_new = np.empty(n2)
    yd_last = np.empty(n2)
    finite = True
    for r in range(n2):
        a1 = 0j
        a2 = 0j
        for j in range(n2):
            a1 += V[r, j] * q[j]
            a2 += V[r, j] * qd[j]
        y_new[r] = a1.real
        yd_last[r] = a2.real
        if not math.isfinite(a1.real):
            finite = False
    if monodromy:
        # the transition matrix V e^{lam tau} V^-1, then its product with Phi (sums in index order)
        Tr = np.empty((n2, n2))
        for r in range(n2):
            for k in range(n2):
                acc = 0j
                for j in range(n2):
                    acc += V[r, j] * (el[j] * Vinv[j, k])
                    if jp[j] >= 0:
                        acc += V[r, j] * (tau * Vinv[jp[j], k])
                Tr[r, k] = acc.real
        Phi_new = np.zeros((n2, n2))
        for r in range(n2):
            for j in range(n2):
                f = Tr[r, j]
                for k in range(n2):
                    Phi_new[r, k] += f * Phi[j, k]
        Phi = Phi_new
        # the omega-sensitivity, carried through the segment in closed form
        ea = np.empty(nn, dtype=np.complex128)
        for v in range(nn):
            ea[v] = cmath.exp(1j * nu[v] * (t + tau))
        w_ = np.empty(n2, dtype=np.complex128)
        u_ = np.empty(n2, dtype=np.complex128)
        for j in range(n2):
            s0 = 0j
            for k in range(n2):
                s0 += Vinv[j, k] * S[k]
            a1, a2, b1, b2 = 0j, 0j, 0j, 0j
            for v in range(nn):
                a1 += Sik[j, v] * (t * e0[v])
                a2 += Sikd[j, v] * e0[v]
                b1 += Sik[j, v] * ((t + tau) * ea[v])
                b2 += Sikd[j, v] * ea[v]
            u_[j] = s0 - (a1 - a2)
            w_[j] = el[j] * u_[j] + (b1 - b2)
        for j in range(n2):                  # a rigid motion's position gains its rate's part times tau
            if jp[j] >= 0:
                w_[j] += tau * u_[jp[j]]
        S = np.empty(n2)
        for r in range(n2):
            acc = 0j
            for j in range(n2):
                acc += V[r, j] * w_[j]
            S[r] = acc.real
    return y_new, yd_last, Phi, S, finite


@njit(cache=True)
def _march(t, y, t_end, mid, lam_s, V_s, Vinv_s, P_s, nu, sec_s, Sik_s, Sikd_s, ax_s, fastest_s, K_s, off_s,
           jp_s, Minv, D, breaks, nbreaks, pieces_s, nxt, monodromy, Phi, S, fresh_e, fresh_level,
           pend_e, pend_side, pend_wd, n_events, ev_limit):
    """The event-driven march of :func:`_period_map`, compiled: from (t, y) in mode ``mid`` until
    ``t_end``, a non-finite state, more than ``ev_limit`` events, or an event into a mode not yet
    prepared (``nxt`` -1: the caller prepares it and calls again with the event pending).

    Returns (status, t, y, mid, Phi, S, fresh_e, fresh_level, pend_e, pend_side, pend_wd, n_events,
    segments (t0, t1, mode), their coefficients, events (t, element, level, side, velocity),
    touches (t, element, level, g), the rate at the last segment's end); status 0 done, 1 a mode
    to prepare, 2 not finite, 3 chattering."""
    n2 = y.size
    n = n2 // 2
    nn = nu.size
    cap = 16
    seg = np.empty((cap, 3))
    segc = np.empty((cap, n2), dtype=np.complex128)
    ev = np.empty((cap, 5))
    tcap = 16
    tch = np.empty((tcap, 4))
    ns = 0
    ne_ = 0
    nt = 0
    yd_last = np.zeros(n2)
    status = 0
    while True:
        if pend_e >= 0:
            sidx = 0 if pend_side < 0 else 1
            new = nxt[mid, pend_e, sidx]
            if new < 0:
                status = 1
                break
            i = pieces_s[mid, pend_e]
            level = breaks[pend_e, i - 1 if pend_side < 0 else i]
            if monodromy:
                # saltation: the jump of the vector field across the boundary (0 for continuous laws)
                g = np.empty(n)
                for r in range(n):
                    acc = 0.0
                    for k in range(n):
                        acc += (K_s[new, r, k] - K_s[mid, r, k]) * y[k]
                    g[r] = acc - (off_s[new, r] - off_s[mid, r])
                jump = np.zeros(n2)
                for r in range(n):
                    acc = 0.0
                    for k in range(n):
                        acc += Minv[r, k] * g[k]
                    jump[n + r] = -acc
                nonzero = False
                for r in range(n2):
                    if jump[r] != 0.0:
                        nonzero = True
                if pend_wd != 0.0 and nonzero:
                    # (I + jump n^T / wd) Phi, n the element's direction on the positions
                    nPhi = np.zeros(n2)
                    for k in range(n2):
                        for j in range(n):
                            nPhi[k] += D[pend_e, j] * Phi[j, k]
                    Phi = Phi.copy()
                    for r in range(n2):
                        f = jump[r] / pend_wd
                        for k in range(n2):
                            Phi[r, k] += f * nPhi[k]
            mid = new
            fresh_e, fresh_level = pend_e, level
            pend_e = -1
            if n_events > ev_limit:
                status = 3
                break
        if not t < t_end:
            break
        lam, V, Vinv, P, sec = lam_s[mid], V_s[mid], Vinv_s[mid], P_s[mid], sec_s[mid]
        e0 = np.empty(nn, dtype=np.complex128)
        for v in range(nn):
            e0[v] = cmath.exp(1j * nu[v] * t)
        c = np.empty(n2, dtype=np.complex128)
        for j in range(n2):
            a1 = 0j
            for k in range(n2):
                a1 += Vinv[j, k] * y[k]
            a2 = 0j
            for v in range(nn):
                a2 += P[j, v] * e0[v]
            c[j] = a1 - a2
        tau_max = t_end - t
        n_grid = _samples(tau_max, fastest_s[mid])
        found, hit, e, side, tt = _event_search(tau_max, n_grid, t, lam, c, P, nu, sec, jp_s[mid], ax_s[mid], breaks,
                                                nbreaks, pieces_s[mid], fresh_e, fresh_level)
        for r in range(tt.shape[0]):
            if nt == tcap:
                tcap *= 2
                grown = np.empty((tcap, 4))
                grown[:nt] = tch[:nt]
                tch = grown
            tch[nt] = tt[r]
            nt += 1
        tau = hit if found else tau_max
        if ns == cap:
            cap *= 2
            g1 = np.empty((cap, 3))
            g1[:ns] = seg[:ns]
            seg = g1
            g2 = np.empty((cap, n2), dtype=np.complex128)
            g2[:ns] = segc[:ns]
            segc = g2
            g3 = np.empty((cap, 5))
            g3[:ne_] = ev[:ne_]
            ev = g3
        seg[ns, 0], seg[ns, 1], seg[ns, 2] = t, t + tau, mid
        segc[ns] = c
        ns += 1
        y_new, yd_last, Phi, S, finite = _segment_end(lam, V, Vinv, P, nu, sec, Sik_s[mid], Sikd_s[mid], jp_s[mid],
                                                      c, e0, t,
                                                      tau, monodromy, Phi, S)
        if not finite:
            y = y_new
            status = 2
            break
        t, y = t + tau, y_new
        if not found:
            break
        i = pieces_s[mid, e]
        level = breaks[e, i - 1 if side < 0 else i]
        wd = 0.0
        for k in range(n):
            wd += D[e, k] * y[n + k]
        ev[ne_, 0], ev[ne_, 1], ev[ne_, 2], ev[ne_, 3], ev[ne_, 4] = t, e, level, side, wd
        ne_ += 1
        n_events += 1
        pend_e, pend_side, pend_wd = e, side, wd
    return (status, t, y, mid, Phi, S, fresh_e, fresh_level, pend_e, pend_side, pend_wd, n_events,
            seg[:ns], segc[:ns], ev[:ne_], tch[:nt], yd_last)


def period_map(system: MechanicalSystem, y0: NDArray, omega_bar: float, t0: float = 0.0,
               periods: int = 1, monodromy: bool = True, max_events: int = 2000,
               _ex: _Exact | None = None) -> dict[str, Any]:
    """Integrate the exact system over whole excitation periods from (t0, y0), event by event.

    Parameters
    ----------
    system : MechanicalSystem
        The system (any :class:`~driveline.system.MechanicalSystem`).
    y0 : ndarray
        The state (x, v) at the start.
    omega_bar : float
        The excitation frequency over f_N.
    t0 : float, optional
        The start time [s]; default ``0.0``.
    periods : int, optional
        How many excitation periods; default ``1``.
    monodromy : bool, optional
        Also the monodromy matrix (transition and saltation matrices); default ``True``.
    max_events : int, optional
        The most events per period before it reports chattering; default ``2000``.
    _ex : _Exact or None, optional
        Internal: the prepared regimes of the system (reused across calls).

    Returns
    -------
    dict
        ``y`` (the state after the periods), ``events`` (list of
        (t, element, boundary, direction, velocity)), ``segments`` (list of
        (t_start, t_end, mode pieces, homogeneous coefficients)), ``monodromy``
        (the derivative of the map, if asked), ``domega_bar`` (with the monodromy, over one period from
        t = 0: the derivative of the final state in omega_bar, in closed form), ``chattering`` (bool).
    """
    ex = _ex
    if ex is None:   # a caller's values (the solvers pass their own, checked, with their preparation)
        ex = _Exact(system)
        omega_bar = _v.positive_float("omega_bar", omega_bar)
        t0 = _v.real("t0", t0)
        periods = _v.integer("periods", periods, 1)
        max_events = _v.integer("max_events", max_events, 1)
        y0 = _v.state("y0", y0, ex.n, finite=True)
    with np.errstate(over="ignore", invalid="ignore"):   # an exploding orbit is reported, not warned
        return _period_map(system, y0, omega_bar, t0, periods, monodromy, max_events, ex)


def _period_map(system, y0, omega_bar, t0, periods, monodromy, max_events, ex) -> dict[str, Any]:
    omega = omega_bar * system.omega_ref
    T = 2 * math.pi / omega
    t_end = t0 + periods * T
    y = np.asarray(y0, dtype=float).copy()
    n2 = 2 * ex.n
    mid = ex.mode_id(ex.pieces_of(y))
    Phi = np.eye(n2) if monodromy else np.zeros((n2, n2))
    S = np.zeros(n2)
    t, fresh_e, fresh_level, pend_e, pend_side, pend_wd, n_events = t0, -1, 0.0, -1, 0, 0.0, 0
    parts, yd_last = [], np.zeros(n2)
    while True:
        st = ex.stacked(omega)
        (status, t, y, mid, Phi, S, fresh_e, fresh_level, pend_e, pend_side, pend_wd, n_events,
         seg, segc, ev, tch, yd) = _march(
            t, y, t_end, mid, *st, ex.Minv, ex.D, ex._breaks_pad, ex._nbreaks, *ex.tables(),
            monodromy, Phi, S, fresh_e, fresh_level, pend_e, pend_side, pend_wd, n_events, max_events * periods)
        parts.append((seg, segc, ev, tch))
        if seg.shape[0]:
            yd_last = yd                                  # the rate at the end of the last segment
        if status != 1:
            break
        pieces = list(ex.pieces_by_id[mid])           # an event into a mode not prepared yet
        pieces[pend_e] += pend_side
        ex.mode(tuple(pieces))
    modes = ex.pieces_by_id
    segments = [(float(r[0]), float(r[1]), modes[int(r[2])], c) for seg, segc, _, _ in parts
                for r, c in zip(seg, segc)]
    events = [_Event(float(r[0]), int(r[1]), float(r[2]), int(r[3]), float(r[4])) for _, _, ev, _ in parts
              for r in ev]
    touches = [(float(r[0]), int(r[1]), float(r[2]), float(r[3])) for _, _, _, tch in parts for r in tch]
    out = {"y": y, "events": events, "segments": segments, "monodromy": Phi if monodromy else None,
           "chattering": status == 3, "finite": status != 2, "touches": touches}
    if monodromy and periods == 1 and t0 == 0.0 and segments and status != 2:
        # d y(T) / d omega_bar with T = 2 pi / omega: the sensitivity at fixed t, and the shift of the end
        out["domega_bar"] = (S + yd_last * (-T / omega)) * system.omega_ref
    return out


@njit(cache=True)
def _segment_candidates(seg, segc, lam_s, P_s, nu, sec_s, jp_s, rows, fastest_s, first, cusps):
    """:func:`_extreme_candidates` of each segment (with ``cusps``, the near-cusps too, their reach on
    the time scale 1 / |fastest eigenvalue| of the segment's mode), from its ``first`` value on, in the
    segments' order: values and reach, one array each."""
    out = np.empty(16)
    rch = np.empty(16)
    k = 0
    for s_ in range(seg.shape[0]):
        t0, tau, mid = seg[s_, 0], seg[s_, 1] - seg[s_, 0], int(seg[s_, 2])
        m = _samples(tau, fastest_s[mid])
        scale = 1.0 / fastest_s[mid] if cusps else 0.0
        vals, r = _extreme_candidates(tau, m, t0, lam_s[mid], segc[s_], P_s[mid], nu, sec_s[mid], rows[mid],
                                      jp_s[mid], scale)
        for j in range(first, vals.size):
            if k == out.size:
                grown, grown_r = np.empty(2 * k), np.empty(2 * k)
                grown[:k], grown_r[:k] = out, rch
                out, rch = grown, grown_r
            out[k] = vals[j]
            rch[k] = r[j]
            k += 1
    return out[:k], rch[:k]


def _segment_arrays(ex: _Exact, segments: list) -> tuple[NDArray, NDArray]:
    """A period map's segments as the compiled kernels take them: (t0, t1, mode index) and the coefficients."""
    seg = np.array([(a, b, ex.mode_id(p)) for a, b, p, _ in segments], dtype=float).reshape(len(segments), 3)
    segc = np.array([c for *_, c in segments], dtype=np.complex128).reshape(len(segments), 2 * ex.n)
    return seg, segc


def _candidates(ex: _Exact, segments: list, omega: float, combination: NDArray, first: int,
                cusps: bool = False) -> tuple[NDArray, NDArray]:
    """:func:`_segment_candidates` of ``combination . x`` over a period map's segments at omega [rad/s]:
    the candidates for its extremes (from each segment's ``first`` on: 0, the ends and the rate's zeros;
    2, the zeros only) and, with ``cusps``, the near-cusps; values and reach."""
    seg, segc = _segment_arrays(ex, segments)
    lam_s, V_s, _, P_s, nu, sec_s, _, _, _, fastest_s, _, _, jp_s = ex.stacked(omega)
    rows = np.ascontiguousarray(np.einsum("i,mij->mj", np.asarray(combination, dtype=float), V_s[:, :ex.n]))
    return _segment_candidates(seg, segc, lam_s, P_s, nu, sec_s, jp_s, rows, fastest_s, first, cusps)


def contact_margins(ex: _Exact, segments: list, omega: float) -> NDArray[np.float64]:
    """How far the orbit is from each grazing it could reach: for every extremum of every element's
    deflection (and every near-cusp, where a pair of extrema is about to be born, with its reach), the
    distance to the nearest breakpoint of the element's law plus the reach, relative to the law's
    largest breakpoint. One entry per candidate, elements and segments in order (0 at a grazing: a
    contact born or vanishing inside the period); the step limit of :func:`branch` follows each."""
    parts = []
    for e, b in enumerate(ex.breaks):
        if not b.size:
            continue
        w, reach = _candidates(ex, segments, omega, ex.D[e], 2, cusps=True)
        if w.size:
            parts.append((np.min(np.abs(b[:, None] - w[None, :]), axis=0) + reach) / ex.v_ref[e])
    return np.concatenate(parts) if parts else np.empty(0)


def contact_margin(ex: _Exact, segments: list, omega: float) -> float:
    """How far the orbit is from a grazing: the smallest of :func:`contact_margins` (inf when there is
    none)."""
    m = contact_margins(ex, segments, omega)
    return float(np.min(m)) if m.size else math.inf


@dataclass
class ExactResult(response.PeriodicResult):
    """The exact periodic steady state of a piecewise-linear system (scipy-style result; the
    fields of :class:`driveline.response.PeriodicResult`).

    Attributes
    ----------
    y0 : ndarray, shape (2 ndof,)
        The periodic state at t = 0.
    omega_bar : float
    success : bool
        ``status == 0``.
    status : Status
        0 periodic steady state reached; 1 shooting did not converge within
        max_iter; 7 chattering: more events in one period than max_events; 4
        the state became non-finite; 8 the converged orbit failed its
        verification (:func:`verify`: the message says which check) (see
        :data:`RESULT_STATUS`).
    message : str
    iterations : int
        Newton iterations of the shooting.
    nfev, njev : int
        Period maps evaluated, and of them with the monodromy matrix.
    residual : float
        Scaled change of the state over the period.
    events : DataFrame
        One row per contact event of the period: ``t`` [s], ``element``,
        ``boundary`` [m], ``direction`` (+1 crossing upwards), ``velocity``
        (rate of the deflection there [m/s]).
    multipliers : ndarray or None
        Eigenvalues of the monodromy matrix (None unless converged).
    stable : bool or None
        The criterion of ``driveline._stability``.
    grazing : bool
        An event with a relative velocity below 1e-6 of the clearance per
        radian of the excitation, or an extremum of a deflection within 1e-9
        of the clearance of a boundary without crossing it.
    elapsed : float
        Wall time [s].
    settings : dict
        The settings of :func:`steady_state`.
    """

    system: Any = field(repr=False)
    y0: NDArray[np.float64] = field(repr=False)
    omega_bar: float
    success: bool
    status: Status
    message: str
    iterations: int = 0
    residual: float = math.nan
    events: pd.DataFrame = field(default_factory=pd.DataFrame, repr=False)
    multipliers: NDArray[np.complex128] | None = None
    stable: bool | None = None
    grazing: bool = False
    nfev: int = 0
    njev: int = 0
    elapsed: float = 0.0
    settings: dict[str, Any] = field(default_factory=dict, repr=False)
    _segments: list = field(default_factory=list, repr=False)
    _ex: Any = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self._set_multipliers(self.multipliers)

    @property
    def start_state(self) -> NDArray[np.float64]:
        """The periodic state at t = 0 (where a neighbouring point's shooting starts)."""
        return self.y0.copy()

    def __call__(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """The state (x, v) at times t within the period [s], shape (2 ndof, t.size)."""
        return self._evaluate(np.atleast_1d(np.asarray(t, dtype=float)))[0]

    def _evaluate(self, t: NDArray) -> tuple[NDArray, NDArray]:
        n2 = 2 * self.system.ndof
        Y = np.empty((n2, t.size))
        Yd = np.empty((n2, t.size))
        tt = np.mod(t, self.period)
        for (a, b, pieces, c) in self._segments:
            m = (tt >= a) & (tt < b) if b < self.period else (tt >= a)
            if not np.any(m):
                continue
            mode = self._ex.mode(pieces)
            mode.at_frequency(self.omega)
            Y[:, m], Yd[:, m] = mode.state(c, a, tt[m] - a)
        return Y, Yd

    # -- the response-module protocol ----------------------------------------------
    def samples(self, n_points: int = 4096) -> tuple[NDArray, NDArray, NDArray]:
        """``(t, x, v)`` at ``n_points`` equally spaced instants of the period (endpoint excluded)."""
        n = self.system.ndof
        t = np.arange(n_points) * self.period / n_points
        Y = self(t)
        return t, Y[:n], Y[n:]

    def extremes(self, combination: NDArray[np.float64], samples: tuple | None = None) -> tuple[float, float]:
        """(min, max) of ``combination . x(t)``, exact: the zeros of its rate in every segment,
        refined to the resolution of double precision (``samples`` is not needed)."""
        vals = _candidates(self._ex, self._segments, self.omega, combination, 0)[0]
        return float(vals.min()), float(vals.max())

    def time_history(self, n_points: int = 4096) -> pd.DataFrame:
        """One period at ``n_points`` instants: ``t`` [s] and every output of the system."""
        return super().time_history(n_points)


#: the verification's tolerances: the closed form's state across a switch and over the period
#: (scaled as the shooting's residual), the equations of motion's residual at the samples (relative
#: to the largest term of each coordinate), a deflection's excursion past its piece (relative to the
#: law's largest breakpoint, as a grazing touch), a crossing's rate against its direction
VERIFY_TOL = {"continuity": 1e-8, "equations": 1e-7, "excursion": 1e-9, "direction": 1e-6}


def _verify(ex: _Exact, y0: NDArray, omega: float, out: dict[str, Any]) -> str:
    """Check a period map's orbit by another path than the one that computed it; '' when it holds.

    The segments' closed forms are evaluated with NumPy (not the compiled march) on a grid of
    their own, as fine as the event search's and offset from it by half a sample, and checked against the
    system itself: the equations of motion ``M x'' + C x' + K x + sum_e k_e delta_e(w_e) d_e =
    f(t)``, with each element's law evaluated at its deflection (not the regime's stiffness) and
    the excitation summed from its harmonics (not the modal particular solution); each deflection
    stays on its segment's piece of the law (no event missed); the state is continuous across
    every switch and returns to ``y0`` after the period; each crossing's rate agrees with its
    direction. Tolerances: :data:`VERIFY_TOL`.

    Returns
    -------
    str
        What failed and by how much (the first check that fails), or ``''``.
    """
    sys_ = ex.system
    n = ex.n
    segs = out["segments"]
    if not segs:
        return "no segment"
    scale = np.concatenate([ex.x_scale, ex.x_scale * omega])
    f0 = ex.f0
    harm = ex.harmonics
    laws = [e.law for e in sys_.elements]
    worst_eq, worst_ex = 0.0, 0.0
    y_prev = np.asarray(y0, dtype=float)
    for a, b, pieces, c in segs:
        mode = ex.mode(pieces)
        mode.at_frequency(omega)
        tau = b - a
        m = _samples(tau, max(mode.fastest, float(np.max(np.abs(mode.nu)))))
        tt = np.concatenate([[0.0], (np.arange(m) + 0.5) * (tau / m), [tau]])
        Y, Yd = mode.state(c, a, tt)
        jump = float(np.max(np.abs(Y[:, 0] - y_prev) / scale))
        if not jump <= VERIFY_TOL["continuity"]:
            return (f"the state jumps by {jump:.2g} (scaled) at t = {a:.9g} s, where the regime {pieces} begins "
                    f"(tolerance {VERIFY_TOL['continuity']:g})")
        y_prev = Y[:, -1]
        x, v, acc = Y[:n, 1:-1], Y[n:, 1:-1], Yd[n:, 1:-1]
        t = a + tt[1:-1]
        f = np.repeat(f0[:, None], t.size, axis=1)
        for k, F in harm:
            f = f + (F[:, None] * np.exp(1j * (k * omega) * t)[None, :]).real
        terms = [ex.M @ acc, ex.C @ v, ex.K @ x, -f]
        for e, law in enumerate(laws):
            w = ex.D[e] @ x
            terms.append(ex.k[e] * np.outer(ex.D[e], law.delta(w)))
            i = pieces[e]
            br = ex.breaks[e]
            lo = br[i - 1] if i > 0 else -math.inf
            hi = br[i] if i < br.size else math.inf
            past = float(np.max(np.maximum(lo - w, w - hi), initial=-math.inf)) / ex.v_ref[e]
            worst_ex = max(worst_ex, past)
            if past > VERIFY_TOL["excursion"]:
                return (f"element {e}'s deflection leaves its piece {i} by {past:.2g} of its clearance inside the "
                        f"segment at t = {a:.9g} s (an event missed; tolerance {VERIFY_TOL['excursion']:g})")
        size = np.maximum(sum(np.abs(tm) for tm in terms).max(axis=1), 1e-300)
        eq = float(np.max(np.abs(sum(terms)).max(axis=1) / size))
        kin = float(np.max(np.abs(Yd[:n, 1:-1] - v) / scale[n:, None]))
        worst_eq = max(worst_eq, eq, kin)
        if not worst_eq <= VERIFY_TOL["equations"]:
            return (f"the equations of motion are not met inside the segment at t = {a:.9g} s (relative residual "
                    f"{worst_eq:.2g}, tolerance {VERIFY_TOL['equations']:g})")
    ret = float(np.max(np.abs(y_prev - np.asarray(y0, dtype=float)) / scale))
    if not ret <= VERIFY_TOL["continuity"]:
        return f"the orbit does not return to its start: {ret:.2g} (scaled; tolerance {VERIFY_TOL['continuity']:g})"
    for ev in out["events"]:
        ref = ex.v_ref[ev.element] * omega
        if ev.direction * ev.velocity < -VERIFY_TOL["direction"] * ref:
            return (f"the event at t = {ev.t:.9g} s crosses in direction {ev.direction:+d} with rate "
                    f"{ev.velocity:.3g} (element {ev.element})")
    return ""


def verify(result: "ExactResult") -> str:
    """Check an exact orbit by another path than the one that computed it (what every converged
    result of :func:`steady_state` and every orbit of :func:`branch` has passed).

    The orbit's period map is recomputed from ``result.y0`` and its segments are checked against the
    system itself (:data:`VERIFY_TOL`): the equations of motion at samples of every segment, with each
    element's law evaluated at its deflection and the excitation summed from its harmonics; no
    deflection leaving its piece inside a segment (an event missed); the state continuous at every
    switch and back at ``y0`` after the period; every crossing's rate agreeing with its direction.

    Parameters
    ----------
    result : ExactResult
        An orbit of :func:`steady_state` or of a branch.

    Returns
    -------
    str
        What failed and by how much, or ``''`` when every check holds.
    """
    if not isinstance(result, ExactResult):
        _v.fail("result", "an ExactResult (of exact.steady_state or exact.branch)", type(result).__name__)
    ex = result._ex if result._ex is not None else _Exact(result.system)
    out = period_map(result.system, result.y0, result.omega_bar, monodromy=False, _ex=ex)
    return _verify(ex, result.y0, result.omega, out)


def _scaled(r: NDArray, ex: _Exact, omega: float) -> float:
    s = np.concatenate([ex.x_scale, ex.x_scale * omega])
    return float(np.max(np.abs(r) / s))


def steady_state(
    system: MechanicalSystem,
    omega_bar: float,
    y0: NDArray | None = None,
    rtol: float = 1e-11,
    max_iter: int = 30,
    max_events: int = 2000,
    settle_periods: int = 0,
) -> ExactResult:
    """The exact periodic steady state at one frequency, by shooting on the event-driven period map.

    Parameters
    ----------
    system : MechanicalSystem
        With piecewise-linear laws only (the driveline with ``dl.ExactBacklash``).
    omega_bar : float
        Normalised excitation frequency (> 0).
    y0 : ndarray, optional
        Start state (x, v) at t = 0; default the periodic solution of the system
        linearised with the teeth in contact.
    rtol : float
        Tolerance on the scaled change of the state over a period.
    max_iter : int
        Newton iterations of the shooting.
    max_events : int
        Events per period beyond which the orbit is declared chattering.
    settle_periods : int
        Plain periods integrated from ``y0`` before the shooting starts.

    Returns
    -------
    ExactResult
        Never raises on non-convergence: check ``success``.
    """
    t_start = time.perf_counter()
    w = _v.positive_float("omega_bar", omega_bar)
    rtol = _v.real("rtol", rtol, positive=True)
    max_iter = _v.integer("max_iter", max_iter, 1)
    max_events = _v.integer("max_events", max_events, 1)
    settle_periods = _v.integer("settle_periods", settle_periods, 0)
    ex = _Exact(system)
    omega = w * system.omega_ref
    y = linear.initial_state(system, w) if y0 is None else _v.state("y0", y0, ex.n)
    if settle_periods:
        y = period_map(system, y, w, periods=settle_periods, monodromy=False, max_events=max_events, _ex=ex)["y"]
    status, res, it = Status.MAX_ITER, math.inf, 0
    counts = {"nfev": 0, "njev": 0}
    settings = {"rtol": rtol, "max_iter": max_iter, "max_events": max_events, "settle_periods": settle_periods}

    def evaluate(y_):
        o = period_map(system, y_, w, max_events=max_events, _ex=ex)
        counts["nfev"] += 1
        counts["njev"] += 1
        bad = Status.NON_FINITE if not o["finite"] else (Status.CHATTERING if o["chattering"] else 0)
        return o, (_scaled(o["y"] - y_, ex, omega) if not bad else math.inf), bad

    out, res, bad = evaluate(y)
    for it in range(1, max_iter + 1):  # noqa: B007 (the count is reported after the loop)
        if bad:
            status = bad
            break
        if res <= rtol:
            status = Status.CONVERGED
            break
        try:
            dy = np.linalg.solve(out["monodromy"] - np.eye(2 * ex.n), y - out["y"])
        except np.linalg.LinAlgError:
            dy = out["y"] - y
        # Newton's step, halved while it does not reduce the residual (the period map is only
        # piecewise smooth); failing that, one plain period (the map's own contraction)
        for lam in (1.0, 0.5, 0.25, 0.125):
            o, r_, b_ = evaluate(y + lam * dy)
            if not b_ and r_ < res:
                y, out, res, bad = y + lam * dy, o, r_, 0
                break
        else:
            y = out["y"]
            out, res, bad = evaluate(y)
    else:
        status = Status.CONVERGED if res <= rtol else Status.MAX_ITER
    status = Status(status)
    msg = (f" ({it} shooting iterations, {len(out['events'])} events per period)" if status == 0
           else f" (scaled residual {res:.2g}, tolerance {rtol:g})")
    if status == Status.CONVERGED:
        why = _verify(ex, y, omega, out)
        if why:
            status, msg = Status.UNVERIFIED, f": {why}"
    return _result(system, ex, y, w, out, status, msg, it, res, counts, t_start, settings)


def _result(system, ex: _Exact, y: NDArray, w: float, out: dict, status: Status, msg: str, it: int, res: float,
            counts: dict[str, int], t_start: float, settings: dict[str, Any]) -> ExactResult:
    """The ExactResult of a period map ``out`` from the state ``y`` at omega_bar ``w``."""
    events = pd.DataFrame([e.__dict__ for e in out["events"]],
                          columns=["t", "element", "boundary", "direction", "velocity"]) if out else pd.DataFrame()
    mult = np.linalg.eigvals(out["monodromy"]) if status == 0 else None
    grazing = bool(out is not None and out["touches"])
    if len(events):
        v_ref = ex.v_ref[events["element"].to_numpy()] * w * system.omega_ref
        grazing = grazing or bool(np.any(np.abs(events["velocity"].to_numpy()) < 1e-6 * v_ref))
    return ExactResult(system, y, w, status == 0, status, RESULT_STATUS[status] + msg, it, res, events, mult, None,
                       grazing, counts["nfev"], counts["njev"], time.perf_counter() - t_start, settings,
                       out["segments"] if out else [], ex)


@dataclass
class ExactSweep(response.PointSweep):
    """A frequency sweep of exact steady states (a :class:`driveline.response.PointSweep`; the
    same table as the NS and HBM sweeps, plus ``events`` per period and ``grazing``).

    Attributes
    ----------
    points : list of ExactResult
        One per requested omega_bar, in the order swept.
    direction : str
    elapsed : float
        Wall time [s].
    status : int
        0 every point reached its steady state; 1 some points did not reach
        a steady state (see ``failures``).
    """

    def extra_columns(self, points: list) -> dict[str, Any]:
        return {"events": [len(p.events) for p in points], "grazing": [p.grazing for p in points]}


def _solve_point(system: MechanicalSystem, kwargs: dict[str, Any], omega_bar: float,
                 previous: ExactResult | None) -> ExactResult:
    """One point of a sweep, from the previous steady state when there is one."""
    return steady_state(system, omega_bar, y0=None if previous is None else previous.start_state, **kwargs)


def sweep(system: MechanicalSystem, omega_bar: NDArray | list[float], direction: str = "up",
          executor: Any = None, progress: Callable[[float], None] | None = None, **kwargs: Any) -> ExactSweep:
    """Exact steady states over a set of frequencies (the driver :func:`driveline.response.point_sweep`).

    Parameters
    ----------
    system : MechanicalSystem
    omega_bar : array_like
        The frequencies (positive).
    direction : {"up", "down", "independent"}
        ``"up"``/``"down"``: in increasing or decreasing order, each point
        started from the previous steady state (following one branch; where
        that fails, the point is solved once more from the linear guess).
        ``"independent"``: each point from the linear guess, through
        ``executor`` when given.
    executor : concurrent.futures.Executor, optional
        For ``"independent"``.
    progress : callable, optional
        Called with omega_bar after each point.
    **kwargs
        Passed to :func:`steady_state`.

    Returns
    -------
    ExactSweep
        The sweep: every point's result and the failures.
    """
    w = response.frequencies(omega_bar)
    if "y0" in kwargs:
        _v.fail("y0", "left out of a sweep (it chooses its own start states)", "a start state")
    pts, elapsed = response.point_sweep(functools.partial(_solve_point, system, kwargs), w, direction,
                                        executor, progress, retry_fresh=True)
    return ExactSweep(pts, direction, elapsed, {"omega_bar": w.tolist(), **kwargs}, system=system)


# --------------------------------------------------------------------------
# the exact branch, continued
# --------------------------------------------------------------------------
class ShootingProblem:
    """The periodic orbits of the exact system as the zeros of ``r(u, omega_bar) = (P(y0) - y0) / s``.

    ``P`` is the event-driven period map, ``y0 = s u`` the state at t = 0 in
    units of ``s = (x_scale, x_scale omega_ref)``. Its derivatives are in closed
    form: in ``u`` the monodromy matrix (transition and saltation matrices)
    less the identity, in omega_bar the omega-sensitivity carried through every
    segment and the shift of the period's end (``period_map``'s
    ``domega_bar``). A callable of the continuation's kind: ``(r, dr/du,
    dr/domega_bar)``; the last period map is kept, so that the orbit a
    continuation accepts is not integrated again.

    Parameters
    ----------
    system : MechanicalSystem
        A system whose nonlinear elements have piecewise-linear laws.
    max_events : int
        The most events (contacts made or lost) one period may hold.
    """

    def __init__(self, system: MechanicalSystem, max_events: int = 2000) -> None:
        self.system, self.max_events = system, max_events
        self.ex = _Exact(system)
        self.s = np.concatenate([self.ex.x_scale, self.ex.x_scale * system.omega_ref])
        self.maps = 0
        self._last: tuple[bytes, float, bool, dict] | None = None

    def map(self, u: NDArray, omega_bar: float, monodromy: bool = True) -> dict[str, Any]:
        key = np.asarray(u, dtype=float).tobytes()
        if self._last is not None and self._last[0] == key and self._last[1] == omega_bar and (
                self._last[2] or not monodromy):
            return self._last[3]
        self.maps += 1
        o = period_map(self.system, u * self.s, omega_bar, monodromy=monodromy, max_events=self.max_events,
                       _ex=self.ex)
        self._last = (key, omega_bar, monodromy, o)
        return o

    def __call__(self, u: NDArray, omega_bar: float, jacobian: bool = True):
        if not omega_bar > 0:   # a corrector that wandered: not finite, so Newton stops with a status
            nan = np.full(u.size, np.nan)
            return nan, (np.full((u.size, u.size), np.nan) if jacobian else None), (nan if jacobian else None)
        o = self.map(u, omega_bar, jacobian)
        if not o["finite"] or o["chattering"]:
            nan = np.full(u.size, np.nan)
            return nan, (np.full((u.size, u.size), np.nan) if jacobian else None), (nan if jacobian else None)
        r = o["y"] / self.s - u
        if not jacobian:
            return r, None, None
        J = (o["monodromy"] - np.eye(u.size)) * self.s[None, :] / self.s[:, None]
        return r, J, o["domega_bar"] / self.s


@dataclass
class ExactBranch:
    """The exact branch of periodic orbits over a range of omega_bar, continued through its folds.

    Attributes
    ----------
    points : list of ExactResult
        The orbits along the path (omega_bar may turn back at folds), each with
        its events, multipliers and stability.
    success : bool
        ``status == 0``.
    status : SweepStatus
        As for a harmonic balance sweep: 0 the end of the range reached; 2 the
        step fell below h_min; 3 the maximum number of steps; 4 the branch
        turned back through the start; 5 the start did not converge; 6 an orbit
        of the path failed its verification (:func:`verify`; the branch ends
        before it, and the message names it).
    message : str
    folds : DataFrame
        Every fold, located: ``omega_bar``, ``bracket``, ``kind`` ("upper": the
        branch turns back to lower omega_bar, "lower": to higher), ``index``
        (the point before it).
    stability_changes : DataFrame
        Every change of the number of unstable multipliers, located on the
        branch: ``omega_bar``, ``unstable_before``, ``unstable_after``, the
        crossing multiplier (``multiplier_abs``, ``multiplier_arg_rad``) and
        ``kind`` (+1: "fold", -1: "period doubling", else "Neimark-Sacker"),
        ``bracket``.
    grazing : DataFrame
        Every change of the number of contact events per period, located on
        the branch: ``omega_bar``, ``events_before``, ``events_after``,
        ``bracket``.
    settings : dict
    elapsed : float
        Wall time [s].
    """

    points: list[ExactResult]
    success: bool
    status: int
    message: str
    folds: pd.DataFrame = field(default_factory=pd.DataFrame)
    stability_changes: pd.DataFrame = field(default_factory=pd.DataFrame)
    grazing: pd.DataFrame = field(default_factory=pd.DataFrame)
    settings: dict[str, Any] = field(default_factory=dict)
    elapsed: float = 0.0
    system: Any = field(default=None, repr=False)

    def to_frame(self) -> pd.DataFrame:
        """One row per point of the path, with the columns of the sweep tables, plus ``events`` (per
        period), ``grazing`` and ``unstable`` (the number of multipliers outside the unit circle)."""
        pts = self.points
        return response.frame(self.system, pts, extra={"events": [len(p.events) for p in pts],
                                                       "grazing": [p.grazing for p in pts],
                                                       "unstable": [p.unstable_multipliers for p in pts]})

    def at(self, omega_bar: float) -> list[ExactResult]:
        """Every orbit of the branch at one frequency (one per sheet), solved there by shooting from the
        orbits of the path on either side; empty where the branch does not reach ``omega_bar``."""
        w = _v.positive_float("omega_bar", omega_bar)
        out = [q for q in self.points if q.omega_bar == w]
        for a, b in zip(self.points, self.points[1:]):
            if not min(a.omega_bar, b.omega_bar) < w < max(a.omega_bar, b.omega_bar):
                continue
            f = (w - a.omega_bar) / (b.omega_bar - a.omega_bar)
            r = steady_state(self.system, w, y0=(1 - f) * a.y0 + f * b.y0, **self.settings.get("solve", {}))
            if r.success and not any(np.allclose(r.y0, q.y0, rtol=1e-7, atol=0) for q in out):
                out.append(r)
        return out


#: the width in omega_bar to which :func:`branch` brackets each grazing (by bisection on the event count)
GRAZING_TOL = 1e-9


class _GrazingStep(MarginStep):
    """The step limit of the exact branch's continuation: a fraction of the distance to the next grazing,
    estimated from the rate at which each of :func:`contact_margins` shrinks
    (:class:`driveline.continuation.MarginStep`; the period map is smooth between grazings, its
    derivative only Hölder-continuous at them; :class:`driveline.hbm.sweeps.GrazingStep` is the same
    rule on the harmonic balance). The period map of every point the continuation accepted is kept."""

    def __init__(self, prob: ShootingProblem, fraction: float = 0.9, floor: float = 1e-7) -> None:
        self.prob = prob
        self.accepted: list[dict] = []
        super().__init__(self._margins, fraction, floor)

    def _margins(self, u: NDArray, lam: float) -> NDArray:
        o = self.prob.map(u, lam, True)          # the corrector's last map (kept), with its monodromy
        self.accepted.append(o)
        return contact_margins(self.prob.ex, o["segments"], lam * self.prob.system.omega_ref)


def branch(system: MechanicalSystem, omega_bar: tuple[float, float] = (0.5, 1.5), direction: str = "up",
           step: float = 0.005, h_min: float = 1e-9, h_max: float | None = None, tol: float = 1e-10,
           max_iter: int = 8, max_steps: int = 20000, max_events: int = 2000,
           progress: Callable[[float], None] | None = None) -> ExactBranch:
    """The exact branch of periodic orbits over a range, by pseudo-arclength continuation of the shooting
    problem (:class:`ShootingProblem`): through its folds and its unstable stretches, with every fold,
    change of stability and grazing (a contact born or vanishing inside the period) located.

    Parameters
    ----------
    system : MechanicalSystem
        With piecewise-linear laws only.
    omega_bar : (float, float)
        The range ``(low, high)``.
    direction : {"up", "down"}
    step, h_min, h_max : float
        Initial, smallest and largest continuation step (scaled state and
        omega_bar); ``h_max`` defaults to 10 * step.
    tol : float
        Corrector tolerance on the 2-norm of the scaled residual.
    max_iter, max_steps : int
        Corrector iterations per step; most steps.
    max_events : int
        Events per period beyond which an orbit is chattering.
    progress : callable, optional
        Called with omega_bar after every accepted point.

    Returns
    -------
    ExactBranch
    """
    from .continuation import locate_change, locate_fold, pseudo_arclength
    from .response import SweepStatus

    t_start = time.perf_counter()
    try:
        lo, hi = (float(v) for v in omega_bar)
    except (TypeError, ValueError):
        _v.fail("omega_bar", "a pair (low, high)", omega_bar)
    for x in (lo, hi):
        _v.positive_float("omega_bar", x)
    if not lo < hi:
        _v.fail("omega_bar", "a range (low, high) with low < high", (lo, hi))
    direction = _v.choice("direction", direction, ("up", "down"))
    w0, w1 = (lo, hi) if direction == "up" else (hi, lo)
    step = _v.real("step", step, positive=True)
    h_max = 10 * step if h_max is None else _v.real("h_max", h_max, positive=True)
    settings = {"omega_bar": (lo, hi), "direction": direction, "step": step, "h_min": h_min, "h_max": h_max,
                "tol": tol, "max_iter": max_iter, "max_steps": max_steps, "max_events": max_events,
                "solve": {"max_events": max_events}}
    first = steady_state(system, w0, max_events=max_events)
    if not first.success:
        return ExactBranch([], False, SweepStatus.START_FAILED, f"the start point did not converge: {first.message}",
                           settings=settings, elapsed=time.perf_counter() - t_start, system=system)
    prob = ShootingProblem(system, max_events)
    limit = _GrazingStep(prob)
    path = pseudo_arclength(prob, first.y0 / prob.s, w0, (w0, w1), tol=tol, h0=step, h_min=h_min, h_max=h_max,
                            max_steps=max_steps, max_iter=max_iter, target_iter=3, progress=progress, max_halvings=4,
                            step_limit=limit)
    counts = {"nfev": 0, "njev": 0}
    # the maps of the accepted points (the limiter saw every one but the first and the last)
    maps = {np.asarray(u, dtype=float).tobytes(): o for u, o in zip(path.u[1:], limit.accepted)}

    def orbit(u: NDArray, w: float) -> ExactResult:
        o = maps.get(np.asarray(u, dtype=float).tobytes())
        if o is None or not o["finite"]:
            o = prob.map(u, w)
        res = float(np.max(np.abs(o["y"] / prob.s - u)))
        return _result(system, prob.ex, u * prob.s, w, o, Status.CONVERGED, " (on the continued branch, "
                       f"{len(o['events'])} events per period)", 0, res, counts, time.perf_counter(), settings)

    pts = [orbit(u, w) for u, w in zip(path.u, path.lam)]
    U = [np.concatenate([u, [w]]) for u, w in zip(path.u, path.lam)]
    path_status, path_message = path.status, path.message
    # every orbit of the path verified by another path (:func:`verify`); the branch ends before the first
    # that fails, which is named
    for i, q in enumerate(pts):
        why = _verify(prob.ex, q.y0, q.omega, {"segments": q._segments, "events": [
            _Event(*row) for row in q.events.itertuples(index=False)]})
        if why:
            pts, U, path_status = pts[:i], U[:i], -1
            path_message = f"the orbit at omega_bar = {q.omega_bar:.9g} failed its verification: {why}"
            break

    def unstable(v: NDArray, _=None) -> int:
        return _stability.unstable_count(np.linalg.eigvals(prob.map(v[:-1], v[-1])["monodromy"]))

    def events(v: NDArray, _=None) -> int:
        return len(prob.map(v[:-1], v[-1], False)["events"])

    folds, changes, grazes = [], [], []
    T = path.tangents
    for i in range(len(U) - 1):
        a, b = U[i], U[i + 1]
        if np.sign(T[i][-1]) != np.sign(T[i + 1][-1]) and T[i][-1] != 0:
            point, bracket, _ = locate_fold(prob, a, T[i], b, tol=1e-8)
            folds.append({"omega_bar": float(point[-1]), "bracket": bracket, "index": i,
                          "kind": "upper" if T[i][-1] > 0 else "lower"})
        if pts[i].unstable_multipliers != pts[i + 1].unstable_multipliers:
            before, after, _, bracket, _ = locate_change(prob, a, T[i], b, unstable, tol=1e-6)
            mu = _stability.crossed_multiplier(np.linalg.eigvals(prob.map(before[:-1], before[-1])["monodromy"]),
                                               np.linalg.eigvals(prob.map(after[:-1], after[-1])["monodromy"]))
            kind = _stability.crossing_kind(mu)
            changes.append({"omega_bar": float(0.5 * (before[-1] + after[-1])), "index": i,
                            "unstable_before": pts[i].unstable_multipliers,
                            "unstable_after": pts[i + 1].unstable_multipliers,
                            "multiplier_abs": float(abs(mu)), "multiplier_arg_rad": float(np.angle(mu)),
                            "kind": kind, "bracket": bracket})
        if len(pts[i].events) != len(pts[i + 1].events):
            # the step limit keeps a step from crossing a grazing unseen (it follows every extremum and
            # near-cusp, :func:`contact_margins`); the two points around one bracket it, and the bracket
            # is bisected on the event count to GRAZING_TOL in omega_bar, so that where the grazing is
            # does not depend on where the path's steps fell; where the count at the change's far side is
            # not yet the count at ``b``, the step crossed more than one grazing, and the rest of the bracket
            # is searched again from there, so that each grazing is its own row
            start, n_start, n_end = a, len(pts[i].events), len(pts[i + 1].events)
            for _ in range(abs(n_end - n_start) + 1):
                lo, hi = start, b
                if abs(b[-1] - start[-1]) > GRAZING_TOL:
                    lo, hi, _, _, _ = locate_change(prob, start, T[i], b, events,
                                                    tol=GRAZING_TOL / abs(b[-1] - start[-1]))
                at_b = bool(np.array_equal(hi, b))
                n_hi = n_end if at_b else events(hi)
                grazes.append({"omega_bar": float(0.5 * (lo[-1] + hi[-1])), "index": i,
                               "events_before": n_start, "events_after": n_hi,
                               "bracket": abs(float(hi[-1] - lo[-1]))})
                if n_hi == n_end or at_b:
                    break
                start, n_start = hi, n_hi
    status = {0: SweepStatus.COMPLETE, 1: SweepStatus.STEP_MIN, 2: SweepStatus.MAX_STEPS,
              3: SweepStatus.TURNED_BACK, -1: SweepStatus.STOPPED}[path_status]
    settings["period_maps"] = prob.maps
    return ExactBranch(pts, status == 0, status, path_message, pd.DataFrame(folds, columns=[
        "omega_bar", "bracket", "index", "kind"]), pd.DataFrame(changes, columns=[
        "omega_bar", "index", "unstable_before", "unstable_after", "multiplier_abs", "multiplier_arg_rad", "kind",
        "bracket"]), pd.DataFrame(grazes, columns=["omega_bar", "index", "events_before", "events_after", "bracket"]),
        settings, time.perf_counter() - t_start, system)
