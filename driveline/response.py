"""Any periodic solution, of any system, as time histories, statistics, regimes and tables.

Every solver (harmonic balance, time integration, the exact event-driven
solver) returns solutions that provide the small :class:`PeriodicSolution`
protocol: the system, the frequency, equally spaced samples of one period of
the state, and refined extremes of any combination of the coordinates. The
system names its outputs (:class:`driveline.system.Output`); this module turns
both into

* :func:`time_history`: ``t`` and every output over one period;
* :func:`stats`: the sweep-table columns ``<stem>_<statistic>`` of every
  output, and the impact ``regime`` of the system's clearance element;
* :func:`row` and :func:`frame`: one row per solution, and the sweep table,
  with the unit of every column in ``DataFrame.attrs["units"]``;
* :func:`harmonics_of_samples`: amplitudes and phases in the harmonic
  balance's convention.

So a sweep table reads the same for the driveline, a clearance oscillator, a
Duffing oscillator or a linear system, whichever solver made it.
"""

from __future__ import annotations

from typing import Any, Iterable, Protocol

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from . import _validate as _v

__all__ = [
    "REGIMES",
    "POINT_SWEEP_STATUS",
    "PointSweep",
    "PeriodicSolution",
    "classify_regime",
    "columns",
    "units",
    "time_history",
    "stats",
    "row",
    "frame",
    "harmonics_of_samples",
]

#: the impact regimes, from mildest to worst
REGIMES = ("no-impact", "single-sided", "double-sided")

#: columns every row carries after the output statistics
FLAG_COLUMNS = ("converged", "stable", "iterations", "residual")


class PeriodicSolution(Protocol):
    """What the response module needs of a solution."""

    system: Any
    omega_bar: float
    success: bool

    def samples(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(t, X, V)``: equally spaced times of one response period [s] (endpoint
        excluded) and the coordinates and velocities there, shape (ndof, m)."""
        ...

    def extremes(self, combination: NDArray[np.float64], samples: tuple | None = None) -> tuple[float, float]:
        """(min, max) of ``combination . x(t)`` over the period, refined between samples
        (``samples``: the solution's own :meth:`samples`, passed to save evaluating them again)."""
        ...


def classify_regime(w_min: float, w_max: float, half_gap: float) -> str:
    """Impact regime of a clearance from the extremes of its deflection over a period.

    Parameters
    ----------
    w_min, w_max : float
        Extremes of the deflection over one period (for the driveline, rho_u) [m].
    half_gap : float
        Half the clearance, b/2 [m].

    Returns
    -------
    str
        ``"double-sided"`` if the deflection reaches the back flank (w_min <=
        -b/2); ``"single-sided"`` if it leaves the driving flank (w_min < b/2)
        while still reaching it (w_max >= b/2); ``"no-impact"`` otherwise (the
        teeth stay in contact, or never touch).
    """
    h = half_gap
    if w_min <= -h:
        return "double-sided"
    if w_min < h <= w_max:
        return "single-sided"
    return "no-impact"


def _stat_columns(system) -> list[tuple[str, str, Any, str]]:
    """(column, statistic, output, unit) for every statistic of every output."""
    out = []
    for o in system.outputs:
        for s in ("max", "mean", "min", "rms"):
            if s in o.statistics:
                out.append((f"{o.column_stem}_{s}", s, o, o.unit))
    return out


def columns(system) -> list[str]:
    """The sweep-table columns of a system, in order."""
    cols = ["omega_bar"] + [c for c, *_ in _stat_columns(system)]
    if system.regime_element is not None:
        cols.append("regime")
    return cols + list(FLAG_COLUMNS)


def units(system) -> dict[str, str]:
    """The unit of every sweep-table column (``"-"`` for dimensionless ones)."""
    u = {"omega_bar": "-"}
    u.update({c: unit for c, _, _, unit in _stat_columns(system)})
    u.update(regime="-", converged="-", stable="-", iterations="-", residual="-")
    return {c: u[c] for c in columns(system)}


def _output_series(system, o, X: NDArray[np.float64]) -> NDArray[np.float64]:
    if o.combination is not None:
        return o.combination @ X
    e = system.elements[o.element]
    return e.stiffness * e.law.delta(e.direction @ X)


def time_history(solution: PeriodicSolution) -> pd.DataFrame:
    """One period of a solution: ``t`` [s] and every output of its system (their units)."""
    t, X, _ = solution.samples()
    system = solution.system
    data = {"t": t}
    for o in system.outputs:
        data[o.name] = _output_series(system, o, X)
    df = pd.DataFrame(data)
    df.attrs["units"] = {"t": "s", **{o.name: o.unit for o in system.outputs}}
    return df


def stats(solution: PeriodicSolution) -> dict[str, Any]:
    """The statistics of every output over one period, and the regime.

    ``max``/``min`` of a linear output are the solver's refined extremes; the
    extremes of an element force are the law at the refined extremes of the
    element's deflection (the laws are monotone, up to Model I's overshoot of
    0.14 k_g / sigma before contact); ``mean`` and ``rms`` come from the
    period's equally spaced samples.
    """
    system = solution.system
    smp = solution.samples()
    t, X, _ = smp
    out: dict[str, Any] = {}
    extremes: dict[int, tuple[float, float]] = {}

    def element_extremes(i: int) -> tuple[float, float]:
        if i not in extremes:
            extremes[i] = solution.extremes(system.elements[i].direction, smp)
        return extremes[i]

    for col, s, o, _ in _stat_columns(system):
        if o.element is not None:
            e = system.elements[o.element]
            lo, hi = element_extremes(o.element)
            F = e.stiffness * e.law.delta(np.array([lo, hi]))
            out[col] = float(F.max() if s == "max" else F.min())
        elif s in ("max", "min"):
            lo, hi = solution.extremes(o.combination, smp)
            out[col] = float(hi if s == "max" else lo)
        else:
            y = o.combination @ X
            out[col] = float(y.mean() if s == "mean" else np.sqrt(np.mean(y * y)))
    i = system.regime_element
    if i is not None:
        lo, hi = element_extremes(i)
        out["regime"] = classify_regime(lo, hi, system.elements[i].law.half_gap)
    return out


def row(solution: PeriodicSolution) -> dict[str, Any]:
    """One row of a sweep table: omega_bar, the statistics (if converged) and the flags."""
    r: dict[str, Any] = {"omega_bar": float(solution.omega_bar)}
    if solution.success:
        r.update(stats(solution))
    r.update(converged=bool(solution.success), stable=getattr(solution, "stable", None),
             iterations=getattr(solution, "iterations", None), residual=getattr(solution, "residual", None))
    return r


def frame(system, solutions: Iterable[PeriodicSolution], extra: dict[str, Any] | None = None) -> pd.DataFrame:
    """The sweep table of some solutions of one system (columns :func:`columns`, units in attrs).

    Parameters
    ----------
    system
        The system the solutions belong to (names the columns).
    solutions : iterable
        The solutions, one row each, in order.
    extra : dict, optional
        Further columns (name -> sequence of values, or a scalar), appended.
    """
    cols = columns(system)
    df = pd.DataFrame([row(s) for s in solutions], columns=cols)
    u = units(system)
    for k, v in (extra or {}).items():
        df[k] = v
        u[k] = "-"
    df.attrs["units"] = u
    return df


def harmonics_of_samples(x: ArrayLike, n_harmonics: int) -> tuple[NDArray, NDArray]:
    """Amplitudes and phases of the harmonics of one period of equally spaced samples.

    Exact-period sampling, no window. With ``x(t) = a_0 + sum a_k cos(k Omega t)
    + b_k sin(k Omega t)`` the amplitude is ``sqrt(a_k^2 + b_k^2)`` and the
    phase ``atan2(-b_k, a_k)`` (so that ``x = sum A_k cos(k Omega t + phi_k)``).

    Returns
    -------
    amplitude, phase : ndarray, shape (n_harmonics + 1,)
        Index 0 is the mean (amplitude |a_0|, phase 0 or pi by its sign).
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    n_harmonics = _v.integer("n_harmonics", n_harmonics, 0)
    if n < 2 * n_harmonics + 1:
        _v.fail("x", f"at least 2*n_harmonics+1 = {2 * n_harmonics + 1} samples", f"{n} samples")
    X = np.fft.rfft(x) / n
    c = X[: n_harmonics + 1].copy()
    c[1:] *= 2.0  # a_k - i b_k
    return np.abs(c), np.angle(c)


#: the statuses of a sweep of independent steady states (time integration, the exact solver)
POINT_SWEEP_STATUS = {
    0: "every point reached its steady state",
    1: "some points did not reach a steady state (see failures)",
}


class PointSweep:
    """What a sweep of steady states solved point by point derives from its ``points``:
    ``status`` (:data:`POINT_SWEEP_STATUS`), ``success``, ``message`` and ``failures``.

    The solvers' sweep classes (``ns.NSSweep``, ``exact.ExactSweep``) are
    dataclasses with a ``points`` list of results that have ``success``,
    ``status``, ``message`` and ``omega_bar``.
    """

    points: list

    @property
    def status(self) -> int:
        return 0 if all(p.success for p in self.points) else 1

    @property
    def success(self) -> bool:
        return self.status == 0

    @property
    def message(self) -> str:
        bad = [p.omega_bar for p in self.points if not p.success]
        return POINT_SWEEP_STATUS[self.status] + (f": {len(bad)} points, at omega_bar = {bad}" if bad else "")

    @property
    def failures(self) -> list[dict[str, Any]]:
        """The points that did not converge: omega_bar, status, message."""
        return [{"omega_bar": p.omega_bar, "status": p.status, "message": p.message}
                for p in self.points if not p.success]
