"""Summaries of a periodic response shared by every solver.

Both the harmonic balance and the time integration describe a steady state
by one period of delta1, delta2 and F_gu; the functions here turn that into
the columns of a sweep table (max/mean/min/RMS), classify the impact regime,
and compute harmonic amplitudes and phases in the HBM's convention
``x(t) = a_0 + sum_k a_k cos(k Omega t) + b_k sin(k Omega t)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["REGIMES", "classify_regime", "period_stats", "solution_stats", "harmonics_of_samples"]

#: the impact regimes, from mildest to worst
REGIMES = ("no-impact", "single-sided", "double-sided")


def classify_regime(delta2_min: float, delta2_max: float, b: float) -> str:
    """Impact regime of the unloaded gear from the extremes of delta2 over a period.

    Parameters
    ----------
    delta2_min, delta2_max : float
        Extremes of rho_u over one period [m].
    b : float
        Backlash [m].

    Returns
    -------
    str
        ``"double-sided"`` if the gear reaches the back flank (delta2_min <=
        -b/2); ``"single-sided"`` if it leaves the driving flank (delta2_min <
        b/2) without reaching the back flank; ``"no-impact"`` otherwise (the
        teeth stay in contact, or, unphysically here, never touch).
    """
    h = 0.5 * b
    if delta2_min <= -h:
        return "double-sided"
    if delta2_min < h <= delta2_max:
        return "single-sided"
    return "no-impact"


def period_stats(delta1: ArrayLike, delta2: ArrayLike, force: ArrayLike, b: float) -> dict:
    """Sweep-table columns from equally spaced samples of one period.

    Parameters
    ----------
    delta1 : array_like
        theta_f - theta_ie [rad].
    delta2 : array_like
        rho_u [m].
    force : array_like
        F_gu [N].
    b : float
        Backlash [m].

    Returns
    -------
    dict
        ``delta1_max/mean/min`` [rad], ``delta2_max/mean/min/rms`` [m],
        ``force_max/min`` [N], ``regime``.
    """
    d1, d2, f = (np.asarray(a, dtype=float) for a in (delta1, delta2, force))
    out = {
        "delta1_max": float(d1.max()),
        "delta1_mean": float(d1.mean()),
        "delta1_min": float(d1.min()),
        "delta2_max": float(d2.max()),
        "delta2_mean": float(d2.mean()),
        "delta2_min": float(d2.min()),
        "delta2_rms": float(np.sqrt(np.mean(d2 * d2))),
        "force_max": float(f.max()),
        "force_min": float(f.min()),
    }
    out["regime"] = classify_regime(out["delta2_min"], out["delta2_max"], b)
    return out


def solution_stats(system, history, delta1_extremes: tuple[float, float],
                   delta2_extremes: tuple[float, float]) -> dict:
    """Sweep-table columns of one periodic solution, with extremes refined by the solver.

    Parameters
    ----------
    system : Driveline-like
        Needs ``params.b`` and ``mesh_force``.
    history : DataFrame
        One period: columns ``delta1``, ``delta2``, ``F_gu``.
    delta1_extremes, delta2_extremes : (float, float)
        (min, max), refined between samples by the solver that produced the
        history; the force extremes follow from them (F_gu is monotone in delta2).
    """
    b = getattr(getattr(system, "params", None), "b", None)
    if b is None or "delta2" not in history:
        raise ValueError("stats need a driveline-like system with delta2 and a backlash b")
    out = period_stats(history["delta1"], history["delta2"], history["F_gu"], b)
    (d1min, d1max), (d2min, d2max) = delta1_extremes, delta2_extremes
    out.update(delta1_min=d1min, delta1_max=d1max, delta2_min=d2min, delta2_max=d2max)
    out["force_max"] = float(system.mesh_force(d2max))
    out["force_min"] = float(system.mesh_force(d2min))
    out["regime"] = classify_regime(d2min, d2max, b)
    return out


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
    if n < 2 * n_harmonics + 1:
        raise ValueError(f"need at least 2*n_harmonics+1 = {2 * n_harmonics + 1} samples, got {n}")
    X = np.fft.rfft(x) / n
    c = X[: n_harmonics + 1].copy()
    c[1:] *= 2.0  # a_k - i b_k
    return np.abs(c), np.angle(c)
