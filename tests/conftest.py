"""Shared test systems, and the layers of the suite.

``pytest -m "not book"`` is the fast layer: a test that starts processes
(a pool, a cluster, a server, a kernel, a notebook, the command line in a
subprocess) is marked ``processes`` and with it ``book`` (the slow layer).
"""

import numpy as np
import pytest

import driveline as dl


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
        if item.get_closest_marker("processes") is not None:
            item.add_marker(pytest.mark.book)
