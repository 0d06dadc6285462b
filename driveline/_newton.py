"""Damped Newton iteration shared by the HBM solve and the continuation corrector."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray
from scipy.linalg.lapack import dgetrf, dgetrs

Fun = Callable[..., tuple[NDArray[np.float64], NDArray[np.float64] | None]]

# status codes, as in scipy: 0 converged, >0 failures
CONVERGED = 0
MAX_ITER = 1
LINE_SEARCH = 2
SINGULAR = 3
NON_FINITE = 4

#: the line search's trial steps per iteration (the full step, then each halving) unless a caller
#: passes fewer: the sampled harmonic balance's every Newton solve and corrector (the paper states none)
MAX_HALVINGS = 30

MESSAGES = {
    CONVERGED: "converged: relative residual below tolerance",
    MAX_ITER: "maximum number of Newton iterations reached",
    LINE_SEARCH: "line search could not reduce the residual",
    SINGULAR: "Jacobian is singular",
    NON_FINITE: "residual or Jacobian is not finite",
}


@dataclass
class NewtonResult:
    x: NDArray[np.float64]
    success: bool
    status: int
    message: str
    iterations: int
    nfev: int
    njev: int
    residual: float
    jacobian: NDArray[np.float64] | None = None
    #: with ``history=True``: ``||r||`` at the start and after every iteration taken (length iterations + 1)
    history: list[float] | None = None
    #: with ``history=True``: the fraction of the Newton step each iteration accepted (1: the full step,
    #: 0: the line search found none)
    damping: list[float] | None = None


def newton(
    fun: Fun,
    x0: NDArray[np.float64],
    tol: float = 1e-10,
    max_iter: int = 30,
    max_halvings: int = MAX_HALVINGS,
    history: bool = False,
) -> NewtonResult:
    """Solve ``r(x) = 0`` by Newton's method with a backtracking line search.

    ``fun(x, jacobian)`` returns the residual and, if ``jacobian``, its
    Jacobian (else None). Convergence: ``||r|| <= tol`` (the caller scales r
    so that this is a relative criterion). The full Newton step is evaluated
    with its Jacobian; if it does not decrease ``||r||`` (Armijo, c = 1e-4),
    the line search halves it, evaluating residuals only, and the Jacobian
    is evaluated once at the step it accepts. With ``history``, the result
    records ``||r||`` at the start and after every iteration, and the step
    fraction each iteration accepted (the iteration itself is the same).
    """
    # a singular or non-finite Jacobian is a result (a status), not a warning
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", sla.LinAlgWarning)
        record: list[tuple[float, float]] | None = [] if history else None
        out = _newton(fun, x0, tol, max_iter, max_halvings, record)
    if record is not None:
        out.history = [n for n, _ in record]
        out.damping = [f for _, f in record[1:]]
    return out


def _norm(r: NDArray[np.float64]) -> float:
    """``np.linalg.norm(r)`` of a real vector, the same arithmetic (``sqrt(r . r)``) without its dispatch."""
    return math.sqrt(float(r.dot(r)))


def _newton_step(J: NDArray[np.float64], r: NDArray[np.float64]) -> NDArray[np.float64]:
    """``-J^{-1} r`` by LAPACK's LU (getrf, getrs: what ``scipy.linalg.lu_factor`` and ``lu_solve`` call,
    without their per-call dispatch); raises ``LinAlgError`` when a pivot is exactly zero."""
    lu, piv, info = dgetrf(np.asarray(J, dtype=np.float64))
    if info < 0 or np.any(np.abs(np.diag(lu)) == 0.0):
        raise np.linalg.LinAlgError
    dx, info = dgetrs(lu, piv, np.asarray(r, dtype=np.float64))
    if info != 0:
        raise np.linalg.LinAlgError
    return -dx


def _newton(fun: Fun, x0: NDArray[np.float64], tol: float, max_iter: int, max_halvings: int,
            record: list[tuple[float, float]] | None = None) -> NewtonResult:
    x = np.array(x0, dtype=float)
    r, J = fun(x, True)
    nfev = njev = 1
    norm = _norm(r)
    if record is not None:
        record.append((norm, 1.0))
    for it in range(max_iter + 1):
        if not math.isfinite(norm) or not np.isfinite(J).all():
            return NewtonResult(x, False, NON_FINITE, MESSAGES[NON_FINITE], it, nfev, njev, norm, J)
        if norm <= tol:
            return NewtonResult(x, True, CONVERGED, MESSAGES[CONVERGED], it, nfev, njev, norm, J)
        if it == max_iter:
            break
        try:
            dx = _newton_step(J, r)
        except (np.linalg.LinAlgError, ValueError):
            return NewtonResult(x, False, SINGULAR, MESSAGES[SINGULAR], it, nfev, njev, norm, J)
        # the full step, with its Jacobian (usually accepted)
        xt = x + dx
        rt, Jt = fun(xt, True)
        nfev += 1
        njev += 1
        nt = _norm(rt)
        step = 1.0
        if not (math.isfinite(nt) and nt <= (1.0 - 1e-4) * norm):
            for _ in range(max_halvings - 1):
                step *= 0.5
                xt = x + step * dx
                rt, _ = fun(xt, False)
                nfev += 1
                nt = _norm(rt)
                if math.isfinite(nt) and nt <= (1.0 - 1e-4 * step) * norm:
                    break
            else:
                if record is not None:
                    record.append((norm, 0.0))   # the iteration accepted no step
                return NewtonResult(x, False, LINE_SEARCH, MESSAGES[LINE_SEARCH], it + 1, nfev, njev, norm, J)
            rt, Jt = fun(xt, True)
            nfev += 1
            njev += 1
        x, r, J, norm = xt, rt, Jt, nt
        if record is not None:
            record.append((norm, step))
    return NewtonResult(x, False, MAX_ITER, MESSAGES[MAX_ITER], max_iter, nfev, njev, norm, J)
