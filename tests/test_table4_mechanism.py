"""Where Table 4's thresholds come from: the verdicts and the findings follow the cusp and stop tables."""

import numpy as np
import pandas as pd

from driveline.claims import load_claims
from driveline.studies import Study
from driveline.studies import feasibility_study as fs


def _cusps(cusp_over):
    rows = []
    for N, ratio in cusp_over.items():
        thr = 1e-6 * N / 8
        rows.append({"harmonics": N, "eps2_cusp_m": ratio * thr, "omega_bar_cusp": 1.0, "censored": False,
                     "folds_at_start": 2, "eps2_bisection_m": thr, "eps2_infeasible_below_m": thr / 1.07,
                     "cusp_over_bisection": ratio})
    return pd.DataFrame(rows)


def _stops(mechanisms):
    return pd.DataFrame([{"harmonics": N, "eps2_m": 1e-6, "omega_bar_failed": 1.05, "mechanism": m,
                          "passing": "iter_200" if m != "unattributed" else "", "fold_between": False,
                          "nearest_fold_distance": np.nan, "exact_grazing_between": False,
                          "tangent_omega_min_in_step": 0.01, "slope_d2min_max_abs_in_step_m": 1e-5,
                          "newton_outcome": "out of iterations"} for N, m in mechanisms.items()])


def _status(rows, claim):
    return next(r["status"] for r in rows if r["claim"] == claim)


def test_the_cusp_verdict_follows_where_the_cusp_lies_against_the_bracket():
    claims = load_claims()
    inside = fs.threshold_claims(_cusps({8: 0.97, 10: 0.99}), _stops({8: "iterations"}), claims)
    below = fs.threshold_claims(_cusps({8: 0.82, 10: 0.99}), _stops({8: "iterations"}), claims)
    assert _status(inside, "table4_threshold_is_cusp") == "confirmed"
    assert _status(below, "table4_threshold_is_cusp") != "confirmed"
    assert "0.82" in next(r["ours"] for r in below if r["claim"] == "table4_threshold_is_cusp")
    assert _status(inside, "table4_stop_below_threshold") == "confirmed"
    unatt = fs.threshold_claims(_cusps({8: 0.9}), _stops({8: "unattributed"}), claims)
    assert _status(unatt, "table4_stop_below_threshold") != "confirmed"


def _study(cusp_over, mechanisms):
    t = pd.DataFrame([{"family": "base", "procedure": "base", "harmonics": N, "eps2_min_m": 1e-6 * N / 8,
                       "eps2_infeasible_below_m": 1e-6 * N / 8 / 1.07, "at_smallest_tried": False,
                       "paper_eps2_m": 1e-6} for N in cusp_over])
    return Study("table4", {"min_eps2": t, "cusps": _cusps(cusp_over), "stops_below": _stops(mechanisms)},
                 pd.DataFrame(), {"natural": ["base"], "lo_m": 1e-10})


def test_the_findings_state_what_the_tables_hold():
    below = fs.table4_findings(_study({8: 0.82, 12: 0.88}, {8: "step or iterations", 12: "step or iterations"}))
    assert "The thresholds are not the cusps." in below and "0.82" in below and "0.88" in below
    assert "property of its step and iteration budget" in below
    inside = fs.table4_findings(_study({8: 0.97}, {8: "fold"}))
    assert "The thresholds are the cusps." in inside and "property of its step" not in inside
    mixed = fs.table4_findings(_study({8: 0.97, 10: 0.5}, {8: "fold"}))
    assert "at some N only" in mixed
