"""The studies' own logic, on synthetic inputs with known answers, and the feasibility protocol."""

import dataclasses

import numpy as np
import pandas as pd
import pytest

import driveline as dl
from driveline import hbm, studies
from driveline.studies import hbm_vs_ns


# -- crossings and bands ---------------------------------------------------------
def test_crossings_follow_the_path_and_never_cross_a_restart():
    # delta2_min dips below b/2 = 1 between 0.2 and 0.8, with a restart (segment 1) at 0.6
    w = np.array([0.0, 0.2, 0.4, 0.5, 0.7, 0.8, 1.0])
    y = np.array([2.0, 1.0, 0.0, -2.0, 0.5, 1.0, 3.0])
    seg = np.array([0, 0, 0, 0, 1, 1, 1])
    df = pd.DataFrame({"omega_bar": w, "delta2_min": y, "segment": seg})
    assert studies.crossings(df, "delta2_min", 1.0) == pytest.approx([0.2, 0.8])
    # -1 is crossed at 0.45 inside segment 0; between 0.5 (-2) and 0.7 (0.5) lies a restart
    assert studies.crossings(df, "delta2_min", -1.0) == pytest.approx([0.45])
    bands = studies.impact_bands(df, 1.0)
    assert bands["impact"] == pytest.approx((0.2, 0.8))
    assert bands["double_sided"] == pytest.approx((0.45, 0.45))
    # a folded path crosses a level three times; all three are found
    fold = pd.DataFrame({"omega_bar": [0.0, 1.0, 0.5, 1.5], "delta2_min": [0.0, 2.0, 0.0, 2.0]})
    assert studies.crossings(fold, "delta2_min", 1.0) == pytest.approx([0.5, 0.75, 1.0])
    assert np.isnan(studies.impact_bands(fold.assign(delta2_min=5.0), 1.0)["impact"][0])
    # a table of several cases, where the fixed-grid ones have no segment (NaN), is one segment each
    grid = pd.DataFrame({"omega_bar": [0.0, 1.0, 2.0], "delta2_min": [2.0, 0.0, 2.0], "segment": np.nan})
    assert studies.crossings(grid, "delta2_min", 1.0) == pytest.approx([0.5, 1.5])


def test_branch_gap_compares_sheet_by_sheet_where_both_exist():
    grid = [0.0, 1.0, 2.0, 3.0]
    # branch a: one sheet everywhere but 3.0; b: three sheets at 1.0 (a fold), none at 0.0
    a = [np.array([1.0]), np.array([2.0]), np.array([3.0]), np.array([])]
    b = [np.array([]), np.array([5.0, 2.1, -4.0]), np.array([3.5]), np.array([9.0])]
    g = studies.branch_gap(a, b, grid)
    # at 1.0 every sheet of b is compared with its nearest of a: |5 - 2| = 3 is the largest
    assert g.gap == pytest.approx(6.0) and g.at == 1.0   # |-4 - 2| = 6
    assert g.points == 2 and g.omega_range == (1.0, 2.0)
    assert np.isnan(studies.branch_gap([np.array([])], [np.array([1.0])], [0.0]).gap)


def test_an_hbm_branch_is_solved_on_every_sheet():
    """HBMSweep.at on the folded one-harmonic Duffing: three sheets, each on the analytic curve."""
    duff = dl.DuffingOscillator(gamma=1.0, F=0.3)
    sw = hbm.sweep(duff, (0.5, 2.5), harmonics=1, step=0.02, stability=False)
    assert len(sw.folds) == 2
    lo, hi = sorted(sw.folds)
    for w, sheets in ((0.8, 1), (0.5 * (lo + hi), 3), (2.45, 1)):
        sols = sw.at(w)
        assert len(sols) == sheets and all(s.omega_bar == w and s.success for s in sols)
        A = np.array([np.hypot(*s.coefficients[0, 1:3]) for s in sols])
        np.testing.assert_allclose(duff.one_harmonic_residual(A, w * duff.omega_ref), 0.0, atol=1e-8)
        assert len(np.unique(np.round(A, 6))) == sheets
    assert sw.at(2.6) == []
    vals = studies.branch_values(sw, [0.8, 2.6], ["x_max"])["x_max"]
    assert vals[0].size == 1 and vals[1].size == 0



def test_a_branch_at_one_of_its_points_and_never_across_a_restart():
    """HBMSweep.at keeps a path point at its own omega_bar (as it is, before the pairs' sheets), and no
    pair of points of two segments (a restart) gives a sheet."""
    duff = dl.DuffingOscillator(gamma=1.0, F=0.3)
    sw = hbm.sweep(duff, (0.5, 2.5), harmonics=1, step=0.02, stability=False)
    k = len(sw.points) // 3
    q = sw.points[k]
    assert sw.at(q.omega_bar)[0] is q
    w = 0.5 * (sw.points[k].omega_bar + sw.points[k + 1].omega_bar)
    n = len(sw.at(w))
    cut = dataclasses.replace(sw, segments=[0] * (k + 1) + [1] * (len(sw.points) - k - 1))
    assert len(cut.at(w)) == n - 1

def test_branch_values_of_a_fixed_grid_sweep(linear2):
    nsw = dl.ns.sweep(linear2, [1.0, 1.1], steps_per_period=512)
    v = studies.branch_values(nsw, [1.0, 1.05, 1.1], ["x1_max"])["x1_max"]
    assert [x.size for x in v] == [1, 0, 1]



def test_branch_values_of_a_table_keep_every_row_at_a_frequency_in_order():
    """A table's rows at one omega_bar (the sheets of a folded branch, in path order) are each a value;
    a frequency the table lacks gives none, and a missing value (None) is NaN."""
    df = pd.DataFrame({"omega_bar": [1.0, 1.1, 1.1, 1.1, 1.2], "y": [1.0, 3.0, 2.0, None, 5.0]})
    df.attrs["units"] = {"omega_bar": "-", "y": "m"}
    v = studies.branch_values(df, [1.1, 1.0, 1.15], ["y"])["y"]
    assert [x.dtype for x in v] == [np.float64] * 3
    np.testing.assert_array_equal(v[0], [3.0, 2.0, np.nan])
    np.testing.assert_array_equal(v[1], [1.0])
    assert v[2].size == 0

# -- the phase verdicts ---------------------------------------------------------------
def spectrum(single, double):
    rows = [{"omega_bar": w, "harmonic": k, "phase_diff_rad": d}
            for w, diffs in ((0.825, single), (1.0, double)) for k, d in enumerate([0.0] + diffs)]
    return pd.DataFrame(rows)


@pytest.mark.parametrize("single,double,rule,expected", [
    ([0.0, 0.05, 0.1, 0.2, 0.3, -0.5], [0.5, 0.5, 0.5, 0.5, 0.5, 0.5], "all", (True, True)),
    ([0.0, 0.05, 0.2, 0.2, 0.3, 0.5], [0.5, 0.5, 0.5, 0.5, 0.5, 0.5], "all", (False, True)),
    ([0.0, 0.0, 0.0, 0.0, 0.3, 0.5], [0.05, 0.5, 0.5, 0.5, 0.5, 0.5], "all", (False, False)),
    ([0.0, 0.0, 0.0, 0.3, 0.3, 0.5], [0.05, 0.5, -0.5, 0.5, 0.5, 0.5], "but_first", (True, True)),
    ([0.0, 0.0, 0.0, 0.3, 0.3, 0.5], [0.5, 0.5, 0.5, 0.5, 0.5, 0.5], "but_first", (True, False)),
])
def test_phase_verdicts(single, double, rule, expected):
    rows = hbm_vs_ns._phase_verdicts(spectrum(single, double), 0.825, 1.0,
                                     ("fig11_phase_single", "fig11_phase_double"), rule)
    assert tuple(r["status"] == "reproduced" for r in rows) == expected


# -- the paper's tables and our pattern ------------------------------------------------------
def test_paper_tables_come_from_the_data_files():
    t3 = studies.paper_table3()
    assert t3[("I", 6)] and not t3[("II", 8)] and t3[("III", 12)]
    assert studies.paper_table4() == pytest.approx({6: 1e-10, 8: 1e-6, 10: 2e-6, 12: 3e-6})


def test_table3_pattern_counts_the_cells_that_agree():
    from driveline.studies.feasibility_study import table3_pattern

    runs = pd.DataFrame([{"model": m, "harmonics": N, "accomplished": N == 6 or m.startswith("III")}
                         for m in ("I", "II", "III", "III at Table 4") for N in (6, 8, 10, 12)])
    runs.loc[(runs["model"] == "III") & (runs["harmonics"] > 6), "accomplished"] = False
    # Model III's column is read from the rows at the Table 4 eps2, unless told otherwise
    assert table3_pattern(runs, (6, 8, 10, 12)) == ("I: Oxxx; II: Oxxx; III: OOOO", 12, 12)
    assert table3_pattern(runs, (6, 8, 10, 12), model_iii="III") == ("I: Oxxx; II: Oxxx; III: Oxxx", 9, 12)
    runs.loc[(runs["model"] == "II") & (runs["harmonics"] == 8), "accomplished"] = True
    runs = runs[~((runs["model"] == "III at Table 4") & (runs["harmonics"] == 12))]
    assert table3_pattern(runs, (6, 8, 10, 12)) == ("I: Oxxx; II: OOxx; III: OOO?", 10, 12)


# -- the bisection of Fig. 13 --------------------------------------------------------------------
def test_contact_loss_bisection_brackets_the_sign_change(p):
    out = studies.contact_loss_eps2(p, omega_bars=(0.6,), rtol=0.02)
    r = out.iloc[0]
    assert r["failure"] == "" and np.isfinite(r["eps2_m"])

    def margin(e):
        sol = hbm.solve(dl.Driveline(p.replace(eps2=e)), 0.6, 6, stability=False)
        assert sol.success
        return sol.stats()["delta2_max"] - 0.5 * p.b

    assert margin(r["eps2_m"]) < 0 <= margin(r["eps2_m"] - r["bracket_m"])
    assert r["bracket_m"] <= 0.021 * r["eps2_m"]
    # outside the bracket: reported, not invented
    none = studies.contact_loss_eps2(p, omega_bars=(0.6,), bracket=(1e-8, 2e-8))
    assert np.isnan(none["eps2_m"].iloc[0]) and "no sign change" in none["failure"].iloc[0]


# -- the feasibility protocol -------------------------------------------------------------------
def test_protocol_accomplishes_the_six_harmonic_model_III_sweep(p):
    v = studies.feasibility(dl.Driveline(p), 6, "arclength")
    assert v["accomplished"], v["reason"]
    assert v["omega_bar_reached"] == 1.5 and v["status"] == 0
    assert v["max_residual"] <= 1e-10


def test_natural_protocol_stops_at_the_first_failure_and_is_diagnosed(p):
    v = studies.feasibility(dl.Driveline(p, dl.ModelI), 8, "natural")
    assert not v["accomplished"] and v["status"] == 6
    sw = v["sweep"]
    assert len(sw.failures) == 1
    assert v["omega_bar_reached"] == pytest.approx(sw.failures[0].omega_bar)
    a = studies.feasibility(dl.Driveline(p, dl.ModelI), 8, "arclength")
    assert not a["accomplished"] and a["status"] == 2 and a["omega_bar_reached"] < 1.5
    diag = studies.failure_diagnosis([v, a])
    assert len(diag) == 1 and diag["model"].iloc[0] == "I"   # natural runs are not diagnosed
    # the switch width is the diagnosed model's own (1/sigma_g), in sample spacings
    last = a["sweep"].points[-1]
    X = last.hb.time_samples(last.coefficients.ravel())[1]
    spacing = np.max(np.abs(np.diff(np.append(X, X[0]))))
    assert diag["switch_width_in_sample_spacings"].iloc[0] == pytest.approx(1 / p.sigma_g / spacing)
