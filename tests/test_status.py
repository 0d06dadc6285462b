"""Every status of every result class is reached, with the words its docstring documents.

One number means one thing for every solver (:class:`driveline.response.Status`,
:class:`driveline.response.SweepStatus`). HBMResult: converged, max_iter,
line search, singular, non-finite, homotopy, harmonics (``tests/test_extend.py``); NSResult: converged,
max_periods, non-finite; ExactResult (``tests/test_exact.py``): converged,
max_iter, chattering, non-finite. HBMSweep (0-6), NSSweep (0-1); the
continuation's own statuses (0-3) are reached through the sweep's 0, 2, 3, 4.
"""

import warnings

import numpy as np
import pytest

import driveline as dl
from driveline import exact, hbm, ns
from driveline.response import Status as S
from driveline.response import SweepStatus


def singular_system():
    """No stiffness and no damping: the mean part of the HBM Jacobian is exactly zero."""
    return dl.LinearSystem(np.eye(1), np.zeros((1, 1)), np.zeros((1, 1)),
                           dl.Excitation(mean=np.ones(1), harmonics={1: np.array([1.0 + 0j])}))


def check(result, status, table):
    assert result.status == status, (result.status, result.message)
    assert result.success == (status == 0)
    assert result.message.startswith(table[status]), (result.message, table[status])


def test_every_status_has_its_words():
    assert set(hbm.RESULT_STATUS) == {S.CONVERGED, S.MAX_ITER, S.LINE_SEARCH, S.SINGULAR, S.NON_FINITE, S.HOMOTOPY,
                                      S.HARMONICS}
    assert set(hbm.SWEEP_STATUS) == set(SweepStatus)
    assert set(ns.RESULT_STATUS) == {S.CONVERGED, S.MAX_ITER, S.MAX_PERIODS, S.NON_FINITE}
    assert set(exact.RESULT_STATUS) == {S.CONVERGED, S.MAX_ITER, S.CHATTERING, S.NON_FINITE, S.UNVERIFIED}
    assert set(ns.SWEEP_STATUS) == {SweepStatus.COMPLETE, SweepStatus.WITH_FAILURES}
    # every solver's statuses are members of the one table, so one number has one meaning
    for table in (hbm.RESULT_STATUS, ns.RESULT_STATUS, exact.RESULT_STATUS):
        assert all(isinstance(k, S) for k in table)
    for table, doc in ((hbm.RESULT_STATUS, hbm.HBMResult.__doc__), (hbm.SWEEP_STATUS, hbm.HBMSweep.__doc__),
                       (ns.RESULT_STATUS, ns.NSResult.__doc__), (ns.SWEEP_STATUS, ns.NSSweep.__doc__),
                       (exact.RESULT_STATUS, exact.ExactResult.__doc__)):
        flat = " ".join(doc.split())
        for k, words in table.items():
            # the docstring states each status by its number and the table's words
            key = words.split(" (")[0].split(";")[0]
            assert f"{int(k)} {key}" in flat, (k, key)


# -- HBMResult ------------------------------------------------------------------
def test_hbm_result_statuses(p):
    check(hbm.solve(dl.Driveline(p), 1.0, 6, stability=False), 0, hbm.RESULT_STATUS)
    check(hbm.solve(dl.Driveline(p), 1.0, 6, max_iter=1, homotopy=False, stability=False), 1,
          hbm.RESULT_STATUS)
    # the exact (kinked) backlash, sampled, at 20 harmonics: Newton's direction does not descend
    check(hbm.solve(dl.Driveline(p, dl.ExactBacklash), 1.0, 20, homotopy=False, stability=False, aft="sampled"), 2,
          hbm.RESULT_STATUS)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a failure is a status, never a warning
        check(hbm.solve(singular_system(), 1.0, 2, homotopy=False, stability=False), 3, hbm.RESULT_STATUS)
        duff = dl.DuffingOscillator()
        check(hbm.solve(duff, 1.0, 3, guess=np.full(7, 1e120), homotopy=False, stability=False), 4,
              hbm.RESULT_STATUS)
        r = hbm.solve(singular_system(), 1.0, 2, stability=False)
    check(r, 5, hbm.RESULT_STATUS)
    assert "static solution failed" in r.message


# -- HBMSweep ---------------------------------------------------------------------
@pytest.mark.slow
def test_hbm_sweep_statuses(p):
    duff = dl.DuffingOscillator(gamma=1.0, F=0.3)
    check(hbm.sweep(duff, (0.5, 2.5), harmonics=1, step=0.02, stability=False), 0, hbm.SWEEP_STATUS)
    m1 = dl.Driveline(p, dl.ModelI)
    # Model I at 8 harmonics: natural stepping skips the points that fail ...
    nat = hbm.sweep(m1, (0.84, 0.87), harmonics=8, method="natural", max_iter=40, stability=False)
    check(nat, 1, hbm.SWEEP_STATUS)
    assert nat.failures and len(nat.points) + len(nat.failures) == 7  # the grid 0.84, 0.845, ..., 0.87
    assert nat.segments == sorted(nat.segments)
    # ... or stops at the first
    check(hbm.sweep(m1, (0.84, 0.87), harmonics=8, method="natural", max_iter=40, stability=False,
                    stop_on_failure=True), 6, hbm.SWEEP_STATUS)
    # the continuation's step falls below h_min; with restarts the sweep goes on
    stuck = hbm.sweep(m1, (0.84, 0.86), harmonics=8, stability=False)
    check(stuck, 2, hbm.SWEEP_STATUS)
    assert stuck.points[-1].omega_bar < 0.86
    restarted = hbm.sweep(m1, (0.84, 0.87), harmonics=8, stability=False, restart=True)
    check(restarted, 1, hbm.SWEEP_STATUS)
    assert restarted.points[-1].omega_bar == 0.87 and restarted.failures[0].status == SweepStatus.STEP_MIN
    check(hbm.sweep(duff, (0.5, 2.5), harmonics=1, step=0.02, max_steps=3, stability=False), 3,
          hbm.SWEEP_STATUS)
    # sweeping down the lower branch of the hardening Duffing: it folds at 1.35
    # and comes back up the middle branch, through the start of the range
    back = hbm.sweep(duff, (1.2, 2.0), harmonics=1, step=0.02, direction="down", stability=False)
    check(back, 4, hbm.SWEEP_STATUS)
    assert len(back.folds) == 1 and 1.3 < back.folds[0] < 1.4
    check(hbm.sweep(singular_system(), (1.0, 1.2), harmonics=2), 5, hbm.SWEEP_STATUS)


# -- NSResult and NSSweep -------------------------------------------------------------
def test_ns_statuses(linear2):
    check(ns.steady_state(linear2, 1.1, steps_per_period=512), 0, ns.RESULT_STATUS)
    # from rest, the lightly damped modes need more than three periods to settle
    check(ns.steady_state(linear2, 1.1, y0=np.zeros(4), steps_per_period=512, method="periods", max_periods=3),
          S.MAX_PERIODS, ns.RESULT_STATUS)
    grow = dl.LinearSystem(np.eye(1), -5.0 * np.eye(1), np.eye(1),
                           dl.Excitation(mean=np.zeros(1), harmonics={1: np.array([1.0 + 0j])}))
    r = ns.steady_state(grow, 1.0, steps_per_period=256, max_periods=400, method="periods")
    check(r, S.NON_FINITE, ns.RESULT_STATUS)
    assert r.t.size == 0 and r.y.shape == (2, 0)
    # the orbit of any stability: one Newton step for a linear system; iterations run out; non-finite
    orbit = ns.periodic_orbit(linear2, 1.1, np.zeros(4), steps_per_period=512)
    check(orbit, 0, ns.RESULT_STATUS)
    assert orbit.iterations == 1 and orbit.multipliers is not None
    check(ns.periodic_orbit(dl.Driveline(dl.DrivelineParams.paper()), 0.9, np.zeros(6), max_shooting=1), S.MAX_ITER,
          ns.RESULT_STATUS)
    check(ns.periodic_orbit(grow, 1.0, np.full(2, 1e308), steps_per_period=256), S.NON_FINITE, ns.RESULT_STATUS)
    ok = ns.sweep(linear2, [1.0, 1.1], steps_per_period=512)
    check(ok, 0, ns.SWEEP_STATUS)
    bad = ns.sweep(grow, [1.0], steps_per_period=256, max_periods=400, method="periods")
    check(bad, 1, ns.SWEEP_STATUS)
    assert bad.failures[0].status == S.NON_FINITE and bad.to_frame().empty
