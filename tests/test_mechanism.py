"""The why-HBM-fails study's tests (driveline.studies.mechanism): Hill against the monodromy on a Duffing
oscillator's three sheets, the classification of a crossing multiplier, the location of changes against
folds, and the findings and verdicts formatted from the tables."""

import re

import numpy as np
import pandas as pd
import pytest

import driveline as dl
from driveline import hbm
from driveline.studies import Study
from driveline.studies import mechanism as me


@pytest.fixture(scope="module")
def duffing():
    duff = dl.DuffingOscillator(gamma=1.0, F=0.3)
    sw = hbm.sweep(duff, (0.5, 2.5), harmonics=9, step=0.02, stability="every")
    assert sw.success
    return duff, sw, hbm.locate_folds(sw)


def test_hill_count_equals_the_monodromy_on_every_sheet_of_the_duffing(duffing):
    duff, sw, folds = duffing
    mids = me.between_folds(sw, folds)
    assert len(mids) == 1   # one stretch with three sheets, between the two folds
    hc = me.hill_check(duff, sw, (1.0,) + mids, steps_per_period=512)
    one, three = hc[hc["omega_bar"] == 1.0], hc[hc["omega_bar"] == mids[0]]
    assert len(one) == 1 and len(three) == 3 and (three["sheets"] == 3).all()
    assert hc["ns_converged"].all() and hc["agree"].all() and hc["same_orbit"].all()
    # Hill against the monodromy along the HBM orbit itself: the full spectra, and no multiplier twice
    assert hc["hill_agrees_orbit"].all() and (hc["orbit_mult_diff"] < 1e-6).all() and (hc["hill_duplicates"] == 0).all()
    assert (hc["orbit_unstable"] == hc["hill_unstable"]).all()
    assert (hc["orbit_distance_scaled"] == hc["orbit_distance_x"]).all()   # one coordinate, x_scale 1
    # the middle sheet is unstable by one multiplier, by Hill and by the shooting orbit's monodromy
    assert list(three["hill_unstable"]) == [0, 1, 0] == list(three["ns_unstable"])
    # three distinct orbits of the time integration where the harmonic balance has three sheets
    assert (three["ns_orbits"] == 3).all() and sorted(three["ns_orbit"]) == [0, 1, 2]
    np.testing.assert_allclose(three["hill_max_abs"], three["ns_max_abs"], rtol=1e-3)


@pytest.mark.parametrize("mu, kind", [(1.0001, "fold"), (np.exp(0.05j), "fold"), (-1.0, "period doubling"),
                                      (np.exp(3.1j), "period doubling"), (np.exp(1.0j), "Neimark-Sacker"),
                                      (1.2 * np.exp(-2.0j), "Neimark-Sacker")])
def test_a_crossing_multiplier_is_classified_by_its_argument(mu, kind):
    assert me.crossing_kind(mu) == kind


def test_changes_are_located_against_the_folds():
    ch = pd.DataFrame({"omega_bar": [1.0, 1.5, 2.0], "multiplier_abs": [1.0, 1.0, 0.98],
                       "multiplier_arg_rad": [0.0, np.pi, 1.0]})
    folds = pd.DataFrame({"omega_bar": [1.00005, 1.6]})
    out = me.classify_changes(ch, folds, tol=1e-4)
    assert list(out["kind"]) == ["fold", "period doubling", "Neimark-Sacker"]
    np.testing.assert_allclose(out["fold_distance"], [5e-5, 0.1, 0.4])
    assert list(out["at_fold"]) == [True, False, False]
    assert list(out["crossing_resolved"]) == [True, True, False]
    none = me.classify_changes(ch, pd.DataFrame(columns=["omega_bar"]))
    assert none["fold_distance"].isna().all() and not none["at_fold"].any()


def test_the_stops_table_writes_to_csv(tmp_path):
    stops = pd.DataFrame({"newton_history_rel": [[1.0, 0.5], [2.0]], "exact_grazing_between": [True, False],
                          "hbm_grazing_between": [False, False], "mechanism": ["fold", "iterations"]})
    out = me.stops_table(stops)
    assert list(out["newton_history_rel"]) == ["1 0.5", "2"]
    assert list(out["grazing_in_step"]) == [True, False]
    out.to_csv(tmp_path / "s.csv", index=False)
    assert pd.read_csv(tmp_path / "s.csv")["newton_history_rel"].tolist() == ["1 0.5", "2"]


def _study():
    failures = pd.DataFrame({
        "procedure": ["base"] * 3 + ["200 iterations"], "model": ["I", "II", "III", "III"],
        "harmonics": [8, 8, 10, 12], "omega_bar_failed": [0.855, 0.855, 0.87, 0.865],
        "mechanism": ["iterations", "iterations", "fold", "fold"],
        "grazing_in_step": [True, False, True, True], "grazing_crossed": [True, False, False, False],
        "exact_grazing_distance": [0.001, 0.02, 0.003, 0.004]})
    folds = pd.DataFrame({"harmonics": [8, 8, 10, 10, 10, 10], "omega_bar": [1.07, 1.08, 1.0, 1.01, 1.1, 1.11]})
    bif = pd.DataFrame({"harmonics": [8, 8, 10], "omega_bar": [1.07, 1.08, 1.05], "kind": ["fold", "fold",
                        "Neimark-Sacker"], "fold_distance": [0.0, 0.0, 0.04], "at_fold": [True, True, False],
                        "crossing_resolved": [True, True, False]})
    hill = pd.DataFrame({"harmonics": 8, "omega_bar": [0.8, 1.075, 1.075, 1.075], "sheet": [0, 0, 1, 2],
                         "sheets": [1, 3, 3, 3], "hill_unstable": [0, 0, 1, 0], "ns_unstable": [0, 0, 0, 0],
                         "ns_converged": True, "same_orbit": True, "agree": [True, True, False, True],
                         "ns_orbits": [1, 1, 1, 1], "hill_agrees_orbit": True,
                         "orbit_abs_diff": [1e-3, 2e-3, 4e-3, 1e-3]})
    sheets = pd.DataFrame({"harmonics": [6, 8, 10], "omega_bar": 1.0, "sheets": [1, 3, 3]})
    grazing = pd.DataFrame({"omega_bar": [0.78, 0.86, 1.1], "events_before": [0, 1, 2], "events_after": [1, 2, 1]})
    frames = {"failures": failures, "folds": folds, "bifurcations": bif, "hill_check": hill, "sheets": sheets,
              "grazing": grazing}
    settings = {"harmonics": [6, 8, 10], "fold_match": me.FOLD_MATCH, "same_orbit": me.SAME_ORBIT}
    return Study("why", frames, me.why_claims(frames, (6, 8, 10)), settings)


def test_the_findings_are_the_tables_numbers():
    s = _study()
    text = me.findings(s)
    assert "stop 4 times over Models I, II, III" in text
    assert "At 2 of the stops the first fold" in text and "at 2 a remedy passes" in text
    assert "3 distinct events (N, omega_bar)" in text and "0 of them every model's" in text
    assert "3 grazings" in text and "Of the 4 stops, 1 have no grazing" in text
    assert "at 1 a grazing lies inside it and a remedy steps across" in text and "2 have a grazing" in text
    assert "0 times at N = 6, 2 times at N = 8, 4 times at N = 10" in text
    assert "changes 3 times" in text and "2 fold, 1 Neimark-Sacker" in text and "2 of the 3 lie within" in text
    assert "not every stability change is a fold" in text
    assert "equals the shooting orbit's monodromy's at 3 of 4" in text and "every disagreement (1)" in text
    assert "along the HBM orbit itself" in text and "at 4 of 4 solutions" in text
    # no number in the prose that is not in a table or a setting
    assert not re.search(r"\bnan\b", text)


def test_the_verdicts_follow_the_tables():
    c = _study().claims.set_index("claim")
    assert c.loc["natural_stops_mechanisms", "status"] == "confirmed"
    assert c.loc["natural_stops_not_grazing", "status"] == "refuted"          # its criterion fails: refuted
    assert c.loc["natural_stops_not_grazing", "ours"].startswith("1 of 3 distinct stop events (2 of 4 stops")
    assert c.loc["natural_stops_mechanisms", "ours"].startswith("3 distinct stop events")
    assert c.loc["stability_changes_are_folds", "status"] == "refuted"
    # scored on the monodromy along the HBM orbit (all four agree), not on the shooting orbit's (3 of 4)
    assert c.loc["hill_matches_monodromy", "status"] == "confirmed"
    assert "HBM orbit itself at 4 of 4 solutions" in c.loc["hill_matches_monodromy", "ours"]
    assert "shooting orbit at 3 of 4" in c.loc["hill_matches_monodromy", "ours"]
    assert c.loc["folds_grow_with_N", "status"] == "confirmed"
    assert set(c["status"]) <= {"confirmed", "refuted"}


def test_the_hill_tolerance_is_the_claims():
    from driveline.claims import load_claims

    assert me.HILL_MATCH == load_claims()["hill_matches_monodromy"].threshold


def test_the_hill_verdict_fails_when_hill_and_the_hbm_orbit_disagree():
    s = _study()
    hill = s.frames["hill_check"].assign(hill_agrees_orbit=[True, True, False, True])
    frames = {**s.frames, "hill_check": hill}
    c = me.why_claims(frames, (6, 8, 10)).set_index("claim")
    assert c.loc["hill_matches_monodromy", "status"] != "confirmed"   # (the word for a failure is claims.py's)
    assert "HBM orbit itself at 3 of 4 solutions" in c.loc["hill_matches_monodromy", "ours"]
    # a table without the monodromy along the HBM orbit (read back from older results) cannot confirm it
    old = me.why_claims({**s.frames, "hill_check": s.frames["hill_check"].drop(
        columns=["hill_agrees_orbit", "orbit_abs_diff"])}, (6, 8, 10)).set_index("claim")
    assert old.loc["hill_matches_monodromy", "status"] != "confirmed"


def test_stops_that_share_a_frequency_are_one_event():
    """Models I and II stopping at N = 8, 0.855 under one procedure, and III there under another, are one
    event; an event is attributed and not grazing only when every one of its stops is."""
    st = pd.DataFrame({"procedure": ["base", "base", "200 iterations", "base"], "model": ["I", "II", "III", "III"],
                       "harmonics": [8, 8, 8, 10], "omega_bar_failed": [0.855, 0.855, 0.855 + 1e-12, 0.87],
                       "mechanism": ["iterations", "unattributed", "iterations", "fold"],
                       "grazing_in_step": [True, False, False, True], "grazing_crossed": [True, False, False, False],
                       "fold_between": [False, False, False, True]})
    ev = me.stop_events(st)
    assert list(ev["harmonics"]) == [8, 10] and list(ev["rows"]) == [3, 1]
    first = ev.iloc[0]
    assert first["models"] == "I, II, III" and first["procedures"] == 2
    assert first["mechanisms"] == "iterations; unattributed" and not first["attributed"] and first["not_grazing"]
    assert ev.iloc[1]["attributed"] and not ev.iloc[1]["not_grazing"] and ev.iloc[1]["fold_between"]
    assert list(me.stop_events(st.iloc[:0]).columns) == me.EVENT_COLUMNS


def test_a_fold_is_grazing_born_when_a_crossing_change_lies_near_it():
    changes = pd.DataFrame({"index": [1, 5, 9, 14], "omega_bar": [0.90, 0.91, 0.92, 0.93], "segment": 0,
                            "count_before": [0, 2, 4, 2], "count_after": [2, 4, 2, 0]})
    folds = pd.DataFrame({"omega_bar": [0.91 + 1e-5, 0.925], "segment": 0, "harmonics": 8})
    out, spacing = me.fold_grazing(folds, changes)
    assert spacing == pytest.approx(0.01)
    np.testing.assert_allclose(out["crossing_change_distance"], [1e-5, 0.005], rtol=1e-9)
    frames = {"failures": pd.DataFrame(), "bifurcations": pd.DataFrame(), "hill_check": pd.DataFrame(),
              "folds": out.assign(crossing_change_spacing=spacing)}
    c = me.why_claims(frames, (8,)).set_index("claim")
    assert c.loc["folds_born_of_grazing", "status"] == "refuted"               # the second is 0.5 spacing away
    assert c.loc["folds_born_of_grazing", "ours"].startswith("0 of 1 settings: N=8: 1 of 2 folds")
    near = {**frames, "folds": out.iloc[:1].assign(crossing_change_spacing=spacing)}
    assert me.why_claims(near, (8,)).set_index("claim").loc["folds_born_of_grazing", "status"] == "confirmed"


def test_crossing_changes_count_the_truncated_orbits_crossings_of_the_flanks():
    """A branch whose delta2(t) = a sin(t) grows through b/2: the count goes 0 -> 4 (two crossings of each
    flank a period) where a passes b/2."""
    from types import SimpleNamespace

    h = 1.0
    t = np.linspace(0, 2 * np.pi, 512, endpoint=False)
    amps = [0.5, 0.8, 1.2, 1.5]
    pts = [SimpleNamespace(omega_bar=0.9 + 0.01 * i,
                           time_history=lambda n, a=a: pd.DataFrame({"delta2": a * np.sin(t)}))
           for i, a in enumerate(amps)]
    sw = SimpleNamespace(points=pts, to_frame=lambda: pd.DataFrame({"segment": [0, 0, 0, 0]}))
    ch = me.crossing_changes(sw, h, n_time=512)
    assert list(ch["index"]) == [1] and ch["omega_bar"].iloc[0] == pytest.approx(0.915)
    assert (ch["count_before"].iloc[0], ch["count_after"].iloc[0]) == (0, 4)


def _refinement(own_selected, top_selected, top_spectrum):
    rows = []
    for (w, sh, kind), a, b, c in zip([(1.07, 0, "outer"), (1.07, 1, "middle")], own_selected, top_selected,
                                      top_spectrum):
        for N, nt, sel, spec in ((8, 512, a, 0.6), (8, 8192, a, 0.6), (205, 16384, b, c)):
            rows.append({"harmonics": 8, "omega_bar": w, "sheet": sh, "sheets": 3, "sheet_kind": kind,
                         "orbit_abs_diff": a, "contact_harmonic": 81.9, "perturbation_harmonics": N, "n_time": nt,
                         "spectrum_distance": spec, "contains": spec <= me.HILL_MATCH, "selected_abs_diff": sel})
    return pd.DataFrame(rows)


@pytest.mark.parametrize("own, top, spectrum, status", [
    ((0.6, 60.0), (0.01, 0.03), (0.02, 0.01), "confirmed"),
    ((0.6, 60.0), (0.7, 0.03), (0.02, 0.01), "partly confirmed"),      # resolved, but the selection misses
    ((0.6, 60.0), (0.7, 0.6), (0.3, 0.2), "refuted"),                  # not resolved by the perturbation's N
], ids=["resolved", "selection-misses", "not-resolved"])
def test_the_truncation_verdict_is_decided_by_the_refinement(own, top, spectrum, status):
    s = _study()
    frames = {**s.frames, "hill_refinement": _refinement(own, top, spectrum)}
    c = me.why_claims(frames, (6, 8, 10)).set_index("claim")
    assert c.loc["hill_mismatch_is_truncation", "status"] == status
    assert "N = 8, omega_bar 1.07, sheet 1 (middle)" in c.loc["hill_mismatch_is_truncation", "ours"]
    text = me.findings(Study("why", frames, c.reset_index(), s.settings))
    agree = sum(t <= me.HILL_MATCH and p <= me.HILL_MATCH for t, p in zip(top, spectrum))
    assert f"agree with the monodromy's at {agree} of 2" in text and "Why Hill and the monodromy disagree" in text


def test_the_truncation_claims_tolerance_is_the_hill_match():
    from driveline.claims import load_claims

    assert me.HILL_MATCH == load_claims()["hill_mismatch_is_truncation"].threshold
