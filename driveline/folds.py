"""Folds continued in a second parameter, and the cusps where a pair of them is born.

A fold (turning point in lam) of the branch ``F(u, lam, mu) = 0`` at fixed
mu is a regular solution of the standard extended system

    G(u, phi, lam; mu) = [ F(u, lam, mu) ; F_u(u, lam, mu) phi ; l . phi - 1 ] = 0,

2n + 1 equations in the 2n + 1 unknowns ``(u, phi, lam)``: phi spans the
null space of ``F_u`` and ``l`` is a fixed vector not orthogonal to it (by
default the null vector at the start, of unit length). Its solutions form a
curve in mu, the curve of folds, followed by :func:`fold_curve` with the
pseudo-arclength continuation of :mod:`driveline.continuation` (mu as its
parameter). Where that curve turns back in mu, the two folds on either side
of the turn exist on one side of it only: they merge and vanish there, a
cusp of the fold set in the (lam, mu) plane. A cusp is a fold of the extended
system in mu, found where the mu component of the curve's tangent changes
sign and located by bisection along the curve
(:func:`driveline.continuation.locate_fold`).

The second derivatives in G's Jacobian, ``d(F_u phi)/du``, ``d(F_u phi)/dlam``
and ``d(F_u phi)/dmu``, are by the symmetry of second derivatives directional
derivatives along phi of ``F_u``, ``F_lam`` and ``F_mu``:
``d(F_u phi)/du v = F_uu[phi, v] = d/ds F_u(u + s phi) v`` and likewise for
lam and mu. One central difference along phi gives all three, from two
evaluations of ``fun`` at ``u +- h phi`` with
``h = fd_step max(1, ||u||) / ||phi||`` (``fd_step`` = :data:`FD_STEP` by
default): a truncation error O(h^2) and a rounding error O(eps / h), about
1e-10 relative for a residual scaled to O(1). Only the Jacobian carries this
error; the residual G, hence every converged point, is exact.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from . import _validate as _v
from ._newton import newton
from .continuation import END, MAX_STEPS, MESSAGES, STOPPED, TURNED_BACK, locate_fold, pseudo_arclength

__all__ = ["FD_STEP", "START_FAILED", "FOLD_MESSAGES", "FoldSystem", "FoldPoint", "Cusp", "FoldCurve",
           "fold_start", "fold_curve", "locate_cusp"]

#: the default relative step of the directional differences of the Jacobian along the null vector
FD_STEP = 1e-6

#: FoldCurve.status when the start did not converge to a fold (0-4 are the continuation's)
START_FAILED = 5

#: FoldCurve.status values and what they mean
FOLD_MESSAGES = {**MESSAGES, STOPPED: "stopped after the requested number of cusps (max_cusps)",
                 START_FAILED: "the start did not converge to a fold"}

#: ``fun(u, lam, mu, jacobian=True) -> (F, F_u, F_lam, F_mu)``
Fun2 = Callable[..., tuple[NDArray, NDArray | None, NDArray | None, NDArray | None]]


class FoldSystem:
    """The extended system of the folds in lam of ``fun(u, lam, mu) = 0``, as a function of mu.

    Calling it, ``system(U, mu, jacobian=True)``, returns ``(G, dG/dU, dG/dmu)``
    with ``U = (u, phi, lam)`` (see the module docstring): the form
    :func:`driveline.continuation.pseudo_arclength` continues in mu.

    Parameters
    ----------
    fun : callable
        ``fun(u, lam, mu, jacobian=True) -> (F, F_u, F_lam, F_mu)``, the
        residual scaled so that ``||F|| <= tol`` means converged; ``fun`` is
        always called with ``jacobian=True`` (the extended residual needs
        ``F_u``).
    normal : array_like, shape (n,)
        l of the normalisation ``l . phi = 1``.
    fd_step : float
        Relative step of the directional differences along phi.

    Attributes
    ----------
    normal : ndarray
        l (as given, flattened).
    n : int
        Unknowns of ``fun``.
    nfev : int
        Evaluations of ``fun`` so far.
    """

    def __init__(self, fun: Fun2, normal: NDArray[np.float64], fd_step: float = FD_STEP) -> None:
        self.fun = fun
        self.normal = np.asarray(normal, dtype=float).ravel()
        if not (self.normal.size and np.all(np.isfinite(self.normal)) and np.any(self.normal)):
            _v.fail("normal", "a finite, nonzero vector", normal)
        self.n = self.normal.size
        self.fd_step = _v.real("fd_step", fd_step, positive=True)
        self.nfev = 0

    def pack(self, u: NDArray, phi: NDArray, lam: float) -> NDArray[np.float64]:
        """``U = (u, phi, lam)``."""
        return np.concatenate([np.asarray(u, dtype=float), np.asarray(phi, dtype=float), [float(lam)]])

    def split(self, U: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """``(u, phi, lam)`` of ``U``."""
        n = self.n
        if np.shape(U) != (2 * n + 1,):
            _v.fail("U", f"a vector of 2n + 1 = {2 * n + 1} numbers (u, phi, lam)", np.shape(U))
        return U[:n], U[n:2 * n], float(U[2 * n])

    def _eval(self, u, lam, mu):
        self.nfev += 1
        return self.fun(u, lam, mu, True)

    def __call__(self, U: NDArray, mu: float, jacobian: bool = True
                 ) -> tuple[NDArray, NDArray | None, NDArray | None]:
        n = self.n
        u, phi, lam = self.split(np.asarray(U, dtype=float))
        r, Ju, Jl, Jm = self._eval(u, lam, mu)
        G = np.concatenate([r, Ju @ phi, [self.normal @ phi - 1.0]])
        if not jacobian:
            return G, None, None
        nphi = float(np.linalg.norm(phi)) or 1.0
        h = self.fd_step * max(1.0, float(np.linalg.norm(u))) / nphi
        _, Jup, Jlp, Jmp = self._eval(u + h * phi, lam, mu)
        _, Jum, Jlm, Jmm = self._eval(u - h * phi, lam, mu)
        A = np.zeros((2 * n + 1, 2 * n + 1))
        A[:n, :n] = Ju
        A[:n, 2 * n] = Jl
        A[n:2 * n, :n] = (Jup - Jum) / (2 * h)
        A[n:2 * n, n:2 * n] = Ju
        A[n:2 * n, 2 * n] = (Jlp - Jlm) / (2 * h)
        A[2 * n, n:2 * n] = self.normal
        Gm = np.concatenate([Jm, (Jmp - Jmm) / (2 * h), [0.0]])
        return G, A, Gm


@dataclass
class FoldPoint:
    """One fold at fixed mu, converged on the extended system (see :func:`fold_start`).

    Attributes
    ----------
    u, phi : ndarray
        The solution and the null vector of ``F_u`` there (``l . phi = 1``).
    lam, mu : float
    success : bool
    status : int
        Newton's (0 converged).
    message : str
    iterations : int
    residual : float
        ``||G||`` at the returned point.
    sigma_ratio : float
        Smallest over largest singular value of ``F_u`` at the guess: small at
        a fold (the null vector comes from it).
    system : FoldSystem
        The extended system (its normalisation ``normal``), for :func:`fold_curve`.
    """

    u: NDArray[np.float64]
    phi: NDArray[np.float64]
    lam: float
    mu: float
    success: bool
    status: int
    message: str
    iterations: int
    residual: float
    sigma_ratio: float
    system: FoldSystem = field(repr=False)


def fold_start(fun: Fun2, u: NDArray, lam: float, mu: float, normal: NDArray | None = None, tol: float = 1e-10,
               max_iter: int = 20, fd_step: float = FD_STEP) -> FoldPoint:
    """A fold at fixed mu from a point near it (a fold located on an ordinary lam-branch).

    The null vector's guess is the right singular vector of ``F_u(u, lam, mu)``
    of its smallest singular value; Newton on the extended system (mu fixed)
    then converges the fold.

    Parameters
    ----------
    fun : callable
        ``fun(u, lam, mu, jacobian=True) -> (F, F_u, F_lam, F_mu)``.
    u, lam : ndarray, float
        A point of the branch near the fold (e.g. from
        :func:`driveline.continuation.locate_fold`).
    mu : float
    normal : array_like, optional
        l of the normalisation ``l . phi = 1``; default the guess of phi (unit length).
    tol, max_iter
        Newton's tolerance on ``||G||`` and iterations.
    fd_step : float
        See :class:`FoldSystem`.

    Returns
    -------
    FoldPoint
        The converged fold (its ``success`` says whether Newton converged).
    """
    u = np.asarray(u, dtype=float).ravel()
    lam, mu = _v.real("lam", lam), _v.real("mu", mu)
    _, Ju, _, _ = fun(u, lam, mu, True)
    _, s, Vt = np.linalg.svd(Ju)
    phi0 = Vt[-1]
    system = FoldSystem(fun, phi0 if normal is None else normal, fd_step)
    d = float(system.normal @ phi0)
    if d == 0.0:
        _v.fail("normal", "a vector not orthogonal to the null vector of F_u at the start", normal)
    res = newton(lambda U, jacobian=True: system(U, mu, jacobian)[:2], system.pack(u, phi0 / d, lam), tol, max_iter)
    uu, phi, lm = system.split(res.x)
    return FoldPoint(uu.copy(), phi.copy(), lm, mu, res.success, res.status, res.message, res.iterations,
                     res.residual, float(s[-1] / s[0]) if s[0] > 0 else np.nan, system)


@dataclass
class Cusp:
    """A turn in mu of a fold curve: the two folds on either side of it merge there.

    Attributes
    ----------
    mu, lam : float
        Where (to ``bracket`` in mu).
    u, phi : ndarray
        The solution and the null vector (of unit length) there.
    index : int
        The curve's point before it.
    kind : {"max", "min"}
        "max": mu is largest there along the curve (the fold pair exists below
        it and vanishes at it); "min": smallest (the pair exists above it).
    bracket : float
        The final bracket's width in mu.
    complete : bool
        False when a corrector failed before the bracket reached its tolerance.
    """

    mu: float
    lam: float
    u: NDArray[np.float64] = field(repr=False)
    phi: NDArray[np.float64] = field(repr=False)
    index: int
    kind: str
    bracket: float
    complete: bool


@dataclass
class FoldCurve:
    """A fold curve continued in mu (see :func:`fold_curve`).

    Attributes
    ----------
    u, phi : ndarray, shape (points, n)
        The solution and null vector at each point (``l . phi = 1`` with the
        ``l`` of its segment).
    lam, mu : ndarray, shape (points,)
    tangents : ndarray, shape (points, 2n + 2)
        Unit tangents ``(du, dphi, dlam, dmu)`` in the direction of travel.
    iters : list of int
        Corrector iterations per point.
    cusps : list of Cusp
        Every turn of the curve in mu, in the order met.
    success : bool
        The curve ended by design: the end of the range, back through its
        start, or at ``max_cusps`` (status 0, 3, 4).
    status : int
        0 the end of the range, 1 the step fell below h_min, 2 the maximum
        number of steps, 3 back through the start, 4 ``max_cusps`` reached
        (the continuation's statuses), 5 the start did not converge; see
        :data:`FOLD_MESSAGES`.
    message : str
    nfev : int
        Evaluations of ``fun`` (every one with its Jacobians), cusp location included.
    iterations, rejected : int
        Corrector iterations and rejected steps of the continuation.
    start : FoldPoint
    segments : list of int
        For each point, the normalisation it was continued with (an index into ``normals``).
    normals : list of ndarray
        The vectors ``l`` of ``l . phi = 1``, one per segment (see :func:`fold_curve`).
    """

    u: NDArray[np.float64]
    phi: NDArray[np.float64]
    lam: NDArray[np.float64]
    mu: NDArray[np.float64]
    tangents: NDArray[np.float64]
    iters: list[int]
    cusps: list[Cusp]
    success: bool
    status: int
    message: str
    nfev: int
    iterations: int
    rejected: int
    start: FoldPoint = field(repr=False)
    segments: list[int] = field(default_factory=list)
    normals: list[NDArray[np.float64]] = field(default_factory=list, repr=False)

    def to_frame(self) -> pd.DataFrame:
        """One row per point: ``mu``, ``lam``, ``t_mu`` (the tangent's mu component), ``iterations``."""
        return pd.DataFrame({"mu": self.mu, "lam": self.lam,
                             "t_mu": self.tangents[:, -1] if len(self.tangents) else [],
                             "iterations": self.iters})


def locate_cusp(system: FoldSystem, a: NDArray, t: NDArray, b: NDArray, tol: float = 1e-10,
                max_bisections: int = 60, newton_tol: float = 1e-10, max_iter: int = 20
                ) -> tuple[NDArray, float, bool]:
    """A cusp between two points of a fold curve: the fold of the extended system in mu, by bisection
    on the sign of the mu component of its tangent (:func:`driveline.continuation.locate_fold`).

    Parameters
    ----------
    system : FoldSystem
    a, b : ndarray, shape (2n + 2,)
        Consecutive points ``(u, phi, lam, mu)`` of the curve whose tangents'
        mu components differ in sign.
    t : ndarray
        The unit tangent at ``a``, in the direction of travel.
    tol, max_bisections, newton_tol, max_iter
        As in :func:`driveline.continuation.locate_fold`.

    Returns
    -------
    point : ndarray
        ``(u, phi, lam, mu)`` nearest the cusp.
    bracket : float
        The final bracket's width in mu.
    complete : bool
    """
    return locate_fold(system, a, t, b, tol, max_bisections, newton_tol, max_iter)


def fold_curve(fun: Fun2, u0: NDArray, lam0: float, mu0: float, span: tuple[float, float], *,
               normal: NDArray | None = None, tol: float = 1e-10, h0: float = 0.01, h_min: float = 1e-6,
               h_max: float = 0.1, max_steps: int = 1000, max_iter: int = 8, target_iter: int = 4,
               max_cusps: int | None = None, renew: float = 0.7, locate: bool = True, locate_tol: float = 1e-10,
               fd_step: float = FD_STEP, progress: Callable[[float], None] | None = None) -> FoldCurve:
    """The curve of folds (turning points in lam) of ``fun(u, lam, mu) = 0``, continued in mu.

    From a point near a fold at ``mu0`` (:func:`fold_start` converges it),
    pseudo-arclength continuation of the extended system (see the module
    docstring) across ``span`` in mu, in the arclength of ``(u, phi, lam,
    mu)``; every turn of the curve in mu is a cusp, located by
    :func:`locate_cusp`. Past a cusp of kind "max" the curve comes back on
    the partner fold and, when it gets there, leaves the range through its
    start (status 3): its last point is then the partner just past ``mu0``.

    The normalisation ``l . phi = 1`` degenerates where the null vector turns
    orthogonal to l (phi grows without bound): where the cosine of the
    angle between phi and l falls below ``renew``, the continuation is
    resumed from that point, in its direction of travel, with l the
    current null vector (of unit length) and phi rescaled to it. The points
    of one such segment share one l (``segments``, ``normals``).

    Parameters
    ----------
    fun : callable
        ``fun(u, lam, mu, jacobian=True) -> (F, F_u, F_lam, F_mu)``, scaled so
        that ``||F|| <= tol`` means converged.
    u0, lam0, mu0
        A point of the branch at ``mu0`` near the fold.
    span : (float, float)
        Start (normally ``mu0``) and end of the range of mu.
    normal : array_like, optional
        The first l of ``l . phi = 1`` (default: the null vector at the start).
    tol : float
        Corrector tolerance on ``||G||``.
    h0, h_min, h_max, max_steps, max_iter, target_iter
        As in :func:`driveline.continuation.pseudo_arclength` (``max_steps``
        over all segments).
    max_cusps : int, optional
        Stop at the point after this many cusps (status 4); default: never.
    renew : float
        The smallest cosine between phi and ``l`` before ``l`` is renewed (0 < renew < 1).
    locate : bool
        Locate every cusp by bisection (else ``mu``, ``lam`` of the point after it).
    locate_tol : float
        Relative width of the cusp's final bracket in arclength.
    fd_step : float
        See :class:`FoldSystem`.
    progress : callable, optional
        Called with mu after every accepted point.

    Returns
    -------
    FoldCurve
    """
    lo, hi = (_v.real("span", float(v)) for v in span)
    max_steps = _v.integer("max_steps", max_steps, 1)
    if max_cusps is not None:
        max_cusps = _v.integer("max_cusps", max_cusps, 1, hint="pass None to follow the curve through every cusp")
    if not 0.0 < _v.real("renew", renew) < 1.0:
        _v.fail("renew", "a cosine between 0 and 1 (exclusive)", renew)
    start = fold_start(fun, u0, lam0, mu0, normal, tol, 20, fd_step)
    system = start.system
    n = system.n
    if not start.success:
        empty = np.zeros((0, n))
        return FoldCurve(empty, empty, np.zeros(0), np.zeros(0), np.zeros((0, 2 * n + 2)), [], [], False,
                         START_FAILED, f"{FOLD_MESSAGES[START_FAILED]}: {start.message}", system.nfev, 0, 0, start,
                         [], [system.normal])
    U, mu, t0 = system.pack(start.u, start.phi, start.lam), float(mu0), None
    pts: list[NDArray] = []
    mus: list[float] = []
    tans: list[NDArray] = []
    iters: list[int] = []
    segs: list[int] = []
    systems = [system]
    cusps: list[Cusp] = []
    iterations = rejected = 0
    steps = max_steps
    while True:
        found = len(cusps)

        def stop(path, found=found, system=system):
            if max_cusps is not None and found + len(path.folds) >= max_cusps:
                return f"{max_cusps} cusps"
            phi = path.u[-1][n:2 * n]
            if abs(system.normal @ phi) < renew * np.linalg.norm(phi) * np.linalg.norm(system.normal):
                return "the null vector's normalisation renewed"
            return None

        path = pseudo_arclength(system, U, mu, (lo, hi), tol=tol, h0=h0, h_min=h_min, h_max=h_max,
                                max_steps=steps, max_iter=max_iter, target_iter=target_iter, progress=progress,
                                t0=t0, stop=stop)
        k = len(systems) - 1
        P, M, T = np.array(path.u), np.array(path.lam), np.array(path.tangents)
        for i in range(len(M) - 1):
            if T[i, -1] == 0 or np.sign(T[i, -1]) == np.sign(T[i + 1, -1]):
                continue
            a, b = np.append(P[i], M[i]), np.append(P[i + 1], M[i + 1])
            if locate:
                pt, bracket, complete = locate_cusp(system, a, T[i], b, locate_tol)
            else:
                pt, bracket, complete = b, abs(float(b[-1] - a[-1])), False
            cu, cphi, clam = system.split(pt[:-1])
            cusps.append(Cusp(float(pt[-1]), clam, cu.copy(), cphi / np.linalg.norm(cphi), len(pts) + i,
                              "max" if T[i, -1] > 0 else "min", float(bracket), bool(complete)))
        pts += list(P)
        mus += list(M)
        tans += list(T)
        iters += list(path.iters)
        segs += [k] * len(M)
        iterations += path.iterations
        rejected += path.rejected
        steps -= len(M) - 1 + path.rejected
        if not (path.status == STOPPED and path.message.endswith("renewed") and steps > 0):
            break
        # resume from the last point with l the null vector there, phi rescaled to it
        u, phi, lam = system.split(P[-1])
        system = FoldSystem(fun, phi / np.linalg.norm(phi), fd_step)
        systems.append(system)
        c = float(system.normal @ phi)
        U, mu = system.pack(u, phi / c, lam), float(M[-1])
        t0 = T[-1].copy()
        t0[n:2 * n] /= c
    status = path.status
    if status == STOPPED:
        message = f"{FOLD_MESSAGES[STOPPED]} ({max_cusps}) at mu = {mus[-1]:.6g}"
    elif status == MAX_STEPS:
        message = f"{FOLD_MESSAGES[MAX_STEPS]} ({max_steps}) at mu = {mus[-1]:.6g}"
    else:
        # the continuation's messages name its parameter lam: here it is mu
        message = path.message.replace("lam = ", "mu = ")
    P = np.array(pts)
    return FoldCurve(P[:, :n].copy(), P[:, n:2 * n].copy(), P[:, 2 * n].copy(), np.array(mus), np.array(tans),
                     iters, cusps, status in (END, TURNED_BACK, STOPPED), status, message,
                     sum(q.nfev for q in systems), iterations, rejected, start, segs,
                     [q.normal for q in systems])
