"""The response module: one table for every system and every solver (layer 1-2)."""

import numpy as np
import pandas as pd
import pytest

import driveline as dl
from driveline import hbm, ns, response


def systems():
    p = dl.DrivelineParams.paper()
    M = np.array([[2.0, 0.1], [0.1, 1.0]])
    lin = dl.LinearSystem(M, 0.1 * np.eye(2), np.array([[3.0, -1.0], [-1.0, 2.0]]),
                          dl.Excitation(mean=np.array([1.0, 0.5]), harmonics={1: np.array([1.0 + 0.5j, 0.0])}))
    return {
        "driveline": (dl.Driveline(p), 1.0),
        "clearance": (dl.ClearanceOscillator(m=1.0, c=0.05, k=1.0, backlash=dl.ModelIII(b=0.2, eps2=1e-3, n=4),
                                             F0=0.05, F1=0.15), 0.9),
        "duffing": (dl.DuffingOscillator(gamma=0.5, F=0.2), 1.2),
        "linear": (lin, 1.1),
    }


@pytest.mark.parametrize("name", list(systems()))
def test_frames_for_every_system_and_solver(name):
    sys_, w = systems()[name]
    cols = response.columns(sys_)
    h = hbm.solve(sys_, w, harmonics=5)
    r = ns.steady_state(sys_, w, steps_per_period=2048 if name != "driveline" else None)
    assert h.success and r.success, (h.message, r.message)
    sw = hbm.sweep(sys_, (w, w + 0.05), harmonics=5, stability=False)
    nsw = ns.sweep(sys_, [w, w + 0.05], steps_per_period=2048 if name != "driveline" else None)
    for df in (sw.to_frame(), nsw.to_frame()):
        assert list(df.columns)[:len(cols)] == cols
        assert set(df.attrs["units"]) == set(df.columns)
        assert not df[[c for c in cols if c.endswith(("_max", "_mean", "_min", "_rms"))]].isna().any().any()
    for sol in (h, r):
        th = sol.time_history()
        assert list(th.columns) == ["t"] + [o.name for o in sys_.outputs]
        assert th.attrs["units"]["t"] == "s"
        st = sol.stats()
        # refined extremes enclose the samples
        for o in sys_.outputs:
            if o.combination is not None and "max" in o.statistics:
                assert st[f"{o.column_stem}_max"] >= th[o.name].max() - 1e-12 * abs(th[o.name]).max()
                assert st[f"{o.column_stem}_min"] <= th[o.name].min() + 1e-12 * abs(th[o.name]).max()
    # HBM and NS agree on the statistics (5 harmonics: to a few per cent where the response is smooth)
    hs, rs = h.stats(), r.stats()
    for c in cols:
        if c.endswith(("_max", "_min")) and c.startswith(tuple(sys_.dof_names)):
            scale = max(abs(hs[c]), max(abs(v) for k, v in hs.items() if k.endswith("_max")))
            assert hs[c] == pytest.approx(rs[c], abs=0.05 * scale), c
    if sys_.regime_element is None:
        assert "regime" not in cols
    else:
        assert hs["regime"] in response.REGIMES


def test_columns_of_the_driveline_are_the_design():
    sys_, _ = systems()["driveline"]
    assert response.columns(sys_) == [
        "omega_bar", "delta1_max", "delta1_mean", "delta1_min", "delta2_max", "delta2_mean", "delta2_min",
        "delta2_rms", "force_max", "force_min", "regime", "converged", "stable", "iterations", "residual"]
    u = response.units(sys_)
    assert (u["delta1_max"], u["delta2_rms"], u["force_min"]) == ("rad", "m", "N")


@pytest.mark.parametrize("w_min,w_max,expected", [
    (0.6, 0.8, "no-impact"),       # pressed on the driving flank the whole period
    (0.2, 0.8, "single-sided"),    # leaves the driving flank, comes back
    (-0.6, 0.8, "double-sided"),   # reaches the back flank
    (-0.5, 0.8, "double-sided"),   # touches it exactly
    (0.5, 0.8, "no-impact"),       # touches b/2 from above: still in contact
    (-0.3, 0.3, "no-impact"),      # floats without touching either flank
])
def test_regimes_on_known_extremes(w_min, w_max, expected):
    assert response.classify_regime(w_min, w_max, 0.5) == expected


def test_statistics_of_a_known_periodic_solution():
    """A solution that is a known trigonometric polynomial: max, min, mean, RMS exactly."""
    class Known:
        system = dl.LinearSystem(np.eye(1), np.eye(1), np.eye(1), dl.Excitation(mean=np.zeros(1)))
        omega_bar, success, stable, iterations, residual = 1.0, True, True, 0, 0.0

        def samples(self):
            t = np.arange(1000) * 2 * np.pi / 1000
            x = 0.3 + np.cos(t) + 0.5 * np.sin(2 * t)
            return t, x[None], np.zeros((1, 1000))

        def extremes(self, c, samples=None):
            x = c @ (samples or self.samples())[1]
            return float(x.min()), float(x.max())

    st = response.stats(Known())
    t = np.linspace(0, 2 * np.pi, 200001)
    x = 0.3 + np.cos(t) + 0.5 * np.sin(2 * t)
    assert st["x1_mean"] == pytest.approx(0.3, abs=1e-12)
    assert st["x1_rms"] == pytest.approx(np.sqrt(0.09 + 0.5 + 0.125), rel=1e-12)
    assert st["x1_max"] == pytest.approx(x.max(), abs=1e-5)
    assert st["x1_min"] == pytest.approx(x.min(), abs=1e-5)
    row = response.row(Known())
    assert row["converged"] and row["omega_bar"] == 1.0
    df = response.frame(Known.system, [Known(), Known()], extra={"segment": [0, 1]})
    assert list(df["segment"]) == [0, 1] and df.attrs["units"]["segment"] == "-"
    assert isinstance(df, pd.DataFrame) and len(df) == 2


# -- one result and one sweep driver for every solver ----------------------------------------
COMMON = ("system", "omega_bar", "success", "status", "message", "period", "omega", "multipliers", "stable",
          "iterations", "nfev", "njev", "residual", "elapsed", "settings", "unstable_multipliers")


def test_every_solver_returns_the_same_result_fields(drv_exact, p):
    smooth = dl.Driveline(p)
    results = {"hbm": hbm.solve(smooth, 1.0, 6), "ns": ns.steady_state(smooth, 1.0),
               "exact": dl.exact.steady_state(drv_exact, 1.0)}
    for name, r in results.items():
        assert isinstance(r, response.PeriodicResult), name
        assert r.success and isinstance(r.status, response.Status), name
        for f in COMMON:
            assert hasattr(r, f), (name, f)
        assert r.period == pytest.approx(2 * np.pi / (1.0 * smooth.omega_ref))
        assert r.multipliers is not None and r.stable is not None, name
        assert r.stable == (r.unstable_multipliers == 0), name
        assert r.nfev >= 1 and r.elapsed > 0 and r.settings, name
        # the same multipliers in every solver's sense: the orbit is an attractor at omega_bar = 1
        assert np.max(np.abs(r.multipliers)) < 1.0, name
        assert list(r.time_history().columns) == ["t", "delta1", "delta2", "delta3", "F_gu"]
    # the HBM's multipliers are exp(exponents T)
    h = results["hbm"]
    np.testing.assert_allclose(h.multipliers, np.exp(h.exponents * h.period))
    with pytest.warns(DeprecationWarning):
        assert results["exact"].floquet_multipliers is results["exact"].multipliers


def test_one_point_sweep_driver_for_the_point_wise_solvers(drv_exact):
    """ns and exact sweep through response.point_sweep: up, down and independent give one table."""
    w = [0.6, 0.62, 0.64]
    for solver in (ns, dl.exact):
        up, down, ind = (solver.sweep(drv_exact if solver is dl.exact else dl.Driveline(drv_exact.params), w,
                                      direction=d) for d in ("up", "down", "independent"))
        assert isinstance(up, response.PointSweep) and up.success
        assert [q.omega_bar for q in down.points] == w[::-1]
        for other in (down, ind):
            a = up.to_frame().sort_values("omega_bar")["delta2_max"].to_numpy()
            b = other.to_frame().sort_values("omega_bar")["delta2_max"].to_numpy()
            np.testing.assert_allclose(a, b, rtol=1e-7)
    calls = []

    def solve(wb, previous):
        calls.append((wb, previous))
        return dl.exact.steady_state(drv_exact, wb, y0=None if previous is None else previous.start_state)

    pts, _ = response.point_sweep(solve, [0.61, 0.6], "up")
    assert [c[0] for c in calls] == [0.6, 0.61] and calls[0][1] is None and calls[1][1] is pts[0]
    with pytest.raises(ValueError, match="direction must be one of"):
        response.point_sweep(solve, [0.6], "sideways")
    with pytest.raises(ValueError, match="omega_bar must be a non-empty array of positive frequencies"):
        response.point_sweep(solve, [], "up")


def test_failures_are_one_record_type(p):
    nat = hbm.sweep(dl.Driveline(p, dl.ModelI), (0.84, 0.87), harmonics=8, method="natural", max_iter=40,
                    stability=False)
    assert nat.failures and all(isinstance(f, response.Failure) for f in nat.failures)
    d = nat.failures[0].as_dict()
    assert set(d) == {"omega_bar", "status", "message", "residual", "recovered"} and isinstance(d["status"], int)


@pytest.mark.parametrize("law", ["III", "I", "exact"])
def test_a_sweep_tables_rows_are_each_points_statistics_to_the_bit(p, law):
    # the table lists the statistic columns once, evaluates each output's extremes once for its max and
    # min, and takes the harmonic balance's positions without its velocities: the numbers of stats()
    system = {"III": dl.Driveline(p), "I": dl.Driveline(p.replace(sigma_g=1e8), dl.ModelI),
              "exact": dl.Driveline(p, dl.ExactBacklash)}[law]
    sw = dl.hbm.sweep(system, (0.8, 1.2), harmonics=8, stability=False)
    df = sw.to_frame()
    for i in range(0, len(sw.points), 7):
        q = sw.points[i]
        full = q.stats()
        assert {k: df[k].iloc[i] for k in full} == full
        t, X, V = q.samples()
        t2, X2, none = q._stat_samples()
        assert none is None and np.array_equal(t, t2) and np.array_equal(X, X2)
        # and the statistics by hand from the full samples: each output's extremes
        lo, hi = q.extremes(system.elements[0].direction, (t, X, V))
        assert (full["delta2_min"], full["delta2_max"]) == (lo, hi)
