"""Compiled scalar kernels of the backlash models: the one implementation of each.

Every model's delta(rho) and delta'(rho) is written once here, as a scalar
function compiled by numba (cached on disk, so a new process loads it instead
of compiling). The smoothing classes evaluate arrays through
:func:`evaluate`, the harmonic balance calls them through the classes, and
the time integrator of :mod:`driveline.ns` calls :func:`backlash` inside its
compiled stepping loop. A model is identified by a kind (below) and four
parameters; the classes in :mod:`driveline.smoothing` build both.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

EXACT = 0          # params: (h = b/2, -, -, -)
TANH = 1           # Model I:   (h, sigma, -, -)
ARCTAN = 2         # Model II:  (h, sigma, -, -)
POLY = 3           # Model III, Eq. (8):  (h, eps2, n, -)
POLY_SWITCHED = 4  # Model III, Eq. (9c): (h, eps2, n, sigma)
CUBIC = 5          # f = x^3 (Duffing test system): (-, -, -, -)
NONE = 6           # f = 0 (linear systems)
ONE_SIDED = 7      # a spring past a gap on one side: (gap, side = +1 or -1, -, -)

STEP_TANH = 0
STEP_ARCTAN = 1


@njit(cache=True)
def _sech2(y):
    e = math.exp(-2.0 * abs(y))
    return 4.0 * e / ((1.0 + e) * (1.0 + e))


@njit(cache=True)
def step(kind, x, sigma):
    """Smoothed unit step and its derivative: tanh (Eq. 6a) or arctan (Eq. 7a)."""
    y = sigma * x
    if kind == STEP_TANH:
        return 0.5 * (math.tanh(y) + 1.0), 0.5 * sigma * _sech2(y)
    return 0.5 * (2.0 / math.pi * math.atan(y) + 1.0), sigma / (math.pi * (1.0 + y * y))


@njit(cache=True)
def _switched(r, h, sigma, skind):
    # delta = t2 + t1 U(t1) - t2 U(t2)  (Eqs. 6c, 7c)
    t1 = r - h
    t2 = r + h
    u1, du1 = step(skind, t1, sigma)
    u2, du2 = step(skind, t2, sigma)
    return t2 + t1 * u1 - t2 * u2, 1.0 + u1 + t1 * du1 - u2 - t2 * du2


@njit(cache=True)
def _poly(r, h, eps2, n):
    # Eq. (8): odd in rho; on |rho|: 0 below B1, eps2 s^n with s = (|rho| - B1)/(n eps2)
    # between B1 and B2 = h + eps2, the contact line beyond
    a = abs(r)
    sgn = 1.0 if r > 0 else (-1.0 if r < 0 else 0.0)
    B2 = h + eps2
    B1 = B2 - n * eps2
    if a >= B2:
        return sgn * (a - h), 1.0
    if a <= B1:
        return 0.0, 0.0
    s = (a - B1) / (n * eps2)
    sp = s ** (n - 1)
    return sgn * eps2 * sp * s, sp


@njit(cache=True)
def _poly_switched(r, h, eps2, n, sigma):
    # Eq. (9c): the pieces of Eq. (8) joined by tanh switches of steepness sigma
    B2 = h + eps2
    B1 = B2 - n * eps2
    ne = n * eps2
    tr1, tr2 = r - h, r + h
    tp1, tp2 = r - B1, r - B2
    tn1, tn2 = r + B1, r + B2
    up1, dup1 = step(STEP_TANH, tp1, sigma)
    up2, dup2 = step(STEP_TANH, tp2, sigma)
    un1, dun1 = step(STEP_TANH, tn1, sigma)
    un2, dun2 = step(STEP_TANH, tn2, sigma)
    d = tr2 + (tr1 * up2 - tr2 * un2)
    dp = 1.0 + (up2 + tr1 * dup2) - (un2 + tr2 * dun2)
    wn, dwn = un2 - un1, dun2 - dun1
    if wn != 0.0 or dwn != 0.0:  # left polynomial alpha tn1^n, only where its weight lives
        s = tn1 / ne
        sp = s ** (n - 1)
        d -= eps2 * sp * s * wn
        dp -= sp * wn + eps2 * sp * s * dwn
    wp, dwp = up1 - up2, dup1 - dup2
    if wp != 0.0 or dwp != 0.0:
        s = tp1 / ne
        sp = s ** (n - 1)
        d += eps2 * sp * s * wp
        dp += sp * wp + eps2 * sp * s * dwp
    return d, dp


@njit(cache=True)
def backlash(kind, r, p0, p1, p2, p3):
    """delta(r) and delta'(r) of the model of this kind (see the module constants)."""
    if kind == EXACT:
        if r >= p0:
            return r - p0, 1.0
        if r <= -p0:
            return r + p0, 1.0
        return 0.0, 0.0
    if kind == TANH:
        return _switched(r, p0, p1, STEP_TANH)
    if kind == ARCTAN:
        return _switched(r, p0, p1, STEP_ARCTAN)
    if kind == POLY:
        return _poly(r, p0, p1, int(p2))
    if kind == POLY_SWITCHED:
        return _poly_switched(r, p0, p1, int(p2), p3)
    if kind == CUBIC:
        return r * r * r, 3.0 * r * r
    if kind == ONE_SIDED:
        if p1 > 0.0:
            if r >= p0:
                return r - p0, 1.0
        elif r <= -p0:
            return r + p0, 1.0
        return 0.0, 0.0
    return 0.0, 0.0


@njit(cache=True)
def _evaluate(kind, params, rho, d, dp):
    for i in range(rho.size):
        d[i], dp[i] = backlash(kind, rho[i], params[0], params[1], params[2], params[3])


@njit(cache=True)
def _evaluate_step(kind, sigma, x, u, du):
    for i in range(x.size):
        u[i], du[i] = step(kind, x[i], sigma)


def evaluate(kind: int, params: np.ndarray, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """delta and delta' of a model over an array of any shape."""
    r = np.asarray(rho, dtype=np.float64)
    flat = np.ascontiguousarray(r.reshape(-1))
    d = np.empty_like(flat)
    dp = np.empty_like(flat)
    _evaluate(kind, np.asarray(params, dtype=np.float64), flat, d, dp)
    return d.reshape(r.shape), dp.reshape(r.shape)


def evaluate_step(kind: int, sigma: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A smoothed unit step and its derivative over an array of any shape."""
    a = np.asarray(x, dtype=np.float64)
    flat = np.ascontiguousarray(a.reshape(-1))
    u = np.empty_like(flat)
    du = np.empty_like(flat)
    _evaluate_step(kind, float(sigma), flat, u, du)
    return u.reshape(a.shape), du.reshape(a.shape)
