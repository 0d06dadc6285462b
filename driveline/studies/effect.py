"""Beyond the paper: the backlash solved exactly, and what each smoothing costs against it.

Three studies:

* :func:`exact_reference`: the unsmoothed backlash (Eq. 4) swept by the
  event-driven exact solver, cross-checked at three frequencies against
  ``solve_ivp`` (DOP853, rtol 1e-13) with its contact events located;
* :func:`smoothing_convergence`: the smoothed models' numerical simulation
  converging to the exact solution as eps2 -> 0 (Model III) and sigma_g ->
  infinity (Models I and II), with the observed order; and the harmonic
  balance of the exact law converging as N grows;
* :func:`smoothing_effect`: for every smoothing model and parameter, and for
  the HBM at N = 6-12 and the NS, the error of the extremes of delta1,
  delta2 and F_gu against the exact solution over omega_bar in [0.5, 1.5],
  the error of the impact-band edges, and the computing time.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pandas as pd

from .. import exact, hbm, ns, parallel
from ..cache import cached
from ..claims import claims_frame, load_claims, verdict
from ..paper import Driveline
from ..params import DrivelineParams
from ..smoothing import ExactBacklash, ModelI, ModelII, ModelIII
from ._base import Study, branch_gap, branch_values, crossings, impact_bands, paper_params, require, sweep_frame

__all__ = ["exact_reference", "smoothing_convergence", "smoothing_effect", "SETTINGS", "observed_order"]

#: the frequencies of every comparison: the NS grid of the paper's Fig. 8
GRID = np.round(np.linspace(0.5, 1.5, 101), 12)

#: the extremes compared, and what each error is relative to
EXTREMES = {"delta1_max": "delta1 range", "delta1_min": "delta1 range", "delta2_max": "b/2",
            "delta2_min": "b/2", "force_max": "largest |F|", "force_min": "largest |F|"}


@cached
def exact_reference(params: DrivelineParams | None = None, check_at: tuple[float, ...] = (0.825, 1.0, 1.1)) -> Study:
    """The exact backlash swept up and down over the 101 frequencies, and its cross-check.

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    check_at : tuple[float, ...], optional
        The omega_bar values where the exact solution is checked against an independent reference; default
        ``(0.825, 1.0, 1.1)``.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    sys_ = Driveline(p, ExactBacklash)
    frames, sweeps = [], {}
    for d in ("up", "down"):
        sw = exact.sweep(sys_, GRID, direction=d)
        sweeps[d] = sw
        frames.append(sweep_frame(sw, f"exact {d}", method="exact", direction=d))
    rows, times = [], []
    for w in check_at:
        r = require(exact.steady_state(sys_, w), f"the exact steady state at omega_bar = {w}")
        ref = ns.reference_period(sys_, r.y0, w)
        scale = np.concatenate([sys_.x_scale, sys_.x_scale * w * sys_.omega_ref])
        same = len(ref["events"]) == len(r.events)
        if not same:
            t_err = np.nan             # different event counts: the event times cannot be paired
        elif len(r.events):
            t_err = float(np.max(np.abs(np.sort(r.events["t"].to_numpy()) - ref["events"]))) / ref["T"]
        else:
            t_err = 0.0
        rows.append({"omega_bar": w, "events_exact": len(r.events), "events_ivp": len(ref["events"]),
                     "event_time_error_per_period": t_err,
                     "state_error_scaled": float(np.max(np.abs(ref["y"] - r.y0) / scale)),
                     "multiplier_max": float(np.max(np.abs(r.multipliers)))})
        times.append({"what": f"one steady state at omega_bar = {w:g}: exact (shooting)", "seconds": r.elapsed})
        times.append({"what": f"one period at omega_bar = {w:g}: solve_ivp with events", "seconds": ref["seconds"]})
    check = pd.DataFrame(rows)
    df = pd.concat(frames, ignore_index=True)
    bands = impact_bands(frames[0], 0.5 * p.b)
    claims = load_claims()
    worst_t = float(np.nanmax(check["event_time_error_per_period"]))
    worst_y = float(check["state_error_scaled"].max())
    hyst = branch_gap(branch_values(sweeps["up"], GRID, ["delta2_max"])["delta2_max"],
                      branch_values(sweeps["down"], GRID, ["delta2_max"])["delta2_max"], GRID)
    out = [
        verdict("exact_vs_reference",
                f"event times within {worst_t:.1e} of the period, periodic states within {worst_y:.1e} "
                f"(scaled) at omega_bar = " + ", ".join(f"{w:g}" for w in check_at),
                holds=bool(worst_t <= claims["exact_vs_reference"].threshold
                           and worst_y <= claims["exact_vs_reference"].threshold
                           and (check["events_exact"] == check["events_ivp"]).all()),
                note="solve_ivp DOP853, rtol 1e-13, events located by it; "
                     f"{int(check['events_exact'].sum())} events compared",
                claims=claims),
        verdict("exact_band_low", bands["impact"][0], note="the exact sweep up: delta2_min crosses b/2",
                claims=claims),
        verdict("exact_band_high", bands["impact"][1], note="the exact sweep up: delta2_min crosses back above b/2",
                claims=claims),
        verdict("exact_double_low", bands["double_sided"][0],
                note=f"the exact sweep up: delta2_min crosses -b/2; up and down differ by at most "
                     f"{hyst.gap * 1e6:.2g} um in delta2_max", claims=claims),
        verdict("exact_double_high", bands["double_sided"][1],
                note="the exact sweep up: delta2_min crosses back above -b/2", claims=claims),
    ]
    timing = pd.DataFrame([{"what": f"exact sweep {d}, {len(GRID)} points", "seconds": s.elapsed}
                           for d, s in sweeps.items()] + times)
    return Study("exact", {"sweep": df, "check": check, "timing": timing}, claims_frame(out),
                 {"b_m": p.b, "check_at": list(check_at), "impact_band": bands["impact"],
                  "double_sided_band": bands["double_sided"]}, objects={"sweeps": sweeps})


def observed_order(x: np.ndarray, err: np.ndarray) -> float:
    """The slope of log(err) against log(x) by least squares (the observed order of convergence).

    Parameters
    ----------
    x : ndarray
        The smoothing parameter (eps2, or 1/sigma_g).
    err : ndarray
        The error at each value.

    Returns
    -------
    float
        The slope of log(err) against log(x) by least squares (the observed order of convergence).
    """
    x, err = np.asarray(x, dtype=float), np.asarray(err, dtype=float)
    ok = np.isfinite(err) & (err > 0)
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(x[ok]), np.log(err[ok]), 1)[0])


def _ns_task(params: DrivelineParams, key: str, value: float, omega_bar: float, ppm: int) -> dict[str, Any]:
    q = params.replace(eps2=value) if key == "III" else params.replace(sigma_g=value)
    cls = {"I": ModelI, "II": ModelII, "III": ModelIII}[key]
    r = ns.steady_state(Driveline(q, cls), omega_bar, points_per_mode=ppm, rtol=1e-10)
    st = r.stats() if r.success else {}
    return {"model": key, "parameter": "eps2_m" if key == "III" else "sigma_per_m", "value": value,
            "omega_bar": omega_bar, "success": r.success, **{k: st.get(k, np.nan) for k in EXTREMES},
            "seconds": r.elapsed}


def _hbm_exact_task(params: DrivelineParams, omega_bar: float, harmonics: tuple[int, ...], n_time: int) -> list[dict]:
    """The HBM of the exact law at one frequency for each N, from the exact orbit's truncated
    Fourier series (the HBM solution nearest the exact one; ``route`` "exact series"); failing
    that, from the previous N's solution ("previous N")."""
    sys_ = Driveline(params, ExactBacklash)
    ex = exact.steady_state(sys_, omega_bar)
    _, X_e, _ = ex.samples(n_time)
    st_e = ex.stats()
    scale = {"b/2": 0.5 * params.b, "delta1 range": st_e["delta1_max"] - st_e["delta1_min"],
             "largest |F|": max(abs(st_e["force_max"]), abs(st_e["force_min"]))}
    rows, prev = [], None
    for N in harmonics:
        t0 = time.perf_counter()
        hb = hbm.HarmonicBalance(sys_, N, n_time=n_time)
        Z0 = hbm.coefficients_of_samples(X_e, N)
        trunc = float(np.sqrt(np.mean((hb.time_samples(Z0.ravel())[1] - X_e[1]) ** 2)) / scale["b/2"])
        sol = hbm.solve(sys_, omega_bar, guess=Z0, homotopy=False, stability=False, max_iter=100, hb=hb)
        how = "exact series"
        if not sol.success and prev is not None:
            Z = np.zeros((sys_.ndof, 2 * N + 1))
            m = min(prev.shape[1], 2 * N + 1)
            Z[:, :m] = prev[:, :m]
            sol = hbm.solve(sys_, omega_bar, guess=Z, homotopy=False, stability=False, max_iter=100, hb=hb)
            how = "previous N"
        row = {"omega_bar": omega_bar, "harmonics": N, "n_time": n_time, "success": bool(sol.success),
               "route": how if sol.success else "", "rms_truncation_delta2_rel": trunc,
               "seconds": time.perf_counter() - t0}
        if sol.success:
            _, X, _ = sol.samples(n_time)
            st = sol.stats()
            row.update(rms_delta1_rel=float(np.sqrt(np.mean((X[0] - X_e[0]) ** 2)) / scale["delta1 range"]),
                       rms_delta2_rel=float(np.sqrt(np.mean((X[1] - X_e[1]) ** 2)) / scale["b/2"]),
                       **{f"err_{k}": abs(st[k] - st_e[k]) / scale[rel] for k, rel in EXTREMES.items()})
            prev = sol.coefficients
        rows.append(row)
    return rows


@cached
def smoothing_convergence(params: DrivelineParams | None = None, omega_bars: tuple[float, ...] = (0.825, 1.0),
                          eps2_values: tuple[float, ...] = (1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9),
                          sigmas: tuple[float, ...] = (1e6, 3e6, 1e7, 3e7, 1e8, 3e8, 1e9),
                          ppm: int = 192, harmonics: tuple[int, ...] = (6, 8, 10, 12, 16, 20, 25, 32, 40, 50, 64, 80, 100),
                          hbm_omega_bar: float = 1.0, n_time: int = 8192, workers: int | None = None) -> Study:
    """The smoothed NS against the exact solution as the smoothing vanishes, and the HBM of the exact law in N.

    NS at ``ppm`` steps per contact-mode period (fine enough that the step's
    error is below the smoothing's over most of the range); the errors of the
    extremes are against the exact steady state at the same frequency; the
    observed order is the least-squares slope in log-log of each error
    against eps2 (Model III) or 1/sigma_g (Models I and II).

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    omega_bars : tuple[float, ...], optional
        The operating points (omega_bar) of the NS convergence; default ``(0.825, 1.0)``.
    eps2_values : tuple[float, ...], optional
        The values of eps2 [m] compared.
    sigmas : tuple[float, ...], optional
        The values of sigma_g [1/m] compared.
    ppm : int, optional
        RK4 steps per period of the contact mode; default ``192``.
    harmonics : tuple[int, ...], optional
        The numbers of harmonics N of the HBM of the exact law.
    hbm_omega_bar : float, optional
        The omega_bar of the HBM convergence; default ``1.0``.
    n_time : int, optional
        AFT samples per period of that HBM; default ``8192``.
    workers : int or None, optional
        Processes for the independent sweeps; default ``$DRIVELINE_WORKERS``, else every core.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    sys_ex = Driveline(p, ExactBacklash)
    exact_st = {w: require(exact.steady_state(sys_ex, w), f"the exact steady state at {w}").stats()
                for w in omega_bars}
    tasks = [(p, "III", e, w, ppm) for e in eps2_values for w in omega_bars]
    tasks += [(p, key, s, w, ppm) for key in ("I", "II") for s in sigmas for w in omega_bars]
    with parallel.local_executor(workers) as ex:
        hb_future = ex.submit(_hbm_exact_task, p, hbm_omega_bar, harmonics, n_time) if ex is not None else None
        rows = parallel.run(_ns_task, tasks, ex)
        hb_rows = hb_future.result() if hb_future is not None else _hbm_exact_task(p, hbm_omega_bar, harmonics, n_time)
    conv = pd.DataFrame(rows)
    h = 0.5 * p.b
    for k, rel in EXTREMES.items():
        ref = conv["omega_bar"].map(lambda w, k=k: exact_st[w][k])
        scale = {"b/2": h, "delta1 range": conv["omega_bar"].map(
                     lambda w: exact_st[w]["delta1_max"] - exact_st[w]["delta1_min"]),
                 "largest |F|": conv["omega_bar"].map(
                     lambda w: max(abs(exact_st[w]["force_max"]), abs(exact_st[w]["force_min"])))}[rel]
        conv[f"err_{k}"] = (conv[k] - ref).abs() / scale
    orders = []
    for (m, w), g in conv.groupby(["model", "omega_bar"]):
        x = g["value"].to_numpy() if m == "III" else 1.0 / g["value"].to_numpy()
        orders.append({"model": m, "omega_bar": w, "smoothing": "eps2" if m == "III" else "1/sigma_g",
                       **{f"order_{k}": observed_order(x, g[f"err_{k}"].to_numpy())
                          for k in ("delta2_max", "delta2_min", "force_max")}})
    orders = pd.DataFrame(orders)
    hbc = pd.DataFrame(hb_rows)
    contact_harmonic = float(Driveline(p).natural_frequencies(True)[-1] / (hbm_omega_bar * p.f_N))
    claims = load_claims()
    o = orders[["order_delta2_max", "order_delta2_min"]].to_numpy()
    rows_v = [verdict(
        "smoothing_order",
        "observed order of the delta2 extremes' error: " + "; ".join(
            f"Model {r.model} at {r.omega_bar:g}: {r.order_delta2_max:.2f}, {r.order_delta2_min:.2f}"
            for r in orders.itertuples()),
        holds=bool(np.nanmin(o) >= claims["smoothing_order"].threshold),
        note=f"NS at {ppm} steps per contact-mode period against the exact solution; Model III over eps2 "
             f"{min(eps2_values):g}-{max(eps2_values):g} m, Models I, II over sigma_g {min(sigmas):g}-{max(sigmas):g} 1/m",
        claims=claims)]
    ok = hbc[hbc["success"]]
    rows_v.append(verdict(
        "hbm_exact_converges",
        "RMS error of delta2(t) against the exact orbit: " + ", ".join(
            f"N={r.harmonics}: {r.rms_delta2_rel * 100:.2g} %" for r in ok.itertuples())
        + "; failed: " + (", ".join(str(N) for N in hbc.loc[~hbc["success"], "harmonics"]) or "none"),
        holds=bool(len(ok) >= 2 and ok["rms_delta2_rel"].iloc[-1] < 0.1 * ok["rms_delta2_rel"].iloc[0]),
        note=f"omega_bar = {hbm_omega_bar:g}, {n_time} samples; the contact mode is harmonic "
             f"{contact_harmonic:.0f} of the excitation there: below it the truncation cannot represent "
             "the impacts", claims=claims))
    return Study("convergence", {"ns": conv.drop(columns=["seconds"]), "orders": orders,
                                 "hbm_exact": hbc.drop(columns=["seconds"])},
                 claims_frame(rows_v), {"omega_bars": list(omega_bars), "ppm": ppm, "b_m": p.b,
                                        "hbm_omega_bar": hbm_omega_bar, "contact_harmonic": contact_harmonic,
                                        "exact": {w: {k: exact_st[w][k] for k in EXTREMES} for w in omega_bars}})


#: the smoothing settings of the effect study: (model key, parameter name, value)
SETTINGS: tuple[tuple[str, str, float], ...] = (
    *(("III", "eps2", e) for e in (1e-9, 1e-8, 1e-7, 1e-6)),
    ("III", "n=4, eps2", 1e-8),
    *(("I", "sigma_g", s) for s in (1e7, 1e8, 1e10)),
    *(("II", "sigma_g", s) for s in (1e7, 1e8, 1e10)),
)


def _setting_system(params: DrivelineParams, key: str, name: str, value: float) -> Driveline:
    if key == "III":
        return Driveline(params.replace(eps2=value, n=4 if name.startswith("n=4") else params.n))
    return Driveline(params.replace(sigma_g=value), ModelI if key == "I" else ModelII)


def _effect_task(params: DrivelineParams, key: str, name: str, value: float, method: str,
                 harmonics: int | None, exact_frame: pd.DataFrame) -> tuple[dict[str, Any], pd.DataFrame]:
    """One (setting, method) cell: its errors against the exact sweep (largest over omega_bar,
    and at each frequency), its impact-band edges' errors, its time."""
    system = _setting_system(params, key, name, value)
    t0 = time.perf_counter()
    if method == "HBM":
        sw = hbm.sweep(system, (0.5, 1.5), harmonics=harmonics, stability=False, restart=True)
        ok = sw.status in (0, 1)
    else:
        sw = ns.sweep(system, GRID, direction="up")
        ok = sw.success
    seconds = time.perf_counter() - t0
    cols = list(EXTREMES)
    vals = branch_values(sw, GRID, cols)
    h = 0.5 * params.b
    scale = {"b/2": h,
             "delta1 range": float(exact_frame["delta1_max"].max() - exact_frame["delta1_min"].min()),
             "largest |F|": float(max(exact_frame["force_max"].abs().max(), exact_frame["force_min"].abs().max()))}
    ref = branch_values(exact_frame, GRID, cols)
    label = method if method == "NS" else f"HBM N={harmonics}"
    cell = {"model": key, "setting": name, "value": value, "method": label}
    row = {**cell, "harmonics": harmonics if harmonics else np.nan, "sweep_ok": bool(ok), "seconds": seconds}
    profile = pd.DataFrame({**cell, "omega_bar": GRID})
    for c in cols:
        g = branch_gap(vals[c], ref[c], GRID)
        row[f"err_{c}"] = g.gap / scale[EXTREMES[c]]
        row[f"at_{c}"] = g.at
        profile[f"err_{c}"] = g.profile / scale[EXTREMES[c]]
    row["points_compared"] = g.points
    # the band edges: compared only where the sweep crosses each level as often as the exact one
    # does (a crossing lost in a restart's gap would otherwise pass for a narrower band)
    frame = sw.to_frame()
    found = {lv: (len(crossings(frame, "delta2_min", lv)), len(crossings(exact_frame, "delta2_min", lv)))
             for lv in (h, -h)}
    row["band_crossings"] = " ".join(f"{a}/{b}" for a, b in found.values())
    bands, ex_bands = impact_bands(frame, h), impact_bands(exact_frame, h)
    edges = [abs(a - b) / b for k in ("impact", "double_sided") for a, b in zip(bands[k], ex_bands[k])]
    complete = all(a == b for a, b in found.values())
    row["err_band_edges"] = float(max(edges)) if complete and np.all(np.isfinite(edges)) else np.nan
    row["err_peaks"] = max(row[f"err_{c}"] for c in ("force_max", "force_min", "delta2_max", "delta2_min"))
    return row, profile


@cached
def smoothing_effect(params: DrivelineParams | None = None, settings: tuple = SETTINGS,
                     harmonics: tuple[int, ...] = (6, 8, 10, 12), workers: int | None = None) -> Study:
    """Every smoothing setting by every method against the exact solution: accuracy and cost.

    Errors: the largest difference over omega_bar (each branch solved at the
    101 frequencies, sheet by sheet) of the extremes of delta1 (relative to
    delta1's range), delta2 (to b/2) and F_gu (to the largest exact ``|F|``),
    ``err_peaks`` the largest of the delta2 and F ones, and the largest
    relative error of the four impact-band edges (NaN where the sweep does
    not cross each level as often as the exact one: an edge lost in a
    restart's gap; ``band_crossings`` gives the counts, ours/exact, for +b/2
    and -b/2). ``profiles`` holds each error at every frequency. Times: the wall time of
    each sweep (the HBM by pseudo-arclength with restarts over [0.5, 1.5],
    the NS up the 101 frequencies), against the exact sweep's.

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    settings : tuple, optional
        The smoothing settings compared: (model key, parameter name, value).
    harmonics : tuple[int, ...], optional
        The numbers of harmonics N of the HBM sweeps; default ``(6, 8, 10, 12)``.
    workers : int or None, optional
        Processes for the independent sweeps; default ``$DRIVELINE_WORKERS``, else every core.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    ref = exact_reference(p)
    ex_frame = ref.frames["sweep"]
    ex_frame = ex_frame[ex_frame["direction"] == "up"].reset_index(drop=True)
    tasks = [(p, k, n, v, "HBM", N, ex_frame) for (k, n, v) in settings for N in harmonics]
    tasks += [(p, k, n, v, "NS", None, ex_frame) for (k, n, v) in settings]
    cost = [(t[5] or 4) * (3 if t[1] in ("I", "II") else 1) for t in tasks]   # kinked laws are slower
    with parallel.local_executor(workers) as ex:
        rows = parallel.run(_effect_task, tasks, ex, cost=cost)
    tab = pd.DataFrame([r[0] for r in rows])
    profiles = pd.concat([r[1] for r in rows], ignore_index=True)
    t_exact = float(ref.frames["timing"]["seconds"].iloc[0])
    tab["seconds_vs_exact"] = tab["seconds"] / t_exact
    claims = load_claims()
    lim = claims["smoothing_reaches_1pct"].threshold
    good = tab[(tab["err_peaks"] <= lim) & (tab["err_band_edges"] <= lim)]
    rows_v = [verdict(
        "smoothing_reaches_1pct",
        f"{len(good)} of {len(tab)}: " + (", ".join(f"{r.method} with Model {r.model} ({r.setting} {r.value:g})"
                                                   for r in good.itertuples()) or "none"),
        holds=bool(len(good)), claims=claims,
        note="which of them is cheapest depends on the machine: see the accuracy-against-cost figure")]
    hb = tab[tab["method"].str.startswith("HBM") & tab["sweep_ok"]]
    spread = hb.groupby("harmonics")["err_peaks"].agg(lambda e: (e.max() - e.min()) / e.min())
    rng = hb.groupby("harmonics")["err_peaks"].agg(["min", "max"])
    rows_v.append(verdict(
        "smoothing_hbm_truncation",
        "; ".join(f"N={int(N)}: {rng.loc[N, 'min'] * 100:.1f}-{rng.loc[N, 'max'] * 100:.1f} % "
                  f"(spread {spread[N]:.2f})" for N in spread.index),
        holds=bool(len(spread) and spread.max() <= claims["smoothing_hbm_truncation"].threshold),
        note=f"{len(hb)} complete HBM sweeps; the NS of the same settings reach "
             f"{tab.loc[tab['method'] == 'NS', 'err_peaks'].min() * 100:.2g}-"
             f"{tab.loc[tab['method'] == 'NS', 'err_peaks'].max() * 100:.2g} %", claims=claims))
    paper_ns = tab[(tab["model"] == "III") & (tab["setting"] == "eps2") & (tab["value"] == 1e-8) & (tab["method"] == "NS")]
    r = paper_ns.iloc[0]
    rows_v.append(verdict(
        "smoothing_paper_setting_ns", f"peaks {r.err_peaks * 100:.2f} %, band edges {r.err_band_edges * 100:.2f} %",
        holds=bool(r.err_peaks <= claims["smoothing_paper_setting_ns"].threshold
                   and r.err_band_edges <= claims["smoothing_paper_setting_ns"].threshold),
        note="the NS of the book (48 steps per contact-mode period) with Model III at the paper's eps2, "
             "against the exact backlash", claims=claims))
    timing = tab[["model", "setting", "value", "method", "seconds", "seconds_vs_exact"]]
    return Study("effect", {"accuracy": tab.drop(columns=["seconds", "seconds_vs_exact"]), "profiles": profiles,
                            "timing": timing},
                 claims_frame(rows_v), {"settings": [list(s) for s in settings], "harmonics": list(harmonics),
                                        "seconds_exact": t_exact})
