"""Continuation of ``r(u, lam) = 0`` in a scalar parameter.

:func:`pseudo_arclength` is a predictor-corrector method (Keller): tangent
predictor, Newton corrector on the residual augmented by the pseudo-arclength
condition, step size from the corrector's iteration count, a check on the
angle between successive tangents (against branch jumping), fold detection by
a sign change of the tangent's parameter component, and exact landing on the
end of the range. The HBM sweep uses it with lam = omega_bar, and the HBM
solve uses it with lam = the excitation amplitude (a homotopy from the
static solution). Natural-parameter stepping lives in
:func:`driveline.hbm.sweep` (``method="natural"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from . import _validate as _v
from ._newton import MAX_HALVINGS, newton

__all__ = ["ContinuationPath", "pseudo_arclength", "tangent", "orientation", "correct", "locate_change",
           "ORIENT_CONTINUOUS", "travel", "MarginStep",
           "locate_fold", "MESSAGES", "END",
           "STEP_MIN", "MAX_STEPS", "TURNED_BACK", "STOPPED"]

#: the cosine between successive tangents above which a change of the bordered determinant's sign is
#: taken for a branch point crossed (the sign of travel follows it) rather than a turn (the tangent is
#: reversed): a symmetric system's branch crosses its symmetry-breaking points with a continuous tangent
ORIENT_CONTINUOUS = 0.999

#: ContinuationPath.status values
END, STEP_MIN, MAX_STEPS, TURNED_BACK, STOPPED = 0, 1, 2, 3, 4
MESSAGES = {
    END: "reached the end of the range",
    STEP_MIN: "the step size fell below h_min",
    MAX_STEPS: "the maximum number of steps was reached",
    TURNED_BACK: "the branch turned back and left the range through its start",
    STOPPED: "stopped by the caller",
}

Fun = Callable[..., tuple[NDArray, NDArray | None, NDArray | None]]


class MarginStep:
    """A step limit for :func:`pseudo_arclength` (its ``step_limit``) from margins that reach 0 where a
    step must not cross unseen: a fraction of the predicted distance to the nearest zero.

    ``measure(u, lam)`` gives, at every accepted point, an array of margins
    (each >= 0, one per candidate, in an order that stays the same while the
    candidates do). Each is compared with its value at the previous point: a
    margin that shrank at that rate reaches 0 after ``margin / rate`` of
    arclength, and the next step is at most ``fraction`` of the smallest such
    distance. Each candidate is followed on its own, so a margin far from 0
    but closing fast limits the step before it becomes the smallest. Where
    the number of candidates changed over the step (one born or gone), only
    the smallest margin is followed. Within ``floor`` of a zero the step is
    ``3 floor``, so that the path steps across it instead of approaching it
    forever.

    Parameters
    ----------
    measure : callable
        ``measure(u, lam) -> array`` of margins (non-finite entries are ignored).
    fraction : float
        The share of the predicted distance a step may take.
    floor : float
        The distance (in arclength) within which a zero counts as reached.
    """

    def __init__(self, measure: Callable[[NDArray, float], NDArray], fraction: float = 0.9,
                 floor: float = 1e-7) -> None:
        self.measure, self.fraction, self.floor = measure, fraction, floor
        self.prev: tuple[NDArray, NDArray] | None = None

    def __call__(self, u: NDArray, lam: float) -> float:
        full = m = np.asarray(self.measure(u, lam), dtype=float).ravel()
        here = np.concatenate([u, [lam]])
        limit = math.inf
        if self.prev is not None:
            ds = float(np.linalg.norm(here - self.prev[0]))
            mp = self.prev[1]
            if mp.size != m.size:                 # candidates born or gone: follow the smallest only
                m, mp = (np.array([np.min(x[np.isfinite(x)])]) if np.isfinite(x).any() else np.array([np.inf])
                         for x in (m, mp))
            both = np.isfinite(m) & np.isfinite(mp)
            rate = np.where(both, mp - np.where(both, m, 0.0), 0.0) / ds if ds > 0 else np.zeros(m.size)
            with np.errstate(divide="ignore", invalid="ignore"):
                dist = np.where((rate > 0) & both, m / rate, math.inf)
            d = float(np.min(dist)) if dist.size else math.inf
            limit = self.fraction * d if d > self.floor else 3.0 * self.floor
        self.prev = (here, full)
        return limit


@dataclass
class ContinuationPath:
    """Accepted points of a continuation run.

    Attributes
    ----------
    u : list of ndarray
        Solutions (in the caller's scaled unknowns).
    lam : list of float
        Parameter values.
    iters : list of int
        Corrector iterations per point.
    folds : list of float
        Parameter values where the path turned.
    reached_end : bool
    status : int
        0 reached the end of the range; 1 the step size fell below h_min; 2
        the maximum number of steps was reached; 3 the branch turned back and
        left the range through its start; 4 stopped by the caller's ``stop``
        (see :data:`MESSAGES`).
    message : str
    iterations, nfev, njev : int
        Totals over all correctors (rejected steps included); every residual
        evaluation also evaluates the Jacobian, so ``njev == nfev``.
    rejected : int
        Steps rejected (corrector failure or too sharp a turn).
    tangents : list of ndarray
        The unit tangent ``(du, dlam)`` at each accepted point, in the direction of travel.
    """

    u: list[NDArray[np.float64]] = field(default_factory=list)
    lam: list[float] = field(default_factory=list)
    iters: list[int] = field(default_factory=list)
    folds: list[float] = field(default_factory=list)
    reached_end: bool = False
    status: int = MAX_STEPS
    message: str = ""
    iterations: int = 0
    nfev: int = 0
    rejected: int = 0
    tangents: list[NDArray[np.float64]] = field(default_factory=list)

    @property
    def njev(self) -> int:
        return self.nfev


def tangent(Ju: NDArray, Jl: NDArray, prev: NDArray) -> NDArray:
    """The unit tangent of the branch ``r(u, lam) = 0`` at a point, oriented like ``prev``.

    Parameters
    ----------
    Ju, Jl : ndarray
        ``dr/du`` (n x n) and ``dr/dlam`` (n) at the point.
    prev : ndarray, shape (n + 1,)
        A direction the tangent must not oppose (the previous tangent, or a
        secant along the path); it also closes the bordered system.

    Returns
    -------
    ndarray, shape (n + 1,)
        ``(du, dlam)`` of unit length with ``tangent @ prev >= 0``.
    """
    n = Ju.shape[0]
    A = np.empty((n + 1, n + 1))
    A[:n, :n] = Ju
    A[:n, n] = Jl
    A[n] = prev
    rhs = np.zeros(n + 1)
    rhs[n] = 1.0
    try:
        t = np.linalg.solve(A, rhs)
    except np.linalg.LinAlgError:
        t = np.linalg.lstsq(A, rhs, rcond=None)[0]
    t /= np.linalg.norm(t)
    return t if t @ prev >= 0 else -t


def orientation(Ju: NDArray, Jl: NDArray, t: NDArray) -> float:
    """The sign of ``det [[dr/du, dr/dlam], [t]]``: constant along a regular branch for a tangent that
    keeps its direction of travel, folds included (where ``t``'s lam component changes sign).

    Parameters
    ----------
    Ju : ndarray, shape (n, n)
        The residual's Jacobian in the unknowns.
    Jl : ndarray, shape (n,)
        Its derivative in the parameter.
    t : ndarray, shape (n + 1,)
        The tangent (unknowns, then parameter).

    Returns
    -------
    float
        +1.0 or -1.0 (0.0 where the bordered matrix is singular).
    """
    n = Ju.shape[0]
    A = np.empty((n + 1, n + 1))
    A[:n, :n] = Ju
    A[:n, n] = Jl
    A[n] = t
    sign, _ = np.linalg.slogdet(A)
    return float(sign)


def travel(t: NDArray, t_new: NDArray, orient: float, o_new: float) -> tuple[NDArray, float]:
    """The direction of travel at a new point of the path, and the orientation to keep.

    The bordered determinant's sign is ``sign(det dr/du) * sign(t_lam)``
    (:func:`orientation`): constant along a regular branch, folds included
    (where both factors change sign). Where it changes, one factor did:

    * ``det dr/du`` alone, with the tangent continuous (``t_new . t`` at
      least :data:`ORIENT_CONTINUOUS`) and its lam component of the same sign:
      the path crossed a branch point (a symmetric system's branch), and the
      sign of travel follows the determinant;
    * otherwise the branch turned within the step (``t_lam`` changed sign
      where ``dr/du`` stayed regular: no fold; a near-vertical stretch whose
      direction in u reversed between two points, as next to a grazing of the
      exact solver's orbits, where the tangents' agreement is close to 1
      either way): the tangent is reversed, and the step's sharp turn is then
      retried shorter by the caller.

    Parameters
    ----------
    t, t_new : ndarray, shape (n + 1,)
        The tangent at the last point (oriented along the path) and the one
        at the new point (oriented to agree with ``t``).
    orient, o_new : float
        The bordered determinant's sign at the last point and at the new one
        (0.0 where singular).

    Returns
    -------
    t_new : ndarray
        The tangent at the new point, oriented along the path.
    orient : float
        The orientation to keep.
    """
    if orient == 0.0 or o_new == 0.0 or o_new == orient:
        return t_new, (o_new if o_new != 0.0 else orient)
    n = t.size - 1
    if t_new @ t >= ORIENT_CONTINUOUS and np.sign(t_new[n]) == np.sign(t[n]):
        return t_new, o_new
    return -t_new, orient


def correct(fun: Fun, pred: NDArray, t: NDArray, tol: float = 1e-10, max_iter: int = 12,
            max_halvings: int = MAX_HALVINGS):
    """The pseudo-arclength corrector: Newton on ``r(u, lam) = 0`` and ``t . (v - pred) = 0``.

    Parameters
    ----------
    fun : callable
        ``fun(u, lam, jacobian=True) -> (r, dr/du, dr/dlam)``.
    pred : ndarray, shape (n + 1,)
        The predicted point ``(u, lam)``; the corrected one lies on the plane
        through it normal to ``t``.
    t : ndarray, shape (n + 1,)
        The plane's normal (the tangent of the predictor).
    tol, max_iter, max_halvings
        Newton's tolerance on ``||r||``, iterations and line-search halvings.

    Returns
    -------
    NewtonResult
        ``x`` the corrected ``(u, lam)``; ``jacobian`` the bordered Jacobian
        there (its first n rows are ``[dr/du, dr/dlam]``).
    """
    n = pred.size - 1

    def aug(v, jacobian=True):
        rr, JJu, JJl = fun(v[:n], v[n], jacobian)
        G = np.concatenate([rr, [t @ (v - pred)]])
        if not jacobian:
            return G, None
        JG = np.empty((n + 1, n + 1))
        JG[:n, :n] = JJu
        JG[:n, n] = JJl
        JG[n] = t
        return G, JG

    return newton(aug, pred, tol, max_iter, max_halvings)


def locate_change(fun: Fun, a: NDArray, t: NDArray, b: NDArray, key: Callable[[NDArray, NDArray], Any],
                  tol: float = 1e-12, max_bisections: int = 60, newton_tol: float = 1e-10,
                  max_iter: int = 20) -> tuple[NDArray, NDArray, NDArray, float, bool]:
    """Where a property of the branch changes between two of its points, by bisection along the branch.

    From ``a`` along its tangent ``t``, points of the branch are corrected on
    planes normal to ``t`` at distance h (:func:`correct`); h is bisected on
    ``key`` there (its value at ``a`` or not) until the bracket is below
    ``tol`` relative to the distance of ``a`` and ``b``.

    Parameters
    ----------
    fun : callable
        ``fun(u, lam, jacobian=True) -> (r, dr/du, dr/dlam)``.
    a, b : ndarray, shape (n + 1,)
        Two consecutive points ``(u, lam)`` of the branch with different keys.
    t : ndarray, shape (n + 1,)
        The unit tangent at ``a``, oriented along the path.
    key : callable
        ``key(point, bordered_jacobian) -> value`` (compared with ``==``):
        for example the sign of the tangent's lam component (a fold), or a
        count of unstable multipliers.
    tol, max_bisections, newton_tol, max_iter
        Relative width of the final bracket; most bisections; the corrector's
        tolerance and iterations.

    Returns
    -------
    before, after : ndarray
        The branch points nearest the change on either side (``a`` or ``b`` if
        no bisection succeeded).
    last : ndarray
        The last point corrected (``b`` if none was).
    bracket : float
        The final bracket's width in lam.
    complete : bool
        False when a corrector failed before the bracket reached ``tol``.
    """
    n = a.size - 1
    lo, hi = 0.0, float(t @ (b - a))
    width = hi
    _, Ju, Jl = fun(a[:n], a[n])
    k0 = key(a, np.vstack([np.column_stack([Ju, Jl]), t]))
    before, after = np.array(a, dtype=float), np.array(b, dtype=float)
    last = after
    complete = False
    for _ in range(max_bisections):
        h = 0.5 * (lo + hi)
        res = correct(fun, a + h * t, t, newton_tol, max_iter)
        if not res.success:
            break
        last = res.x
        if key(res.x, res.jacobian) == k0:
            lo, before = h, res.x
        else:
            hi, after = h, res.x
        if hi - lo < tol * width:
            complete = True
            break
    return before, after, last, abs(float(t[-1]) * (hi - lo)), complete


def locate_fold(fun: Fun, a: NDArray, t: NDArray, b: NDArray, tol: float = 1e-12, max_bisections: int = 60,
                newton_tol: float = 1e-10, max_iter: int = 20) -> tuple[NDArray, float, bool]:
    """A fold (turning point in lam) of the branch between two of its points, by bisection on the sign
    of the lam component of the branch's tangent (:func:`locate_change`).

    Parameters
    ----------
    fun : callable
        ``fun(u, lam, jacobian=True) -> (r, dr/du, dr/dlam)``.
    a, b : ndarray, shape (n + 1,)
        Two consecutive points ``(u, lam)`` of the branch whose tangents' lam
        components differ in sign.
    t : ndarray, shape (n + 1,)
        The unit tangent at ``a``, oriented along the path.
    tol, max_bisections
        Relative width of the final bracket; most bisections.
    newton_tol, max_iter
        The corrector's tolerance and iterations.

    Returns
    -------
    point : ndarray
        The branch point nearest the fold found.
    bracket : float
        The final bracket's width in lam.
    complete : bool
        False when a corrector failed before the bracket reached ``tol``.
    """
    n = a.size - 1

    def side(_, JG):
        return bool(np.sign(tangent(JG[:n, :n], JG[:n, n], t)[-1]) == np.sign(t[-1]))

    _, _, last, bracket, complete = locate_change(fun, a, t, b, side, tol, max_bisections, newton_tol, max_iter)
    return last, bracket, complete


def pseudo_arclength(
    fun: Fun,
    u0: NDArray[np.float64],
    lam0: float,
    span: tuple[float, float],
    tol: float = 1e-10,
    h0: float = 0.01,
    h_min: float = 1e-6,
    h_max: float = 0.1,
    max_steps: int = 5000,
    max_iter: int = 12,
    target_iter: int = 4,
    min_cos: float = 0.7,
    progress: Callable[[float], None] | None = None,
    max_halvings: int = MAX_HALVINGS,
    step_limit: Callable[[NDArray, float], float] | None = None,
    t0: NDArray | None = None,
    stop: Callable[[ContinuationPath], str | None] | None = None,
    end_halvings: int = MAX_HALVINGS,
) -> ContinuationPath:
    """Follow the solution branch of ``fun(u, lam) = 0`` from ``(u0, lam0)`` across ``span``.

    Parameters
    ----------
    fun : callable
        ``fun(u, lam, jacobian=True) -> (r, dr/du, dr/dlam)``, residual scaled
        so that ``||r|| <= tol`` means converged (with ``jacobian=False`` the
        derivatives may be None).
    u0 : ndarray
        A converged solution at ``lam0``.
    lam0 : float
        Start parameter (normally ``span[0]``).
    span : (float, float)
        Start and end of the parameter range; the path stops when it reaches
        the end (landing on it exactly) or leaves through the start.
    tol : float
        Corrector tolerance.
    h0, h_min, h_max : float
        Initial, minimum and maximum step in arclength of (u, lam).
    max_steps : int
        Maximum number of accepted plus rejected steps.
    max_iter : int
        Corrector iterations before a step is rejected.
    target_iter : int
        Corrector iterations the step control aims at.
    min_cos : float
        Minimum cosine between successive tangents; a sharper turn rejects
        the step (unless the step is already at ``h_min``).
    progress : callable, optional
        Called with lam after every accepted point.
    max_halvings : int
        Trial steps of the corrector's line search (the full step, then each
        halving) before the step is rejected.
    step_limit : callable, optional
        ``step_limit(u, lam)`` at every accepted point: the largest next step
        (at least ``h_min``), for a residual that is smooth only up to known
        events ahead (the harmonic balance of a piecewise-linear law limits the
        step to a fraction of the distance to the next grazing).
    t0 : ndarray, shape (n + 1,), optional
        A direction the first tangent must not oppose (to resume a path in its
        direction of travel); default: towards the end of ``span`` in lam.
    stop : callable, optional
        ``stop(path)`` after every accepted point: a string stops the path
        there (status 4, the string appended to the message), None goes on
        (:mod:`driveline.folds` stops at a number of cusps, or to renew the
        normalisation of its null vector).
    end_halvings : int
        Trial steps of the line search of the Newton solve that lands on the
        end of ``span`` (lam fixed there).

    Returns
    -------
    ContinuationPath
        The path: its points, tangents, steps and how it ended.
    """
    lo, hi = span
    direction = 1.0 if hi > lo else -1.0
    if not (h_min > 0 and h0 >= h_min and h_max >= h0):
        _v.fail("the step limits", "0 < h_min <= h0 <= h_max", dict(h_min=h_min, h0=h0, h_max=h_max))
    path = ContinuationPath()
    u, lam = np.asarray(u0, dtype=float), float(lam0)
    r, Ju, Jl = fun(u, lam)
    path.nfev += 1
    n = u.size
    if t0 is None:
        prev = np.zeros(n + 1)
        prev[n] = direction
    else:
        prev = np.asarray(t0, dtype=float)
        if prev.shape != (n + 1,) or not np.all(np.isfinite(prev)) or not np.any(prev):
            _v.fail("t0", f"a finite, nonzero direction of n + 1 = {n + 1} numbers", prev.shape)
    t = tangent(Ju, Jl, prev)
    # the direction of travel: the sign of the bordered determinant (the tangents' agreement alone
    # reversed the path at turns sharp within one step, as at the grazings of a piecewise-linear law)
    orient = orientation(Ju, Jl, t)
    path.u.append(u.copy())
    path.lam.append(lam)
    path.iters.append(0)
    path.tangents.append(t)
    h = h0
    end = hi
    for _ in range(max_steps):
        pred = np.concatenate([u, [lam]]) + h * t
        res = correct(fun, pred, t, tol, max_iter, max_halvings)
        path.iterations += res.iterations
        path.nfev += res.nfev
        ok = res.success
        if ok:
            v = res.x
            # the corrector's last Jacobian is the one at the accepted point
            JG = res.jacobian
            t_new = tangent(JG[:n, :n], JG[:n, n], t)
            o_new = orientation(JG[:n, :n], JG[:n, n], t_new)
            t_new, orient = travel(t, t_new, orient, o_new)
            if t_new @ t < min_cos and h > h_min:
                # a sharp turn: retry shorter, down to h_min, where a genuine
                # corner of the branch (the AFT residual is only piecewise
                # smooth for a kinked force) is accepted
                path.rejected += 1
                h = max(0.5 * h, h_min)
                continue
        if not ok:
            path.rejected += 1
            h *= 0.5
            if h < h_min:
                path.status = STEP_MIN
                path.message = (f"{MESSAGES[STEP_MIN]} = {h_min:g} at lam = {lam:.6g}: "
                                f"the corrector did not converge ({res.message})")
                return path
            continue
        lam_new = float(v[n])
        # the end of the range: land on it exactly with lam fixed
        if (lam_new - end) * direction >= 0:
            frac = (end - lam) / (lam_new - lam) if lam_new != lam else 1.0
            guess = u + frac * (v[:n] - u)
            fin = newton(lambda w, jac=True: fun(w, end, jac)[:2], guess, tol, max_iter, end_halvings)
            path.iterations += fin.iterations
            path.nfev += fin.nfev
            if fin.success:
                path.u.append(fin.x)
                path.lam.append(float(end))
                path.iters.append(fin.iterations)
                path.tangents.append(tangent(fin.jacobian, fun(fin.x, end)[2], t))
                path.reached_end = True
                path.status = END
                path.message = MESSAGES[END]
                if progress is not None:
                    progress(float(end))
                return path
            h *= 0.5
            path.rejected += 1
            if h < h_min:
                path.status = STEP_MIN
                path.message = f"{MESSAGES[STEP_MIN]} = {h_min:g} while landing on the end lam = {end:g}"
                return path
            continue
        if (lam_new - lo) * direction < 0:
            path.u.append(v[:n].copy())
            path.lam.append(lam_new)
            path.iters.append(res.iterations)
            path.tangents.append(t_new)
            path.status = TURNED_BACK
            path.message = f"{MESSAGES[TURNED_BACK]} lam = {lo:g}"
            return path
        if np.sign(t_new[n]) != np.sign(t[n]) and t[n] != 0:
            path.folds.append(lam_new)
        u, lam, t = v[:n].copy(), lam_new, t_new
        path.u.append(u.copy())
        path.lam.append(lam)
        path.iters.append(res.iterations)
        path.tangents.append(t)
        if progress is not None:
            progress(lam)
        why = stop(path) if stop is not None else None
        if why is not None:
            path.status = STOPPED
            path.message = f"{MESSAGES[STOPPED]} at lam = {lam:.6g}: {why}"
            return path
        factor = math.sqrt(target_iter / max(res.iterations, 1))
        h = float(np.clip(h * np.clip(factor, 0.5, 2.0), h_min, h_max))
        if step_limit is not None:
            h = float(np.clip(step_limit(u, lam), h_min, h))
    path.status = MAX_STEPS
    path.message = f"{MESSAGES[MAX_STEPS]} ({max_steps}) at lam = {lam:.6g}"
    return path
