"""Frequency sweeps by harmonic balance: pseudo-arclength continuation or natural stepping.

:func:`sweep` covers a range of omega_bar with one discretisation
(:class:`~driveline.hbm.discretisation.HarmonicBalance`), by pseudo-arclength
continuation (:mod:`driveline.continuation`: folds passed) or by natural
stepping (fixed steps, each point from the previous one); it returns an
:class:`HBMSweep`, whose branch can be solved at any frequency on every sheet
(:meth:`~driveline.hbm.sweeps.HBMSweep.at`) and whose folds can be located (:func:`locate_folds`).
Every setting of a sweep is one frozen :class:`SweepSettings`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Callable

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from .. import _stability, response
from .. import _validate as _v
from .._newton import MAX_HALVINGS
from ..continuation import MAX_STEPS, STEP_MIN, TURNED_BACK, MarginStep, locate_fold, pseudo_arclength, tangent
from ..response import Failure, SweepStatus
from ..system import MechanicalSystem
from .discretisation import AFT, HarmonicBalance, check_harmonics, default_n_time
from .solution import HBMResult, _result, accepted, check_omega_bar, newton_at, solve, stability

__all__ = ["HBMSweep", "SweepSettings", "sweep", "SWEEP_STATUS", "AUTO_N_TIME", "tangents", "locate_folds", "path_point",
           "unstable_counts", "stability_changes", "GrazingStep", "stability_along"]

#: HBMSweep.status: what each value means (:class:`driveline.response.SweepStatus`)
SWEEP_STATUS = {
    SweepStatus.COMPLETE: "reached the end of the range; every point converged from its neighbour",
    SweepStatus.WITH_FAILURES: "reached the end of the range, with failed points skipped or restarts (see failures)",
    SweepStatus.STEP_MIN: "stopped: the continuation step fell below h_min",
    SweepStatus.MAX_STEPS: "stopped: the maximum number of continuation steps was reached",
    SweepStatus.TURNED_BACK: "stopped: the branch turned back and left the range through its start",
    SweepStatus.START_FAILED: "stopped: the start point did not converge",
    SweepStatus.STOPPED: "stopped at the first point that did not converge (stop_on_failure)",
}

#: the factors on :func:`~driveline.hbm.discretisation.default_n_time` that a sweep with ``n_time=None`` tries in turn
AUTO_N_TIME = (1, 2, 4)

#: continuation status -> sweep status
_FROM_PATH = {STEP_MIN: SweepStatus.STEP_MIN, MAX_STEPS: SweepStatus.MAX_STEPS, TURNED_BACK: SweepStatus.TURNED_BACK}


@dataclass
class HBMSweep:
    """A frequency sweep by harmonic balance (see :func:`sweep`).

    Attributes
    ----------
    points : list of HBMResult
        Accepted solutions in the order of the path (omega_bar may turn back at folds).
    success : bool
        ``status == 0``.
    status : SweepStatus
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
        Every setting used (the fields of :class:`SweepSettings`), and what
        the sweep measured: ``grid_points`` (natural stepping),
        ``hill_evaluations``, ``n_time_tried`` (the samples of each attempt).
    failures : list of Failure
        Every point that did not converge, in the order met (for a
        continuation failure, ``status`` is the sweep status 2-4 above).
    segments : list of int
        For each point, the stretch of the path it belongs to: a restart or a
        skipped point starts a new one (plots and comparisons never join
        across segments).
    """

    points: list[HBMResult]
    success: bool
    status: SweepStatus
    message: str
    folds: list[float] = field(default_factory=list)
    settings: dict[str, Any] = field(default_factory=dict)
    failures: list[Failure] = field(default_factory=list)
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
        w = check_omega_bar(omega_bar)
        tol = self.settings.get("tol", 1e-10) if tol is None else tol
        pts = self.points
        # the pairs that bracket w, found over the path's arrays at once (in the path's order)
        ws = np.fromiter((q.omega_bar for q in pts), dtype=float, count=len(pts))
        segs = np.asarray(self.segments if self.segments else np.zeros(len(pts)))
        out: list[HBMResult] = [pts[i] for i in np.flatnonzero(ws == w)]
        lo, hi = np.minimum(ws[:-1], ws[1:]), np.maximum(ws[:-1], ws[1:])
        for i in np.flatnonzero((segs[1:] == segs[:-1]) & (lo < w) & (w < hi)):
            a, b = pts[i], pts[i + 1]
            s = (w - a.omega_bar) / (b.omega_bar - a.omega_bar)
            guess = (1 - s) * a.coefficients + s * b.coefficients
            nres = newton_at(a.hb, w, guess, tol, max_iter, max_halvings=self.settings.get("max_halvings", MAX_HALVINGS))
            if nres.success:
                out.append(_result(a.hb, nres.x, w, nres, a.stable is not None))
        return out


@dataclass(frozen=True)
class SweepSettings:
    """Every setting of one harmonic balance sweep (see :func:`sweep` for their meaning).

    Parameters
    ----------
    omega_bar : tuple[float, float]
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    direction : str
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    harmonics : int
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    nu : int
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    n_time : int
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    method : str
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    step : float
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    tol : float
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    max_iter : int
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    stability : str
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    max_steps : int
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    h_min : float
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    h_max : float
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    restart : bool
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    stop_on_failure : bool
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    aft : str
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    max_halvings : int
        As the argument of that name of :func:`~driveline.hbm.sweeps.sweep`.
    """

    omega_bar: tuple[float, float]
    direction: str
    harmonics: int
    nu: int
    n_time: int
    method: str
    step: float
    tol: float
    max_iter: int
    stability: str
    max_steps: int
    h_min: float
    h_max: float
    restart: bool
    stop_on_failure: bool
    aft: str = "auto"
    max_halvings: int = MAX_HALVINGS

    @property
    def start(self) -> float:
        return self.omega_bar[0] if self.direction == "up" else self.omega_bar[1]

    @property
    def end(self) -> float:
        return self.omega_bar[1] if self.direction == "up" else self.omega_bar[0]

    def record(self) -> dict[str, Any]:
        """The settings as the sweep's ``settings`` dict."""
        d = asdict(self)
        d["omega_bar"] = tuple(self.omega_bar)
        return d

    def point_record(self) -> dict[str, Any]:
        """What each point after the first is solved with, as its ``settings`` dict (the first is a fresh
        :func:`~driveline.hbm.solve`, which records its own)."""
        return {"tol": self.tol, "max_iter": self.max_iter, "max_halvings": self.max_halvings}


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
    max_steps: int = 20000,
    h_min: float | None = None,
    h_max: float | None = None,
    restart: bool = False,
    stop_on_failure: bool = False,
    progress: Callable[[float], None] | None = None,
    aft: str = "auto",
    guess: NDArray | HBMResult | None = None,
    max_halvings: int = MAX_HALVINGS,
) -> HBMSweep:
    """Frequency sweep of the periodic response by harmonic balance.

    Parameters
    ----------
    system : MechanicalSystem
    omega_bar : (float, float)
        The range ``(low, high)``, 0 < low < high.
    harmonics, nu
        As in :func:`~driveline.hbm.solve`.
    n_time : int, optional
        AFT samples per period. Default: :func:`~driveline.hbm.discretisation.default_n_time`, doubled and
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
        Newton tolerance on ``||R||/||F||`` and iterations per point. The first point is a fresh
        :func:`~driveline.hbm.solve` (its 40 iterations and, failing that, its homotopy; a point's
        ``settings`` record what it was solved with).
    stability : bool or {"auto", "adaptive", "every"}
        Hill stability of every point. ``"adaptive"``: the exponents are
        evaluated wherever the stability could change (see
        :func:`~driveline.hbm.stability_along`; every change is located at the branch's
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
        defaults to 10 * step, ``h_min`` to 1e-6 for the sampled AFT and 1e-10
        for the exact projection (whose steps shrink to the distance of each
        grazing they pass, :class:`GrazingStep`).
    restart : bool
        On a failure, try a fresh :func:`~driveline.hbm.solve` (linearised
        guess, then the amplitude homotopy) a step further on, up to 20
        steps, and continue from the first success; the skipped range is
        listed in ``failures`` (status 1). Without it (default) the arclength
        sweep stops (status 2-4) and natural stepping keeps the last
        converged guess.
    stop_on_failure : bool
        Natural stepping: stop at the first point that does not converge (status 6).
    progress : callable, optional
        Called with the current omega_bar after every accepted point.
    aft : {"auto", "sampled", "exact"}
        How the nonlinear force reaches the frequency domain
        (:class:`~driveline.hbm.discretisation.HarmonicBalance`): by default exactly for piecewise-linear
        laws (no sampling: ``n_time`` then only sets the samples of the
        tables, and is not doubled), by the sampled AFT otherwise.
    guess : ndarray or HBMResult, optional
        Coefficients to start the first point from (as :func:`~driveline.hbm.solve`'s
        ``guess``; for example the truncated Fourier series of an exact orbit).
        Default: the linearised solution, then the amplitude homotopy.
    max_halvings : int
        The most trial steps of the line search of every Newton iteration of
        the sweep (the full step, then each halving; Armijo): at every point
        of natural stepping, the start, a restart, the landing on the range's
        end, :meth:`~driveline.hbm.sweeps.HBMSweep.at`, and the sampled AFT's arclength corrector;
        default 30. The exact projection's corrector takes at most 4. The
        paper states no line search, and the verdicts of Tables 3 and 4 at
        N = 6 depend on this limit (the design page).

    Returns
    -------
    HBMSweep
    """
    method = _v.choice("method", method, ("arclength", "natural"))
    mode = _v.choice("stability", {True: "auto", False: "none"}.get(stability, stability),
                     ("auto", "adaptive", "every", "none"))
    if mode == "auto":
        mode = "every" if _kinked(system) else "adaptive"
    try:
        lo, hi = (float(v) for v in omega_bar)
    except (TypeError, ValueError):
        _v.fail("omega_bar", "a pair (low, high)", omega_bar)
    for w in (lo, hi):
        check_omega_bar(w)
    if not lo < hi:
        _v.fail("omega_bar", "a range (low, high) with low < high", (lo, hi),
                "pass direction='down' to sweep downwards")
    N = check_harmonics(harmonics)
    nu = _v.integer("nu", nu, 1, hint="pass nu=1 for period-1 responses, 2 for period-2, ...")
    step = _v.real("step", 0.005 if step is None else step, positive=True)
    cfg = SweepSettings(
        omega_bar=(lo, hi), direction=_v.choice("direction", direction, ("up", "down")), harmonics=N, nu=nu,
        n_time=default_n_time(N) if n_time is None else n_time, method=method, step=step,
        tol=_v.real("tol", tol, positive=True),
        max_iter=_v.integer("max_iter", max_iter, 1, hint="pass the Newton iterations per point"),
        stability=mode, max_steps=_v.integer("max_steps", max_steps, 1),
        h_min=math.nan if h_min is None else _v.real("h_min", h_min, positive=True),
        h_max=10 * step if h_max is None else _v.real("h_max", h_max, positive=True), restart=bool(restart),
        stop_on_failure=bool(stop_on_failure), aft=_v.choice("aft", aft, AFT),
        max_halvings=_v.integer("max_halvings", max_halvings, 1,
                                hint="pass the line search's trial steps per Newton iteration (1: the full step only)"))
    hb0 = HarmonicBalance(system, N, nu, cfg.n_time, cfg.aft)
    cfg = replace(cfg, aft=hb0.aft, h_min=cfg.h_min if h_min is not None else (1e-10 if hb0.aft == "exact" else 1e-6))
    if n_time is not None or hb0.aft == "exact":
        return _sweep_once(hb0, cfg, progress, guess)
    # the default samples, doubled (twice at most) while the path does not reach the end of
    # the range: coarse sampling of a sharp force can put corners into the branch
    tried = []
    for factor in AUTO_N_TIME:
        c = replace(cfg, n_time=factor * cfg.n_time // AUTO_N_TIME[0])
        out = _sweep_once(hb0 if factor == AUTO_N_TIME[0] else HarmonicBalance(system, N, nu, c.n_time, c.aft), c,
                          progress, guess)
        tried.append({"n_time": c.n_time, "status": int(out.status)})
        if out.status in (SweepStatus.COMPLETE, SweepStatus.WITH_FAILURES):
            break
    out.settings["n_time_tried"] = tried
    return out


def _sweep_once(hb: HarmonicBalance, cfg: SweepSettings, progress, guess=None) -> HBMSweep:
    """One sweep at the samples of ``hb`` (see :func:`sweep`)."""
    settings = cfg.record()
    first = solve(hb.system, cfg.start, tol=cfg.tol, stability=False, hb=hb, guess=guess,
                  max_halvings=cfg.max_halvings)
    if not first.success:
        return HBMSweep([], False, SweepStatus.START_FAILED,
                        f"{SWEEP_STATUS[SweepStatus.START_FAILED]} (omega_bar = {cfg.start}): {first.message}",
                        settings=settings, system=hb.system,
                        failures=[Failure(cfg.start, first.status, first.message, first.residual)])
    out = (_natural(hb, first, cfg, settings, progress) if cfg.method == "natural"
           else _arclength(hb, first, cfg, settings, progress))
    if cfg.stability != "none" and out.points:
        settings["hill_evaluations"] = stability_along(out.points, out.segments, cfg.stability)
    return out


class GrazingStep(MarginStep):
    """The step limit of a continuation of the exact projection: a fraction of the distance to the next
    grazing along the path (:class:`driveline.continuation.MarginStep` of two margins).

    The residual of a piecewise-linear law is smooth between grazings (a
    crossing pair born or dying) and only Hölder-continuous in its Jacobian at
    them, so Newton's corrector converges only within about the distance to
    the grazing. The margins are the distances of the extrema of each
    element's deflection to the breakpoints (``min_depth``, ``near_miss`` of
    the projection, relative to the deflection's amplitude).

    Parameters
    ----------
    hb : HarmonicBalance
        The discretisation of the exact projection.
    fraction : float
        The share of the predicted distance to the next grazing a step may take.
    floor : float
        The distance (relative measure) within which a grazing counts as reached.
    """

    def __init__(self, hb: HarmonicBalance, fraction: float = 0.9, floor: float = 1e-7) -> None:
        self.hb = hb
        super().__init__(self._margins, fraction, floor)

    def _margins(self, u: NDArray, lam: float) -> NDArray:
        g = self.hb.grazing(u * self.hb.scale)
        return np.array([g["min_depth"], g["near_miss"]])


def _arclength(hb: HarmonicBalance, first: HBMResult, cfg: SweepSettings, settings: dict[str, Any],
               progress) -> HBMSweep:
    fun = hb.scaled()
    w1 = cfg.end
    sign = 1.0 if w1 > cfg.start else -1.0
    point_settings = cfg.point_record()
    pts: list[HBMResult] = []
    failures: list[Failure] = []
    folds: list[float] = []
    segments: list[int] = []
    start, w_start = first, cfg.start
    # each point's result is built as the path accepts it, while the residual's last projection is the
    # one there (HarmonicBalance._projection: computed once); the path's ends after it
    built: dict[int, HBMResult] = {}

    def collect(path: Any) -> None:
        i = len(path.u) - 1
        built[i] = accepted(hb, path.u[i], path.lam[i], path.iters[i], point_settings)
        return None

    while True:
        built.clear()
        path = pseudo_arclength(
            fun, start.coefficients.ravel() / hb.scale, w_start, (w_start, w1), tol=cfg.tol, h0=cfg.step,
            h_min=cfg.h_min, h_max=cfg.h_max, max_steps=cfg.max_steps, max_iter=cfg.max_iter, target_iter=4,
            progress=progress, stop=collect, end_halvings=cfg.max_halvings,
            max_halvings=min(4, cfg.max_halvings) if hb.aft == "exact" else cfg.max_halvings,
            **(dict(step_limit=GrazingStep(hb)) if hb.aft == "exact" else {}),
        )
        folds += path.folds
        pts += [built[i] if i in built else accepted(hb, u, lam, it, point_settings)
                for i, (u, lam, it) in enumerate(zip(path.u, path.lam, path.iters))]
        segments += [segments[-1] + 1 if segments else 0] * len(path.u)
        if path.reached_end or not cfg.restart or path.status == TURNED_BACK:
            break
        w_fail = path.lam[-1]
        failures.append(Failure(float(w_fail), _FROM_PATH[path.status], path.message))
        start = None
        for k in range(1, 21):
            w_try = w_fail + sign * k * cfg.step
            if (w_try - w1) * sign > 0:
                break
            r = solve(hb.system, w_try, guess=pts[-1], tol=cfg.tol, stability=False, hb=hb,
                      max_halvings=cfg.max_halvings)
            if r.success:
                start, w_start = r, w_try
                break
            failures.append(Failure(float(w_try), r.status, r.message, r.residual))
        if start is None:
            break
    if path.reached_end:
        status = SweepStatus.WITH_FAILURES if failures else SweepStatus.COMPLETE
        message = SWEEP_STATUS[status] + (
            f": {len(failures)} failed attempts between omega_bar = {failures[0].omega_bar:.4g} and "
            f"{failures[-1].omega_bar:.4g}" if failures else "")
    else:
        status = _FROM_PATH[path.status]
        message = (f"{SWEEP_STATUS[status]}: {path.message}" if status == SweepStatus.STEP_MIN
                   else f"{SWEEP_STATUS[status]} (at omega_bar = {path.lam[-1]:.6g})")
    return HBMSweep(pts, status == 0, status, message, folds=folds, settings=settings,
                    failures=failures, segments=segments, system=hb.system)


def _natural(hb: HarmonicBalance, first: HBMResult, cfg: SweepSettings, settings: dict[str, Any],
             progress) -> HBMSweep:
    w0, w1, step = cfg.start, cfg.end, cfg.step
    n = int(math.floor(abs(w1 - w0) / step + 1e-9))
    grid = w0 + np.sign(w1 - w0) * step * np.arange(n + 1)
    if abs(grid[-1] - w1) > 1e-12:
        grid = np.append(grid, w1)
    settings["grid_points"] = len(grid)
    point_settings = cfg.point_record()
    pts = [first]
    segments = [0]
    failures: list[Failure] = []
    last = first
    stopped = False
    for w in grid[1:]:
        w = float(w)
        nres = newton_at(hb, w, last.coefficients, cfg.tol, cfg.max_iter, max_halvings=cfg.max_halvings)
        got = None
        if nres.success:
            got = _result(hb, nres.x, w, nres, False, settings=point_settings)
        elif cfg.restart:
            fresh = solve(hb.system, w, tol=cfg.tol, stability=False, hb=hb, max_halvings=cfg.max_halvings)
            if fresh.success:
                failures.append(Failure(w, nres.status, "from the previous point: " + nres.message
                                        + "; recovered by a fresh solve", nres.residual, recovered=True))
                got = fresh
        if got is not None:
            last = got
            pts.append(last)
            segments.append(len(failures))
            if progress is not None:
                progress(w)
            continue
        failures.append(Failure(w, nres.status, nres.message, nres.residual))
        if cfg.stop_on_failure:
            stopped = True
            break
    if stopped:
        status = SweepStatus.STOPPED
        message = (f"{SWEEP_STATUS[status]}: omega_bar = {failures[-1].omega_bar:.6g} "
                   f"({failures[-1].message})")
    else:
        status = SweepStatus.WITH_FAILURES if failures else SweepStatus.COMPLETE
        missing = len(grid) - len(pts)
        message = SWEEP_STATUS[status] + (f": {missing} of {len(grid)} points missing, {len(failures)} "
                                          f"failures from the previous point, {len(failures) - missing} of "
                                          "them recovered by a fresh solve" if failures else "")
    return HBMSweep(pts, status == 0, status, message, settings=settings, failures=failures,
                    segments=segments, system=hb.system)


# --------------------------------------------------------------------------
# stability along a branch
# --------------------------------------------------------------------------
def _kinked(system: MechanicalSystem) -> bool:
    """True when a law of the system is kinked (its slope jumps, or switches over less than
    1/1000 of its clearance: :attr:`ForceLaw.kinked`)."""
    return any(e.law.kinked for e in system.elements)


def _margins(out: HBMResult) -> NDArray[np.float64]:
    """The real parts of the exponents per unit of the fundamental, largest first (all < TOL: stable)."""
    return np.sort(out.exponents.real)[::-1] / out.hb.Omega(out.omega_bar)


def stability_along(pts: list[HBMResult], segments: list[int], mode: str = "adaptive", max_skip: int = 8,
                    safety: float = 4.0) -> int:
    """Hill stability of every point of a branch; returns how many points were evaluated.

    ``mode="every"`` evaluates Hill's exponents at every point. ``"adaptive"``
    evaluates them at the ends of every segment and, in between, skips points
    only while every exponent's real part per unit of Omega (the k-th largest
    set against the k-th largest of the last evaluation, a pairing that moves
    no faster than the exponents do) is so far from 0 that, changing
    ``safety`` times faster than it did between the last two evaluations, it
    could not reach 0 within the skip (at most ``max_skip`` points). Each
    exponent, not only the largest: a fold's real multiplier rises from near
    0 to 1 within a few points while a slowly decaying pair, constant along
    the branch, holds the largest real part (on the paper's driveline a fold
    pair 0.0007 apart at N = 8, eps2 = 1e-7 m, was skipped whole by the
    largest alone). When two evaluated points disagree,
    every point between them is evaluated, so a change of stability is located
    at the resolution of the branch's points. A skipped point gets the verdict
    of its evaluated neighbours (which agree) and no ``exponents``.

    Parameters
    ----------
    pts : list[HBMResult]
        The branch's points.
    segments : list[int]
        The segment of each point (no interpolation across a restart).
    mode : str, optional
        ``"adaptive"`` (skip points between equal verdicts, bisect changes) or ``"all"``; default
        ``'adaptive'``.
    max_skip : int, optional
        The most points skipped between two evaluations; default ``8``.
    safety : float, optional
        How far from 1 the multipliers must stay for a skip; default ``4.0``.

    Returns
    -------
    int
        How many points were evaluated (the others inherit the verdict of their neighbours).
    """
    n = len(pts)
    if mode == "every":
        for q in pts:
            stability(q)
        return n
    done: set[int] = set()

    def evaluate(i: int) -> None:
        if i not in done:
            stability(pts[i])
            done.add(i)

    starts = [i for i in range(n) if i == 0 or segments[i] != segments[i - 1]]
    ends = starts[1:] + [n]
    for a, b in zip(starts, ends):
        evaluate(a)
        evaluate(b - 1)
        i, prev = a, None
        while i < b - 1:
            m = _margins(pts[i])
            mp = _margins(pts[prev]) if prev is not None else None
            if mp is None or mp.size != m.size:
                skip = 1
            else:
                rate = np.abs(m - mp) / (i - prev)
                with np.errstate(invalid="ignore"):   # an infinite real part (a multiplier of 0) never limits
                    room = np.abs(m - _stability.TOL) / (safety * rate + 1e-300)
                room = room[np.isfinite(room)]
                skip = int(np.clip(np.min(room) if room.size else max_skip, 1, max_skip))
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


# --------------------------------------------------------------------------
# the branch's geometry: tangents and folds
# --------------------------------------------------------------------------
def path_point(q: HBMResult) -> NDArray[np.float64]:
    """A point of the branch in the continuation's unknowns: (scaled coefficients, omega_bar).

    Parameters
    ----------
    q : HBMResult
        A point of the branch.

    Returns
    -------
    ndarray
        A point of the branch in the continuation's unknowns: (scaled coefficients, omega_bar).
    """
    return np.concatenate([q.coefficients.ravel() / q.hb.scale, [q.omega_bar]])


def tangents(sw: HBMSweep) -> NDArray[np.float64]:
    """Unit tangents (scaled unknowns, omega_bar) of every point of a sweep, oriented along the path.

    Parameters
    ----------
    sw : HBMSweep
        An HBM sweep (a branch).

    Returns
    -------
    ndarray
        Unit tangents (scaled unknowns, omega_bar) of every point of a sweep, oriented along the path.
    """
    out = np.empty((len(sw.points), sw.points[0].hb.size + 1))
    fun = sw.points[0].hb.scaled()
    segs = sw.segments or [0] * len(sw.points)
    for i, q in enumerate(sw.points):
        nb = i + 1 if i + 1 < len(sw.points) and segs[i + 1] == segs[i] else i - 1
        sec = path_point(sw.points[nb]) - path_point(q)
        sec = sec if nb > i else -sec
        _, Ju, Jl = fun(path_point(q)[:-1], q.omega_bar)
        out[i] = tangent(Ju, Jl, sec / (np.linalg.norm(sec) or 1.0))
    return out


def locate_folds(sw: HBMSweep, tol: float = 1e-12, max_bisections: int = 60) -> pd.DataFrame:
    """Every fold of the branch, located between the two points around it
    (:func:`driveline.continuation.locate_fold`).

    A fold lies between consecutive points (of one segment) whose tangents'
    omega_bar components differ in sign. Columns: ``omega_bar`` of the fold,
    ``index`` of the point before it, ``segment``, ``bracket`` (the final
    width in omega_bar), ``kind`` ("upper": the branch turns back to lower
    omega_bar, "lower": to higher), and the sweep-table statistics of the
    solution at the fold.

    Parameters
    ----------
    sw : HBMSweep
        An HBM sweep (a branch).
    tol : float, optional
        The tolerance of the fold's location; default ``1e-12``.
    max_bisections : int, optional
        The most bisections per fold; default ``60``.

    Returns
    -------
    DataFrame
        Every fold of the branch, located between the two points around it
        (:func:`driveline.continuation.locate_fold`).
    """
    if len(sw.points) < 2:
        return pd.DataFrame(columns=["omega_bar", "index", "segment", "bracket", "kind"])
    T = tangents(sw)
    hb = sw.points[0].hb
    fun = hb.scaled()
    segs = sw.segments or [0] * len(sw.points)
    rows = []
    for i in range(len(sw.points) - 1):
        if segs[i] != segs[i + 1] or np.sign(T[i, -1]) == np.sign(T[i + 1, -1]) or T[i, -1] == 0:
            continue
        best, bracket, _ = locate_fold(fun, path_point(sw.points[i]), T[i], path_point(sw.points[i + 1]), tol, max_bisections)
        z = best[:-1] * hb.scale
        q = HBMResult(hb=hb, coefficients=z.reshape(hb.ndof, hb.nc), omega_bar=float(best[-1]),
                      success=True, status=response.Status.CONVERGED, message="fold")
        st = q.stats()
        rows.append({"omega_bar": float(best[-1]), "index": i, "segment": segs[i], "bracket": bracket,
                     "kind": "upper" if T[i, -1] > 0 else "lower",
                     **{k: v for k, v in st.items() if k != "regime"}, "regime": st.get("regime", "")})
    return pd.DataFrame(rows)


def unstable_counts(sw: HBMSweep) -> NDArray[np.int64]:
    """The number of unstable Floquet multipliers (Hill) at every point of a sweep, evaluating Hill's
    stability where a point has none yet (so a change inside an unstable stretch shows too).

    Parameters
    ----------
    sw : HBMSweep
        A sweep (its points gain their multipliers where they had none).

    Returns
    -------
    ndarray of int
        The count at every point, in the sweep's order.
    """
    out = np.empty(len(sw.points), dtype=np.int64)
    for i, q in enumerate(sw.points):
        if q.multipliers is None:
            stability(q)
        out[i] = q.unstable_multipliers
    return out


def stability_changes(sw: HBMSweep, tol: float = 1e-8, max_bisections: int = 40) -> pd.DataFrame:
    """Every change of the number of unstable multipliers along a branch, located and classified at the
    crossing.

    Between consecutive points (of one segment) whose counts differ, the
    crossing is bisected along the branch (:func:`driveline.continuation.locate_change`
    on the count of unstable Hill multipliers); at the located point the
    multiplier nearest the unit circle is the one that crossed: near +1 a fold
    (saddle-node), near -1 a period doubling, else a Neimark-Sacker
    bifurcation (a complex pair). Changes inside unstable stretches (1 -> 2)
    are found as well as changes of stability.

    Parameters
    ----------
    sw : HBMSweep
        A sweep with its system (``sw.system``).
    tol : float
        The bisection's width in arclength at which it stops.
    max_bisections : int
        Bisections at most per change.

    Returns
    -------
    DataFrame
        ``omega_bar``, ``index`` (the point before), ``unstable_before``,
        ``unstable_after``, ``multiplier_abs``, ``multiplier_arg_rad``,
        ``kind``, ``bracket`` (the final width in omega_bar).
    """
    from ..continuation import locate_change

    cols = ["omega_bar", "index", "unstable_before", "unstable_after", "multiplier_abs", "multiplier_arg_rad",
            "kind", "bracket"]
    if len(sw.points) < 2:
        return pd.DataFrame(columns=cols)
    counts = unstable_counts(sw)
    hb = sw.points[0].hb
    fun = hb.scaled()
    segs = sw.segments or [0] * len(sw.points)
    T = tangents(sw)

    def result_at(v: NDArray) -> HBMResult:
        q = HBMResult(hb=hb, coefficients=(v[:-1] * hb.scale).reshape(hb.ndof, hb.nc), omega_bar=float(v[-1]),
                      success=True, status=response.Status.CONVERGED, message="on the branch")
        return stability(q)

    def count(v: NDArray, _=None) -> int:
        return int(result_at(v).unstable_multipliers)

    rows = []
    for i in range(len(sw.points) - 1):
        if segs[i] != segs[i + 1] or counts[i] == counts[i + 1]:
            continue
        a, b = path_point(sw.points[i]), path_point(sw.points[i + 1])
        before, after, _, bracket, _ = locate_change(fun, a, T[i], b, count, tol, max_bisections)
        m = _stability.crossed_multiplier(result_at(before).multipliers, result_at(after).multipliers)
        kind = _stability.crossing_kind(m)
        rows.append({"omega_bar": float(0.5 * (before[-1] + after[-1])), "index": i,
                     "unstable_before": int(counts[i]), "unstable_after": int(counts[i + 1]),
                     "multiplier_abs": float(abs(m)), "multiplier_arg_rad": float(np.angle(m)), "kind": kind,
                     "bracket": bracket})
    return pd.DataFrame(rows, columns=cols)
