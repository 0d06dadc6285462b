"""The linear periodic response every solver may start from.

The nonlinear elements are replaced by their tangent at the system's static
reference state ``x_ref`` (for the driveline: the gear pressed on its driving
flank), ``f_nl(x) ~ f_nl(x_ref) + K_0 (x - x_ref)``, and the steady state of
the resulting linear system is solved harmonic by harmonic:

    (K + K_0) a_0 = f_0 - f_nl(x_ref) + K_0 x_ref,
    (K + K_0 - (k Omega)^2 M + i k Omega C) X_k = F_k,   X_k = a_k - i b_k.

The harmonic balance takes the coefficients as its first guess; the time
integration takes the state at t = 0 as its start.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["periodic_response", "initial_state"]


def _solve(A: NDArray, b: NDArray) -> NDArray:
    try:
        return np.linalg.solve(A, b)
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(A, b, rcond=None)[0]


def periodic_response(system, omega_bar: float, harmonics: int, nu: int = 1,
                      amp: float = 1.0) -> NDArray[np.float64]:
    """Coefficients of the linearised steady state, shape (ndof, 2 harmonics + 1).

    Parameters
    ----------
    system : MechanicalSystem
    omega_bar : float
        Normalised excitation frequency.
    harmonics : int
        Number of harmonics N of the expansion in ``Omega = omega / nu``.
    nu : int
        Sub-harmonic index.
    amp : float
        Factor on the harmonic part of the forcing (the mean is kept).

    Returns
    -------
    ndarray
        Per coordinate ``[a_0, a_1, b_1, ..., a_N, b_N]`` in the coordinates'
        units; harmonics of the excitation above N are left out.
    """
    n = system.ndof
    x0 = np.asarray(system.x_ref, dtype=float)
    f0, K0 = system.nonlinear_force_and_jacobian(x0[:, None])
    f0, K0 = f0[:, 0], K0[:, :, 0]
    Kt = system.K + K0
    Z = np.zeros((n, 2 * harmonics + 1))
    Z[:, 0] = _solve(Kt, system.excitation.mean - (f0 - K0 @ x0))
    Omega = omega_bar * system.omega_ref / nu
    for j, F in system.excitation.harmonics.items():
        k = j * nu
        if k > harmonics:
            continue
        w = k * Omega
        X = _solve(Kt - w * w * system.M + 1j * w * system.C, amp * F)
        Z[:, 2 * k - 1] = X.real
        Z[:, 2 * k] = -X.imag
    return Z


def initial_state(system, omega_bar: float, nu: int = 1) -> NDArray[np.float64]:
    """State ``(x, v)`` at t = 0 of the linearised steady state (every excitation harmonic).

    Parameters
    ----------
    system
        The system.
    omega_bar : float
        The excitation frequency over f_N, or the range swept (from, to).
    nu : int, optional
        The subharmonic order (period nu T); default ``1``.

    Returns
    -------
    ndarray
        State ``(x, v)`` at t = 0 of the linearised steady state (every excitation harmonic).
    """
    N = max(1, system.excitation.max_harmonic * nu)
    Z = periodic_response(system, omega_bar, N, nu)
    k = np.arange(1, N + 1)
    Omega = omega_bar * system.omega_ref / nu
    x = Z[:, 0] + Z[:, 1::2].sum(axis=1)
    v = (Z[:, 2::2] * k).sum(axis=1) * Omega
    return np.concatenate([x, v])
