"""The harmonic balance's compiled inner loop: the sampled AFT pass of one element, the residual's
assembly from the elements' projections, and the sampled AFT's whole scaled residual in one call
(numba, cached on disk).

The first two are the arithmetic of :meth:`~driveline.hbm.discretisation.HarmonicBalance.residual` in one call
each instead of a dozen small array operations: the three transforms of the sampled AFT are BLAS
products inside the compiled call, the law is :func:`driveline._kernels.backlash` (the one kernel of
each law), the assembly is loops over the coefficients. The rounding differs from the NumPy expressions
they replace (the sums are taken in another order); a test checks them against those expressions.
:func:`scaled_sampled` calls the first two and scales as the Python path does, the same operations in
the same order: its numbers are that path's to the bit (tested), with one call in place of a dozen.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._kernels import backlash
from .._pwfourier import _gather_block

__all__ = ["aft_sampled", "hb_residual", "scaled_sampled"]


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


@njit(cache=True)
def scaled_sampled(project, kinds, kparams, kel, Zw, ET, P, CS, i1, f1, i2, f2, forces, sums, blocks,
                   z, W, amp, LK, LC, LM, F_mean, F_harm, Del, s, fs, dlam, omega_lam, jacobian):
    """The scaled residual of the sampled AFT in one compiled call: each element's projection
    (:func:`aft_sampled`, then its block from the stiffness's sums, :func:`driveline._pwfourier._gather_block`),
    the assembly (:func:`hb_residual`), and the scaling of
    :meth:`~driveline.hbm.discretisation.HarmonicBalance.scaled` (``R / fs``, ``J diag(s) / fs``, the
    parameter derivative ``/ fs``): the same operations in the same order as the Python path they
    replace, so the same numbers to the bit.

    Parameters
    ----------
    project : bool
        Compute the projections into ``forces``, ``sums`` and (with ``jacobian``) ``blocks``; False: read
        them (a remembered projection).
    kinds, kparams, kel
        Each element's law (kind, four parameters) and stiffness.
    Zw : ndarray, shape (n_elements, nc)
        The elements' deflection coefficients (read with ``project``).
    ET, P, CS
        The AFT's operands (:func:`aft_sampled`).
    i1, f1, i2, f2
        The block's tables (:func:`driveline._pwfourier._block_tables`).
    forces, sums, blocks
        The projections (out with ``project``, else in).
    z, W, amp, LK, LC, LM, F_mean, F_harm, Del, jacobian
        As in :func:`hb_residual`.
    s : ndarray
        The unknowns' scale (``z = u s``).
    fs : float
        The residual's scale.
    dlam : float
        With ``omega_lam``, d Omega / d omega_bar (the factor on ``dR/dW``).
    omega_lam : bool
        The parameter is omega_bar (True) or the forcing's amplitude (False: its derivative is ``-F_harm``).

    Returns
    -------
    r, dr_du, dr_dlam : ndarray
        The scaled residual and its derivatives (empty without ``jacobian``).
    """
    if project:
        for e in range(kinds.size):
            aft_sampled(kinds[e], kparams[e], kel[e], Zw[e], ET, P, CS, forces[e], sums[e], jacobian)
            if jacobian:
                _gather_block(sums[e], i1, f1, i2, f2, blocks[e])
    R, J, dR = hb_residual(z, W, amp, LK, LC, LM, F_mean, F_harm, Del, forces, blocks, jacobian)
    n = R.size
    r = np.empty(n)
    for i in range(n):
        r[i] = R[i] / fs
    if not jacobian:
        return r, J, dR
    for i in range(n):
        for q in range(n):
            J[i, q] = (J[i, q] * s[q]) / fs
    d = np.empty(n)
    if omega_lam:
        for i in range(n):
            d[i] = (dR[i] * dlam) / fs
    else:
        for i in range(n):
            d[i] = -F_harm[i] / fs
    return r, J, d
