"""The feasibility study's machinery: procedures, the bisection, folds, grazing, the verdict rules."""


import numpy as np
import pandas as pd
import pytest
from scipy.optimize import minimize_scalar

import driveline as dl
from driveline import hbm
from driveline.claims import verdict
from driveline.studies import feasibility_study as fs
from driveline.studies import mechanism as me


@pytest.fixture(scope="module")
def duffing_branch():
    duff = dl.DuffingOscillator(gamma=1.0, F=0.3)
    return duff, hbm.sweep(duff, (0.5, 2.5), harmonics=1, step=0.02, stability="every")


def analytic_folds(duff):
    """Extrema of omega(A) on the one-harmonic curve A^2[(k - m w^2 + 3/4 g A^2)^2 + (c w)^2] = F^2."""
    def w_of(A, sgn):
        a = 0.75 * duff.gamma * A**2 / duff.m
        B = 2 * (duff.k / duff.m + a) - (duff.c / duff.m) ** 2
        C = (duff.k / duff.m + a) ** 2 - (duff.F / (duff.m * A)) ** 2
        with np.errstate(invalid="ignore"):
            return np.sqrt((B + sgn * np.sqrt(B**2 - 4 * C)) / 2)

    out = []
    A = np.linspace(0.05, 3.0, 200001)
    for sgn in (1, -1):
        w = w_of(A, sgn)
        dw = np.diff(w)
        for j in np.nonzero(np.isfinite(dw[:-1]) & np.isfinite(dw[1:]) & (np.sign(dw[:-1]) != np.sign(dw[1:])))[0]:
            f = (lambda a, s=sgn: -w_of(a, s)) if dw[j] > 0 else (lambda a, s=sgn: w_of(a, s))
            out.append(abs(minimize_scalar(f, bounds=(A[j - 2], A[j + 3]), method="bounded",
                                           options={"xatol": 1e-13}).fun))
    return sorted(out)


def test_folds_are_located_to_the_analytic_turning_points(duffing_branch):
    duff, sw = duffing_branch
    f = dl.hbm.locate_folds(sw).sort_values("omega_bar")
    exact = analytic_folds(duff)
    assert len(f) == len(exact) == 2
    np.testing.assert_allclose(f["omega_bar"], exact, rtol=0, atol=1e-9)
    assert list(f["kind"]) == ["lower", "upper"]  # the lower fold turns the path to higher omega_bar
    assert (f["bracket"] < 1e-9).all()


def test_sheets_and_stability_changes_of_the_duffing(duffing_branch):
    duff, sw = duffing_branch
    lo, hi = analytic_folds(duff)
    counts = me.sheet_counts(sw, np.array([1.0, 0.5 * (lo + hi), 2.45]))
    assert list(counts) == [1, 3, 1]
    ch = me.stability_changes(sw)
    # the middle branch between the two folds is unstable: two changes, each a fold (multiplier +1)
    assert len(ch) == 2 and set(ch["kind"]) == {"fold"}
    assert sorted(ch["to"]) == ["stable", "unstable"]
    np.testing.assert_allclose(sorted(ch["omega_bar"]), [lo, hi], atol=0.02)


def test_grazing_events_are_the_crossings_of_the_extremes():
    df = pd.DataFrame({"omega_bar": [0.7, 0.8, 0.9, 1.0, 1.1, 1.2],
                       "delta2_min": [0.06, 0.04, -0.06, -0.06, 0.04, 0.06],
                       "delta2_max": [0.07, 0.07, 0.07, 0.07, 0.07, 0.07]})
    ev = me.grazing_events(df, 0.05)
    assert list(ev["event"]) == ["delta2_min at +b/2", "delta2_min at -b/2", "delta2_min at -b/2",
                                 "delta2_min at +b/2"]
    np.testing.assert_allclose(ev["omega_bar"], [0.75, 0.89, 1.01, 1.15], atol=1e-12)


def test_reversal_is_told_from_a_path_that_goes_on(duffing_branch):
    _, sw = duffing_branch
    on = me.reversal(sw)
    assert on["omega_bar_max"] == 2.5 and on["returning_points"] == 0
    # a path that goes out and comes back over itself
    out = sw.points[:20]
    back = hbm.HBMSweep(out + out[-2::-1], True, 0, "", system=sw.system, segments=[0] * 39)
    r = me.reversal(back)
    assert r["returning_points"] == 19 and r["retrace_max"] == 0.0 < r["median_step"]


# -- procedures -----------------------------------------------------------------------------
def test_each_procedure_varies_the_one_setting_its_family_names():
    """The grid is documented as one setting varied at a time from BASE: check that property."""
    family_fields = {"samples": {"n_time"}, "step": {"step"}, "newton": {"max_iter", "tol"},
                     "restart": {"restart"}, "arclength": {"method", "n_time", "max_iter"}}
    fields = ("method", "step", "n_time", "max_iter", "tol", "restart", "h_min")
    assert fs.PROCEDURES[0] is fs.BASE
    for q in fs.PROCEDURES[1:]:
        changed = {f for f in fields if getattr(q, f) != getattr(fs.BASE, f)}
        assert changed and changed <= family_fields[q.family], (q.label, changed)
        if q.family != "arclength":
            assert len(changed) == 1, (q.label, changed)
    assert len({q.label for q in fs.PROCEDURES}) == len(fs.PROCEDURES)
    # the default samples are the harmonic balance's own default
    assert all(fs.BASE.samples(N) == dl.hbm.default_n_time(N) for N in (6, 8, 10, 12))


def test_a_restart_recovers_a_failed_point(p):
    """Model III at N = 8: where natural stepping stops, a fresh solve lets the same procedure go on."""
    sys8 = dl.Driveline(p)
    plain = fs.BASE.verdict(sys8, 8)
    assert not plain["accomplished"]
    assert plain["omega_bar_reached"] == plain["sweep"].failures[0].omega_bar
    again = next(q for q in fs.PROCEDURES if q.restart).verdict(sys8, 8)
    grid = round((fs.RANGE[1] - fs.RANGE[0]) / fs.BASE.step) + 1
    assert again["accomplished"] and again["points"] == grid
    assert any(f.recovered and f.omega_bar == plain["omega_bar_reached"] for f in again["sweep"].failures)


def test_table4_parameters_keep_n_where_the_paper_s_eps2_allows(p):
    assert fs.table4_params(p, 8).eps2 == pytest.approx(1e-6) and fs.table4_params(p, 8).n == 20
    q = fs.table4_params(p, 12)
    assert q.eps2 == pytest.approx(3e-6) and q.n == 16 and (q.n - 1) * q.eps2 < 0.5 * q.b


def test_bisection_finds_a_threshold_to_ten_percent(p, monkeypatch):
    """On a procedure whose verdict is known (feasible from 3.3e-9 m), the bisection brackets it."""
    class Known(fs.Procedure):
        def verdict(self, system, harmonics):
            e = system.backlash.eps2
            return {"accomplished": e >= 3.3e-9, "omega_bar_reached": 1.5 if e >= 3.3e-9 else 0.9,
                    "seconds": 0.0}

    proc = Known("test", "known")
    rows = pd.DataFrame(fs._bisection_task(p, 8, proc, 1e-10, 0.1))
    tab = fs.min_eps2_table(rows, p, 1e-10)
    e, below = tab["eps2_min_m"].iloc[0], tab["eps2_infeasible_below_m"].iloc[0]
    assert below < 3.3e-9 <= e and e / below <= 1.1
    assert list(rows["phase"])[:3] == ["scan", "scan", "scan"]   # 1e-10, 1e-9 fail, 1e-8 holds
    # feasible at the smallest value tried: reported as such, no bisection
    easy = pd.DataFrame(fs._bisection_task(p, 8, proc, 1e-8, 0.1))
    t2 = fs.min_eps2_table(easy, p, 1e-8)
    assert t2["at_smallest_tried"].iloc[0] and len(easy) == 1


def test_range_verdicts():
    # a range is reproduced when the paper's value lies in it, widened by the factor
    assert verdict("table4_N8", (0.6e-3, 0.9e-3))["status"] == "reproduced"
    assert verdict("table4_N8", (0.6e-3, 0.9e-3))["ours"] == "0.0006 to 0.0009 mm"
    assert verdict("table4_N8", (2.1e-3, 5e-3))["status"] == "differs"
    assert verdict("table4_N8", (1e-5, 4e-4))["status"] == "differs"
    assert verdict("table4_N8", (1e-5, 5e-4))["status"] == "reproduced"
