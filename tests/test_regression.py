"""The regression comparison itself: tables by tolerance, sweeps by curve distance."""

import shutil

import numpy as np
import pandas as pd

from driveline import REPO_ROOT
from driveline.regression import compare_curves, compare_dirs, compare_frames, compare_settings


def test_regression_check_detects_a_perturbed_and_a_missing_file(tmp_path):
    ref = REPO_ROOT / "data" / "results"
    new = tmp_path / "new"
    shutil.copytree(ref, new)
    assert compare_dirs(new, ref) == {}
    df = pd.read_csv(new / "fig04_eps1.csv")
    df.loc[3, "eps1_m"] *= 1 + 1e-4            # beyond the quantities' tolerance (1e-6)
    df.to_csv(new / "fig04_eps1.csv", index=False)
    (new / "fig03_curves.csv").unlink()
    diffs = compare_dirs(new, ref)
    assert set(diffs) == {"fig04_eps1.csv", "fig03_curves.csv"}
    assert "eps1_m" in diffs["fig04_eps1.csv"][0]
    assert compare_frames(df[["n"]], df) != []


def test_the_regression_check_compares_each_chapters_settings(tmp_path):
    import json

    ref = REPO_ROOT / "data" / "results"
    new = tmp_path / "new"
    shutil.copytree(ref, new)
    st = json.loads((new / "table3_settings.json").read_text())
    st["harmonics"] = st["harmonics"][:-1]                     # a study computed with other settings
    (new / "table3_settings.json").write_text(json.dumps(st))
    (new / "fig03_settings.json").unlink()
    diffs = compare_dirs(new, ref)
    assert set(diffs) == {"table3_settings.json", "fig03_settings.json"}
    assert diffs["table3_settings.json"] == [f"harmonics: {len(st['harmonics'])} entries vs "
                                             f"{len(st['harmonics']) + 1} in the reference"]
    assert diffs["fig03_settings.json"] == ["not regenerated (missing from the new results)"]
    # the rules: numbers within rtol (NaN equal to NaN), the rest exactly, every key on both sides
    ref_s = {"a": 1.0, "b": [1, "x", True, None], "c": {"d": float("nan")}}
    assert compare_settings({"a": 1.0 + 1e-12, "b": [1, "x", True, None], "c": {"d": float("nan")}}, ref_s) == []
    assert compare_settings({"a": 1.001, "b": [1, "y", 1, None], "c": {}, "e": 0}, ref_s) == [
        "the settings: key 'e' not in the reference", "a: 1.001 vs 1.0 in the reference",
        "b[1]: 'y' vs 'x' in the reference", "b[2]: 1 vs True in the reference", "c: key 'd' missing"]


def test_sweep_regression_is_by_curve_distance(tmp_path):

    ref = pd.read_csv(REPO_ROOT / "data" / "results" / "fig07_sweep.csv")
    # the same curves with every point slid a quarter of the way to the next
    # one (a continuation that placed its points differently): no difference
    moved = ref.copy()
    num = [c for c in ref.columns if pd.api.types.is_float_dtype(ref[c])]
    for case in ref["case"].unique():
        i = ref.index[ref["case"] == case]
        moved.loc[i[:-1], num] = 0.75 * ref.loc[i[:-1], num].to_numpy() + 0.25 * ref.loc[i[1:], num].to_numpy()
    assert compare_curves(moved, ref) == []
    # a bump of 3 % of the range in one curve is found
    bad = ref.copy()
    i = bad.index[(bad["case"] == "Model III") & (bad["omega_bar"].between(0.95, 1.0))]
    bad.loc[i, "delta2_mean"] += 0.03 * np.ptp(ref["delta2_mean"])
    diffs = compare_curves(bad, ref)
    assert diffs and "Model III, delta2_mean" in diffs[0]
    # and so is a missing stretch of a curve
    cut = ref.drop(ref.index[(ref["case"] == "Model I") & ref["omega_bar"].between(0.8, 0.9)])
    assert any("Model I" in d for d in compare_curves(cut, ref))


def test_infinities_match_only_themselves():
    ref = pd.DataFrame({"d": [np.inf, 1.0, -np.inf, np.nan]})
    assert compare_frames(ref.copy(), ref) == []
    for i, v in ((0, 1e300), (2, np.inf), (1, np.inf), (3, 0.0)):
        bad = ref.copy()
        bad.loc[i, "d"] = v
        assert compare_frames(bad, ref) != [], (i, v)


def test_curve_distance_is_the_brute_force_distance_to_every_segment():
    from driveline.regression import curve_distance

    rng = np.random.default_rng(3)
    # a random walk with steps over four decades, a zero-length segment and one long jump
    steps = rng.normal(size=(400, 2)) * 10.0 ** rng.uniform(-3, 1, (400, 1))
    poly = np.cumsum(np.vstack([steps[:200], [[0.0, 0.0]], [[300.0, -50.0]], steps[200:]]), axis=0)
    # points off the polyline, next to it, and on its vertices (at distance 0 without a segment search)
    pts = np.vstack([rng.normal(size=(300, 2)) * 30, poly[::7] + 1e-3, poly[3::11]])
    a, ab = poly[:-1], np.diff(poly, axis=0)
    L2 = np.where((ab ** 2).sum(1) > 0, (ab ** 2).sum(1), 1.0)
    ap = pts[:, None] - a[None]
    t = np.clip((ap * ab).sum(-1) / L2, 0, 1)
    brute = np.sqrt(((ap - t[..., None] * ab) ** 2).sum(-1)).min(1)
    assert np.allclose(curve_distance(pts, poly), brute, rtol=1e-12, atol=1e-12)
    assert np.allclose(curve_distance(pts, poly[:1]), np.linalg.norm(pts - poly[0], axis=1))
    assert np.all(curve_distance(poly[3::11], poly) == 0.0)


def test_diagnostics_are_compared_by_presence_only():
    """A failing Newton's stopping point, its Jacobian's condition and its iterations change with the last bits
    of the arithmetic: any value where the reference has one passes; a value missing, or one where the
    reference has none, is named; the results beside them are still compared to their tolerance."""
    from driveline.regression import DIAGNOSTIC_COLUMNS, compare_frames

    assert {"iterations", "stop_cond", "why_not"} <= DIAGNOSTIC_COLUMNS
    ref = pd.DataFrame({"err": [0.1, 0.2], "iterations": [43, 60], "stop_cond": [np.nan, 5.5e8],
                        "why_not": ["", "stops at 0.2, condition 5.5e+08"]})
    moved = ref.assign(iterations=[46, 60], stop_cond=[np.nan, 7.9e8], why_not=["", "stops at 0.21, condition 7.9e+08"])
    assert compare_frames(moved, ref) == []
    gone = ref.assign(stop_cond=[np.nan, np.nan])
    assert any("diagnostic column 'stop_cond', row 1" in d for d in compare_frames(gone, ref))
    extra = ref.assign(why_not=["stops", "stops at 0.2, condition 5.5e+08"])
    assert any("diagnostic column 'why_not', row 0" in d for d in compare_frames(extra, ref))
    assert any("column 'err'" in d for d in compare_frames(ref.assign(err=[0.1, 0.3]), ref))


def test_each_kind_of_column_has_its_own_criterion():
    from driveline.regression import column_kind

    assert [column_kind(c) for c in ("delta2_max", "err_delta1_max", "max_residual", "points", "stop_cond",
                                     "index", "orbit_distance_delta2", "bracket", "cusp_bracket_log10")] == [
        "quantity", "error", "residual", "count", "diagnostic", "diagnostic", "error", "bracket", "error"]
    ref = pd.DataFrame({"delta2_max": [5.0e-5, 4.0e-5], "err_delta1_max": [1.55e-14, 3.3e-5],
                        "max_residual": [5.2746e-11, 2e-3], "points": [4641, 120], "bracket": [6.94e-10, 3e-17]})
    # another CPU: last digits of a quantity, round-off of an error, a converged residual, a path's points,
    # a bisection to 1e-9 whose halvings fell elsewhere (the exact branch's grazing at row 17 of its table)
    other = pd.DataFrame({"delta2_max": [5.0e-5 * (1 + 3e-9), 4.0e-5], "err_delta1_max": [4.6e-14, 3.3e-5 * (1 + 2e-4)],
                          "max_residual": [5.2745e-11, 2.5e-3], "points": [4710, 124], "bracket": [8.18e-10, 2e-15]})
    assert compare_frames(other, ref) == []
    for col, bad in (("delta2_max", [5.0e-5 * (1 + 1e-5), 4.0e-5]), ("err_delta1_max", [1e-8, 3.3e-5]),
                     ("max_residual", [2e-5, 2e-3]), ("points", [4641, 200]),
                     ("bracket", [6.94e-10, 1e-6])):   # a bisection that stopped short of its tolerance
        diffs = compare_frames(ref.assign(**{col: bad}), ref)
        assert len(diffs) == 1 and diffs[0].startswith(f"column {col!r}"), diffs


def test_verdicts_exactly_prose_numbers_as_displayed_and_messages_by_their_numbers():
    from driveline.regression import compare_text

    ref = pd.DataFrame({"status": ["reproduced"], "ours": ["1.0773 at N = 8; 0.0459 m"],
                        "reason": ["stopped at omega_bar = 0.865 (maximum number of Newton iterations reached)"]})
    same = ref.assign(ours=["1.0774 at N = 8; 0.0459 m"],
                      reason=["stopped at omega_bar = 0.865 (line search could not reduce the residual)"])
    assert compare_frames(same, ref) == []
    assert compare_frames(ref.assign(status=["partly reproduced"]), ref) != []
    assert compare_frames(ref.assign(ours=["1.0775 at N = 8; 0.0459 m"]), ref) != []    # two units
    assert compare_frames(ref.assign(ours=["1.0773 at N = 10; 0.0459 m"]), ref) != []
    assert compare_frames(ref.assign(ours=["1.0773 at N = 8; 0.0459 mm"]), ref) != []   # a word
    assert compare_frames(ref.assign(reason=["stopped at omega_bar = 0.87 (line search)"]), ref) != []
    assert compare_text("9.9e-11 and 3", "1.0e-10 and 3") and not compare_text("8.7e-11", "1.0e-10")
