"""The exact branch continued: the closed-form derivative in omega_bar, folds and stability changes
located, against the analytical harmonic balance (cross-method) and the point-by-point exact sweep."""

import numpy as np
import pytest

import driveline as dl
from driveline import exact, hbm


class Stop(dl.System):
    """x'' + c x' + x + k (x - gap)_+ = F cos(w t): a linear oscillator against a one-sided stop; it
    hardens, so its resonance bends to the right with two folds and an unstable middle sheet."""

    dof_names, dof_units = ("x",), ("m",)

    def __init__(self, F=0.05, k=3.0, gap=0.5, c=0.02):
        self.M, self.C, self.K = np.eye(1), c * np.eye(1), np.eye(1)
        self.excitation = dl.Excitation(mean=np.zeros(1), harmonics={1: np.array([F + 0j])})
        self.omega_ref = 1.0
        self.elements = (dl.NonlinearElement("stop", np.ones(1), k, dl.OneSidedContact(gap)),)
        self._finish()


@pytest.mark.parametrize("w", [0.6, 0.825, 1.0])
def test_the_derivative_in_omega_bar_is_the_difference_quotient(drv_exact, w):
    r = exact.steady_state(drv_exact, w)
    o = exact.period_map(drv_exact, r.y0, w)
    h = 1e-7 * w
    fd = (exact.period_map(drv_exact, r.y0, w + h, monodromy=False)["y"]
          - exact.period_map(drv_exact, r.y0, w - h, monodromy=False)["y"]) / (2 * h)
    assert np.max(np.abs(o["domega_bar"] - fd)) <= 1e-6 * np.max(np.abs(fd))


def test_the_branch_of_a_hardening_stop_passes_its_folds():
    s = Stop()
    br = exact.branch(s, (0.6, 2.0))
    assert br.success, br.message
    assert len(br.folds) == 2 and list(br.folds["kind"]) == ["upper", "lower"]
    hi, lo = br.folds["omega_bar"]
    assert 1.0 < lo < hi < 1.4
    # the middle sheet is unstable by one multiplier, which crosses +1 at each fold
    ch = br.stability_changes
    assert list(ch["kind"]) == ["fold", "fold"]
    np.testing.assert_allclose(ch["omega_bar"], [hi, lo], atol=1e-6)
    assert list(ch["unstable_after"]) == [1, 0]
    df = br.to_frame()
    mid = df[(df.index > br.folds["index"].iloc[0]) & (df.index <= br.folds["index"].iloc[1])]
    assert len(mid) and (mid["unstable"] == 1).all() and not mid["stable"].any()
    # three orbits coexist between the folds, one outside them
    assert len(br.at(0.5 * (hi + lo))) == 3 and len(br.at(0.9)) == 1
    # cross-method: the analytical harmonic balance's folds (exact projection, 32 harmonics)
    sw = hbm.sweep(s, (0.6, 2.0), harmonics=32, stability=False)
    assert sw.success and sw.settings["aft"] == "exact"
    np.testing.assert_allclose(sorted(hbm.locate_folds(sw)["omega_bar"]), sorted([hi, lo]), rtol=1e-6)
    # and the point-by-point exact sweep follows the lower sheet up to the upper fold
    up = exact.sweep(s, [0.9, 1.1, 1.3])
    for q in up.points:
        assert any(np.allclose(q.y0, b.y0, rtol=1e-8, atol=1e-10) for b in br.at(q.omega_bar))


@pytest.mark.slow
def test_the_unsmoothed_driveline_branch_through_the_impact_onset(drv_exact):
    """Below 0.8 the driveline's exact branch has no fold; the contacts are born at located grazings
    (the events per period change), where the point-by-point exact sweep finds the same orbits."""
    br = exact.branch(drv_exact, (0.7, 0.8))
    assert br.success, br.message
    assert br.folds.empty and br.stability_changes.empty
    assert len(br.grazing) >= 2 and (br.grazing["events_after"] > br.grazing["events_before"]).iloc[0]
    assert all(p.stable for p in br.points)
    w = [0.72, 0.77, 0.79]
    pts = exact.sweep(drv_exact, w).points
    for q in pts:
        (b,) = br.at(q.omega_bar)
        np.testing.assert_allclose(b.y0, q.y0, rtol=1e-7, atol=1e-9 * np.abs(q.y0).max())


def test_each_grazing_is_located_on_its_own_where_one_step_crosses_several(drv_exact):
    """Over [1.17, 1.18] the branch's steps cross up to two grazings at once (the contacts end two
    events at a time, 8 -> 6 -> 4 -> 2 -> 0). Each grazing is its own row, bracketed to GRAZING_TOL,
    the rows chain (each starts from the count the last one ended with), and a fresh solve on either
    side of each, 1e-7 away, finds the counts the row states (an independent start, not the path)."""
    br = exact.branch(drv_exact, (1.17, 1.18))
    assert br.success, br.message
    g = br.grazing
    assert len(g) >= 3 and (g["bracket"] <= 2 * exact.GRAZING_TOL).all()
    assert (g["events_after"].to_numpy()[:-1] == g["events_before"].to_numpy()[1:]).all()
    assert g.groupby("index").size().max() >= 2          # the case this test is for: one step, two rows
    assert (np.abs(g["events_after"] - g["events_before"]) == 2).all()
    for row in g.itertuples():
        for dw, n in ((-1e-7, row.events_before), (1e-7, row.events_after)):
            r = exact.steady_state(drv_exact, row.omega_bar + dw)
            assert r.success and len(r.events) == n, (row.omega_bar, dw, len(r.events), n)
