"""The harmonic balance's compiled inner loop: the sampled AFT pass of one element, and the residual's
assembly from the elements' projections (numba, cached on disk).

Both are the arithmetic of :meth:`~driveline.hbm.discretisation.HarmonicBalance.residual` in one call
each instead of a dozen small array operations: the three transforms of the sampled AFT are BLAS
products inside the compiled call, the law is :func:`driveline._kernels.backlash` (the one kernel of
each law), the assembly is loops over the coefficients. The rounding differs from the NumPy expressions
they replace (the sums are taken in another order); a test checks them against those expressions.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernels import backlash

__all__ = ["aft_sampled", "hb_residual"]


@njit(cache=True)
def aft_sampled(kind, params, stiffness, coef, ET, P, CS, force, sums, jacobian):
    """One element's force coefficients and stiffness sums by the sampled AFT, in one compiled call.

    The deflection ``w = coef @ ET`` at the n_time instants, the law there (:func:`backlash`), then
    the force's coefficients ``force = P @ (stiffness g(w))`` and, with ``jacobian``, the cosine and
    sine sums ``sums = CS @ (stiffness g'(w))`` of its stiffness (the three products by BLAS).

    Parameters
    ----------
    kind, params
        The law (module constants, four parameters).
    stiffness : float
        The element's stiffness k_e.
    coef : ndarray, shape (nc,)
        Coefficients of the deflection.
    ET : ndarray, shape (nc, n_time)
        The synthesis basis, transposed (rows 1, cos tau, sin tau, ...).
    P : ndarray, shape (nc, n_time)
        The analysis.
    CS : ndarray, shape (2 nc, n_time)
        The weights of the stiffness's cosine sums (m = 0..2N), then of its sine sums.
    force : ndarray, shape (nc,)
        Out: the force's coefficients.
    sums : ndarray, shape (2 nc,)
        Out (with ``jacobian``): the stiffness's cosine and sine sums.
    jacobian : bool
    """
    w = np.dot(coef, ET)
    nt = w.size
    f = np.empty(nt)
    s = np.empty(nt)
    for j in range(nt):
        g, dg = backlash(kind, w[j], params[0], params[1], params[2], params[3])
        f[j] = stiffness * g
        s[j] = stiffness * dg
    force[:] = np.dot(P, f)
    if jacobian:
        sums[:] = np.dot(CS, s)


@njit(cache=True)
def hb_residual(z, W, amp, LK, LC, LM, F_mean, F_harm, Del, forces, blocks, jacobian):
    """The harmonic balance residual and its derivatives from the elements' projections, compiled.

    ``R = LK z + W LC z + W^2 LM z - F_mean - amp F_harm + sum_e Del[e, i] forces[e]`` on each DOF i's
    coefficients; with ``jacobian`` also ``J = W LC + LK + W^2 LM + sum_e Del[e, i] Del[e, j] blocks[e]``
    on each block (i, j) and ``dR/dW = LC z + 2 W LM z``
    (:meth:`driveline.hbm.discretisation.HarmonicBalance.residual` scales the last by dW/d omega_bar).

    Parameters
    ----------
    z : ndarray, shape (ndof nc,)
    W : float
        The fundamental Omega [rad/s].
    amp : float
        The factor on the harmonic forcing.
    LK, LC, LM : ndarray, shape (ndof nc, ndof nc)
        The linear operators.
    F_mean, F_harm : ndarray, shape (ndof nc,)
    Del : ndarray, shape (n_elements, ndof)
        The elements' directions.
    forces : ndarray, shape (n_elements, nc)
        The coefficients of each element's force.
    blocks : ndarray, shape (n_elements, nc, nc)
        Their derivatives in the element's deflection (read with ``jacobian`` only).
    jacobian : bool

    Returns
    -------
    R, J, dR_dW : ndarray
        ``J`` and ``dR_dW`` are empty without ``jacobian``.
    """
    n = z.size
    n_el, ndof = Del.shape
    nc = n // ndof
    Cz = np.dot(LC, z)
    Mz = np.dot(LM, z)
    R = np.dot(LK, z)
    W2 = W * W
    for r in range(n):
        R[r] = R[r] + W * Cz[r] + W2 * Mz[r] - F_mean[r] - amp * F_harm[r]
    for e in range(n_el):
        for i in range(ndof):
            d = Del[e, i]
            if d != 0.0:
                for k in range(nc):
                    R[i * nc + k] += d * forces[e, k]
    if not jacobian:
        return R, np.empty((0, 0)), np.empty(0)
    J = np.empty((n, n))
    for r in range(n):
        for q in range(n):
            J[r, q] = W * LC[r, q] + LK[r, q] + W2 * LM[r, q]
    for e in range(n_el):
        for i in range(ndof):
            for j in range(ndof):
                f = Del[e, i] * Del[e, j]
                if f != 0.0:
                    for r in range(nc):
                        for q in range(nc):
                            J[i * nc + r, j * nc + q] += f * blocks[e, r, q]
    dR = np.empty(n)
    for r in range(n):
        dR[r] = Cz[r] + 2.0 * W * Mz[r]
    return R, J, dR
