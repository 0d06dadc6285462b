"""The one stability criterion of a periodic solution, for every solver.

A periodic solution of period ``T = 2 pi nu / omega`` is called stable when
no perturbation grows: every Floquet exponent ``s`` (harmonic balance, Hill's
method) has ``Re(s) < TOL * Omega`` with ``Omega = 2 pi / T``, or,
equivalently, every Floquet multiplier ``mu = exp(s T)`` (shooting, the exact
solver) has ``|mu| < exp(2 pi TOL)``. The tolerance admits the rounding of a
multiplier that is exactly 1 in theory (a neutral direction) without
admitting a real instability: a perturbation may grow by at most
``exp(2 pi TOL) - 1 = 6.3e-6`` per period.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["TOL", "stable_exponents", "stable_multipliers", "unstable_count"]

#: growth allowed per radian of the response's fundamental
TOL = 1e-6


def stable_exponents(exponents: ArrayLike, Omega: float) -> bool:
    """True when every Floquet exponent [1/s] has real part below ``TOL * Omega``."""
    s = np.asarray(exponents)
    return bool(np.all(s.real < TOL * Omega))


def stable_multipliers(multipliers: ArrayLike) -> bool:
    """True when every Floquet multiplier has modulus below ``exp(2 pi TOL)``."""
    mu = np.asarray(multipliers)
    return bool(np.all(np.abs(mu) < math.exp(2 * math.pi * TOL)))


def unstable_count(multipliers: ArrayLike) -> int:
    """How many Floquet multipliers have modulus at or above ``exp(2 pi TOL)`` (0: stable)."""
    mu = np.asarray(multipliers)
    return int(np.sum(np.abs(mu) >= math.exp(2 * math.pi * TOL)))
