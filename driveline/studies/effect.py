"""Beyond the paper: the backlash solved exactly, and what each smoothing costs against it.

Three studies:

* :func:`exact_reference`: the unsmoothed backlash (Eq. 4) swept by the
  event-driven exact solver, cross-checked at three frequencies against
  ``solve_ivp`` (DOP853, rtol 1e-13) with its contact events located;
* :func:`smoothing_convergence`: the smoothed models' numerical simulation
  converging to the exact solution as eps2 -> 0 (Model III) and sigma_g ->
  infinity (Models I and II), with the observed order (the harmonic balance
  of the exact law is :mod:`driveline.studies.unsmoothed`);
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
from .unsmoothed import default_sweep

__all__ = ["exact_reference", "smoothing_convergence", "smoothing_effect", "SETTINGS", "observed_order", "display_table",
           "findings", "machine_cost", "METHODS", "band_table", "paper_ns_sweep"]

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
    # one solve first, so that the sweeps' times (the effect chapter divides its costs by the first) are
    # the computation's, not the compilation's of a cold numba cache
    exact.steady_state(sys_, float(GRID[0]))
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


@cached
def smoothing_convergence(params: DrivelineParams | None = None, omega_bars: tuple[float, ...] = (0.825, 1.0),
                          eps2_values: tuple[float, ...] = (1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9),
                          sigmas: tuple[float, ...] = (1e6, 3e6, 1e7, 3e7, 1e8, 3e8, 1e9),
                          ppm: int = 192, workers: int | None = None) -> Study:
    """The smoothed NS against the exact solution as the smoothing vanishes (the harmonic balance of the
    unsmoothed law against N is the chapter "Harmonic balance without smoothing",
    :func:`driveline.studies.hbm_without_smoothing`).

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
        rows = parallel.run(_ns_task, tasks, ex)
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
    return Study("convergence", {"ns": conv.drop(columns=["seconds"]), "orders": orders},
                 claims_frame(rows_v), {"omega_bars": list(omega_bars), "ppm": ppm, "b_m": p.b,
                                        "exact": {w: {k: exact_st[w][k] for k in EXTREMES} for w in omega_bars}})


def machine_cost(timing: pd.DataFrame) -> pd.DataFrame:
    """A timing table with the machine it was measured on (host, processor, cores): committed, so that
    accuracy against cost can be read from the repository; the regression check compares its seconds
    loosely (a factor, :func:`driveline.regression.compare_cost`), the rest exactly.

    Parameters
    ----------
    timing : DataFrame
        A timing table with a ``seconds`` column.

    Returns
    -------
    DataFrame
        The same rows with ``machine`` (host, processor, cores) added.
    """
    import os
    import platform

    return timing.assign(machine=f"{platform.machine()} {platform.processor() or 'cpu'}, "
                                 f"{os.cpu_count()} cores, Python {platform.python_version()}")


#: the smoothing settings of the effect study: (model key, parameter name, value)
SETTINGS: tuple[tuple[str, str, float], ...] = (
    *(("III", "eps2", e) for e in (1e-9, 1e-8, 1e-7, 1e-6)),
    ("III", "n=4, eps2", 1e-8),
    *(("I", "sigma_g", s) for s in (1e7, 1e8, 1e10)),
    *(("II", "sigma_g", s) for s in (1e7, 1e8, 1e10)),
)


def _setting_system(params: DrivelineParams, key: str, name: str, value: float) -> Driveline:
    if key == "exact":
        return Driveline(params, ExactBacklash)
    if key == "III":
        return Driveline(params.replace(eps2=value, n=4 if name.startswith("n=4") else params.n))
    return Driveline(params.replace(sigma_g=value), ModelI if key == "I" else ModelII)


def _effect_task(params: DrivelineParams, key: str, name: str, value: float, method: str,
                 harmonics: int | None, exact_frame: pd.DataFrame,
                 unsmoothed: dict[str, list] | None = None) -> tuple[dict[str, Any], pd.DataFrame]:
    """One (setting, method) cell: its errors against the exact sweep (largest over omega_bar,
    and at each frequency), its impact-band edges' errors, its time; for the HBM, also its errors against
    the HBM of the unsmoothed law at the same N (``unsmoothed``: its branch values at the grid), the
    smoothing's own error, apart from the truncation's."""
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
    for c in cols:
        # the smoothing's own error under the harmonic balance: against the unsmoothed HBM at the same N
        row[f"own_{c}"] = (branch_gap(vals[c], unsmoothed[c], GRID).gap / scale[EXTREMES[c]]
                           if unsmoothed is not None else np.nan)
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
    peaks = ("force_max", "force_min", "delta2_max", "delta2_min")
    row["err_peaks"] = max(row[f"err_{c}"] for c in peaks)
    row["own_peaks"] = max(row[f"own_{c}"] for c in peaks) if unsmoothed is not None else np.nan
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
    cols = list(EXTREMES)
    # the unsmoothed HBM at each N (the analytical one, shared with its chapter), at the grid, sheet by sheet
    un = {N: branch_values(default_sweep(p, N)["sweep"], GRID, cols) for N in harmonics}
    h = 0.5 * p.b
    scale = {"b/2": h, "delta1 range": float(ex_frame["delta1_max"].max() - ex_frame["delta1_min"].min()),
             "largest |F|": float(max(ex_frame["force_max"].abs().max(), ex_frame["force_min"].abs().max()))}
    ref_vals = branch_values(ex_frame, GRID, cols)
    trunc = pd.DataFrame([{"harmonics": N, **{f"err_{c}": branch_gap(un[N][c], ref_vals[c], GRID).gap
                                             / scale[EXTREMES[c]] for c in cols}} for N in harmonics])
    trunc["err_peaks"] = trunc[[f"err_{c}" for c in ("force_max", "force_min", "delta2_max", "delta2_min")]].max(
        axis=1)
    tasks = [(p, k, n, v, "HBM", N, ex_frame, un[N]) for (k, n, v) in settings for N in harmonics]
    tasks += [(p, k, n, v, "NS", None, ex_frame) for (k, n, v) in settings]
    # the integrator's floor: the NS of the unsmoothed law at the book's step
    tasks.append((p, "exact", "none", 0.0, "NS", None, ex_frame))
    cost = [(t[5] or 4) * (3 if t[1] in ("I", "II") else 1) for t in tasks]   # kinked laws are slower
    with parallel.local_executor(workers) as ex:
        rows = parallel.run(_effect_task, tasks, ex, cost=cost)
    tab = pd.DataFrame([r[0] for r in rows])
    profiles = pd.concat([r[1] for r in rows], ignore_index=True)
    t_exact = float(ref.frames["timing"]["seconds"].iloc[0])
    tab["seconds_vs_exact"] = tab["seconds"] / t_exact
    floor = tab[tab["model"] == "exact"].iloc[0]
    smooth = tab[tab["model"] != "exact"]
    claims = load_claims()
    lim = claims["smoothing_reaches_1pct"].threshold
    good = smooth[(smooth["err_peaks"] <= lim) & (smooth["err_band_edges"] <= lim)]
    rows_v = [verdict(
        "smoothing_reaches_1pct",
        f"{len(good)} of {len(smooth)}: " + (", ".join(f"{r.method} with Model {r.model} ({r.setting} {r.value:g})"
                                                      for r in good.itertuples()) or "none"),
        holds=bool(len(good)), claims=claims,
        note=f"the NS's own floor (the unsmoothed law at the book's step, 48 per contact-mode period): "
             f"{floor.err_peaks * 100:.2g} % of the peaks; which cell is cheapest depends on the machine (the "
             "cost table is this build's)")]
    hb = smooth[smooth["method"].str.startswith("HBM") & smooth["sweep_ok"]]
    t_by_n = trunc.set_index("harmonics")["err_peaks"]
    per_setting = {}
    for (m, n_, v), g in hb.groupby(["model", "setting", "value"], sort=False):
        per_setting[f"Model {m} {n_} {v:g}"] = bool((g["own_peaks"].to_numpy()
                                                     < t_by_n.loc[g["harmonics"]].to_numpy()).all())
    rows_v.append(verdict(
        "smoothing_hbm_truncation",
        "the smoothing's own error under the HBM (against the unsmoothed HBM at the same N) "
        + ", ".join(f"N={int(N)}: {g['own_peaks'].min() * 100:.2g}-{g['own_peaks'].max() * 100:.2g} %"
                    for N, g in hb.groupby("harmonics"))
        + "; the truncation's (the unsmoothed HBM against the exact): "
        + ", ".join(f"N={int(r.harmonics)}: {r.err_peaks * 100:.2g} %" for r in trunc.itertuples()),
        settings=per_setting,
        note="largest error of the delta2 and F_gu peaks over omega_bar, each branch solved at the 101 frequencies "
             "sheet by sheet; a setting counts when its own error is below the truncation's at every N",
        claims=claims))
    paper_ns = tab[(tab["model"] == "III") & (tab["setting"] == "eps2") & (tab["value"] == 1e-8) & (tab["method"] == "NS")]
    r = paper_ns.iloc[0]
    rows_v.append(verdict(
        "smoothing_paper_setting_ns", f"peaks {r.err_peaks * 100:.2f} %, band edges {r.err_band_edges * 100:.2f} %",
        holds=bool(r.err_peaks <= claims["smoothing_paper_setting_ns"].threshold
                   and r.err_band_edges <= claims["smoothing_paper_setting_ns"].threshold),
        note="the NS of the book (48 steps per contact-mode period) with Model III at the paper's eps2, "
             "against the exact backlash", claims=claims))
    timing = tab[["model", "setting", "value", "method", "seconds", "seconds_vs_exact"]]
    cost = machine_cost(timing)
    return Study("effect", {"accuracy": tab.drop(columns=["seconds", "seconds_vs_exact"]), "profiles": profiles,
                            "truncation": trunc, "timing": timing, "cost": cost},
                 claims_frame(rows_v), {"settings": [list(s) for s in settings], "harmonics": list(harmonics)})


#: the columns of the effect chapter's display tables, in order
METHODS = ("HBM N=6", "HBM N=8", "HBM N=10", "HBM N=12", "NS")


def display_table(study: Study, column: str) -> pd.DataFrame:
    """One quantity of the effect study as the chapter shows it: a row per smoothing setting (``Model III,
    eps2 = 1e-05 mm``, ``Model I, sigma_g = 1e+04 1/mm``; the unsmoothed law's NS last, as the floor), a
    column per method; ``column`` is a column of the accuracy table (``err_peaks``, ``own_peaks``,
    ``err_band_edges``) or ``seconds`` (the timing table).

    Parameters
    ----------
    study : Study
        The effect study.
    column : str
        The quantity shown.

    Returns
    -------
    DataFrame
        Settings by methods.
    """
    acc = study.frames["accuracy"]
    if column == "seconds":
        acc = acc.merge(study.frames["timing"], on=["model", "setting", "value", "method"])
    if column not in acc:
        raise ValueError(f"column must be one of the accuracy table's or 'seconds', got {column!r}")

    def label(r) -> str:
        if r.model == "exact":
            return "unsmoothed (Eq. 4): the NS's own floor"
        return f"Model {r.model}, {r.setting} = " + (f"{r.value * 1e3:g} mm" if r.model == "III"
                                                       else f"{r.value * 1e-3:g} 1/mm")

    acc = acc.assign(smoothing=[label(r) for r in acc.itertuples()])
    methods = [m for m in METHODS if m in set(acc["method"])]
    t = acc.pivot_table(index="smoothing", columns="method", values=column, sort=False, dropna=False)
    return t.reindex(columns=methods).reset_index()


def findings(study: Study) -> str:
    """The effect chapter's conclusions as Markdown, every number formatted from the study's tables.

    Parameters
    ----------
    study : Study
        The effect study (or one read back from its results).

    Returns
    -------
    str
        Markdown bullet points.
    """
    acc, tr = study.frames["accuracy"], study.frames["truncation"]
    floor = acc[acc["model"] == "exact"].iloc[0]
    sm = acc[acc["model"] != "exact"]
    hb, nsr = sm[sm["method"].str.startswith("HBM") & sm["sweep_ok"]], sm[sm["method"] == "NS"]
    paper = nsr[(nsr["model"] == "III") & (nsr["setting"] == "eps2") & (nsr["value"] == 1e-8)]
    tight = nsr[nsr["err_peaks"] <= 2 * floor.err_peaks]
    lines = [
        "- **Under the harmonic balance the truncation decides.** Against the exact solution the HBM misses the "
        "peaks by " + ", ".join(f"{r.err_peaks * 100:.0f} % (N = {int(r.harmonics)})" for r in tr.itertuples())
        + " without any smoothing; each smoothing adds its own error (against the unsmoothed HBM at the same N) of "
        f"{hb['own_peaks'].min() * 100:.2g} to {hb['own_peaks'].max() * 100:.2g} %.",
        f"- **Under the numerical simulation the smoothing decides, down to the integrator's floor.** The NS of the "
        f"unsmoothed law at the book's step misses the exact peaks by {floor.err_peaks * 100:.2g} %: the floor. "
        + (f"The paper's setting (Model III, eps2 = 1e-5 mm) gives {paper['err_peaks'].iloc[0] * 100:.2g} %; "
           if len(paper) else "")
        + f"{len(tight)} of {len(nsr)} smoothed settings are within twice the floor.",
    ]
    return "\n".join(lines)


def band_table(study: Study, others: pd.DataFrame | None = None) -> pd.DataFrame:
    """The impact and double-sided bands of the exact sweep up, and of every case of ``others``.

    Parameters
    ----------
    study : Study
        :func:`exact_reference`'s study.
    others : DataFrame, optional
        Sweep tables with a ``case`` column (e.g. the sweeps of Fig. 8), each case's bands added.

    Returns
    -------
    DataFrame
        ``sweep``, ``impact from``, ``impact to``, ``double-sided from``, ``double-sided to``
        (omega_bar; NaN where the level is never crossed).
    """
    h = 0.5 * study.settings["b_m"]
    sw = study.frames["sweep"]
    bands = {"exact (up)": impact_bands(sw[sw["direction"] == "up"], h)}
    if others is not None:
        for case, g in others.groupby("case", sort=False):
            bands[case] = impact_bands(g, h)
    return pd.DataFrame([{"sweep": k, "impact from": v["impact"][0], "impact to": v["impact"][1],
                          "double-sided from": v["double_sided"][0], "double-sided to": v["double_sided"][1]}
                         for k, v in bands.items()])


def paper_ns_sweep(fig08: Study) -> pd.DataFrame:
    """The NS of the paper's working model swept up, from Fig. 8's study, labelled for a figure's legend.

    Parameters
    ----------
    fig08 : Study
        :func:`~driveline.studies.fig08_hbm_vs_ns`'s study.

    Returns
    -------
    DataFrame
        Its ``NS up`` rows, ``case`` "NS, Model III (eps2 = 1e-5 mm)".
    """
    sw = fig08.frames["sweep"]
    return sw[sw["case"] == "NS up"].assign(case="NS, Model III (eps2 = 1e-5 mm)")
