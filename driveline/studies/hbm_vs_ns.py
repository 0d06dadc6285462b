"""Numerical simulation against harmonic balance: Figs 8-12 and the NS accuracy study."""

from __future__ import annotations

import time

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from .. import hbm, ns, response
from ..cache import cached
from ..claims import claims_frame, load_claims, load_paper_tables, verdict
from ..paper import Driveline
from ..params import DrivelineParams
from ._base import Study, branch_gap, branch_values, impact_bands, paper_params, require, sweep_frame

__all__ = ["fig08_hbm_vs_ns", "operating_points", "fig09_time_histories", "fig10_mesh_force",
           "fig11_spectra_delta2", "fig12_spectra_force", "ns_accuracy"]


@cached
def fig08_hbm_vs_ns(
    params: DrivelineParams | None = None,
    harmonics: int = 6,
    omega_bar: tuple[float, float] = (0.5, 1.5),
    ns_points: int = 101,
) -> Study:
    """HBM (Model III, N harmonics) against NS swept up and down (Fig. 8), with timings.

    The HBM sweep must reach the end of the range (else ``RuntimeError``);
    NS points that do not converge are left out of the table and listed in
    the ``failures`` frame. The HBM branch is solved at the NS frequencies for
    the comparison. The timings go to a frame of their own (``timing``),
    which the regression check does not compare: they depend on the machine
    and its load.

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    harmonics : int, optional
        The number of harmonics N of the harmonic balance; default ``6``.
    omega_bar : tuple[float, float], optional
        The omega_bar range swept (from, to); default ``(0.5, 1.5)``.
    ns_points : int, optional
        The number of frequencies of the NS sweeps; default ``101``.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    sys_ = Driveline(p)
    t0 = time.perf_counter()
    hsw = require(hbm.sweep(sys_, omega_bar, harmonics=harmonics, stability=False),
                  f"the HBM sweep (N = {harmonics})")
    t_hbm = time.perf_counter() - t0
    w = np.linspace(omega_bar[0], omega_bar[1], ns_points)
    up = ns.sweep(sys_, w, direction="up")
    down = ns.sweep(sys_, w, direction="down")
    frames = [sweep_frame(hsw, f"HBM N={harmonics}", method="HBM", direction="up")]
    fails = []
    for name, s in (("NS up", up), ("NS down", down)):
        frames.append(sweep_frame(s, name, method="NS", direction=s.direction))
        fails += [{"case": name, **{k: v for k, v in f.as_dict().items() if k in ("omega_bar", "status", "message")}}
                  for f in s.failures]
    sweep_df = pd.concat(frames, ignore_index=True)
    paper_t = load_paper_tables()["timings"]
    timing = pd.DataFrame([
        {"what": f"HBM sweep, N = {harmonics}, {len(hsw.points)} points", "seconds": t_hbm,
         "paper_seconds": paper_t["hbm_sweep"]},
        {"what": f"NS sweep up, {ns_points} points", "seconds": up.elapsed, "paper_seconds": paper_t["ns_sweep"]},
        {"what": f"NS sweep down, {ns_points} points", "seconds": down.elapsed,
         "paper_seconds": paper_t["ns_sweep"]},
    ])
    h = 0.5 * p.b
    ns_up = frames[1]
    dlo, dhi = impact_bands(ns_up, h)["double_sided"]
    in_band = ns_up[(ns_up["omega_bar"] >= dlo) & (ns_up["omega_bar"] <= dhi)]
    hb_vals = branch_values(hsw, in_band["omega_bar"].to_numpy(), ["delta2_max"])["delta2_max"]
    diff = np.array([y - v[np.argmin(np.abs(v - y))] for y, v in zip(in_band["delta2_max"], hb_vals)
                     if v.size])
    hyst = branch_gap(branch_values(up, w, ["delta2_max"])["delta2_max"],
                      branch_values(down, w, ["delta2_max"])["delta2_max"], w)
    claims = load_claims()
    share = float(np.mean(diff > 0)) if diff.size else np.nan
    rows = [
        verdict(
            "fig08_hbm_underpredicts",
            f"NS - HBM of delta2_max over the NS double-sided band: mean {diff.mean() * 1e6:.2f} um, "
            f"largest {diff.max() * 1e6:.2f} um ({diff.max() / h * 100:.1f} % of b/2); "
            f"positive at {share * 100:.0f} % of the points",
            holds=bool(share >= claims["fig08_hbm_underpredicts"].threshold),
            note=f"NS double-sided band {dlo:.3f}-{dhi:.3f} ({ns_points}-point grid, {diff.size} points; "
            f"the HBM solved at each); up and down NS sweeps differ by at most {hyst.gap * 1e6:.2g} um "
            f"in delta2_max (no hysteresis); NS points that failed: {len(fails)}",
            claims=claims,
        ),
        verdict("timing_ns", "see the timing table", status="not reproducible",
                note="hardware of 2016 against this machine; our times are in fig08_timing.csv",
                claims=claims),
        verdict("timing_hbm", "see the timing table", status="not reproducible",
                note="hardware of 2016 against this machine; our times are in fig08_timing.csv",
                claims=claims),
    ]
    settings = {"harmonics": harmonics, "omega_bar": omega_bar, "ns_points": ns_points, "b_m": p.b,
                "ns_rtol": up.settings.get("rtol", 1e-7)}
    fail_df = pd.DataFrame(fails, columns=["case", "omega_bar", "status", "message"])
    return Study("fig08", {"sweep": sweep_df, "timing": timing, "failures": fail_df}, claims_frame(rows),
                 settings, objects={"hbm": hsw, "ns_up": up, "ns_down": down})


@cached
def operating_points(params: DrivelineParams | None = None, omega_bars: tuple[float, ...] = (0.825, 1.0),
                     harmonics: int = 6) -> dict[float, tuple]:
    """The NS steady state and the HBM solution (Model III) at each operating point.

    The one computation behind Figs 9-12. Returns ``{omega_bar: (ns_result,
    hbm_result)}``; raises ``RuntimeError`` if either does not converge.

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    omega_bars : tuple[float, ...], optional
        The operating points: excitation frequencies over f_N; default ``(0.825, 1.0)``.
    harmonics : int, optional
        The number of harmonics N of the harmonic balance; default ``6``.

    Returns
    -------
    dict[float, tuple]
        The NS steady state and the HBM solution (Model III) at each operating point.
    """
    p = paper_params(params)
    sys_ = Driveline(p)
    out = {}
    for w in omega_bars:
        r = require(ns.steady_state(sys_, w), f"the NS at omega_bar = {w}")
        h = require(hbm.solve(sys_, w, harmonics), f"the HBM (N = {harmonics}) at omega_bar = {w}")
        out[w] = (r, h)
    return out


def _time_histories(p, omega_bars, harmonics) -> pd.DataFrame:
    rows = []
    for w, (r, h) in operating_points(p, tuple(omega_bars), harmonics).items():
        th_ns = r.time_history()
        th_h = h.time_history(r.steps_per_period)
        rows.append(pd.DataFrame({
            "omega_bar": w, "t_s": th_ns["t"],
            "delta1_ns_rad": th_ns["delta1"], "delta1_hbm_rad": th_h["delta1"],
            "delta2_ns_m": th_ns["delta2"], "delta2_hbm_m": th_h["delta2"],
            "F_ns_N": th_ns["F_gu"], "F_hbm_N": th_h["F_gu"],
        }))
    return pd.concat(rows, ignore_index=True)


def _spectra(p, omega_bars, harmonics, column, unit) -> pd.DataFrame:
    """Amplitude [unit] and phase [rad] of each harmonic of ``column``, NS and HBM."""
    rows = []
    for w, (r, h) in operating_points(p, tuple(omega_bars), harmonics).items():
        th_h = h.time_history(r.steps_per_period)
        a_ns, ph_ns = r.harmonics(column, harmonics)
        a_h, ph_h = response.harmonics_of_samples(th_h[column].to_numpy(), harmonics)
        for k in range(harmonics + 1):
            rows.append({"omega_bar": w, "harmonic": k, f"amp_ns_{unit}": a_ns[k], f"amp_hbm_{unit}": a_h[k],
                         "phase_ns_rad": ph_ns[k], "phase_hbm_rad": ph_h[k],
                         "phase_diff_rad": float(np.angle(np.exp(1j * (ph_h[k] - ph_ns[k]))))})
    return pd.DataFrame(rows)


@cached
def fig09_time_histories(params=None, omega_bars=(0.825, 1.0), harmonics: int = 6) -> Study:
    """delta1(t) and delta2(t), HBM against NS, at single- and double-sided impacts (Fig. 9).

    Parameters
    ----------
    params : optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    omega_bars : optional
        The operating points: excitation frequencies over f_N; default ``(0.825, 1.0)``.
    harmonics : int, optional
        The number of harmonics N of the harmonic balance; default ``6``.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    th = _time_histories(p, omega_bars, harmonics)
    gaps = {}
    for w in omega_bars:
        d = th[th["omega_bar"] == w]
        gaps[w] = (float(np.max(np.abs(d["delta1_ns_rad"] - d["delta1_hbm_rad"])) / np.ptp(d["delta1_ns_rad"])),
                   float(np.max(np.abs(d["delta2_ns_m"] - d["delta2_hbm_m"])) / (0.5 * p.b)))
    claims = load_claims()
    w1, w2 = omega_bars
    rows = [
        verdict(
            "fig09_delta1_agrees",
            f"largest |NS - HBM| of delta1 at {w1}: {gaps[w1][0] * 100:.2f} % of its "
            f"peak-to-peak; of delta2: {gaps[w1][1] * 100:.1f} % of b/2",
            holds=bool(gaps[w1][0] < claims["fig09_delta1_agrees"].threshold), claims=claims,
        ),
        verdict(
            "fig09_double_sided_worse",
            f"largest |NS - HBM| of delta2: {gaps[w1][1] * 100:.1f} % of b/2 at {w1}, "
            f"{gaps[w2][1] * 100:.1f} % at {w2}",
            holds=bool(gaps[w2][1] > gaps[w1][1]), claims=claims,
        ),
    ]
    return Study("fig09", {"time": th}, claims_frame(rows),
                 {"omega_bars": list(omega_bars), "harmonics": harmonics, "b_m": p.b})


@cached
def fig10_mesh_force(params=None, omega_bars=(0.825, 1.0), harmonics: int = 6) -> Study:
    """F_gu(t), HBM against NS (Fig. 10), with the peaks the paper quotes (refined between samples).

    Parameters
    ----------
    params : optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    omega_bars : optional
        The operating points: excitation frequencies over f_N; default ``(0.825, 1.0)``.
    harmonics : int, optional
        The number of harmonics N of the harmonic balance; default ``6``.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    th = _time_histories(p, omega_bars, harmonics)
    pts = operating_points(p, tuple(omega_bars), harmonics)
    rows_p = []
    for w, (r, h) in pts.items():
        for method, sol in (("NS", r), (f"HBM N={harmonics}", h)):
            st = sol.stats()
            rows_p.append({"omega_bar": w, "method": method, "F_max_N": st["force_max"],
                           "F_min_N": st["force_min"]})
    peaks = pd.DataFrame(rows_p)
    w1, w2 = omega_bars

    def peak(w, method, col):
        return float(peaks[(peaks["omega_bar"] == w) & (peaks["method"] == method)][col].iloc[0])

    hbm_name = f"HBM N={harmonics}"
    claims = load_claims()
    rows = [
        verdict("fig10_single_sided_peak", peak(w1, "NS", "F_max_N"),
                note=f"NS peak, refined between steps; HBM gives {peak(w1, hbm_name, 'F_max_N'):.0f} N",
                claims=claims),
        verdict("fig10_double_sided_max", peak(w2, "NS", "F_max_N"),
                note=f"NS; HBM gives {peak(w2, hbm_name, 'F_max_N'):.0f} N", claims=claims),
        verdict("fig10_double_sided_min", peak(w2, "NS", "F_min_N"),
                note=f"NS; HBM gives {peak(w2, hbm_name, 'F_min_N'):.0f} N", claims=claims),
    ]
    return Study("fig10", {"time": th, "peaks": peaks}, claims_frame(rows),
                 {"omega_bars": list(omega_bars), "harmonics": harmonics})


def _phase_verdicts(spec: pd.DataFrame, w_single: float, w_double: float, ids: tuple[str, str],
                    double_rule: str) -> list[dict]:
    """Phase verdicts: harmonics 1-3 agree and 4-6 differ at ``w_single``; at ``w_double``
    all differ (``double_rule="all"``) or all but the first (``"but_first"``)."""
    claims = load_claims()
    agree = claims[ids[0]].threshold
    s = spec[(spec["omega_bar"] == w_single) & (spec["harmonic"] >= 1)]
    d = spec[(spec["omega_bar"] == w_double) & (spec["harmonic"] >= 1)]
    ds, dd = np.abs(s["phase_diff_rad"].to_numpy()), np.abs(d["phase_diff_rad"].to_numpy())
    single_holds = bool(np.all(ds[:3] <= agree) and np.all(ds[3:] > agree))
    if double_rule == "all":
        double_holds = bool(np.all(dd > agree))
    elif double_rule == "but_first":
        double_holds = bool(dd[0] <= agree and np.all(dd[1:] > agree))
    else:
        raise ValueError(f"double_rule must be 'all' or 'but_first', got {double_rule!r}")
    fmt = lambda a: ", ".join(f"{x:.2f}" for x in a)  # noqa: E731
    return [
        verdict(ids[0], f"|HBM - NS| phase, harmonics 1-6: {fmt(ds)} rad", holds=single_holds, claims=claims),
        verdict(ids[1], f"|HBM - NS| phase, harmonics 1-6: {fmt(dd)} rad", holds=double_holds, claims=claims),
    ]


@cached
def fig11_spectra_delta2(params=None, omega_bars=(0.825, 1.0), harmonics: int = 6) -> Study:
    """Harmonic amplitudes and phases of delta2, HBM against NS (Fig. 11).

    Parameters
    ----------
    params : optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    omega_bars : optional
        The operating points: excitation frequencies over f_N; default ``(0.825, 1.0)``.
    harmonics : int, optional
        The number of harmonics N of the harmonic balance; default ``6``.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    spec = _spectra(p, omega_bars, harmonics, "delta2", "m")
    rows = _phase_verdicts(spec, *omega_bars, ("fig11_phase_single", "fig11_phase_double"), "all")
    return Study("fig11", {"spectrum": spec}, claims_frame(rows),
                 {"omega_bars": list(omega_bars), "harmonics": harmonics, "unit": "m"})


@cached
def fig12_spectra_force(params=None, omega_bars=(0.825, 1.0), harmonics: int = 6) -> Study:
    """Harmonic amplitudes and phases of F_gu, HBM against NS (Fig. 12).

    Parameters
    ----------
    params : optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    omega_bars : optional
        The operating points: excitation frequencies over f_N; default ``(0.825, 1.0)``.
    harmonics : int, optional
        The number of harmonics N of the harmonic balance; default ``6``.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    spec = _spectra(p, omega_bars, harmonics, "F_gu", "N")
    rows = _phase_verdicts(spec, *omega_bars, ("fig12_phase_single", "fig12_phase_double"), "but_first")
    return Study("fig12", {"spectrum": spec}, claims_frame(rows),
                 {"omega_bars": list(omega_bars), "harmonics": harmonics, "unit": "N"})


@cached
def ns_accuracy(
    params: DrivelineParams | None = None,
    omega_bars: tuple[float, ...] = (0.825, 1.0),
    points_per_mode: tuple[int, ...] = (12, 24, 48, 96),
    ref_rtol: float = 1e-11,
) -> Study:
    """Step refinement of the NS against a tight solve_ivp reference over one steady period.

    The reference (DOP853, ``ref_rtol``) starts from the NS steady state at
    the finest step and is sampled at 200001 points; the errors are relative
    to its extremes of F_gu and delta2.

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    omega_bars : tuple[float, ...], optional
        The operating points: excitation frequencies over f_N; default ``(0.825, 1.0)``.
    points_per_mode : tuple[int, ...], optional
        The RK4 steps per contact-mode period compared; default ``(12, 24, 48, 96)``.
    ref_rtol : float, optional
        The relative tolerance of the reference (DOP853); default ``1e-11``.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    sys_ = Driveline(p)
    Minv = np.linalg.inv(sys_.M)

    def f(t, y, w):
        x, v = y[:3], y[3:]
        a = Minv @ (sys_.excitation(t, w) - sys_.C @ v - sys_.K @ x
                    - sys_.nonlinear_force(x[:, None])[:, 0])
        return np.concatenate([v, a])

    rows = []
    for wb in omega_bars:
        fine = require(ns.steady_state(sys_, wb, points_per_mode=max(points_per_mode), rtol=1e-10),
                       f"the finest NS at omega_bar = {wb}")
        w = wb * sys_.omega_ref
        T = 2 * np.pi / w
        ref = require(solve_ivp(f, (0, T), fine.y[:, 0], method="DOP853", args=(w,), rtol=ref_rtol,
                                atol=1e-15, dense_output=True), f"the DOP853 reference at omega_bar = {wb}")
        Y = ref.sol(np.linspace(0, T, 200001))
        F = sys_.mesh_force(Y[1])
        for ppm in points_per_mode:
            r = require(ns.steady_state(sys_, wb, points_per_mode=ppm, rtol=1e-10),
                        f"the NS at omega_bar = {wb}, {ppm} points per mode")
            st = r.stats()
            rows.append({
                "omega_bar": wb, "points_per_mode": ppm, "steps_per_period": r.steps_per_period,
                "err_F_max": st["force_max"] / F.max() - 1,
                "err_F_min": (st["force_min"] / F.min() - 1) if F.min() < 0 else 0.0,
                "err_delta2_max": (st["delta2_max"] - Y[1].max()) / abs(Y[1].max()),
                "err_delta2_min": (st["delta2_min"] - Y[1].min()) / abs(Y[1].min()),
            })
    tab = pd.DataFrame(rows)
    default = tab[tab["points_per_mode"] == 48]
    worst = float(default[["err_F_max", "err_F_min", "err_delta2_max", "err_delta2_min"]].abs().to_numpy().max())
    return Study("ns_accuracy", {"refinement": tab}, claims_frame([]),
                 {"omega_bars": list(omega_bars), "ref_rtol": ref_rtol, "worst_default": worst})


