"""Shared test systems, and the layers of the suite.

``pytest -m "not book"`` is the fast layer: a test that starts processes
(a pool, a cluster, a server, a kernel, a notebook, the command line in a
subprocess) is marked ``processes`` and with it ``book`` (the slow layer); so is a long
computation marked ``slow`` (about 2 s or more alone: the property test over hundreds of
generated systems, a sweep at every N of the paper, a continued branch), so that the fast
layer stays under a minute on two cores.
"""

import numpy as np
import pytest

import driveline as dl


@pytest.fixture(scope="session")
def p():
    """The paper's parameters (Tables 1-2 and the book's readings)."""
    return dl.DrivelineParams.paper()


@pytest.fixture(scope="session")
def drv(p):
    """The paper's driveline with Model III at the paper's eps2 and n."""
    return dl.Driveline(p)


@pytest.fixture(scope="session")
def drv_exact(p):
    """The paper's driveline with the unsmoothed backlash of Eq. (4)."""
    return dl.Driveline(p, dl.ExactBacklash)


class FullModel:
    """Eq. (1) of the paper in absolute coordinates, written out from the paper (Eqs. 1b-1h, 2):
    the independent reference of the reduced driveline's matrices and responses."""

    def __init__(self, system):
        self.s, self.p = system, system.params

    def matrices(self):
        """M, C, K of Eq. (1b-1d) (4x4, SI)."""
        p = self.p
        M = np.diag([p.I_f, p.I_ie, p.I_ou, p.I_ve])
        cf, cve, cg = p.cf, p.cve, p.cg
        C = np.array([[cf, -cf, 0.0, 0.0],
                      [-cf, cf + cg * p.R_iu**2 + cve, cg * p.R_iu * p.R_ou, -cve],
                      [0.0, cg * p.R_iu * p.R_ou, cg * p.R_ou**2, 0.0],
                      [0.0, -cve, 0.0, cve]])
        K = np.array([[p.k_f, -p.k_f, 0.0, 0.0],
                      [-p.k_f, p.k_f + p.k_ve, 0.0, -p.k_ve],
                      [0.0, 0.0, 0.0, 0.0],
                      [0.0, -p.k_ve, 0.0, p.k_ve]])
        return M, C, K

    def nonlinear_force(self, theta):
        """f_n(theta) of Eq. (1e) [N m], the drag torques included; shape (4, ...)."""
        p = self.p
        th = np.asarray(theta, dtype=float)
        F = self.s.mesh_force(p.R_iu * th[1] + p.R_ou * th[2])
        return np.stack([np.zeros_like(F), p.R_iu * F + p.T_Di, p.R_ou * F - p.T_Du, np.full_like(F, p.T_Dve)])

    def excitation(self, t, omega):
        """T_E(t) of Eqs. (1f, 2) [N m]; shape (4, *t.shape)."""
        p = self.p
        TE = p.T_m + p.T_p1 * np.cos(omega * np.asarray(t, dtype=float) + p.phi_p1)
        z = np.zeros_like(TE)
        return np.stack([TE, z, z, z])

    def to_relative(self, theta):
        """(delta1, delta2, delta3) from the absolute angles (shape (4, ...))."""
        p = self.p
        th = np.asarray(theta)
        return np.stack([th[0] - th[1], p.R_iu * th[1] + p.R_ou * th[2], th[1] - th[3]])


@pytest.fixture(scope="session")
def full_model():
    """``full_model(driveline)``: Eq. (1) in absolute coordinates (:class:`FullModel`)."""
    return FullModel


@pytest.fixture
def linear2():
    """A damped 2-DOF linear system with a mean load and harmonics 1 and 3 (omega_ref = 1)."""
    M = np.array([[2.0, 0.1], [0.1, 1.0]])
    C = np.array([[0.2, -0.1], [-0.1, 0.1]])
    K = np.array([[3.0, -1.0], [-1.0, 2.0]])
    ex = dl.Excitation(mean=np.array([1.0, 0.5]),
                       harmonics={1: np.array([1.0 + 0.5j, 0.0]), 3: np.array([0.0, 0.2j])})
    return dl.LinearSystem(M, C, K, ex, omega_ref=1.0)


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.get_closest_marker("processes") is not None or item.get_closest_marker("slow") is not None:
            item.add_marker(pytest.mark.book)
